"""Rational fits of a rotor's aerodynamics with real lag roots: :class:`RotorFit` (the motion
and gust fits of a rotor, velocity independent: they live in p = sb/U), the fit grid and data
(:func:`default_k_max`, :func:`rotor_aero_data`), and :func:`fit_rotor_real`, the
real-root families behind :func:`cascade_sim.statespace.fit_rotor_aero`.

Below :mod:`cascade_sim.statespace` (which realises a fit) and
:mod:`cascade_sim.statespace_poles` (the complex-pole family, whose fits are RotorFits too):
both import from here, and :func:`cascade_sim.statespace.fit_rotor_aero` chooses between them.
Conventions as in :mod:`cascade_sim.statespace` (p = sb/U, k = ωb/U, Q = k²A).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import fitdata, rfa
from .aero.source import AeroSource
from .errors import FitError, FitWarning
from .fitdata import FitGrid, valid_frequency
from .rotor import Rotor
from .transforms import interblade_phases

def rms_over_noise(f, noise: float) -> float:
    """The fit's residual relative to the data's size at each k (as a relative noise level is),
    rms over k, divided by ``noise``: about 1 at the noise floor, well above 1 when the model
    misses the data's trend.

    Parameters
    ----------
    f : RationalFit or WaveFit
        A fit with ``data``, ``error`` (n_k, ...) and ``k``.
    noise : float
        The declared relative noise level.

    Returns
    -------
    float
    """
    mag2 = np.mean(np.abs(f.data.reshape(f.k.size, -1)) ** 2, axis=1)
    err2 = np.mean(np.abs(f.error.reshape(f.k.size, -1)) ** 2, axis=1)
    sel = mag2 > 0
    return float(np.sqrt(np.mean(err2[sel] / mag2[sel])) / noise)


@dataclass
class RotorFit:
    """A rational fit of a rotor's aerodynamics (velocity independent: it lives in p).

    The motion columns and the gust column are fitted separately, each with its own
    (common) lag roots: the lag states are per input column anyway, so separate roots
    cost no state, and the gust (whose Sears function behaves like a delay) and the
    motion (Theodorsen-like) get the roots that suit them.

    Attributes
    ----------
    motion : RationalFit
        Travelling-wave fit of the motion columns, data shape (N, R, d): the force rows
        (section: h, α; modal blade: its P modes), columns the rotor's DOFs.  ``motion.influence_fit`` is the real fit of
        L_r realised in blade coordinates.
    gust : RationalFit
        The same for the gust column, shape (N, 2, 1), fitted proper (no ẇ needed).
    dofs : tuple of str
    n_blades : int
    motion_grid, gust_grid : FitGrid or None
        Where the data came from (:mod:`cascade_sim.fitdata`): the k range of the
        source data and how the k = 0 value was obtained.
    steady_vs_trend : dict
        Per fit, the distance of the model's k = 0 value from the trend of the lowest
        data points, relative to max |Q| (0 for the "extrapolate" choice).
    noise : float or None
        The relative noise level the data were declared to carry.
    """

    motion: rfa.RationalFit
    gust: rfa.RationalFit
    dofs: tuple[str, ...]
    n_blades: int
    motion_grid: FitGrid | None = None
    gust_grid: FitGrid | None = None
    steady_vs_trend: dict = field(default_factory=dict)
    noise: float | None = None

    @staticmethod
    def _inf(f: rfa.RationalFit) -> rfa.RationalFit:
        return f.influence_fit if f.influence_fit is not None else f

    @property
    def n_lag_states(self) -> int:
        """Lag states per blade (motion + gust)."""
        return int(self._inf(self.motion).n_states + self._inf(self.gust).n_states)

    @property
    def k_max(self) -> float:
        """Highest reduced frequency of the motion fit's data: the model is valid up to it."""
        return float(self.motion_grid.k_data[1] if self.motion_grid else self.motion.k.max())

    @property
    def gust_k_max(self) -> float:
        """Highest reduced frequency of the gust fit's data."""
        return float(self.gust_grid.k_data[1] if self.gust_grid else self.gust.k.max())

    @property
    def finite_data(self) -> bool:
        """True when the data came from a source with a finite k range (a table)."""
        return bool(self.motion_grid is not None and self.motion_grid.finite)

    def valid_frequency(self, velocity: float, semi_chord: float, part: str = "motion") -> float:
        """Highest circular frequency (rad/s) the fit represents at U and b: k_max·U/b."""
        return valid_frequency(self.k_max if part == "motion" else self.gust_k_max, velocity, semi_chord)

    def lag_systems(self, scale: float):
        """(motion, gust) LagStateSpace realisations of the influence-coefficient fits."""
        return (self._inf(self.motion).state_space(scale=scale, form="rate"),
                self._inf(self.gust).state_space(scale=scale, form="rate"))

    def report(self) -> dict:
        """What the fit was made on and how well it matches (JSON-ready)."""
        out = {}
        for part, f, g in (("motion", self.motion, self.motion_grid), ("gust", self.gust, self.gust_grid)):
            inf = self._inf(f)
            amp, scale = _lag_amplitude(f)
            out[part] = {
                "k_data": list(g.k_data) if g else [float(f.k.min()), float(f.k.max())],
                "steady": g.steady if g else "source",
                "steady_vs_trend": float(self.steady_vs_trend.get(part, 0.0)),
                "rms_norm": float(f.rms_norm), "max_norm": float(f.max_norm),
                "lag_roots": inf.lag_roots.tolist(),
                "lag_amplitude_ratio": amp / (scale or 1.0),
                "states_per_blade": int(inf.n_states)}
            if self.noise:
                out[part]["rms_over_noise"] = rms_over_noise(f, self.noise)
        return out

    def summary(self) -> str:
        m, g = self.motion, self.gust
        text = (f"motion: {m.method}, {self._inf(m).n_states} lag states/blade, rms {m.rms_norm:.3e}, "
                f"max {m.max_norm:.3e}; gust: {g.method}, {self._inf(g).n_states} lag states/blade, "
                f"rms {g.rms_norm:.3e}, max {g.max_norm:.3e}")
        if self.motion_grid is not None and self.motion_grid.steady != "source":
            text += (f"; data k ∈ [{self.motion_grid.k_data[0]:.4g}, {self.motion_grid.k_data[1]:.4g}], "
                     f"k = 0 {self.motion_grid.steady}")
        return text


