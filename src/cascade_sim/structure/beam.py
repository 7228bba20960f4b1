"""A cantilevered bending-torsion beam (finite elements) and its first P modes (seed eq.41-44).

The blade is a straight spanwise beam from the hub station r_0 (clamped) to the
tip station r_S.  Each node (a station) carries three DOFs::

    w  bending displacement (m, positive down, like the section's h)
    θ  slope dw/dr (rad)
    φ  twist about the elastic axis (rad, positive nose up, like α)

Each element between two stations uses the standard Hermite-cubic bending
interpolation for w, linear interpolation for φ, the section properties
interpolated linearly along the element, and the consistent mass matrix from
the kinetic energy of the section (eq.32 per unit span)::

    T = ½ ∫ (m ẇ² + 2 S ẇ φ̇ + I_α φ̇²) dr,      S = m x_α b
    U = ½ ∫ (EI w''² + GJ φ'²) dr

(x_α > 0: centre of mass aft of the elastic axis, so a nose-up twist moves the
centre of mass down, the same sign as w).  The integrals are evaluated by 4-point
Gauss quadrature, exact for linearly varying properties (polynomials of degree ≤ 7).

Convergence under station refinement (uniform beam, verified in tests/test_beam.py):
the bending frequencies of the Hermite element with consistent mass converge like
h⁴, the torsion frequencies of the linear element like h² (h = element length).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import linalg

from ..errors import ModelError

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(4)


@dataclass(frozen=True)
class BeamStations:
    """Spanwise stations of a cantilevered beam blade (SI, arrays of length S+1, hub first).

    Attributes
    ----------
    radius : m, strictly increasing; the first station is the clamped root.
    semi_chord : b, m.
    elastic_axis : a, semi-chords aft of mid-chord.
    mass : m, kg/m.
    static_unbalance : x_α = S/(m b) (dimensionless, > 0 when the centre of mass is aft of the EA).
    torsional_inertia : I_α about the elastic axis, kg·m²/m.
    EI : bending stiffness, N·m².
    GJ : torsional stiffness, N·m².
    """

    radius: NDArray[np.float64]
    semi_chord: NDArray[np.float64]
    elastic_axis: NDArray[np.float64]
    mass: NDArray[np.float64]
    static_unbalance: NDArray[np.float64]
    torsional_inertia: NDArray[np.float64]
    EI: NDArray[np.float64]
    GJ: NDArray[np.float64]

    def __post_init__(self) -> None:
        n = np.asarray(self.radius).size
        for name in ("radius", "semi_chord", "elastic_axis", "mass", "static_unbalance",
                     "torsional_inertia", "EI", "GJ"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (n,) or not np.all(np.isfinite(v)):
                raise ModelError(f"station column {name!r} must hold {n} finite numbers, got {v!r}",
                                 key=f"stations.{name}")
            object.__setattr__(self, name, v)
        if n < 2 or np.any(np.diff(self.radius) <= 0):
            raise ModelError(f"radius must have at least 2 strictly increasing stations, got {self.radius!r}",
                             key="stations.radius")
        for name in ("semi_chord", "mass", "torsional_inertia", "EI", "GJ"):
            v = getattr(self, name)
            if np.any(v <= 0):
                raise ModelError(f"station column {name!r} must be > 0, got {float(v[v <= 0][0])!r}",
                                 key=f"stations.{name}")
        s = self.mass * self.static_unbalance * self.semi_chord
        if np.any(self.mass * self.torsional_inertia <= s * s):
            raise ModelError("the section mass matrix [[m, S], [S, I_α]] is not positive definite at some "
                             "station (expected I_α > m x_α² b²)", key="stations.torsional_inertia")

    @property
    def n_stations(self) -> int:
        return int(self.radius.size)


def _hermite(xi: NDArray, l: float) -> tuple[NDArray, NDArray]:
    """Hermite cubic shape functions N(ξ) and second derivatives d²N/dr² on [0, l], ξ ∈ [0, 1]."""
    n = np.stack([1 - 3 * xi**2 + 2 * xi**3, l * (xi - 2 * xi**2 + xi**3),
                  3 * xi**2 - 2 * xi**3, l * (-xi**2 + xi**3)], axis=-1)
    d2 = np.stack([-6 + 12 * xi, l * (-4 + 6 * xi), 6 - 12 * xi, l * (-2 + 6 * xi)], axis=-1) / l**2
    return n, d2


def beam_matrices(st: BeamStations) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Global mass and stiffness matrices of the free beam, 3 DOFs (w, θ, φ) per station.

    Returns
    -------
    M, K : ndarray, shape (3(S+1), 3(S+1))
        Node-major ordering; the clamp is applied by :func:`beam_modes`.
    """
    ns = st.n_stations
    nd = 3 * ns
    M = np.zeros((nd, nd))
    K = np.zeros((nd, nd))
    xi = 0.5 * (_GAUSS_X + 1.0)
    wq = 0.5 * _GAUSS_W
    lin = np.stack([1 - xi, xi], axis=-1)  # (4, 2)
    for e in range(ns - 1):
        l = st.radius[e + 1] - st.radius[e]
        prop = lambda v: v[e] * (1 - xi) + v[e + 1] * xi  # noqa: E731 - linear along the element
        m, I, EI, GJ = prop(st.mass), prop(st.torsional_inertia), prop(st.EI), prop(st.GJ)
        S = prop(st.mass * st.static_unbalance * st.semi_chord)
        N, N2 = _hermite(xi, l)
        w = wq * l
        mb = np.einsum("q,qi,qj->ij", w * m, N, N)
        mc = np.einsum("q,qi,qj->ij", w * S, N, lin)
        mt = np.einsum("q,qi,qj->ij", w * I, lin, lin)
        kb = np.einsum("q,qi,qj->ij", w * EI, N2, N2)
        kt = np.einsum("q,q,i,j->ij", w * GJ, np.ones_like(xi), np.array([-1.0, 1.0]) / l,
                       np.array([-1.0, 1.0]) / l)
        wdof = np.array([3 * e, 3 * e + 1, 3 * e + 3, 3 * e + 4])
        pdof = np.array([3 * e + 2, 3 * e + 5])
        M[np.ix_(wdof, wdof)] += mb
        M[np.ix_(wdof, pdof)] += mc
        M[np.ix_(pdof, wdof)] += mc.T
        M[np.ix_(pdof, pdof)] += mt
        K[np.ix_(wdof, wdof)] += kb
        K[np.ix_(pdof, pdof)] += kt
    return M, K


