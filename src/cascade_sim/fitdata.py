"""The data a rotor's rational fit is made on: the k grids, the steady limit, the valid range.

A rational fit (:mod:`cascade_sim.rfa`) is only as good as the reduced frequencies it
sees.  A built-in operator (Theodorsen, the flat-plate cascade) can be evaluated at any
k ≥ 0; the user's own table (CFD, a linearised code) covers [k_lo, k_hi] only, usually
without k = 0.  The rules, one place for all of them:

* **Grid.**  A source with a finite range (:meth:`AeroSource.k_range`) is fitted on its
  own k points (an :class:`~cascade_sim.aero.table.AeroTable`'s grid), never beyond
  them: a requested or defaulted k_max above k_hi is cut to k_hi (with a
  :class:`~cascade_sim.errors.FitWarning` when the caller asked for it explicitly).  A
  built-in source keeps the default grid of :func:`default_k_grid`.
* **Steady limit (k → 0).**  A source that has k = 0 (built-in operators; a ``k2l`` table
  with a k = 0 row; a table completed by the ``[aero]`` steady keys) gives Q(0) itself
  and the fit is exact there.  Otherwise (``steady="auto"``, the default) Q(0) is the
  rational function's own continuation: a first fit on the data alone (A0 free) gives
  Q(0), the plunge columns are then set to exactly zero there — a steady plunge of a thin
  blade changes no incidence, so it makes no steady force, for an airfoil and for a
  cascade at every β (linearised theory) — and the fit is made again, exact at that
  anchor (the complex-pole family takes Q(0) from the AAA interpolant of the lowest points
  across p = 0 instead of a first fit, :mod:`cascade_sim.rfa.continuation`; with noise it
  makes the first fit too).  ``steady="free"`` keeps the first fit (A0 free everywhere);
  ``steady="extrapolate"`` anchors Q(0) on a polynomial trend of the lowest
  :data:`N_TREND` points of each influence coefficient L_r (real operators, eq.20):
  Re L_r(k) ≈ c₀ + c₁k + c₂k², L_r(0) = c₀.  That trend misses the k² ln k terms of the
  wake (Theodorsen: Re Q_hh ≈ −2k²(ln k + …)): from k = 0.05 it puts Q_hh(0) at 0.0098
  instead of 0, and a plunge-ramp (Wagner) response then drifts by 10 % at s = 19, while
  "auto" stays within 2e-4.  :attr:`RotorFit.steady_vs_trend` reports the distance of
  the model's k = 0 value from that trend (relative to max |Q|) for every choice.
* **Branch points (complex-pole fits of a compressible operator).**  A compressible
  operator's coefficients have square-root branch points at the acoustic cut-ons, a
  different k for every β (``source.branch_points(beta, k_max)``: the subsonic and
  supersonic cascades in closed form, a strip source per station).  The uniform default
  grid (spacing h = k_max/(n − 1)) does not resolve them, and a pole may come no closer to
  the axis than a quarter of the local spacing (:data:`cascade_sim.rfa.poles.RESOLVE`), so
  no fit follows a cut-on between two such points.  With ``beta`` given (the complex-pole
  family; the real-root families keep the uniform grid bit for bit) and a source that asks
  for it (``grid_refinement``, :func:`refinement_offsets`), every branch point k_c of every
  wave gets points k_c ± d·h, h = k_max/40 (:func:`refine_grid`): a strip source d in
  :data:`REFINE_OFFSETS`; the supersonic cascade d = 0.4/2^j, j = 0 … 7 (0.4 h down to
  h/320: :func:`geometric_offsets`).  A rational function follows √(k − k_c) only on points
  graded towards k_c (each interval a fixed fraction of its distance from k_c: Newman's
  rational approximation of |x|, Michigan Math. J. 11, 1964; the exponentially clustered poles
  of Gopal & Trefethen, SIAM J. Numer. Anal. 57, 2019); with 0.03 … 0.4 h only,
  fan14_supersonic's fit missed 1 % between its points (1.9 %), and on the closed form of
  tests/test_fit_refinement.py 6 halvings leave 1.5 %, 8 meet 1 %.  The innermost points lie where the operator may refuse them (the
  supersonic cascade within ~2e-4 … 1.3e-3 of a cut-on): they are asked one by one, from the
  outermost inwards on each side, not inside a refused one, the refusal's edge found by
  :data:`BISECT_STEPS` bisections; a refused refinement point is dropped and listed and,
  being expected, does not count towards the limit on refused points (:func:`evaluate_on_grid`).
  The gust grid takes the motion grid's h (``refine_step``): the two share their refinement
  points.  The subsonic cascade does not ask (``docs/compressible.md``).
* **An operator without a steady solution at some β.**  A source with ``steady_singular``
  (the supersonic cascade: β = 0, k = 0 is the unique-incidence point, where no steady flow
  with the given upstream direction exists) is never evaluated at k = 0: its default grid
  starts at its first positive point and the k = 0 value is obtained as for a table without
  k = 0 (``steady``: "continued" by default, the rational continuation of the data with
  zero steady plunge force).  Points the operator refuses (an :class:`AeroError`: an
  unconverged image sum near the unique-incidence point or a cut-on) are left out of the
  grid and listed (:attr:`FitGrid.dropped`, the fit's report), never filled in.  An operator
  that solves its waves independently (the supersonic cascade's ``k2l_masked``) refuses a
  whole k for one wave's image sum; the other waves keep that k (per-wave data:
  :attr:`FitGrid.wave_valid`, the refused (wave, k) in :attr:`FitGrid.wave_dropped` and the
  report's ``k_refused_waves``), each wave pair is fitted on the k its waves hold
  (:func:`cascade_sim.rfa.poles.fit_waves`' ``valid``), and the limit on refused base points
  holds per wave (:func:`evaluate_on_grid`).
* **Valid range.**  The fit is valid for k ≤ k_hi; a model marched at velocity U and
  semi-chord b is valid for circular frequencies ω ≤ k_hi·U/b (:func:`valid_frequency`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .errors import AeroError, FitError, FitWarning

#: The ways the k = 0 value of a fit is obtained.
STEADY_CHOICES = ("auto", "extrapolate", "free")
#: Lowest data points used for the steady trend.
N_TREND = 4


@dataclass(frozen=True)
class FitGrid:
    """A reduced-frequency grid for one fit and where its k = 0 value comes from.

    Attributes
    ----------
    k : ndarray
        The grid the fit is made on (strictly increasing; starts at 0 when ``exact_k0``).
    steady : str
        ``"source"`` (Q(0) from the source), ``"table"`` / ``"keys"`` (a table's k = 0 row,
        or the ``[aero]`` steady keys), ``"continued"`` (the rational continuation of the
        data with zero steady plunge force), ``"extrapolated"`` (a k = 0 point from the trend
        of the lowest data) or ``"free"`` (no k = 0 point; A0 fitted).
    finite : bool
        Whether the source covers a finite k range only (a table).
    refined : int
        Points added at the source's branch points (:func:`refine_grid`).
    dropped : tuple of float
        Points the source refused (:func:`evaluate_on_grid`), left out of ``k``.
    refinement : tuple of float
        The points added at the branch points (``refined`` of them before any was refused):
        evaluated one by one, and a refusal among them is expected (they are graded into the
        operator's singularities), so it does not count towards :func:`evaluate_on_grid`'s limit.
    branch_points : tuple of float
        The branch points k_c the refinement is graded towards.
    refine_step : float
        The refinement's h (:func:`refine_grid`), 0 without refinement.
    branch_waves : tuple of tuple of int
        Per branch point, the waves whose branch point it is.
    wave_valid : ndarray of bool (len(k), N) or None
        Per point and wave, whether the source gave that wave there (:func:`evaluate_on_grid`
        with per-wave data); None: every wave at every point.
    wave_dropped : tuple of (int, float)
        The (wave, k) refused at the points kept for the other waves.
    """

    k: NDArray[np.float64]
    steady: str
    finite: bool = False
    refined: int = 0
    dropped: tuple = ()
    refinement: tuple = ()
    branch_points: tuple = ()
    refine_step: float = 0.0
    branch_waves: tuple = ()
    wave_valid: NDArray | None = None
    wave_dropped: tuple = ()

    @property
    def k_source(self) -> NDArray[np.float64]:
        """The k points at which the source itself is evaluated."""
        return self.k[1:] if self.steady in ("extrapolated", "continued") else self.k

    @property
    def k_data(self) -> tuple[float, float]:
        """(lowest, highest) k at which the *source* is evaluated."""
        ks = self.k_source
        return float(ks[0]), float(ks[-1])

    @property
    def exact_k0(self) -> bool:
        """Whether the fit is constrained at k = 0 (the grid starts at 0)."""
        return bool(self.k[0] == 0.0)


def default_k_grid(k_max: float, n: int = 41) -> NDArray[np.float64]:
    """A grid from 0 to k_max for a source defined at every k ≥ 0: n uniform points plus
    8 logarithmic ones in [1e-3, 0.05]·k_max (the k ln k behaviour at small k)."""
    if not (k_max > 0 and math.isfinite(k_max)):
        raise FitError(f"k_max must be a positive finite number, got {k_max!r}")
    low = np.geomspace(1e-3 * k_max, 0.05 * k_max, 8)
    return np.unique(np.concatenate([np.linspace(0.0, k_max, n), low]))


#: refinement offsets at a branch point k_c, in units of the default grid's spacing h: points
#: at k_c ± d·h (measured on fan_blade_beam's 3-station cut at M 0.42/0.56/0.75: see
#: tests/test_poles_strip.py); a strip source's refinement (``grid_refinement = "strip"``)
REFINE_OFFSETS = (0.03, 0.12, 0.4)
#: a section operator's refinement (``grid_refinement = "geometric"``, the supersonic cascade):
#: offsets halving from 0.4·h (:func:`geometric_offsets`), the points graded towards k_c as a
#: rational approximation of √(k − k_c) needs them (module docstring)
GEOMETRIC_TOP, GEOMETRIC_RATIO, GEOMETRIC_COUNT = 0.4, 0.5, 8
#: h of the refinement is k_max/(REFINE_BASE_POINTS − 1), the default motion grid's spacing,
#: whatever the grid's own n (so the motion and gust grids share their refinement points)
REFINE_BASE_POINTS = 41
#: refinement points closer than this (× h, scaled by the smallest offset / REFINE_OFFSETS[0]) to
#: another point are not added
REFINE_MIN_GAP = 0.02
#: bisection steps towards the edge of an operator's refusal next to a branch point
#: (:func:`evaluate_on_grid`)
BISECT_STEPS = 2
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


def evaluate_points(evaluate, k: NDArray) -> tuple[NDArray, NDArray, list[tuple[float, str]]]:
    """``evaluate(k)`` in one call, or point by point where the call raises :class:`AeroError`.

    An operator refuses a whole batch when one point lies at its singularity (the
    unique-incidence point, an acoustic cut-on, an image sum short of its tolerance); each
    point is then evaluated on its own and the refused ones are left out.

    Parameters
    ----------
    evaluate : callable
        k (n_k,) → data (n_k, ...).
    k : ndarray (n_k,)

    Returns
    -------
    k_ok : ndarray
        The points evaluated.
    data : ndarray
        ``evaluate`` at ``k_ok``.
    refused : list of (float, str)
        Each refused k with the first part of its message (before the first ':').
    """
    k = np.asarray(k, dtype=float)
    try:
        return k, np.asarray(evaluate(k)), []
    except AeroError as exc:
        if k.size == 1:                                     # that point itself: not asked twice
            return k[:0], np.zeros(0), [(float(k[0]), str(exc).split(":")[0])]
    keep, rows, refused = [], [], []
    for kk in k:
        try:
            rows.append(evaluate(np.array([kk]))[0])
            keep.append(kk)
        except AeroError as exc:
            refused.append((float(kk), str(exc).split(":")[0]))
    return np.asarray(keep, dtype=float), np.asarray(rows), refused


def _outer_neighbour(keep: NDArray, k: float, branch_points) -> float | None:
    """The accepted point next to k on the side away from its nearest branch point, or None."""
    kc = np.asarray(branch_points, float)
    if kc.size == 0:
        return None
    up = k > kc[np.argmin(np.abs(kc - k))]
    out = keep[keep > k] if up else keep[keep < k]
    return (float(out.min()) if up else float(out.max())) if out.size else None


def refinement_sides(k: NDArray, branch_points) -> list[list[int]]:
    """The refinement points grouped by side of their nearest branch point, each group ordered
    from the outermost point inwards (the order :func:`evaluate_on_grid` asks them in).

    Parameters
    ----------
    k : ndarray (n,)
        The refinement points.
    branch_points : sequence of float
        The branch points they are graded towards (none: one group, in the order given).

    Returns
    -------
    list of list of int
        Indices into ``k``; every index once.
    """
    k = np.asarray(k, float)
    kc = np.asarray(branch_points, float)
    if kc.size == 0 or k.size == 0:
        return [list(range(k.size))] if k.size else []
    near = np.argmin(np.abs(k[:, None] - kc[None, :]), axis=1)
    dist = k - kc[near]
    groups: dict = {}
    for i in np.argsort(-np.abs(dist), kind="stable"):
        groups.setdefault((int(near[i]), bool(dist[i] > 0)), []).append(int(i))
    return [groups[key] for key in sorted(groups)]


def evaluate_on_grid(evaluate, grid: FitGrid, partial=None) -> tuple[FitGrid, NDArray]:
    """The data ``evaluate(k)`` at ``grid.k_source``, leaving out the points an operator refuses.

    The base grid in one call; when it raises :class:`AeroError` (a point near an operator's
    singularity: the unique-incidence point, an acoustic cut-on), every point is evaluated on
    its own (:func:`evaluate_points`).  The refinement points (``grid.refinement``, graded into
    the branch points) are evaluated one by one, so that a refused one costs itself only, not
    the call of a whole batch, side by side of each branch point from the outermost inwards
    (:func:`refinement_sides`); once one is refused, the points nearer that branch point on
    that side are not asked: an operator's refusals grow towards its singularity (the
    supersonic cascade's image sum converges more slowly as the upstream mode nears cut-off),
    and a refused point costs a full evaluation (measured on fan14_supersonic: 168 of 352
    refinement points refused, 275 s of a 277 s CPU fit in the operator); the edge of the
    refusal is sought by :data:`BISECT_STEPS` bisections towards the accepted point outside
    it, and so are both edges of a refused base point's (refining grids only).  The refused points
    and those not asked are left out of the grid and listed in ``dropped`` (module docstring).
    A table's grid is never thinned (its error propagates).

    **Per-wave data** (``partial``): an operator that solves its travelling waves independently
    (the supersonic cascade, ``k2l_masked``) refuses a whole k when the image sum of *one* wave
    misses its tolerance; ``partial(k)`` then gives the waves that passed, and the point is kept
    for those (``FitGrid.wave_valid``; the others listed in ``wave_dropped``).  A refinement
    point counts as accepted on its walk towards a branch point when one of the waves whose
    branch point it is (``grid.branch_waves``) passed there (the walk and the bisection stop
    where those waves refuse, not where another wave does).  The limits below then hold per wave.

    Parameters
    ----------
    evaluate : callable
        k (n_k,) → data (n_k, ...).
    grid : FitGrid
    partial : callable, optional
        k (float) → (row, valid) after ``evaluate`` refused that single k: the data row
        (zero where refused) and a bool per wave (N,), or None (nothing passed).

    Returns
    -------
    grid : FitGrid
        ``grid`` or a copy without the refused points.
    data : ndarray
        The data at the new grid's ``k_source``.

    Raises
    ------
    FitError
        When fewer than 4 points remain or more than a quarter of the base grid's points (those
        not in ``grid.refinement``) is refused (of any wave, with ``partial``).
    """
    ks = grid.k_source
    if grid.finite:                                         # a table: its error propagates
        return grid, evaluate(ks)
    kc_all = np.asarray(grid.branch_points, float)
    owners = grid.branch_waves if len(grid.branch_waves) == kc_all.size else ()
    masks: dict = {}                                        # k -> per-wave validity of a partial point

    def rescue(kk):
        """The partial row of a refused k (or None); with its mask remembered."""
        got = partial(kk) if partial is not None else None
        if got is None or not np.any(got[1]):
            return None
        masks[float(kk)] = np.asarray(got[1], bool)
        return np.asarray(got[0])[None]

    def walk_ok(kk):
        """Whether a partial point serves its nearest branch point's waves."""
        v = masks[float(kk)]
        if not owners or kc_all.size == 0:
            return True
        own = list(owners[int(np.argmin(np.abs(kc_all - kk)))])
        return bool(np.any(v[own])) if own else True

    seen: dict = {}                                         # k -> accepted for the walk, once asked

    def ask(kk):
        """(accepted for the walk, (k, rows) or None, refused list) of one point."""
        got = evaluate_points(evaluate, np.array([kk]))
        if got[0].size:
            seen[float(kk)] = True
            return True, got[:2], []
        row = rescue(kk)
        seen[float(kk)] = row is not None and walk_ok(kk)
        if row is None:
            return False, None, got[2]
        return seen[float(kk)], (np.array([kk]), row), []

    extra = np.isin(ks, np.asarray(grid.refinement, dtype=float))
    keep, rows, refused = evaluate_points(evaluate, ks[~extra])
    seen.update({float(x): True for x in keep})
    parts: list = []
    if partial is not None and refused:
        still = []
        for r, why in refused:
            row = rescue(r)
            if row is None:
                still.append((r, why))
            else:
                parts.append((np.array([r]), row))
        refused = still
    seen.update({float(r): False for r, _ in refused})
    seen.update({float(p[0][0]): walk_ok(float(p[0][0])) for p in parts})
    bisected: list = []

    def bisect(good, bad, out):
        for _ in range(BISECT_STEPS):
            m = 0.5 * (good + bad)
            if m in seen:                # a point already asked (a refused neighbour): not again
                ok, got_m, ref = seen[m], None, []
            else:
                ok, got_m, ref = ask(m)
            if got_m is not None:
                parts.append(got_m)
                bisected.append(m)
            out += ref
            if ok:
                good = m
            else:
                bad = m

    if extra.any():
        kx, refused_extra = ks[extra], []
        for side in refinement_sides(kx, grid.branch_points):      # outermost first
            for j, i in enumerate(side):
                ok, got_i, ref = ask(float(kx[i]))
                if got_i is not None:
                    parts.append(got_i)
                if ok:
                    continue
                refused_extra += ref + [(float(kx[m]), "inside a refused point") for m in side[j + 1:]]
                # the refusal's edge, by bisection towards the last accepted point outside it
                outer = float(kx[side[j - 1]]) if j else _outer_neighbour(keep, float(kx[i]), grid.branch_points)
                if outer is not None:
                    bisect(outer, float(kx[i]), refused_extra)
                break                                   # the points nearer the branch point: not asked
        # the edges of the refusals of base points (a refusal there takes a whole k away from every
        # wave: the supersonic cascade's image sum of one wave short of its tol over k 1.45-1.5),
        # sought as those next to a branch point, towards both accepted neighbours
        acc = np.sort(np.concatenate([keep] + [p[0] for p in parts]))
        for r, _ in refused:
            for nb in (acc[acc < r][-1:], acc[acc > r][:1]):
                if nb.size:
                    bisect(float(nb[0]), r, refused_extra)
    else:
        refused_extra = []
    if parts:
        k_all = np.concatenate([keep] + [p[0] for p in parts])
        order = np.argsort(k_all, kind="stable")
        rows = np.concatenate([rows.reshape((keep.size,) + parts[0][1].shape[1:])] + [p[1] for p in parts])[order]
        keep = k_all[order]
    if not refused and not refused_extra and not masks:
        return grid, rows
    base_refused = [kk for kk, _ in refused]
    refused = sorted(base_refused + [kk for kk, _ in refused_extra])
    n_base = int((~extra).sum())
    valid = None
    if masks:
        n_w = len(next(iter(masks.values())))
        valid = np.ones((keep.size, n_w), bool)
        for j, kk in enumerate(keep):
            if float(kk) in masks:
                valid[j] = masks[float(kk)]
        base_k = ks[~extra]
        in_base = np.isin(keep, base_k)
        # per wave: the base points it lacks (refused for every wave, or for it alone)
        lack = len(base_refused) + np.sum(~valid[in_base], axis=0)
        n_ok = np.sum(valid, axis=0)
    else:
        lack = np.full(1, len(base_refused))
        n_ok = np.full(1, len(keep))
    if np.any(n_ok < 4) or np.any(lack > 0.25 * n_base):
        w = int(np.argmax(lack)) if np.any(lack > 0.25 * n_base) else int(np.argmin(n_ok))
        wave = f" (wave n = {w})" if masks else ""
        raise FitError(f"the operator refuses {len(refused)} of the {ks.size} fit points (k = "
                       f"{', '.join(f'{x:.4g}' for x in refused[:8])}{' ...' if len(refused) > 8 else ''}; "
                       f"{int(lack[w])} of the {n_base} base points{wave}): "
                       "give the fit's k points (k) away from its singularities")
    head = grid.k[:grid.k.size - ks.size]                   # the k = 0 anchor, when there is one
    wave_dropped = ()
    if valid is not None:
        valid = np.concatenate([np.ones((head.size, valid.shape[1]), bool), valid])
        ij = np.argwhere(~valid)
        wave_dropped = tuple((int(n), float(np.concatenate([head, keep])[i])) for i, n in ij)
    new = FitGrid(k=np.concatenate([head, keep]), steady=grid.steady, finite=grid.finite,
                  refined=grid.refined, dropped=tuple(grid.dropped) + tuple(refused),
                  refinement=tuple(sorted(grid.refinement + tuple(bisected))), branch_points=grid.branch_points,
                  refine_step=grid.refine_step, branch_waves=grid.branch_waves, wave_valid=valid,
                  wave_dropped=tuple(grid.wave_dropped) + wave_dropped)
    return new, rows