def default_k_grid(rotor: Rotor, k_max: float | None = None, n: int = 41) -> NDArray[np.float64]:
    """A k grid from 0 to k_max for the fit: k_max = max(2, 3·Ω_max·k_R) by default."""
    return fitdata.default_k_grid(default_k_max(rotor) if k_max is None else k_max, n)


def default_k_max(rotor: Rotor, velocity: float | None = None) -> float:
    """The default upper end of the motion fit (the one k_max rule): max(2, 3·Ω_max·k_R), three
    times the highest natural frequency's reduced frequency (of the assembly when the blades
    are coupled), k_R = ω_R b/U at the rotor's velocity or at ``velocity`` (the lowest of a
    sweep, whose reduced frequencies are the highest).

    Parameters
    ----------
    rotor : Rotor
    velocity : float, optional
        U (m/s) instead of the rotor's.

    Returns
    -------
    float
    """
    if velocity is None:
        return max(2.0, 3.0 * rotor.max_frequency() * rotor.k_ref)
    return max(2.0, 3.0 * rotor.max_frequency() * rotor.omega_ref * rotor.semi_chord / velocity)


def rotor_aero_data(rotor: Rotor, source: AeroSource, k: NDArray) -> NDArray[np.complex128]:
    """Travelling-wave data Q(β_n, k), shape (n_k, N, R, d + 1) (see module docstring).

    The gust column is always referred to the **leading edge** (ℓ_LE = ℓ_mid e^{-jk}):
    the time-domain gust input of a blade is the upwash arriving at its leading edge, a
    causal signal that a stable rational function can follow (the mid-chord reference
    would ask the lift to start before the gust reaches the mid-chord).
    """
    q = rotor.aero_rows(source, np.asarray(k, dtype=float), leading_edge_gust=True)
    if not np.all(np.isfinite(q)):
        raise FitError("the aerodynamic coefficients contain NaN or inf")
    return q


