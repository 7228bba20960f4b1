r"""Supersonic flat-plate cascade with a subsonic leading-edge locus (M > 1, M cos ξ < 1).

An infinite linear cascade of flat plates at zero mean incidence in a uniform
stream of relative Mach number M > 1 whose axial component ``M cos ξ`` is
subsonic (the "subsonic leading-edge locus" of fan tips).  Every blade
oscillates with the same amplitude and interblade phase β, or is struck by a
convected transverse gust whose phase advances by β from blade to blade.
Linearised, inviscid, isentropic, two-dimensional potential flow (small
perturbations of the uniform stream; no shocks, no thickness, no incidence).

Conventions
-----------
Identical to :mod:`cascade_sim.aero.flatplate` (seed eq.B4, README
"Conventions"): ``e^{jωt}``, ``k = ωb/U``, lengths in semi-chords b with x from
mid-chord, h down, α nose up about ``x = a·b``, L up, M nose up, w the upwash;
``k2l(β, k)`` returns ``Q = k²ℓ`` with shape ``(n_beta, n_k, 2, 3)``, rows
(lift, moment), columns (h, α, w).  Blade i+1's leading edge sits at blade i's
plus ``s·(sin ξ, cos ξ)`` in chord axes; blade i moves as ``q̄ e^{j(ωt + iβ)}``
and sees the gust ``w̄ e^{j(ωt + iβ − kx/b)}`` (x from its mid-chord, or from
its leading edge, ``gust_reference="leading_edge"``).  The coefficients are
referred to the upstream relative velocity U.  Steady check: the isolated
plate has ``C_L = π Q_hα = 4/√(M²−1)`` (Ackeret).

Method
------
A direct numerical method: the cascade as a row of *potential doublet sheets*
(each blade with its wake), superposed with the interblade phase, each sheet's
field given exactly by the supersonic half-space solution in the Klein–Gordon
form of the convected wave equation (the formulation of Garrick & Rubinow
(1946) and Miles (1959) for the isolated airfoil, extended to the cascade by
image superposition as in Lane (1957) and Verdon & McCune (1975)).

* With ``B = √(M²−1)``, ``X = x/B``, ``λ = kM²/B²``, ``Ω = kM/B``, ``ν = k/B``,
  the perturbation potential ``φ = e^{−jλx} Φ(X, y)`` obeys
  ``Φ_XX − Φ_yy + Ω²Φ = 0``: X is time-like, the Mach lines are ``X ± y``.
* A sheet on y = 0 with self-upwash ``V(X)`` on its line (zero ahead of its
  leading edge) has ``Φ(X, |y|) = −∫_{−∞}^{X−|y|} V(X') J₀(Ω√((X−X')² − y²)) dX'``
  (odd in y), so at a distance d its upwash is::

      V(X − d) − Ωd ∫_{X_L}^{X−d} V(X') J₁(Ωr)/r dX',   r = √((X−X')² − d²).

  The first term is the Mach wave of strength V(X − d) that impinges there,
  so every leading edge of a neighbour whose Mach wave hits a blade makes the
  upwash, and hence the pressure jump, discontinuous at the impingement point.
* The wake carries ``Δφ = Δφ_TE e^{−jk(x−x_TE)}`` (zero pressure jump).  Its
  self-upwash follows from the Volterra equation of the second kind
  ``V = −jνE + Ω∫V J₁(Ω(X−X')) dX'``, ``E = −∫V J₀ dX'`` the half potential jump.
* Blade n (phase ``Λⁿ``, ``Λ = e^{j(β + λ s sin ξ)}``) sits ``nτ`` later in X,
  ``τ = s sin ξ/B``, at the distance ``|n| s cos ξ``.  With a subsonic axial
  Mach number ``|τ| > s cos ξ``: only a few downstream neighbours reach blade 0
  (their leading-edge Mach waves impinge on it), while *all* upstream ones do,
  through the gaps ahead of the leading edges.  That infinite sum converges
  only conditionally: for large |n| the kernels behave like the acoustic far
  field ``zⁿ |n|^{−1/2}(C₀ + C₁/|n| + …)`` with ``z = e^{jr}``, rates
  ``r = ∓(β + λ s sin ξ) ± Ω√(τ² − h²)`` per image (r → 0 is an upstream mode
  at cut-off).  It is summed with a smooth (C∞) truncation window χ_L (1 up
  to L/2 images, 0 beyond L), which cuts fast-oscillating terms off faster
  than any power of L.  Rates with ``|r| < SLOW_RATE`` are summed
  analytically: a combination ``Σ c_i χ_{L_i}`` of 1 + 2·(number of slow
  rates) windows with ``Σ c_i = 1`` whose truncation errors of the model terms
  ``e^{jrn} n^{−1/2}`` and ``e^{jrn} n^{−3/2}`` cancel (the errors are
  scalars, :func:`_tail_sum`), so the images' weights are fixed before the
  solve.  Two such combinations over shifted window sets give the error
  estimate; above ``tol`` a second pass with windows twice as long is made;
  still above ``tol`` the point is refused (it is then at an acoustic
  resonance or near the unique-incidence point).  (This replaces an Abel
  summation with Richardson extrapolation, whose estimate reached 3–8 %
  near cut-off; the two agree within the Abel estimate where it converged,
  ≤ 3e-5 on the fan at 48 cells.)
* Discretisation: V piecewise constant on N uniform cells of the blade (in X),
  collocation at the cell mid-points, the wake on the same grid; all cell
  integrals are done exactly (J₀, ∫J₀) or by Gauss–Legendre in r, where the
  kernel is smooth.  The kernel of each blade is Toeplitz in the cell offset.
  Forces from the linearised Bernoulli equation on the half potential jump E:
  ``L = 2[e^{−jμX_R}E_R + jkB∫e^{−jμX}E dX]`` (μ = kM²/B), and similarly M.

Accuracy: the Mach-wave terms are averaged over the field cell (the
collocation equation is the cell average of the upwash), which keeps the
misaligned impingement points from spoiling convergence.  On the seed's fan
(M = 1.317, c/s = 1.404, ξ = 60°, k = 0.495) the change of max|Q| is 7 % from
N = 24 to 48 and 5e-4 from 48 to 96.  Steady (k = 0) solutions are exact when
the impingement points fall on cell edges.

Assumptions and limits (checked, an :class:`AeroError` otherwise)
------------------------------------------------------------------
* ``M ≥ TRANSONIC_BAND[1]``: linear theory fails in the transonic band
  ``TRANSONIC_BAND`` around M = 1; the coefficients are not continuous across
  M = 1 and are not extrapolated into the band.
* Subsonic axial Mach number ``M |cos ξ| ≤ 1 − AXIAL_MARGIN``.  A supersonic
  axial component (supersonic leading-edge locus, Lane's other regime) is
  refused, as is the sonic-axial neighbourhood.
* Unique incidence: at β ≡ 0 and k = 0 each blade's leading-edge wave runs
  upstream through all the gaps with the same sign, so no steady flow with a
  prescribed upstream direction exists except at the unique incidence; the
  point is refused.  For β ≡ 0 and small k the summation is not reliable
  either and the error estimate decides.
* Acoustic resonance: an upstream acoustic mode ``e^{−jαx+jγy}`` with
  ``−α s sin ξ + γ s cos ξ = β + 2πm`` at its cut-off (double root of
  ``α² + γ² = M²(k − α)²``) makes the coefficients singular; points within
  ``RESONANCE_TOL`` of it (normalised discriminant) are refused with the mode
  number, and so are points where the image sum's far-field phase advance per
  blade (the same cut-off seen from the sum) is below ``MIN_RATE``.  Close to
  a cut-off the coefficients vary like the square root of the distance to it.

References
----------
Garrick, I.E. & Rubinow, S.I. (1946) NACA Rep. 846; Miles, J.W. (1959) *The
potential theory of unsteady supersonic flow*, CUP; Lane, F. (1957) J. Aero.
Sci. 24; Verdon, J.M. & McCune, J.E. (1975) AIAA J. 13, 193–201;
Adamczyk, J.J. & Goldstein, M.E. (1978) AIAA J. 16, 1248–1254 (the seed's
model); Ackeret, J. (1925).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import special

from ..errors import AeroError
from .flatplate import check_axis_gust
from .source import AeroSource, as_beta, as_k

__all__ = ["SupersonicCascade", "isolated_airfoil_k2l", "ackeret_lift_slope", "cutoff_discriminant", "cutoff_k",
           "TRANSONIC_BAND", "AXIAL_MARGIN", "RESONANCE_TOL", "SLOW_RATE", "MIN_RATE"]

#: relative Mach numbers refused as transonic (linear theory invalid)
TRANSONIC_BAND = (0.9, 1.1)
#: refuse axial Mach numbers above 1 − AXIAL_MARGIN
AXIAL_MARGIN = 0.02
#: relative distance to an acoustic cut-off that is refused
RESONANCE_TOL = 1e-4
#: |phase advance per image| of an acoustic far-field term below which it is summed analytically
SLOW_RATE = 0.5
#: a slow rate below this is an acoustic resonance (refused)
MIN_RATE = 1e-3
_GAUSS = np.polynomial.legendre.leggauss(6)
_GAUSS12 = np.polynomial.legendre.leggauss(12)
_TWO_PI = 2.0 * math.pi


def ackeret_lift_slope(mach: float) -> float:
    """Steady lift slope dC_L/dα = 4/√(M²−1) of the isolated flat plate (Ackeret), per radian."""
    return 4.0 / math.sqrt(mach * mach - 1.0)


def cutoff_discriminant(beta: ArrayLike, k: float, gap_chord: float, stagger_deg: float,
                        mach: float, modes: int = 8) -> NDArray[np.float64]:
    r"""Normalised discriminants of the upstream acoustic modes m = −modes..modes.

    A mode ``e^{−jαx + jγy}`` (x along the chord, lengths in semi-chords) with
    ``−α s sin ξ + γ s cos ξ = β + 2πm`` satisfies ``α² + γ² = M²(k − α)²``, a
    quadratic in α.  Its discriminant Δ_m > 0: cut on (propagating), < 0: cut
    off, = 0: resonance.  Returned: ``Δ_m / (|b/2|² + |A c|)``, shape
    ``(n_beta, 2·modes+1)``.
    """
    beta = np.atleast_1d(np.asarray(beta, float))
    s = 2.0 * gap_chord
    xi = math.radians(stagger_deg)
    dx, h = s * math.sin(xi), s * math.cos(xi)
    sig = beta[:, None] + _TWO_PI * np.arange(-modes, modes + 1)[None, :]
    A = 1.0 + (dx / h) ** 2 - mach ** 2
    bh = sig * dx / h ** 2 + mach ** 2 * k
    c = sig ** 2 / h ** 2 - mach ** 2 * k ** 2
    disc = bh ** 2 - A * c
    return disc / (bh ** 2 + abs(A) * np.abs(c) + 1e-300)


def cutoff_k(beta: ArrayLike, gap_chord: float, stagger_deg: float, mach: float, k_max: float,
             modes: int = 8) -> list[NDArray[np.float64]]:
    r"""Reduced frequencies 0 < k ≤ k_max of the acoustic cut-offs (branch points) at each β.

    The upstream mode m (σ = β + 2πm) is at cut-off where the discriminant of
    :func:`cutoff_discriminant` vanishes: with d_x = s sin ξ, h = s cos ξ (s = 2·gap_chord),
    A = 1 + (d_x/h)² − M²,

        (M⁴ + A M²) k² + 2σ (d_x/h²) M² k + σ² (d_x²/h⁴ − A/h²) = 0,

    a quadratic in k, solved for every β and m at once.

    Parameters
    ----------
    beta : array_like
        Interblade phases (radians).
    gap_chord, stagger_deg, mach : float
        The cascade (s/c, ξ in degrees, relative Mach number).
    k_max : float
    modes : int
        |m| ≤ modes.

    Returns
    -------
    list of ndarray
        Per β, the sorted cut-off k in (0, k_max].
    """
    beta = np.atleast_1d(np.asarray(beta, float))
    s = 2.0 * gap_chord
    xi = math.radians(stagger_deg)
    dx, h = s * math.sin(xi), s * math.cos(xi)
    A = 1.0 + (dx / h) ** 2 - mach ** 2
    a = mach ** 4 + A * mach ** 2
    if a == 0.0:                       # M = 0: no acoustic cut-offs
        return [np.zeros(0) for _ in beta]
    sig = beta[:, None] + _TWO_PI * np.arange(-modes, modes + 1)[None, :]     # (n_beta, 2·modes + 1)
    b = 2 * sig * dx * mach ** 2 / h ** 2
    c = sig ** 2 * (dx ** 2 / h ** 4 - A / h ** 2)
    disc = b * b - 4 * a * c
    root = np.sqrt(np.abs(disc)) / (2 * a)
    mid = -b / (2 * a)
    # both roots where real; a double root whose discriminant rounds below zero (|Im| ≤ 1e-12|x|) once
    real = disc >= 0
    near = ~real & (root <= 1e-12 * np.maximum(1.0, np.hypot(mid, root)))
    cand = np.where(real[..., None], np.stack([mid - root, mid + root], axis=-1),
                    np.where(near[..., None], np.stack([mid, mid], axis=-1), np.nan))
    ok = np.isfinite(cand) & (cand > 0) & (cand <= k_max)
    return [np.sort(cand[n][ok[n]]) for n in range(beta.size)]


def _int_j0(om: float, u: NDArray[np.float64]) -> NDArray[np.float64]:
    """∫₀^u J₀(Ω t) dt (u ≥ 0)."""
    if om == 0.0:
        return np.asarray(u, float)
    return special.itj0y0(om * np.asarray(u, float))[0] / om


class SupersonicCascade(AeroSource):
    r"""Supersonic flat-plate cascade, subsonic leading-edge locus: k²ℓ(β, k).

    See the module docstring for the equations, conventions, method and limits.

    Parameters
    ----------
    gap_chord : float
        s/c > 0.
    stagger_deg : float
        ξ in degrees, ``M|cos ξ| < 1`` (subsonic axial Mach number), |ξ| < 90.
    mach : float
        Relative Mach number M ≥ TRANSONIC_BAND[1].
    elastic_axis : float
        a, semi-chords aft of mid-chord.
    gust_reference : {"midchord", "leading_edge"}
    n_panels : int
        Cells per blade (default 48).
    tol : float
        Largest accepted estimated relative error of the image summation (default 1e-3); a
        second pass with longer windows is made where it is exceeded.
    windows : sequence of int
        Window lengths (upstream images) of the passes, in pairs (shortest, longest) per pass;
        default (100, 200, 200, 400).
    """

    phase_independent = False
    #: a complex-pole fit refines this operator's grid at its acoustic cut-offs (``branch_points``)
    #: with points graded towards each (:func:`cascade_sim.fitrefine.refinement_offsets`)
    grid_refinement = "geometric"

    def __init__(self, gap_chord: float, stagger_deg: float, mach: float, elastic_axis: float = 0.0,
                 gust_reference: str = "midchord", n_panels: int = 48, tol: float = 1e-3,
                 windows: tuple[int, ...] = (100, 200, 200, 400)) -> None:
        try:
            sc, xi, M, a = (float(v) for v in (gap_chord, stagger_deg, mach, elastic_axis))
        except (TypeError, ValueError):
            raise AeroError(f"gap_chord, stagger_deg, mach, elastic_axis must be real numbers, got "
                            f"{gap_chord!r}, {stagger_deg!r}, {mach!r}, {elastic_axis!r}") from None
        if not (math.isfinite(sc) and sc > 0):
            raise AeroError(f"gap_chord (s/c) must be finite and > 0, got {gap_chord!r}")
        if not (math.isfinite(xi) and abs(xi) < 90.0):
            raise AeroError(f"stagger_deg must be finite with |stagger_deg| < 90, got {stagger_deg!r}")
        if not math.isfinite(M):
            raise AeroError(f"mach must be finite, got {mach!r}")
        lo, hi = TRANSONIC_BAND
        if lo < M < hi:
            raise AeroError(f"mach = {M:g} is in the transonic band {lo} < M < {hi}: linearised "
                            f"theory does not apply there and the coefficients are not extrapolated "
                            f"into it (use M <= {lo} with the subsonic cascade or M >= {hi})")
        if M <= lo:
            raise AeroError(f"mach = {M:g} is subsonic: the supersonic cascade needs M >= {hi} "
                            f"(use the subsonic compressible cascade)")
        m_ax = M * abs(math.cos(math.radians(xi)))
        if m_ax > 1.0 - AXIAL_MARGIN:
            raise AeroError(f"axial Mach number M cos(stagger) = {M:g} cos({xi:g} deg) = {m_ax:.4g} "
                            f"is not subsonic (> {1 - AXIAL_MARGIN:g}): the leading-edge locus is "
                            f"{'supersonic' if m_ax >= 1 else 'near sonic'}, a regime this operator "
                            f"does not cover (needs |stagger| > "
                            f"{math.degrees(math.acos((1 - AXIAL_MARGIN) / M)):.2f} deg at this M)")
        check_axis_gust(elastic_axis, gust_reference)
        if isinstance(n_panels, bool) or not isinstance(n_panels, (int, np.integer)) or n_panels < 4:
            raise AeroError(f"n_panels must be an integer >= 4, got {n_panels!r}")
        if not (isinstance(tol, (int, float)) and tol > 0):
            raise AeroError(f"tol must be a positive number, got {tol!r}")
        try:
            wins = tuple(int(w) for w in windows)
        except (TypeError, ValueError):
            raise AeroError(f"windows must be a sequence of integers, got {windows!r}") from None
        if (len(wins) == 0 or len(wins) % 2 or min(wins) < 8
                or any(wins[i] >= wins[i + 1] for i in range(0, len(wins), 2))):
            raise AeroError(f"windows must be pairs (shortest, longest) of image counts >= 8, "
                            f"shortest < longest, got {windows!r}")
        self.gap_chord, self.stagger_deg, self.mach = sc, xi, M
        self.elastic_axis, self.gust_reference = a, gust_reference
        self.n_panels, self.tol = int(n_panels), float(tol)
        self.windows = wins
        self.axial_mach = m_ax
        s = 2.0 * sc
        self._B = math.sqrt(M * M - 1.0)
        self._dx = s * math.sin(math.radians(xi))         # chordwise offset of blade n+1 (semi-chords)
        self._h = s * abs(math.cos(math.radians(xi)))       # normal distance
        self._tau = self._dx / self._B                      # X-offset of blade n+1
        self._XL, self._XR = -1.0 / self._B, 1.0 / self._B
        self._delta = (self._XR - self._XL) / self.n_panels
        self.error_estimate: NDArray[np.float64] | None = None

    # ------------------------------------------------------------------ kernels per k
    def _geometry(self, n_max: int, n_tot: int):
        """The k-independent part of the image kernels for ``n_max`` images each side: the images
        that reach blade 0, their Mach-wave terms (n_img, n_mm) and the live cells (field cell
        inside the source's Mach cone) with their r-intervals; kept for the next k."""
        key = (int(n_max), int(n_tot))
        cache = self.__dict__.setdefault("_geom_cache", {})
        if key in cache:
            return cache[key]
        N, d0, h, tau = self.n_panels, self._delta, self._h, self._tau
        mm = np.arange(-(n_tot - 1), N)                       # m = c − i
        ns = np.array([n for n in range(-n_max, n_max + 1) if n != 0], dtype=int)
        d = np.abs(ns) * h
        reach = ((mm[-1] + 0.5) * d0 - ns * tau) > d - 0.5 * d0   # any(ua > d − δ/2): ua grows with m
        ns, d = ns[reach], d[reach]
        mach = np.empty((ns.size, mm.size))
        rows, cols, r1s, r2s = [], [], [], []
        step = max(1, (1 << 21) // max(mm.size, 1))
        for i0 in range(0, ns.size, step):                    # chunks of images (memory), all at once
            n_c, d_c = ns[i0:i0 + step, None], d[i0:i0 + step, None]
            ua = (mm[None, :] + 0.5) * d0 - n_c * tau          # X_f − (cell start edge)
            ub = ua - d0
            # Mach-wave term V(X_f − d), averaged over the field cell (the collocation equation is
            # the cell average of the upwash): the source window u ∈ [d − δ/2, d + δ/2] shared
            # among the cells it overlaps
            mach[i0:i0 + step] = np.clip(np.minimum(ua, d_c + 0.5 * d0) - np.maximum(ub, d_c - 0.5 * d0),
                                         0.0, None) / d0
            r, c = np.nonzero(ua > d_c)
            dl = d[i0 + r]
            u1 = np.maximum(ub[r, c], dl)
            r1s.append(np.sqrt(np.maximum(u1 * u1 - dl * dl, 0.0)))
            r2s.append(np.sqrt(ua[r, c] ** 2 - dl * dl))
            rows.append(i0 + r)
            cols.append(c)
        cat = lambda x, dt: np.concatenate(x) if x else np.zeros(0, dtype=dt)  # noqa: E731
        geo = {"mm": mm, "ns": ns, "d": d, "mach": mach, "rows": cat(rows, int), "cols": cat(cols, int),
               "r1": cat(r1s, float), "r2": cat(r2s, float)}
        if len(cache) >= 2:
            cache.pop(next(iter(cache)))
        cache[key] = geo
        return geo

    def _operators(self, k: float, n_win: int) -> dict:
        """Per-image Toeplitz kernels (n_img, n_offsets) at one k, the gather index, the wake
        basis [I; C] and the wake's vortical-mode upwash (n_img, N)."""
        N, B, d0, h, tau = self.n_panels, self._B, self._delta, self._h, self._tau
        M = self.mach
        om, nu = k * M / B, k / B
        up = -1 if tau > 0 else 1                  # sign of n of the upstream neighbours
        n_max = int(n_win) if k > 0 else int(math.ceil(2.0 / (B * (abs(tau) - h)))) + 2
        # wake cells needed: the furthest point X_f − d, X_f − d − X_L ≤ 2/B + n_max(|τ| − h)
        n_w = int(math.ceil((n_max * (abs(tau) - h)) / d0)) + 2 if k > 0 else 0
        n_tot = N + n_w
        # wake self-upwash V_w = C V_blade (Volterra, product integration, exact cell integrals)
        C = np.zeros((n_w, N), dtype=complex)
        ete = None
        if n_w:
            xr = self._XR
            edges = self._XL + d0 * np.arange(N + 1)
            # E_TE = −Σ V_i ∫_cell J0(Ω(X_R − X')) dX'
            ete = -(_int_j0(om, xr - edges[:-1]) - _int_j0(om, xr - edges[1:]))
            q = np.arange(1, n_tot + 1)
            T = special.j0(om * (q - 0.5) * d0) - special.j0(om * (q + 0.5) * d0)   # offset q ≥ 1
            self_w = special.j0(om * 0.5 * d0)
            xm = xr + (np.arange(n_w) + 0.5) * d0
            forcing = -1j * nu * np.exp(1j * nu * (xm - xr))[:, None] * ete[None, :]
            # the wake cells obey the lower-triangular Toeplitz system
            # self_w W_m − Σ_{m'<m} T[m−m'−1] W_m' = forcing_m + Σ_i T[N+m−i−1] δ_ij (blade cell j):
            # solved with the inverse power series of its symbol (Newton) and FFT convolutions
            sym = np.concatenate([[self_w], -T[:n_w - 1]]).astype(complex)
            ginv = _series_inverse(sym)
            rhs_w = forcing.copy()
            i = np.arange(N)
            rhs_w += T[(N + np.arange(n_w)[:, None] - i[None, :] - 1)]
            # the exact vortical mode of the wake, V → −k E_TE e^{jν(X−X_R)}, is taken out of the
            # cells and integrated exactly (its piecewise-constant image would emit spurious,
            # non-decaying Mach waves from every cell edge); the cells keep the decaying transient
            C = _causal_convolve(ginv, rhs_w) + k * np.exp(1j * nu * (xm - xr))[:, None] * ete[None, :]
        geo = self._geometry(n_max, n_tot)
        ns, d = geo["ns"], geo["d"]
        # image operators: upwash at collocation c = Σ_i (S_n − K_n)[c, i] V_i, Toeplitz in m = c − i
        cidx = np.arange(N)[:, None] - np.arange(n_tot)[None, :] + (n_tot - 1)
        vecs = geo["mach"].copy()                              # real: both terms are real
        if om > 0 and geo["rows"].size:
            if "stencil" not in geo:
                geo["stencil"] = _stencil_cells(geo["rows"])
            vecs[geo["rows"], geo["cols"]] -= _live_cell_integrals(om, geo["rows"], geo["r1"], geo["r2"],
                                                                   d[geo["rows"]], d0, geo["stencil"])
        xcol = self._XL + d0 * (np.arange(N) + 0.5)
        vort = self._vortical(ns, xcol, om, nu) if n_w else np.zeros((ns.size, N), dtype=complex)
        return {"ns": ns, "vecs": vecs, "cidx": cidx, "C": C, "up": up, "om": om, "nu": nu, "vort": vort,
                "ete": ete}

    def _vortical(self, ns: NDArray, xcol, om: float, nu: float) -> NDArray[np.complex128]:
        r"""Upwash (n_img, N) at the collocation points from each image n's wake vortical mode
        e^{jν(X−X_R)} on [X_R, ∞).

        ``e^{jν(u₀−X_R)} − e^{jν(X_f−X_R)} G_n(r_R)`` with ``u₀ = X_f − d``,
        ``r_R = √((X_f−X_R)² − d²)`` (zero where u₀ ≤ X_R) and the cumulative integral
        ``G_n(R) = ∫₀^R e^{−jν√(r²+d²)} Ωd J₁(Ωr)/√(r²+d²) dr``, shared by all collocation points
        of one image: taken once over [0, r_R] of the nearest point, then over the gaps between
        consecutive r_R (Gauss–Legendre, 12 nodes per period of e^{j(Ω+ν)r} on long intervals,
        6 on short ones, :func:`_interval_integrals`), all images in one evaluation.
        """
        d = np.abs(ns) * self._h
        xf = xcol[None, :] - ns[:, None] * self._tau
        live = xf - d[:, None] > self._XR
        out = np.zeros(xf.shape, dtype=complex)
        r, c = np.nonzero(live)                                # row-major: r_R increasing along a row
        if r.size == 0:
            return out
        dl, xl = d[r], xf[r, c]
        R = np.sqrt((xl - self._XR) ** 2 - dl * dl)
        first = np.ones(r.size, dtype=bool)
        first[1:] = r[1:] != r[:-1]
        a = np.where(first, 0.0, np.concatenate([[0.0], R[:-1]]))
        G = np.zeros(xf.shape, dtype=complex)
        G[r, c] = _interval_integrals(a, R, dl, om, nu)
        G = np.cumsum(G, axis=1)[r, c]                          # the live points are a suffix of each row
        out[r, c] = np.exp(1j * nu * (xl - dl - self._XR)) - np.exp(1j * nu * (xl - self._XR)) * G
        return out

    def _forces(self, k: float, om: float):
        """Functionals F (2, N): (L, M)/π = F V for the blade self-upwash V (per unit)."""
        N, B, d0, a = self.n_panels, self._B, self._delta, self.elastic_axis
        M = self.mach
        mu = k * M * M / B
        edges = self._XL + d0 * np.arange(N + 1)
        tg, wg = np.polynomial.legendre.leggauss(4)
        xq = (0.5 * (edges[:-1] + edges[1:])[:, None] + 0.5 * d0 * tg[None, :]).ravel()
        wq = np.tile(0.5 * d0 * wg, N)
        # E(X) = −Σ_i V_i ∫_{a_i}^{min(b_i, X)} J0(Ω(X − X')) dX'
        lo = np.clip(xq[:, None] - edges[None, :-1], 0.0, None)
        hi = np.clip(xq[:, None] - edges[None, 1:], 0.0, None)
        Eq = -(_int_j0(om, lo) - _int_j0(om, hi))              # (nq, N)
        xr = self._XR
        ER = -(_int_j0(om, xr - edges[:-1]) - _int_j0(om, xr - edges[1:]))
        ph = np.exp(-1j * mu * xq) * wq
        e_r = np.exp(-1j * mu * xr)
        I0 = ph @ Eq
        I1 = (ph * (B * xq - a)) @ Eq
        lift = 2.0 * (e_r * ER + 1j * k * B * I0)
        mom = -2.0 * ((1.0 - a) * e_r * ER - B * I0 + 1j * k * B * I1)
        return np.stack([lift, mom]) / np.pi

    def branch_points(self, beta: ArrayLike, k_max: float) -> list[NDArray[np.float64]]:
        """The acoustic cut-offs 0 < k ≤ k_max of every β (:func:`cutoff_k`): the square-root
        branch points of the coefficients, where a rational fit's grid needs points
        (:func:`cascade_sim.fitdata.fit_grid`).

        Parameters
        ----------
        beta : array_like
            Interblade phases (radians).
        k_max : float

        Returns
        -------
        list of ndarray
            Per β, the sorted k.
        """
        return cutoff_k(as_beta(beta), self.gap_chord, self.stagger_deg, self.mach, float(k_max))

    @property
    def steady_singular(self) -> bool:
        """True: β = 0, k = 0 is the unique-incidence point, which ``k2l`` refuses (a fit's
        default grid then starts above k = 0, :func:`cascade_sim.fitdata.fit_grid`)."""
        return True

    # ------------------------------------------------------------------ public
    def k2l(self, beta: ArrayLike, k: ArrayLike) -> NDArray[np.complex128]:
        r"""Return Q = k²ℓ(β, k), shape ``(n_beta, n_k, 2, 3)`` (conventions of the module).

        All (β, k) are solved together: per k the image kernels (shared by every β), then one
        stacked LAPACK solve of the N×N collocation systems of every β, k and window set.

        Raises
        ------
        AeroError
            At β ≡ 0, k = 0 (unique incidence), near an acoustic resonance
            (a mode within RESONANCE_TOL of cut-off, or an image-sum error
            estimate above ``tol``).
        """
        beta = as_beta(beta)
        k = as_k(k)
        bm = self._reduce_beta(beta)
        q, err = self._batch([float(kk) for kk in k], [bm] * k.size, [beta] * k.size)
        out = np.stack(q, axis=1)                              # (n_beta, n_k, 2, 3)
        self.error_estimate = np.stack(err, axis=1)
        self._check_result(out, self.error_estimate, lambda i: (beta[i[0]], k[i[1]]))
        return out

    def k2l_pairs(self, beta: ArrayLike, k: ArrayLike) -> NDArray[np.complex128]:
        r"""Q = k²ℓ(β_j, k_j) at the pairs only, shape ``(n_pairs, 2, 3)`` (``k2l``'s conventions).

        For a caller that needs one phase per reduced frequency (p-k of a tuned rotor: wave n
        at its own k): the image kernels are built per distinct k, the systems only for the
        pairs, all solved in one stacked call.  ``error_estimate`` is then ``(n_pairs,)``.
        """
        beta = np.atleast_1d(np.asarray(beta, dtype=float)).ravel()
        k = np.atleast_1d(as_k(k)).ravel()
        if beta.shape != k.shape:
            raise AeroError(f"k2l_pairs needs as many phases as reduced frequencies, got {beta.size} "
                            f"and {k.size}")
        beta = as_beta(beta)
        bm = self._reduce_beta(beta)
        ku, inv = np.unique(k, return_inverse=True)
        inv = inv.ravel()
        sel = [np.flatnonzero(inv == i) for i in range(ku.size)]
        q, err = self._batch(ku.tolist(), [bm[s] for s in sel], [beta[s] for s in sel])
        out = np.empty((k.size, 2, 3), dtype=complex)
        e = np.empty(k.size)
        for s, qi, ei in zip(sel, q, err):
            out[s], e[s] = qi, ei
        self.error_estimate = e
        self._check_result(out, e, lambda i: (beta[i[0]], k[i[0]]))
        return out

    def k2l_masked(self, beta: ArrayLike, k: ArrayLike) -> tuple[NDArray[np.complex128], NDArray[np.bool_]]:
        r"""Q = k²ℓ(β, k) of :meth:`k2l` with the (β, k) it refuses masked instead of raised.

        :meth:`k2l` refuses a whole call when one (β, k) misses (an image sum above ``tol``, an
        acoustic resonance, the unique-incidence point); the phases are solved independently
        (per k the image kernels shared by every β, one system per β), so the others' values
        are those :meth:`k2l` gives for them alone (to round-off: the stacked products; all of
        :meth:`k2l`'s bit for bit at a k it does not refuse, tests/test_fit_perwave.py).  Here
        each k is solved for all its phases in one batch; a resonance (raised before any solve)
        is then sought phase by phase.

        Returns
        -------
        q : ndarray (n_beta, n_k, 2, 3)
            Zero where refused.
        valid : ndarray of bool (n_beta, n_k)
            The (β, k) whose image sum met ``tol`` (finite, no resonance).
        """
        beta = as_beta(beta)
        k = as_k(k)
        bm = self._reduce_beta(beta)
        out = np.zeros((beta.size, k.size, 2, 3), dtype=complex)
        valid = np.zeros((beta.size, k.size), dtype=bool)
        for j, kk in enumerate(k):
            try:
                groups = [np.arange(beta.size)]
                q, err = self._batch([float(kk)], [bm], [beta])
            except AeroError:                                # a resonance at some β: phase by phase
                groups, q, err = [], [], []
                for i in range(beta.size):
                    try:
                        qi, ei = self._batch([float(kk)], [bm[i:i + 1]], [beta[i:i + 1]])
                    except AeroError:
                        continue
                    groups.append(np.array([i])); q += qi; err += ei
            for g, qi, ei in zip(groups, q, err):
                ok = (ei <= self.tol) & np.all(np.isfinite(qi.reshape(g.size, -1)), axis=1)
                out[g[ok], j] = qi[ok]
                valid[g[ok], j] = True
        return out, valid

    @staticmethod
    def _reduce_beta(beta: NDArray) -> NDArray:
        bm = np.mod(beta, _TWO_PI)
        return np.where(np.isclose(bm, _TWO_PI, rtol=0, atol=1e-12), 0.0, bm)

    def _check_result(self, out: NDArray, err: NDArray, where) -> None:
        M = self.mach
        if np.any(err > self.tol):
            idx = np.unravel_index(np.argmax(err), err.shape)
            b, kk = where(idx)
            raise AeroError(f"supersonic cascade image sum not converged at beta = {b!r} rad, "
                            f"k = {kk:g} (estimated relative error {err[idx]:.1e} > tol = "
                            f"{self.tol:g}; M = {M:g}, stagger = {self.stagger_deg:g} deg, gap_chord "
                            f"= {self.gap_chord:g}): close to an acoustic resonance or to the "
                            f"unique-incidence point (beta = 0, k -> 0)")
        if not np.all(np.isfinite(out)):
            raise AeroError("supersonic cascade produced non-finite coefficients")

    def _check_point(self, bm: NDArray, beta: NDArray, kk: float) -> None:
        """Refuse the unique-incidence point and acoustic resonances at one k (all its β)."""
        M = self.mach
        if kk == 0.0 and np.any(np.isclose(bm, 0.0, atol=1e-9)):
            raise AeroError(f"beta = 0, k = 0 is the unique-incidence point of a supersonic "
                            f"cascade with subsonic axial Mach number (M = {M:g}, stagger = "
                            f"{self.stagger_deg:g} deg, gap_chord = {self.gap_chord:g}): each "
                            f"blade's leading-edge wave runs upstream through every gap, no steady "
                            f"flow with the given upstream direction exists; use k > 0 or beta != 0")
        disc = cutoff_discriminant(bm, kk, self.gap_chord, self.stagger_deg, M)
        near = np.abs(disc) < RESONANCE_TOL
        if np.any(near) and kk > 0:
            ib, im = np.argwhere(near)[0]
            raise AeroError(f"acoustic resonance: upstream mode m = {im - 8} is at cut-off at "
                            f"beta = {float(beta[ib]):.6g} rad, k = {kk:g} (M = {M:g}, stagger = "
                            f"{self.stagger_deg:g} deg, gap_chord = {self.gap_chord:g}; normalised "
                            f"discriminant {disc[ib, im]:.2e}); linear theory is singular there")

    def _batch(self, ks: list[float], bms: list[NDArray], betas: list[NDArray]
               ) -> tuple[list[NDArray], list[NDArray]]:
        """Q (n_β_i, 2, 3) and error estimates (n_β_i,) for the phases ``bms[i]`` at ``ks[i]``.

        Pass after pass (window lengths ``self.windows``): the systems of every (k, β) still above
        ``tol`` are assembled per k and solved in one stacked call; the change from the coarser
        pass bounds the finer pass's error too.
        """
        N, B, d0 = self.n_panels, self._B, self._delta
        xc = B * (self._XL + d0 * (np.arange(N) + 0.5))        # collocation x (semi-chords)
        for kk, bm, beta in zip(ks, bms, betas):
            self._check_point(bm, beta, kk)
        qs = [np.empty((bm.size, 2, 3), dtype=complex) for bm in bms]
        errs = [np.zeros(bm.size) for bm in bms]
        todo = [np.arange(bm.size) for bm in bms]
        sets = [[self.windows[i:i + 2] for i in range(0, len(self.windows), 2)] if kk > 0 else [(0,)]
                for kk in ks]
        for ipass in range(max((len(s) for s in sets), default=0)):
            blocks = []
            for i, kk in enumerate(ks):
                if ipass >= len(sets[i]) or todo[i].size == 0:
                    continue
                wins = sets[i][ipass]
                ops = self._operators(kk, max(wins))
                A, rhs, F = self._systems(bms[i][todo[i]], betas[i][todo[i]], kk, wins, ops, xc)
                blocks.append((i, A, rhs, F))
            if not blocks:
                break
            # one stacked LAPACK solve (gesv) for every (k, β, window set) of this pass
            A_all = np.concatenate([A.reshape(-1, N, N) for _, A, _, _ in blocks])
            rhs_all = np.concatenate([np.broadcast_to(rhs, (A.shape[0] * A.shape[1], N, 3))
                                      for _, A, rhs, _ in blocks])
            V_all = np.linalg.solve(A_all, rhs_all)
            at = 0
            for i, A, _, F in blocks:
                nb, ns_ = A.shape[:2]
                V = V_all[at:at + nb * ns_].reshape(nb, ns_, N, 3)
                at += nb * ns_
                Q = F @ V                                      # (nb, n_sets, 2, 3)
                q = Q[:, -1]
                if ns_ == 1:                                   # k = 0: a finite sum, exact
                    e = np.zeros(nb)
                else:
                    scale = np.abs(q).reshape(nb, -1).max(axis=1)
                    e = np.abs(q - Q[:, 0]).reshape(nb, -1).max(axis=1) / scale
                    if ipass:
                        e = np.minimum(e, np.abs(q - qs[i][todo[i]]).reshape(nb, -1).max(axis=1) / scale)
                qs[i][todo[i]], errs[i][todo[i]] = q, e
                self.last_upwash = (xc, V[-1, -1])
                todo[i] = todo[i][e > self.tol]                # refine only where the sum is not converged
        return qs, errs

    def _required_upwash(self, kk: float, xc) -> NDArray[np.complex128]:
        """Upwash (N, 3) the blade must see at collocation ``xc`` for unit h/b, α, gust, times e^{jλx}."""
        B, a, M = self._B, self.elastic_axis, self.mach
        lam = kk * M * M / (B * B)
        rhs = np.empty((xc.size, 3), dtype=complex)
        rhs[:, 0] = -1j * kk
        rhs[:, 1] = -1.0 - 1j * kk * (xc - a)
        g = -np.exp(-1j * kk * xc)
        if self.gust_reference == "leading_edge":
            g = g * np.exp(-1j * kk)
        rhs[:, 2] = g
        return rhs * np.exp(1j * lam * xc)[:, None]

    def _systems(self, bm: NDArray, beta: NDArray, kk: float, wins, ops: dict, xc):
        """Collocation matrices (n_β, n_sets, N, N) of the phases ``bm`` at one k, the right-hand
        sides (N, 3) and the force functionals (2, N).

        ``wins``: the pass's (shortest, longest) window lengths (two window sets, whose
        difference is the error estimate), or ``(0,)`` at k = 0 (one finite sum).
        """
        N, B, M = self.n_panels, self._B, self.mach
        ns, vecs, cidx, C, vort, ete = (ops[x] for x in ("ns", "vecs", "cidx", "C", "vort", "ete"))
        lam = kk * M * M / (B * B)
        rhs = self._required_upwash(kk, xc)
        F = self._forces(kk, ops["om"])
        phase = np.exp(1j * (bm + lam * self._dx))[:, None] ** ns.astype(float)[None, :]
        if wins == (0,):                                       # k = 0: a finite sum
            w = phase[:, None, :]
        else:
            far = np.sign(ns) == ops["up"]
            wf = self._far_weights(bm, beta, kk, wins, np.abs(ns[far]).astype(float))   # (n_β, 2, n_far)
            w = np.repeat(phase[:, None, :], 2, axis=1)
            w[:, :, far] *= wf
        nb, nset = w.shape[:2]
        wv = w.reshape(nb * nset, -1)
        tk = wv.real @ vecs + 1j * (wv.imag @ vecs)            # Σ_n w_n K_n: (n_sys, n_offsets)
        A = np.empty((nb * nset, N, N), dtype=complex)
        step = max(1, (1 << 22) // max(cidx.size, 1))
        for j0 in range(0, nb * nset, step):                  # chunks of systems (memory)
            G = tk[j0:j0 + step][:, cidx]                      # Toeplitz: (chunk, N, N + n_w)
            A[j0:j0 + step] = G[:, :, :N] + G[:, :, N:] @ C    # ... @ [I; C]
        A += np.eye(N)
        if ete is not None:
            A -= kk * (wv @ vort)[:, :, None] * ete[None, None, :]
        return A.reshape(nb, nset, N, N), rhs, F

    def _far_weights(self, bm: NDArray, beta: NDArray, kk: float, wins, nf: NDArray) -> NDArray:
        """Weights (n_β, 2, n_far) of the upstream images for both window sets of a pass: the
        corrected window combinations of :func:`_corrected_weights`, batched over the phases
        (grouped by their number of slow rates)."""
        rates = self._rate_pairs(bm, kk)                      # (n_β, 2)
        slow = np.abs(rates) < SLOW_RATE
        bad = slow & (np.abs(rates) < MIN_RATE)
        if np.any(bad):
            ib, ir = np.argwhere(bad)[0]
            raise AeroError(f"acoustic resonance: an upstream acoustic mode is at cut-off at beta = "
                            f"{float(beta[ib]):.6g} rad, k = {kk:g} (phase advance {rates[ib, ir]:.1e} "
                            f"rad per blade, below {MIN_RATE:g}; M = {self.mach:g}, stagger = "
                            f"{self.stagger_deg:g} deg, gap_chord = {self.gap_chord:g}); linear "
                            f"theory is singular there")
        out = np.empty((bm.size, 2, nf.size), dtype=complex)
        n_slow = slow.sum(axis=1)
        for s in np.unique(n_slow):
            g = np.flatnonzero(n_slow == s)
            r = rates[g][slow[g]].reshape(g.size, s)          # the slow rates, in order
            for iset, Ls in enumerate(_window_sets(wins, 1 + 2 * int(s))):
                out[g, iset] = _batched_weights(nf, Ls, r)
        return out

    def _rate_pairs(self, bm: NDArray, kk: float) -> NDArray[np.float64]:
        """Both phase advances per upstream image (n_β, 2), mod 2π in (−π, π] (see _slow_rates)."""
        up = -1.0 if self._tau > 0 else 1.0
        lam = kk * self.mach ** 2 / self._B ** 2
        om = kk * self.mach / self._B
        rho = math.sqrt(self._tau ** 2 - self._h ** 2)
        base = up * (np.asarray(bm, float) + lam * self._dx)
        r = np.stack([base + om * rho, base - om * rho], axis=-1)
        return np.mod(r + math.pi, _TWO_PI) - math.pi

    def _slow_rates(self, b: float, kk: float) -> NDArray[np.float64]:
        r"""Phase advances per upstream image, ``up(β + λ s sin ξ) ± Ω√(τ² − h²)`` (mod 2π, in
        (−π, π]), of the acoustic far-field terms that are slow (|·| < SLOW_RATE).

        The upstream images' kernels behave for large |n| as ``zⁿ |n|^{−1/2}(C₀ + C₁/|n| + …)``
        with ``z = e^{j·rate}`` (the J₁(Ωr) far field, r ≈ |n|√(τ² − h²)); a rate → 0 is an
        upstream acoustic mode at cut-off (resonance).
        """
        r = self._rate_pairs(np.array([b]), kk)[0]
        return r[np.abs(r) < SLOW_RATE]

    def __repr__(self) -> str:
        return (f"SupersonicCascade(gap_chord={self.gap_chord}, stagger_deg={self.stagger_deg}, "
                f"mach={self.mach}, elastic_axis={self.elastic_axis}, "
                f"gust_reference={self.gust_reference!r}, n_panels={self.n_panels})")


def isolated_airfoil_k2l(k: ArrayLike, mach: float, elastic_axis: float = 0.0,
                         gust_reference: str = "midchord", n_panels: int = 48) -> NDArray[np.complex128]:
    r"""k²ℓ of the isolated supersonic flat plate (shape ``(n_k, 2, 3)``), same discretisation.

    Without neighbours the self-upwash is the required upwash itself (each
    surface sees only its own Mach cone, Garrick & Rubinow 1946), so only the
    force functionals of :class:`SupersonicCascade` are exercised.
    """
    k = as_k(k)
    c = SupersonicCascade(1.0, 89.0, max(float(mach), TRANSONIC_BAND[1]), elastic_axis, gust_reference,
                          n_panels)
    if float(mach) != c.mach:
        raise AeroError(f"mach = {mach!r} is not supersonic (needs >= {TRANSONIC_BAND[1]})")
    B, M, N = c._B, c.mach, c.n_panels
    xc = B * (c._XL + c._delta * (np.arange(N) + 0.5))
    out = np.empty((k.size, 2, 3), dtype=complex)
    for ik, kk in enumerate(k):
        out[ik] = c._forces(float(kk), kk * M / B) @ c._required_upwash(float(kk), xc)
    return out


def _series_inverse(a: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """First len(a) coefficients of 1/a(z) for a power series a with a[0] ≠ 0.

    Newton's iteration ``g ← g(2 − a g) mod z^{2m}`` with FFT products, O(n log n).
    """
    n = a.size
    g = np.array([1.0 / a[0]], dtype=complex)
    m = 1
    while m < n:
        m2 = min(2 * m, n)
        gp = np.concatenate([g, np.zeros(m2 - m, dtype=complex)])
        ag = _causal_convolve(a[:m2], gp[:, None])[:, 0]
        g = 2.0 * gp - _causal_convolve(gp, ag[:, None])[:, 0]
        m = m2
    return g


def _causal_convolve(g: NDArray[np.complex128], r: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """(g * r)_m = Σ_{q ≤ m} g_q r_{m−q} for each column of r (length r.shape[0]), by FFT."""
    n = r.shape[0]
    L = 1 << int(math.ceil(math.log2(max(2, g.size + n))))
    G = np.fft.fft(g[:n], L)
    R = np.fft.fft(r, L, axis=0)
    return np.fft.ifft(G[:, None] * R, axis=0)[:n]


def _window(n: NDArray[np.float64], L: float) -> NDArray[np.float64]:
    """Smooth (C∞) truncation weight of image n: 1 for n ≤ L/2, 0 for n ≥ L."""
    t = np.clip(2.0 * np.asarray(n, float) / L - 1.0, 0.0, 1.0)
    out = np.where(t <= 0.0, 1.0, 0.0)
    mid = (t > 0.0) & (t < 1.0)
    tm = t[mid]
    out[mid] = 1.0 / (1.0 + np.exp(np.minimum(1.0 / (1.0 - tm) - 1.0 / tm, 700.0)))
    return out


def _window_sets(windows, m: int):
    """Two sets of m window lengths (the first m and the last m of m + 1 spread over the pass)."""
    lo, hi = float(min(windows)), float(max(windows))
    Ls = np.linspace(lo, hi, m + 1)
    return [Ls[:m], Ls[1:]]


_GAUSS3 = np.polynomial.legendre.leggauss(3)
#: a cell whose r-interval w spans less than this phase of J₁(Ωr) (Ωw) and this fraction of the
#: distance d to the singularities r = ±jd of 1/√(r² + d²) is integrated with 3 Gauss nodes instead
#: of 6: the 3-node error, ~(Ωw)⁶·5e-7 and ~(w/4d)⁶ relative, stays below 1e-11 there
_NARROW_CELL = (0.1, 0.05)
_CHUNK = 1 << 20


def _cell_integrals(om: float, r1: NDArray, r2: NDArray, d: NDArray) -> NDArray[np.float64]:
    r"""``∫_{r1}^{r2} Ωd J₁(Ωr)/√(r² + d²) dr`` per live cell (Gauss–Legendre in r: 6 nodes,
    3 on the narrow cells of ``_NARROW_CELL``), in chunks of cells."""
    out = np.empty(r1.size)
    w = r2 - r1
    narrow = (om * w <= _NARROW_CELL[0]) & (w <= _NARROW_CELL[1] * d)
    for sel, (tg, wg) in ((np.flatnonzero(narrow), _GAUSS3), (np.flatnonzero(~narrow), _GAUSS)):
        for i0 in range(0, sel.size, _CHUNK // tg.size):
            j = sel[i0:i0 + _CHUNK // tg.size]
            a, b, dd = r1[j], r2[j], d[j]
            rr = 0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * tg[None, :]
            f = om * dd[:, None] * special.j1(om * rr) / np.sqrt(rr * rr + (dd * dd)[:, None])
            out[j] = 0.5 * (b - a) * (f @ wg)
    return out


#: points of the equispaced stencil of :func:`_live_cell_integrals` and the largest phase Ωw of
#: J₁(Ωr) over each of its cells; its error, ~2e-3·(Ωw)¹⁰ relative, stays below 1e-12 there
_STENCIL, _STENCIL_OMW = 10, 0.1


def _stencil_weights(n: int) -> NDArray[np.float64]:
    """∫ over [x_{n/2−1}, x_{n/2}] of the Lagrange basis of the nodes x_k = k, k = 0..n−1."""
    x = np.arange(n, dtype=float)
    w = np.empty(n)
    for k in range(n):
        c = np.poly1d([1.0])
        for j in range(n):
            if j != k:
                c = c * np.poly1d([1.0, -x[j]]) / (x[k] - x[j])
        ci = c.integ()
        w[k] = ci(n // 2) - ci(n // 2 - 1)
    return w


_STENCIL_W = _stencil_weights(_STENCIL)


def _stencil_cells(rows: NDArray) -> NDArray[np.intp]:
    """The cells (rows sorted) whose stencil of :func:`_live_cell_integrals` lies in their row."""
    n, half = rows.size, _STENCIL // 2
    first = np.flatnonzero(np.concatenate([[True], rows[1:] != rows[:-1]]))
    size = np.diff(np.concatenate([first, [n]]))
    i = np.arange(n)
    return np.flatnonzero((i - np.repeat(first, size) >= half) & (np.repeat(first + size, size) - i >= half))


def _live_cell_integrals(om: float, rows: NDArray, r1: NDArray, r2: NDArray, d: NDArray,
                         delta: float, inside: NDArray | None = None) -> NDArray[np.float64]:
    r"""``∫_{r1}^{r2} Ωd J₁(Ωr)/√(r² + d²) dr`` of every live cell (rows sorted, each row's cells
    consecutive in the offset), as :func:`_cell_integrals` but cheaper where the cells are narrow.

    In ``u = √(r² + d²)`` the integral is ``∫ Ωd J₁(Ωr)/r du`` over the cell's interval of u, of
    width δ (``delta``) on a uniform grid along each row, and ``J₁(Ωr)/r`` is an entire
    function of ``r² = u² − d²``: a cell whose 10-point stencil of grid edges (5 below its
    lower edge, 4 above its upper one, all in the same row and all with Ωw ≤ 0.1) exists is
    integrated by the Newton–Cotes rule of the degree-9 interpolant through them (one J₁ per
    cell edge, shared by 10 cells, instead of 3–6 Gauss nodes per cell); the others (near
    the Mach cone, wide cells, the ends of a row) by :func:`_cell_integrals`.  ``inside``: the
    cells of :func:`_stencil_cells` (computed if not given; it depends on the geometry only).
    """
    n = r2.size
    out = np.empty(n)
    if n == 0:
        return out
    half = _STENCIL // 2
    bad = np.concatenate([[0], np.cumsum(om * (r2 - r1) > _STENCIL_OMW)])
    j = _stencil_cells(rows) if inside is None else inside
    j = j[bad[j + half] == bad[j - half]]                   # every stencil cell narrow
    rest = np.ones(n, dtype=bool)
    rest[j] = False
    rest = np.flatnonzero(rest)
    if rest.size:
        out[rest] = _cell_integrals(om, r1[rest], r2[rest], d[rest])
    if j.size:
        x = om * r2
        h = (om * om) * d * special.j1(x) / x                 # Ωd J₁(Ωr)/r at every upper edge
        # Σ_k w_k h[i − half + k] for every i, one correlation over the rows laid end to end
        acc = np.correlate(h, _STENCIL_W, mode="valid")     # acc[m] = Σ_k w_k h[m + k]
        out[j] = delta * acc[j - half]
    return out


def _interval_integrals(a: NDArray, b: NDArray, d: NDArray, om: float, nu: float) -> NDArray[np.complex128]:
    r"""``∫_{a_i}^{b_i} e^{−jν√(r²+d_i²)} Ωd_i J₁(Ωr)/√(r²+d_i²) dr`` per interval i.

    Intervals longer than 0.5/(Ω+ν) are cut into
    ``⌈w(Ω+ν)/2π⌉ + 1`` panels of 12 Gauss nodes (the rule of the per-point integral it
    replaces); shorter ones, also short against the distance d of the singularities r = ±jd,
    take one panel of 6 nodes (error ~(w(Ω+ν))¹³·1e-13 and ~(w/4d)¹² relative, below 1e-14).
    """
    w = b - a
    rate = om + nu
    I = np.zeros(a.size, dtype=complex)
    short = (w * rate <= 0.5) & (w <= 0.25 * d)
    npan = np.where(short, 1, np.ceil(w * rate / _TWO_PI).astype(int) + 1)
    for sel, (tg, wg) in ((np.flatnonzero(short), _GAUSS), (np.flatnonzero(~short), _GAUSS12)):
        if sel.size == 0:
            continue
        pid = np.repeat(sel, npan[sel])                       # interval of every panel
        jp = np.arange(pid.size) - np.repeat(np.cumsum(npan[sel]) - npan[sel], npan[sel])
        width = w[pid] / npan[pid]
        for i0 in range(0, pid.size, _CHUNK // tg.size):
            p = slice(i0, i0 + _CHUNK // tg.size)
            lo, wd, dd = a[pid[p]] + jp[p] * width[p], width[p], d[pid[p]]
            r = lo[:, None] + 0.5 * wd[:, None] * (tg[None, :] + 1.0)
            u = np.sqrt(r * r + (dd * dd)[:, None])
            f = np.exp(-1j * nu * u) * om * dd[:, None] * special.j1(om * r) / u
            I += np.bincount(pid[p], weights=(0.5 * wd * (f.real @ wg)), minlength=a.size) \
                + 1j * np.bincount(pid[p], weights=(0.5 * wd * (f.imag @ wg)), minlength=a.size)
    return I


def _tail_sums(Ls, rates) -> NDArray[np.complex128]:
    r"""``T[r, p, i] = Σ_{n≥1} (1 − χ_{L_i}(n)) e^{j·rate_r·n} n^{−p}`` for p = 1/2, 3/2: the parts
    of the model tails that the windows L_i drop, shape ``(n_rates, 2, n_L)``.

    Each is summed as ``Σ (χ_{L'}(n) − χ_{L_i}(n)) zⁿ n^{−p}`` with a window L' so long
    (|rate|·L' ≥ 4000, L' ≥ 8L) that its own truncation error, that of a C∞ window at ~2000
    oscillation periods' width, is far below rounding; all rates, lengths and both p share
    one pass over n (in blocks), the terms with n < L/2 being exactly zero.
    """
    Ls = np.atleast_1d(np.asarray(Ls, float))
    rates = np.atleast_1d(np.asarray(rates, float))
    Lp = np.minimum(np.maximum(8.0 * Ls[None, :], 4000.0 / np.maximum(np.abs(rates), 1e-12)[:, None]), 4e6)
    out = np.zeros((rates.size, 2, Ls.size), dtype=complex)
    if rates.size == 0:
        return out
    row_end = np.floor(Lp.max(axis=1))                         # χ_L' and χ_L vanish beyond L'
    n0 = max(1, int(Ls.min() // 2))
    blk = 1 << 14
    for b0 in range(n0, int(row_end.max()) + 1, blk):
        n = np.arange(b0, min(b0 + blk, int(row_end.max()) + 1), dtype=float)
        act = np.flatnonzero(row_end >= b0)
        uq, inv = np.unique(Lp[act], return_inverse=True)
        chi_p = _window(n[None, :], uq[:, None])[inv.reshape(act.size, Ls.size)]   # (n_act, n_L, n)
        diff = chi_p - _window(n[None, :], Ls[:, None])[None]
        z = np.exp(1j * rates[act, None] * n[None, :])
        for ip, p in enumerate((0.5, 1.5)):
            zp = z * n[None, :] ** (-p)
            out[act, ip] += (diff @ zp.real[:, :, None])[..., 0] + 1j * (diff @ zp.imag[:, :, None])[..., 0]
    return out


def _tail_sum(L: float, rate: float, p: float) -> complex:
    r"""``Σ_{n≥1} (1 − χ_L(n)) e^{j·rate·n} n^{−p}`` (p = 1/2 or 3/2), see :func:`_tail_sums`."""
    return complex(_tail_sums([L], [rate])[0, (0.5, 1.5).index(p), 0])


def _batched_weights(n: NDArray[np.float64], Ls, slow: NDArray[np.float64]) -> NDArray[np.complex128]:
    """:func:`_corrected_weights` for several phases at once: ``slow`` (n_phases, n_slow) rates,
    each row with the same number of slow rates; returns (n_phases, n_images)."""
    Ls = np.asarray(list(Ls), float)
    slow = np.asarray(slow, float).reshape(slow.shape[0], -1)
    chi = _window(n[None, :], Ls[:, None])                     # (m, n_images)
    if slow.shape[1] == 0:
        return np.broadcast_to(chi[0].astype(complex), (slow.shape[0], n.size)).copy()
    g, s = slow.shape
    T = _tail_sums(Ls, slow.ravel()).reshape(g, 2 * s, Ls.size)   # rows: rate 1 p=½, p=3/2, rate 2, ...
    A = np.concatenate([np.ones((g, 1, Ls.size), dtype=complex), T], axis=1)
    rhs = np.zeros((g, Ls.size), dtype=complex)
    rhs[:, 0] = 1.0
    c = np.linalg.solve(A, rhs[..., None])[..., 0]             # (g, m)
    return c @ chi


def _corrected_weights(n: NDArray[np.float64], Ls, slow: NDArray[np.float64]) -> NDArray[np.complex128]:
    r"""Weights of the upstream images that sum their series to the limit, slow terms removed.

    ``Σ_i c_i χ_{L_i}(n)`` with Σ c_i = 1 and, for every slow rate r and p ∈ {1/2, 3/2},
    ``Σ_i c_i T_p(L_i) = 0`` (T: :func:`_tail_sums`): the truncation errors of the model terms
    ``e^{jrn} n^{−p}`` cancel, fast terms are cut off by the smooth windows.
    """
    return _batched_weights(np.asarray(n, float), Ls, np.asarray(slow, float)[None, :])[0]
