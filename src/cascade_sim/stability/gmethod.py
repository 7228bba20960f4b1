"""Chen's g-method: p-k's roots corrected for the damping in the aerodynamics, to first order.

p-k (:mod:`cascade_sim.stability.pk`) evaluates the aerodynamics of each mode on the
imaginary axis, at p = jk with k = Re Ω/V (Ω = ω/ω_R, s = jΩ, p = sb/U = s/V), so a damped
root's aerodynamics miss the term in its decay rate g = Re p: the p-k roots are exact only at
ζ = 0 and off by O(g·|dQ/dp|) elsewhere.  The g-method (P.C. Chen, "Damping perturbation
method for flutter solution: the g-method", AIAA J. 38(9), 2000, 1519-1524) continues the
aerodynamics off the axis to first order in g,

    Q(g + jk) ≈ Q(jk) + g·dQ/dp(jk),      dQ/dp = −j dQ/dk,

from the source's own derivative along the axis (no rational fit).  In the nondimensional
form of p-k, A(k) = M̂⁻¹(K̂ − (V²/μ)·k²[A](k)), with the complex reduced frequency
κ = Ω/V = k − jg (p = jκ), this is the first-order Taylor series of A in k continued to κ:

    Ω² q̄ = [A(k) + (Ω/V − k)·A′(k)] q̄,      A′ = dA/dk,                          (g1)

a quadratic eigenvalue problem in Ω at each k, solved by its companion form

    Ω [q̄; Ω q̄] = [[0, I], [A(k) − k·A′(k), A′(k)/V]] [q̄; Ω q̄],                   (g2)

and the root is where the eigenvalue followed satisfies Re Ω/V = k (Chen's real g).  At
ζ = 0 (the flutter point) it is p-k's root exactly; elsewhere its error is the next term of
the series, ½g²·d²Q/dp², against p-k's g·dQ/dp.  A′ is the central difference of A over
k ± h, h = ``rel_step``·k (k ≥ MIN_K; the table's cubic spline: exact to O(h²·d³Q/dk³)).

**Step and convergence.**  A source computed by quadrature carries a rounding noise ε of its
own (the subsonic cascade operator: ε ≈ 2e-13 of max |Q|, measured as the residual of a
quartic through 11 points 1e-7 apart).  The differences amplify it, A′ by ε/h and A″ by 4ε/h²,
while their truncation is (h/d)² relative, d the distance to the nearest singularity of Q
(an acoustic resonance or cut-off).  At h = 1e-4·k the A″ noise moved compressor24_m07's g2
roots by up to 4e-8·k in F(k) = Re Ω/V − k from one iterate to the next, so F never met
1e-10·k and 5-9 of its 48 roots "did not converge"; h = REL_STEP·k = 1e-3·k cuts the noise
100× (≤ 6e-10·k measured) and moves fan14's g2 roots clear of a cut-off by ≤ 1e-7 in ζ.
Convergence is |F| ≤ max(tol·k, G_TOL·|g|): the iterate is the exact root of the series
expanded about a point δ = |F| off Re κ, which differs from the one about Re κ only through
the neglected term, by ≤ 3δ/|g| of the method's own error (g²Q″/2 of the first order, g³Q‴/6
of the second; δ³ at g = 0), so G_TOL = 1e-6 leaves a convergence error ≤ 3e-6 of it; the A″ noise in F grows as
g² (≤ 9e-9·k measured on HP-1 with the noise of a quadrature at ζ 0.3, 6e-10·k on
compressor24_m07 at ζ ≤ 0.09), staying ≥ 10× below the bound.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from numpy.typing import NDArray

from ..errors import AnalysisError

#: A′, A″ by differences over k ± h, h = REL_STEP·max(k, MIN_K) (one-sided where k − h < 0);
#: 1e-3 balances a quadrature source's rounding (4ε/h² in A″) against the truncation (h/d)²
REL_STEP = 1e-3
MIN_K = 1e-2
#: |F| ≤ G_TOL·|g| is converged whatever ``tol`` (module docstring: a closer expansion point
#: changes the root by 3|F|/|g| of the method's own error, and a quadrature source's noise shows)
G_TOL = 1e-6


def operator_derivative(operators: Callable[[NDArray, NDArray], NDArray], k: NDArray, jobs: NDArray,
                        rel_step: float = REL_STEP) -> tuple[NDArray, NDArray, NDArray]:
    """A(k_j), A′(k_j) = dA/dk and A″(k_j) of every job's frozen operator, by differences.

    Parameters
    ----------
    operators : callable
        ``operators(k, jobs) -> (n_jobs, m, m)``: A(k_j) of job j's problem (the p-k problem's
        :meth:`~cascade_sim.stability.pk.PkProblem.operators`).
    k : ndarray (n_jobs,)
        Reduced frequencies k_j ≥ 0.
    jobs : ndarray (n_jobs,)
        The problem of each job.
    rel_step : float
        h_j = rel_step·max(k_j, MIN_K): central differences A′ = (A₊ − A₋)/2h, A″ = (A₊ − 2A + A₋)/h²
        (A± = A(k ± h)), or one-sided over k, k + h, k + 2h where k − h would be negative.

    Returns
    -------
    A, dA, d2A : ndarray (n_jobs, m, m)
    """
    k = np.asarray(k, dtype=float)
    h = rel_step * np.maximum(k, MIN_K)
    one = k - h < 0.0
    lo = np.where(one, k + 2 * h, k - h)
    both = operators(np.concatenate([k, k + h, lo]), np.concatenate([jobs, jobs, jobs]))
    A, Ap, Al = np.split(both, 3)
    h1 = h[:, None, None]
    one = one[:, None, None]
    dA = np.where(one, (-3 * A + 4 * Ap - Al) / (2 * h1), (Ap - Al) / (2 * h1))
    d2A = np.where(one, (A - 2 * Ap + Al) / h1 ** 2, (Ap - 2 * A + Al) / h1 ** 2)
    return A, dA, d2A


def companion_roots(A: NDArray, dA: NDArray, d2A: NDArray | None, k: NDArray,
                    V: NDArray) -> tuple[NDArray, NDArray]:
    """All roots Ω of (g1) (``d2A`` None) or (g3) at fixed k for each job: the eigenpairs of the
    companion (g2).

    Parameters
    ----------
    A, dA, d2A : ndarray (n_jobs, m, m)
        A(k), A′(k) and A″(k) (None: the first-order method).
    k, V : ndarray (n_jobs,)
        The expansion point and the reduced velocity U/(bω_R).

    Returns
    -------
    Omega : ndarray (n_jobs, 2m)
    vectors : ndarray (n_jobs, m, 2m)
        The q̄ part of each eigenvector, unit norm.
    """
    n, m = A.shape[0], A.shape[-1]
    kk, VV = k[:, None, None], V[:, None, None]
    C0, C1 = A - kk * dA, dA / VV
    if d2A is not None:   # (g3): Ω²(I − A″/2V²) = C0 + ½k²A″ + Ω(C1 − kA″/V)
        lead = np.eye(m) - d2A / (2 * VV ** 2)
        C0 = np.linalg.solve(lead, C0 + 0.5 * kk ** 2 * d2A)
        C1 = np.linalg.solve(lead, C1 - kk * d2A / VV)
    L = np.zeros((n, 2 * m, 2 * m), dtype=complex)
    L[:, :m, m:] = np.eye(m)
    L[:, m:, :m] = C0
    L[:, m:, m:] = C1
    om, Y = np.linalg.eig(L)
    X = Y[:, :m, :]
    return om, X / np.linalg.norm(X, axis=1, keepdims=True)


def g_iterate(operators: Callable[[NDArray, NDArray], NDArray], V: NDArray, jobs: NDArray,
              Omega: NDArray, x: NDArray, k: NDArray, tol: float = 1e-10, max_iter: int = 50,
              rel_step: float = REL_STEP, order: int = 1) -> tuple[NDArray, NDArray, NDArray, dict]:
    """The g-method roots (g1) followed from given roots (p-k's), mode by mode.

    Each job j (problem ``jobs[j]``) is iterated from (Ω_j, q̄_j, k_j): at k the companion
    (g2) is solved, the root followed is the one nearest the previous (|ΔΩ|/|Ω| + 1 − MAC),
    and k takes the secant step on F(k) = Re Ω(k)/V − k (the fixed point Re Ω/V at the first
    step); converged when |F| ≤ max(tol·k, G_TOL·|g|), g = −Im Ω/V (the module docstring:
    a smaller F changes the root only through the neglected term and is below a quadrature
    source's noise through A″).  Since (g1) carries A′, Ω depends on k only through
    the neglected second-order term: the iteration converges in a few steps.  Aperiodic
    roots (k = 0) are returned unchanged.

    Parameters
    ----------
    operators : callable
        ``operators(k, jobs) -> (n, m, m)``, as for :func:`operator_derivative`.
    V : ndarray (n_problems,)
        Reduced velocity of each problem.
    jobs : ndarray (n_jobs,)
        Problem of each job.
    Omega, x, k : ndarray
        Starting roots (n_jobs,), unit vectors (n_jobs, m) and reduced frequencies (n_jobs,).
    tol : float
        Relative convergence of k (or |F| ≤ G_TOL·|g|).
    max_iter : int
    rel_step : float
        Relative step of the derivatives A′, A″.
    order : {1, 2}
        1: Chen's g-method (g1); 2: the second-order continuation (g3).

    Returns
    -------
    Omega, x, k : ndarray
        The g-method roots, vectors and k = Re Ω/V.
    info : dict
        ``g_iterations`` (the most any job took) and ``g_correction``, max |Ω_g − Ω_start|/|Ω_start|.

    Raises
    ------
    AnalysisError
        A job that does not converge in ``max_iter`` steps.
    """
    if order not in (1, 2):
        raise AnalysisError(f"g-method: order must be 1 or 2, got {order!r}")
    Omega, x, k = np.array(Omega, dtype=complex), np.array(x, dtype=complex), np.array(k, dtype=float)
    start = Omega.copy()
    todo = np.flatnonzero(k > 0.0)
    Vj = np.asarray(V, dtype=float)[jobs]
    k_old = np.full(k.shape, np.nan)
    f_old = np.full(k.shape, np.nan)
    it = 0
    while todo.size:
        if it == max_iter:
            raise AnalysisError(f"g-method: {todo.size} roots did not converge in {max_iter} iterations "
                                f"(k = {np.round(k[todo][:3], 6).tolist()} …)")
        it += 1
        A, dA, d2A = operator_derivative(operators, k[todo], jobs[todo], rel_step)
        om, X = companion_roots(A, dA, d2A if order == 2 else None, k[todo], Vj[todo])
        corr = np.abs(np.einsum("ja,jab->jb", x[todo].conj(), X)) ** 2   # MAC (X unit norm)
        corr /= np.sum(np.abs(x[todo]) ** 2, axis=1)[:, None]
        cost = np.abs(om - Omega[todo, None]) / np.abs(Omega[todo, None]) + 1.0 - corr
        pick = np.argmin(cost, axis=1)
        r = np.arange(todo.size)
        Omega[todo], x[todo] = om[r, pick], X[r, :, pick]
        f = Omega[todo].real / Vj[todo] - k[todo]
        done = np.abs(f) <= np.maximum(tol * k[todo], G_TOL * np.abs(Omega[todo].imag) / Vj[todo])
        with np.errstate(invalid="ignore", divide="ignore"):
            slope = (f - f_old[todo]) / (k[todo] - k_old[todo])
            ks = k[todo] - f / slope
        sec = np.isfinite(ks) & (np.abs(slope) > 0.2) & (np.abs(ks - k[todo]) <= 4.0 * np.abs(f))
        k_old[todo], f_old[todo] = k[todo], f
        k[todo] = np.where(done, k[todo], np.maximum(np.where(sec, ks, k[todo] + f), 0.0))
        todo = todo[~done]
    info = {"g_iterations": it,
            "g_correction": float(np.max(np.abs(Omega - start) / np.abs(start))) if start.size else 0.0}
    return Omega, x, k, info
