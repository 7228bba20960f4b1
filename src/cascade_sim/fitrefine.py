"""The cut-on refinement of a fit grid: points graded towards an operator's branch points.

A compressible operator's coefficients have square-root branch points at the acoustic cut-ons,
a different k for every interblade phase β (``source.branch_points(beta, k_max)``: the subsonic
and supersonic cascades in closed form, a strip source per station).  The uniform default grid
(spacing h = k_max/(n − 1)) does not resolve them, and a pole may come no closer to the axis
than a quarter of the local spacing (:data:`cascade_sim.rfa.poles.RESOLVE`), so no fit follows
a cut-on between two such points.  A source that asks for it (``grid_refinement``,
:func:`refinement_offsets`) gets, at every branch point k_c ≤ k_max of every wave, the points

    k_c ± d·h,   h = k_max/(REFINE_BASE_POINTS − 1) = k_max/40          (:func:`refine_grid`)

inside (0, k_max), each at least REFINE_MIN_GAP·h·(min d / REFINE_OFFSETS[0]) from every
other point: a strip source d in :data:`REFINE_OFFSETS` (0.03, 0.12, 0.4); the supersonic
and subsonic cascades the geometric offsets d_j = 0.4·h/2^j, j = 0 … 7 (0.4 h down to h/320,
:func:`geometric_offsets`).  h is the default motion grid's spacing whatever the grid's own n,
so the gust grid (``refine_step``) shares the motion grid's refinement points.

Why graded: a rational function follows √(k − k_c) only on points graded towards k_c (each
interval a fixed fraction of its distance from k_c: Newman's rational approximation of |x|,
Michigan Math. J. 11, 1964; the exponentially clustered poles of Gopal & Trefethen, SIAM J.
Numer. Anal. 57, 2019); with 0.03 … 0.4 h only, fan14_supersonic's fit missed 1 % between its
points (1.9 %), and on the closed form of tests/test_fit_refinement.py 6 halvings leave 1.5 %,
8 meet 1 %.  Only the complex-pole family refines (the real-root families keep the uniform
grid bit for bit: :func:`cascade_sim.fitdata.fit_grid` with ``beta``); the subsonic cascade
asks since compressor24_m07's fit missed 1 % between its uniform points by up to 22 %
(``docs/compressible.md``).  The innermost points lie where an operator may
refuse them; how they are asked is :mod:`cascade_sim.fitrefusals`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .errors import FitError

#: refinement offsets at a branch point k_c, in units of the default grid's spacing h: points
#: at k_c ± d·h (measured on fan_blade_beam's 3-station cut at M 0.42/0.56/0.75: see
#: tests/test_poles_strip.py); a strip source's refinement (``grid_refinement = "strip"``)
REFINE_OFFSETS = (0.03, 0.12, 0.4)
#: a section operator's refinement (``grid_refinement = "geometric"``, the supersonic and subsonic cascades):
#: offsets halving from 0.4·h (:func:`geometric_offsets`), the points graded towards k_c as a
#: rational approximation of √(k − k_c) needs them (module docstring)
GEOMETRIC_TOP, GEOMETRIC_RATIO, GEOMETRIC_COUNT = 0.4, 0.5, 8
#: h of the refinement is k_max/(REFINE_BASE_POINTS − 1), the default motion grid's spacing,
#: whatever the grid's own n (so the motion and gust grids share their refinement points)
REFINE_BASE_POINTS = 41
#: refinement points closer than this (× h, scaled by the smallest offset / REFINE_OFFSETS[0]) to
#: another point are not added
REFINE_MIN_GAP = 0.02
#: the ways a source asks its grid to be refined (``source.grid_refinement``)
REFINEMENTS = ("strip", "geometric")


def geometric_offsets(top: float = GEOMETRIC_TOP, ratio: float = GEOMETRIC_RATIO,
                      count: int = GEOMETRIC_COUNT) -> tuple[float, ...]:
    """Offsets d_j = top·ratio^j, j = 0 … count − 1 (× h), largest first.

    Parameters
    ----------
    top : float
        The largest offset, × h.
    ratio : float
        In (0, 1).
    count : int
        Number of offsets per side.

    Returns
    -------
    tuple of float
    """
    if not (0 < ratio < 1 and top > 0 and int(count) == count and count >= 1):
        raise FitError(f"geometric offsets need top > 0, 0 < ratio < 1 and count >= 1, got "
                       f"{top!r}, {ratio!r}, {count!r}")
    return tuple(float(top * ratio ** j) for j in range(int(count)))


def refinement_offsets(source) -> tuple[float, ...] | None:
    """The offsets (× h) at which a complex-pole fit refines the source's grid at its branch
    points, or None (no refinement: a source without ``branch_points`` or without
    ``grid_refinement``, a table).

    Parameters
    ----------
    source : AeroSource
        ``grid_refinement``: "strip" (:data:`REFINE_OFFSETS`), "geometric"
        (:func:`geometric_offsets`) or None.

    Returns
    -------
    tuple of float or None
    """
    kind = getattr(source, "grid_refinement", None)
    if kind is None or not hasattr(source, "branch_points"):
        return None
    if kind not in REFINEMENTS:
        raise FitError(f"{type(source).__name__}.grid_refinement = {kind!r}: expected one of {REFINEMENTS} or None")
    return REFINE_OFFSETS if kind == "strip" else geometric_offsets()


def refine_grid(k: NDArray, source, beta: NDArray, k_max: float, h: float,
                offsets: tuple[float, ...] = REFINE_OFFSETS) -> NDArray[np.float64]:
    """The grid k with points at every branch point k_c ≤ k_max of every β of the source
    (``source.branch_points(beta, k_max)``): k_c ± d·h, d in ``offsets``, inside
    (0, k_max) and at least :data:`REFINE_MIN_GAP`·h from every other point.

    Parameters
    ----------
    k : ndarray
        The base grid (increasing).
    source : AeroSource
        Without ``branch_points``: k is returned as it is.
    beta : ndarray
        The rotor's interblade phases (radians).
    k_max, h : float
        The grid's upper end and its base spacing.
    offsets : tuple of float
        d, × h (default :data:`REFINE_OFFSETS`; :func:`refinement_offsets` gives the source's).

    Returns
    -------
    ndarray
        The refined grid (increasing).
    """
    bp = getattr(source, "branch_points", None)
    if bp is None:
        return k
    kc = np.unique(np.concatenate([np.asarray(x, float) for x in bp(beta, k_max)] + [np.zeros(0)]))
    if kc.size == 0:
        return k
    cand = np.concatenate([kc + sg * d * h for d in offsets for sg in (-1.0, 1.0)])
    gap = REFINE_MIN_GAP * h * (min(offsets) / REFINE_OFFSETS[0])
    base = np.asarray(k, float)
    cand = np.sort(cand[(cand > 0) & (cand < k_max)])
    cand = cand[np.min(np.abs(cand[:, None] - base[None, :]), axis=1) >= gap]   # away from the base grid
    keep = []            # sorted sweep: a candidate's nearest accepted one is the last accepted
    for c in cand:
        if not keep or c - keep[-1] >= gap:
            keep.append(c)
    return np.unique(np.concatenate([base, np.asarray(keep, float)]))
