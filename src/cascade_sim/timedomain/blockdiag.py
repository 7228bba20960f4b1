"""Real block-diagonal forms A = W diag(A_1, …, A_p) W⁻¹ for the exact march, and the
block scan r_{k+1} = Φ r_k + w_k they make cheap.

Two forms, one data structure (:class:`BlockForm`):

- **modal** (``"modal"``): the eigenvector basis in real form.  A real eigenvalue λ
  gives a 1×1 block [λ]; a complex pair σ ± jω (eigenvector v, left row u of V⁻¹)
  gives the 2×2 block [[σ, -ω], [ω, σ]] in the coordinates (p, q) = (Re ux, Im ux),
  x = Σ 2(Re v·p - Im v·q) = W r.  Only W⁻¹B and W⁻¹x₀ are needed: they are real LU solves
  with W (the complex V is formed only to repair a cluster), and the LU gives the condition
  estimate (LAPACK ``dgecon``; cond₁(W) is within a factor 2 of cond₁(V)) for free.  The exact
  ZOH/FOH step of a 2×2 block is the rotation-scaling e^{σΔ}[[cos ωΔ, -sin ωΔ], [sin ωΔ,
  cos ωΔ]] (and its integrals, :func:`step_factors`).  An exactly repeated semisimple
  eigenvalue (the complex-pole realisation's padding pole, repeated ~N·padding times) gets
  an orthonormal basis of its eigenspace (:func:`_repair_clusters`); a defective one is left,
  named in ``reason``, and the caller takes the Schur form.
- **Schur** (``"schur"``): when V is ill-conditioned (a nearly defective A), the real
  Schur form T = QᵀAQ is block-diagonalised by the method of Bavely & Stewart (1979,
  "An algorithm for computing reducing subspaces by block diagonalization", SIAM J.
  Numer. Anal. 16, 359-367): starting from the leading diagonal block, solve the
  Sylvester equation T₁₁X - XT₂₂ = -T₁₂ that decouples the cluster from the rest; if
  ‖X‖ exceeds a bound the cluster is enlarged by the eigenvalue nearest to it (moved
  next to it by ``trexc``) and the solve repeated.  The basis W = Q·S₁·S₂⋯ with
  S_i = [[I, X_i], [0, I]] has a condition bounded through the ‖X_i‖; clusters of
  nearly coalescing eigenvalues become small dense blocks.

From a zero start, the blocks of one repeated eigenvalue are rotated so that the inputs reach
as few as possible (:func:`rotate_groups`) and the blocks no input reaches are not marched
(:func:`reached_blocks`).  Either way a step costs Σ b_j² multiply-adds (b_j the block sizes): for the modal
form 1×1 and 2×2 blocks only, i.e. 2n for n real states, half the cost of complex
storage.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy import linalg
from scipy.linalg import lapack

from ..discrete import phi_factors


@dataclass
class BlockForm:
    """A = W diag(blocks) W⁻¹ (real).

    Attributes
    ----------
    kind : "modal" or "schur"
    off : ndarray of int (p+1,)
        Block j holds coordinates off[j]:off[j+1].
    blocks : list of ndarray (b_j, b_j)
    W : ndarray (n, n)
        The basis (x = W r).
    lam : ndarray of complex (p,), modal form only
        Each block's eigenvalue (the one with Im ≥ 0 for a pair).
    condition : float
        Estimate of the 1-norm condition number of the basis.
    reason : str
        Modal form only: why its basis may be unusable (a defective repeated eigenvalue,
        a singular basis), empty when it is fine.
    """

    kind: str
    off: NDArray[np.intp]
    blocks: list
    W: NDArray[np.float64]
    condition: float
    lam: NDArray[np.complex128] | None = None
    _solve: object = field(default=None, repr=False)
    reason: str = ""

    def coords(self, M: NDArray) -> NDArray:
        """W⁻¹M (n × k) without forming W⁻¹."""
        return self._solve(np.asarray(M, dtype=float))

    @property
    def sizes(self) -> NDArray[np.intp]:
        return np.diff(self.off)


def modal_form(A: NDArray) -> BlockForm:
    """The real eigenvector form of A (module docstring).

    Parameters
    ----------
    A : ndarray (n, n)

    Returns
    -------
    BlockForm
        ``condition`` is the LU-based estimate of cond₁(W) (``inf`` if W is singular);
        ``reason`` says why the basis may be unusable (empty when it is fine).

    Notes
    -----
    LAPACK's eigenvectors of an exactly repeated eigenvalue are computed one by one by
    back-substitution and come out nearly parallel (cond(V) ~ 1/ε) even when the
    eigenvalue is semisimple and a perfect basis of its eigenspace exists — e.g. the
    padding poles of the complex-pole realisation (:mod:`cascade_sim.rfa.poles`), one
    value repeated N·(padding) times.  Such clusters are repaired
    (:func:`_repair_clusters`): their eigenspace is found by inverse subspace iteration
    and used when A acts on it as μI to rounding.  A defective or non-normal cluster (a
    Jordan-like pair) is left as LAPACK gives it: its condition stays large and the caller
    takes the Schur form, the reason recorded.
    """
    n = A.shape[0]
    a, vr = _eig_real(A)
    # LAPACK's real packing: a pair's columns j, j+1 hold Re v, Im v (v for the +Im eigenvalue,
    # first); the complex vectors are formed only to repair a cluster of repeated eigenvalues
    reason = ""
    if _has_cluster(a, A):
        V = _complex_vectors(a, vr)
        reason = _repair_clusters(A, a, V)
        re_v, im_v = V.real, V.imag
    else:
        re_v = vr
        im_v = np.zeros_like(vr)
        pair = np.flatnonzero(a.imag > 0)
        im_v[:, pair] = vr[:, pair + 1]
    # one of each conjugate pair: LAPACK returns pairs adjacent, +Im first
    cplx = a.imag != 0
    keep = np.flatnonzero(~cplx | (a.imag > 0))
    sizes = np.where(cplx[keep], 2, 1)
    off = np.concatenate([[0], np.cumsum(sizes)]).astype(np.intp)
    if off[-1] != n:  # an unpaired complex eigenvalue (cannot happen for a real A)
        return BlockForm("modal", off, [], np.zeros((n, n)), np.inf)
    W = np.empty((n, n))
    two = sizes == 2
    W[:, off[:-1]] = np.where(two, 2.0, 1.0) * re_v[:, keep]
    W[:, off[:-1][two] + 1] = -2.0 * im_v[:, keep[two]]
    lam = a[keep]
    blocks = _modal_blocks(lam, sizes)
    # x = V z with z = (p + jq, p - jq) per pair is x = W r, r = (p, q): the coordinates are a
    # real solve with W (one real LU), and cond₁(W) is within a factor 2 of cond₁(V)
    # (W = V·S, S = [[1, j], [1, -j]] per pair: ‖S‖₁ = 2, ‖S⁻¹‖₁ = 1)
    lu = linalg.lu_factor(W, check_finite=False)
    rc, info = lapack.dgecon(lu[0], np.max(np.sum(np.abs(W), axis=0)) if n else 0.0, norm="1")
    cond = 1.0 / rc if (info == 0 and rc > 0 and np.all(np.isfinite(lu[0]))) else np.inf

    def solve(M):
        return linalg.lu_solve(lu, M, check_finite=False)

    if not cond < np.inf and not reason:
        reason = "the eigenvector basis is singular"
    return BlockForm("modal", off, blocks, W, float(cond), lam, solve, reason)


def _eig_real(A: NDArray) -> tuple[NDArray, NDArray]:
    """Eigenvalues (complex) and LAPACK's real-packed right eigenvectors of a real A (``dgeev``
    with its optimal workspace, as ``scipy.linalg.eig`` calls it, without forming the complex
    vectors)."""
    n = A.shape[0]
    lwork = int(lapack.dgeev_lwork(n, compute_vl=0, compute_vr=1)[0])
    wr, wi, _, vr, info = lapack.dgeev(A, compute_vl=0, compute_vr=1, lwork=max(lwork, 4 * n, 1))
    if info != 0:
        return np.full(n, np.nan + 0j), np.full((n, n), np.nan)
    return wr + 1j * wi, vr


def _complex_vectors(a: NDArray, vr: NDArray) -> NDArray:
    """The complex eigenvectors from LAPACK's real packing (v = vr_j + i·vr_{j+1}, v̄ next)."""
    V = vr.astype(complex)
    pair = np.flatnonzero(a.imag > 0)
    V[:, pair] = vr[:, pair] + 1j * vr[:, pair + 1]
    V[:, pair + 1] = np.conj(V[:, pair])
    return V


