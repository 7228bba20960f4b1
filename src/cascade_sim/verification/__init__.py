"""``cascade-sim verify`` and ``cs.verify``: the verification and validation report a user regenerates.

:func:`verify` (``cs.verify``) runs the registered cases (:data:`CASES`; each one computes our numbers
through the public API and compares them with published or closed-form references,
:mod:`cascade_sim.verification.references`) and writes ``report.html`` (stands alone: figures
embedded), ``report.md`` (figures in ``figures/``) and ``report.json`` (every case, strict
JSON) into one folder.

    import cascade_sim as cs
    res = cs.verify("out/verify", quick=True)
    res.passed, res.data["summary"]
"""

from __future__ import annotations

import datetime
import os
import platform
import time
from pathlib import Path
from typing import Sequence

from ..errors import OptionError
from ..io_utils import printer
from .registry import CASES, GROUPS, Context, run_case

from .paths import MODELS, ROOT, SCENARIOS  # noqa: E402,F401  (the shipped models and scenarios)

__all__ = ["verify", "CASES", "select_cases", "load_cases"]


def load_cases() -> dict:
    """Register every case (import the ``cases_*`` modules; once) and return :data:`CASES`.

    The cases are imported on first use, not with the package, so that the command line
    (which registers ``verify``) starts without scipy or matplotlib.

    Parameters
    ----------
    (none)

    Returns
    -------
    dict
        :data:`CASES`: name -> :class:`~cascade_sim.verification.registry.Case`, in
        registration order.
    """
    from . import (cases_cascade, cases_closed, cases_flutter, cases_seed, cases_statespace,  # noqa: F401
                   cases_structure, cases_supersonic, cases_time)
    from . import registry

    return registry.CASES


def select_cases(names: Sequence[str] | None = None, quick: bool = False) -> list:
    """The cases to run, in report order: ``names`` (all of them, whatever ``quick``) or every
    case (only those marked quick when ``quick``).

    Parameters
    ----------
    names : sequence of str, optional
        Case names (:data:`CASES`); None or empty: every case.
    quick : bool
        Without ``names``: only the cases marked quick.

    Returns
    -------
    list of Case
        Ordered by the report's groups (:data:`~cascade_sim.verification.registry.GROUPS`).

    Raises
    ------
    OptionError
        For an unknown case name, listing the known ones.
    """
    cases = load_cases()
    if names:
        bad = [n for n in names if n not in cases]
        if bad:
            raise OptionError(f"--case: unknown case {bad[0]!r}; expected one of {', '.join(cases)}")
        chosen = [cases[n] for n in dict.fromkeys(names)]
    else:
        chosen = [c for c in cases.values() if c.quick or not quick]
    order = {g: i for i, g in enumerate(GROUPS)}
    return sorted(chosen, key=lambda c: order[c.group])


def _remove_previous_figures(folder: Path) -> None:
    """Remove the figures a previous report in ``folder`` listed (and only those), so that the
    new report's folder holds no stale figure."""
    import json

    try:
        old = json.loads((folder / "report.json").read_text())
        names = [f for c in old.get("cases", []) for f in c.get("figures", [])]
    except (OSError, ValueError, AttributeError):
        return
    for name in names:
        p = folder / "figures" / Path(str(name)).name
        if p.suffix == ".png" and p.is_file():
            p.unlink()


def _cpu() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def verify(out: str | os.PathLike = "out/verify", quick: bool = False, cases: Sequence[str] | None = None,
           verbose: bool = False):
    """Run the verification cases and write the report (``cascade-sim verify``).

    Parameters
    ----------
    out : path-like
        Folder of the report: ``report.html``, ``report.md``, ``report.json``, ``figures/``.
    quick : bool
        Only the fast cases (under a minute on two cores); the full report takes minutes.
    cases : sequence of str, optional
        Names of the cases to run (:data:`CASES`); default all (or all quick ones).
    verbose : bool
        Print one line per case as it finishes.

    Returns
    -------
    cascade_sim.api.Result
        ``data``: ``summary`` (counts, ``all_passed``), ``cases`` (each case's dict, as in the
        JSON), ``files``; ``passed`` is True when no case failed (a case "not available in
        this build" is not a failure, and not a pass).
    """
    import matplotlib

    matplotlib.use("Agg")
    from ..api import Result
    from ..io_utils import check_output_dir
    from . import report

    check_output_dir(out, "--out")
    if not MODELS.is_dir() or not SCENARIOS.is_dir():
        raise OptionError(f"verify: the shipped models and scenarios are not at {ROOT} (the cases read "
                          "models/ and scenarios/ of a source checkout: run from the repository, "
                          "installed with pip install -e)")
    folder = Path(out)
    chosen = select_cases(cases, quick)
    say = printer(not verbose)
    kind = "chosen with --case" if cases else "quick" if quick else "full: this takes minutes"
    say(f"cascade-sim verify: {len(chosen)} cases ({kind})")
    figdir = folder / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    _remove_previous_figures(folder)
    ctx = Context(figdir, quick)
    t0, c0 = time.perf_counter(), _cpu()
    results = []
    for i, c in enumerate(chosen, 1):
        say(f"  [{i:2d}/{len(chosen)}] {c.name:<26} ", end="", flush=True)   # progress: the case running
        r = run_case(c, ctx)
        results.append(r)
        say(f"{report.STATUS_WORD[r.status]:<13} {r.seconds:6.1f} s")
        for rem in r.remarks:
            if r.status != "pass" and rem:
                say(f"        {rem}")
    from .. import __version__

    meta = {"version": __version__, "quick": bool(quick),
            "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M"),
            "machine": f"{platform.system()} {platform.machine()}, {os.cpu_count()} CPUs",
            "seconds": time.perf_counter() - t0, "cpu_seconds": _cpu() - c0}
    files = report.write_report(folder, results, meta)
    summ = report.summary(results)
    say(f"{summ['pass']} passed, {summ['fail'] + summ['error']} failed, {summ['not available']} not available; "
        f"{meta['seconds']:.1f} s wall, {meta['cpu_seconds']:.1f} s CPU")
    for f in files:
        say(f"wrote {f}")
    data = {"summary": summ, "cases": [r.to_dict() for r in results], "files": [str(f) for f in files], **meta}
    res = Result("verify", data)
    res.data["passed"] = summ["all_passed"]
    return res