@dataclass(frozen=True)
class BeamModes:
    """The first P in-vacuum modes of a cantilevered beam blade (eq.43-44).

    Attributes
    ----------
    omega : ndarray (P,)
        Natural frequencies, rad/s, ascending.
    h, alpha : ndarray (S+1, P)
        Plunge (m, down) and pitch (rad, nose up) of each mode at every station (0 at the hub).
    modal_mass : ndarray (P,)
        φᵀMφ of each mode as returned (kg·m² per unit modal coordinate²).
    shapes : ndarray (3(S+1), P)
        Full FE shapes (w, θ, φ per station).
    """

    omega: NDArray[np.float64]
    h: NDArray[np.float64]
    alpha: NDArray[np.float64]
    modal_mass: NDArray[np.float64]
    shapes: NDArray[np.float64]


def beam_modes(st: BeamStations, n_modes: int, mass_norm: float = 1.0) -> BeamModes:
    """Solve the clamped beam's eigenproblem K φ = ω² M φ for its first ``n_modes`` modes.

    Each mode is scaled so that φᵀMφ = ``mass_norm`` and signed so that its largest
    station component (h or b·α, whichever is larger in size) is positive.

    Parameters
    ----------
    st : BeamStations
    n_modes : int
        P, at most 3·S (the DOFs left after the clamp).
    mass_norm : float
        The modal mass every mode is normalised to.

    Returns
    -------
    BeamModes
        ω (rad/s), the modal masses and the shapes h (m) and α (rad) at the stations.
    """
    M, K = beam_matrices(st)
    free = np.arange(3, M.shape[0])  # clamp the root: w = θ = φ = 0 at station 0
    nfree = free.size
    if not 1 <= n_modes <= nfree:
        raise ModelError(f"modes = {n_modes}: a beam with {st.n_stations} stations has {nfree} DOFs "
                         f"(expected 1..{nfree})", key="blade.modes")
    lam, vec = linalg.eigh(K[np.ix_(free, free)], M[np.ix_(free, free)], subset_by_index=(0, n_modes - 1))
    shapes = np.zeros((M.shape[0], n_modes))
    shapes[free] = vec
    mm = np.einsum("ip,ij,jp->p", shapes, M, shapes)
    shapes = shapes * np.sqrt(mass_norm / mm)[None, :]
    h = shapes[0::3]
    alpha = shapes[2::3]
    big = np.concatenate([h, alpha * st.semi_chord[:, None]], axis=0)
    sign = np.sign(big[np.argmax(np.abs(big), axis=0), np.arange(n_modes)])
    shapes = shapes * sign[None, :]
    return BeamModes(omega=np.sqrt(np.maximum(lam, 0.0)), h=shapes[0::3], alpha=shapes[2::3],
                     modal_mass=np.full(n_modes, float(mass_norm)), shapes=shapes)


def uniform_stations(span: float, n_elements: int, *, semi_chord: float, elastic_axis: float, mass: float,
                     static_unbalance: float, torsional_inertia: float, EI: float, GJ: float,
                     root: float = 0.0) -> BeamStations:
    """Equally spaced stations of a uniform beam (``n_elements`` + 1 stations from ``root``)."""
    r = root + np.linspace(0.0, span, n_elements + 1)
    one = np.ones_like(r)
    return BeamStations(radius=r, semi_chord=semi_chord * one, elastic_axis=elastic_axis * one,
                        mass=mass * one, static_unbalance=static_unbalance * one,
                        torsional_inertia=torsional_inertia * one, EI=EI * one, GJ=GJ * one)


def strip_widths(radius: ArrayLike) -> NDArray[np.float64]:
    """Trapezoidal strip widths Δr_s of the stations (eq.42, 54): half the neighbouring intervals.

    Parameters
    ----------
    radius : array_like, shape (S,)
        The stations' radii r_s (m), increasing.

    Returns
    -------
    numpy.ndarray, shape (S,)
        Δr_s (m); they sum to r_{S-1} − r_0.
    """
    r = np.asarray(radius, dtype=float)
    if r.size == 1:
        return np.ones(1)
    d = np.diff(r)
    w = np.zeros_like(r)
    w[:-1] += 0.5 * d
    w[1:] += 0.5 * d
    return w
