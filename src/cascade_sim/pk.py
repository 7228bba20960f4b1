"""The p-k iteration (Hassig) with local solves: O(n³) per mode instead of a full
eigen-decomposition per mode and iteration.

The problem, for each mode: find s and q̄ with

    [s²M̂ + K̂ - (V²/μ)·k²[A(k)]] q̄ = 0,   k = Im(s)/V,

in the nondimensional form of :mod:`cascade_sim.rotor` (Ω = ω/ω_R, s = jΩ, V = U/(bω_R),
μ = m/(πρb²)).  There is no first-order term in s (structural damping is hysteretic in K̂,
the aerodynamics all in k²[A(k)] at the frozen k), so at fixed k it is the n×n problem in s²

    M̂⁻¹(K̂ - (V²/μ)·k²[A(k)]) q̄ = Ω² q̄,   s = jΩ,  Re Ω ≥ 0,

half the size of the first-order companion form.  :func:`pk_many` documents the algorithm;
:func:`cascade_sim.flutter.pk` and :func:`cascade_sim.flutter.pk_many` call it.  Everything is
written on the Rotor's generic interface (``mass_blocks``, ``stiffness_blocks``,
``aero_k2l``, ``n_dof``).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from .aero.source import AeroSource
from .errors import AeroError, AnalysisError
from .flutter import EigenResult, _mac
from .rotor import Rotor
from .transforms import aero_matrix_blade

_RESIDUAL = 1e-12        # relative eigen-residual ‖Ax - λx‖/‖A‖ a local solve must reach
_SAME_ROOT_S = 1e-8      # two modes sit on one root: |s_i - s_j| below this times max|s| ...
_SAME_ROOT_MAC = 0.999   # ... and parallel eigenvectors (else: a genuinely degenerate eigenvalue)
_APERIODIC = 1e-12       # Re Ω/|Ω| below this at k = 0: an aperiodic (real) root
_BATCH_BYTES = 2 ** 26   # largest stack of frozen operators formed at once (64 MiB)
_RESTARTS = 3            # rounds of re-seeding modes that converged onto another mode's root


class _PkProblem:
    """The frozen p-k operators A(k) = M̂⁻¹(K̂ - (V²/μ)·k²[A(k)]) of rotors differing only in the flow.

    Written on the Rotor's generic interface (mass/stiffness blocks, ``aero_k2l``); M̂ is
    block-diagonal per blade, so M̂⁻¹X costs O(n²d) and not O(n³) — unless a structural
    coupling carries mass (``Rotor.has_coupling_mass``): then the full inverse, O(n³) once.
    """

    def __init__(self, rotors: Sequence[Rotor], source: AeroSource):
        r0 = rotors[0]
        for r in rotors[1:]:
            if (r.n_blades, r.dofs) != (r0.n_blades, r0.dofs) or not (
                    np.array_equal(r.mass_blocks(), r0.mass_blocks())
                    and np.array_equal(r.stiffness_blocks(), r0.stiffness_blocks())
                    and _same_coupling(r.coupling, r0.coupling)):
                raise AnalysisError("p-k over several operating points needs one structure "
                                    "(rotors that differ only in the flow, Rotor.with_flow)")
        self.rotor, self.source = r0, source
        self.nb, self.d, self.n = r0.n_blades, r0.n_dof, r0.size
        # block inverse per blade; a coupling with mass makes M̂ full: its whole inverse then
        self.minv = np.linalg.inv(r0.mass_blocks())  # (N, d, d)
        self.minv_full = np.linalg.inv(r0.mass_matrix()) if r0.has_coupling_mass else None
        self.minvk = self.apply_minv(r0.stiffness_matrix(hysteretic=True).astype(complex))
        self.V = np.array([r.reduced_velocity for r in rotors])
        self.c = np.array([r.reduced_velocity ** 2 / r.mass_ratio for r in rotors])
        self.minvk0 = self.apply_minv(r0.stiffness_matrix(hysteretic=False).astype(complex))
        self.aero_calls = 0
        self.cache: dict[float, NDArray] = {}  # k -> travelling-wave k²A blocks (prefetch, k = 0)
        self.pending = [0.0]  # k = 0 (static aerodynamics) rides along with the next evaluation

    def _evaluate(self, k: list[float]) -> NDArray:
        """k²A(β_n, k) blocks (n_k, N, d, d) in one call, with the pending k = 0 if the source has it."""
        extra = [e for e in self.pending if e not in self.cache and e not in k]
        self.pending = []
        self.aero_calls += 1
        try:
            q = self.rotor.aero_k2l(self.source, k + extra)[0]
        except AeroError:
            if not extra:
                raise
            q = self.rotor.aero_k2l(self.source, k)[0]  # e.g. a table that does not reach k = 0
            extra = []
        self.cache.update(zip(extra, q[len(k):]))
        return q[:len(k)]

    def prefetch(self, k: NDArray) -> NDArray:
        """k²A(β_n, k) blocks (n_k, N, d, d) in one evaluation, kept for later operators()."""
        k = np.asarray(k, dtype=float).tolist()
        q = self._evaluate(k)
        self.cache.update(zip(k, q))
        return q

    def divergence(self, v: int) -> NDArray | None:
        """p-k's real root s > 0 if operating point v is past static divergence (else empty), or
        None if the aerodynamics at k = 0 are not available.

        Static divergence: an eigenvalue of the static aeroelastic stiffness
        M̂⁻¹(K̂₀ - (V²/μ)·k²[A](k → 0)) (K̂₀ without hysteretic damping, meaningless at zero
        frequency) has crossed zero, i.e. an odd number of them are real and negative (det
        changes sign; exact, since at s = 0 the aerodynamics are steady).  The root reported is
        the frozen k = 0 estimate s = √(-λ) of the most negative one (exact only at s → 0).
        """
        if 0.0 not in self.cache:
            return None
        S = self.minvk0 - self.c[v] * self.apply_minv(aero_matrix_blade(self.cache[0.0]))
        lam = np.linalg.eigvals(S)
        neg = (lam.real < 0) & (np.abs(lam.imag) <= 1e-9 * np.abs(lam))
        if np.count_nonzero(neg) % 2 == 0:
            return np.zeros(0)
        return np.array([np.sqrt(-lam[neg].real.min())])

    def apply_minv(self, X: NDArray) -> NDArray:
        """M̂⁻¹X for X of shape (..., n, m)."""
        if self.minv_full is not None:
            return np.matmul(self.minv_full, X)
        sh = X.shape
        xb = X.reshape(sh[:-2] + (self.nb, self.d, sh[-1]))
        return np.matmul(self.minv, xb).reshape(sh)

    def operators(self, k: NDArray, vel: NDArray) -> NDArray:
        """A(k_j) at operating point vel_j for every job, (n_jobs, n, n): one aerodynamic
        evaluation over the distinct k (modes sharing a reduced frequency share it exactly)."""
        ku, inv = np.unique(k, return_inverse=True)
        new = [kk for kk in ku.tolist() if kk not in self.cache]
        fresh = dict(zip(new, self._evaluate(new))) if new else {}
        if 0.0 in fresh:
            self.cache[0.0] = fresh[0.0]
        q = np.array([self.cache[kk] if kk in self.cache else fresh[kk] for kk in ku.tolist()])
        mq = self.apply_minv(aero_matrix_blade(q))
        return self.minvk[None] - self.c[vel][:, None, None] * mq[inv.ravel()]


def _same_coupling(a, b) -> bool:
    """Both uncoupled, or the same tuned structural coupling."""
    if a is b:
        return True
    if a is None or b is None:
        return False
    return (a.loss_factor == b.loss_factor and np.array_equal(a.stiffness, b.stiffness)
            and np.array_equal(a.mass, b.mass))


def _sqrt_up(lam: NDArray) -> NDArray:
    """Ω = √λ with Re Ω ≥ 0, i.e. s = jΩ with Im s ≥ 0 (the root of each ±s pair p-k follows)."""
    return np.sqrt(np.asarray(lam, dtype=complex))


def _local_solve(A: NDArray, lam: NDArray, x: NDArray, steps: int = 4) -> tuple[NDArray, NDArray, NDArray]:
    """Rayleigh-quotient iteration on each frozen operator from its previous eigenpair.

    One LU factorisation of (A_j - λ_j I) per job and step (batched); returns the eigenpairs and
    the relative residuals ‖A x - λ x‖/‖A‖_F.  Converged jobs drop out of further steps.
    """
    n = A.shape[-1]
    eye = np.eye(n)
    scale = np.linalg.norm(A, axis=(1, 2))
    res = np.full(lam.shape, np.inf)
    todo = np.arange(lam.size)
    for _ in range(steps):
        shifted = A[todo] - lam[todo, None, None] * eye
        try:
            y = np.linalg.solve(shifted, x[todo, :, None])[..., 0]
        except np.linalg.LinAlgError:  # a shift exactly on an eigenvalue: nudge it
            y = np.linalg.solve(shifted - 1e-14 * scale[todo, None, None] * eye, x[todo, :, None])[..., 0]
        y /= np.linalg.norm(y, axis=1, keepdims=True)
        ay = np.einsum("jab,jb->ja", A[todo], y)
        lam[todo] = np.einsum("ja,ja->j", y.conj(), ay)
        x[todo] = y
        res[todo] = np.linalg.norm(ay - lam[todo, None] * y, axis=1) / scale[todo]
        todo = todo[res[todo] > _RESIDUAL]
        if todo.size == 0:
            break
    return lam, x, res


def _quadratic_root(k: NDArray, s: NDArray, V: NDArray, tol: float) -> tuple[NDArray, NDArray, NDArray]:
    """The p-k root from three points (k_a, k_b, k_c) = ``k[:, 0..2]`` of each mode's branch s(k).

    s(k) is interpolated by the quadratic through the three exact eigenvalues (Newton's divided
    differences) and k* solves Im s(k*)/V = k* on it (Newton from the secant point).  Accepted
    where the step is local (|k* - k_c| ≤ 1e-3 k_c) and the quadratic term q is below tol·|s|
    (even the secant with linear interpolation is within tol) with its estimate of the next,
    cubic term, q·|k* - k_a|/k_c, below 0.1·tol·|s| (the error of the interpolation).
    Returns k*, s(k*) and the acceptance flags.
    """
    ka, kb, kc = k.T
    sa, sb, sc = s.T
    with np.errstate(invalid="ignore", divide="ignore"):
        s1 = (sc - sb) / (kc - kb)
        s2 = (s1 - (sb - sa) / (kb - ka)) / (kc - ka)
        fc, f1, f2 = sc.imag / V - kc, s1.imag / V - 1.0, s2.imag / V
        kk = kc - fc / f1
        for _ in range(3):
            kk = kk - (fc + f1 * (kk - kc) + f2 * (kk - kc) * (kk - kb)) / (f1 + f2 * (2 * kk - kc - kb))
        quad = s2 * (kk - kc) * (kk - kb)
        sk = sc + s1 * (kk - kc) + quad
        ok = (np.isfinite(kk) & np.isfinite(sk) & (np.abs(kk - kc) <= 1e-3 * kc)
              & (np.abs(quad) <= tol * np.abs(sc)) & (kk > 0)
              & (np.abs(quad) * np.abs(kk - ka) <= 0.1 * tol * np.abs(sc) * kc))
    return kk, sk, ok


def _iterate(prob: _PkProblem, vel: NDArray, lam: NDArray, x: NDArray, k: NDArray, tol: float,
             max_iter: int, history: tuple[NDArray, NDArray] | None = None
             ) -> tuple[NDArray, NDArray, NDArray, NDArray, int]:
    """Iterate every job's (k, eigenpair) to the p-k fixed point k = Im(s)/V = Re(Ω)/V.

    Each sweep of the loop: one batched aerodynamic evaluation at the jobs' current k, a local
    solve of each frozen problem from the job's previous eigenpair, then a secant step on
    F(k) = Re Ω(k)/V - k (the fixed-point step k ← Re Ω/V for the first one).  A job is
    converged when |F| ≤ tol·max(k, 1e-8) with the eigen-residual below 1e-12, when the
    quadratic through its last three points gives the root to tol (:func:`_quadratic_root`),
    or when it sits at k = 0 with a real s (an aperiodic root).  ``history`` (k, s) of a
    previous point on each mode's branch (its seed) allows a secant step at once.  Returns
    lam, x, k, the convergence flags and the number of sweeps.
    """
    V = prob.V[vel]
    conv = np.zeros(lam.size, dtype=bool)
    pts_k = np.full((lam.size, 3), np.nan)  # the last three points (k, s) of each branch, oldest first
    pts_s = np.full((lam.size, 3), np.nan + 0j)
    if history is not None:
        pts_k[:, 2], pts_s[:, 2] = history
    per_chunk = max(1, _BATCH_BYTES // (16 * prob.n * prob.n))
    it = 0
    for it in range(1, max_iter + 1):
        idx = np.flatnonzero(~conv)
        if idx.size == 0:
            it -= 1
            break
        res = np.empty(idx.size)
        for c0 in range(0, idx.size, per_chunk):
            j = idx[c0:c0 + per_chunk]
            A = prob.operators(k[j], vel[j])
            lam[j], x[j], res[c0:c0 + j.size] = _local_solve(A, lam[j], x[j])
        om = _sqrt_up(lam[idx])
        kk = k[idx]
        f = om.real / V[idx] - kk
        good = res <= _RESIDUAL
        done = ((np.abs(f) <= tol * np.maximum(kk, 1e-8))
                | ((kk == 0.0) & (om.real <= _APERIODIC * np.abs(om)))) & good
        pts_k[idx] = np.column_stack([pts_k[idx, 1:], np.where(good, kk, np.nan)])
        pts_s[idx] = np.column_stack([pts_s[idx, 1:], np.where(good, 1j * om, np.nan)])
        kq, sq, quad = _quadratic_root(pts_k[idx], pts_s[idx], V[idx], tol)
        quad &= ~done
        k[idx[quad]], lam[idx[quad]] = kq[quad], -sq[quad] ** 2
        conv[idx[done | quad]] = True
        # next k: secant on F where a previous point exists (and the slope is sane), else fixed point
        kn = kk + f
        k_old = pts_k[idx, 1]
        with np.errstate(invalid="ignore", divide="ignore"):
            slope = (f - (pts_s[idx, 1].imag / V[idx] - k_old)) / (kk - k_old)
            ks = kk - f / slope
        sec = np.isfinite(slope) & (np.abs(slope) > 0.2) & (np.abs(ks - kk) <= 4.0 * np.abs(f))
        kn = np.where(sec, ks, kn)
        nxt = ~(done | quad)
        k[idx[nxt]] = np.maximum(kn[nxt], 0.0)
    return lam, x, k, conv, it


def _full_eig_fallback(prob: _PkProblem, v: int, lam: complex, x: NDArray, k: float, tol: float,
                       max_iter: int) -> tuple[complex, NDArray, float, bool]:
    """One mode by the classical p-k: the whole frozen eigenproblem at each k, the mode picked by
    eigenvector correlation (MAC); used when the local solve fails to converge."""
    V = prob.V[v]
    for _ in range(max_iter):
        lams, X = np.linalg.eig(prob.operators(np.array([k]), np.array([v]))[0])
        j = int(np.argmax(_mac(x[:, None], X)[0]))
        lam, x = lams[j], X[:, j] / np.linalg.norm(X[:, j])
        om = _sqrt_up(lam)
        k_new = max(om.real / V, 0.0)
        if abs(k_new - k) <= tol * max(k, 1e-8) or (k == 0.0 and om.real <= _APERIODIC * abs(om)):
            return lam, x, k, True
        k = k_new
    return lam, x, k, False


def _same_root_pairs(s: NDArray, x: NDArray) -> list[tuple[int, int]]:
    """Pairs of modes (i < j) that sit on one root: same s, parallel eigenvectors."""
    if s.size < 2:
        return []
    near = np.abs(s[:, None] - s[None, :]) <= _SAME_ROOT_S * np.max(np.abs(s))
    same = near & (_mac(x, x) > _SAME_ROOT_MAC)
    i, j = np.nonzero(np.triu(same, 1))
    return list(zip(i.tolist(), j.tolist()))


def _start_states(prob: _PkProblem, rotors: Sequence[Rotor], source: AeroSource,
                  starts: Sequence[EigenResult | None]) -> list[EigenResult]:
    """Starting modes: the given results, else the full fixed-k eigen solve at each rotor's k_R
    (eq.63).  The aerodynamics of all of them come in one evaluation, together with those at
    the reduced frequencies of the in-vacuum blade-mode families (where the seeds are solved)."""
    cold = [i for i, s in enumerate(starts) if s is None]
    out = list(starts)
    if cold:
        kr = np.array([rotors[i].k_ref for i in cold])
        om = rotors[0].assembly_frequencies()
        fam = np.array([np.median(om[g]) for g in _k_groups(om)])
        kf = np.concatenate([fam / rotors[i].reduced_velocity for i in cold])
        A_n = prob.prefetch(np.concatenate([kr, kf]))[:kr.size] / (kr ** 2)[:, None, None, None]
        mu = np.array([rotors[i].mass_ratio for i in cold])
        Mt = rotors[0].mass_matrix()[None] + aero_matrix_blade(A_n) / mu[:, None, None]
        K = rotors[0].stiffness_matrix(hysteretic=True)
        lam, X = np.linalg.eig(np.linalg.solve(Mt, np.broadcast_to(K, Mt.shape)))
        for c, i in enumerate(cold):
            om = _sqrt_up(lam[c])
            o = np.argsort(om.real)
            v = X[c][:, o] / np.linalg.norm(X[c][:, o], axis=0, keepdims=True)
            out[i] = EigenResult("fixed-k", rotors[i].velocity, rotors[i].omega_ref, om[o], v,
                                 np.full(om.size, kr[c]))
    return out


def pk_many(rotors: Sequence[Rotor], source: AeroSource, starts: Sequence[EigenResult | None] | None = None,
            tol: float = 1e-10, max_iter: int = 100) -> list[EigenResult]:
    """p-k iteration (Hassig) at several operating points of one rotor structure, together.

    Solves the frozen problem of the module docstring at k = Im(s)/V for every mode:

    1. start: the given results, else the full fixed-k eigen solve at k_R (eq.63);
    2. seed: the modes of each operating point are grouped by reduced frequency (blade-mode
       families); one full eigen solve per group at its k and a one-to-one (Hungarian)
       assignment of modes to eigenpairs, so no two modes start on one branch;
    3. iterate: each mode's eigenpair by a local solve around its previous one (Rayleigh-
       quotient iteration: one LU of an n×n matrix per mode and step, O(n³) per mode instead
       of a full eigen-decomposition), k by a secant step on Re Ω(k)/V - k; the aerodynamics of
       all modes and operating points in one evaluation per iteration over their distinct k
       (modes at equal k share it exactly).  A mode is converged when |Im s/V - k| ≤ tol·k at
       an evaluated point, or when the quadratic through its last three exact eigenvalues
       s(k) gives the root with an error estimate within tol (:func:`_quadratic_root`);
    4. check: a mode whose local iteration fails is redone by the full eigen solve per
       iteration (MAC tracking); modes that converged onto one root (same s, parallel
       eigenvectors) are re-seeded with their whole group from the full frozen problem and
       iterated again, so every mode is a distinct root (else AnalysisError).

    An aperiodic mode (k = 0 and a real pair s = ±√(-Ω²)) is reported by its less stable root.
    Static divergence, which no oscillatory mode shows, is checked on the static aeroelastic
    stiffness (aerodynamics at k = 0, evaluated along with the first call) and returned in
    ``EigenResult.divergence`` (the margin is then -1).

    Parameters
    ----------
    rotors : sequence of Rotor
        Operating points differing only in the flow (:meth:`Rotor.with_flow`).
    starts : sequence of EigenResult or None, optional
        Initial modes per operating point (vectors, frequencies); None: fixed-k at k_R.
    tol : float
        Relative convergence of k.

    Returns
    -------
    list of EigenResult
        Method ``"pk"``; ``k`` each mode's reduced frequency, |Im(s)/V - k| ≤ tol·k (an
        evaluated point, or the root of the quadratic through the last three; the eigenvector
        is then the one at the last evaluated k, within ~1e-6); ``divergence`` as in
        :class:`~cascade_sim.flutter.EigenResult`; ``info`` has ``iterations``,
        ``aero_evaluations``, ``restarts`` and ``fallbacks``.
    """
    rotors = list(rotors)
    if not rotors:
        raise AnalysisError("pk_many needs at least one rotor")
    starts = [None] * len(rotors) if starts is None else list(starts)
    if len(starts) != len(rotors):
        raise AnalysisError(f"pk_many: {len(starts)} starts for {len(rotors)} rotors")
    prob = _PkProblem(rotors, source)
    first = _start_states(prob, rotors, source, starts)
    vel = np.concatenate([np.full(st.Omega.size, i) for i, st in enumerate(first)])
    lam = np.concatenate([st.Omega.astype(complex) ** 2 for st in first])
    x = np.concatenate([st.vectors.T.astype(complex) for st in first])
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    k = np.maximum(np.concatenate([st.s.imag for st in first]), 0.0) / prob.V[vel]
    hist = _seed(prob, vel, lam, x, k, np.arange(lam.size))
    lam, x, k, conv, its = _iterate(prob, vel, lam, x, k, tol, max_iter, hist)
    fallbacks, restarts = 0, 0
    for rnd in range(_RESTARTS + 1):
        for j in np.flatnonzero(~conv):
            lam[j], x[j], k[j], conv[j] = _full_eig_fallback(prob, int(vel[j]), lam[j], x[j], k[j], tol, max_iter)
            fallbacks += 1
        if not np.all(conv):
            j = np.flatnonzero(~conv)
            modes = [int(np.count_nonzero(vel[:i] == vel[i])) for i in j]
            raise AnalysisError(f"p-k did not converge in {max_iter} iterations at U = "
                                f"{sorted({rotors[v].velocity for v in vel[j]})} m/s (modes {modes})")
        clash = _conflicts(vel, lam, x)
        if not clash:
            break
        if rnd == _RESTARTS:
            v, i, m = clash[0]
            s_root = 1j * _sqrt_up(lam[i])
            i, m = (int(np.count_nonzero(vel[:j] == v)) for j in (i, m))
            raise AnalysisError(f"p-k: modes {i} and {m} keep converging onto one root s = "
                                f"{s_root:.6g} at U = {rotors[v].velocity:g} m/s")
        # re-seed, together, every mode of the clashing modes' reduced-frequency group
        redo = np.unique(np.concatenate([
            np.flatnonzero((vel == v) & (np.abs(k - k[i]) <= 0.1 * k[i] + 1e-12)) for v, i, _ in clash]))
        hist = _seed(prob, vel, lam, x, k, redo)
        restarts += redo.size
        lam[redo], x[redo], k[redo], conv[redo], n_it = _iterate(prob, vel[redo], lam[redo], x[redo],
                                                                 k[redo], tol, max_iter, hist)
        its += n_it
    out = []
    for v, r in enumerate(rotors):
        j = np.flatnonzero(vel == v)
        om = _sqrt_up(lam[j])
        aper = (k[j] == 0.0) & (om.real <= _APERIODIC * np.abs(om))
        om = np.where(aper, -1j * np.abs(om), om)  # s = jΩ = +|s|, the less stable real root
        info = {"iterations": its, "aero_evaluations": prob.aero_calls, "restarts": restarts,
                "fallbacks": fallbacks}
        div = prob.divergence(v)
        if div is None:
            info["divergence_check"] = "not made: the aerodynamics are not available at k = 0"
        out.append(EigenResult("pk", r.velocity, r.omega_ref, om, x[j].T.copy(), k[j].copy(), info,
                               np.zeros(0) if div is None else div))
    return out


def _conflicts(vel: NDArray, lam: NDArray, x: NDArray) -> list[tuple[int, int, int]]:
    """(operating point, mode, mode) for every pair of modes sitting on one root."""
    out = []
    for v in np.unique(vel):
        j = np.flatnonzero(vel == v)
        out += [(int(v), int(j[a]), int(j[b])) for a, b in _same_root_pairs(1j * _sqrt_up(lam[j]), x[j].T)]
    return out


def _k_groups(k: NDArray, width: float = 0.1) -> list[NDArray]:
    """Indices grouped by reduced frequency: in increasing k, a new group where k exceeds the
    group's first by more than ``width`` (relative)."""
    o = np.argsort(k, kind="stable")
    groups, cur = [], [o[0]]
    for i in o[1:]:
        if k[i] <= k[cur[0]] * (1.0 + width) + 1e-12:
            cur.append(i)
        else:
            groups.append(np.array(cur))
            cur = [i]
    groups.append(np.array(cur))
    return groups


