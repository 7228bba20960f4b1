"""One blade as P generalised coordinates: the interface between the blade models and the rotor.

A blade is its modes (docs/design.md, "The P-mode interface"): the nondimensional mass
and stiffness matrices M̂, K̂ (P×P) of its generalised coordinates, their
hysteretic damping g, and each coordinate's plunge h (m) and pitch α (rad) at the
spanwise stations.  Three blade models yield it:

- the typical section (:func:`section_blade`): one station, the coordinates
  q = [h/b, α] (or one of them), M̂ = [[1, x_α], [x_α, r_α²]], K̂ =
  diag(ω_h², r_α²ω_α²)/ω_R² (eq.32-33), forces [-L/b, M/b²] on two rows;
- the spanwise beam (``[blade] model = "beam"``, :mod:`.beam`): its first P modes;
- modes given directly (``[blade] model = "modes"``, :mod:`.modes`).

For the modal blades (eq.45-53) the coordinates are the modal amplitudes η_p
(dimensionless, each mode scaled to the modal mass m_R b_R² L_R, so M̂ = I and
K̂ = diag(ω_p²/ω_R²)), the generalised forces F_p = Σ_s Δr_s (−L_s h_p,s + M_s α_p,s)
(eq.49, 54), and the nondimensionalisation uses a reference station (semi-chord
b_R, mass per span m_R, relative velocity U_R, density ρ_R) and the span L_R::

    M_SI = m_R b_R² L_R M̂,   K_SI = m_R b_R² L_R ω_R² K̂,   F = πρ_R U_R² b_R² L_R Q η

so that eq.63, Ω²(M̂ + A/μ) q̄ = K̂ q̄ with μ = m_R/(πρ_R b_R²), holds unchanged.
The typical section is the special case b_R = b, L_R = 1 (per unit span).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import ModelError

SECTION_DOF_INDEX = {"bending": 0, "torsion": 1}
SECTION_SYMBOL = {"bending": "h", "torsion": "alpha"}


@dataclass(frozen=True)
class Stations:
    """Spanwise stations of a blade and its coordinates' shapes there.

    Attributes
    ----------
    radius, semi_chord, elastic_axis, width : ndarray (S,)
        r_s (m), b_s (m), a_s (semi-chords aft of mid-chord), strip width Δr_s (m).
    h, alpha : ndarray (S, P)
        Plunge (m, down) and pitch (rad, nose up) of each generalised coordinate (per unit).
    velocity_ratio, density_ratio, gust_shape : ndarray (S,)
        U_s/U_R, ρ_s/ρ_R, and the spanwise shape of the gust (w_s = gust_shape_s · w).
    gap_chord, stagger : ndarray (S,) or None
        Cascade geometry per station (flat-plate cascade), None for an isolated airfoil.
    mach : ndarray (S,) or None
        Relative Mach number per station (flat-plate cascade), None: ``[aero] mach``.
    """

    radius: NDArray[np.float64]
    semi_chord: NDArray[np.float64]
    elastic_axis: NDArray[np.float64]
    width: NDArray[np.float64]
    h: NDArray[np.float64]
    alpha: NDArray[np.float64]
    velocity_ratio: NDArray[np.float64]
    density_ratio: NDArray[np.float64]
    gust_shape: NDArray[np.float64]
    gap_chord: NDArray[np.float64] | None = None
    stagger: NDArray[np.float64] | None = None
    mach: NDArray[np.float64] | None = None

    @property
    def n_stations(self) -> int:
        return int(self.radius.size)


@dataclass(frozen=True)
class BladeStructure:
    """A blade's P generalised coordinates (module docstring).

    Attributes
    ----------
    kind : {"section", "beam", "modes"}
    dofs : tuple of str
        Coordinate names ("bending"/"torsion" for the section, "mode1".. otherwise).
    symbols : tuple of str
        Their signal symbols ("h", "alpha"; "q1", "q2", ...).
    mass, stiffness : ndarray (P, P)
        M̂ and K̂ (real), nondimensional by m_R (b_R² L_R) and ω_R².
    damping : ndarray (P,)
        Hysteretic loss factor g of each coordinate.
    omega : ndarray (P,)
        Uncoupled natural frequency of each coordinate, rad/s (sqrt(K̂_pp/M̂_pp) ω_R).
    omega_ref : float
        ω_R, rad/s.
    semi_chord, mass_per_span, span : float
        b_R (m), m_R (kg/m), L_R (m; 1 for the section: per unit span).
    si_scale : ndarray (P,)
        q_SI = si_scale · q (the section: h = b·(h/b); modal amplitudes are their own SI value).
    row_select : ndarray (P,) of int
        The aerodynamic force rows that are the coordinates' equations.
    row_scale : ndarray (R,)
        SI generalised force of row r = πρU² row_scale_r · f_r (section: [b, b²]; modal: b_R² L_R).
    row_outputs : tuple of (name, sign)
        The state-space output of each force row (section: lift = −F_h, moment = +F_α).
    stations : Stations
    elastic_axis, static_unbalance, radius_of_gyration : float
        Of the reference section.
    """

    kind: str
    dofs: tuple[str, ...]
    symbols: tuple[str, ...]
    mass: NDArray[np.float64]
    stiffness: NDArray[np.float64]
    damping: NDArray[np.float64]
    omega: NDArray[np.float64]
    omega_ref: float
    semi_chord: float
    mass_per_span: float
    span: float
    si_scale: NDArray[np.float64]
    row_select: NDArray[np.int64]
    row_scale: NDArray[np.float64]
    row_outputs: tuple[tuple[str, float], ...]
    stations: Stations
    elastic_axis: float = 0.0
    static_unbalance: float = 0.0
    radius_of_gyration: float = 0.0
    reference_station: int = 0

    @property
    def n_dof(self) -> int:
        return len(self.dofs)

    @property
    def n_rows(self) -> int:
        return int(self.row_scale.size)

    @property
    def modal_mass_unit(self) -> float:
        """m_R b_R² L_R (kg·m²): the unit of M̂ (module docstring; the section's L = 1 m)."""
        return self.mass_per_span * self.semi_chord**2 * self.span


def section_blade(dofs: tuple[str, ...], semi_chord: float, mass: float, elastic_axis: float,
                  static_unbalance: float, radius_of_gyration: float, omega: NDArray,
                  damping: NDArray) -> BladeStructure:
    """The typical section (eq.32-33) as a :class:`BladeStructure` (module docstring).

    ω_R is the torsion frequency when the blade has torsion, else the bending frequency.

    Parameters
    ----------
    dofs : tuple of str
        ``("torsion",)``, ``("bending",)`` or ``("bending", "torsion")``.
    semi_chord : float
        b (m).
    mass : float
        m (kg/m).
    elastic_axis : float
        a, semi-chords aft of mid-chord.
    static_unbalance : float
        x_α (semi-chords).
    radius_of_gyration : float
        r_α (semi-chords).
    omega : numpy.ndarray
        The uncoupled natural frequencies of ``dofs`` (rad/s).
    damping : numpy.ndarray
        Hysteretic g per DOF.

    Returns
    -------
    BladeStructure
    """
    idx = np.array([SECTION_DOF_INDEX[d] for d in dofs])
    omega = np.asarray(omega, dtype=float)
    w_ref = float(omega[list(dofs).index("torsion")] if "torsion" in dofs else omega[0])
    x, r2 = static_unbalance, radius_of_gyration**2
    full_m = np.array([[1.0, x], [x, r2]])
    Mh = full_m[np.ix_(idx, idx)]
    Kh = np.diag(np.array([1.0, r2])[idx] * (omega / w_ref) ** 2)
    b = semi_chord
    plunge = idx == SECTION_DOF_INDEX["bending"]
    h = np.where(plunge, b, 0.0)[None, :]
    al = (~plunge).astype(float)[None, :]
    one = np.ones(1)
    st = Stations(radius=np.zeros(1), semi_chord=b * one, elastic_axis=elastic_axis * one, width=one,
                  h=h, alpha=al, velocity_ratio=one, density_ratio=one, gust_shape=one)
    return BladeStructure(kind="section", dofs=tuple(dofs), symbols=tuple(SECTION_SYMBOL[d] for d in dofs),
                          mass=Mh, stiffness=Kh, damping=np.asarray(damping, dtype=float), omega=omega,
                          omega_ref=w_ref, semi_chord=b, mass_per_span=mass, span=1.0,
                          si_scale=np.where(plunge, b, 1.0), row_select=idx,
                          row_scale=np.array([b, b * b]), row_outputs=(("lift", -1.0), ("moment", 1.0)),
                          stations=st, elastic_axis=elastic_axis, static_unbalance=x,
                          radius_of_gyration=radius_of_gyration)


def modal_blade(kind: str, omega: NDArray, modal_mass: NDArray, damping: NDArray, stations: Stations,
                mass_per_span: float, reference_station: int = -1, reference_mode: int = 0,
                span: float | None = None, names: tuple[str, ...] | None = None) -> BladeStructure:
    """A blade of P modes (eq.45-53) as a :class:`BladeStructure` (module docstring).

    Parameters
    ----------
    kind : str
        ``"beam"`` or ``"modes"`` (where the modes came from).
    omega : (P,) natural frequencies, rad/s.
    modal_mass : (P,) modal masses of the shapes in ``stations`` (kg·m² per unit amplitude²).
    damping : (P,) hysteretic g per mode.
    stations : Stations
        With the shapes ``h`` (m) and ``alpha`` (rad) of the modes as given; they are
        rescaled here so that every mode's modal mass is m_R b_R² L_R (M̂ = I).
    mass_per_span : float
        m_R (kg/m) at the reference station.
    reference_station : int
        Index of the station giving b_R (and, through the flow, U_R and ρ_R); default the tip.
    reference_mode : int
        Index of the mode whose frequency is ω_R.
    span : float, optional
        L_R; default the sum of the strip widths.
    names : tuple of str, optional
        The coordinates' names (default ``mode1``, ``mode2``, ...).

    Returns
    -------
    BladeStructure
    """
    omega = np.asarray(omega, dtype=float)
    P = omega.size
    mm = np.asarray(modal_mass, dtype=float)
    if mm.shape != (P,) or np.any(mm <= 0) or not np.all(np.isfinite(mm)):
        raise ModelError(f"modal masses must be {P} positive finite numbers, got {mm!r}", key="blade.modal_mass")
    if np.any(omega <= 0) or not np.all(np.isfinite(omega)):
        raise ModelError(f"modal frequencies must be positive and finite, got {omega!r}", key="blade.frequency")
    rs = reference_station % stations.n_stations
    b_r = float(stations.semi_chord[rs])
    L = float(np.sum(stations.width)) if span is None else float(span)
    unit = mass_per_span * b_r * b_r * L
    scale = np.sqrt(unit / mm)
    st = _replace(stations, h=stations.h * scale[None, :], alpha=stations.alpha * scale[None, :])
    w_ref = float(omega[reference_mode])
    names = names or tuple(f"mode{p + 1}" for p in range(P))
    return BladeStructure(kind=kind, dofs=tuple(names), symbols=tuple(f"q{p + 1}" for p in range(P)),
                          mass=np.eye(P), stiffness=np.diag((omega / w_ref) ** 2),
                          damping=np.broadcast_to(np.asarray(damping, dtype=float), (P,)).copy(),
                          omega=omega, omega_ref=w_ref, semi_chord=b_r, mass_per_span=float(mass_per_span),
                          span=L, si_scale=np.ones(P), row_select=np.arange(P),
                          row_scale=np.full(P, b_r * b_r * L),
                          row_outputs=tuple((f"force_aero_q{p + 1}", 1.0) for p in range(P)),
                          stations=st, elastic_axis=float(stations.elastic_axis[rs]),
                          reference_station=rs)


def general_blade(mass: NDArray, stiffness: NDArray, damping: NDArray, stations: Stations,
                  mass_per_span: float, omega_ref: float, reference_station: int = -1,
                  span: float | None = None, kind: str = "modes") -> BladeStructure:
    """A blade of P generalised coordinates with full SI mass and stiffness matrices.

    Like :func:`modal_blade` but the coordinates need not be normal modes (M and K
    may be coupled); the shapes in ``stations`` are used as given.  Used to express
    the typical section as a one-station modal blade (the section's mass coupling
    kept in the modal mass matrix, docs/design.md).  Nondimensional as every blade:
    M̂ = M/(m_R b_R² L), K̂ = K/(m_R b_R² L ω_R²), with m_R, b_R at the reference station.

    Parameters
    ----------
    mass, stiffness : ndarray (P, P)
        The SI generalised mass and stiffness matrices (kg·m², N·m per unit amplitude²).
    damping : array_like (P,) or float
        The hysteretic structural damping g of each coordinate.
    stations : Stations
        The spanwise stations and the coordinates' shapes there.
    mass_per_span : float
        m_R, the reference mass per span (kg/m).
    omega_ref : float
        ω_R (rad/s).
    reference_station : int
        The station of b_R and the elastic axis (default the tip).
    span : float, optional
        L (m); default the sum of the stations' widths.
    kind : str
        The blade's kind (``"modes"``).

    Returns
    -------
    BladeStructure
        P coordinates ``mode1..modeP`` (symbols ``q1..qP``), ω_p = ω_R sqrt(K̂_pp/M̂_pp).
    """
    M = np.asarray(mass, dtype=float)
    K = np.asarray(stiffness, dtype=float)
    P = M.shape[0]
    rs = reference_station % stations.n_stations
    b_r = float(stations.semi_chord[rs])
    L = float(np.sum(stations.width)) if span is None else float(span)
    unit = mass_per_span * b_r * b_r * L
    Mh, Kh = M / unit, K / (unit * omega_ref**2)
    om = np.sqrt(np.diag(Kh) / np.diag(Mh)) * omega_ref
    return BladeStructure(kind=kind, dofs=tuple(f"mode{p + 1}" for p in range(P)),
                          symbols=tuple(f"q{p + 1}" for p in range(P)), mass=Mh, stiffness=Kh,
                          damping=np.broadcast_to(np.asarray(damping, dtype=float), (P,)).copy(), omega=om,
                          omega_ref=float(omega_ref), semi_chord=b_r, mass_per_span=float(mass_per_span), span=L,
                          si_scale=np.ones(P), row_select=np.arange(P), row_scale=np.full(P, b_r * b_r * L),
                          row_outputs=tuple((f"force_aero_q{p + 1}", 1.0) for p in range(P)),
                          stations=stations, elastic_axis=float(stations.elastic_axis[rs]), reference_station=rs)


def _replace(obj, **changes):
    import dataclasses

    return dataclasses.replace(obj, **changes)


def mass_ratio(blade: BladeStructure, density: float) -> float:
    """μ = m_R/(πρ_R b_R²)."""
    return blade.mass_per_span / (math.pi * density * blade.semi_chord**2)
