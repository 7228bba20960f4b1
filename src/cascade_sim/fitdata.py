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
* **Branch points (complex-pole fits of a compressible operator).**  With ``beta`` given (the
  complex-pole family; the real-root families keep the uniform grid bit for bit) and a source
  that asks for it (``grid_refinement``), every branch point k_c of every wave gets points
  k_c ± d·h, h = k_max/40, graded towards k_c: :mod:`cascade_sim.fitrefine`
  (:func:`~cascade_sim.fitrefine.refine_grid`, :func:`~cascade_sim.fitrefine.refinement_offsets`;
  the offsets and why they are graded).  The innermost points lie where the operator may
  refuse them; a refused refinement point is dropped and listed and, being expected, does not
  count towards the limit on refused points (:mod:`cascade_sim.fitrefusals`,
  :func:`~cascade_sim.fitrefusals.evaluate_on_grid`).  The gust grid takes the motion grid's h
  (``refine_step``): the two share their refinement points.
* **An operator without a steady solution at some β.**  A source with ``steady_singular``
  (the supersonic cascade: β = 0, k = 0 is the unique-incidence point, where no steady flow
  with the given upstream direction exists) is never evaluated at k = 0: its default grid
  starts at its first positive point and the k = 0 value is obtained as for a table without
  k = 0 (``steady``: "continued" by default, the rational continuation of the data with
  zero steady plunge force).  Points the operator refuses (an :class:`AeroError`: an
  unconverged image sum near the unique-incidence point or a cut-on) are left out of the
  grid and listed (:attr:`FitGrid.dropped`, the fit's report), never filled in; an operator
  that solves its waves independently keeps a k for the waves it gave there (per-wave data,
  :attr:`FitGrid.wave_valid`): :mod:`cascade_sim.fitrefusals`
  (:func:`~cascade_sim.fitrefusals.evaluate_on_grid`).
* **Valid range.**  The fit is valid for k ≤ k_hi; a model marched at velocity U and
  semi-chord b is valid for circular frequencies ω ≤ k_hi·U/b (:func:`valid_frequency`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .errors import FitError, FitWarning
# the refinement and the refused-point evaluation live in their own modules; their names are
# served from here too (cascade_sim.fitdata.refine_grid, .evaluate_on_grid, ... as before)
from .fitrefine import (GEOMETRIC_COUNT, GEOMETRIC_RATIO, GEOMETRIC_TOP, REFINE_BASE_POINTS,  # noqa: F401
                        REFINE_MIN_GAP, REFINE_OFFSETS, REFINEMENTS, geometric_offsets, refine_grid,
                        refinement_offsets)
from .fitrefusals import BISECT_STEPS, evaluate_on_grid, evaluate_points, refinement_sides  # noqa: F401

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
        Points added at the source's branch points (:func:`~cascade_sim.fitrefine.refine_grid`).
    dropped : tuple of float
        Points the source refused (:func:`~cascade_sim.fitrefusals.evaluate_on_grid`), left out
        of ``k``.
    refinement : tuple of float
        The points added at the branch points (``refined`` of them before any was refused):
        evaluated one by one, and a refusal among them is expected (they are graded into the
        operator's singularities), so it does not count towards
        :func:`~cascade_sim.fitrefusals.evaluate_on_grid`'s limit.
    branch_points : tuple of float
        The branch points k_c the refinement is graded towards.
    refine_step : float
        The refinement's h (:func:`~cascade_sim.fitrefine.refine_grid`), 0 without refinement.
    branch_waves : tuple of tuple of int
        Per branch point, the waves whose branch point it is.
    wave_valid : ndarray of bool (len(k), N) or None
        Per point and wave, whether the source gave that wave there
        (:func:`~cascade_sim.fitrefusals.evaluate_on_grid` with per-wave data); None: every wave at
        every point.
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
        (:func:`~cascade_sim.fitrefine.refine_grid` with the source's
        :func:`~cascade_sim.fitrefine.refinement_offsets`; the complex-pole family).  None, or a
        source without ``grid_refinement``: the uniform grid.
    refine_step : float, optional
        The refinement's h (default k_max/(:data:`~cascade_sim.fitrefine.REFINE_BASE_POINTS` − 1)):
        the gust grid takes the motion grid's, so that both share their refinement points (one
        operator evaluation each).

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
