"""Exact removal of unobserved state combinations before the march's eigen-decomposition.

A rotor's lag states of one real root (the Roger families) evolve among themselves as
ẋ_S = λx_S + (inputs from the structure): A[S, S] = λI exactly.  The rest of the system and
the outputs read them only through M = [A[~S, S]; C[:, S]].  Every combination y = Nᵀx_S with
N in the null space of M is then unobserved: with x = T x_r + N y, [T N] orthogonal and T
the identity outside S,

    Tᵀ A N = λ Tᵀ N = 0,        C N = 0,

so x_r obeys ẋ_r = (TᵀAT) x_r + TᵀB u, y = (CT) x_r + Du exactly, whatever y does.  Each
real root's lag states (one per blade and input column) shrink to the combinations the
forces and outputs see, and the eigen-decomposition (the set-up's cost) works on fewer
states.  Only for outputs: the states themselves need every combination.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import linalg

__all__ = ["basis_matrix", "lag_groups", "observed_basis", "observed_blocks", "project_blocks",
           "times_basis"]

#: the outputs' rows of a group count as inside the row space the forces give when their part
#: outside it is below this fraction of their norm (measured ≤ 5e-13 on the 36-blade rotor's lift
#: and moment, which read the lags through the same forces; what is dropped then reaches the
#: outputs at most at this fraction of the group's own contribution)
ROW_RTOL = 1e-11


def lag_groups(A: NDArray, min_group: int = 2) -> list:
    """The groups S of states with A[S, S] = λI whose readers A[~S, S] see fewer combinations
    than |S|, each with an orthonormal basis P of the combinations they see (the row space of
    A[~S, S]): a list of (S, P).  Depends on A only, so one call serves every output set."""
    n = A.shape[0]
    if n < 2:
        return []
    d = np.diag(A)
    out = []
    _, inv, counts = np.unique(d, return_inverse=True, return_counts=True)
    for v in np.flatnonzero(counts >= min_group):
        S = np.flatnonzero(inv == v)
        AS = A.take(S, axis=1)
        sub = AS[S]
        if np.count_nonzero(sub) != np.count_nonzero(np.diagonal(sub)):
            continue
        rest = np.ones(n, dtype=bool)
        rest[S] = False
        P = _row_space(AS[rest])
        if P is not None and P.shape[1] < S.size:  # a full row space stays full with the outputs
            out.append((S, P))
    return out


def observed_basis(A: NDArray, C: NDArray, groups: list | None = None) -> NDArray | None:
    """An orthonormal basis T (n × n_r) of the state combinations that can reach the outputs
    through the groups of states with A[S, S] = λI (module docstring), or None if no group
    has unobserved combinations.

    Parameters
    ----------
    A : ndarray (n, n)
    C : ndarray (p, n)
        The rows of the outputs wanted.
    groups : list, optional
        :func:`lag_groups` of A, if already computed.

    Returns
    -------
    ndarray (n, n_r) or None
        x = T x_r for every observed quantity; T is the identity outside the groups.
    """
    blocks = observed_blocks(A, C, groups)
    return None if blocks is None else basis_matrix(A.shape[0], blocks)


def observed_blocks(A: NDArray, C: NDArray, groups: list | None = None) -> list | None:
    """The groups with unobserved combinations and the bases of what is observed, [(S, P)]
    (:func:`observed_basis`'s T in pieces: T = I outside the S, P on each S), or None.

    Parameters
    ----------
    A : ndarray (n, n)
    C : ndarray (p, n)
        The rows of the outputs wanted.
    groups : list, optional
        :func:`lag_groups` of A, if already computed.

    Returns
    -------
    list of (ndarray of int, ndarray) or None
    """
    n = A.shape[0]
    blocks = []
    for S, P in (lag_groups(A) if groups is None else groups):
        # the basis from A alone when the outputs read nothing else (the usual case: lift and
        # moment read the lags as the forces do), so that every output set shares it (and the
        # eigen-decomposition, cached by the reduced matrix)
        CS = C[:, S]
        if np.linalg.norm(CS - (CS @ P) @ P.T) > ROW_RTOL * max(np.linalg.norm(CS), 1e-300):
            rest = np.ones(n, dtype=bool)
            rest[S] = False
            P = _row_space(np.vstack([A[rest][:, S], CS]))
            if P.shape[1] >= S.size:
                continue
        blocks.append((S, P))  # the observed combinations: the row space of [A[~S, S]; C[:, S]]
    return blocks or None


def _others(n: int, blocks: list) -> NDArray:
    done = np.zeros(n, dtype=bool)
    for S, _ in blocks:
        done[S] = True
    return np.flatnonzero(~done)


def basis_matrix(n: int, blocks: list) -> NDArray:
    """T (n × n_r) of :func:`observed_blocks`' pieces: the identity on the states outside the
    groups (first, in order), then each group's P on its states.

    Parameters
    ----------
    n : int
        The number of states.
    blocks : list of (S, P)

    Returns
    -------
    ndarray (n, n_r)
    """
    others = _others(n, blocks)
    n_r = others.size + sum(P.shape[1] for _, P in blocks)
    T = np.zeros((n, n_r))
    T[others, np.arange(others.size)] = 1.0
    c = others.size
    for S, P in blocks:
        T[np.ix_(S, np.arange(c, c + P.shape[1]))] = P
        c += P.shape[1]
    return T


def times_basis(M: NDArray, blocks: list) -> NDArray:
    """M T for T = :func:`basis_matrix` of ``blocks``: the identity columns are copies, each
    group's columns M[:, S] P a small product.

    Parameters
    ----------
    M : ndarray (k, n)
    blocks : list of (S, P)

    Returns
    -------
    ndarray (k, n_r)
    """
    others = _others(M.shape[1], blocks)
    n_r = others.size + sum(P.shape[1] for _, P in blocks)
    out = np.empty((M.shape[0], n_r))
    out[:, :others.size] = M.take(others, axis=1)
    c = others.size
    for S, P in blocks:
        out[:, c:c + P.shape[1]] = M.take(S, axis=1) @ P
        c += P.shape[1]
    return out


def project_blocks(A: NDArray, B: NDArray, blocks: list) -> tuple[NDArray, NDArray]:
    """TᵀAT and TᵀB for T = :func:`basis_matrix` of ``blocks``, group by group, without
    forming T: AT by :func:`times_basis`, then its rows: copies for
    the identity part, Pᵀ(AT)[S] for each group.

    Parameters
    ----------
    A : ndarray (n, n)
    B : ndarray (n, m)
    blocks : list of (S, P)

    Returns
    -------
    (ndarray (n_r, n_r), ndarray (n_r, m))
    """
    AT = times_basis(A, blocks)
    others = _others(A.shape[0], blocks)
    B = np.asarray(B)
    out = np.empty((AT.shape[1], AT.shape[1]))
    Bt = np.empty((AT.shape[1],) + B.shape[1:])
    out[:others.size] = AT[others]
    Bt[:others.size] = B[others]
    c = others.size
    for S, P in blocks:
        out[c:c + P.shape[1]] = P.T @ AT[S]
        Bt[c:c + P.shape[1]] = P.T @ B[S]
        c += P.shape[1]
    return out, Bt


def _row_space(M: NDArray) -> NDArray | None:
    """An orthonormal basis (columns) of the row space of M (numerical rank as numpy's
    ``matrix_rank``: singular values above σ_max·max(shape)·ε), None for an empty M.

    Taken of M's nonzero rows only (the same singular values and row space: a zero row adds
    nothing), with the tolerance of M's full shape; a rotor's lag group is read by 72 of 360
    rows on the 36-blade benchmark.  The rank from the singular values alone; the basis from a
    column-pivoted QR of Mᵀ (half an SVD's cost), accepted when what it leaves out of M is
    within the SVD's own bound √(min shape)·tol (measured 7e-16 of ‖M‖ against 2e-15 for the
    SVD's basis on the benchmark's groups), else the right singular vectors.  A full rank
    returns the identity (any basis of the whole space)."""
    if M.size == 0:
        return None
    rows = np.flatnonzero(np.any(M != 0, axis=1))
    if rows.size == 0:
        return np.zeros((M.shape[1], 0))
    Mr = M[rows]
    s = np.linalg.svd(Mr, compute_uv=False)
    tol = s[0] * max(M.shape) * np.finfo(float).eps if s.size else 0.0
    r = int(np.sum(s > tol))
    if r == M.shape[1]:
        return np.eye(r)
    if r == 0:
        return np.zeros((M.shape[1], 0))
    P = linalg.qr(Mr.T, mode="economic", pivoting=True, check_finite=False)[0][:, :r]
    if np.linalg.norm(Mr - (Mr @ P) @ P.T) <= np.sqrt(min(Mr.shape)) * tol:
        return np.ascontiguousarray(P)
    return np.linalg.svd(Mr, full_matrices=False)[2][:r].T
