"""Rig files for the tests: the paper's example, shortened, and a folder's listing."""

from pathlib import Path

EXAMPLE = Path(__file__).parent.parent / "examples" / "van_helvoirt_2007.toml"


def short_rig_file(tmp_path, t_final=2.0, **replace):
    text = EXAMPLE.read_text().replace("t_final = 60.0", f"t_final = {t_final}")
    for old, new in replace.items():
        text = text.replace(old, new)
    path = tmp_path / "rig.toml"
    path.write_text(text)
    return path


def listing(directory):
    return sorted(p.name for p in directory.iterdir())
