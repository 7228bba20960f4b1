"""The augmented rotor model as a ``control.StateSpace`` (seed eq.71-81), in SI time.

Aerodynamics.  The travelling-wave coefficients Q(β_n, k) = k²A(β_n, k) (rows: the
force on (h, α), columns: the rotor's DOFs and the gust w/U; A = diag(-1,1)ℓ, see
:mod:`cascade_sim.rotor`) are fitted by :func:`fit_rotor_aero` with a rational
function of p = sb/U (:mod:`cascade_sim.rfa`); the fit is made on the influence
coefficients L_r (eq.20), which are real operators, so that in blade coordinates
the force on blade a is

    f_a/(πρU²) = Σ_b Q_{(a-b) mod N}(p) u_b,     u_b = [q_b (h/b, α), w_b/U]

with Q_r(p) = D0_r + D1_r s + D2_r s² + C_r x (lag states x of every blade, driven
by q̇ for the motion columns — seed eq.74, ẋ = -(U/b)γx + q̇ — and by w itself
for the gust column, so no ẇ is needed).

Structure (per blade i, SI, q = [h, α], h down, α nose up)::

    (1+ε_i) [[m, S], [S, I]] q̈ + C_i q̇ + (1+δ_i) diag(m ω_h², I ω_α²) q = F_ext + F_aero

with S = m x_α b, I = m r_α² b².  Structural damping g is hysteretic in the
frequency domain; here it is the **equivalent viscous damping at each blade's
own natural frequency**: c_ij = g_j k_ij/ω_ij with ω_ij = ω_j sqrt((1+δ_i)/(1+ε_i))
the uncoupled frequency of DOF j of blade i (exact at that frequency only).  Blades
coupled structurally (disk, shroud) get modal damping on the assembly's own modes
instead, each mode's viscous damping equal to its hysteretic loss at its own frequency
(:func:`structural_matrices`, :func:`modal_damping`).

Signal names (python-control reserves "." for ``system.signal``, so the names are
python-control vector signals: ``interconnect(..., outputs="blade_h")`` takes every
blade).  States: ``blade_h[i]``, ``blade_alpha[i]`` (m, rad), ``blade_h_dot[i]``,
``blade_alpha_dot[i]``, then ``lag{i}[m]`` (the aerodynamic lag states of blade i).
Inputs: ``force_h[i]`` (N/m, along h), ``force_alpha[i]`` (N·m/m, nose up),
``gust_w[i]`` (m/s, the upwash arriving at blade i's leading edge).  Outputs: the
displacements and velocities (named as the states) and the aerodynamic ``lift[i]``
(N/m, up) and ``moment[i]`` (N·m/m, nose up about the elastic axis).

A spanwise blade (beam or FE modes, P modes) has the same structure in its modal
coordinates η_p (M = m_R b_R² L_R M̂, K likewise, :mod:`cascade_sim.structure.blade`):
states ``blade_q{p}[i]`` and ``blade_q{p}_dot[i]`` (p = 1..P, the dimensionless modal
amplitudes), inputs ``force_q{p}[i]`` (the generalised force of mode p, N·m per unit
amplitude) and ``gust_w[i]``, outputs the states, the aerodynamic generalised forces
``force_aero_q{p}[i]``, and the physical plunge and pitch ``station{s}_h[i]``,
``station{s}_alpha[i]`` of the chosen stations (default the tip).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np
from numpy.typing import NDArray

from . import _compat, fitcache
from .aero.source import AeroSource
from .config import Model
from .errors import FitError, ModelError

if TYPE_CHECKING:  # python-control is imported where a model is built (layering_rules._CONTROL)
    import control as ct
from .rotor import Rotor
from .structure.blade import SECTION_SYMBOL
from .transforms import circulant
from .errors import RangeWarning
from .transforms import block_diag_stack
from .rotorfit import (  # noqa: F401 (re-exported: the fit's public names, as before the split)
    RotorFit, default_k_grid, default_k_max, fit_rotor_real, rotor_aero_data, steady_zero_columns)
from .statespace_poles import fit_rotor_auto
from .cutoff_order import CUTOFF_POLES
from .rfa.poles import DEFAULT_TOL


class _DofNames(dict):
    """Signal symbol of a blade coordinate: bending → h, torsion → alpha, mode<p> → q<p>."""

    def __missing__(self, key: str) -> str:
        if isinstance(key, str) and key.startswith("mode") and key[4:].isdigit():
            return "q" + key[4:]
        raise KeyError(key)


DOF_NAME = _DofNames(SECTION_SYMBOL)


# a content-hash cache of every fit family (cascade_sim.fitcache; cache=False: off); the
# complex-pole options at their defaults are the unset fit's entry
@fitcache.cached(defaults={"cutoff_poles": CUTOFF_POLES, "tol": DEFAULT_TOL})
def fit_rotor_aero(rotor: Rotor, source: AeroSource, method: str = "auto", lags: int = 4,
                   k: NDArray | None = None, k_max: float | None = None, gust_k_max: float | None = None,
                   gust_lags: int | None = None, exact_k0: bool = True, steady: str = "auto",
                   noise: float | None = None, k_points: int = 41, **options) -> RotorFit:
    """Fit the rotor's aerodynamics: the motion columns, and the gust column (proper) separately.

    The grids follow :mod:`cascade_sim.fitdata`: a tabulated source is fitted on its own
    k points and never beyond them; without a k = 0 point its steady limit is
    extrapolated from the lowest points (``steady="auto"``) or left to the fit
    (``"free"``).  The result knows its valid range (:attr:`RotorFit.k_max`).

    Parameters
    ----------
    method : {"auto", "poles", "roger", "roger-opt", "seed", "minimum-state"}
        ``"auto"`` (default): ``"roger-opt"`` when within 5 ``tol`` (every incompressible
        rotor, bit for bit as before), otherwise ``"poles"``, the complex poles per
        travelling wave of :mod:`cascade_sim.rfa.poles` (:mod:`cascade_sim.statespace_poles`;
        options ``tol``, ``max_poles``, ``damping_floor``, ``cutoff_poles``: the cut-off floor of
        :mod:`cascade_sim.cutoff_order`, default 30, 1 off; the real-root families ignore
        ``tol`` and ``cutoff_poles``).
    lags : int
        Lag roots (Roger, seed) or lag states (minimum-state) of the motion fit.
    k : array, optional
        The reduced-frequency grid of the motion fit (given as is; must lie within the
        source's range); default from :func:`cascade_sim.fitdata.fit_grid`.
    k_max : float, optional
        Its upper end (default max(2, 3·Ω_max·k_R), cut to the data's k_hi).
    gust_k_max : float, optional
        Upper end of the gust fit's grid (default 4·k_max — a sharp-edged gust or a wake
        excites high reduced frequencies — cut to the data's k_hi); ``gust_lags`` default
        ``lags + 2``.
    exact_k0 : bool
        Make both fits exact at k = 0 (the quasi-steady limit) when the grid has k = 0.
    steady : {"auto", "extrapolate", "free"}
        The k = 0 value of data without it (see :mod:`cascade_sim.fitdata`).
    noise : float, optional
        Relative noise level of the data (e.g. 0.01 for 1 %): the k points are weighted
        by their signal-to-noise ratio and the report compares the residual with it.
    k_points : int
        Points of the motion fit's default grid on [0, k_max] for a built-in operator (a
        table is fitted on its own points).
    options
        Passed to :func:`cascade_sim.rfa.fit_rfa` for the motion fit (weights, drop_a2,
        target, poles...).
    """
    if method in ("auto", "poles"):
        return fit_rotor_auto(rotor, source, method, lags=lags, k=k, k_max=k_max, gust_k_max=gust_k_max,
                              gust_lags=gust_lags, exact_k0=exact_k0, steady=steady, noise=noise,
                              k_points=k_points, **options)
    options.pop("tol", None)
    options.pop("cutoff_poles", None)
    return fit_rotor_real(rotor, source, method=method, lags=lags, k=k, k_max=k_max,
                          gust_k_max=gust_k_max, gust_lags=gust_lags, exact_k0=exact_k0,
                          steady=steady, noise=noise, k_points=k_points, **options)


def _names(rotor: Rotor, n_lag: int) -> tuple[list[str], list[str], list[str]]:
    n = rotor.n_blades
    sym = list(rotor.dof_symbols)
    q = [f"blade_{s}[{i}]" for i in range(n) for s in sym]
    qd = [f"blade_{s}_dot[{i}]" for i in range(n) for s in sym]
    lag = [f"lag{i}[{m}]" for i in range(n) for m in range(n_lag)]
    inputs = [f"force_{s}[{i}]" for i in range(n) for s in sym] + [f"gust_w[{i}]" for i in range(n)]
    outputs = q + qd + [f"{name}[{i}]" for name, _ in rotor.blade.row_outputs for i in range(n)]
    return q + qd + lag, inputs, outputs


def output_rows(rotor: Rotor) -> tuple[NDArray, NDArray]:
    """Rows of the aerodynamic force (blade-major, R per blade) giving the force outputs, grouped
    by output name (all blades' lifts, then moments...), and their signs."""
    n, R = rotor.n_blades, rotor.n_force_rows
    order = np.concatenate([np.arange(n) * R + r for r in range(R)])
    sign = np.repeat([sg for _, sg in rotor.blade.row_outputs], n)[:, None]
    return order, sign


def structural_matrices(rotor: Rotor) -> tuple[NDArray, NDArray, NDArray]:
    """SI mass, equivalent-viscous damping and stiffness matrices (N·d × N·d, blade-major).

    Uncoupled blades: the hysteretic loss factor g of each blade coordinate becomes the
    viscous c = g k/ω at that coordinate's uncoupled frequency ω (the same dissipation per
    cycle there).

    Structurally coupled blades (:mod:`cascade_sim.structure.coupling`, the coupling's SI
    ΔM, ΔK added with the blades' row and column scaling): the assembly's modes are not the
    blade coordinates' — the coupling stiffens some of them well above the blade's
    frequencies — so the damping is **modal damping on the assembly's undamped modes**
    (:func:`modal_damping`): C = M Φ diag(φ_mᵀ G φ_m/ω_m) Φᵀ M with K Φ = M Φ diag(ω_m²),
    Φᵀ M Φ = I and G = Im K(1 + jg, 1 + jg_c) the hysteretic part of the whole stiffness
    (the blades' g and the coupling's g_c).  Each mode's viscous damping at its own
    frequency then dissipates what its hysteretic loss does (ζ_m = φ_mᵀGφ_m/(2ω_m²);
    g/2 for every mode when g = g_c everywhere); the cross-mode terms φ_mᵀGφ_n, m ≠ n,
    are dropped (zero when g = g_c everywhere, since then G = gK).
    """
    m = rotor.mass
    # nondimensional rows are the equations divided by m·force_scale (section: h by m b, α by
    # m b²; modal: m_R b_R² L_R), columns act on q_nd = q_SI/si_scale:
    # M_SI = diag(force_scale)·m·M̂·diag(1/si_scale) (and the same for K)
    rs = rotor.force_scale()[rotor.dof_indices]
    cs = 1.0 / rotor.si_scale()
    sc = (rs[:, None] * cs[None, :])[None]
    Ms = rotor.mass_blocks() * m * sc
    Ks = rotor.stiffness_blocks(hysteretic=False) * m * rotor.omega_ref**2 * sc
    M, K = block_diag_stack(Ms), block_diag_stack(Ks)
    if rotor.coupling is None:
        kd = np.einsum("ijj->ij", Ks)
        w_dof = np.sqrt(kd / np.einsum("ijj->ij", Ms))  # uncoupled frequency of each DOF of each blade
        Cs = np.zeros_like(Ks)
        idx = np.arange(rotor.n_dof)
        Cs[:, idx, idx] = rotor.damping[None, :] * kd / w_dof  # c = g k / ω
        return M, block_diag_stack(Cs), K
    full = np.tile(rs, rotor.n_blades)[:, None] * np.tile(cs, rotor.n_blades)[None, :]
    dm, dk = rotor.coupling.blade_matrices(hysteretic=True)
    M = M + dm.real * m * full
    K = K + dk.real * m * rotor.omega_ref**2 * full
    # the hysteretic part of the whole SI stiffness: the blades' g (per coordinate) and g_c
    G = np.imag(rotor.stiffness_matrix(hysteretic=True)) * m * rotor.omega_ref**2 * full
    return M, modal_damping(M, K, G), K


def modal_damping(M: NDArray, K: NDArray, G: NDArray, cluster: float = 1e-8) -> NDArray[np.float64]:
    """Viscous damping equivalent, mode by mode, to a hysteretic damping G (K + jG).

    With the undamped modes K φ_m = ω_m² M φ_m, Φᵀ M Φ = I::

        C = M Φ diag(c_m) Φᵀ M,    c_m = φ_mᵀ G φ_m / ω_m,

    so that φ_mᵀ C φ_m ω_m = φ_mᵀ G φ_m: each mode's viscous dissipation per cycle at its
    own frequency equals its hysteretic one (ζ_m = φ_mᵀGφ_m/(2ω_m²)).  The cross-mode
    terms φ_mᵀ G φ_n (m ≠ n) are dropped; inside a group of (nearly) coincident
    frequencies (a tuned rotor's ±n nodal-diameter pairs: relative spread below
    ``cluster``) the modes are first rotated to diagonalise G there, so that the result
    does not depend on the eigensolver's arbitrary basis of the group and keeps the
    structure's symmetry (block-circulant for a tuned rotor).

    The whole assembly is solved (one real symmetric N·d problem, milliseconds for the
    sizes here) rather than per nodal diameter: the same result for a tuned rotor, and
    it holds for a mistuned one too, whose modes are not nodal-diameter modes.

    Parameters
    ----------
    M, K : ndarray (n, n)
        Symmetric mass (positive definite) and stiffness (positive definite) matrices.
    G : ndarray (n, n)
        The hysteretic stiffness's imaginary part (its symmetric part is used).
    cluster : float
        Relative frequency spread below which modes count as one degenerate group.

    Returns
    -------
    ndarray (n, n)
        C, symmetric positive semi-definite when G is.
    """
    import scipy.linalg as sla

    M = 0.5 * (M + M.T)
    lam, phi = sla.eigh(0.5 * (K + K.T), M)  # Φᵀ M Φ = I
    if lam.min() <= 0:
        raise ModelError(f"modal damping needs a positive definite stiffness (lowest eigenvalue {lam.min():.3e})")
    w = np.sqrt(lam)
    Gs = 0.5 * (G + G.T)
    # groups of coincident frequencies (w is ascending)
    breaks = np.flatnonzero(np.diff(w) > cluster * w[1:]) + 1
    for grp in np.split(np.arange(w.size), breaks):
        if grp.size > 1:
            p = phi[:, grp]
            _, rot = np.linalg.eigh(p.T @ Gs @ p)
            phi[:, grp] = p @ rot
    c = np.einsum("im,ij,jm->m", phi, Gs, phi) / w
    mp = M @ phi
    C = (mp * c[None, :]) @ mp.T
    return 0.5 * (C + C.T)


@dataclass
class AeroPieces:
    """The aerodynamic generalized force of the rotor (R rows per blade, SI)
    F = Fq q + Fqd q̇ + Fqdd q̈ + Fx x + Fw w, and the lag dynamics ẋ = Ax x + Aq q + Aqd q̇ + Bw w."""

    Fq: NDArray
    Fqd: NDArray
    Fqdd: NDArray
    Fx: NDArray
    Fw: NDArray
    Ax: NDArray
    Aq: NDArray
    Aqd: NDArray
    Bw: NDArray
    n_lag: int


def aero_pieces(rotor: Rotor, fit: RotorFit) -> AeroPieces:
    U, rho, b = rotor.velocity, rotor.density, rotor.semi_chord
    n, d, R = rotor.n_blades, rotor.n_dof, rotor.n_force_rows
    if fit.n_blades != n or fit.dofs != rotor.dofs:
        raise FitError(f"the fit was made for {fit.n_blades} blades with DOFs {list(fit.dofs)}, "
                       f"the rotor has {n} blades with DOFs {list(rotor.dofs)}")
    lm, lg = fit.lag_systems(U / b)
    if np.any(lg.B1):
        raise FitError("the gust column must be fitted proper (no ẇ input)")
    Sq = np.tile(1.0 / rotor.si_scale(), n)[None, :]  # q_nd = Sq·q_si
    fs = np.tile(rotor.force_scale(), n)[:, None] * (np.pi * rho * U * U)  # SI force = πρU² diag(scale) f_nd
    eye = np.eye(n)
    circ = lambda X: circulant(np.real(X))  # (N, R, c) → (R·N, N·c)
    # lag dynamics per blade (real families: kron(I, X)) or per influence block r (the
    # complex-pole family, rfa.poles: X of shape (N, ·, ·), block circulant)
    blk = lambda X: circ(X) if np.ndim(X) == 3 else np.kron(eye, X)
    nxm, nxg = lm.A.shape[-1], lg.A.shape[-1]
    # per blade the lag states are [motion (nxm), gust (nxg)]; interleave with kron blocks
    Fx = np.zeros((R * n, n * (nxm + nxg)))
    Fx_m, Fx_g = fs * circ(lm.C), fs * circ(lg.C)
    nl = nxm + nxg
    cols_m = (np.arange(n)[:, None] * nl + np.arange(nxm)[None, :]).ravel()
    cols_g = (np.arange(n)[:, None] * nl + nxm + np.arange(nxg)[None, :]).ravel()
    Fx[:, cols_m], Fx[:, cols_g] = Fx_m, Fx_g
    Ax = np.zeros((n * nl, n * nl))
    Ax[np.ix_(cols_m, cols_m)] = blk(lm.A)
    Ax[np.ix_(cols_g, cols_g)] = blk(lg.A)
    Aq = np.zeros((n * nl, n * d)); Aqd = np.zeros((n * nl, n * d)); Bw = np.zeros((n * nl, n))
    Aq[cols_m] = blk(lm.B0) * Sq
    Aqd[cols_m] = blk(lm.B1) * Sq
    Bw[cols_g] = blk(lg.B0) / U
    return AeroPieces(Fq=fs * circ(lm.D0) * Sq, Fqd=fs * circ(lm.D1) * Sq, Fqdd=fs * circ(lm.D2) * Sq,
                       Fx=Fx, Fw=fs * circ(lg.D0) / U, Ax=Ax, Aq=Aq, Aqd=Aqd, Bw=Bw, n_lag=nl)


def check_modes_in_range(rotor: Rotor, fit: RotorFit) -> bool:
    """Warn (:class:`~cascade_sim.errors.RangeWarning`) when a blade's natural frequency lies
    above the fit's valid range k_max·U/b at the rotor's velocity: the model's own dynamics
    would be extrapolated (a table fitted to k_max used at too low a velocity).  Returns
    True when every blade frequency is inside."""
    f_lim = fit.valid_frequency(rotor.velocity, rotor.semi_chord) / (2 * math.pi)
    f_max = rotor.max_frequency() * rotor.omega_ref / (2 * math.pi)
    if f_max <= f_lim:
        return True
    u_min = 2 * math.pi * f_max * rotor.semi_chord / fit.k_max
    warnings.warn(f"the highest blade frequency {f_max:.6g} Hz lies above the aerodynamic fit's valid "
                  f"range {f_lim:.6g} Hz at U = {rotor.velocity:g} m/s (k_max = {fit.k_max:.4g}): the "
                  f"model is valid for U ≥ {u_min:.6g} m/s", RangeWarning, stacklevel=3)
    return False


def rotor_statespace(model: Model | Rotor, fit: RotorFit | None, velocity: float | None = None,
                     density: float | None = None, name: str | None = None,
                     stations: Sequence[int] | None = None) -> ct.StateSpace:
    """The augmented rotor model (module docstring) as a ``control.StateSpace``.

    Parameters
    ----------
    model : Model or Rotor
    fit : RotorFit or None
        The fitted aerodynamics (:func:`fit_rotor_aero`); ``None`` gives the structure
        in vacuum (no aerodynamic forces; ``lift``/``moment`` outputs are zero).  A blade
        frequency above the fit's valid range k_max·U/b raises a RangeWarning
        (:func:`check_modes_in_range`).
    velocity, density : float, optional
        Flow velocity (m/s) and density (kg/m³); default the model's.  The fit is in
        p = sb/U and does not change with them.
    stations : sequence of int, optional
        Spanwise stations whose physical plunge and pitch are outputs,
        ``station{s}_h[i]`` (m, down) and ``station{s}_alpha[i]`` (rad, nose up), the mode
        shapes times the modal coordinates; default the tip station for a spanwise blade,
        none for the typical section (whose coordinates are h and α already).

    Returns
    -------
    control.StateSpace
        States [q, q̇, lags], inputs [forces, gusts], outputs [q, q̇, lift, moment].
    """
    rotor = Rotor.from_model(model) if isinstance(model, Model) else model
    rotor = rotor.with_flow(velocity=velocity, density=density)
    n, d, R = rotor.n_blades, rotor.n_dof, rotor.n_force_rows
    nq = n * d
    M, C, K = structural_matrices(rotor)
    if fit is not None:
        check_modes_in_range(rotor, fit)
        ap = aero_pieces(rotor, fit)
    else:
        z = lambda r, c: np.zeros((r, c))
        ap = AeroPieces(z(R * n, nq), z(R * n, nq), z(R * n, nq), z(R * n, 0), z(R * n, n),
                         z(0, 0), z(0, nq), z(0, nq), z(0, n), 0)
    nlag = ap.Ax.shape[0]
    ns = 2 * nq + nlag
    sel = (np.arange(n)[:, None] * R + rotor.dof_indices[None, :]).ravel()  # equations of the DOFs
    Mi = np.linalg.inv(M - ap.Fqdd[sel])
    A = np.zeros((ns, ns))
    A[:nq, nq:2 * nq] = np.eye(nq)
    A[nq:2 * nq, :nq] = Mi @ (ap.Fq[sel] - K)
    A[nq:2 * nq, nq:2 * nq] = Mi @ (ap.Fqd[sel] - C)
    A[nq:2 * nq, 2 * nq:] = Mi @ ap.Fx[sel]
    A[2 * nq:, :nq] = ap.Aq
    A[2 * nq:, nq:2 * nq] = ap.Aqd
    A[2 * nq:, 2 * nq:] = ap.Ax
    B = np.zeros((ns, nq + n))
    B[nq:2 * nq, :nq] = Mi
    B[nq:2 * nq, nq:] = Mi @ ap.Fw[sel]
    B[2 * nq:, nq:] = ap.Bw
    # outputs: q, q̇, then the aerodynamic forces of every blade (q̈ eliminated): section
    # lift = -F_h and moment = F_α; modal blade: the generalised force of each mode
    CF = np.hstack([ap.Fq, ap.Fqd, ap.Fx]) + ap.Fqdd @ A[nq:2 * nq]
    DF = np.hstack([np.zeros((R * n, nq)), ap.Fw]) + ap.Fqdd @ B[nq:2 * nq]
    order, sign = output_rows(rotor)
    Cout = np.vstack([np.eye(2 * nq, ns), sign * CF[order]])
    Dout = np.vstack([np.zeros((2 * nq, nq + n)), sign * DF[order]])
    states, inputs, outputs = _names(rotor, ap.n_lag)
    rows, names = station_outputs(rotor, stations)
    Cout = np.vstack([Cout, np.hstack([rows, np.zeros((rows.shape[0], ns - nq))])])
    Dout = np.vstack([Dout, np.zeros((rows.shape[0], nq + n))])
    import control as ct

    return ct.ss(A, B, Cout, Dout, inputs=inputs, outputs=outputs + names, states=states, name=name or "rotor")


def station_outputs(rotor: Rotor, stations: Sequence[int] | None = None) -> tuple[NDArray, list[str]]:
    """Rows (n_out, N·d) giving the physical plunge h (m) and pitch α (rad) of chosen stations
    from the SI blade coordinates, and their names ``station{s}_h[i]``, ``station{s}_alpha[i]``.

    Default: the tip station of a spanwise blade, none for the typical section.
    """
    n = rotor.n_blades
    if stations is None:
        stations = () if rotor.blade.kind == "section" else (-1,)
    n_st = rotor.blade.stations.n_stations
    rows, names = [np.zeros((0, rotor.size))], []
    for s_ in stations:
        if not -n_st <= int(s_) < n_st:
            raise ModelError(f"station {s_!r} is not a station index in [-{n_st}, {n_st - 1}]")
        shp = rotor.station_displacements(int(s_))  # (2, d) per unit SI coordinate
        for c, comp in enumerate(("h", "alpha")):
            rows.append(np.kron(np.eye(n), shp[c][None, :]))  # (N, N·d)
            names += [f"station{int(s_) % n_st}_{comp}[{i}]" for i in range(n)]
    return np.vstack(rows), names


# ---------------------------------------------------------------------------- aero alone
def aero_statespace(rotor: Rotor | Model, fit: RotorFit, velocity: float | None = None,
                    density: float | None = None, name: str | None = None) -> ct.StateSpace:
    """The aerodynamic operator alone: blade motion (q, q̇, q̈) and gust → lift and moment.

    Inputs ``motion_h[i]``, ``motion_h_dot[i]``, ``motion_h_ddot[i]`` (and ``alpha``),
    ``gust_w[i]`` (SI); outputs ``lift[i]`` (N/m, up), ``moment[i]`` (N·m/m, nose up);
    states ``lag{i}[m]``.  For indicial tests (Wagner: a plunge ramp; Küssner: a
    sharp-edged gust) with the structure clamped.
    """
    rotor = Rotor.from_model(rotor) if isinstance(rotor, Model) else rotor
    rotor = rotor.with_flow(velocity=velocity, density=density)
    n = rotor.n_blades
    ap = aero_pieces(rotor, fit)
    B = np.hstack([ap.Aq, ap.Aqd, np.zeros_like(ap.Aq), ap.Bw])
    C = ap.Fx
    D = np.hstack([ap.Fq, ap.Fqd, ap.Fqdd, ap.Fw])
    order, sign = output_rows(rotor)
    C, D = sign * C[order], sign * D[order]
    sym = list(rotor.dof_symbols)
    inputs = ([f"motion_{s}[{i}]" for i in range(n) for s in sym]
              + [f"motion_{s}_dot[{i}]" for i in range(n) for s in sym]
              + [f"motion_{s}_ddot[{i}]" for i in range(n) for s in sym]
              + [f"gust_w[{i}]" for i in range(n)])
    outputs = [f"{name}[{i}]" for name, _ in rotor.blade.row_outputs for i in range(n)]
    states = [f"lag{i}[{m}]" for i in range(n) for m in range(ap.n_lag)]
    import control as ct

    return ct.ss(ap.Ax, B, C, D, inputs=inputs, outputs=outputs, states=states, name=name or "aero")


def __getattr__(name: str):
    # one-release shim: statespace_eigen and statespace_evaluator moved up to
    # cascade_sim.stability.statespace_eigen (an analysis; statespace imports no analysis)
    return _compat.moved_name(__name__, name)
