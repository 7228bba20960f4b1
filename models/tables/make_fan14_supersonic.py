"""Regenerate ``fan14_supersonic.csv``: the seed's fan aerodynamics on the supersonic cascade.

The coefficients k²ℓ of :class:`cascade_sim.aero.supersonic.SupersonicCascade` for the
fan of ``models/supersonic/fan14_supersonic.toml`` (M = 1.317, s/c = 1/1.404, stagger
55°, elastic axis a = 0, mid-chord; 48 cells, image-sum tol 1e-3) on the interblade phases of
N = 12, 13 and 14 blades (36 distinct β = 2πr/N) and a k grid fine around the seed's
k = 0.495 (0.005 from 0.35 to 0.65, where the mistuned families and the p-k checks
live) and coarser outside (0.02 ... 5.5, enough for the demo's p-k sweep 0.1U ... 1.6U).

The supersonic coefficients are singular at acoustic cut-off (a square-root branch
point at each (β, k) where an upstream mode changes from cut-off to propagating; over
36 phases they fall every ~0.02 in k).  The operator refuses points within its
tolerance of one; such a grid point is moved up by 7e-4 (up to five times) and the k
actually used is what the file holds (from k = 1 on, two tries).  Where none of those passes the operator's image-sum
tol 1e-3 (points above k ≈ 1, where the far images' discretisation keeps the estimate
near 1.3e-3, and k ≥ 4, where 48 cells resolve the waves less well), the point is
computed with tol 5e-3, or 2e-2; the file's description line gives the largest estimate
in it.  Those high k serve only the demo's low-speed end of the p-k sweep.  Between grid points the table's cubic spline
smooths the branch points: the table is exact at its k, an interpolation between them.

Run from the repository root: ``PYTHONPATH=src python models/tables/make_fan14_supersonic.py``
(a few minutes on one core).  Finished k points are cached in
``$TMPDIR/fan14_supersonic_<stagger>_<axis>_<cells>.npz`` and reused by the next run; the
cache's name does not record the operator's version or tol, so delete it after changing
the operator (``tests/test_supersonic_fan.py`` checks the table at k ≈ 0.495 only).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from cascade_sim.aero.supersonic import SupersonicCascade
from cascade_sim.aero.table import AeroTable
from cascade_sim.errors import AeroError

GAP_CHORD, STAGGER, MACH, AXIS, N_PANELS = 1 / 1.404, 55.0, 1.317, 0.0, 48
SHIFT, TRIES = 7e-4, 5
LOOSE_TOLS = (5e-3, 2e-2)   # accepted, in turn, where no shifted k meets the operator's 1e-3


def k_grid() -> np.ndarray:
    """Nominal k points (before shifts off the resonances)."""
    return np.unique(np.round(np.concatenate([
        [0.02, 0.035], np.arange(0.05, 0.35, 0.02), np.arange(0.35, 0.65 + 1e-9, 0.005),
        np.arange(0.70, 2.0, 0.1), np.arange(2.0, 5.5 + 1e-9, 0.5)]), 6))


def beta_grid_deg() -> np.ndarray:
    """The interblade phases (degrees) of 12, 13 and 14 blades, each once."""
    b = np.concatenate([360.0 * np.arange(n) / n for n in (12, 13, 14)])
    return np.unique(np.round(b, 9))


def _point(src: SupersonicCascade, beta: np.ndarray, k0: float, quiet: bool):
    """(k, Q (n_beta, 2, 3), estimate) at k0 or the first k0 + i·SHIFT the operator accepts."""
    tries = TRIES if k0 < 1.0 else 2
    for tol in (src.tol,) + LOOSE_TOLS:
        op = src if tol == src.tol else SupersonicCascade(GAP_CHORD, STAGGER, MACH, elastic_axis=AXIS,
                                                          n_panels=N_PANELS, tol=tol)
        for i in range(tries if tol == src.tol else TRIES):
            k = round(k0 + i * SHIFT, 6)
            try:
                q = op.k2l(beta, [k])[:, 0]
                return k, q, float(op.error_estimate.max())
            except AeroError as e:
                if not quiet:
                    print(f"  k = {k:g} (tol {tol:g}): {str(e)[:90]}... moved", file=sys.stderr)
    raise AeroError(f"no k within {TRIES * SHIFT:g} above {k0:g} is accepted by the operator")


def make(path: Path, quiet: bool = False) -> AeroTable:
    src = SupersonicCascade(GAP_CHORD, STAGGER, MACH, elastic_axis=AXIS, n_panels=N_PANELS)
    beta_deg = beta_grid_deg()
    beta = np.radians(beta_deg)
    ks, rows, worst = [], [], 0.0
    t0 = time.time()
    cache = Path(tempfile.gettempdir()) / f"fan14_supersonic_{STAGGER:g}_{AXIS:g}_{N_PANELS}.npz"
    done = dict(np.load(cache)) if cache.exists() else {}     # k0 -> [k, q...] of an earlier run
    for k0 in k_grid():
        key = f"{k0:.6f}"
        if key in done:
            k, q, est = float(done[key][0].real), done[key][1:-1].reshape(beta.size, 2, 3), float(done[key][-1].real)
        else:
            k, q, est = _point(src, beta, float(k0), quiet)
            done[key] = np.concatenate([[k], q.ravel(), [est]])
            np.savez(cache, **done)
        ks.append(k)
        rows.append(q)
        worst = max(worst, est)
        if not quiet:
            print(f"k = {k:.6f} done ({time.time() - t0:.0f} s, image-sum estimate {est:.1e})",
                  file=sys.stderr)
    data = np.stack(rows, axis=1)
    table = AeroTable(beta_deg, np.array(ks), data, elastic_axis=AXIS, gust_reference="midchord",
                      convention="k2l", source=str(path), degrees=True,
                      description=(f"supersonic flat-plate cascade M={MACH} s/c={GAP_CHORD:.6f} "
                                   f"stagger {STAGGER:g} deg a={AXIS:+g}, {N_PANELS} cells, image-sum "
                                   f"estimate <= {worst:.1e}; see make_fan14_supersonic.py"))
    table.to_csv(path)
    return table


if __name__ == "__main__":
    make(Path(__file__).with_name("fan14_supersonic.csv"))
