r"""Linearised subsonic compressible flat-plate cascade (plunge, pitch, convected gust).

The compressible counterpart of :mod:`cascade_sim.aero.flatplate`: an infinite
linear cascade of flat plates at zero mean incidence in a uniform stream U at
Mach number 0 ≤ M < 1 along the chord, every blade oscillating with the
interblade phase β (or struck by a convected vortical gust whose phase
advances by β from blade to blade), in the linearised Euler equations
(acoustic waves plus convected vorticity), as in Smith (1972) and
Whitehead's LINSUB (1987).  Same conventions, geometry, gust and reference
velocity as the incompressible cascade (README "Conventions"); ``k2l``
returns ``Q = k²ℓ`` of shape ``(n_beta, n_k, 2, 3)``.

Assumptions: inviscid, isentropic, small perturbations of a uniform subsonic
stream; flat plates of zero thickness, camber and mean incidence; a vortex
wake convected along the chord line; the Kutta condition at every trailing
edge; an infinite cascade (no end walls, no radial variation: 2-D strip).

Formulation (lengths in semi-chords, ρ = U = 1)
-----------------------------------------------
Geometry as in flatplate.py: blade n's leading edge at ``n·(d, h)``,
``d = s sin ξ``, ``h = s cos ξ``.  The loading ``l(ξ)`` (lift per chord) of
blade 0 and its images ``l e^{jnβ}`` induce on blade 0 the upwash
``v(x) = ∫ K(x − ξ) l(ξ) dξ`` with ``K = K_Possio + K_img``
(:mod:`cascade_sim.aero.possio` for the isolated part).  In Fourier space
(``e^{jαx}``) the cascade kernel is::

    K̂(α) = (h γ²/(j(k+α))) Σ_m 1/P_m(α),   γ² = M²(k+α)² − α²,
    P_m(α) = |D'|²α² − 2(d t_m + kM²h²)α + t_m² − k²M²h²,  t_m = β + 2πm,

``|D'|² = B²h² + d²``.  The zeros of P_m are the acoustic modes of order m
(axial wavenumbers α_m±); they are cut on (real) when
``t₋ < t_m < t₊``, ``t± = kMs (M sin ξ ± √(1 − M² cos² ξ))/B²``, and a mode
exactly at ``t_m = t±`` is an acoustic resonance.  The pole α = −k is the
convected vortex wake.  By residues, with ``F = (t − αd)²/(h(k+α)P_m'(α))``,
``K(x) = Σ_m F⁺ e^{jα⁺x}`` for x > 0 (the causal, downstream roots: complex
with Im α > 0, or real with ``(α+k)/P' < 0``, i.e. outgoing under
``ω → ω − jε``), ``−Σ_m F⁻ e^{jα⁻x}`` for x < 0, plus the wake term
``(k/2) sinh(kh)/(cos(β+kd) − cosh(kh)) e^{−jkx}`` for x > 0.

Poisson summation over m turns the isolated airfoil into the integral over
the continuous Bloch wavenumber t of the same mode function, so the
interference kernel ::

    K_img(x) = Σ_m f(t_m; x) − (1/2π) ∫ f(t; x) dt  + (image wakes),

is smooth on the blade (the neighbours are at least Bh away in the complex
x plane).  Sum and integral are taken explicitly over a window of t around
the cut-on band (the integral is independent of β: once per k, with
square-root end-point substitutions at t±), and their difference beyond it
by the Euler–Maclaurin formula with Bernoulli polynomials of the sampling
offset (end-point derivatives from a Cauchy circle); the plain truncated sum
of ~10³ modes is kept as a check (``_image_kernel_direct``).  K_img is
evaluated at Chebyshev points on [−2, 2] and interpolated.  The isolated part is Possio's kernel in closed form
(Hankel functions) with its Cauchy and logarithmic singularities treated
exactly (possio.py).  Collocation: Gauss–Jacobi loading points and
collocation points (as flatplate.py), spectral convergence.

Limits
------
* M = 0 is delegated to :class:`~cascade_sim.aero.flatplate.FlatPlateCascade`
  (exactly the incompressible operator); M → 0 tends to it continuously.
* k = 0 returns the limit k → 0⁺ (:meth:`SubsonicCascade.quasi_steady`): for
  β ≠ 0 the steady cascade, exactly the Prandtl–Glauert transformed
  incompressible cascade (chord c/B, blade offset (d/B, h), forces /B); for
  β = 0 that times the closed-form effect of the plane acoustic waves on the
  inflow (an actuator-disc balance; none at ξ = 0).  As for the incompressible
  cascade the double limit (k, β) → (0, 0) is not uniform.
* s/c → ∞ tends to Possio, but slowly: the neighbours' acoustic fields
  decay like (distance)^{−1/2} in 2-D, so the cascade effect is O((c/s)^{1/2})
  when modes are cut on.
* Acoustic resonance (a mode at cut-off): the kernel is singular there.
  :meth:`SubsonicCascade.resonance_proximity` gives the distance
  ``ρ = √|(t₊−t_m)(t_m−t₋)| / ((t₊−t₋)/2)`` (0 at resonance, 1 at the centre of
  the cut-on band); ``k2l`` warns (:class:`AcousticResonanceWarning`) when
  ρ < ``resonance_tol`` and raises :class:`~cascade_sim.errors.AeroError`
  within 1e-9 of it.  :func:`resonance_k` gives the resonant k in closed form.
* |ξ| ≤ 85° (tandem rows are not handled in compressible flow).

References
----------
Smith, S.N. (1972) *Discrete frequency sound generation in axial flow
turbomachines*, ARC R&M 3709.  Whitehead, D.S. (1987) *Classical
two-dimensional methods*, AGARD-AG-298 Vol. 1, Ch. 3 (LINSUB).  Possio (1938).
Kaji & Okazaki (1970) J. Sound Vib. 11 (cut-off condition).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import AeroError
from .flatplate import FlatPlateCascade, reduce_beta
from .possio import (DEFAULT_N_POINTS, PossioAero, check_kernel_size, check_mach, default_n_points, gauss_jacobi_points,
                     log_product_weights, possio_kernel, solve_loading)
from .source import AeroSource, as_beta, as_k

__all__ = ["SubsonicCascade", "AcousticResonanceWarning", "resonance_k", "cut_on_band",
           "MAX_STAGGER_DEG", "default_n_points"]

_TWO_PI = 2.0 * math.pi
#: the largest |stagger| accepted for M > 0, degrees
MAX_STAGGER_DEG = 85.0
_DECAY = 40.0        # modes are summed/integrated until e^{−_DECAY} at the smallest |x|
_RES_EXACT = 1e-9    # resonance proximity below which k2l refuses
_GL = 12             # Gauss–Legendre nodes per t panel
_EM_CELLS = 8        # the explicit mode window extends 8 periods beyond the cut-on band and 0
_EM_TERMS = 12       # Euler–Maclaurin terms of the tails
_EM_RADIUS = 1.5     # radius of the Cauchy circle for the end-point derivatives


def _bernoulli_matrix(nmax: int) -> NDArray[np.float64]:
    """C with B_j(θ) = Σ_i C[j−1, i] θ^i, j = 1..nmax (B_1(θ) = θ − ½)."""
    from scipy.special import bernoulli, comb

    bn = bernoulli(nmax)
    C = np.zeros((nmax, nmax + 1))
    for j in range(1, nmax + 1):
        for i in range(j + 1):
            C[j - 1, j - i] = comb(j, i) * bn[i]
    return C


_BERN = _bernoulli_matrix(_EM_TERMS)


class AcousticResonanceWarning(UserWarning):
    """Coefficients computed close to an acoustic resonance (a mode at cut-off)."""


def cut_on_band(k: ArrayLike, mach: float, gap_chord: float, stagger_deg: float):
    r"""Cut-on band ``(t₋, t₊)`` of the Bloch wavenumber t = β + 2πm (radians).

    ``t± = kMs(M sin ξ ± √(1 − M² cos² ξ))/B²``, s = 2·gap_chord in semi-chords:
    mode m propagates (is cut on) iff ``t₋ < β + 2πm < t₊``.
    """
    k = np.asarray(k, dtype=float)
    M = float(mach)
    B2 = 1.0 - M * M
    s = 2.0 * float(gap_chord)
    xi = math.radians(float(stagger_deg))
    root = math.sqrt(1.0 - M * M * math.cos(xi) ** 2)
    f = k * M * s / B2
    return f * (M * math.sin(xi) - root), f * (M * math.sin(xi) + root)


def resonance_k(beta: float, mach: float, gap_chord: float, stagger_deg: float,
                k_max: float) -> NDArray[np.float64]:
    r"""Reduced frequencies 0 < k ≤ k_max of the acoustic resonances at interblade phase β.

    Mode m is at cut-off when ``β + 2πm = t±(k)``; t± is linear in k, so
    ``k = (β + 2πm)/(t±(1))`` (closed form, sorted).
    """
    lo, hi = cut_on_band(1.0, mach, gap_chord, stagger_deg)
    out = []
    if float(mach) == 0.0:
        return np.array([])
    for slope in (float(lo), float(hi)):
        tmax = abs(slope) * k_max
        m = np.arange(-int(tmax / _TWO_PI) - 2, int(tmax / _TWO_PI) + 3)
        tm = float(beta) + _TWO_PI * m
        kk = tm / slope
        out.extend(kk[(kk > 0) & (kk <= k_max)].tolist())
    return np.array(sorted(out))


class SubsonicCascade(AeroSource):
    r"""Compressible flat-plate cascade, k²ℓ(β, k), 0 ≤ M < 1 (see the module docstring).

    Parameters
    ----------
    gap_chord : float
        s/c > 0.
    stagger_deg : float
        ξ in degrees, |ξ| ≤ 85 for M > 0 (any |ξ| ≤ 90 at M = 0).
    mach : float
        0 ≤ M < 1; M = 0 is exactly :class:`FlatPlateCascade`.
    elastic_axis : float
        a, semi-chords aft of mid-chord.
    gust_reference : {"midchord", "leading_edge"}
    n_points : int, optional
        Minimum loading points per blade (default 24; raised with k M/B², see
        :func:`default_n_points`).
    resonance_tol : float
        Proximity ρ below which ``k2l`` warns of an acoustic resonance.

    Examples
    --------
    >>> cs = SubsonicCascade(1.0, 0.0, mach=0.5)
    >>> round(float(np.pi * cs.k2l([0.0], [0.0])[0, 0, 0, 1].real), 4)  # PG-Weinig
    2.1148
    """

    phase_independent = False
    #: a complex-pole fit refines this operator's grid at its acoustic resonances
    #: (``branch_points``) with points graded towards each, as the supersonic cascade's
    #: (:func:`cascade_sim.fitrefine.refinement_offsets`): on the uniform grid (every 0.05)
    #: compressor24_m07's fit met tol at its points and missed it between them by up to 17 % /
    #: 22 % (motion / gust), every miss within one spacing of a resonance of its wave
    grid_refinement = "geometric"

    def __init__(self, gap_chord: float, stagger_deg: float, mach: float, elastic_axis: float = 0.0,
                 gust_reference: str = "midchord", n_points: int | None = None,
                 resonance_tol: float = 0.02) -> None:
        self.mach = check_mach(mach)
        # the incompressible cascade validates the geometry, axis and gust reference and serves M = 0 and (mapped) k = 0
        self._inc = FlatPlateCascade(gap_chord, stagger_deg, elastic_axis=elastic_axis,
                                     gust_reference=gust_reference)
        self.gap_chord = self._inc.gap_chord
        self.stagger_deg = self._inc.stagger_deg
        self.elastic_axis = self._inc.elastic_axis
        self.gust_reference = gust_reference
        self.resonance_tol = float(resonance_tol)
        n = DEFAULT_N_POINTS if n_points is None else n_points
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 4:
            raise AeroError(f"n_points must be an integer >= 4, got {n_points!r}")
        self.n_points = int(n)
        if self.mach == 0.0:
            return
        if abs(self.stagger_deg) > MAX_STAGGER_DEG:
            raise AeroError(f"stagger_deg = {stagger_deg!r}: the compressible cascade needs "
                            f"|stagger| <= {MAX_STAGGER_DEG:g} deg (mach = {self.mach:g})")
        M = self.mach
        self._B = math.sqrt(1.0 - M * M)
        xi = math.radians(self.stagger_deg)
        self._s = 2.0 * self.gap_chord
        self._d, self._h = self._s * math.sin(xi), self._s * math.cos(xi)
        self._D2 = self._B ** 2 * self._h ** 2 + self._d ** 2
        # Prandtl–Glauert image of the cascade for k = 0: chord c/B, offset (d/B, h)
        dp = self._d / self._B
        sp = math.hypot(dp, self._h)
        self._pg = FlatPlateCascade(sp * self._B / 2.0, math.degrees(math.atan2(dp, self._h)),
                                    elastic_axis=self.elastic_axis, gust_reference=gust_reference)
        # Chebyshev grid for K_img on [−2, 2]: size from the nearest image singularity
        z = complex(abs(self._d), self._B * self._h) / 2.0
        rho = max(abs(z + np.sqrt(z * z - 1)), abs(z - np.sqrt(z * z - 1)))
        nx = int(math.ceil(36.0 / math.log(rho))) if rho > 1 else 400
        nx = min(400, max(32, nx + nx % 2))
        self._nx = nx
        self._xg = 2.0 * np.cos((np.arange(nx) + 0.5) * np.pi / nx)
        self._cache: dict[int, tuple] = {}

    # ------------------------------------------------------------------ acoustic modes
    def _roots(self, t: NDArray, k: float):
        """Causal roots of P(α; t): (α⁺, F⁺) downstream (x > 0) and (α⁻, F⁻) upstream."""
        d, h, D2, M, B = self._d, self._h, self._D2, self.mach, self._B
        c1 = d * t + k * M * M * h * h
        disc = h * h * (-(B * t) ** 2 + 2 * d * k * M * M * t + (k * M * self._s) ** 2)
        sq = np.sqrt(disc + 0j)
        ap = (c1 + sq) / D2
        am = (c1 - sq) / D2
        plus_up = (disc < 0) | (ap.real + k < 0)
        au = np.where(plus_up, ap, am)
        al = np.where(plus_up, am, ap)
        pu = np.where(plus_up, 2 * sq, -2 * sq)
        fu = (t - au * d) ** 2 / (h * (k + au) * pu)
        fl = (t - al * d) ** 2 / (h * (k + al) * (-pu))
        return au, fu, al, fl

    def _mode_field(self, t: NDArray, k: float, x: NDArray) -> NDArray[np.complex128]:
        """f(t; x), shape (n_t, n_x): Σ of the causal mode on the side of x."""
        au, fu, al, fl = self._roots(t, k)
        pos = x > 0
        out = np.empty((t.size, x.size), dtype=complex)
        out[:, pos] = fu[:, None] * np.exp(1j * np.outer(au, x[pos]))
        out[:, ~pos] = -fl[:, None] * np.exp(1j * np.outer(al, x[~pos]))
        return out

    def _t_max(self) -> float:
        xmin = float(np.abs(self._xg).min())
        return _DECAY * self._D2 / (self._B * self._h * xmin)

    def _t_rule(self, k: float, lo: float | None = None, hi: float | None = None):
        """Nodes and weights of ∫_{−T}^{T} dt for the mode function f(t; x).

        Panels of width ≤ ½|D'| (f oscillates like e^{jαx}, |dα/dt| ≈ 1/|D'|),
        graded geometrically toward the cut-on boundaries t± (with the
        substitution t = t± ± u², f ∝ |t − t±|^{−1/2} there) and toward
        t = −kd, where the wake factor 1/(k + α) has its poles at distance kh
        from the real axis; beyond ``|t±| + 60`` geometric (log-uniform) panels.
        """
        tl, tu = (float(v) for v in cut_on_band(k, self.mach, self.gap_chord, self.stagger_deg))
        tails = lo is None
        T = self._t_max()
        half = 0.5 * (tu - tl)
        width = min(4.0, 1.5 * math.sqrt(self._D2))
        t_lin = max(abs(tl), abs(tu)) + 60.0
        if tails:
            lo, hi = -t_lin, t_lin
        pts = [np.arange(lo, hi + width, width), np.array([lo, hi])]
        for c, size in ((tl, half), (tu, half), (-k * self._d, k * self._h)):
            g = size * 2.0 ** np.arange(-1, 60)
            g = g[g < 4 * width]
            pts += [c - g, c + g]
        pts.append(np.array([tl, tu]))
        e = np.unique(np.clip(np.concatenate(pts), lo, hi))
        # no breakpoint just next to a square-root point (a plain panel would then hold the
        # singularity at its end): keep t± themselves, drop others closer than ¼ of the band
        gap = 0.25 * half
        near = ((np.abs(e - tl) < gap) | (np.abs(e - tu) < gap)) & (e != tl) & (e != tu)
        e = e[~near | (e == lo) | (e == hi)]
        e = e[np.concatenate([[True], np.diff(e) > 1e-12 * max(1.0, hi - lo)])]
        g, gw = np.polynomial.legendre.leggauss(_GL)
        a, b = e[:-1], e[1:]
        ln = b - a
        u = 0.5 * (g + 1.0)                                          # on [0, 1]
        # plain Gauss-Legendre, or t = a + ℓu² (singular at a), or t = b − ℓu² (singular at b)
        sing_a = np.isin(a, [tl, tu])
        sing_b = np.isin(b, [tl, tu]) & ~sing_a
        nodes = a[:, None] + ln[:, None] * u[None, :]
        weights = 0.5 * ln[:, None] * gw[None, :]
        nodes[sing_a] = a[sing_a, None] + ln[sing_a, None] * u[None, :] ** 2
        weights[sing_a] = ln[sing_a, None] * gw[None, :] * u[None, :]
        nodes[sing_b] = b[sing_b, None] - ln[sing_b, None] * u[None, :] ** 2
        weights[sing_b] = ln[sing_b, None] * gw[None, :] * u[None, :]
        nodes, weights = [nodes.ravel()], [weights.ravel()]
        if tails and T > t_lin:                 # geometric tails: t = ±t_lin e^v
            V = math.log(T / t_lin)
            n = max(1, int(math.ceil(V / 0.1)))
            ev = np.linspace(0.0, V, n + 1)
            v = (0.5 * (ev[1:] - ev[:-1])[:, None] * g + 0.5 * (ev[1:] + ev[:-1])[:, None]).ravel()
            ww = (0.5 * (ev[1:] - ev[:-1])[:, None] * gw).ravel() * t_lin * np.exp(v)
            tt = t_lin * np.exp(v)
            nodes += [tt, -tt]
            weights += [ww, ww]
        return np.concatenate(nodes), np.concatenate(weights)

    def isolated_mode_integral(self, k: float, x: ArrayLike) -> NDArray[np.complex128]:
        r"""``(1/2π)∫ f(t; x) dt``: Possio's kernel without its wake term, from the mode function.

        An independent representation of the isolated kernel (Poisson's n = 0
        term): equal to ``K_Possio(x) + (k/2) e^{−jkx} H(x)``.
        """
        x = np.atleast_1d(np.asarray(x, dtype=float))
        t, w = self._t_rule(float(k))
        out = np.zeros(x.size, dtype=complex)
        for i0 in range(0, t.size, 512):
            sl = slice(i0, i0 + 512)
            out += w[sl] @ self._mode_field(t[sl], float(k), x)
        return out / _TWO_PI

    def _wake_images(self, bm: NDArray, k: float) -> NDArray[np.complex128]:
        """The image wakes' residue term at the grid, (n_b, n_x) (jumps at x = 0 like the mode sum)."""
        h, d, x = self._h, self._d, self._xg
        # sinh(kh)/(cos(β + kd) − cosh(kh)) with E = e^{−kh}: (1 − E²)/(−(1 − E)² − 4E sin²((β+kd)/2)),
        # free of cancellation at small k and of overflow at large kh
        E = math.exp(-k * h)
        ratio = -math.expm1(-2 * k * h) / (-math.expm1(-k * h) ** 2 - 4 * E * np.sin(0.5 * (bm + k * d)) ** 2)
        wake = 0.5 * k * (ratio + 1.0)
        return wake[:, None] * np.where(x > 0, np.exp(-1j * k * x), 0.0)[None, :]

    def _image_kernel_direct(self, bm: NDArray, k: float) -> NDArray[np.complex128]:
        """K_img at the grid by the plain truncated sum and integral (slow reference), (n_b, n_x)."""
        x = self._xg
        T = self._t_max()
        iso = self.isolated_mode_integral(k, x)
        out = np.empty((bm.size, x.size), dtype=complex)
        for ib, b in enumerate(bm):
            m = np.arange(-int((T + b) / _TWO_PI), int((T - b) / _TWO_PI) + 1)
            out[ib] = self._mode_field(b + _TWO_PI * m, k, x).sum(axis=0) - iso
        return out + self._wake_images(bm, k)

    def _tail_field(self, t: NDArray, k: float, x: NDArray) -> NDArray[np.complex128]:
        """f(t; x) for complex t far outside the cut-on band (analytic branch), (n_t, n_x)."""
        d, h, D2, M, B = self._d, self._h, self._D2, self.mach, self._B
        c1 = d * t + k * M * M * h * h
        disc = h * h * (-(B * t) ** 2 + 2 * d * k * M * M * t + (k * M * self._s) ** 2)
        sq = 1j * np.sqrt(-disc)                   # Im α⁺ > 0, analytic near the real tails
        au, al = (c1 + sq) / D2, (c1 - sq) / D2
        fu = (t - au * d) ** 2 / (h * (k + au) * 2 * sq)
        fl = (t - al * d) ** 2 / (h * (k + al) * (-2 * sq))
        pos = x > 0
        out = np.empty((t.size, x.size), dtype=complex)
        out[:, pos] = fu[:, None] * np.exp(1j * np.outer(au, x[pos]))
        out[:, ~pos] = -fl[:, None] * np.exp(1j * np.outer(al, x[~pos]))
        return out

    def _prepare_k(self, k: float):
        """β-independent pieces at one k: the window [T₋, T₊], its integral and the end derivatives."""
        tl, tu = (float(v) for v in cut_on_band(k, self.mach, self.gap_chord, self.stagger_deg))
        # beyond the window either f varies slowly over a period (|x| |dα/dt| ≤ ½, Euler–Maclaurin
        # converges) or it has decayed to e^{−32} (Im α ≈ Bh|t|/|D'|², |dα/dt| ≈ 1/|D'|)
        W = max(_TWO_PI * _EM_CELLS, 64.0 * math.sqrt(self._D2) / (self._B * self._h))
        lo, hi = min(tl, 0.0) - W, max(tu, 0.0) + W
        t, w = self._t_rule(k, lo, hi)
        x = self._xg
        integral = np.zeros(x.size, dtype=complex)
        for i0 in range(0, t.size, 512):
            sl = slice(i0, i0 + 512)
            integral += w[sl] @ self._mode_field(t[sl], k, x)
        # Taylor coefficients at T± from a circle of radius r (Cauchy), derivatives j!·a_j
        nj = _EM_TERMS
        th = _TWO_PI * np.arange(2 * nj + 8) / (2 * nj + 8)
        r = _EM_RADIUS
        z = r * np.exp(1j * th)
        derivs = []
        for T0 in (lo, hi):
            vals = self._tail_field(T0 + z, k, x)                          # (n_c, n_x)
            a = np.fft.fft(vals, axis=0)[:nj] / th.size                   # a_j r^j
            fact = np.array([math.factorial(j) for j in range(nj)]) / r ** np.arange(nj)
            derivs.append(a * fact[:, None])
        return lo, hi, integral / _TWO_PI, derivs

    def _image_kernel(self, bm: NDArray, k: float, prep) -> NDArray[np.complex128]:
        r"""K_img at the Chebyshev grid, (n_b, n_x): window sum − window integral + Euler–Maclaurin tails.

        Beyond the window the sum over t_m = β + 2πm minus (1/2π)∫ f dt is,
        with the first sample ``T + θ·2π`` (Bernoulli polynomials B_j)::

            Σ_{i≥0} f(T + (i+θ)H) − (1/H)∫_T^∞ f = −Σ_{j≥1} H^{j−1} B_j(θ)/j! · f^{(j−1)}(T),

        H = 2π, and the mirror image at T₋; exact for f = e^{λt}, and the
        series converges quickly because f varies slowly (for small |x|) or
        is negligible (for larger |x|) at |T| ≈ |t±| + 16π.
        """
        lo, hi, integral, (d_lo, d_hi) = prep
        x = self._xg
        H = _TWO_PI
        nj = _EM_TERMS
        jj = np.arange(1, nj + 1)
        hj = H ** (jj - 1) / np.array([math.factorial(j) for j in jj])
        m0 = np.ceil((lo - bm) / H).astype(int)
        m1 = np.ceil((hi - bm) / H).astype(int)               # samples in [lo, hi)
        span = int((m1 - m0).max())
        idx = m0[:, None] + np.arange(span)[None, :]
        valid = idx < m1[:, None]
        tm = bm[:, None] + H * idx
        f = self._mode_field(tm.ravel(), k, x).reshape(bm.size, span, x.size)
        ssum = np.einsum("bm,bmx->bx", valid.astype(float), f)
        th_hi = (bm + H * m1 - hi) / H                         # first sample ≥ hi
        th_lo = (lo - (bm + H * (m0 - 1))) / H                 # first sample < lo, mirrored
        powers = np.arange(nj + 1)
        b_hi = (th_hi[:, None] ** powers) @ _BERN.T            # (n_b, nj): B_j(θ)
        b_lo = (th_lo[:, None] ** powers) @ _BERN.T
        c_hi = -hj[None, :] * b_hi
        c_lo = -hj[None, :] * b_lo * ((-1.0) ** (jj - 1))[None, :]
        out = ssum - integral[None, :] + c_hi @ d_hi + c_lo @ d_lo
        return out + self._wake_images(bm, k)

    # ------------------------------------------------------------------ resonance
    def resonance_proximity(self, beta: ArrayLike, k: ArrayLike) -> NDArray[np.float64]:
        r"""min over modes of ``ρ = √|(t₊−t_m)(t_m−t₋)| / ((t₊−t₋)/2)``, shape (n_beta, n_k).

        0 at an acoustic resonance; ∞ for M = 0 or k = 0 (no acoustic modes).
        """
        beta = as_beta(beta)
        k = as_k(k)
        out = np.full((beta.size, k.size), np.inf)
        if self.mach == 0.0:
            return out
        live = k != 0
        tl, tu = cut_on_band(k[live], self.mach, self.gap_chord, self.stagger_deg)
        half = 0.5 * (tu - tl)
        for edge in (tl, tu):       # the mode nearest each edge of the cut-on band, all (β, k) at once
            tm = beta[:, None] + _TWO_PI * np.round((edge[None, :] - beta[:, None]) / _TWO_PI)
            rho = np.sqrt(np.abs((tu - tm) * (tm - tl))) / half
            out[:, live] = np.minimum(out[:, live], rho)
        return out

    def branch_points(self, beta: ArrayLike, k_max: float) -> list[NDArray[np.float64]]:
        """The acoustic resonances 0 < k ≤ k_max of every β (:func:`resonance_k`): the
        square-root branch points of the coefficients, where a rational fit's grid needs
        points (:func:`cascade_sim.fitdata.fit_grid`).

        Parameters
        ----------
        beta : array_like
            Interblade phases (radians).
        k_max : float

        Returns
        -------
        list of ndarray
            Per β, the sorted k (empty at M = 0).
        """
        return [resonance_k(float(b), self.mach, self.gap_chord, self.stagger_deg, float(k_max))
                for b in as_beta(beta)]

    def resonance_beta(self, k: float) -> NDArray[np.float64]:
        """Interblade phases in [0, 2π) at which a mode is exactly at cut-off at this k (t± mod 2π)."""
        if self.mach == 0.0 or k <= 0:
            return np.array([])
        tl, tu = cut_on_band(float(k), self.mach, self.gap_chord, self.stagger_deg)
        return np.mod(np.array([float(tl), float(tu)]), _TWO_PI)

    def near_resonance(self, beta: ArrayLike, k: ArrayLike) -> NDArray[np.bool_]:
        """Mask (n_beta, n_k) of points closer than ``resonance_tol`` to an acoustic resonance."""
        return self.resonance_proximity(beta, k) < self.resonance_tol

    def acoustic_modes(self, beta: float, k: float) -> list[dict]:
        """The cut-on acoustic modes at (β, k): order m, t_m and the axial wavenumbers α⁻ (upstream), α⁺."""
        if self.mach == 0.0 or k <= 0:
            return []
        tl, tu = (float(v) for v in cut_on_band(k, self.mach, self.gap_chord, self.stagger_deg))
        m = np.arange(int(math.ceil((tl - beta) / _TWO_PI)), int(math.floor((tu - beta) / _TWO_PI)) + 1)
        tm = beta + _TWO_PI * m
        au, _, al, _ = self._roots(tm, k)
        return [{"m": int(mi), "t": float(ti), "alpha_downstream": float(a1.real),
                 "alpha_upstream": float(a2.real)} for mi, ti, a1, a2 in zip(m, tm, au, al)]

    # ------------------------------------------------------------------ the solution
    def _static(self, n: int):
        if n not in self._cache:
            xv, xc, _ = gauss_jacobi_points(n)
            dx = (xc[:, None] - xv[None, :]).ravel()
            # barycentric interpolation from the Chebyshev grid to the pair differences
            xg = self._xg
            j = np.arange(xg.size)
            wb = (-1.0) ** j * np.sin((j + 0.5) * np.pi / xg.size)
            diff = dx[:, None] - xg[None, :]
            E = wb[None, :] / diff
            E /= E.sum(axis=1, keepdims=True)
            self._cache[n] = (xv, xc, log_product_weights(n), dx.reshape(n, n), E)
        return self._cache[n]

    def k2l(self, beta: ArrayLike, k: ArrayLike) -> NDArray[np.complex128]:
        r"""Return Q = k²ℓ(β, k), shape ``(n_beta, n_k, 2, 3)``.

        Parameters
        ----------
        beta : array_like
            Interblade phase angles, radians (blade i moves as q̄ e^{j(ωt + iβ)}).
        k : array_like
            Reduced frequencies k = ωb/U ≥ 0 (U the relative stream velocity).

        Raises
        ------
        AeroError
            Within 1e-9 (proximity ρ) of an acoustic resonance.

        Warns
        -----
        AcousticResonanceWarning
            For points with ρ < ``resonance_tol`` (see :meth:`near_resonance`).
        """
        beta = as_beta(beta)
        k = as_k(k)
        if self.mach == 0.0:
            return self._inc.k2l(beta, k)
        prox = self.resonance_proximity(beta, k)
        if np.any(prox < _RES_EXACT):
            ib, ik = np.argwhere(prox < _RES_EXACT)[0]
            raise AeroError(f"acoustic resonance at beta = {float(beta[ib]):.6g} rad, k = {float(k[ik]):.6g} (mach = "
                            f"{self.mach:g}, gap_chord = {self.gap_chord:g}, stagger = {self.stagger_deg:g} "
                            f"deg): a mode is exactly at cut-off and the linear theory is singular")
        near = prox < self.resonance_tol
        if np.any(near):
            warnings.warn(f"{int(near.sum())} of {near.size} (beta, k) points are within "
                          f"proximity {self.resonance_tol:g} of an acoustic resonance (mach = {self.mach:g}); "
                          f"coefficients there vary like the square root of the distance",
                          AcousticResonanceWarning, stacklevel=2)
        bm = reduce_beta(beta)
        out = np.empty((beta.size, k.size, 2, 3), dtype=complex)
        M = self.mach
        for ik, kk in enumerate(k):
            if kk == 0.0:
                out[:, ik] = self.quasi_steady(beta)
                continue
            out[:, ik] = self._solve(bm, kk)[0]
        if not np.all(np.isfinite(out)):
            raise AeroError(f"compressible cascade produced non-finite coefficients (mach={M:g}, "
                            f"gap_chord={self.gap_chord:g}, stagger_deg={self.stagger_deg:g})")
        return out

    def _solve(self, bm: NDArray, kk: float):
        """Q (n_b, 2, 3), loading elements L (n_b, N, 3) and their points ξ at one k > 0."""
        n = default_n_points(kk, self.mach, self.n_points)
        check_kernel_size(kk, self.mach, self.n_points, self._nx)
        xv, xc, logw, dx, E = self._static(n)
        R, Lam = possio_kernel(dx, kk, self.mach)
        A_iso = R + Lam * logw
        kimg = self._image_kernel(bm, kk, self._prepare_k(kk))          # (nb, nx)
        A = A_iso[None] + (kimg @ E.T).reshape(bm.size, n, n)
        q, L = solve_loading(A[:, None], np.array([kk]), xv, xc, self.elastic_axis,
                             self.gust_reference, return_loading=True)
        return q[:, 0], L[:, 0], xv

    def acoustic_field(self, beta: float, k: float) -> list[dict]:
        r"""The cut-on acoustic modes radiated up- and downstream at (β, k), with their power.

        For each mode m and side: the axial and normal wavenumbers (α, κ) of
        ``p = P e^{j(ωt + αx + κy)}`` (chord axes, semi-chords), the complex
        amplitude P per unit motion (columns h/b, α, w/U; units ρU²) and the
        mean acoustic power per blade passage and unit span (units ρU³b per
        unit |amplitude|²), positive downstream::

            P⁺ = −κ h l̂(α)/P'(α) (x → +∞),   P⁻ = +κ h l̂(α)/P'(α) (x → −∞),
            W = ½|P|² k (h(M²(k+α) − α) + dκ)/(k+α)²,

        l̂(α) = Σ L_k e^{−jαξ_k} the blade loading's Fourier transform and W
        the Blokhintsev–Cantrell–Hart energy flux of a plane wave in uniform
        flow, ``I = (p + u_x)(u + M²p e_x)``, through a line parallel to the
        row over one pitch (``s·I·n``, n = (cos ξ, −sin ξ) the axial
        direction).  Radiation is outgoing: W⁺ > 0, W⁻ < 0.
        """
        if self.mach == 0.0 or k <= 0:
            return []
        b = float(reduce_beta(np.array([float(beta)]))[0])
        prox = self.resonance_proximity([b], [k])
        if prox[0, 0] < _RES_EXACT:
            raise AeroError(f"acoustic resonance at beta = {beta!r}, k = {k!r}: mode power is singular")
        _, L, xv = self._solve(np.array([b]), float(k))
        L = L[0]                                                         # (N, 3)
        tl, tu = (float(v) for v in cut_on_band(k, self.mach, self.gap_chord, self.stagger_deg))
        m = np.arange(int(math.ceil((tl - b) / _TWO_PI)), int(math.floor((tu - b) / _TWO_PI)) + 1)
        out = []
        d, h, M = self._d, self._h, self.mach
        for mi in m:
            t = b + _TWO_PI * mi
            c1 = d * t + k * M * M * h * h
            sq = math.sqrt(h * h * (-(self._B * t) ** 2 + 2 * d * k * M * M * t + (k * M * self._s) ** 2))
            for alpha, dP in (((c1 + sq) / self._D2, 2 * sq), ((c1 - sq) / self._D2, -2 * sq)):
                down = (alpha + k) / dP < 0                # causal: Im α > 0 under ω → ω − jε
                kappa = (t - alpha * d) / h
                lhat = np.exp(-1j * alpha * xv) @ L                          # (3,)
                P = (-1.0 if down else 1.0) * kappa * h * lhat / dP
                om = k + alpha
                W = 0.5 * np.abs(P) ** 2 * k * (h * (M * M * om - alpha) + d * kappa) / om ** 2
                out.append({"m": int(mi), "side": "downstream" if down else "upstream",
                            "alpha": float(alpha), "kappa": float(kappa),
                            "pressure": P, "power": W})
        return out

    def quasi_steady(self, beta: ArrayLike) -> NDArray[np.complex128]:
        r"""Q at k = 0 (the limit k → 0⁺), shape (n_beta, 2, 3).

        β ≠ 0: the steady Prandtl–Glauert cascade, ``Q = Q_inc(PG geometry)/B``.
        β = 0: the plane acoustic waves (mode 0, cut on for every k > 0) stay in
        the limit.  The upstream one, of wavelength → ∞, changes the inflow the
        row sees: an actuator-disc balance of mass and normal momentum across
        the row (force L/s per unit row length, waves ``p = ∓ρc u_n``) gives an
        inflow upwash ``−M L sin²ξ / (2s(1 − M cos ξ))``, so every coefficient is
        the steady PG one times ``1/(1 + C_L M sin²ξ/(2s(1 − M cos ξ)))``,
        ``C_L = π Q_hα(PG)``, s in semi-chords.  ξ = 0: exactly the PG cascade.
        """
        beta = as_beta(beta)
        q = self._pg.k2l(beta, [0.0])[:, 0] / self._B
        zero = reduce_beta(beta) == 0.0
        if np.any(zero) and self.mach > 0:
            M, xi = self.mach, math.radians(self.stagger_deg)
            cl = math.pi * q[zero][0, 0, 1].real
            q[zero] /= 1.0 + cl * M * math.sin(xi) ** 2 / (2.0 * self._s * (1.0 - M * math.cos(xi)))
        return q

    def isolated(self) -> PossioAero:
        """Possio's airfoil with this cascade's Mach number, axis and gust reference."""
        return PossioAero(self.mach, self.elastic_axis, self.gust_reference)

    def __repr__(self) -> str:
        return (f"SubsonicCascade(gap_chord={self.gap_chord}, stagger_deg={self.stagger_deg}, "
                f"mach={self.mach}, elastic_axis={self.elastic_axis}, "
                f"gust_reference={self.gust_reference!r}, n_points={self.n_points})")