def source_points(source) -> NDArray[np.float64] | None:
    """The k points of a tabulated source (its own grid), or None for an operator."""
    k = getattr(source, "k", None)
    if k is None:
        return None
    k = np.asarray(k, dtype=float)
    return k if k.ndim == 1 and k.size else None


def fit_grid(source, k_max: float, *, explicit: bool = False, n: int = 41,
             steady: str = "auto", what: str = "motion", beta: NDArray | None = None,
             refine_step: float | None = None) -> FitGrid:
    """The grid of one fit (module docstring).

    Parameters
    ----------
    source : AeroSource
    k_max : float
        Wanted upper end.  For a source with a finite range it is cut to the source's
        k_hi; ``explicit`` (the user asked for it) makes that a FitWarning.
    n : int
        Points of the default grid of an operator.
    steady : {"auto", "extrapolate", "free"}
        For a source without k = 0 (module docstring): the rational continuation with zero
        steady plunge force ("auto"), the polynomial trend ("extrapolate") or A0 free.  A
        source with k = 0 always gives it.
    what : str
        Name of the fit in messages ("motion", "gust").
    beta : ndarray, optional
        The rotor's interblade phases: refine an operator's grid at its branch points
        (:func:`refine_grid` with the source's :func:`refinement_offsets`; the complex-pole
        family).  None, or a source without ``grid_refinement``: the uniform grid.
    refine_step : float, optional
        The refinement's h (default k_max/(:data:`REFINE_BASE_POINTS` − 1)): the gust grid
        takes the motion grid's, so that both share their refinement points (one operator
        evaluation each).

    Returns
    -------
    FitGrid
    """
    if steady not in STEADY_CHOICES:
        raise FitError(f"steady must be one of {STEADY_CHOICES}, got {steady!r}")
    if not (isinstance(k_max, (int, float, np.floating)) and math.isfinite(k_max) and k_max > 0):
        raise FitError(f"k_max must be a positive finite number, got {k_max!r}")
    lo, hi = (float(x) for x in source.k_range())
    if math.isinf(hi):
        km = min(k_max, hi)
        k = default_k_grid(km, n)
        k = k[k >= lo]
        base = k
        offsets = refinement_offsets(source)
        kw: dict = {}
        if beta is not None and offsets is not None:
            h = km / (REFINE_BASE_POINTS - 1) if refine_step is None else float(refine_step)
            k = refine_grid(k, source, np.asarray(beta, float), km, h, offsets)
            per_wave = [np.asarray(x, float) for x in source.branch_points(beta, km)]
            kc = np.unique(np.concatenate(per_wave + [np.zeros(0)]))
            kw = {"refinement": tuple(float(x) for x in np.setdiff1d(k, base)),
                  "branch_points": tuple(float(x) for x in kc), "refine_step": h,
                  "branch_waves": tuple(tuple(n for n, x in enumerate(per_wave) if np.any(x == c)) for c in kc)}
        refined = len(kw.get("refinement", ()))
        if not getattr(source, "steady_singular", False) or k[0] > 0:
            return FitGrid(k=k, steady="source", refined=refined, **kw)
        k = k[k > 0]                          # never at the operator's singular k = 0 (module docstring)
        if steady == "free":
            return FitGrid(k=k, steady="free", refined=refined, **kw)
        return FitGrid(k=np.concatenate([[0.0], k]), steady="continued" if steady == "auto" else "extrapolated",
                       refined=refined, **kw)
    if k_max < lo:
        raise FitError(f"the {what} fit's k_max = {k_max:.6g} is below the lowest k of the data "
                       f"({lo:.6g}); the data cover [{lo:.6g}, {hi:.6g}]")
    if k_max > hi * (1 + 1e-12):
        if explicit:
            warnings.warn(f"the {what} fit's k_max = {k_max:.6g} lies beyond the data "
                          f"([{lo:.6g}, {hi:.6g}]); the fit uses the data up to k = {hi:.6g} and is "
                          f"valid only there", FitWarning, stacklevel=3)
        k_max = hi
    pts = source_points(source)
    if pts is None:
        pts = np.linspace(lo, hi, max(n, 8))
    k = pts[(pts >= lo) & (pts <= k_max * (1 + 1e-12))]
    if k.size < 4:
        raise FitError(f"the {what} fit has only {k.size} data point(s) in [{lo:.6g}, {k_max:.6g}] "
                       f"(at least 4 needed); raise k_max or give a finer table")
    if k[0] == 0.0:
        origin = getattr(source, "steady_origin", None) or "source"
        return FitGrid(k=k, steady=origin, finite=True)
    if steady == "free":
        return FitGrid(k=k, steady="free", finite=True)
    return FitGrid(k=np.concatenate([[0.0], k]), steady="continued" if steady == "auto" else "extrapolated",
                   finite=True)