def _has_cluster(a: NDArray, A: NDArray) -> bool:
    """True if :func:`_repair_clusters` has a cluster of two or more eigenvalues to look at."""
    if a.size < 2:
        return False
    normA = float(np.linalg.norm(A))
    eps = np.finfo(float).eps
    return any(len(c) > 1 for c in _clusters(a, lambda mu: CLUSTER_RTOL * abs(mu) + 1e3 * eps * normA))


def _clusters(a: NDArray, tol_of) -> list:
    """Groups of indices of ``a`` within ``tol_of(a_i)`` of a first member a_i (a sweep over
    the spectrum sorted by real part: only neighbours within tol in real part are compared)."""
    order = np.argsort(a.real, kind="stable")
    re = a.real[order]
    # the usual case first, vectorised: no eigenvalue within tol of the one before it in the
    # sweep (only neighbours within tol in real part are candidates): every group is single
    t_all = np.asarray(tol_of(a[order]), dtype=float) * np.ones(a.size)
    hi_all = np.searchsorted(re, re + t_all, side="right")
    width = hi_all - np.arange(a.size)
    if a.size and width.max() <= 16:
        pos = np.arange(a.size)
        near = np.zeros(a.size, dtype=bool)
        for d in range(1, int(width.max())):
            q = np.minimum(pos + d, a.size - 1)
            near |= (d < width) & (np.abs(a[order[q]] - a[order]) <= t_all)
        if not near.any():
            return [[int(i)] for i in order]
    done = np.zeros(a.size, dtype=bool)
    out = []
    for p, i in enumerate(order):
        if done[i]:
            continue
        t = tol_of(a[i])
        hi = np.searchsorted(re, re[p] + t, side="right")
        cand = order[p:hi]
        cand = cand[~done[cand] & (np.abs(a[cand] - a[i]) <= t)]
        done[cand] = True
        out.append(list(cand))
    return out