def steady_zero_columns(rotor: Rotor) -> NDArray[np.bool_]:
    """Motion columns whose steady (k = 0) force is zero whatever the aerodynamics: a steady
    plunge (bending) displacement changes no incidence (thin-blade linearised theory): the
    coordinates with no pitch at any station (the section's bending DOF)."""
    return np.all(rotor.blade.stations.alpha == 0.0, axis=0)


def _fit_part(rotor: Rotor, source: AeroSource, grid: FitGrid, cols: slice, method: str, n_lags: int,
              exact_k0: bool, zero_cols: NDArray | None, noise: float | None, weights=None,
              **kw) -> rfa.RationalFit:
    """One fit (motion or gust columns) on its grid, with the k = 0 anchor the grid asks for
    (:mod:`cascade_sim.fitdata`)."""
    q = rotor_aero_data(rotor, source, grid.k_source)[..., cols]
    fit = lambda k, data, w, exact: rfa.fit_rfa(
        k, data, method, n_lags=n_lags, travelling_wave_axis=0, exact_k0=exact,
        weights=w if w is not None else noise_weights(k, data, noise), **kw)
    anchored = grid.steady in ("extrapolated", "continued")
    if not anchored:
        return fit(grid.k, q, weights, exact_k0 and grid.exact_k0)
    w_data = weights if weights is None or callable(weights) else np.asarray(weights, dtype=float)[1:]
    if grid.steady == "extrapolated":
        q0 = fitdata.steady_trend(grid.k_source, q)
    else:
        first = fit(grid.k_source, q, w_data, False)
        q0 = first.evaluate(np.zeros(1))[0]
        if zero_cols is not None:
            q0[..., zero_cols] = 0.0
        if method in ("roger-opt", "minimum-state") and "poles" not in kw:
            # the anchored fit starts from the first fit's optimised roots (one start, not three)
            kw = dict(kw, poles=np.asarray(RotorFit._inf(first).poles, dtype=float))
    return fit(grid.k, np.concatenate([q0[None], q], axis=0), weights, True)


def noise_weights(k: NDArray, data: NDArray, noise: float | None) -> NDArray | None:
    """Per-k weights for data with a relative noise level: each k is weighted by 1/(σ|Q_k|)²
    (|Q_k| the rms over the coefficients at that k), so that every k contributes by its
    signal-to-noise ratio, not by its magnitude; None without noise (uniform weights)."""
    if not noise:
        return None
    mag = np.sqrt(np.mean(np.abs(data.reshape(k.size, -1)) ** 2, axis=1))
    mag = np.maximum(mag, 1e-3 * mag.max())
    return 1.0 / (noise * mag) ** 2