def steady_trend(k: NDArray, data: NDArray, n_points: int = N_TREND) -> NDArray[np.complex128]:
    """Q(0) extrapolated from the lowest data points (module docstring).

    Parameters
    ----------
    k : ndarray (n_k,)
        Increasing, k[0] > 0.
    data : ndarray (n_k, N, ...)
        Travelling-wave data Q(β_n, k), β_n = 2πn/N on axis 1.

    Returns
    -------
    ndarray (N, ...)
        Q(β_n, 0) = Σ_r L_r(0) e^{-j2πrn/N} with L_r(0) real.
    """
    m = min(n_points, k.size)
    deg = min(2, m - 1)
    L = np.fft.ifft(data[:m], axis=1)                     # L_r = (1/N) Σ_n Q_n e^{+j2πrn/N}
    V = np.vander(np.asarray(k[:m], float), deg + 1, increasing=True)
    c = np.linalg.lstsq(V, L.real.reshape(m, -1), rcond=None)[0][0]
    return np.fft.fft(c.reshape(L.shape[1:]), axis=0)    # back to β_n (eq.21)


def trend_distance(q0_model: NDArray, k: NDArray, data: NDArray) -> float:
    """max |Q_model(0) − trend(0)| / max |Q| over the data (see :func:`steady_trend`)."""
    kk, dd = (k[1:], data[1:]) if k[0] == 0.0 else (k, data)
    if kk.size < 2:
        return 0.0
    t = steady_trend(kk, dd)
    scale = float(np.max(np.abs(dd))) or 1.0
    return float(np.max(np.abs(np.asarray(q0_model) - t)) / scale)


def valid_frequency(k_max: float, velocity: float, semi_chord: float) -> float:
    """Highest circular frequency (rad/s) a fit valid to k_max represents: ω = k_max·U/b."""
    return float(k_max) * float(velocity) / float(semi_chord)
