r"""Incompressible flat-plate cascade in travelling-wave motion (plunge, pitch, gust).

An infinite, linear cascade of flat plates at zero mean incidence in a uniform
incompressible stream, every blade oscillating with the same amplitude and a
constant interblade phase angle β, or struck by a convected transverse gust
whose phase advances by β from blade to blade.  The plates, their shed wakes
and the gust are all linearised about the undisturbed stream U along the chord.

Conventions (identical to :mod:`cascade_sim.aero.theodorsen`, seed eq.B4)
--------------------------------------------------------------------------
Time dependence ``e^{jωt}``, ``k = ωb/U``, ``b`` the semi-chord, ``c = 2b``::

    L/b  = πρb²ω² (ℓ_hh h/b + ℓ_hα α + ℓ_hw w/U)
    M/b² = πρb²ω² (ℓ_αh h/b + ℓ_αα α + ℓ_αw w/U)

h positive down, α positive nose up about the elastic axis ``x = a·b`` (a in
semi-chords aft of mid-chord), L positive up, M positive nose up about the
elastic axis, w the upwash (positive up).  :meth:`FlatPlateCascade.k2l` returns
``Q = k²ℓ``, shape ``(n_beta, n_k, 2, 3)``, rows (lift, moment), columns
(h, α, w).

Geometry, in chord-aligned axes (x downstream along the chord, y up, i.e.
opposite to h): blade i+1's leading edge sits at blade i's plus
``s·(sin ξ, cos ξ)``, with s the gap (``s/c = gap_chord``) and ξ the stagger
angle.  Blade i moves as ``q_i = q̄ e^{j(ωt + iβ)}``; the gust seen by blade i is
``w̄ e^{j(ωt + iβ − k x/b)}`` with x from that blade's mid-chord (or from its
leading edge, ``gust_reference="leading_edge"``, which multiplies the gust
column by ``e^{−jk}`` exactly as ``S_LE = S e^{−jk}`` in theodorsen.py).

Reference velocity and incidence
--------------------------------
U is the velocity of the undisturbed stream far upstream, and α is measured
from it.  This is the incidence "as the unsteady model sees it".  Steady
cascade theory usually quotes the lift slope against the incidence to the
vector-mean velocity instead (Weinig: ``dC_L/dα_m = 2πK``).  The two differ
at β = 0 through the mean deflection of the stream, and
``dC_L/dα = 2πK / (1 + (π/2)(c/s) K cos ξ)``.  Here ``C_L = L/(½ρU²c) = π·k²ℓ_hα``
per radian (2π for the isolated airfoil).

Method
------
Frequency-domain discrete-vortex (Gauss–Jacobi) method with exact cascade sums
(all lengths in semi-chords, U = 1):

* Bound vorticity of blade 0 in N discrete vortices at
  ``x_k = cos(2kπ/(2N+1))`` with collocation points
  ``x_r = cos((2r−1)π/(2N+1))``, ``k, r = 1..N``.  This is Gauss–Jacobi
  quadrature with the Kutta weight ``√((1−x)/(1+x))``.  It is exact for the
  Cauchy kernel (the isolated steady plate gives exactly 2π for any N), has
  the Kutta condition built in, and converges spectrally for smooth
  interference kernels.
* The upwash at ``ζ`` (field point minus vortex, as a complex position
  x + iy) induced by a clockwise unit vortex and its images on all blades,
  with the interblade phase weights, is −1/(2π) times the closed-form
  cascade sum (:func:`cascade_row_sum`)::

      Σ_n e^{jnβ} Re[1/(ζ − nD)],      D = s (sin ξ + i cos ξ),

  evaluated, with u = ζ/D and 0 ≤ β < 2π, from::

      F(β; u) = Σ_n e^{inβ}/(u − n) = π e^{i(β−π)u}/sin πu.

  The weights e^{jnβ} are complex in *time* while ζ is complex in *space*, so
  the sum is assembled as ½[F(β)/D + conj(F(2π−β)/D)], with the spatial i
  then read as the temporal j.  This is regular for every β, including β = 0.
* Each blade sheds a continuous harmonic wake of strength
  ``γ_w = −jkΓ e^{−jk(x−x_TE)}`` (Kelvin, Γ the blade's bound circulation),
  convected along the chord line to infinity.  The upwash of the wakes of all
  blades is integrated along the wake direction σ.  Three pieces:

  1. The blade's own wake is done in closed form, ``e^{jkd}E₁(jkd)``.  Its
     logarithmic singularity at the trailing edge is projected exactly onto
     the Chebyshev (3rd kind) upwash basis, so the isolated airfoil
     reproduces Theodorsen and Sears to machine precision for N ≥ 8.
  2. Over ``0 ≤ σ ≤ σ_A`` (σ_A = s/(2 cos ξ)) the cascade sum minus its
     nearly singular terms is integrated by Filon–Legendre quadrature, which
     is exact for polynomials times ``e^{−jkσ}``, uniformly in k.  The
     nearly singular terms (the own wake and the upstream blades' wakes that
     pass within one panel length of the blade) are added back exactly with
     complex exponential integrals.
  3. Beyond σ_A the field point is at least s/2 away from the row of wake
     vortices, so the cascade sum is an exponentially convergent series of
     Bloch modes ``e^{−κσ cos ξ/s ∓ jκσ sin ξ/s}``, κ = β + 2πm or 2π(m+1) − β.
     These are integrated in closed form.  The slowest mode (κ → 0 as β → 0)
     gives the factor ``jk/(jk + κ cos ξ/s ± jκ sin ξ/s)``.

  Tandem rows (ξ = ±90°) have no decay normal to the row.  There the exact
  Bloch periodicity in σ sums the wakes of all upstream blades as the
  geometric series ``1/(1 − e^{−j(ks/b ± β)})``.  This is singular, a
  physical resonance of linear tandem theory, when ``ks/b ± β ≡ 0 (mod 2π)``
  with k > 0; those points raise :class:`AeroError`.
* The wake enters the collocation equations as a rank-one term, so each β
  needs one N×N inverse and each (β, k) is finished by a Sherman–Morrison
  update.  Forces come from the linearised unsteady Bernoulli equation
  ``Δp = ρ[Uγ + jω∫γ dx]`` on blade 0.

Limits
------
* k → 0 is regular, and ``k2l(β, 0)`` is the quasi-steady cascade.  The double
  limit (k, β) → (0, 0) is not uniform, and this is physics, not numerics.
  For β = 0 the wake vorticity shed by the whole row as k → 0 deflects the
  stream (the cascade turns it), while for β ≠ 0 its influence fades once
  k ≪ |β|·b cos ξ/s.  ``k2l`` at k = 0 therefore returns, for β = 0, the limit
  k → 0⁺ (the steady cascade referred to the upstream velocity: Weinig's
  result above), and for β ≠ 0 the steady response to a travelling-wave
  incidence.  For every k > 0 the coefficients are continuous in β at β = 0,
  and for every β they are continuous in k at k = 0.  The scale of the
  transition in β is ``|β| ≈ k s/(b cos ξ)``.
* s/c → ∞ recovers Theodorsen (motion) and Sears (gust).

  The approach to the isolated airfoil is not uniform in k either.  The
  neighbours' wakes act through ``e^{−k s cos ξ/b}``, so at fixed s/c the
  cascade effect at small k is larger than O(c/s).  At s/c = 100 and
  ξ = 80° it is 3 % for k = 0.05; at s/c = 10³ it is ≤ 1.5e-5 for k ≥ 0.05.

Damping sign
------------
With e^{jωt} and the moment on the right of ``I α̈ + K_α α = M``, the work
done by the air per cycle is ``π·πρb⁴ω² Im(ℓ_αα)|α|²``.  So ``Im ℓ_αα < 0``
is aerodynamic damping (Theodorsen about the quarter chord:
``Im k²ℓ_αα = −k``).  For typical cascades (s/c ≈ 0.8–1, ξ = 30–60°) the
model reproduces Whitehead's trend.  With the axis at the quarter chord,
torsion is damped for every β once k ≳ 0.2 (below that a band of β is
undamped).  With the axis at the three-quarter chord the least-damped β is
much worse, and it becomes undamped over part of the β range (e.g. s/c = 1,
ξ = 60°, k = 0.5).

Cost and resolution
-------------------
:func:`default_n_vortices` uses N = 24 (converged to ~1e-7) unless
neighbouring blades come close: ``⌈4c/h⌉`` for overlapping blades at normal
distance ``h = s cos ξ``, ``⌈4/√δ⌉`` for a trailing-edge-to-leading-edge
distance δ (chords).  A 36 × 40 (β, k) table takes 0.03–0.1 s for N = 24 on
two cores (``benchmarks/aero_table.py``).  The cost of the wake quadrature
grows like ``1/cos ξ`` for nearly tandem rows: 115 panels and 1.3 s per
table at 89.5°.  Staggers with ``0 < 90° − |ξ| < 0.5°`` are therefore
refused; exactly ±90° (tandem) is handled exactly and cheaply.

References
----------
Whitehead, D.S. (1960) *Force and moment coefficients for vibrating aerofoils
in cascade*, ARC R&M 3254.  Weinig, F. (1935) *Die Strömung um die Schaufeln
von Turbomaschinen*.  Theodorsen (1935) NACA Rep. 496; Sears (1941).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import fft, special

from ..errors import AeroError
from .source import AeroSource, as_beta, as_k
from .theodorsen import GUST_REFERENCES

__all__ = ["FlatPlateCascade", "default_n_vortices", "weinig_lift_slope", "cascade_row_sum",
           "harmonic_wake_integral", "NEAR_TANDEM_DEG", "MAX_N_VORTICES"]

_TWO_PI = 2.0 * math.pi
#: staggers closer than this to ±90° (but not equal) are refused (cost ∝ 1/cos ξ)
NEAR_TANDEM_DEG = 0.5
_N_FILON = 20      # Gauss-Legendre nodes per Filon panel
_C_TAIL = 0.5      # the Bloch-mode tail starts where the distance to the wake row is ≥ C_TAIL·s
_MODE_TOL = 1e-16  # truncation of the Bloch-mode tail
_BLOCK_ELEMENTS = 2 ** 22  # β-blocking of k2l: temporaries of about this many complex numbers
#: the largest default number of bound vortices (denser, more staggered rows are refused)
MAX_N_VORTICES = 256


# --------------------------------------------------------------------------------------
# special functions
# --------------------------------------------------------------------------------------

def _e1_scaled(z: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """e^z E₁(z) for complex z off the cut (−∞, 0]; overflow-free for large |z|."""
    z = np.asarray(z, dtype=complex)
    out = np.empty_like(z)
    big = np.abs(z) > 40.0
    small = ~big
    zs = z[small]
    out[small] = np.exp(zs) * special.exp1(zs)
    if np.any(big):
        zb = z[big]
        term = 1.0 / zb
        total = term.copy()
        for n in range(1, 41):  # asymptotic series, smallest term ~ 40!/40^41 ≈ 2e-18
            term = term * (-n / zb)
            total += term
        out[big] = total
    return out


def harmonic_wake_integral(k: ArrayLike, X: ArrayLike, Y: ArrayLike) -> NDArray[np.complex128]:
    r"""``∫₀^∞ e^{−jkσ} (X−σ)/((X−σ)² + Y²) dσ`` for k > 0 (arrays broadcast).

    2π times the upwash at (X, Y), relative to the start of a semi-infinite
    vortex sheet along +x, of strength ``e^{−jkσ}`` (counter-clockwise
    positive).  The integrand is ``−½[1/(σ−c₊) + 1/(σ−c₋)]`` with
    ``c± = X ± j|Y|``.  With ``z = −jkc``, ``∫₀^∞ e^{−jkσ}/(σ−c) dσ = e^{z}E₁(z)``,
    plus the residue ``−2πj e^{z}`` when c lies in the fourth quadrant.
    For Y = 0 the result is the principal value.  The integral converges in
    the Abel sense (a wake decaying at infinity).
    """
    k, X, Y = np.broadcast_arrays(np.asarray(k, float), np.asarray(X, float),
                                  np.abs(np.asarray(Y, float)))
    kx = -k * X + 0.0  # "+ 0.0" turns −0.0 into +0.0 (upper side of E₁'s cut)
    z_up = (k * Y) + 1j * kx
    z_lo = (-k * Y) + 1j * kx
    i_up = _e1_scaled(z_up)
    i_lo = _e1_scaled(z_lo)
    res = X > 0
    if np.any(res):
        i_lo = np.where(res, i_lo - 2j * np.pi * np.exp(np.where(res, z_lo, 0.0)), i_lo)
    return -0.5 * (i_up + i_lo)


def cascade_row_sum(beta: ArrayLike, zeta: ArrayLike, D: complex) -> NDArray[np.complex128]:
    r"""Closed-form cascade sum ``Σ_n e^{jnβ} Re[1/(ζ − nD)]`` (symmetric partial sums).

    Parameters
    ----------
    beta : array_like
        Interblade phase, radians (any value; reduced to [0, 2π)); broadcast with ζ.
    zeta : array_like of complex
        Field point minus vortex position, in the *spatial* complex plane
        (x + iy).  It must not coincide with a lattice point nD.
    D : complex
        Blade-to-blade offset, spatial complex, with Im D ≥ 0 and D ≠ 0.

    Returns
    -------
    ndarray of complex
        The sum as a *temporal* complex number (its imaginary part is the
        sin(nβ) part).  At β = 0 the value is the β → 0⁺ limit.  This differs
        from the symmetric β = 0 sum by the uniform term ``−j Re(π/D)``, which
        cancels exactly against the wakes (Kelvin) in the cascade solution.

    Notes
    -----
    With ``u = ζ/D`` and ``F(β; u) = Σ e^{inβ}/(u−n) = 2πi e^{iβu}/(e^{2πiu} − 1)``
    (Im u ≥ 0, 0 ≤ β < 2π), the sum is ``½[F(β)/D + conj(F(2π−β)/D)]`` read
    with i → j.  For Im u < 0 it uses ``F(β; ū) = conj(F(2π−β; u))``.
    """
    beta = np.mod(np.asarray(beta, dtype=float), _TWO_PI)
    u = np.asarray(zeta, dtype=complex) / D
    lower = u.imag < 0
    ut = np.where(lower, np.conj(u), u)
    e = np.expm1(2j * np.pi * ut)
    f1 = 2j * np.pi * np.exp(1j * beta * ut) / e
    f2 = 2j * np.pi * np.exp(1j * (_TWO_PI - beta) * ut) / e
    up = 0.5 * (f1 / D + np.conj(f2 / D))
    lo = 0.5 * (np.conj(f2) / D + f1 / np.conj(D))
    return np.where(lower, lo, up)


# coefficients of π/sin(πv) − 1/v = Σ_k c_k v^{2k−1},  c_k = 2(1 − 2^{1−2k}) ζ(2k)
_CSC_SERIES = np.array([2.0 * (1.0 - 2.0 ** (1 - 2 * kk)) * special.zeta(2 * kk) for kk in range(1, 18)])


def _regular_line_sum(beta: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.complex128]:
    """``Σ_n e^{jnβ}/(v − n) − 1/v`` for real v, |v| ≤ 1 (0 ≤ β < 2π), free of cancellation.

    The sum is ``π e^{jγv}/sin(πv)`` with γ = β − π, so the regular part is
    ``jγ·(e^{jγv} − 1)/(jγv) + e^{jγv}(π/sin πv − 1/v)``, the last bracket
    from its Taylor series when |v| < 1/4.
    """
    gamma = np.asarray(beta, dtype=float) - np.pi
    v = np.asarray(v, dtype=float)
    z = 1j * gamma * v
    zs = np.where(z == 0, 1.0, z)
    e1 = np.where(z == 0, 1.0, np.expm1(zs) / zs)              # (e^z − 1)/z
    small = np.abs(v) < 0.25
    vs = np.where(small, v, 0.0)
    series = np.polynomial.polynomial.polyval(vs * vs, _CSC_SERIES) * vs
    vd = np.where(small, 0.5, v)
    direct = np.pi / np.sin(np.pi * vd) - 1.0 / vd
    p = np.where(small, series, direct)
    return 1j * gamma * e1 + np.exp(z) * p


def _legendre_filon(a: float, b: float, n: int, k: NDArray[np.float64]):
    """Nodes σ_q on [a, b] and weights Ω_q(k) with Σ_q Ω_q f(σ_q) ≈ ∫_a^b e^{−jkσ} f dσ.

    Filon-Legendre: f is expanded in Legendre polynomials from its values at
    the n Gauss-Legendre nodes, then ``∫₋₁¹ P_m(t) e^{−jωt} dt = 2(−j)^m j_m(ω)``.
    The rule is exact for polynomials of degree < n times e^{−jkσ}, for every k.
    """
    t, w = np.polynomial.legendre.leggauss(n)
    half = 0.5 * (b - a)
    mid = 0.5 * (a + b)
    m = np.arange(n)
    P = np.polynomial.legendre.legvander(t, n - 1)            # (n_nodes, n_modes)
    T = (2 * m + 1)[:, None] / 2.0 * (P * w[:, None]).T       # coefficients c = T f
    jn = special.spherical_jn(m[None, :], (k * half)[:, None])  # (n_k, n_modes)
    mom = 2.0 * ((-1j) ** m)[None, :] * jn
    omega = half * np.exp(-1j * k * mid)[:, None] * (mom @ T)  # (n_k, n_nodes)
    return mid + half * t, omega


# --------------------------------------------------------------------------------------
# closed-form helpers
# --------------------------------------------------------------------------------------

def weinig_lift_slope(gap_chord: float, stagger_deg: float, reference: str = "upstream") -> float:
    r"""Steady lift slope dC_L/dα of a flat-plate cascade at ξ = 0 or ξ = ±90° (Weinig).

    ``K = (2s/πc) tanh(πc/2s)`` (ξ = 0), ``K = (2s/πc) tan(πc/2s)`` (ξ = ±90°, s/c > 1).
    ``dC_L/dα_m = 2πK`` against the vector-mean incidence (``reference="mean"``),
    ``2πK/(1 + (π/2)(c/s)K cos ξ)`` against the upstream incidence
    (``reference="upstream"``, the convention of :class:`FlatPlateCascade`).
    """
    sc = float(gap_chord)
    if not sc > 0:
        raise AeroError(f"gap_chord must be > 0, got {gap_chord!r}")
    xi = float(stagger_deg)
    if xi == 0.0:
        K = (2 * sc / np.pi) * np.tanh(np.pi / (2 * sc))
    elif abs(xi) == 90.0:
        if sc <= 1.0:
            raise AeroError(f"tandem Weinig factor needs gap_chord > 1, got {gap_chord!r}")
        K = (2 * sc / np.pi) * np.tan(np.pi / (2 * sc))
    else:
        raise AeroError(f"weinig_lift_slope covers stagger 0 or ±90 deg only, got {stagger_deg!r}")
    if reference == "mean":
        return 2 * np.pi * K
    if reference == "upstream":
        return 2 * np.pi * K / (1 + 0.5 * np.pi / sc * K * np.cos(np.radians(xi)))
    raise AeroError(f"reference must be 'mean' or 'upstream', got {reference!r}")


def default_n_vortices(gap_chord: float, stagger_deg: float) -> int:
    """Default number of bound vortices per blade for a geometry (24 ≤ N ≤ MAX_N_VORTICES).

    24 converges to about 1e-7 when neighbouring blades are well separated.
    Otherwise the distance δ (in chords) between a blade and its neighbour
    sets the smoothness of the interference kernel.  When the blades overlap
    in x (``s·|sin ξ| < c``), δ is the normal distance ``s cos ξ`` and
    ``N = ⌈4/δ⌉``.  Otherwise δ is the distance from a trailing edge to the
    next leading edge and ``N = ⌈4/√δ⌉``: the near singularity sits off an
    end of the chord, where the Chebyshev-type nodes cluster.

    Raises
    ------
    AeroError
        If that exceeds :data:`MAX_N_VORTICES` (blades almost touching).
    """
    sc = float(gap_chord)
    tandem = abs(float(stagger_deg)) == 90.0
    xi = math.radians(float(stagger_deg))
    h = 0.0 if tandem else sc * abs(math.cos(xi))   # normal distance between chord lines
    dx = sc if tandem else sc * abs(math.sin(xi))    # chordwise offset of the neighbour
    if dx < 1.0:
        delta = h
        n = int(math.ceil(4.0 / delta))
    else:
        delta = math.hypot(dx - 1.0, h)
        n = int(math.ceil(4.0 / math.sqrt(delta)))
    n = max(24, n)
    if n > MAX_N_VORTICES:
        raise AeroError(f"gap_chord = {gap_chord!r}, stagger_deg = {stagger_deg!r}: neighbouring "
                        f"blades only {delta:.3g} chords apart need about {n} vortices per blade "
                        f"(more than {MAX_N_VORTICES}); pass n_panels explicitly to force it")
    return n


# --------------------------------------------------------------------------------------
# the cascade
# --------------------------------------------------------------------------------------

class FlatPlateCascade(AeroSource):
    r"""Incompressible flat-plate cascade: k²ℓ(β, k) for plunge, pitch and a convected gust.

    See the module docstring for the equations, conventions and method.

    Parameters
    ----------
    gap_chord : float
        Gap-to-chord ratio s/c > 0 (s/c > 1 for a tandem row, |ξ| = 90°).
    stagger_deg : float
        Stagger angle ξ in degrees, |ξ| ≤ 90.  Blade i+1's leading edge sits at
        blade i's plus s·(sin ξ, cos ξ) in chord axes (x downstream, y up).
        Staggers with ``0 < 90 − |ξ| < NEAR_TANDEM_DEG`` are refused (see the
        module notes).
    elastic_axis : float
        a, the pitch axis in semi-chords aft of mid-chord (−1 LE, +1 TE).
    gust_reference : {"midchord", "leading_edge"}
        Phase reference of the gust column (``S_LE = S e^{−jk}``).
    n_panels : int, optional
        Number N of bound vortices (and collocation points) per blade, ≥ 2.
        Default: :func:`default_n_vortices` (24 for well-separated blades,
        converged to ~1e-7).

    Attributes
    ----------
    gap_chord, stagger_deg, elastic_axis, gust_reference, n_panels
    vortex_points, collocation_points : ndarray
        Chordwise positions x/b of the bound vortices and collocation points.

    Notes
    -----
    The coefficients are referred to the far-upstream velocity U and to the
    incidence measured from it (module docstring, "Reference velocity and
    incidence").  ``k2l(β, k)`` returns ``Q = k²ℓ``, and ``C_L/α = π Q_hα``.

    Examples
    --------
    >>> fp = FlatPlateCascade(gap_chord=1.0, stagger_deg=0.0)
    >>> q = fp.k2l([0.0], [0.0])
    >>> round(float(np.pi * q[0, 0, 0, 1].real), 4)   # Weinig, upstream reference
    1.9136
    """

    phase_independent = False

    def __init__(self, gap_chord: float, stagger_deg: float, elastic_axis: float = 0.0,
                 gust_reference: str = "midchord", n_panels: int | None = None) -> None:
        sc = as_float(gap_chord, "gap_chord")
        xi = as_float(stagger_deg, "stagger_deg")
        if not math.isfinite(sc) or sc <= 0:
            raise AeroError(f"gap_chord (s/c) must be finite and > 0, got {gap_chord!r}")
        if not math.isfinite(xi) or abs(xi) > 90.0:
            raise AeroError(f"stagger_deg must be finite with |stagger_deg| <= 90, got {stagger_deg!r}")
        if abs(xi) == 90.0 and sc <= 1.0:
            raise AeroError(f"stagger_deg = {xi:g} (tandem row) needs gap_chord > 1, or the "
                            f"blades overlap; got gap_chord = {gap_chord!r}")
        if 0.0 < 90.0 - abs(xi) < NEAR_TANDEM_DEG:
            raise AeroError(f"stagger_deg = {stagger_deg!r} is within {NEAR_TANDEM_DEG} deg of ±90 "
                            f"but not tandem; not supported (the wake quadrature cost grows like "
                            f"1/cos ξ): use |stagger_deg| <= {90 - NEAR_TANDEM_DEG:g} or exactly ±90")
        a = check_axis_gust(elastic_axis, gust_reference)
        if n_panels is None:
            n = default_n_vortices(sc, xi)
        else:
            if isinstance(n_panels, bool) or not isinstance(n_panels, (int, np.integer)) or n_panels < 2:
                raise AeroError(f"n_panels must be an integer >= 2, got {n_panels!r}")
            n = int(n_panels)
        self.gap_chord = sc
        self.stagger_deg = xi
        self.elastic_axis = a
        self.gust_reference = gust_reference
        self.n_panels = n
        self._setup()

    # ------------------------------------------------------------------ geometry
    def _setup(self) -> None:
        n = self.n_panels
        self._s = 2.0 * self.gap_chord                       # gap in semi-chords
        self._tandem = abs(self.stagger_deg) == 90.0
        if self._tandem:
            self._sin, self._cos = math.copysign(1.0, self.stagger_deg), 0.0
        else:
            xi = math.radians(self.stagger_deg)
            self._sin, self._cos = math.sin(xi), math.cos(xi)
        self._D = self._s * complex(self._sin, self._cos)  # blade-to-blade offset (spatial complex)
        th_v = 2.0 * np.arange(1, n + 1) * np.pi / (2 * n + 1)
        th_c = (2.0 * np.arange(1, n + 1) - 1.0) * np.pi / (2 * n + 1)
        self.vortex_points = np.cos(th_v)
        self.collocation_points = np.cos(th_c)
        self._xv, self._xc = self.vortex_points, self.collocation_points
        self._Xc = self._xc - 1.0                            # collocation points relative to the TE
        m = np.arange(n)                                      # V_m(x_r), Chebyshev 3rd kind
        self._V = np.cos((m[None, :] + 0.5) * th_c[:, None]) / np.cos(0.5 * th_c[:, None])
        self._dzeta = self._xc[:, None] - self._xv[None, :]
        if self._tandem:
            self._setup_tandem()
        else:
            self._setup_general()

    def _setup_general(self) -> None:
        s, c, sn = self._s, self._cos, self._sin
        sig_a = _C_TAIL * s / c
        n_pan = max(1, int(math.ceil(sig_a / (_C_TAIL * s))))
        L = sig_a / n_pan
        self._sig_a = sig_a
        self._panels = [(i * L, (i + 1) * L) for i in range(n_pan)]
        # other blades' wakes whose poles in the complex σ-plane come within L of [0, σ_A]
        # are subtracted from the integrand and added back in closed form
        n_cand = int(math.ceil(L / (s * c))) + 2
        cand = np.array([i for i in range(-n_cand, n_cand + 1) if i != 0], dtype=int)
        Xp = self._Xc[None, :] - cand[:, None] * s * sn
        Yp = (cand * s * c)[:, None]
        dx = np.maximum(0.0, -Xp) + np.maximum(0.0, Xp - sig_a)
        dist = np.sqrt(dx ** 2 + Yp ** 2).min(axis=1)
        self._sub = cand[dist < L]
        # Bloch-mode tail: the field points are ≥ d_a from the wake row for σ ≥ σ_A
        d_a = (sig_a + 1.0 - self._xc.max()) * c
        self._n_modes = int(math.ceil(-math.log(_MODE_TOL) / (_TWO_PI * d_a / s))) + 1

    def _setup_tandem(self) -> None:
        s = self._s
        # the nearest pole not subtracted (blade n = −2·sgn) is g beyond σ = s: grade toward it
        g = s - 2.0 + (1.0 - self._xc.max())
        edges = [s]
        while edges[-1] > 0.0:
            edges.append(max(0.0, edges[-1] - min(0.5 * s, s + g - edges[-1])))
        edges = edges[::-1]
        self._panels = list(zip(edges[:-1], edges[1:]))

    # ------------------------------------------------------------------ own wake, projected
    def own_wake_upwash(self, k: ArrayLike) -> NDArray[np.complex128]:
        r"""Upwash at the collocation points due to the blade's own wake of unit TE strength.

        The upwash is ``(1/2π) e^{jkd} E₁(jkd)``, ``d = 1 − x/b``.  Its
        logarithmic singularity at the trailing edge is projected exactly onto
        the upwash basis ``V_0..V_{N−1}`` (Chebyshev polynomials of the third
        kind, the exact upwash of the Kutta-weighted vorticity basis).  This
        makes the isolated airfoil exact (Theodorsen).  Shape (n_k, N); needs k > 0.
        """
        k = as_k(k)
        if np.any(k <= 0):
            raise AeroError("own_wake_upwash needs k > 0 (the wake strength vanishes at k = 0)")
        n = self.n_panels
        P = n + 1
        kmax = float(k.max())
        M = max(2 * P, 64) + int(4 * kmax) + 32
        th = (np.arange(M) + 0.5) * np.pi / M
        d = 1.0 - np.cos(th)
        z = 1j * k[:, None] * d[None, :]
        # smooth part: (1/2π) e^{z} [−γ − log(jk) + Ein(z)],  Ein(z) = E₁(z) + log z + γ (entire)
        ein = np.empty_like(z)
        small = np.abs(z) < 1e-3
        zs = z[small]
        ein[small] = zs - zs ** 2 / 4 + zs ** 3 / 18 - zs ** 4 / 96
        zl = z[~small]
        ein[~small] = special.exp1(zl) + np.log(zl) + np.euler_gamma
        smooth = (np.exp(z) * (-np.euler_gamma - np.log(1j * k)[:, None] + ein)) / (2 * np.pi)
        w = fft.dct(smooth, type=2, axis=1)[:, :P + 1] / M       # cosine-series coefficients
        w[:, 0] *= 0.5
        # singular part: −(1/2π) e^{jk} e^{−jk cos θ} log(1 − cos θ), as a product of cosine series
        # e^{−jk cos θ} = Σ (−j)^|n| J_|n|(k) e^{inθ};  log(1 − cos θ) = −log 2 − Σ_{n≠0} e^{inθ}/|n|
        na = int(kmax) + 40
        nn = np.arange(-na, na + 1)
        alpha = ((-1j) ** np.abs(nn))[None, :] * special.jv(np.abs(nn)[None, :], k[:, None])
        p = np.arange(P + 1)
        mm = np.abs(p[:, None] - nn[None, :])
        lg = np.where(mm == 0, -math.log(2.0), -1.0 / np.maximum(mm, 1))
        gam = alpha @ lg.T
        w = w + np.where(p == 0, gam, 2 * gam) * (-np.exp(1j * k) / (2 * np.pi))[:, None]
        # projection onto V_m: c_0 = w_0 + w_1/2, c_m = (w_m + w_{m+1})/2
        cm = np.empty((k.size, n), dtype=complex)
        cm[:, 0] = w[:, 0] + 0.5 * w[:, 1]
        cm[:, 1:] = 0.5 * (w[:, 1:n] + w[:, 2:n + 1])
        return cm @ self._V.T

    # ------------------------------------------------------------------ cascade wakes
    def _cascade_wake_general(self, bm: NDArray[np.float64], k: NDArray[np.float64],
                              filon: list) -> NDArray[np.complex128]:
        """u_casc (n_b, n_k, N): upwash per unit Γ from the wakes of all blades but blade 0; k > 0."""
        s, c, sn, D = self._s, self._cos, self._sin, self._D
        X = self._Xc
        sub = self._sub
        sa = self._sig_a
        J = np.zeros((bm.size, k.size, self.n_panels), dtype=complex)
        ph = np.exp(1j * np.outer(bm, sub)) if sub.size else None        # (nb, ns)
        # (2) Filon-Legendre over [0, σ_A] of the row sum minus its near-singular terms
        for sig, om in filon:
            zeta = X[:, None] - sig[None, :]                               # (N, nq), real
            f = cascade_row_sum(bm[:, None, None], zeta[None, :, :], D) - 1.0 / zeta[None]
            if sub.size:
                vn = (1.0 / (zeta[None, :, :] - (sub * D)[:, None, None])).real   # (ns, N, nq)
                f = f - np.einsum("bs,srq->brq", ph, vn)
            J += np.einsum("brq,kq->bkr", f, om)
        # the subtracted wakes over [0, σ_A], in closed form
        if sub.size:
            Xn = X[None, :] - (sub * s * sn)[:, None]                      # (ns, N)
            Yn = np.broadcast_to((-sub * s * c)[:, None], Xn.shape)
            kk = k[:, None, None]
            seg = (harmonic_wake_integral(kk, Xn[None], Yn[None])
                   - np.exp(-1j * k * sa)[:, None, None]
                   * harmonic_wake_integral(kk, Xn[None] - sa, Yn[None]))  # (nk, ns, N)
            J += np.einsum("bs,ksr->bkr", ph, seg)
        # blade 0's own wake beyond σ_A is in the tail below but belongs to own_wake_upwash
        J -= (np.exp(-1j * k * sa)[:, None] * harmonic_wake_integral(k[:, None], X[None, :] - sa, 0.0))[None]
        u = (1j * k / (2 * np.pi))[None, :, None] * J
        # (3) Bloch-mode tail beyond σ_A: Σ amp/Λ, times jk/(2π)
        amp, lam = self._tail_modes(bm, k)
        rho = (1j * k)[None, :, None] / lam                                # (nb, nk, 2M)
        u += np.exp(-1j * k * sa)[None, :, None] * np.einsum("brm,bkm->bkr", amp, rho) / (2 * np.pi)
        return u

    def _tail_modes(self, bm: NDArray[np.float64], k: NDArray[np.float64]):
        r"""Bloch modes of the row sum for σ ≥ σ_A.

        ``∫_{σ_A}^∞ e^{−jkσ} f dσ = e^{−jkσ_A} Σ_modes amp/Λ``.  For Im u > 0
        (u = (X − σ)/D) the sum is ``½[F₁/D + conj(F₂/D)]`` with
        ``F₁ = −2πi Σ_m e^{iκu}``, κ = β + 2πm, and ``F₂`` the same with
        κ = 2π(m+1) − β.  Returns amp (n_b, N, 2M) (the value at σ_A without
        e^{−jkσ_A}) and Λ (n_b, n_k, 2M), with Re Λ = κ cos ξ/s ≥ 0.
        """
        D, sa = self._D, self._sig_a
        m = np.arange(self._n_modes)
        kap1 = bm[:, None] + _TWO_PI * m[None, :]
        kap2 = _TWO_PI * (m[None, :] + 1) - bm[:, None]
        ur = self._Xc / D
        a1 = (-2j * np.pi / D) * np.exp(1j * kap1[:, None, :] * (ur[None, :, None] - sa / D))
        a2 = (2j * np.pi / np.conj(D)) * np.exp(-1j * kap2[:, None, :] * (np.conj(ur)[None, :, None]
                                                                          - sa / np.conj(D)))
        amp = 0.5 * np.concatenate([a1, a2], axis=2)
        lam1 = 1j * k[None, :, None] + (1j * kap1 / D)[:, None, :]
        lam2 = 1j * k[None, :, None] - (1j * kap2 / np.conj(D))[:, None, :]
        return amp, np.concatenate([lam1, lam2], axis=2)

    def _cascade_wake_tandem(self, bm: NDArray[np.float64], k: NDArray[np.float64],
                             filon: list) -> NDArray[np.complex128]:
        """Tandem row: u_casc (n_b, n_k, N) via the Bloch periodicity of the wake row; k > 0."""
        s, D = self._s, self._D
        sgn = 1.0 if self._sin > 0 else -1.0
        X = self._Xc
        ph_star = np.exp(-1j * sgn * bm)              # weight of blade n* = −sgn (just upstream)
        per = np.zeros((bm.size, k.size, self.n_panels), dtype=complex)
        nstar = -sgn
        for sig, om in filon:
            zeta = X[:, None] - sig[None, :]
            # row sum minus the n = 0 and n = n* terms; the n* pole lies inside [0, s], so the
            # difference is formed analytically (no cancellation near the pole)
            v = zeta / D.real - nstar
            f = (ph_star[:, None, None] / D.real) * _regular_line_sum(bm[:, None, None], v[None]) \
                - 1.0 / zeta[None]
            per += np.einsum("brq,kq->bkr", f, om)
        kk = k[:, None]
        e_s = np.exp(-1j * k * s)[:, None]
        own_full = harmonic_wake_integral(kk, X[None, :], 0.0)          # (nk, N)
        own_per = own_full - e_s * harmonic_wake_integral(kk, X[None, :] - s, 0.0)
        star_per = harmonic_wake_integral(kk, X[None, :] + s, 0.0) - e_s * own_full
        per += own_per[None] + ph_star[:, None, None] * star_per[None]
        theta = k[None, :] * s + sgn * bm[:, None]
        den = -np.expm1(-1j * theta)                  # 1 − e^{−jθ}
        bad = np.abs(den) < 1e-12
        if np.any(bad):
            ib, ik = np.argwhere(bad)[0]
            raise AeroError(f"tandem resonance: k·s/b {'+' if sgn > 0 else '-'} beta ≡ 0 (mod 2π) at "
                            f"beta = {float(bm[ib]):.6g}, k = {float(k[ik]):.6g} (gap_chord = {self.gap_chord:g}); the "
                            f"linear wake interaction of an infinite tandem row is singular there")
        J = per / den[:, :, None] - own_full[None]
        return (1j * k / (2 * np.pi))[None, :, None] * J

    def _filon_rules(self, k: NDArray[np.float64]) -> list:
        return [_legendre_filon(pa, pb, _N_FILON, k) for pa, pb in self._panels]

    # ------------------------------------------------------------------ influence operators
    def bound_influence(self, beta: ArrayLike) -> NDArray[np.complex128]:
        """B_rk(β): upwash at collocation point r from the clockwise unit vortex k and its images.

        ``B_rk = −(1/2π) Σ_n e^{jnβ} Re[1/(x_r − x_k − nD)]`` (closed form,
        :func:`cascade_row_sum`).  Shape (n_beta, N, N).
        """
        bm = reduce_beta(as_beta(beta))
        return -cascade_row_sum(bm[:, None, None], (self._dzeta + 0j)[None], self._D) / (2 * np.pi)

    def _prepare_k(self, k: NDArray[np.float64]):
        pos = k > 0
        if not np.any(pos):
            return pos, None, None
        kp = k[pos]
        own = -1j * kp[:, None] * self.own_wake_upwash(kp)
        return pos, own, self._filon_rules(kp)

    def _wake(self, bm, k, prep) -> NDArray[np.complex128]:
        pos, own, filon = prep
        u = np.zeros((bm.size, k.size, self.n_panels), dtype=complex)
        if own is not None:
            kp = k[pos]
            if self._tandem:
                casc = self._cascade_wake_tandem(bm, kp, filon)
            else:
                casc = self._cascade_wake_general(bm, kp, filon)
            u[:, pos] = own[None] + casc
        if not np.all(pos):
            # k = 0: only the κ = 0 Bloch mode (β = 0) survives: (1/2π)·½·(−2πi/D)
            u[np.ix_(bm == 0.0, ~pos)] = -0.5j / self._D
        return u

    # ------------------------------------------------------------------ the solution
    def k2l(self, beta: ArrayLike, k: ArrayLike) -> NDArray[np.complex128]:
        r"""Return Q = k²ℓ(β, k), shape ``(n_beta, n_k, 2, 3)``.

        Parameters
        ----------
        beta : array_like
            Interblade phase angles β, radians: blade i moves as q̄ e^{j(ωt + iβ)}
            and sees the gust with phase e^{jiβ}.
        k : array_like
            Reduced frequencies k = ωb/U ≥ 0.

        Returns
        -------
        ndarray of complex
            ``Q[ib, ik] = [[k²ℓ_hh, k²ℓ_hα, k²ℓ_hw], [k²ℓ_αh, k²ℓ_αα, k²ℓ_αw]]``,
            forces and incidence referred to the far-upstream stream U.

        Notes
        -----
        For each β the collocation system ``(B(β) + u(β,k) 1ᵀ) G = r(k)`` is
        solved by Sherman–Morrison, with one inverse of B(β) per β.  Here G are
        the clockwise vortex strengths and r the required induced upwash: −jk
        for h/b, −1 − jk(x − a) for α, −e^{−jkx} for w/U.  Lift and moment
        (nondimensional by ρU²b and ρU²b²) are::

            L = Σ G_k [1 + jk(1 − x_k)],
            M = −Σ G_k [(x_k − a) + jk((1 − a)² − (x_k − a)²)/2],

        and Q = (L, M)/π.
        """
        beta = as_beta(beta)
        k = as_k(k)
        bm_all = reduce_beta(beta)
        n = self.n_panels
        a = self.elastic_axis
        xc, xv = self._xc, self._xv
        jk = 1j * k
        rhs = np.empty((k.size, n, 3), dtype=complex)
        rhs[:, :, 0] = -jk[:, None]
        rhs[:, :, 1] = -1.0 - jk[:, None] * (xc[None, :] - a)
        gust = -np.exp(-1j * k[:, None] * xc[None, :])
        if self.gust_reference == "leading_edge":
            gust = gust * np.exp(-1j * k)[:, None]
        rhs[:, :, 2] = gust
        # force functionals p(k) = p0 + jk p1 (rows: lift, moment, circulation)
        p0 = np.stack([np.ones(n), -(xv - a), np.ones(n)])
        p1 = np.stack([1.0 - xv, -0.5 * ((1 - a) ** 2 - (xv - a) ** 2), np.zeros(n)])
        prep = self._prepare_k(k)
        out = np.empty((beta.size, k.size, 2, 3), dtype=complex)
        blk = max(1, int(_BLOCK_ELEMENTS // max(1, k.size * n * max(_N_FILON, 2 * getattr(self, "_n_modes", 1)))))
        for i0 in range(0, beta.size, blk):
            bm = bm_all[i0:i0 + blk]
            Binv = np.linalg.inv(self.bound_influence(bm))               # (nb, N, N)
            y0 = np.einsum("pi,bij->bpj", p0, Binv)                      # p0ᵀ B⁻¹, (nb, 3, N)
            y1 = np.einsum("pi,bij->bpj", p1, Binv)
            u = self._wake(bm, k, prep)                                  # (nb, nk, N)
            yr = np.einsum("bpj,kjc->bkpc", y0, rhs) + jk[None, :, None, None] * np.einsum("bpj,kjc->bkpc", y1, rhs)
            yu = np.einsum("bpj,bkj->bkp", y0, u) + jk[None, :, None] * np.einsum("bpj,bkj->bkp", y1, u)
            # Sherman-Morrison: pᵀG = pᵀB⁻¹r − (pᵀB⁻¹u)(1ᵀB⁻¹r)/(1 + 1ᵀB⁻¹u); row 2 is 1ᵀ
            den = 1.0 + yu[:, :, 2]
            pg = yr[:, :, :2, :] - yu[:, :, :2, None] * (yr[:, :, 2, :] / den[:, :, None])[:, :, None, :]
            out[i0:i0 + blk] = pg / np.pi
        if not np.all(np.isfinite(out)):
            raise AeroError("flat-plate cascade produced non-finite coefficients "
                            f"(gap_chord={self.gap_chord}, stagger_deg={self.stagger_deg})")
        return out

    def __repr__(self) -> str:
        return (f"FlatPlateCascade(gap_chord={self.gap_chord}, stagger_deg={self.stagger_deg}, "
                f"elastic_axis={self.elastic_axis}, gust_reference={self.gust_reference!r}, "
                f"n_panels={self.n_panels})")


def as_float(value, name: str) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise AeroError(f"{name} must be a real number, got {value!r}") from None


def check_axis_gust(elastic_axis, gust_reference: str) -> float:
    """The section parameters every operator takes: ``elastic_axis`` as a finite float and
    ``gust_reference`` one of GUST_REFERENCES (AeroError naming the value otherwise)."""
    a = as_float(elastic_axis, "elastic_axis")
    if not math.isfinite(a):
        raise AeroError(f"elastic_axis must be finite, got {elastic_axis!r}")
    if gust_reference not in GUST_REFERENCES:
        raise AeroError(f"gust_reference must be one of {GUST_REFERENCES}, got {gust_reference!r}")
    return a


def reduce_beta(beta: NDArray[np.float64]) -> NDArray[np.float64]:
    """β mod 2π in [0, 2π) (exactly 0 for multiples of 2π)."""
    bm = np.mod(beta, _TWO_PI)
    return np.where(bm >= _TWO_PI, 0.0, bm)
