"""A fit-free time-domain reference for a tuned rotor's travelling waves (issue 22, deliverable 5).

For a tuned rotor each travelling wave n is an independent d-DOF system.  In p-k's
nondimensional form (time τ = ω_R t, s = d/dτ, p = s/V, V = U/(bω_R), c = V²/μ) its
transfer function from a generalised force to the coordinates is

    H_n(s) = [M̂_n s² + K̂_n − c·Q_n(s/V)]⁻¹,        Q_n(jk) = k²A(β_n, k)   (the table),

and its impulse response h_n(τ) is the inverse Laplace transform along any line Re s = σ
to the right of every root (Bromwich):

    h_n(τ) = e^{στ}/(2π) ∫ H_n(σ + jΩ) e^{jΩτ} dΩ.                                   (B)

Nothing is fitted.  Q_n off the axis, at p = x + jk with x = σ/V > 0, follows from its
values on the axis by the Poisson integral of the right half plane, where Q_n is analytic
(causality) and, divided by (p + a)², bounded (Q = O(p²), the added mass):

    F(x + jy) = (1/π) ∫ x/(x² + (y − t)²) F(jt) dt,     F = Q/(p + a)².                 (P)

The axis data on the negative side are the partner wave's, Q_n(−jk) = conj Q_{N−n}(jk).

Discretisation (:func:`poisson_rhp`, :func:`bromwich_impulse`): F(jt) is sampled on a uniform
grid t_i = iΔk, |t| ≤ k_max, taken piecewise linear between the samples and constant beyond
±k_max; (P) is then integrated exactly (the weights of the hat functions are second
differences of Ψ(u) = u·atan(u/x) − (x/2)·ln(x² + u²), Ψ'' = x/(x² + u²)), as one FFT
convolution.  (B) is the trapezoidal sum on Ω_i = V t_i, whose period 2π/(VΔk) must exceed
the window by enough that e^{−σT} times the response is negligible (the wrap-around), and
whose truncation at Ω_max = V k_max is accelerated by subtracting a reference H_ref with
H's two leading high-frequency terms and a closed-form impulse response (the remainder
decays as Ω⁻⁴; :func:`bromwich_impulse`).  The table is below k_min > 0 (fan14: 0.02) continued to
k = 0 through a cubic through the two nearest samples on either side (the realness pairs).

The damping and frequency of a response are read by the matrix-pencil method
(:func:`matrix_pencil`, Hua & Sarkar, IEEE Trans. ASSP 38(5), 1990), the same estimator on
the reference and on the state space's response.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: the shift of the high-frequency reference H_ref(s) = 1/(M_∞(s + A_REF)²)
A_REF = 1.0


def _psi(u: NDArray, x: float) -> NDArray:
    """Ψ(u) = u·atan(u/x) − (x/2)·ln(x² + u²), the second antiderivative of x/(x² + u²)."""
    return u * np.arctan(u / x) - 0.5 * x * np.log(x * x + u * u)


def poisson_rhp(values: NDArray, dk: float, x: float) -> NDArray[np.complex128]:
    """F(x + jy_i) in the right half plane from F(jt_i) on the imaginary axis, eq. (P).

    Parameters
    ----------
    values : ndarray (2J + 1, ...)
        F(jt_i) at t_i = (i − J)·dk, i = 0 … 2J (the grid symmetric about 0); trailing axes
        are independent functions.
    dk : float
        Grid spacing.
    x : float
        Re p > 0 of the line to evaluate on.

    Returns
    -------
    ndarray (2J + 1, ...)
        F(x + jt_i), exact for F piecewise linear between the samples and constant beyond the
        ends: u_i = Σ_j w_{i−j} F_j + end terms, w_m = (Ψ(mΔ + Δ) − 2Ψ(mΔ) + Ψ(mΔ − Δ))/(πΔ).
    """
    from scipy.signal import fftconvolve

    f = np.asarray(values, dtype=complex)
    n = f.shape[0]
    m = np.arange(-(n - 1), n) * dk
    w = (_psi(m + dk, x) - 2 * _psi(m, x) + _psi(m - dk, x)) / (np.pi * dk)
    inner = f.copy()
    inner[0] = inner[-1] = 0.0
    shape = (-1,) + (1,) * (f.ndim - 1)
    full = fftconvolve(inner, w.reshape(shape), axes=0)      # index i + j ↔ lag (i − j) offset n − 1
    out = full[n - 1:2 * n - 1]
    y = (np.arange(n) - (n - 1) / 2) * dk
    top = y[-1]
    # end nodes: half hat inside plus the constant tail, weight 1/2 − (Ψ(u) − Ψ(u − Δ))/(πΔ)
    wr = 0.5 - (_psi(top - y, x) - _psi(top - y - dk, x)) / (np.pi * dk)
    wl = 0.5 - (_psi(top + y, x) - _psi(top + y - dk, x)) / (np.pi * dk)
    return out + wr.reshape(shape) * f[-1] + wl.reshape(shape) * f[0]


def poisson_points(values: NDArray, t: NDArray, p: NDArray) -> NDArray[np.complex128]:
    """F(p) at arbitrary points of the right half plane by (P), the same data model as
    :func:`poisson_rhp` (piecewise linear on the grid t, constant beyond it), O(n_t) per point.

    Parameters
    ----------
    values : ndarray (n_t,)
        F(jt_i).
    t : ndarray (n_t,)
        The uniform grid.
    p : ndarray
        Points with Re p > 0.

    Returns
    -------
    ndarray, the shape of p
    """
    f = np.asarray(values, dtype=complex)
    p = np.atleast_1d(np.asarray(p, dtype=complex))
    dk = float(t[1] - t[0])
    x, y = p.real.ravel()[:, None], p.imag.ravel()[:, None]
    u = t[None, :] - y
    w = (_psi(u + dk, x) - 2 * _psi(u, x) + _psi(u - dk, x)) / (np.pi * dk)
    w[:, -1] = 0.5 - (_psi(u[:, -1], x[:, 0]) - _psi(u[:, -1] - dk, x[:, 0])) / (np.pi * dk)
    w[:, 0] = 0.5 - (_psi(-u[:, 0], x[:, 0]) - _psi(-u[:, 0] - dk, x[:, 0])) / (np.pi * dk)
    return (w @ f).reshape(p.shape)


def theodorsen(p: NDArray) -> NDArray[np.complex128]:
    """Theodorsen's function at complex p = jk (Re p ≥ 0), from Hankel functions:

        C = H₁⁽²⁾(k)/(H₁⁽²⁾(k) + jH₀⁽²⁾(k)),   k = −jp   (principal branches; the open right
        half plane of p is the lower half k-plane, and C(−jk) = conj C(jk) on the axis).

    Parameters
    ----------
    p : ndarray
        p with Re p ≥ 0, p ≠ 0.

    Returns
    -------
    ndarray
    """
    from scipy.special import hankel2

    k = -1j * np.asarray(p, dtype=complex)
    h1, h0 = hankel2(1, k), hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def axis_grid(k_max: float, dk: float) -> NDArray[np.float64]:
    """The symmetric grid t_i = iΔk, |t| ≤ k_max (k_max rounded down to a multiple of Δk).

    Parameters
    ----------
    k_max, dk : float

    Returns
    -------
    ndarray (2J + 1,)
    """
    j = int(np.floor(k_max / dk + 1e-9))
    return np.arange(-j, j + 1) * dk


def wave_axis_data(rotor, source, n: int, t: NDArray, k_min: float | None = None,
                   patch: tuple[NDArray, NDArray] | None = None) -> NDArray[np.complex128]:
    """Q_n(jt) = k²A(β_n, t) of wave n on a two-sided grid, (n_t, d, d).

    Parameters
    ----------
    rotor : Rotor
        Tuned.
    source : AeroSource
        The data (a table: its own interpolant).
    n : int
        The wave, β_n = 2πn/N.
    t : ndarray
        The grid (symmetric about 0, :func:`axis_grid`).
    k_min : float, optional
        Below it the data are not asked for: a cubic through the samples at ±k_min and
        ±(k_min + Δk) (realness pairs) bridges the gap; default the source's lower k bound.
    patch : (ndarray, ndarray), optional
        (k_j, Q_n(jk_j)) (sorted, k_j > 0, values (n_j, d, d)): on [k_0, k_last] the data are
        replaced by the linear interpolant of these (e.g. the operator the table was made from,
        sampled densely across a cut-on).

    Returns
    -------
    ndarray (n_t, d, d)
        Q_n(−jk) = conj Q_{N−n}(jk) on the negative side.
    """
    N = rotor.n_blades
    lo = float(source.k_range()[0]) if k_min is None else float(k_min)
    a = np.abs(t)
    inside = a >= lo
    kk = np.unique(a[inside])
    q = rotor.aero_k2l(source, kk)[0]                       # (n_k, N, d, d)
    pos = q[:, n]
    neg = np.conj(q[:, (N - n) % N])
    out = np.empty((t.size,) + pos.shape[1:], dtype=complex)
    ix = np.searchsorted(kk, a[inside])
    out[inside] = np.where((t[inside] >= 0)[:, None, None], pos[ix], neg[ix])
    if np.any(~inside):
        if lo > 0:
            ks = np.array([-kk[1], -kk[0], kk[0], kk[1]])
            vs = np.stack([neg[1], neg[0], pos[0], pos[1]])
            V = np.vander(ks, 4)
            coef = np.linalg.solve(V, vs.reshape(4, -1))
            out[~inside] = (np.vander(t[~inside], 4) @ coef).reshape((-1,) + pos.shape[1:])
        else:
            out[~inside] = pos[0]
    if patch is not None:
        kp, qp = np.asarray(patch[0], dtype=float), np.asarray(patch[1], dtype=complex)
        w = (t >= kp[0]) & (t <= kp[-1])
        flat = qp.reshape(kp.size, -1)
        out[w] = np.stack([np.interp(t[w], kp, f.real) + 1j * np.interp(t[w], kp, f.imag)
                           for f in flat.T], axis=-1).reshape((-1,) + out.shape[1:])
    return out


def continue_rhp(Q: NDArray, t: NDArray, x: float, a: float = A_REF) -> NDArray[np.complex128]:
    """Q(x + jt) from Q(jt) by (P) applied to Q/(p + a)² (bounded in the half plane).

    Parameters
    ----------
    Q : ndarray (n_t, ...)
        Q(jt) on the symmetric uniform grid t.
    t : ndarray
    x : float
        Re p ≥ 0 of the line (0: Q itself).
    a : float
        The shift of the divisor (p + a)².

    Returns
    -------
    ndarray (n_t, ...)
        Q(x + jt) = (x + jt + a)²·Poisson[Q/(p + a)²](x + jt).
    """
    if x == 0.0:
        return np.asarray(Q, dtype=complex)
    dk = float(t[1] - t[0])
    ax = (1j * t + a) ** 2
    shape = (-1,) + (1,) * (np.ndim(Q) - 1)
    F = poisson_rhp(np.asarray(Q) / ax.reshape(shape), dk, x)
    return F * ((x + 1j * t + a) ** 2).reshape(shape)


def bromwich_impulse(Qs: NDArray, t: NDArray, V: float, c: float, M: NDArray, K: NDArray, sigma: float,
                     tau_end: float) -> tuple[NDArray, NDArray]:
    """h(τ) of H(s) = [M s² + K − c·Q(s/V)]⁻¹ by (B) on the line Re s = σ, one inverse FFT.

    Parameters
    ----------
    Qs : ndarray (n_t, d, d)
        Q(σ/V + jt_i) on the grid t (:func:`continue_rhp`; Q on the axis when σ = 0).
    t : ndarray
        The symmetric uniform grid in k (:func:`axis_grid`); Ω_i = V t_i.
    V, c : float
        Reduced velocity and V²/μ.
    M, K : ndarray (1, 1)
        The wave's M̂_n, K̂_n (one coordinate per wave).
    sigma : float
        The Bromwich line, right of every root.
    tau_end : float
        Last time wanted (nondimensional, ω_R t); at most half the period 2π/(VΔk).

    Returns
    -------
    tau : ndarray
        τ_m = 2πm/(n_t·VΔk) ≤ tau_end.
    h : ndarray
        h(τ_m), complex (a wave's response to the complex input e^{jβ_n i}): the trapezoid
        sum of (H − H_ref)e^{jΩτ} plus H_ref's own impulse response (closed form),
        H_ref = 1/(P₂(s + a)²) + (2aP₂ − P₁)/(P₂²(s + a)³), which has H's first two terms at
        high frequency, 1/(P₂s²) − P₁/(P₂²s³), for 1/H ≈ P₂s² + P₁s + P₀ (least squares on
        the top fifth of the grid), so H − H_ref = O(Ω⁻⁴).
    """
    from ..errors import AnalysisError

    if np.shape(M) != (1, 1):
        raise AnalysisError(f"bromwich_impulse: one coordinate per wave (d = 1), got M of shape {np.shape(M)}")
    n = t.size
    dom = V * float(t[1] - t[0])
    if tau_end > np.pi / dom:
        raise AnalysisError(f"bromwich_impulse: tau_end {tau_end} beyond half the period {np.pi / dom}")
    s = sigma + 1j * V * t
    D = M[0, 0] * s ** 2 + K[0, 0] - c * Qs[:, 0, 0]
    # the high-frequency reference: D ≈ P2 s² + P1 s + P0 on the top fifth of the grid (both sides)
    top = np.abs(t) >= 0.8 * np.abs(t).max()
    P2, P1, _ = np.linalg.lstsq(np.stack([s[top] ** 2, s[top], np.ones(top.sum())], axis=1), D[top], rcond=None)[0]
    b3 = (2 * A_REF * P2 - P1) / P2 ** 2
    H = 1.0 / D - 1.0 / (P2 * (s + A_REF) ** 2) - b3 / (s + A_REF) ** 3
    H[0] *= 0.5
    H[-1] *= 0.5
    J = (n - 1) // 2
    m = np.arange(int(np.floor(tau_end * n * dom / (2 * np.pi))) + 1)
    tau = 2 * np.pi * m / (n * dom)
    h = n * np.fft.ifft(H)[m] * np.exp(-2j * np.pi * J * m / n) * dom / (2 * np.pi)
    h = h * np.exp(sigma * tau) + (tau / P2 + b3 * tau ** 2 / 2) * np.exp(-A_REF * tau)
    return tau, h


def matrix_pencil(y: NDArray, dt: float, order: int, pencil: float = 1 / 3) -> tuple[NDArray, NDArray]:
    """Complex exponentials Σ_m r_m e^{s_m τ} fitted to equally spaced samples (Hua & Sarkar 1990).

    The Hankel matrix Y of the samples (rows y_i … y_{i+L}) is truncated to its ``order``
    leading singular vectors; the poles z_m = e^{s_m dt} are the eigenvalues of V₁⁺V₂ (V the
    right singular vectors without their last/first row), the amplitudes r_m linear least
    squares.

    Parameters
    ----------
    y : ndarray (n,)
        Samples y(τ₀ + i·dt).
    dt : float
    order : int
        Number of exponentials.
    pencil : float
        L = pencil·n.

    Returns
    -------
    s : ndarray (order,)
        The exponents (continuous time).
    r : ndarray (order,)
        Their amplitudes at the first sample.
    """
    y = np.asarray(y, dtype=complex)
    n = y.size
    L = max(order + 1, int(pencil * n))
    Y = np.lib.stride_tricks.sliding_window_view(y, L + 1)
    _, _, vh = np.linalg.svd(Y, full_matrices=False)
    Vr = vh[:order].T              # rows of V^H span the signal vectors (1, z, z², …)
    z = np.linalg.eigvals(np.linalg.pinv(Vr[:-1]) @ Vr[1:])
    Z = z[None, :] ** np.arange(n)[:, None]
    r = np.linalg.lstsq(Z, y, rcond=None)[0]
    return np.log(z) / dt, r


def statespace_wave_impulse(sys, rotor, n: int, tau: NDArray) -> NDArray[np.complex128]:
    """The state space's response of wave n to a unit moment impulse e^{jβ_n i}δ(t), nondimensional.

    Parameters
    ----------
    sys : control.StateSpace
        :func:`cascade_sim.statespace.rotor_statespace` of a tuned rotor (inputs ``force_*[i]``,
        outputs the coordinates first).
    rotor : Rotor
        The rotor it was built for (its flow).
    n : int
        The wave.
    tau : ndarray
        Uniform times τ = ω_R t, τ₀ = 0.

    Returns
    -------
    ndarray
        y_n(τ) = (1/N) Σ_i e^{−jβ_n i} q_i(τ) for coordinate 0, in the units of
        :func:`bromwich_impulse` (the SI response divided by ω_R·K̂/K_SI).
    """
    from scipy.linalg import expm

    from ..statespace import structural_matrices

    N, d = rotor.n_blades, rotor.n_dof
    ph = np.exp(2j * np.pi * n * np.arange(N) / N)
    A, B, C = np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C)
    x = B[:, 0:N * d:d] @ ph                                   # x(0+) = B u for u = e^{jβ i}δ(t)
    dt = float(tau[1] - tau[0]) / rotor.omega_ref
    Phi = expm(A * dt)
    Cq = (np.conj(ph) / N) @ C[0:N * d:d]
    y = np.empty(tau.size, dtype=complex)
    for i in range(tau.size):
        y[i] = Cq @ x
        x = Phi @ x
    K_si = structural_matrices(rotor)[2][0, 0]
    scale = rotor.stiffness_blocks(hysteretic=False)[0][0, 0] / K_si
    return y / (scale * rotor.omega_ref)


def rhp_characteristic(Q: NDArray, t: NDArray, V: float, c: float, M: NDArray, K: NDArray):
    """D(s) = M s² + K − c·Q(s/V) for Re s > 0, Q by (P) from its axis values (a callable).

    Parameters
    ----------
    Q : ndarray (n_t, 1, 1)
        Q(jt) on the grid t (:func:`wave_axis_data`).
    t : ndarray
    V, c : float
    M, K : ndarray (1, 1)

    Returns
    -------
    callable
        D(s) (complex → complex); raises AnalysisError for Re s ≤ 0 (no sheet to continue to).
    """
    from ..errors import AnalysisError

    F = np.asarray(Q)[:, 0, 0] / (1j * t + A_REF) ** 2

    def D(s: complex) -> complex:
        if s.real <= 0:
            raise AnalysisError(f"rhp_characteristic: Re s ≤ 0 (s = {s}); (P) holds in the right half plane")
        p = s / V
        q = poisson_points(F, t, np.array([p]))[0] * (p + A_REF) ** 2
        return complex(M[0, 0] * s * s + K[0, 0] - c * q)

    return D



def _secant(D, s0: complex, tol: float, max_iter: int, what: str) -> complex:
    """The root of D near s0 by the secant method (second start s0·(1 + 1e-4)), to |Δs| ≤ tol·|s|."""
    from ..errors import AnalysisError

    s1, s2 = complex(s0), complex(s0) * (1 + 1e-4)
    f1, f2 = D(s1), D(s2)
    for _ in range(max_iter):
        s3 = s2 - f2 * (s2 - s1) / (f2 - f1)
        if abs(s3 - s2) <= tol * abs(s2):
            return s3
        s1, f1, s2, f2 = s2, f2, s3, D(s3)
    raise AnalysisError(f"{what}: no convergence from {s0} in {max_iter} steps (last {s2})")

def rhp_root(Q: NDArray, t: NDArray, V: float, c: float, M: NDArray, K: NDArray, s0: complex,
             tol: float = 1e-12, max_iter: int = 30) -> complex:
    """A root s (Re s > 0: an unstable one) of D(s) = M s² + K − c·Q(s/V), Q by (P), no expansion.

    In the right half plane the Poisson integral is Q itself (analytic, no sheet to choose), so
    an unstable root of the source's own aerodynamics is found exactly, however near a branch
    point on the axis it lies.

    Parameters
    ----------
    Q : ndarray (n_t, 1, 1)
        Q(jt) on the grid t (:func:`wave_axis_data`).
    t : ndarray
    V, c : float
    M, K : ndarray (1, 1)
    s0 : complex
        Start (Re s0 > 0).
    tol : float
        |Δs| ≤ tol·|s|.
    max_iter : int

    Returns
    -------
    complex
        The root.

    Raises
    ------
    AnalysisError
        No convergence, or the iteration leaves the right half plane.
    """
    D = rhp_characteristic(Q, t, V, c, M, K)
    return _secant(D, s0, tol, max_iter, "rhp_root")


def rhp_residue(Q: NDArray, t: NDArray, V: float, c: float, M: NDArray, K: NDArray, s: complex,
                h: float = 1e-4) -> complex:
    """The residue 1/D′(s) of H = 1/D at a right-half-plane root s (central difference, step h·|s|).

    Parameters
    ----------
    Q, t, V, c, M, K
        As for :func:`rhp_root`.
    s : complex
        The root.
    h : float

    Returns
    -------
    complex
        The amplitude R of R·e^{sτ} in the impulse response.
    """
    D = rhp_characteristic(Q, t, V, c, M, K)
    d = h * abs(s)
    return 1.0 / ((D(s + d) - D(s - d)) / (2 * d))


def branch_expansion(k: NDArray, q: NDArray, k_c: float, order: int, scale: float) -> NDArray[np.complex128]:
    """The local (Puiseux) expansion of Q about a square-root branch point p_c = jk_c on the axis,

        Q(p) ≈ Σ_{m≤order} a_m z^m + √z·Σ_{m≤order} b_m z^m,    z = (p − p_c)/scale,

    by least squares on axis samples (principal √: the cut runs from p_c to the left,
    parallel to the real axis, into the left half plane).  Its form is exact for a function
    analytic in √(p − p_c) near p_c (the cascade's acoustic cut-off: the axial wavenumber is
    the square root of a discriminant linear in k); it converges within the distance to the
    next singularity.

    Parameters
    ----------
    k : ndarray (n,)
        Axis samples, around k_c (not at it).
    q : ndarray (n,)
        Q(jk).
    k_c : float
    order : int
    scale : float
        The half-width of the samples (z of order 1 on them).

    Returns
    -------
    ndarray (2·(order + 1),)
        (a_0 … a_order, b_0 … b_order).
    """
    z = 1j * (np.asarray(k, dtype=float) - k_c) / scale
    Phi = _branch_basis(z, order)
    return np.linalg.lstsq(Phi, np.asarray(q, dtype=complex), rcond=None)[0]


def branch_series(coef: NDArray, k_c: float, scale: float, p: NDArray) -> NDArray[np.complex128]:
    """The expansion of :func:`branch_expansion` at points p.

    Parameters
    ----------
    coef : ndarray
        Its coefficients.
    k_c, scale : float
        As given to it.
    p : ndarray

    Returns
    -------
    ndarray (n_p,)
    """
    z = (np.atleast_1d(np.asarray(p, dtype=complex)) - 1j * k_c) / scale
    return _branch_basis(z, coef.size // 2 - 1) @ coef


def _branch_basis(z: NDArray, order: int) -> NDArray:
    zm = z[:, None] ** np.arange(order + 1)[None, :]
    return np.hstack([zm, np.sqrt(z)[:, None] * zm])


def branch_root(coef: NDArray, k_c: float, scale: float, V: float, c: float, M: NDArray, K: NDArray,
                s0: complex, tol: float = 1e-12, max_iter: int = 40) -> complex:
    """A root of M s² + K − c·Q(s/V) with Q the expansion of :func:`branch_expansion`.

    Parameters
    ----------
    coef : ndarray
        :func:`branch_expansion`'s coefficients.
    k_c, scale : float
        As given to it.
    V, c : float
    M, K : ndarray (1, 1)
    s0 : complex
        Start.
    tol : float
    max_iter : int

    Returns
    -------
    complex

    Raises
    ------
    AnalysisError
        No convergence, or the iterate crosses the cut (Im p = k_c left of p_c).
    """
    from ..errors import AnalysisError

    def D(s: complex) -> complex:
        z = (s / V - 1j * k_c) / scale
        if z.real < 0 and abs(z.imag) < 1e-12:
            raise AnalysisError(f"branch_root: on the cut (s = {s})")
        return complex(M[0, 0] * s * s + K[0, 0] - c * branch_series(coef, k_c, scale, s / V)[0])

    return _secant(D, s0, tol, max_iter, "branch_root")
