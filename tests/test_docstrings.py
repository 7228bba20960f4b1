"""Numpydoc on the public API (issue 21, as python-control's docstring test): every public
function and class of ``cs.*`` and of each sub-package's ``__all__`` has a summary, a
``Parameters`` section naming every parameter of its signature and a ``Returns`` section
(classes: ``Parameters`` or ``Attributes``).

Every name is checked, none exempt (57 of 112 names lacked them when the test was written;
the gap list it then carried is empty since issue 21's last step).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

import cascade_sim as cs

def _sections(doc: str) -> set[str]:
    lines = inspect.cleandoc(doc).splitlines()
    return {a.strip() for a, b in zip(lines, lines[1:]) if b.strip() and set(b.strip()) == {"-"}
            and len(b.strip()) == len(a.strip())}


def _problem(obj) -> str | None:
    """What the docstring of ``obj`` lacks, or None."""
    doc = obj.__doc__ or ""
    if not doc.strip():
        return "no docstring"
    sections = _sections(doc)
    if inspect.isclass(obj):
        return None if sections & {"Parameters", "Attributes"} else "no Parameters/Attributes section"
    if not {"Parameters", "Returns"} <= sections:
        return f"sections {sorted(sections)}, expected Parameters and Returns"
    text = inspect.cleandoc(doc).split("Parameters\n----------", 1)[1].split("Returns\n-------", 1)[0]
    for p in inspect.signature(obj).parameters:
        if not re.search(rf"(^|[ ,*]){re.escape(p.lstrip('*'))}\b", text, re.M):
            return f"parameter {p} not documented"
    return _order_problem(obj, text)


def _order_problem(obj, text: str) -> str | None:
    """The entries of ``Parameters`` in the signature's order (numpydoc; ``cs.fit`` listed
    ``tol`` second, the signature has it last; found by hand, session 7).  An entry naming
    several parameters (``starts, seed, method : ...``) takes the place of each."""
    heads = [line for line in text.splitlines() if line.strip() and not line[0].isspace()]
    entry: dict[str, int] = {}
    for i, head in enumerate(heads):
        for n in re.split(r"[ ,]+", head.split(" : ")[0].strip()):
            entry.setdefault(n.lstrip("*"), i)
    sig = [p.lstrip("*") for p in inspect.signature(obj).parameters]
    for a, b in zip(sig, sig[1:]):
        if a in entry and b in entry and entry[b] < entry[a]:
            return f"parameter {b} documented before {a} (the signature's order is {sig})"
    return None


def _public() -> dict[str, object]:
    names: dict[str, object] = {}
    seen: set[int] = set()
    packages = ["cascade_sim"] + sorted(m.name for m in pkgutil.iter_modules(cs.__path__, "cascade_sim.") if m.ispkg)
    for pkg in packages:
        mod = importlib.import_module(pkg)
        for n in getattr(mod, "__all__", []):
            obj = getattr(mod, n)
            if callable(obj) and id(obj) not in seen and not isinstance(obj, type(importlib)):
                seen.add(id(obj))
                names[f"{pkg}.{n}"] = obj
    return names


PUBLIC = _public()


def test_the_check_sees_a_missing_parameter():
    def f(a, b):
        """Summary.

        Parameters
        ----------
        a : int

        Returns
        -------
        int
        """

    assert _problem(f) == "parameter b not documented"


def test_the_check_sees_parameters_out_of_order():
    def f(a, b, c):
        """Summary.

        Parameters
        ----------
        a, b : int
        c : float
            Text.

        Returns
        -------
        int
        """

    def g(a, b, c):
        """Summary.

        Parameters
        ----------
        a : int
        c : float
        b : int

        Returns
        -------
        int
        """

    assert _problem(f) is None
    assert _problem(g) == "parameter c documented before b (the signature's order is ['a', 'b', 'c'])"


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_public_names_have_numpydoc(name):
    problem = _problem(PUBLIC[name])
    assert problem is None, f"{name}: {problem}"


def test_every_sub_package_is_seen():
    # the check covers cs.* and each sub-package's __all__ (a sub-package missed by the
    # discovery would be checked by nothing)
    pkgs = {n.rsplit(".", 1)[0] for n in PUBLIC}
    assert {"cascade_sim", "cascade_sim.assembly", "cascade_sim.mistuning", "cascade_sim.structure",
            "cascade_sim.fmu", "cascade_sim.rfa", "cascade_sim.aero"} <= pkgs, sorted(pkgs)