def _seed(prob: _PkProblem, vel: NDArray, lam: NDArray, x: NDArray, k: NDArray,
          jobs: NDArray) -> tuple[NDArray, NDArray]:
    """Give the jobs distinct eigenpairs of the full frozen problem (in place).

    The jobs of each operating point are grouped by reduced frequency (a blade-mode family);
    each group gets one full eigen solve at its median k (all groups in one aerodynamic
    evaluation) and a one-to-one (Hungarian) assignment of its modes to eigenpairs on the
    eigenvector correlation and the distance in Ω²; k then takes the fixed-point step Re Ω/V.
    Returns the (k, s) each job's seed was found at: a first point on its branch.
    """
    groups = []
    for v in np.unique(vel[jobs]):
        j = jobs[vel[jobs] == v]
        groups += [j[g] for g in _k_groups(k[j])]
    kg = np.array([np.median(k[g]) for g in groups])
    if prob.cache:  # seed where the aerodynamics are already known, if that is within the group's 10 %
        known = np.array(sorted(prob.cache))
        near = known[np.argmin(np.abs(known[None, :] - kg[:, None]), axis=1)]
        kg = np.where(np.abs(near - kg) <= 0.1 * kg, near, kg)
    vg = np.array([vel[g[0]] for g in groups])
    lams, X = np.linalg.eig(prob.operators(kg, vg))
    X = X / np.linalg.norm(X, axis=1, keepdims=True)
    for i, g in enumerate(groups):
        cost = (1.0 - _mac(x[g].T, X[i])) + np.abs(lams[i][None, :] - lam[g][:, None]) / np.abs(lam[g])[:, None]
        r, c = linear_sum_assignment(cost)
        lam[g[r]], x[g[r]], k[g[r]] = lams[i][c], X[i][:, c].T, kg[i]
    k_seed = k[jobs].copy()
    om = _sqrt_up(lam[jobs])
    k[jobs] = np.maximum(om.real / prob.V[vel[jobs]], 0.0)
    return k_seed, 1j * om