#: a cluster whose LAPACK eigenvectors (unit columns) have σ_min/σ_max above this is left alone
CLUSTER_INDEPENDENT = 1e-6
#: eigenvalues closer than this (relative to their size, plus a multiple of ε‖A‖) form a cluster
CLUSTER_RTOL = 1e-10


def _repair_clusters(A: NDArray, a: NDArray, V: NDArray) -> str:
    """Replace, in place, the eigenvectors of each cluster of (nearly) equal eigenvalues whose
    LAPACK vectors are nearly dependent (σ_min/σ_max < :data:`CLUSTER_INDEPENDENT`) by an
    orthonormal basis of its eigenspace when A acts on that space as a multiple of the
    identity (a semisimple repeated eigenvalue); returns a reason naming the first cluster
    that is not (defective or non-normal: its vectors are left as they are), else "".

    For a cluster of m eigenvalues around μ: Q = orth((A - μ'I)⁻ᵏ Y), a few steps of inverse
    subspace iteration from random Y with μ' = μ·(1 + 1e-7) (convergence factor per step:
    the shift over the distance to the nearest eigenvalue outside the cluster).  Accepted
    when ‖AQ - μQ‖_F ≤ tol, tol = 1e-10·|μ| + 10³·ε·‖A‖_F; then AQ = μQ to rounding, so Q's
    columns are eigenvectors and the eigenvalues are set to μ.  A complex cluster's
    conjugate partner gets the conjugate basis.  Cost: one LU of A - μ'I per cluster.
    """
    n = a.size
    if n < 2:
        return ""
    normA = float(np.linalg.norm(A))
    eps = np.finfo(float).eps
    tol_of = lambda mu: CLUSTER_RTOL * abs(mu) + 1e3 * eps * normA  # noqa: E731
    clusters = _clusters(a, tol_of)
    rng = np.random.default_rng(0)
    reason = ""
    for c in clusters:
        m = len(c)
        if m < 2:
            continue
        c = np.asarray(c)
        mu = complex(np.mean(a[c]))
        tol = tol_of(mu)
        real = abs(mu.imag) <= tol
        if not real and not np.all(a[c].imag > 0):
            continue  # the -Im partner cluster: handled with its +Im one
        sv = np.linalg.svd(V[:, c], compute_uv=False)
        if sv[-1] >= CLUSTER_INDEPENDENT * sv[0]:
            continue  # LAPACK's vectors span the cluster well already (Roger lag roots shared by blades)
        mu = mu.real if real else mu
        dtype = float if real else complex
        M = A.astype(dtype) - (mu * (1 + 1e-7) + 1e-7 * tol) * np.eye(n, dtype=dtype)
        lu = linalg.lu_factor(M, check_finite=False)
        Q = rng.standard_normal((n, m)).astype(dtype)
        ok = False
        for _ in range(4):
            Q = np.linalg.qr(linalg.lu_solve(lu, Q, check_finite=False))[0]
            res = np.linalg.norm(A @ Q - mu * Q)
            if np.isfinite(res) and res <= tol:
                ok = True
                break
        if not ok:
            reason = reason or (f"the eigenvalue {mu:.6g} is repeated {m} times and not semisimple "
                                "(defective or nearly so): no well-conditioned eigenvector basis")
            continue
        if real:
            a[c] = mu
            V[:, c] = Q
        else:
            a[c] = mu
            V[:, c] = Q
            partner = c + 1  # LAPACK returns conjugate pairs adjacent, +Im first
            if np.any(partner >= n) or np.max(np.abs(a[partner] - np.conj(mu))) > tol:
                reason = reason or f"the conjugate partners of the repeated eigenvalue {mu:.6g} are not adjacent"
                continue
            a[partner] = np.conj(mu)
            V[:, partner] = np.conj(Q)
    return reason


