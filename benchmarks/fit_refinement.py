"""Benchmark: the cost of refining an operator's fit grid at its acoustic cut-ons (issue 22).

models/supersonic/fan14_supersonic.toml (the seed's fan on the supersonic cascade operator, no
table) fitted by ``fit_rotor_aero(method="auto")`` (the complex poles) twice per repeat, in
interleaved repeats on one core (OPENBLAS_NUM_THREADS=1):

* ``uniform``: the operator's grid_refinement switched off on the instance (the default grid
  of 41 + 8 motion and 61 + 8 gust points, what main fitted before the refinement);
* ``refined``: the default, the grid refined at every cut-on of every wave
  (:func:`cascade_sim.fitrefine.refine_grid`, the operator's geometric offsets).

Each fit's process CPU time is split into the operator's own evaluations (the time inside
``SupersonicCascade.k2l``, wrapped on the instance) and the rest (the fit: order search, AAA,
vector fitting, continuation), with the points evaluated and the states.  A fresh source per
fit (no cached coefficients), the fit cache bypassed (``cache=False``).  Printed as a Markdown
table of medians and the ratios refined / uniform, then a line of name=value pairs.

Run: ``PYTHONPATH=src .venv/bin/python benchmarks/fit_refinement.py [repeats]`` (one repeat
~3-5 min CPU).
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from cascade_sim import statespace as ss  # noqa: E402
from cascade_sim.aero import make_source  # noqa: E402
from cascade_sim.config import load_model  # noqa: E402
from cascade_sim.rotor import Rotor  # noqa: E402

MODEL = Path(__file__).resolve().parents[1] / "models" / "supersonic" / "fan14_supersonic.toml"


def _one(rotor, model, refined: bool) -> dict:
    src = make_source(model)
    if not refined:
        src.grid_refinement = None              # the uniform grid (fitrefine.refinement_offsets)
    spent = {"cpu": 0.0, "calls": 0, "points": 0}
    inner = src.k2l

    def k2l(beta, k):
        c = time.process_time()
        try:
            return inner(beta, k)
        finally:
            spent["cpu"] += time.process_time() - c
            spent["calls"] += 1
            spent["points"] += int(np.size(k))

    src.k2l = k2l
    c0 = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = ss.fit_rotor_aero(rotor, src, method="auto", cache=False)
    total = time.process_time() - c0
    return {"total": total, "operator": spent["cpu"], "fit": total - spent["cpu"], "points": spent["points"],
            "motion": fit.motion_grid.k_source.size, "gust": fit.gust_grid.k_source.size,
            "dropped": len(fit.motion_grid.dropped) + len(fit.gust_grid.dropped), "lags": fit.n_lag_states,
            "err": max(fit.motion.wave_error.max(), fit.gust.wave_error.max())}


def main(repeats: int = 1) -> None:
    model = load_model(MODEL)
    rotor = Rotor.from_model(model)
    runs = {"uniform": [], "refined": []}
    for _ in range(repeats):                   # interleaved: uniform, refined, uniform, ...
        for name in runs:
            runs[name].append(_one(rotor, model, name == "refined"))
    med = {n: {key: float(np.median([r[key] for r in rs])) for key in rs[0]} for n, rs in runs.items()}
    print(f"# fan14_supersonic: the fit on the uniform and the refined grid (median of {repeats} interleaved "
          "repeats, 1 thread, process CPU s)\n")
    print("| grid | fit total (CPU s) | operator (CPU s) | rest of the fit (CPU s) | operator points | motion / gust "
          "points | refused | lag states/blade | worst wave error (its points) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for n, m in med.items():
        print(f"| {n} | {m['total']:.1f} | {m['operator']:.1f} | {m['fit']:.1f} | {m['points']:.0f} | "
              f"{m['motion']:.0f} / {m['gust']:.0f} | {m['dropped']:.0f} | {m['lags']:.0f} | {m['err']:.4f} |")
    u, r = med["uniform"], med["refined"]
    print(f"\nratio refined / uniform: total {r['total'] / u['total']:.2f}, operator {r['operator'] / u['operator']:.2f}, "
          f"rest {r['fit'] / u['fit']:.2f}")
    print(f"fit_refined_over_uniform={r['total'] / u['total']:.3g} operator_refined_over_uniform="
          f"{r['operator'] / u['operator']:.3g} rest_refined_over_uniform={r['fit'] / u['fit']:.3g} "
          f"lags_refined={r['lags']:.0f} lags_uniform={u['lags']:.0f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1)