def motion_grid(rotor: Rotor, source: AeroSource, k: ArrayLike | None, k_max: float | None,
                k_points: int | None, steady, refine: bool = False) -> tuple[FitGrid, bool]:
    """The motion fit's reduced-frequency grid, shared by the real-root and complex-pole fits.

    Parameters
    ----------
    rotor : Rotor
    source : AeroSource
    k : array_like or None
        Given points (the source's steady handling); None: :func:`fitdata.fit_grid` up to `k_max`.
    k_max : float or None
        Upper end; None: :func:`default_k_max` (the modes' k with margin).
    k_points : int or None
        Number of points of the default grid.
    steady
        The k = 0 handling passed to :func:`fitdata.fit_grid`.
    refine : bool
        Refine an operator's default grid at its acoustic branch points, every wave of the
        rotor (:func:`fitrefine.refine_grid`; the complex-pole family).

    Returns
    -------
    grid : FitGrid
    explicit : bool
        Whether `k_max` was given (a given range is not cut to the source's own).
    """
    explicit = k_max is not None
    if k is not None:
        return FitGrid(k=np.asarray(k, dtype=float), steady="source"), explicit
    km = default_k_max(rotor) if k_max is None else k_max
    beta = interblade_phases(rotor.n_blades) if refine else None
    return fitdata.fit_grid(source, km, explicit=explicit, n=k_points, steady=steady, what="motion",
                            beta=beta), explicit


def gust_grid(source: AeroSource, gust_k_max: float | None, default_k_max: float, explicit: bool,
              steady, beta: NDArray | None = None, refine_step: float | None = None) -> FitGrid:
    """The gust fit's grid: 61 points up to `gust_k_max` (None: `default_k_max`).

    Parameters
    ----------
    source : AeroSource
    gust_k_max : float or None
    default_k_max : float
        The caller's default range (the real-root fit: 4× the motion range; the complex poles: 1×).
    explicit : bool
        Whether the motion range was given; a given gust range is explicit only then.
    steady
        The k = 0 handling passed to :func:`fitdata.fit_grid`.
    beta : ndarray, optional
        The rotor's interblade phases: refine an operator's grid at its branch points
        (:func:`fitrefine.refine_grid`).
    refine_step : float, optional
        The refinement's h (the motion grid's, so that both grids share their refinement points).

    Returns
    -------
    FitGrid
    """
    gk = gust_k_max if gust_k_max is not None else default_k_max
    return fitdata.fit_grid(source, gk, explicit=gust_k_max is not None and explicit, n=61,
                            steady=steady, what="gust", beta=beta, refine_step=refine_step)


def steady_trends(motion, gust, mgrid: FitGrid, ggrid: FitGrid) -> dict:
    """How far each part's k = 0 value lies from the trend of its data (``fitdata.trend_distance``).

    Parameters
    ----------
    motion, gust : fit
        The two fitted parts (anything with ``evaluate``, ``k`` and ``data``).
    mgrid, ggrid : FitGrid
        Their grids.

    Returns
    -------
    dict
        ``{"motion": ..., "gust": ...}``.
    """
    trend = {}
    for part, f, g in (("motion", motion, mgrid), ("gust", gust, ggrid)):
        d = f.data[f.k.size - g.k_source.size:]
        sel = slice(None)
        if getattr(g, "wave_valid", None) is not None:     # the k that hold every wave
            sel = g.wave_valid[g.k.size - g.k_source.size:].all(axis=1)
        trend[part] = fitdata.trend_distance(f.evaluate(np.zeros(1))[0], g.k_source[sel], d[sel])
    return trend


def check_noise(noise: float | None) -> None:
    """Refuse a noise level outside (0, 1) (FitError), None allowed.

    Parameters
    ----------
    noise : float or None
    """
    if noise is not None and not (math.isfinite(noise) and 0 < noise < 1):
        raise FitError(f"noise must be a relative level in (0, 1), got {noise!r}")