def schur_form(A: NDArray, bound: float = 100.0, max_block: int = 64, sub_condition: float = 1e3) -> BlockForm:
    """Block-diagonal form of A from its real Schur form (Bavely-Stewart, module docstring).

    Parameters
    ----------
    bound : float
        Largest accepted max-abs entry of a decoupling solution X (the basis condition
        grows with it).
    max_block : int
        Largest cluster; beyond it the cluster is accepted whatever ‖X‖ (still exact
        as a similarity, only the basis is less well conditioned).
    sub_condition : float
        A cluster whose own eigenvector basis is conditioned better than this is
        diagonalised (exactly repeated semisimple eigenvalues, e.g. the identical lag
        roots of every blade, end in one cluster but need no dense block).
    """
    n = A.shape[0]
    # balance first (as LAPACK's eig does): rotor states mix metres, radians and lag units
    Ab, Dbal = linalg.matrix_balance(A, permute=False)
    T, Q = linalg.schur(Ab, output="real")
    T = np.asfortranarray(T)
    W = np.asfortranarray(Q)
    off = [0]
    i = 0
    while i < n:
        c1 = i + _bsize(T, i)
        while c1 < n:
            X, ok = _decouple(T, i, c1)
            if ok and (np.max(np.abs(X)) <= bound or c1 - i >= max_block):
                break
            if c1 - i >= max_block:  # no accurate decoupling at all: one dense block for the rest (exact)
                c1 = n
                break
            # bring the remaining eigenvalue(s) nearest to the cluster next to it and enlarge the
            # cluster (all equally near ones at once: exactly repeated eigenvalues join together)
            starts, ev = _block_eigs(T, c1)
            cl = linalg.eigvals(T[i:c1, i:c1])
            d = np.min(np.abs(ev[:, None] - cl[None, :]), axis=1)
            tol = d.min() * (1 + 1e-6) + 1e-12 * max(1.0, np.max(np.abs(cl)))
            grown = False
            for pos in sorted(int(p) for p in starts[d <= tol]):
                if c1 - i >= max_block:
                    break
                if pos != c1:
                    T2, W2, info = lapack.dtrexc(T, W, pos + 1, c1 + 1)
                    if info != 0:  # the swap would be ill-conditioned: leave the order
                        break
                    T, W = np.asfortranarray(T2), np.asfortranarray(W2)
                c1 += _bsize(T, c1)
                grown = True
            if not grown:
                c1 += _bsize(T, c1)  # take the adjacent block
        if c1 < n:
            X, _ = _decouple(T, i, c1)
            T[i:c1, c1:] = 0.0
            W[:, c1:] += W[:, i:c1] @ X  # W ← W S, S = [[I, X], [0, I]]
        off.append(c1)
        i = c1
    # a cluster with a well-conditioned eigenbasis of its own (a semisimple repeated eigenvalue)
    # is diagonalised in place: its 1×1/2×2 modal blocks replace it
    blocks, new_off = [], [0]
    for j in range(len(off) - 1):
        a, b = off[j], off[j + 1]
        Tj = np.array(T[a:b, a:b])
        if b - a > 2:
            sub = modal_form(Tj)
            if sub.condition <= sub_condition:
                W[:, a:b] = W[:, a:b] @ sub.W
                blocks += sub.blocks
                new_off += list(a + sub.off[1:])
                continue
        blocks.append(Tj)
        new_off.append(b)
    off = np.asarray(new_off, dtype=np.intp)
    W = np.ascontiguousarray(Dbal @ W)  # A = D Ab D⁻¹
    lu = linalg.lu_factor(W, check_finite=False)
    rc, info = lapack.dgecon(lu[0], np.max(np.sum(np.abs(W), axis=0)) if n else 0.0, norm="1")
    cond = 1.0 / rc if (info == 0 and rc > 0) else np.inf
    return BlockForm("schur", off, blocks, W, float(cond), None,
                     lambda M: linalg.lu_solve(lu, M, check_finite=False))


