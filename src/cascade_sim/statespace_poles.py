"""The rotor's aerodynamics fitted with complex poles per travelling wave (issue 22), and ``auto``.

:func:`fit_rotor_poles` is :func:`cascade_sim.statespace.fit_rotor_aero` for the family of
:mod:`cascade_sim.rfa.poles`: the same grids and k = 0 handling (:mod:`cascade_sim.fitdata`,
issue 10: a table without k = 0 is anchored at its rational continuation with zero steady
plunge force), the same noise weights, the motion columns and the gust column (proper)
fitted separately, each wave's matrix sharing its poles.  The result, a
:class:`WaveRotorFit`, is a :class:`~cascade_sim.statespace.RotorFit`: its
``lag_systems`` are influence-coefficient blocks that
:func:`~cascade_sim.statespace.rotor_statespace` realises in blade coordinates as block
circulants, so every downstream user (march, scenarios, FMU export, cosim, the API,
mistuned rotors, bladed disks, strip blades) takes it unchanged.

``method="auto"`` (:func:`fit_rotor_auto`): the real-root fit of today (``roger-opt``, bit
for bit) when its motion fit is within a few tolerances (:data:`AUTO_SWITCH`; noisy data
are fitted no closer by any family), otherwise — every compressible rotor,
whose cut-on branch points no real roots shared by all β follow — the complex-pole fit.
A compressible source (Mach > 0: an operator, or a table whose metadata states its Mach
number, ``# mach = ...``) goes straight to the complex-pole fit, without the real-root trial
(fan14's table: 0.6 s of a 1.6 s ``fit``); a table that does not say keeps the trial.

An operator that asks for it (``grid_refinement``, :func:`cascade_sim.fitrefine.refinement_offsets`)
has its grid refined at its acoustic branch points, every wave (every station of a strip
source; :func:`cascade_sim.fitrefine.refine_grid`): a strip source with its offsets, the
supersonic and subsonic cascades (fan14_supersonic, compressor24_m07) with points graded
geometrically towards each cut-on (on its uniform grid compressor24_m07's fit missed tol
between its points by up to 22 %, next to the resonances; docs/compressible.md).
A strip source is fitted term by term of the strip sum (:func:`_fit_station_terms`).

The gust fit's default range is the motion fit's k_max (not the 4·k_max of the real
families): a compressible gust coefficient referred to the leading edge turns through a
cut-on every few hundredths in k, and a table's grid is usually coarse above the blade's
frequencies (fan14: every 0.5 above k = 2), where the poles the cut-ons need cannot be
resolved (the fit then fails with a FitError naming the wave and the k rather than
overfit).  A scenario asking more (wakes, gusts) sets it itself.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from . import cutoff_order, fitdata, fitrefine, fitrefusals, limits
from .rfa import poles as rfa_poles
from .rfa.continuation import continuation_at_zero
from .aero.source import AeroSource
from .errors import AeroError, FitError, FitWarning
from .fitdata import FitGrid
from .rotor import Rotor
from .transforms import interblade_phases
from .rotorfit import (RotorFit, check_conditioning, check_noise, fit_rotor_real, gust_grid, motion_grid,
                       noise_weights, rms_over_noise, rotor_aero_data, steady_trends, steady_zero_columns)

__all__ = ["WaveRotorFit", "fit_rotor_poles", "fit_rotor_auto", "AUTO_METHODS"]

#: the methods handled here
AUTO_METHODS = ("auto", "poles")
#: ``auto`` keeps the real-root fit when its motion error is within this many ``tol``: a fit
#: missing by a few tol is at the data's noise (compressor24_table, a CFD-like table with 1 %
#: noise: 2.3 % with 3 or 4 lags), which no family fits closer; the compressible misses are
#: tens of tol (fan14 93 %, compressor24_m07 72 %)
AUTO_SWITCH = 5.0


@dataclass
class WaveRotorFit(RotorFit):
    """A :class:`~cascade_sim.statespace.RotorFit` whose motion and gust fits are
    :class:`~cascade_sim.rfa.poles.WaveFit` (complex poles per wave).

    Attributes
    ----------
    tol : float
        The tolerance the orders were chosen to.
    """

    tol: float = rfa_poles.DEFAULT_TOL

    @property
    def states_total(self) -> int:
        """Lag states of the whole rotor (N × per blade)."""
        return int(self.n_blades * self.n_lag_states)

    def report(self) -> dict:
        out = {}
        for part, f, g in (("motion", self.motion, self.motion_grid), ("gust", self.gust, self.gust_grid)):
            amp = float(np.max(np.abs(f.D), initial=0.0))
            scale = float(np.max(np.abs(f.data))) or 1.0
            out[part] = {
                "k_data": list(g.k_data) if g else [float(f.k.min()), float(f.k.max())],
                "steady": g.steady if g else "source",
                "steady_vs_trend": float(self.steady_vs_trend.get(part, 0.0)),
                "rms_norm": float(f.rms_norm), "max_norm": float(f.max_norm),
                "lag_roots": None, "lag_roots_reason": "complex poles per wave: see 'waves'",
                "lag_amplitude_ratio": amp / scale,
                "states_per_blade": int(f.n_states),
                "k_refined": int(g.refined) if g else 0,
                "k_refused": [float(x) for x in g.dropped] if g else [],
                "k_refused_waves": [[int(n), float(x)] for n, x in g.wave_dropped] if g else [],
                "waves": f.report()}
            if "cutoff" in f.info:
                out[part]["cutoff"] = f.info["cutoff"]
            if "station_terms" in f.info:
                out[part]["station_terms"] = f.info["station_terms"]
            if self.noise:
                out[part]["rms_over_noise"] = rms_over_noise(f, self.noise)
        return out

    def summary(self) -> str:
        m, g = self.motion, self.gust
        return (f"motion: poles {m.poles_per_wave.tolist()} per wave ({m.n_states} states/blade), worst wave "
                f"error {m.wave_error.max():.3e}; gust: poles {g.poles_per_wave.tolist()} per wave "
                f"({g.n_states} states/blade), worst {g.wave_error.max():.3e}; tol {self.tol:g}")


def _fit_part(rotor: Rotor, source: AeroSource, grid: FitGrid, cols: slice, proper: bool, exact_k0: bool,
              zero_cols, noise, tol, what, max_poles, damping_floor, weights=None, memo: dict | None = None,
              min_poles=1):
    """One part (motion or gust) on its grid, with the k = 0 anchor the grid asks for; a
    table's fit is then checked between its points (:func:`_check_between_points`).

    A strip source with compressible stations in several groups (``station_parts``) is
    fitted term by term (:func:`_fit_station_terms`).  ``memo`` keeps the source's rows at
    every k evaluated (the motion and gust grids of an operator share their refinement
    points).  Returns (fit, grid): the grid less the points the source refused
    (:func:`cascade_sim.fitrefusals.evaluate_on_grid`)."""
    parts = source.station_parts() if hasattr(source, "station_parts") and _compressible(source) else [source]
    memo = {} if memo is None else memo
    # an operator whose waves are solved independently gives each wave that passed (per-wave data)
    masked = len(parts) == 1 and rotor.can_mask(source)

    def data(k):
        new = [float(x) for x in k if float(x) not in memo]
        if new and masked:
            with warnings.catch_warnings():       # the refinement points lie near cut-ons on purpose
                warnings.filterwarnings("ignore", message=".*acoustic resonance")
                rows, ok = rotor.aero_rows_masked(source, np.asarray(new), leading_edge_gust=True)
            if not np.all(np.isfinite(rows)):
                raise FitError("the aerodynamic coefficients contain NaN or inf")
            for kk, row, v in zip(new, rows, ok):
                memo[kk] = row[None] if v.all() else (row[None], v, AeroError(
                    f"the operator refuses waves {np.flatnonzero(~v).tolist()} at k = {kk:g}: image sum "
                    "short of its tolerance or an acoustic resonance"))
        elif new:
            try:
                with warnings.catch_warnings():   # the refinement points lie near cut-ons on purpose
                    warnings.filterwarnings("ignore", message=".*acoustic resonance")
                    rows = np.stack([rotor_aero_data(rotor, part, np.asarray(new)) for part in parts], axis=1)
            except AeroError as exc:
                if len(new) == 1:             # a refused point is remembered (the other grid shares it)
                    memo[new[0]] = exc
                raise
            # rows: (n_new, S, N, R, d + 1)
            memo.update(zip(new, rows))
        got = [memo[float(x)] for x in k]
        refused = next((g if isinstance(g, AeroError) else g[2] for g in got
                        if isinstance(g, (AeroError, tuple))), None)
        if refused is not None:
            raise refused
        return np.stack(got)[..., cols]                                    # (n_k, S, N, R, c)

    def partial(kk):
        got = memo.get(float(kk))
        return (got[0][..., cols], got[1]) if isinstance(got, tuple) else None

    grid, qk = fitrefusals.evaluate_on_grid(data, grid, partial=partial if masked else None)
    qs = np.swapaxes(qk, 0, 1)                                             # (S, n_k, N, R, c)
    args = (grid, proper, exact_k0, zero_cols, noise, what, max_poles, damping_floor, weights)
    if len(parts) > 1:
        f = _fit_station_terms(qs, tol, *args, min_poles=min_poles)
    else:
        f = _fit_data(qs[0], tol, *args, min_poles=min_poles)
    if grid.finite:
        _check_between_points(rotor, source, grid, cols, f, what)
    return f, grid


def _fit_data(q, tol, grid, proper, exact_k0, zero_cols, noise, what, max_poles, damping_floor,
              weights, scale=None, min_poles=1) -> rfa_poles.WaveFit:
    """The per-wave fit of the data q (n_k, N, R, c) at ``grid.k_source``, anchored at k = 0 as
    the grid asks (module docstring); ``scale``: the error scale, ``min_poles``: the fewest
    poles per wave (``fit_waves``)."""
    valid = grid.wave_valid                           # per (k, wave), or None (every wave everywhere)
    whole = None if valid is None else valid[grid.k.size - grid.k_source.size:].all(axis=1)

    def fit(k, data, a0):
        w = weights if weights is not None else noise_weights(k, data, noise)
        v = None if valid is None else valid[valid.shape[0] - k.size:]
        return rfa_poles.fit_waves(k, data, A0=a0, proper=proper, tol=tol, max_poles=max_poles, weights=w,
                                   damping_floor=damping_floor, what=what, scale=scale, min_poles=min_poles,
                                   valid=v)

    if grid.steady in ("extrapolated", "continued"):
        if grid.steady == "extrapolated":
            sel = slice(None) if whole is None else whole        # the k that hold every wave
            q0 = fitdata.steady_trend(grid.k_source[sel], q[sel])
        else:
            q0 = None
            if weights is None and not noise:        # an interpolant would follow the noise
                # on the base grid: an interpolant of the lowest points does not follow the
                # square-root corners the refinement points resolve (fitrefine.refine_grid)
                base = ~np.isin(grid.k_source, np.asarray(grid.refinement, dtype=float))
                if whole is not None:
                    base &= whole
                q0 = continuation_at_zero(grid.k_source[base], q[base], tol)
            if q0 is None:                            # the order search's own continuation
                q0 = fit(grid.k_source, q, None).evaluate(np.zeros(1))[0]
            if zero_cols is not None:
                q0[..., zero_cols] = 0.0
        return fit(grid.k, np.concatenate([q0[None], q], axis=0), q0)
    if exact_k0 and grid.exact_k0:
        return fit(grid.k, q, q[0])
    return fit(grid.k, q, None)


def _fit_station_terms(qs: np.ndarray, tol: float, grid: FitGrid, proper, exact_k0,
                       zero_cols, noise, what, max_poles, damping_floor, weights, min_poles=1) -> rfa_poles.WaveFit:
    """A strip blade with compressible stations, fitted term by term of the strip sum.

    Q(β, k) = Σ_s Q_s(β, k) (:mod:`cascade_sim.aero.strip`): every station group's term has
    the square-root branch points of its own section only, at its own k (k_s = k·b_s/b_R·U_R/U_s),
    while the sum has those of every station in every wave; with S groups a wave of the sum
    has S times the cut-ons of a section, and 24 poles do not fit them to 1 % (fan_blade_beam's
    3-station cut at M 0.42/0.56/0.75, 2 modes, 8 blades, on the refined grid: 1.8 % at the cap,
    measured).  Each term is fitted per wave as any source (its poles shared by the entries of
    the wave's matrix, the same k = 0 anchor), its error measured on the scale of the *sum*
    (``fit_waves(scale=...)``, the sum's :func:`~cascade_sim.rfa.poles.wave_error_scale`), to
    tol·a_s/√(Σ a²) (a_s = max |Q_s|: the terms' errors, of different poles at different k,
    add about in quadrature, and the largest term gets most of the tolerance), and the
    blade's model of wave n is their sum: the union of the terms' poles, their residues,
    A0 + A1 p + A2 p² summed.  The sum's own error against the sum of the data (the
    tolerance's check) is that WaveFit's ``wave_error``; when it misses tol, the terms are
    refitted to tol·a_s/Σ a, which bounds the sum's error by tol (the triangle inequality),
    and a term missing its share raises FitError naming the wave.  The cap ``max_poles``
    holds per term."""
    scale = rfa_poles.wave_error_scale(np.sum(qs, axis=0))        # the sum's, over the source's k
    a = np.abs(qs).reshape(qs.shape[0], -1).max(axis=1)              # max |Q_s| per term
    if np.any(a > 0):          # a term that vanishes (a clamped root station: no modal motion) is left out
        qs, a = qs[a > 0], a[a > 0]
    else:
        qs, a = qs[:1], np.ones(1)
    n_terms = len(qs)
    f = fits = None
    for share in (a / np.sqrt(np.sum(a * a)), a / np.sum(a)):     # in quadrature, then the strict bound
        fits = [_fit_data(x, tol * float(w), grid, proper, exact_k0, zero_cols, noise, what, max_poles,
                          damping_floor, weights, scale, min_poles) for x, w in zip(qs, share)]
        f = _sum_wave_fits(fits, tol)
        if f.wave_error.max() <= tol:
            break
    if f.wave_error.max() > tol:
        n = int(np.argmax(f.wave_error))
        raise FitError(f"the {what} fit of wave n = {n} (β = {360.0 * n / f.n_waves:.4g}°) of the strip blade "
                       f"misses the tolerance {tol:.3g}: the sum of its {n_terms} station terms is off by "
                       f"{f.wave_error[n]:.3g} of max |Q| at k = {f.wave_k[n]:.4g}; try a larger tol or max_poles")
    f.info["station_terms"] = {"groups": n_terms, "term_tol": (tol * share).tolist(),
                               "poles_per_wave": [x.poles_per_wave.tolist() for x in fits]}
    return f


def _sum_wave_fits(fits: list, tol: float) -> rfa_poles.WaveFit:
    """The sum of WaveFits on one grid: per wave the union of the poles (each term's order,
    conjugate pairs adjacent), their residues, the polynomial terms and the data summed."""
    N = fits[0].n_waves
    poles = [np.concatenate([f.poles[n] for f in fits]) for n in range(N)]
    residues = [np.concatenate([f.residues[n] for f in fits]) for n in range(N)]
    info = dict(fits[0].info)
    # each term aimed at AIM × its share of tol; the sum's aim is AIM × tol, missed where the
    # sum's own error is above it (the terms' errors add about in quadrature, not linearly)
    info["aim"] = rfa_poles.AIM * tol
    out = rfa_poles.WaveFit(
        k=fits[0].k, data=np.sum([f.data for f in fits], axis=0), A0=np.sum([f.A0 for f in fits], axis=0),
        A1=np.sum([f.A1 for f in fits], axis=0), A2=np.sum([f.A2 for f in fits], axis=0), poles=poles,
        residues=residues, proper=fits[0].proper, tol=tol, reflected=int(sum(f.reflected for f in fits)),
        weights=fits[0].weights, info=info, check=fits[0].check, valid=fits[0].valid)
    pair = np.maximum(out.wave_error, out.wave_error[(-np.arange(N)) % N])    # both waves of (n, N − n)
    out.info["missed_aim"] = [n for n in range(N // 2 + 1) if pair[n] > info["aim"]]
    return out


#: between a table's points the fit may depart from the table's spline by this many tol
#: before a FitWarning names the wave and the interval
BETWEEN_LIMIT = 3.0


def _check_between_points(rotor, source, grid, cols, f, what) -> None:
    """The fit against the table at the midpoints of its points: where a cut-on branch point
    falls between two points farther apart than the branch needs, the poles that follow it
    make a peak the points do not see.

    The departure at the midpoint k_m of k_i, k_{i+1} is the smaller of (a) the distance
    from the table's cubic spline (what every frequency-domain analysis uses there) and (b)
    the distance by which the fit leaves the disc spanned by the two bracketing values,
    max(0, |Q_fit(k_m) − (Q_i + Q_{i+1})/2| − |Q_{i+1} − Q_i|/2): within a resolved branch
    point the not-a-knot spline through the square-root corner overshoots the data itself
    (fan14's refined table: up to 0.35 of max |Q| outside that disc), so a fit that stays
    within the bracketing values there is as close to the table as its own interpolant, and a
    peak between the points leaves both.  Stored in ``f.info["between_points"]`` (per wave:
    the worst departure and its k), and a FitWarning names the worst wave and interval
    beyond :data:`BETWEEN_LIMIT` × tol."""
    ks = grid.k_source
    km = 0.5 * (ks[1:] + ks[:-1])
    dq = rotor_aero_data(rotor, source, km)[..., cols]
    q = f.data[f.k.size - ks.size:]                              # the table's values at ks
    fm = f.evaluate(1j * km)
    hull = np.maximum(np.abs(fm - 0.5 * (q[1:] + q[:-1])) - 0.5 * np.abs(q[1:] - q[:-1]), 0.0)
    err = np.minimum(np.abs(fm - dq), hull) / rfa_poles.wave_error_scale(f.data)[None]
    e = err.reshape(km.size, f.n_waves, -1).max(axis=2)          # (n_mid, N)
    worst_i = np.argmax(e, axis=0)
    f.info["between_points"] = {"error": e.max(axis=0).tolist(), "k": km[worst_i].tolist()}
    n = int(np.argmax(e.max(axis=0)))
    if e[worst_i[n], n] > BETWEEN_LIMIT * f.tol:
        i = worst_i[n]
        bad = int(np.sum(e.max(axis=0) > BETWEEN_LIMIT * f.tol))
        warnings.warn(f"the {what} fit departs from the table between its points k = {ks[i]:.4g} and "
                      f"{ks[i + 1]:.4g} by {e[i, n]:.3g} of max |Q| on wave n = {n} (β = {360.0 * n / f.n_waves:.4g}°; "
                      f"{bad} of {f.n_waves} waves beyond {BETWEEN_LIMIT:g} tol): the table is too coarse there to "
                      "resolve the acoustic cut-on; a finer table there makes the time-domain model trustworthy "
                      "at those frequencies", FitWarning, stacklevel=4)


def fit_rotor_poles(rotor: Rotor, source: AeroSource, tol: float | None = None, k=None,
                    k_max: float | None = None, gust_k_max: float | None = None, exact_k0: bool = True,
                    steady: str = "auto", noise: float | None = None, k_points: int = 41,
                    max_poles: int = rfa_poles.MAX_POLES, damping_floor: float = rfa_poles.DAMPING_FLOOR,
                    weights=None, cutoff_poles: int | None = cutoff_order.CUTOFF_POLES, **_ignored) -> WaveRotorFit:
    """Fit the rotor's aerodynamics with complex poles per travelling wave (module docstring).

    Parameters
    ----------
    rotor : Rotor
    source : AeroSource
    tol : float, optional
        Relative accuracy of every wave (default 0.01: 1 % of each coefficient's largest
        |Q_β| over the fitted k, see :mod:`cascade_sim.rfa.poles`); the fewest poles per wave
        meeting :data:`~cascade_sim.rfa.poles.AIM` × tol at the fitted k are used (so that the
        model meets tol between them too; a wave that cannot reach that, the fewest meeting tol),
        and no order up to ``max_poles`` meeting tol raises FitError.
    k, k_max, exact_k0, steady, noise, k_points
        As :func:`cascade_sim.statespace.fit_rotor_aero`.
    gust_k_max : float, optional
        Upper end of the gust fit (default k_max of the motion fit, cut to the data).
    max_poles : int
        Cap on the poles per wave (default 24).
    damping_floor : float
        Every pole Re a ≤ −damping_floor·|a|.
    cutoff_poles : int, optional
        The fewest poles of a motion wave pair one of whose blade modes sits on its acoustic
        cut-on at the rotor's flow (:func:`cascade_sim.cutoff_order.cutoff_floors`; an integer
        in [1, :data:`cascade_sim.limits.MAX_CUTOFF_POLES`], None or default 30; 1: off;
        ``fit --cutoff-poles``, a scenario's ``[fit] cutoff_poles``).  Recorded in
        ``motion.info["cutoff"]``.

    Returns
    -------
    WaveRotorFit
    """
    tol = rfa_poles.DEFAULT_TOL if tol is None else float(tol)
    if not (math.isfinite(tol) and 0 < tol < 1):
        raise FitError(f"tol must be a relative error in (0, 1), got {tol!r}")
    cutoff_poles = cutoff_order.CUTOFF_POLES if cutoff_poles is None else cutoff_poles
    if isinstance(cutoff_poles, (bool, np.bool_)) or not isinstance(cutoff_poles, (int, np.integer)) \
            or not 1 <= cutoff_poles <= limits.MAX_CUTOFF_POLES:
        raise FitError(f"cutoff_poles must be an integer in [1, {limits.MAX_CUTOFF_POLES}] (1: the cut-off "
                       f"floor off), got {cutoff_poles!r}")
    check_noise(noise)
    d = rotor.n_dof
    # the grid is refined at the branch points of a source that asks for it (module docstring)
    refine = fitrefine.refinement_offsets(source) is not None
    mgrid, explicit = motion_grid(rotor, source, k, k_max, k_points, steady, refine=refine)
    memo: dict = {}
    floors, cutoff = cutoff_order.cutoff_floors(rotor, source, rotor.n_blades, k_grid=mgrid.k_source,
                                                poles=int(cutoff_poles))
    motion, mgrid = _fit_part(rotor, source, mgrid, slice(0, d), False, exact_k0, steady_zero_columns(rotor),
                              noise, tol, "motion", max_poles, damping_floor, weights, memo,
                              min_poles=floors)
    motion.info["cutoff"] = cutoff
    ggrid = gust_grid(source, gust_k_max, float(mgrid.k.max()), explicit, steady,
                      beta=interblade_phases(rotor.n_blades) if refine else None,
                      refine_step=mgrid.refine_step or None)    # the motion grid's: shared points
    gust, ggrid = _fit_part(rotor, source, ggrid, slice(d, d + 1), True, exact_k0, None, noise, tol, "gust",
                            max_poles, damping_floor, memo=memo)
    trend = steady_trends(motion, gust, mgrid, ggrid)
    rf = WaveRotorFit(motion=motion, gust=gust, dofs=rotor.dofs, n_blades=rotor.n_blades, motion_grid=mgrid,
                      gust_grid=ggrid, steady_vs_trend=trend, noise=noise, tol=tol)
    check_conditioning(rf)
    return rf


def _compressible(source: AeroSource) -> bool:
    """A compressible source: Mach > 0 — an operator's, a strip source's at any of its
    stations, or a table's own metadata (``# mach = ...``, :class:`~cascade_sim.aero.table.AeroTable`)."""
    parts = [source] + list(getattr(source, "sections", None) or [])
    for s in parts:
        m = getattr(s, "mach", None)
        if m is not None and np.isfinite(m) and m > 0:
            return True
    return False


#: public name of :func:`_compressible` (used by :mod:`cascade_sim.timedomain.simulation`)
is_compressible = _compressible


def fit_rotor_auto(rotor: Rotor, source: AeroSource, method: str = "auto", lags: int = 4,
                   tol: float | None = None, **options) -> RotorFit:
    """``method="auto"``: today's ``roger-opt`` fit (bit for bit) when its motion part is within
    :data:`AUTO_SWITCH` × ``tol`` (max normalised error, ``RationalFit.max_norm``), the
    complex-pole fit otherwise (and straight away for a compressible source: an operator or
    a table stating mach > 0, :func:`_compressible`); ``"poles"``:
    the complex-pole fit.

    The decision is the motion fit's alone: the real-root gust fits of incompressible
    rotors miss 1 % on some shipped models (compressor24 1.1 %, the strip blade of
    bladed_disk24 12 %, as before this family), and those keep today's fits.
    Returns a RotorFit (a WaveRotorFit for the complex-pole family)."""
    if method not in AUTO_METHODS:
        raise FitError(f"method must be one of {AUTO_METHODS}, got {method!r}")
    t = rfa_poles.DEFAULT_TOL if tol is None else float(tol)
    cutoff_poles = options.pop("cutoff_poles", None)   # the complex-pole fit's only (None: its default)
    if method == "auto" and not _compressible(source):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            rf = fit_rotor_real(rotor, source, method="roger-opt", lags=lags, **options)
        if rf.motion.max_norm <= AUTO_SWITCH * t:
            for w in caught:
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
            return rf
    for key in ("drop_a1", "drop_a2", "target", "poles", "gust_lags"):
        options.pop(key, None)
    return fit_rotor_poles(rotor, source, tol=t, cutoff_poles=cutoff_poles, **options)


class FitSource(AeroSource):
    """The fitted model as an aerodynamic source on the imaginary axis (p = jk): the
    travelling-wave rows of a :class:`~cascade_sim.statespace.RotorFit` (motion and gust
    columns), for frequency-domain analyses of the *fitted* model (p-k of the fit).

    Comparing p-k on the data with p-k on this source isolates the fit's error from the
    p-k method's own approximation (p-k evaluates Q at p = jk, the state-space model's roots
    have Re p ≠ 0)."""

    def __init__(self, fit: RotorFit):
        self.fit = fit
        self.n_modes = len(fit.dofs)

    def k_range(self) -> tuple[float, float]:
        return 0.0, float(self.fit.k_max)

    def k2l(self, beta, k):  # pragma: no cover - the rotor reads k2q
        raise NotImplementedError("FitSource gives the rotor's rows (k2q)")

    def k2q(self, beta, k, leading_edge_gust: bool = True):
        k = np.atleast_1d(np.asarray(k, dtype=float))
        n = self.fit.n_blades
        if np.size(beta) != n:
            raise FitError(f"FitSource is for the fitted rotor's {n} interblade phases, got {np.size(beta)}")
        p = 1j * k
        g = self.fit.gust.evaluate(p)
        if not leading_edge_gust:  # the fit's gust is referred to the leading edge: ℓ_mid = ℓ_LE e^{+jk}
            g = g * np.exp(1j * k)[:, None, None, None]
        q = np.concatenate([self.fit.motion.evaluate(p), g], axis=-1)  # (n_k, N, R, d+1)
        return q.transpose(1, 0, 2, 3)
