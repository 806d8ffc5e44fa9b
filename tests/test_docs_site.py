"""The documentation site lists what the repository holds (mkdocs.yml, docs/api/*.md).

`mkdocs build --strict` (run by .ci/run) fails on a page missing from the nav, but it cannot know
that a new module has no API page: these checks read the files, so they run without MkDocs.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _modules() -> list[str]:
    pkg = ROOT / "warp_acoustics"
    names = []
    for path in sorted(pkg.rglob("*.py")):
        if path.name.startswith("_"):  # __init__ and private modules (the package's own set-up)
            continue
        names.append(".".join(path.relative_to(ROOT).with_suffix("").parts))
    return names


def _documented() -> set[str]:
    found = set()
    for page in (ROOT / "docs" / "api").glob("*.md"):
        found.update(re.findall(r"^:::\s+([\w.]+)", page.read_text(encoding="utf-8"), flags=re.M))
    return found


def test_every_module_has_its_api_reference():
    missing = [m for m in _modules() if m not in _documented()]
    assert missing == [], "add to the sub-package's page in docs/api/: " + ", ".join(missing)


def test_the_api_pages_name_only_modules_that_exist():
    known = set(_modules()) | {".".join(p.relative_to(ROOT).parts[:-1]) for p in (ROOT / "warp_acoustics").rglob("__init__.py")}
    stale = sorted(m for m in _documented() if m not in known)
    assert stale == [], "docs/api/ names modules that do not exist: " + ", ".join(stale)


def test_every_page_is_in_the_nav():
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    listed = set(re.findall(r":\s*([\w/.-]+\.md)\s*$|^\s*-\s*([\w/.-]+\.md)\s*$", nav, flags=re.M))
    listed = {a or b for a, b in listed}
    pages = sorted(p.relative_to(ROOT / "docs").as_posix() for p in (ROOT / "docs").rglob("*.md")
                   if "data" not in p.relative_to(ROOT / "docs").parts)
    missing = [p for p in pages if p not in listed]
    assert missing == [], "add to mkdocs.yml's nav: " + ", ".join(missing)