def _block_eigs(T: NDArray, start: int) -> tuple[NDArray, NDArray]:
    """First rows of the diagonal blocks of the quasi-triangular T from row ``start`` on, and
    one eigenvalue of each (the +Im one of a 2×2 block)."""
    n = T.shape[0]
    is2 = np.zeros(n, dtype=bool)  # row j starts a 2×2 block (nonzero subdiagonal below it)
    is2[:-1] = np.diagonal(T, -1) != 0.0
    rows = np.arange(start, n)
    first = np.ones(rows.size, dtype=bool)
    first[1:] = ~is2[rows[:-1]]  # the second row of a 2×2 block starts nothing
    starts = rows[first]
    ev = T[starts, starts].astype(complex)
    two = is2[starts]
    s2 = starts[two]
    if s2.size:
        p, q = T[s2, s2], T[s2 + 1, s2 + 1]
        disc = ((p - q) / 2) ** 2 + T[s2, s2 + 1] * T[s2 + 1, s2]
        ev[two] = (p + q) / 2 + np.sqrt(disc.astype(complex))
    return starts, ev


def _bsize(T: NDArray, i: int) -> int:
    return 2 if i + 1 < T.shape[0] and T[i + 1, i] != 0.0 else 1


def _decouple(T: NDArray, c0: int, c1: int) -> tuple[NDArray, bool]:
    """X with T₁₁X - XT₂₂ = -T₁₂ for the cluster c0:c1 against c1: (LAPACK trsyl)."""
    X, scale, info = lapack.dtrsyl(T[c0:c1, c0:c1], T[c1:, c1:], -T[c0:c1, c1:], isgn=-1)
    ok = info == 0 and scale == 1.0 and np.all(np.isfinite(X))
    return X, bool(ok)


# ============================================================================ reachable blocks
#: a block whose input coupling, weighted by how long it remembers, is below this fraction of
#: the largest block's is unreachable to rounding (the padding poles of the complex-pole
#: realisation: ~1e-19 against 1e-6 for the weakest physical mode of fan14)
REACH_RTOL = 1e-13


def reached_blocks(form: BlockForm, Bt: NDArray, dt: float) -> NDArray[np.intp]:
    """The blocks of a modal form that the inputs reach, from a zero initial state.

    Parameters
    ----------
    form : BlockForm
    Bt : ndarray (n, m)
        W⁻¹B, the input matrix in the form's coordinates.
    dt : float
        The step; a block's memory is capped at 10⁶ steps.

    Returns
    -------
    ndarray of int
        Indices of the blocks kept: all of them for a Schur form; for a modal form those with
        g_j ≥ REACH_RTOL·max g, g_j = ‖(W⁻¹B)_j‖·‖W_j‖ / max(|Re λ_j|, 10⁻⁶/Δt), a bound on
        the block's share of the state response x = Σ_j W_j r_j (r_j ≤ ‖(W⁻¹B)_j u‖/|Re λ_j|
        for a bounded input).  A dropped block stays zero to rounding: exact, not a truncation.
    """
    p = form.sizes.size
    if form.kind != "modal" or p == 0 or Bt.shape[1] == 0:
        return np.arange(p)
    rows = np.linalg.norm(Bt, axis=1) * np.linalg.norm(form.W, axis=0)
    g = np.add.reduceat(rows, form.off[:-1]) / np.maximum(np.abs(form.lam.real), 1e-6 / dt)
    top = np.max(g)
    if not (np.isfinite(top) and top > 0):
        return np.arange(p)
    return np.flatnonzero(g >= REACH_RTOL * top)


