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

Cut-on refinement (issue 22: the fan's time-domain model fitted from this table).  For each
of the 14 travelling waves of the 14-blade fan, every acoustic cut-on k_c ≤ K_REFINE (the
double roots of the upstream modes' dispersion relation, :func:`cut_on_k`: 21 in k ≤ 2)
gets points at k_c ± d, d in REFINE_OFFSETS (0.5e-3 ... 3.5e-3: the coefficients turn by
up to a third of their largest value within 1e-3 of a cut-on, like the square root of the
distance to it), and the k above 0.65 up to K_REFINE are every 0.02 (the fit's range; the
gust column turns with k there).  A refinement point the operator refuses (within its
tolerance of a cut-on of any of the 36 phases, or an image sum short of 1e-3) is moved
away from its k_c by up to REFINE_TRIES × 2e-4 (a uniform point either way), with the
operator's tol 1e-3 and then the base grid's LOOSE_TOLS, and dropped if none passes; the 12- and
13-blade phases' cut-ons are not refined (their frequency-domain use is the spline's).
The points at ±0.5e-3 (STRICT_OFFSET) are kept only where the image-sum estimate is within
the operator's own tol 1e-3: with those the loose tols accept as well, the fit of the
table missed 1 % (wave 3: 1.1 % at k = 0.3045) with 24 poles.  Measured with the 14-blade phases on a finer check grid: the cubic spline of the
coarse table was off by up to 83 % of max |Q| near the cut-ons.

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
K_REFINE = 2.0                                  # the fan14 fit's k_max (statespace.default_k_max)
REFINE_OFFSETS = (5e-4, 1e-3, 2e-3, 3.5e-3)     # points at k_c ± d around each cut-on
STRICT_OFFSET = 5e-4     # points this close are kept only at the operator's own image-sum tol
REFINE_STEP, REFINE_TRIES = 2e-4, 2
N_FAN = 14
LOOSE_TOLS = (5e-3, 2e-2)   # accepted, in turn, where no shifted k meets the operator's 1e-3


def k_grid() -> np.ndarray:
    """Nominal k points (before shifts off the resonances)."""
    return np.unique(np.round(np.concatenate([
        [0.02, 0.035], np.arange(0.05, 0.35, 0.02), np.arange(0.35, 0.65 + 1e-9, 0.005),
        np.arange(0.70, 2.0, 0.1), np.arange(2.0, 5.5 + 1e-9, 0.5)]), 6))


def cut_on_k(beta: float, k_max: float = K_REFINE, modes: int = 8) -> list[float]:
    """Reduced frequencies 0 < k ≤ k_max of the acoustic cut-ons of the wave β (radians).

    The upstream mode m (σ = β + 2πm) is at cut-off where the discriminant of its quadratic
    in α vanishes (:func:`cascade_sim.aero.supersonic.cutoff_discriminant`):
    (σ d_x/h² + M²k)² − A(σ²/h² − M²k²) = 0, A = 1 + (d_x/h)² − M², a quadratic in k."""
    s = 2.0 * GAP_CHORD
    xi = np.radians(STAGGER)
    dx, h = s * np.sin(xi), s * np.cos(xi)
    A, M2 = 1.0 + (dx / h) ** 2 - MACH ** 2, MACH ** 2
    out = []
    for m in range(-modes, modes + 1):
        sig = beta + 2.0 * np.pi * m
        roots = np.roots([M2 * M2 + A * M2, 2.0 * sig * dx / h ** 2 * M2, (sig * dx / h ** 2) ** 2 - A * sig ** 2 / h ** 2])
        out += [float(r.real) for r in roots if abs(r.imag) < 1e-12 and 1e-9 < r.real <= k_max]
    return sorted(out)


def refine_grid() -> list[tuple[float, float]]:
    """(k, direction, strict) of the cut-on refinement points (module docstring); direction ±1
    is the way a refused point moves (away from its cut-on), 0 for the uniform points; strict:
    kept only at the operator's own image-sum tol (the STRICT_OFFSET points)."""
    pts = [(round(float(k), 6), 0.0, False) for k in np.arange(0.66, K_REFINE + 1e-9, 0.02)]
    for n in range(N_FAN):
        for kc in cut_on_k(2.0 * np.pi * n / N_FAN):
            pts += [(round(kc + sg * d, 6), sg, d <= STRICT_OFFSET) for d in REFINE_OFFSETS for sg in (-1.0, 1.0)]
    return sorted(set(pts))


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


def _refine_point(src: SupersonicCascade, beta: np.ndarray, k0: float, sign: float, quiet: bool):
    """(k, Q, estimate) at k0 or the first k0 + i·sign·REFINE_STEP (i < REFINE_TRIES; a
    uniform point, sign 0: k0 ± i·REFINE_STEP) the operator accepts, with its image-sum tol
    or, in turn, LOOSE_TOLS (as the base grid's points); None if none passes."""
    steps = [i * sign * REFINE_STEP for i in range(REFINE_TRIES)] if sign else \
        [0.0] + [s_ * i * REFINE_STEP for i in range(1, REFINE_TRIES) for s_ in (1.0, -1.0)]
    for tol in (src.tol,) + LOOSE_TOLS:
        op = src if tol == src.tol else SupersonicCascade(GAP_CHORD, STAGGER, MACH, elastic_axis=AXIS,
                                                          n_panels=N_PANELS, tol=tol)
        for dk in steps:
            k = round(k0 + dk, 6)
            try:
                q = op.k2l(beta, [k])[:, 0]
                return k, q, float(op.error_estimate.max())
            except AeroError as e:
                if not quiet:
                    print(f"  refine k = {k:g} (tol {tol:g}): {str(e)[:80]}...", file=sys.stderr)
    return None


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
    for k0, sign, strict in refine_grid():
        if np.min(np.abs(np.array(ks) - k0)) < 2.5e-4:
            continue                                       # a point of the base grid is there
        key = f"r{k0:.6f}"
        if key in done:                                    # size 1: refused
            got = None if done[key].size == 1 else (float(done[key][0].real), done[key][1:-1].reshape(beta.size, 2, 3),
                                                    float(done[key][-1].real))
        else:
            got = _refine_point(src, beta, float(k0), sign, quiet)
            done[key] = np.zeros(1) if got is None else np.concatenate([[got[0]], got[1].ravel(), [got[2]]])
            np.savez(cache, **done)
        if got is None or np.min(np.abs(np.array(ks) - got[0])) < 1e-4 or (strict and got[2] > src.tol):
            continue
        ks.append(got[0])
        rows.append(got[1])
        worst = max(worst, got[2])
        if not quiet:
            print(f"refine k = {got[0]:.6f} done ({time.time() - t0:.0f} s)", file=sys.stderr)
    order = np.argsort(ks)
    ks = [ks[i] for i in order]
    rows = [rows[i] for i in order]
    data = np.stack(rows, axis=1)
    table = AeroTable(beta_deg, np.array(ks), data, elastic_axis=AXIS, gust_reference="midchord",
                      convention="k2l", source=str(path), degrees=True, mach=MACH,
                      gap_chord=GAP_CHORD, stagger=STAGGER,
                      description=(f"supersonic flat-plate cascade M={MACH} s/c={GAP_CHORD:.6f} "
                                   f"stagger {STAGGER:g} deg a={AXIS:+g}, {N_PANELS} cells, image-sum "
                                   f"estimate <= {worst:.1e}; see make_fan14_supersonic.py"))
    table.to_csv(path)
    return table


if __name__ == "__main__":
    make(Path(__file__).with_name("fan14_supersonic.csv"))
