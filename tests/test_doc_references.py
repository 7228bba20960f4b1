"""Every file path and every ``cascade_sim.*`` name the documentation quotes exists.

A reader follows them: found by hand (session 7), docs/compressible.md sent them to
``src/cascade_sim/rfa.poles.py`` (the module is ``rfa/poles.py``) and docs/operating_line.md
to ``cascade_sim.lpv.LPVMarcher`` (moved to ``cascade_sim.timedomain.lpv``).  The reference
is the repository itself: the path on disk, the name importable."""

from __future__ import annotations

import importlib
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: what ``make docs`` writes under docs/ (docs/conf.py: ``_generated``; Sphinx: ``_build``)
BUILT = ("_build", "_generated")


def doc_pages(root: Path) -> list[Path]:
    """The documentation's source pages under ``root``: the README, the table format page and
    every ``docs/**/*.md`` except what ``make docs`` writes (:data:`BUILT`).  A built page must
    not be a test parameter: docs/_generated/readme.md (the README copied by docs/conf.py) is
    there only once ``make docs`` ran, so the suite collected one test more in a checkout that
    had built the docs than in a fresh clone (CI runs ``make test`` before ``make docs``)."""
    docs = sorted(p for p in (root / "docs").rglob("*.md")
                  if not any(b in p.relative_to(root / "docs").parts for b in BUILT))
    return [root / "README.md", root / "docs_table_format.md", *docs]


PAGES = doc_pages(ROOT)

#: a quoted repository path: `src/...`, `tests/x.py::test_y`, `benchmarks/...`, ...
_PATH = re.compile(r"`((?:src|tests|benchmarks|models|scenarios|tools|examples)/[^`\s]*)`")
#: a quoted dotted name of the package: `cascade_sim.timedomain.lpv.LPVMarcher`
_NAME = re.compile(r"`(cascade_sim(?:\.[A-Za-z_]\w*)+)")


def _resolves(name: str) -> bool:
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_quoted_paths_and_names_exist(page):
    text = page.read_text()
    missing = []
    for m in _PATH.finditer(text):
        path = re.split(r"::|:(?=[A-Za-z_])", m.group(1))[0].rstrip(".,;")
        if not any(c in path for c in "*<>{}[") and not (ROOT / path).exists():
            missing.append(path)
    missing += [m.group(1) for m in _NAME.finditer(text) if not _resolves(m.group(1))]
    assert not missing, missing


def test_design_module_table_names_every_module():
    """docs/design.md's module table is where a reader looks a module up: its ``rfa/`` row
    named four families without ``poles`` (the compressible one, ``auto``'s fallback) and
    its ``timedomain/`` row had no blade loss, surge or LPV march (session 7).  Every
    top-level module and sub-package has a row, and the rows that list their modules
    (:data:`ENUMERATED`) name every one."""
    text = (ROOT / "docs" / "design.md").read_text()
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    pkg = ROOT / "src" / "cascade_sim"
    missing = [p.name for p in sorted(pkg.glob("*.py")) if p.name != "__init__.py"
               and not any(f"`{p.name}`" in r for r in rows)]
    missing += [f"{d.name}/" for d in sorted(pkg.iterdir()) if (d / "__init__.py").exists()
                and not any(f"`{d.name}/`" in r for r in rows)]
    for sub in ENUMERATED:
        row = next(r for r in rows if r.startswith(f"| `{sub}/`"))
        missing += [f"{sub}/{p.name}" for p in sorted((pkg / sub).glob("*.py"))
                    if not p.name.startswith("__") and f"`{p.stem}`" not in row]
    assert not missing, missing


#: the sub-packages whose design.md row lists its modules by name
ENUMERATED = ("cli", "api", "stability", "timedomain", "rfa", "plots")


def test_doc_pages_leave_out_what_make_docs_builds(tmp_path):
    """The collection must not depend on whether ``make docs`` ran: a tree with a source page
    and the two build outputs (docs/_generated/readme.md as docs/conf.py writes it, a page in
    docs/_build) gives the source pages only, and the same list before and after the build."""
    for rel in ("README.md", "docs_table_format.md", "docs/design.md", "docs/reference/cli.md"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("x")
    before = doc_pages(tmp_path)
    for rel in ("docs/_generated/readme.md", "docs/_build/html/_sources/x.md"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("x")
    after = doc_pages(tmp_path)
    assert after == before
    assert [str(p.relative_to(tmp_path)) for p in after] == [
        "README.md", "docs_table_format.md", "docs/design.md", "docs/reference/cli.md"]


def test_doc_pages_are_tracked_files():
    """Every page the test is parametrised over is a file under version control (``git
    ls-files``), so a fresh clone collects the same tests as a working copy with build output
    (docs/_generated/, docs/_build/, out/ from ``make docs`` and ``make demo``)."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout: the tracked files are unknown")
    tracked = set(subprocess.run(["git", "ls-files", "-z", "--", "*.md"], cwd=ROOT, check=True,
                                 capture_output=True, text=True).stdout.split("\0"))
    untracked = [str(p.relative_to(ROOT)) for p in PAGES if str(p.relative_to(ROOT)) not in tracked]
    assert not untracked, untracked