#: modal blocks whose eigenvalues differ by less than this times |Re λ| are one eigenvalue for
#: :func:`rotate_groups` (the response of e^{λt} changes by at most |Δλ|·max t e^{Re λ t} =
#: |Δλ|/(e|Re λ|), i.e. < 4e-12 relative)
GROUP_RTOL = 1e-11


def rotate_groups(form: BlockForm, Bt: NDArray) -> tuple[BlockForm, NDArray]:
    """The modal form with each group of blocks sharing one eigenvalue rotated so that the
    inputs reach as few of them as possible; returns the new form and W⁻¹B in it.

    A group of g blocks with the same eigenvalue μ evolves as ż = μz in complex coordinates
    z (z = p + jq for a 2×2 block (p, q), z = r for a 1×1), so any unitary change z = Uz'
    commutes with it.  With U from the SVD of the group's input rows Z = USVᴴ, the new rows
    are SVᴴ: at most rank(Z) ≤ (active inputs) of them are nonzero, and the others, no input
    reaching them, are dropped by :func:`reached_blocks` (from a zero start).  The basis
    columns become VU (x = 2 Re(v z) for a pair, x = w r for a real mode), the eigenvalues
    the group's mean (within :data:`GROUP_RTOL`·|Re λ|).  A Schur form is returned as is.
    The new form has no ``coords``: it serves a zero initial state only.
    """
    if form.kind != "modal" or form.sizes.size < 2:
        return form, Bt
    W = form.W.copy()
    Bt = Bt.copy()
    lam = form.lam.copy()
    sizes = form.sizes
    starts = form.off[:-1]
    for b in (1, 2):
        jdx = np.flatnonzero(sizes == b)
        if jdx.size < 2:
            continue
        tiny = 1e3 * np.finfo(float).eps * float(np.max(np.abs(lam), initial=0.0))
        for grp in _clusters(lam[jdx], lambda mu: GROUP_RTOL * abs(mu.real) + tiny):
            if len(grp) < 2:
                continue
            g = jdx[np.asarray(grp)]
            s0 = starts[g]
            if b == 1:
                Z, V = Bt[s0], W[:, s0]
            else:
                Z = Bt[s0] + 1j * Bt[s0 + 1]
                V = 0.5 * (W[:, s0] - 1j * W[:, s0 + 1])
            U, sv, Vh = np.linalg.svd(Z, full_matrices=True)
            Zn = U.conj().T @ Z
            Vn = V @ U
            mu = np.mean(lam[g])
            if b == 1:
                Bt[s0], W[:, s0], lam[g] = Zn, Vn, mu.real
            else:
                Bt[s0], Bt[s0 + 1] = Zn.real, Zn.imag
                W[:, s0], W[:, s0 + 1] = 2 * Vn.real, -2 * Vn.imag
                lam[g] = mu
    return BlockForm("modal", form.off, _modal_blocks(lam, sizes), W, form.condition, lam, None, form.reason), Bt


def sub_form(form: BlockForm, blocks: NDArray) -> BlockForm:
    """The form restricted to ``blocks`` (their blocks, offsets and eigenvalues; W and the
    solve stay the full ones: callers select the columns themselves)."""
    sizes = form.sizes[blocks]
    off = np.concatenate([[0], np.cumsum(sizes)]).astype(np.intp)
    lam = form.lam[blocks] if form.lam is not None else None
    return BlockForm(form.kind, off, [form.blocks[j] for j in blocks], form.W, form.condition, lam,
                     form._solve, form.reason)


