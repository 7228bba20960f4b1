r"""The Roger family with optimised common lag roots (``roger-opt``): variable projection
over x = log γ, the linear coefficients eliminated (Golub & Pereyra 1973; Tiffany & Adams 1988).

For a column group with the real, weighted design matrix X(x) (polynomial and lag columns
``p/(p + γ_l)``), data Y(x) (constant unless strictly proper and exact at k = 0) and
θ = X⁺Y, the residual r = Xθ − Y = −(I − P)Y, P = XX⁺, has the exact derivative
(Golub & Pereyra 1973, eq. 4.3)

    ∂r/∂x_l = (I − P)(∂X/∂x_l θ − ∂Y/∂x_l) − (X⁺)ᵀ (∂X/∂x_l)ᵀ r,
    ∂/∂x_l [p/(p + γ_l)] = −γ_l p/(p + γ_l)²,

computed here from one reduced QR of X per group, every root at once; it replaces the
finite-difference Jacobian (4 residual evaluations per iteration for 4 roots).  The roots are
kept apart by a penalty whose kink holds most optima; :func:`optimise_common` says how the
optimiser meets it (bounds on the gaps of sorted roots, then a polish on the smooth branch).

The trust region is not handed r and J (2 n_k n_e rows) but n + 1 rows with the same normal
equations and cost (:func:`trust_rows`): its step depends on r and J only through JᵀJ, Jᵀr
and ‖r‖², which the rank-2 structure gives as n × n products (:func:`group_normal`), so
neither J nor scipy's SVD of it has M rows; an ill-conditioned J (κ > 10⁴) gets the rows from
a QR of the explicit [J r] instead.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
import inspect

import numpy as np
from numpy.typing import NDArray
from scipy import linalg, optimize
from scipy.linalg import lapack

from .linear import PROPER, REGULAR, STRICT, Opts, poly_basis, stack

# optimised common roots stay at least this ratio apart (a penalty term in the residual)
MIN_ROOT_RATIO, ROOT_PENALTY = 1.2, 10.0
#: a start within this distance (max over the sorted log γ) of an earlier start's optimum is
#: stopped: it is in that optimum's basin (the optima of distinct minima seen on the shipped
#: models are ≥ 0.1 apart; two runs into one minimum end within 1e-6 of each other; 1e-2
#: joins the same starts to the same minima as 1e-3 on the 31 fits of benchmarks/roger_opt.py's
#: models, benchmarks/rfa.py, the M 0.5 row of docs/reference/aerodynamics.md and fan_blade_beam,
#: a few iterations sooner)
SAME_BASIN = 1e-2
#: (xtol, ftol, gtol) of every start's search: far looser than the final runs' (1e-12, 1e-14,
#: 1e-12), which only the best start then gets (its polish, or F's own run continued from there):
#: a start that does not win needs its minimum only well enough to rank it (distinct minima of
#: the shipped fits differ in cost by ≥ 1e-4 relative) and to join later starts to it
STAGE_TOL = (1e-8, 1e-8, 1e-8)
FINAL_TOL = (1e-12, 1e-14, 1e-12)
#: the Gram matrix gives the trust region its rows where LAPACK's reciprocal condition estimate
#: of JᵀJ is at least this (κ(J) ≤ 1e4), else a QR of the explicit Jacobian (:func:`trust_rows`)
RCOND_MIN = 1e-8
#: the direct stage hands over to the separated one when a pair comes within this relative
#: margin of the ratio (gap < (1 + margin)·log MIN_ROOT_RATIO), not only inside it: its iterates
#: approach the kink from outside and crawl along it (on compressor24's motion fit 13–20 of a
#: start's 35–42 evaluations after the gap is within 1 % of log 1.2).  Which minimum a start
#: reaches depends on its path: 5e-3 leaves the best minimum of 75 fits unchanged (the six
#: models of benchmarks/roger_opt.py and fan_blade_beam, bladed_disk24, sector12 at 2, 3, 4 and
#: 6 lags, benchmarks/rfa.py at 2, 4, 6; costs equal to 1e-9 or lower), 1e-2 moves cyclic12's
#: and sector12's 6-lag motion fits to a minimum 53 % higher, 2e-2 fan14_incompressible's gust
#: fit (4 lags) to one 1.5 % higher
CONTACT_MARGIN = 5e-3
_HAS_CALLBACK = "callback" in inspect.signature(optimize.least_squares).parameters   # scipy ≥ 1.16


def _stack_k1(z: NDArray, sw: NDArray) -> NDArray[np.float64]:
    """:func:`stack` with k on axis 1 (a leading axis of roots)."""
    w = sw.reshape((1, -1) + (1,) * (z.ndim - 2))
    return np.concatenate([w * z.real, w * z.imag], axis=1)


def group_residual_jacobian(p: NDArray, Y: NDArray, Q0: NDArray, ctype: int, gamma: NDArray,
                            sw: NDArray, o: Opts) -> tuple[NDArray, NDArray]:
    r"""Variable-projection residual and its exact Jacobian for one column type, common roots.

    Parameters
    ----------
    p : (n_k,) complex
        jk.
    Y : (n_k, n_e) complex
        The data of the group's elements.
    Q0 : (n_e,) float
        k = 0 values (used with exact_k0).
    ctype : int
        REGULAR, PROPER or STRICT (:mod:`cascade_sim.rfa.linear`).
    gamma : (n_lag,) float
        The common roots γ = e^x.
    sw, o
        √weights and the fit options, as :func:`cascade_sim.rfa.linear.lin_group`.

    Returns
    -------
    r : (2 n_k, n_e)
        The weighted residual Xθ − Y of :func:`cascade_sim.rfa.linear.lin_group`.
    J : (n_lag, 2 n_k, n_e)
        ∂r/∂(log γ_l) (module docstring).
    """
    n_k, n_e = Y.shape
    n = gamma.size
    den = p[:, None] + gamma[None, :]
    phi = p[:, None] / den                                       # (n_k, n)
    dphi = -gamma[None, :] * p[:, None] / den ** 2               # ∂φ_l/∂x_l
    rhs = Y.astype(complex, copy=True)
    if o.exact_k0:
        rhs = rhs - Q0[None, :]
    polys, _ = poly_basis(p, ctype, o)
    n_poly = len(polys)
    P = np.stack(polys, axis=1) if polys else np.zeros((n_k, 0), complex)
    dY = None
    if ctype == STRICT and o.exact_k0:
        rhs = rhs + Q0[None, :] * phi[:, -1:]
        lagb = phi[:, :-1] - phi[:, -1:]
        dX = np.zeros((n, n_k, n_poly + n - 1), complex)
        ar = np.arange(n - 1)
        dX[ar, :, n_poly + ar] = dphi[:, :-1].T
        dX[n - 1, :, n_poly:] = -dphi[:, -1:]
        dY = np.zeros((n, n_k, n_e), complex)
        dY[n - 1] = dphi[:, -1:] * Q0[None, :]
    else:
        # ∂X/∂x_l has the one column n_poly + l, d_l = stack(∂φ_l): J_l is of rank 2,
        # (I − P)d_l θ_lᵀ − (X⁺)ᵀe_l (d_lᵀr)ᵀ
        lagb = phi - 1.0 if ctype == STRICT else phi
        Xr = stack(np.concatenate([P, lagb], axis=1), sw)
        Yr = stack(rhs, sw)
        Qm, R = np.linalg.qr(Xr)
        qty = Qm.T @ Yr
        theta = linalg.solve_triangular(R, qty, check_finite=False)
        r = Qm @ qty - Yr
        D = stack(dphi, sw)                                      # (m, n)
        V = D - Qm @ (Qm.T @ D)
        # the lag rows of X⁺ = R⁻¹Qᵀ are R₂₂⁻¹Q₂ᵀ (R upper triangular, Q₂ its lag columns)
        xpt = linalg.solve_triangular(R[n_poly:, n_poly:], Qm[:, n_poly:].T, check_finite=False).T
        J = V.T[:, :, None] * theta[n_poly:][:, None, :] - xpt.T[:, :, None] * (D.T @ r)[:, None, :]
        return r, J
    Xr = stack(np.concatenate([P, lagb], axis=1), sw)            # (m, n_par)
    Yr = stack(rhs, sw)
    dXr = _stack_k1(dX, sw)                                      # (n, m, n_par)
    dYr = None if dY is None else _stack_k1(dY, sw)
    if Xr.shape[1] == 0:
        return -Yr, (np.zeros((n,) + Yr.shape) if dYr is None else -dYr)
    Qm, R = np.linalg.qr(Xr)
    theta = linalg.solve_triangular(R, Qm.T @ Yr)
    r = Xr @ theta - Yr
    B = dXr @ theta if dYr is None else dXr @ theta - dYr        # (n, m, n_e)
    J = B - Qm @ (Qm.T @ B)
    xpt = linalg.solve_triangular(R, Qm.T).T                     # (X⁺)ᵀ = (R⁻¹Qᵀ)ᵀ, (m, n_par)
    J -= xpt @ (np.swapaxes(dXr, 1, 2) @ r)
    return r, J


def compress_groups(p: NDArray, Y: NDArray, Q0: NDArray, ctypes: NDArray, sw: NDArray, o: Opts,
                    rtol: float = 1e-15) -> list[tuple[int, NDArray, NDArray, Opts]]:
    r"""The column groups of the data, each reduced to the numerical rank of its weighted data.

    For fixed data the residual and its Jacobian are linear in Y: r(YV) = r(Y)V (θ = X⁺Y), so
    with the SVD ``stack(Y − Q0) = U S Vᵀ`` the groups' data may be replaced by (Y − Q0)V of the
    singular values above ``rtol`` of the largest: the same cost (to rtol² relative) and the
    same Gauss-Newton steps (JᵀJ and Jᵀr are traces that V leaves unchanged) with rank columns
    instead of n_e.  A strictly proper group exact at k = 0 (data that depend on γ) is kept.

    Returns
    -------
    list of (ctype, Y, Q0, options)
        The arguments of :func:`group_residual_jacobian` per column type.
    """
    out = []
    for t in (REGULAR, PROPER, STRICT):
        sel = np.flatnonzero(ctypes == t)
        if sel.size == 0:
            continue
        Yg, Qg = Y[:, sel], Q0[sel]
        if t == STRICT and o.exact_k0:
            out.append((t, Yg, Qg, o))
            continue
        rhs = Yg - Qg[None, :] if o.exact_k0 else Yg
        _, s, vt = np.linalg.svd(stack(rhs, sw), full_matrices=False)
        keep = max(1, int(np.count_nonzero(s > rtol * s[0]))) if s.size and s[0] > 0 else 1
        out.append((t, rhs @ vt[:keep].T, np.zeros(keep), Opts(o.exact_k0, o.drop_a1, o.drop_a2)))
    return out


def residual_jacobian(p: NDArray, groups: list[tuple[int, NDArray, NDArray, Opts]], gamma: NDArray,
                      sw: NDArray) -> tuple[NDArray, NDArray]:
    """Residual (M,) of the groups of :func:`compress_groups` (their columns stacked) and its
    Jacobian (M, n_lag) with respect to log γ."""
    rs, Js = [], []
    for t, Yg, Qg, og in groups:
        r, J = group_residual_jacobian(p, Yg, Qg, t, gamma, sw, og)
        rs.append(r.ravel())
        Js.append(J.reshape(gamma.size, -1))
    return np.concatenate(rs), np.concatenate(Js, axis=1).T


def group_normal(p: NDArray, Y: NDArray, Q0: NDArray, ctype: int, gamma: NDArray, sw: NDArray,
                 o: Opts) -> tuple[float, NDArray, NDArray]:
    r"""The normal-equation form of :func:`group_residual_jacobian`: ‖r‖², JᵀJ and Jᵀr.

    For a group without γ-dependent data, J_l = v_l θ_lᵀ − w_l s_lᵀ (module docstring) with
    v_l = (I − P)d_l ⊥ range X, w_l = (X⁺)ᵀe_l ∈ range X, s_l = d_lᵀr and r ⊥ range X, so the
    cross terms vanish and, with V = (I − P)D, Θ the lag rows of θ, S = DᵀR (= VᵀR) and
    WᵀW = (R₂₂ᵀR₂₂)⁻¹ (R₂₂ the lag block of X's triangular factor, its Q orthonormal),

        JᵀJ = (VᵀV) ∘ (ΘΘᵀ) + (WᵀW) ∘ (SSᵀ),   (Jᵀr)_l = Σ_e Θ_le S_le,

    all n × n: nothing of the length 2 n_k n_e of r is formed.  A strictly proper group exact
    at k = 0 goes through :func:`group_residual_jacobian`.

    Parameters
    ----------
    p, Y, Q0, ctype, gamma, sw, o
        As :func:`group_residual_jacobian`.

    Returns
    -------
    cost : float
        ‖r‖².
    G : (n_lag, n_lag)
        JᵀJ.
    g : (n_lag,)
        Jᵀr.
    """
    return residual_normal(prepare_groups(p, [(ctype, Y, Q0, o)], sw), gamma)


def prepare_groups(p: NDArray, groups: list[tuple[int, NDArray, NDArray, Opts]],
                   sw: NDArray) -> list[tuple]:
    """The parts of each group of :func:`compress_groups` that do not depend on γ (the weighted
    polynomial columns and data), for :func:`residual_normal`.

    Parameters
    ----------
    p : (n_k,) complex
        jk.
    groups : list of (ctype, Y, Q0, options)
        As returned by :func:`compress_groups`.
    sw : (n_k,) float
        √weights.

    Returns
    -------
    list of tuple
        One entry per group: ``("vp", p, args, sw2, Pr, Yr, n_poly, strict)`` (the weighted
        polynomial columns Pr and data Yr stacked real, sw2 the √weights of the stacked rows),
        or ``("full", p, args)`` for a strictly proper group exact at k = 0; ``args`` are
        (Y, Q0, ctype, sw, o) of :func:`group_residual_jacobian`.
    """
    out = []
    for t, Y, Q0, o in groups:
        args = (Y, Q0, t, sw, o)
        if t == STRICT and o.exact_k0:
            out.append(("full", p, args))
            continue
        polys, _ = poly_basis(p, t, o)
        Pr = stack(np.column_stack(polys), sw) if polys else np.zeros((2 * p.size, 0))
        Yr = stack(Y - Q0[None, :] if o.exact_k0 else Y, sw)
        out.append(("vp", p, args, np.concatenate([sw, sw])[:, None], Pr, Yr, len(polys),
                    t == STRICT))
    return out


def _explicit_normal(p: NDArray, args: tuple, gamma: NDArray) -> tuple[float, NDArray, NDArray]:
    """‖r‖², JᵀJ, Jᵀr from the explicit residual and Jacobian of :func:`group_residual_jacobian`."""
    Y, Q0, t, sw, o = args
    r, J = group_residual_jacobian(p, Y, Q0, t, gamma, sw, o)
    Jf = J.reshape(gamma.size, -1)
    return float(np.vdot(r, r)), Jf @ Jf.T, Jf @ r.ravel()


_GEQRF, _ORGQR, _TRTRS, _POTRF, _POCON = (getattr(lapack, f"d{n}")
                                           for n in ("geqrf", "orgqr", "trtrs", "potrf", "pocon"))


def residual_normal(prepared: list[tuple], gamma: NDArray) -> tuple[float, NDArray, NDArray]:
    """‖r‖², JᵀJ and Jᵀr of :func:`residual_jacobian` (the groups summed; :func:`group_normal`),
    for the groups of :func:`prepare_groups` (LAPACK called directly: these are small matrices
    and the wrappers' checks cost more than the factorisations)."""
    n = gamma.size
    cost, G, g = 0.0, np.zeros((n, n)), np.zeros(n)
    for grp in prepared:
        if grp[0] == "full" or n == 0 or grp[4].shape[1] + n > 2 * grp[1].size:   # or fewer rows than columns
            c, Gg, gg = _explicit_normal(grp[1], grp[2], gamma)
            cost, G, g = cost + c, G + Gg, g + gg
            continue
        _, p, args, sw2, Pr, Yr, n_poly, strict = grp
        den = p[:, None] + gamma[None, :]
        phi = p[:, None] / den
        dphi = -gamma[None, :] * p[:, None] / den ** 2
        lagb = phi - 1.0 if strict else phi
        Xr = np.concatenate([Pr, np.concatenate([lagb.real, lagb.imag]) * sw2], axis=1)
        qr, tau, _, info = _GEQRF(Xr)
        Qm, _, info2 = _ORGQR(qr, tau)
        R22 = np.triu(qr[n_poly:n_poly + n, n_poly:n_poly + n])
        qty = Qm.T @ Yr
        theta, info3 = _TRTRS(R22, qty[n_poly:])
        Ri, info4 = _TRTRS(R22, np.eye(n))
        if info or info2 or info3 or info4:        # a singular lag block: the general path
            c, Gg, gg = _explicit_normal(p, args, gamma)
            cost, G, g = cost + c, G + Gg, g + gg
            continue
        r = Qm @ qty - Yr
        D = np.concatenate([dphi.real, dphi.imag]) * sw2
        V = D - Qm @ (Qm.T @ D)
        S = D.T @ r
        cost += float(np.vdot(r, r))
        G += (V.T @ V) * (theta @ theta.T) + (Ri @ Ri.T) * (S @ S.T)
        g += (theta * S).sum(axis=1)
    return cost, G, g


def trust_rows(cost: float, G: NDArray, g: NDArray,
               explicit: Callable[[], tuple[NDArray, NDArray]]) -> tuple[NDArray, NDArray]:
    r"""A residual r̃ (n + 1,) and Jacobian J̃ (n + 1, n) with the normal equations and cost of
    r (M,), J (M, n): from the Gram matrix where J is well conditioned, else from a QR of [J r].

    The upper Cholesky factor R of the (n + 1)-square Gram matrix of [J r],

        RᵀR = [[JᵀJ, Jᵀr], [rᵀJ, ‖r‖²]],   J̃ = R[:, :n],   r̃ = R[:, n],

    is the triangular factor of the QR of [J r] (up to row signs), so J̃ᵀJ̃ = JᵀJ, J̃ᵀr̃ = Jᵀr
    and ‖r̃‖² = ‖r‖²; scipy's ``trf`` step (the SVD of the scaled Jacobian, the predicted and
    actual reductions, the gradient and its tests) depends on r and J only through these, so
    its iterates are those of the full problem (to rounding) at n + 1 rows instead of M.
    The Cholesky factor of the Gram matrix carries the rounding of JᵀJ, ε·κ(J)² relative, into
    the trust-region step; where LAPACK's estimate of κ(JᵀJ) (``dpocon``) exceeds 1/``RCOND_MIN``
    (κ(J) > 10⁴, a step error above 1e-8, the stage tolerance), or the Gram matrix is not
    numerically positive definite, the rows are the triangular factor of the Householder QR
    of [J r] (the same identities, J's own rounding).  The
    compressible M 0.5 rotor's 6-lag motion fit (docs/reference/aerodynamics.md) has κ(J) up
    to 1.7e8 and from the Gram matrix alone one start ends in a minimum 2.9× higher.

    Parameters
    ----------
    cost, G, g
        ‖r‖², JᵀJ, Jᵀr.
    explicit : callable
        ``explicit() -> (r, J)``, the residual (M,) and Jacobian (M, n) themselves.

    Returns
    -------
    r_rows : (n + 1,)
    J_rows : (n + 1, n)
    """
    n = g.size
    A = np.empty((n + 1, n + 1))
    A[:n, :n], A[:n, n], A[n, :n], A[n, n] = G, g, g, cost
    R, info = _POTRF(A, lower=0)
    if info == 0:
        R = np.triu(R)
        rcond, info = _POCON(R[:n, :n], float(np.abs(G).sum(axis=0).max()))
        if info == 0 and rcond >= RCOND_MIN:
            return R[:, n].copy(), R[:, :n].copy()
    r, J = explicit()
    if r.size <= n + 1:
        return r, J
    qr, _, _, _ = _GEQRF(np.column_stack([J, r]))
    R = np.triu(qr[:n + 1])
    return R[:, n].copy(), R[:, :n].copy()


@functools.lru_cache(maxsize=None)
def _pairs(n: int) -> tuple[NDArray, NDArray, NDArray]:
    """``np.triu_indices(n, 1)`` and the row numbers of the pairs (cached, read-only)."""
    i, j = np.triu_indices(n, 1)
    return i, j, np.arange(i.size)


def _penalty(x: NDArray) -> tuple[NDArray, NDArray]:
    """The root-separation penalty ``ROOT_PENALTY·max(0, log MIN_ROOT_RATIO − |x_i − x_j|)`` per
    pair i < j and its Jacobian (n_pairs, n)."""
    i, j, rows = _pairs(x.size)
    diff = x[i] - x[j]
    slack = np.log(MIN_ROOT_RATIO) - np.abs(diff)
    act = slack > 0.0
    pen = ROOT_PENALTY * np.where(act, slack, 0.0)
    g = np.where(act, -ROOT_PENALTY * np.sign(diff), 0.0)
    Jp = np.zeros((i.size, x.size))
    Jp[rows, i] = g
    Jp[rows, j] = -g
    return pen, Jp


def _with_penalty(normal: tuple[float, NDArray, NDArray], pen: NDArray,
                  Jp: NDArray) -> tuple[float, NDArray, NDArray]:
    """The normal-equation form (cost, JᵀJ, Jᵀr) of the residual with the penalty rows ``pen``
    (Jacobian ``Jp``) appended."""
    cost, G, g = normal
    return cost + float(pen @ pen), G + Jp.T @ Jp, g + Jp.T @ pen


def _separated_basis(n: int, split: int) -> NDArray[np.float64]:
    """The map x = M z from the separated coordinates of n sorted log roots, split into a lower
    group 0..split−1 anchored at its lowest root and an upper group split..n−1 anchored at its
    highest: z_l = x_l − x_{l−1} for 0 < l < s (s = split), z_l = x_{l+1} − x_l for s ≤ l < n − 1,
    z_0 = x_0 and z_{n−1} = x_{n−1} (for s = n: z_l = x_l − x_{l−1} up to l = n − 1), so the two
    anchors carry the bounds lo, hi and every other z is the gap of one adjacent pair (the pair
    s − 1, s has none)."""
    M = np.zeros((n, n))
    for l in range(split):
        M[l, :l + 1] = 1.0
    for l in range(split, n):
        M[l, l:n - 1] = -1.0
        M[l, n - 1] = 1.0
    return M


def _active_penalty(x: NDArray, act: NDArray) -> tuple[NDArray, NDArray]:
    """:func:`_penalty` with the pairs ``act`` (a mask over ``np.triu_indices(n, 1)``) taken on
    their active branch ``ROOT_PENALTY·(log MIN_ROOT_RATIO − |x_i − x_j|)`` wherever x lies: the
    same function as :func:`_penalty` where those pairs are within the ratio, but smooth there."""
    pen, Jp = _penalty(x)
    i, j, _ = _pairs(x.size)
    diff = x[i[act]] - x[j[act]]
    pen[act] = ROOT_PENALTY * (np.log(MIN_ROOT_RATIO) - np.abs(diff))
    g = -ROOT_PENALTY * np.sign(diff)
    rows = np.flatnonzero(act)
    Jp[rows] = 0.0
    Jp[rows, i[act]] = g
    Jp[rows, j[act]] = -g
    return pen, Jp


def optimise_common(p: NDArray, Y: NDArray, Q0: NDArray, ctypes: NDArray, sw: NDArray, o: Opts,
                    starts: list, lo: float, hi: float,
                    max_nfev: int | None) -> tuple[NDArray, dict, int, bool]:
    r"""Variable projection over x = log γ (common roots) from each start; the best optimum.

    The objective is that of the penalised problem

        F(x) = ‖r(x)‖² + Σ_{i<j} ρ² max(0, log a − |x_i − x_j|)²,   a = MIN_ROOT_RATIO, ρ = ROOT_PENALTY,

    r the projected residual of :func:`residual_jacobian`, lo ≤ x ≤ hi.  Its minima on the shipped
    models mostly lie on the penalty's kink: two or more roots pressed to the ratio a, inside it
    by only ∂‖r‖²/∂(gap)/(2ρ²) ≈ 1e-9…1e-5.  There a Gauss–Newton model of the hinge is wrong on
    its inactive side, and the trust region crawls along the kink (most of the 45–95 iterations
    of a start).  Each start therefore runs in up to three stages:

    1. *direct*: trust-region reflective on F from the start, until the first iterate at which a
       pair is within the ratio, or within ``CONTACT_MARGIN`` of it (the contact); without a
       contact this is the whole run;
    2. *separated*: from the contact, the sorted roots in the coordinates of
       :func:`_separated_basis` (split at the widest gap), in which every adjacent pair but one
       is held apart by the bound gap ≥ log a and the two outer roots carry lo, hi: the same F
       on that set (the penalty is kept for the one pair and for roots that cross), now smooth
       at the bounds, which the trust region handles exactly.  A free end that leaves [lo, hi]
       moves to the other group (the split shifts); if that fails, F's own run continues from
       the contact;
    3. *polish* of the best optimum (and of any within 1e-6 of its cost; stages 1 and 2 stop
       at the looser ``STAGE_TOL``) to ``FINAL_TOL``: with pairs at the bound, F with those
       pairs held on the penalty's active branch (:func:`_active_penalty`, the same function
       wherever they are within the ratio, but smooth), which converges in a few iterations to
       F's minimum just inside the bound, kept only if the pairs end within the ratio (where it
       equals F) and the cost is no higher, else F's own run continues; without, F's own run
       continued.

    A later start whose iterate comes within ``SAME_BASIN`` (sorted log γ) of an earlier start's
    optimum at a cost no lower is stopped there (``info["starts"][i]["joined"]``): it descends
    into a minimum already found.

    Parameters
    ----------
    p, Y, Q0, ctypes, sw, o
        As :func:`compress_groups`.
    starts : list of (str, ndarray)
        Named starting roots γ.
    lo, hi : float
        Bounds of log γ.
    max_nfev : int or None
        Evaluation limit per start (all stages together; None: scipy's default per stage).

    Returns
    -------
    gamma : ndarray
        The best roots, sorted.
    info : dict
        ``starts`` (per start: roots, F cost, evaluations, status, ``stage`` "direct" or
        "separated", ``joined``), ``nfev``, ``success``.
    nfev : int
        Residual evaluations over all starts.
    success : bool
        Whether the best start converged.
    """
    tried = []
    nfev_total = 0
    groups = compress_groups(p, Y, Q0, ctypes, sw, o)
    prepared = prepare_groups(p, groups, sw)
    found: list[tuple[NDArray, float]] = []          # the starts' optima (sorted log γ, cost)
    n = starts[0][1].size if starts else 0
    c = float(np.log(MIN_ROOT_RATIO))

    def cached(fun):
        memo: dict = {}

        def get(x):
            key = x.tobytes()
            if memo.get("key") != key:
                memo["key"], memo["val"] = key, fun(x)
            return memo["val"]
        return get

    def penalised(x, pen_fn):
        # (‖r‖², JᵀJ, Jᵀr) with the penalty rows, and the explicit (r, J) on demand (trust_rows)
        gam = np.exp(x)
        pen, Jp = pen_fn(x)

        def explicit():
            r, J = residual_jacobian(p, groups, gam, sw)
            return np.concatenate([r, pen]), np.concatenate([J, Jp])
        return _with_penalty(residual_normal(prepared, gam), pen, Jp) + (explicit,)

    def f_direct(x):
        # keep the roots at least a factor MIN_ROOT_RATIO apart: two coalescing roots fit
        # nothing better but come with huge cancelling amplitudes and a nearly defective
        # state matrix (seen on a cascade's gust column: 3.756453 and 3.756466, ±1.8e7)
        return penalised(x, _penalty)

    def f_cost(x):
        return f_direct(x)[0]

    joined: list = [None]
    contact: dict = {"on": False, "x": None, "box": False, "out": None}
    pair_i, pair_j, _ = _pairs(n)

    def watch(x, cost):
        """The callback: stop at the first contact (stage 1) or on joining a found optimum."""
        if contact["on"] and np.any(np.abs(x[pair_i] - x[pair_j]) < c * (1.0 + CONTACT_MARGIN)):
            contact["x"] = x.copy()
            raise StopIteration
        if contact["box"] and (np.any(x < lo - 1e-12) or np.any(x > hi + 1e-12)):
            contact["out"] = x.copy()                # a free end of the separated stage left [lo, hi]
            raise StopIteration
        xs = np.sort(x)
        for i, (xf, cf) in enumerate(found):
            if np.max(np.abs(xs - xf)) <= SAME_BASIN and cost >= cf:
                joined[0] = i
                raise StopIteration

    def lsq(fun, x0, lb, ub, nfev, to_x=None, join=True, tol=FINAL_TOL):
        get = cached(lambda x: trust_rows(*fun(x)))    # n + 1 rows with the same normal equations
        kw = {}
        if _HAS_CALLBACK and join:
            kw["callback"] = lambda intermediate_result: watch(
                intermediate_result.x if to_x is None else to_x(intermediate_result.x),
                2.0 * float(intermediate_result.cost))
        return optimize.least_squares(lambda x: get(x)[0], x0, jac=lambda x: get(x)[1],
                                      bounds=(lb, ub), method="trf", x_scale=1.0, max_nfev=nfev,
                                      xtol=tol[0], ftol=tol[1], gtol=tol[2], **kw)

    def left(nfev):
        return None if max_nfev is None else max(1, int(max_nfev) - nfev)

    def separated(x0, budget, split):
        xs = np.sort(x0)
        M = _separated_basis(n, split)

        def fun(z):
            # the penalty of F (zero for the pairs a gap bound holds apart; it keeps the one
            # pair between the two groups, and any roots that cross, apart as in F)
            cost, G, g, explicit = f_direct(M @ z)

            def explicit_z():
                r, J = explicit()
                return r, J @ M
            return cost, M.T @ G @ M, M.T @ g, explicit_z
        z0 = np.linalg.solve(M, xs)
        gaps = np.ones(n, bool)                      # which z are gaps (the rest: x_0, x_{n-1})
        gaps[0] = False
        if split < n:
            gaps[n - 1] = False
        z0[gaps] = np.maximum(z0[gaps], c * (1 + 1e-9))
        lb = np.where(gaps, c, lo)
        ub = np.where(gaps, np.inf, hi)
        res = lsq(fun, z0, lb, ub, budget, to_x=lambda z: M @ z, tol=STAGE_TOL)
        return res, M @ res.x

    runs = []                                        # indices into tried of the starts not joined
    for name, g0 in starts:
        x0 = np.clip(np.log(g0), lo + 1e-9, hi - 1e-9)
        joined[0] = None
        contact.update(on=_HAS_CALLBACK, x=None)
        res = lsq(f_direct, x0, np.full(n, lo), np.full(n, hi), max_nfev, tol=STAGE_TOL)  # to a contact
        contact["on"] = False
        stage, x, spent = "direct", res.x, int(res.nfev)
        if contact["x"] is not None:
            xc = np.sort(contact["x"])
            split = int(np.argmax(np.diff(xc))) + 1
            ok = False
            contact["box"] = True
            for _ in range(n):   # a group's free end left [lo, hi]: move it to the other group
                contact["out"] = None
                res_s, xs = separated(xc, left(spent), split)
                spent += int(res_s.nfev)
                out = contact["out"]
                ok = out is None and (joined[0] is not None or
                                      bool(np.all((xs >= lo - 1e-12) & (xs <= hi + 1e-12))))
                if ok:
                    break
                out = xs if out is None else out
                split += -1 if np.any(out > hi + 1e-12) else 1   # rose past hi: one root fewer below
                xc = np.sort(np.clip(out, lo, hi))
                if not 0 < split < n or max_nfev is not None and spent >= max_nfev:
                    break
            contact["box"] = False
            if ok:
                stage, res, x = "separated", res_s, xs
            else:                                    # F itself, from the contact
                joined[0] = None
                res = lsq(f_direct, contact["x"], np.full(n, lo), np.full(n, hi), left(spent),
                          tol=STAGE_TOL)
                spent += int(res.nfev)
                x = res.x
        nfev_total += spent
        cost = f_cost(np.clip(x, lo, hi))
        tried.append({"start": name, "gamma0": np.asarray(g0).tolist(), "gamma": np.exp(x).tolist(),
                      "cost": cost, "nfev": spent, "status": int(res.status),
                      "message": res.message, "stage": stage, "joined": joined[0]})
        if joined[0] is not None:
            continue
        if res.status > 0:
            found.append((np.sort(x), cost))
        runs.append(len(tried) - 1)

    best_cost = min(tried[i]["cost"] for i in runs)
    for i in runs:
        t = tried[i]
        if t["cost"] > best_cost * (1 + 1e-6):
            continue
        x = np.clip(np.log(np.asarray(t["gamma"])), lo, hi)
        budget = left(t["nfev"])
        act = np.abs(x[pair_i] - x[pair_j]) - c <= 1e-6 * c
        if not act.any():        # no pair at the bound: F's own run, to the full tolerance
            res = lsq(f_direct, x, np.full(n, lo), np.full(n, hi), budget, join=False)
            nfev_total += res.nfev
            cost = f_cost(res.x)
            if cost <= t["cost"]:
                t.update(gamma=np.exp(res.x).tolist(), cost=cost,
                         status=int(res.status) if t["status"] > 0 else t["status"])
            t.update(nfev=t["nfev"] + int(res.nfev))
            continue

        def f_act(y, act=act):
            return penalised(y, lambda y: _active_penalty(y, act))
        res = lsq(f_act, x, np.full(n, lo), np.full(n, hi), budget, join=False)
        y = res.x
        if np.any(np.abs(y[pair_i] - y[pair_j])[act] > c):   # left the active branch: not F there
            res2 = lsq(f_direct, y, np.full(n, lo), np.full(n, hi), budget, join=False)
            res2.nfev += res.nfev
            res, y = res2, res2.x
        nfev_total += res.nfev
        cost = f_cost(y)
        if cost <= t["cost"]:
            t.update(gamma=np.exp(y).tolist(), cost=cost, nfev=t["nfev"] + int(res.nfev),
                     status=int(res.status) if t["status"] > 0 else t["status"])
        else:
            t.update(nfev=t["nfev"] + int(res.nfev))
    best_i = min(runs, key=lambda i: tried[i]["cost"])
    best = tried[best_i]
    return (np.sort(np.asarray(best["gamma"])), {"starts": tried, "nfev": nfev_total,
                                                 "success": best["status"] > 0},
            nfev_total, best["status"] > 0)
