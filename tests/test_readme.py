"""The README's code examples run as written (they are the first thing users copy)."""

import re
from pathlib import Path

README = Path(__file__).parent.parent / "README.md"


def test_readme_python_blocks_run_and_the_control_example_is_stable():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert len(blocks) >= 4
    namespace = {}
    for block in blocks:
        exec(block, namespace)
    assert namespace["loop"].stable
    assert namespace["lo"] < namespace["hi"]