# ============================================================================ step factors
def step_factors(form: BlockForm, dt: float) -> tuple[list, list, list]:
    """Per block: Φ_j = e^{A_jΔ}, F0_j = ∫₀^Δ e^{A_jτ}dτ and F1_j = (1/Δ)∫₀^Δ e^{A_j(Δ-τ)}τ dτ,
    so that Γ₀ = W diag(F0_j) W⁻¹B and Γ₁ likewise (the block forms of the Van Loan
    exponential of :func:`cascade_sim.timedomain.march.discretize`).  Closed forms for the modal
    blocks, a (3b)×(3b) block exponential for the others."""

    sizes = form.sizes
    p = sizes.size
    Phi, F0, F1 = [None] * p, [None] * p, [None] * p
    if form.kind == "modal":
        e, g0, g1 = phi_factors(form.lam, dt)
        for j in range(p):
            for out, f in ((Phi, e[j]), (F0, g0[j]), (F1, g1[j])):
                out[j] = np.array([[f.real]]) if sizes[j] == 1 else np.array([[f.real, -f.imag], [f.imag, f.real]])
        return Phi, F0, F1
    for b in np.unique(sizes):
        idx = np.flatnonzero(sizes == b)
        big = np.zeros((idx.size, 3 * b, 3 * b))
        big[:, :b, :b] = np.stack([form.blocks[j] for j in idx]) * dt
        big[:, :b, b:2 * b] = np.eye(b) * dt
        big[:, b:2 * b, 2 * b:] = np.eye(b)
        E = linalg.expm(big)
        for q, j in enumerate(idx):
            Phi[j], F0[j], F1[j] = E[q, :b, :b], E[q, :b, b:2 * b], E[q, :b, 2 * b:]
    return Phi, F0, F1


def _modal_blocks(lam: NDArray, sizes: NDArray) -> list:
    """The 1×1 blocks [λ] and 2×2 blocks [[σ, -ω], [ω, σ]] of a modal form (views of one array)."""
    return _real_blocks(lam, sizes)


def _real_blocks(f: NDArray, sizes: NDArray) -> list:
    """Per block, [f] (1×1, real part) or [[Re f, -Im f], [Im f, Re f]] (2×2), as views of one
    (p, 2, 2) array."""
    f = np.asarray(f, dtype=complex)
    M = np.empty((f.size, 2, 2))
    M[:, 0, 0] = M[:, 1, 1] = f.real
    M[:, 0, 1], M[:, 1, 0] = -f.imag, f.imag
    return [M[j, :1, :1] if sz == 1 else M[j] for j, sz in enumerate(sizes)]


def block_columns(off: NDArray, blocks: NDArray) -> NDArray[np.intp]:
    """The coordinates (columns of W) of the listed blocks, in order.

    Parameters
    ----------
    off : ndarray of int (p+1,)
        Block j holds coordinates off[j]:off[j+1].
    blocks : ndarray of int

    Returns
    -------
    ndarray of int
    """
    if blocks.size == 0:
        return np.zeros(0, dtype=np.intp)
    sizes = off[blocks + 1] - off[blocks]
    start = np.repeat(off[blocks], sizes)
    within = np.arange(start.size) - np.repeat(np.cumsum(sizes) - sizes, sizes)
    return (start + within).astype(np.intp)


def step_inputs(form: BlockForm, dt: float, Bt: NDArray, zoh: NDArray) -> tuple:
    """The scan's data for the step Δ: Φ packed for the kernel (:func:`pack_blocks`), the input
    factors G₀ = diag(F0_j) W⁻¹B and G₁ = diag(F1_j) W⁻¹B (:func:`step_factors`; G₁'s columns
    of the inputs held by ZOH are 0), and Φ's blocks.

    Parameters
    ----------
    form : BlockForm
    dt : float
    Bt : ndarray (n, m)
        W⁻¹B in the form's coordinates.
    zoh : ndarray of bool (m,)

    Returns
    -------
    phi, poff, G0, G1, Phi
        As :func:`pack_blocks`, the two (n, m) factors and the list of Φ_j.  For a modal form
        the closed forms are applied to all blocks at once (the same numbers as the per-block
        products: the 2×2 products [[a, -b], [b, a]]·[x; y] are a·x - b·y and b·x + a·y).
    """
    if form.kind != "modal":
        Phi, F0, F1 = step_factors(form, dt)
        G0, G1 = block_apply(form.off, F0, Bt), block_apply(form.off, F1, Bt)
        G1[:, zoh] = 0.0
        return (*pack_blocks(form.off, Phi), G0, G1, Phi)
    sizes = form.sizes
    e, g0, g1 = phi_factors(form.lam, dt)
    two = sizes == 2
    s0 = form.off[:-1]
    G = []
    for f in (g0, g1):
        out = np.empty_like(Bt)
        fr, fi = f.real[:, None], f.imag[:, None]
        x = Bt[s0]
        out[s0[~two]] = fr[~two] * x[~two]
        x2, y2 = x[two], Bt[s0[two] + 1]
        out[s0[two]] = fr[two] * x2 - fi[two] * y2
        out[s0[two] + 1] = fi[two] * x2 + fr[two] * y2
        G.append(out)
    G[1][:, zoh] = 0.0
    Phi = _real_blocks(e, sizes)
    poff = np.concatenate([[0], np.cumsum(sizes * sizes)])[:-1].astype(np.int32)
    flat = np.empty(int(np.sum(sizes * sizes)))
    flat[poff[~two]] = e.real[~two]
    p2 = poff[two]
    flat[p2], flat[p2 + 1], flat[p2 + 2], flat[p2 + 3] = e.real[two], -e.imag[two], e.imag[two], e.real[two]
    return flat, poff, G[0], G[1], Phi


