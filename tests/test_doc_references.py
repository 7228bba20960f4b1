"""Every file path and every ``cascade_sim.*`` name the documentation quotes exists.

A reader follows them: found by hand (session 7), docs/compressible.md sent them to
``src/cascade_sim/rfa.poles.py`` (the module is ``rfa/poles.py``) and docs/operating_line.md
to ``cascade_sim.lpv.LPVMarcher`` (moved to ``cascade_sim.timedomain.lpv``).  The reference
is the repository itself: the path on disk, the name importable."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", ROOT / "docs_table_format.md", *sorted((ROOT / "docs").rglob("*.md"))]
PAGES = [p for p in PAGES if "_build" not in p.parts]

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