def fit_rotor_real(rotor: Rotor, source: AeroSource, method: str = "auto", lags: int = 4,
                   k: NDArray | None = None, k_max: float | None = None, gust_k_max: float | None = None,
                   gust_lags: int | None = None, exact_k0: bool = True, steady: str = "auto",
                   noise: float | None = None, k_points: int = 41, **options) -> RotorFit:
    """The real-root families (``roger``, ``roger-opt``, ``seed``, ``minimum-state``) of
    :func:`cascade_sim.statespace.fit_rotor_aero`, which documents every parameter and is the
    one to call (it adds the complex-pole family and the fit cache).

    Parameters
    ----------
    rotor, source, method, lags, k, k_max, gust_k_max, gust_lags, exact_k0, steady, noise, k_points, options
        As :func:`cascade_sim.statespace.fit_rotor_aero`; ``options["gust_poles"]``: the gust
        fit's lag roots, held fixed (a Roger fit of the gust column on them).

    Returns
    -------
    RotorFit
    """
    options.pop("tol", None)
    options.pop("cutoff_poles", None)
    gust_poles = options.pop("gust_poles", None)
    check_noise(noise)
    d = rotor.n_dof
    mgrid, explicit = motion_grid(rotor, source, k, k_max, k_points, steady)
    motion = _fit_part(rotor, source, mgrid, slice(0, d), method, lags, exact_k0,
                       steady_zero_columns(rotor), noise, **options)
    ggrid = gust_grid(source, gust_k_max, 4.0 * float(mgrid.k.max()), explicit, steady)
    gmethod = "roger-opt" if method in ("roger", "roger-opt") else method
    gkw = {}
    if gust_poles is not None:  # given gust lag roots, held fixed (speedfit: one set of roots along a line)
        gmethod, gkw = "roger", {"poles": np.asarray(gust_poles, dtype=float)}
        gust_lags = int(np.size(gust_poles))
    gust = _fit_part(rotor, source, ggrid, slice(d, d + 1), gmethod, gust_lags or lags + 2, exact_k0,
                     None, noise, proper_columns=True, **gkw)
    trend = steady_trends(motion, gust, mgrid, ggrid)
    rf = RotorFit(motion=motion, gust=gust, dofs=rotor.dofs, n_blades=rotor.n_blades,
                  motion_grid=mgrid, gust_grid=ggrid, steady_vs_trend=trend, noise=noise)
    check_conditioning(rf)
    check_accuracy(rf)
    return rf


def _lag_amplitude(f: rfa.RationalFit) -> tuple[float, float]:
    """(largest lag amplitude |D| of the influence fit, largest |Q| of the data)."""
    inf = RotorFit._inf(f)
    return (float(np.max(np.abs(inf.D))) if inf.n_states else 0.0), float(np.max(np.abs(f.data)))


def check_accuracy(rf: RotorFit, limit: float = 0.25) -> None:
    """Warn when a fit misses its data by more than ``limit`` of the largest coefficient
    (max over k, normalised by max |k²A|): such a model does not represent the aerodynamics
    (e.g. the square-root jumps of a supersonic cascade's coefficients at acoustic cut-offs)."""
    for part, f in (("motion", rf.motion), ("gust", rf.gust)):
        if f.max_norm > limit:
            warnings.warn(f"the {part} fit misses its data by up to {f.max_norm:.0%} of the largest coefficient "
                          f"(rms {f.rms_norm:.1%}): the state-space model (time simulation, FMU) does not "
                          "represent these aerodynamics. Try: more lags (--lags), method 'minimum-state', "
                          "or a narrower k range (--k-max)", FitWarning, stacklevel=3)


def check_conditioning(rf: RotorFit, limit: float = 1e3) -> None:
    """Warn when a fit's lag amplitudes dwarf the data: near-coalescing roots with large
    cancelling amplitudes give a nearly defective, badly scaled state matrix."""
    for part, f in (("motion", rf.motion), ("gust", rf.gust)):
        inf = RotorFit._inf(f)
        amp, scale = _lag_amplitude(f)
        if amp > limit * scale:
            warnings.warn(f"the {part} fit has lag amplitudes {amp:.3g}, {amp / scale:.3g}× the data "
                          f"(roots {np.array2string(inf.lag_roots[:8], precision=4)}): the state-space model "
                          "will be badly conditioned. Try: fewer lags (--lags), method 'minimum-state', "
                          "a narrower k range (k_max), or declare the data's noise level (noise)",
                          FitWarning, stacklevel=3)


# ---------------------------------------------------------------------------- assembly