def block_apply(off: NDArray, mats: list, M: NDArray) -> NDArray:
    """diag(mats) @ M for a block-diagonal matrix given by its blocks."""
    out = np.empty_like(M)
    for j, Mj in enumerate(mats):
        a, b = off[j], off[j + 1]
        out[a:b] = Mj @ M[a:b]
    return out


# ============================================================================ scans
def scan_numpy(off: NDArray, Phi: list, W: NDArray, r0: NDArray) -> NDArray:
    """States r_1..r_s (s × n, time-major) of r_{k+1} = Φ r_k + w_k, w_k the rows of W (s × n).

    Chunk-parallel (the numpy fallback of the compiled scan): the record is cut into n_c
    chunks of m ≈ √s steps; the zero-start response of every chunk is marched for all
    chunks at once, the chunks' initial states are handed over, and Φ^j times them is
    added.  Only non-negative powers of Φ appear (no overflow for stable blocks).  Blocks
    of equal size are stacked and advanced together (batched products).
    """
    s, n = W.shape
    R = np.empty((s, n))
    if s == 0:
        return R
    m = max(1, int(np.ceil(np.sqrt(s))))
    nc = -(-s // m)
    sizes = np.diff(off)
    for b in np.unique(sizes):
        jdx = np.flatnonzero(sizes == b)
        cols = (off[jdx][:, None] + np.arange(b)[None, :])  # (K, b)
        P = np.stack([Phi[j] for j in jdx])  # (K, b, b)
        K = jdx.size
        Wb = np.zeros((nc * m, K, b))
        Wb[:s] = W[:, cols]
        Wr = Wb.reshape(nc, m, K, b).transpose(1, 2, 3, 0)  # (m, K, b, nc)
        F = np.zeros((m + 1, K, b, nc))
        for j in range(m):
            F[j + 1] = P @ F[j] + Wr[j]
        powers = np.empty((m + 1, K, b, b))
        powers[0] = np.eye(b)
        for j in range(m):
            powers[j + 1] = P @ powers[j]
        zc = np.empty((nc + 1, K, b))
        zc[0] = r0[cols]
        for c in range(nc):
            zc[c + 1] = np.einsum("kij,kj->ki", powers[m], zc[c]) + F[m][:, :, c]
        # state after c·m + j steps (j = 1..m) = F_j(c) + Φ^j zc[c]
        Z = F[1:] + np.einsum("jkab,ckb->jkac", powers[1:], zc[:nc])  # (m, K, b, nc)
        Z = Z.transpose(3, 0, 1, 2).reshape(nc * m, K, b)[:s]
        R[:, cols] = Z
    return R


def pack_blocks(off: NDArray, mats: list) -> tuple[NDArray, NDArray]:
    """Row-major blocks one after the other, and each block's offset (the kernel's layout)."""
    sizes = np.diff(off)
    poff = np.concatenate([[0], np.cumsum(sizes * sizes)])[:-1].astype(np.int32)
    flat = np.concatenate([np.ascontiguousarray(M, dtype=float).ravel() for M in mats]) if mats else np.zeros(0)
    return np.ascontiguousarray(flat), np.ascontiguousarray(poff)
