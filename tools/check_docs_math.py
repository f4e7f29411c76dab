"""Check that every page of the built docs with math renders it, offline, in a real browser.

Loads each HTML page of the site that holds math (Sphinx marks it ``class="math"``) from the
file system in headless Chromium, lets its scripts run, and reads the rendered DOM: it fails
if any ``\\(``, ``\\[`` or ``$$`` is left as text or a page has fewer rendered MathJax elements
than math expressions. Run after the docs build (``.ci/run`` does)::

    python tools/check_docs_math.py docs/_build/html
"""

import re
import shutil
import subprocess
import sys
from pathlib import Path

BROWSERS = ("chromium", "chromium-browser", "google-chrome")


def rendered_dom(browser, page: Path) -> str:
    """The page's DOM after its scripts ran (10 s of virtual time: MathJax typesets on load)."""
    result = subprocess.run(
        [browser, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=10000",
         "--dump-dom", page.resolve().as_uri()],
        capture_output=True, text=True, timeout=120, check=True)
    return result.stdout


def problems(page: Path, browser) -> list[str]:
    source = page.read_text(encoding="utf-8")
    expected = len(re.findall(r'class="math', source))
    dom = re.sub(r"<script.*?</script>", "", rendered_dom(browser, page), flags=re.S)
    found = []
    for raw in ("\\(", "\\[", "$$"):
        if raw in dom:
            found.append(f"{dom.count(raw)} × {raw!r} left as text")
    rendered = len(re.findall(r"<mjx-container", dom))
    if rendered < expected:
        found.append(f"{rendered} rendered math elements for {expected} expressions")
    return found


def main(site: str) -> int:
    browser = next((b for b in BROWSERS if shutil.which(b)), None)
    if browser is None:
        print("check_docs_math: no Chromium found (apt-get install chromium)", file=sys.stderr)
        return 2
    pages = [p for p in sorted(Path(site).rglob("*.html"))
             if "_static" not in p.parts and 'class="math' in p.read_text(encoding="utf-8")]
    if not pages:
        print(f"check_docs_math: no page with math under {site}", file=sys.stderr)
        return 2
    failed = 0
    for page in pages:
        found = problems(page, browser)
        failed += bool(found)
        print(f"{'FAIL' if found else 'ok  '} {page.relative_to(site)}"
              + (": " + "; ".join(found) if found else ""))
    print(f"{len(pages) - failed} of {len(pages)} pages with math render it")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "docs/_build/html"))
