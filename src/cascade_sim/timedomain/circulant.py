"""Exact march of a tuned rotor in travelling-wave coordinates (:class:`CirculantMarcher`).

A tuned rotor's matrices, grouped per blade, are block-circulant: [A]_{ab} = A_{(a−b) mod N}
(:func:`circulant_blocks` finds the blocks A_r, B_r, C_r, D_r from the signal names, or says
the system is not).  The DFT over the blades (the package's convention, eq.21)

    x_b = Σ_n x̂_n e^{+j2πbn/N},   x̂_n = (1/N) Σ_b x_b e^{−j2πbn/N}

decouples the rotor into N wave systems of the per-blade state size,

    Â_n = Σ_r A_r e^{−j2πrn/N}   (and B̂_n, Ĉ_n, D̂_n alike),

of which only n = 0 … N/2 are formed (the system is real: wave N − n is the complex conjugate
of wave n, and real FFTs over the blades carry the rest).  Each wave system is diagonalised
once, Â_n = V_n diag(λ) V_n⁻¹, and marched exactly in its modal coordinates z = V_n⁻¹ x̂_n
with the step of :mod:`cascade_sim.timedomain.march` (ZOH/FOH, the factors of
:func:`cascade_sim.discrete.phi_factors`):

    z_{k+1} = e^{λΔ} z_k + g₀ V⁻¹B̂ û_k + g₁ V⁻¹B̂ (û_{k+1} − û_k)      (g₁ = 0 for ZOH)

by the compiled scan of :mod:`cascade_sim._kernels` (each complex mode a 2×2 rotation block on
(Re z, Im z)) or a chunked numpy scan.  The set-up costs N/2 + 1 small eigenproblems instead
of one of the whole rotor, a step O(N·s) plus the FFTs.  The result equals
:class:`~cascade_sim.timedomain.march.LinearMarcher`'s (tests/test_march.py), which
:func:`~cascade_sim.timedomain.march.make_marcher` falls back to for a mistuned rotor, a hold
per input or a (nearly) defective wave system.
"""

from __future__ import annotations

from typing import Sequence

import control as ct
import numpy as np
from numpy.typing import NDArray

from .. import _kernels
from ..discrete import HOLDS, phi_factors
from ..errors import MarchError


def circulant_blocks(sys: ct.StateSpace, n_blades: int, tol: float = 1e-12):
    """If ``sys`` is a tuned rotor — its matrices, grouped per blade, are block-circulant —
    return (state, input, output) permutations to blade-major order and the blocks
    (A_r, B_r, C_r, D_r), r = 0..N-1, with [A]_{ab} = A_{(a-b) mod N}; else None.

    Signals are grouped per blade by the trailing ``[i]`` of their names (``lag{i}[m]``
    states by their prefix).
    """
    import re

    def blade_of(name: str) -> int | None:
        m = re.fullmatch(r"lag(\d+)\[\d+\]", name)
        if m:
            return int(m.group(1))
        m = re.fullmatch(r".*\[(\d+)\]", name)
        return int(m.group(1)) if m else None

    perms = []
    for labels in (sys.state_labels, sys.input_labels, sys.output_labels):
        owner = [blade_of(s) for s in labels]
        if any(o is None or o >= n_blades for o in owner):
            return None
        groups = [[i for i, o in enumerate(owner) if o == b] for b in range(n_blades)]
        if len({len(g) for g in groups}) != 1 or sum(len(g) for g in groups) != len(labels):
            return None
        perms.append(np.concatenate(groups).astype(int))
    ps, pi, po = perms
    out = []
    idx = (np.arange(n_blades)[:, None] - np.arange(n_blades)[None, :]) % n_blades
    for M, rp, cp in ((sys.A, ps, ps), (sys.B, ps, pi), (sys.C, po, ps), (sys.D, po, pi)):
        M = np.asarray(M)[np.ix_(rp, cp)]
        r, c = M.shape[0] // n_blades, M.shape[1] // n_blades
        blk = M.reshape(n_blades, r, n_blades, c).transpose(0, 2, 1, 3)  # (a, b, r, c)
        first = blk[:, 0]  # A_{a-0} = A_a
        if np.max(np.abs(blk - first[idx]), initial=0.0) > tol * max(np.max(np.abs(M), initial=0.0), 1e-300):
            return None
        out.append(first)
    return (ps, pi, po), tuple(out)


class CirculantMarcher:
    """Exact march of a tuned rotor in travelling-wave coordinates.

    For block-circulant matrices ([A]_{ab} = A_{(a-b) mod N}) the DFT over the blades,
    x_b = Σ_n x̂_n e^{+j2πbn/N}, x̂_n = (1/N) Σ_b x_b e^{-j2πbn/N}, decouples the rotor
    into N wave systems Â_n = Σ_r A_r e^{-j2πrn/N} (eq.21) of the per-blade state size,
    each diagonalised once (only n = 0..N/2: wave N-n is the conjugate of wave n): the
    set-up costs N/2 small eigenproblems instead of one of the whole rotor, and a step
    O(N·s) plus real FFTs over the blades for inputs and outputs.
    The result equals :class:`LinearMarcher`'s (tested).
    """

    def __init__(self, sys: ct.StateSpace, n_blades: int, dt: float, hold: str = "foh",
                 structure=None, max_condition: float = 1e8, block: int = 1024):
        structure = structure or circulant_blocks(sys, n_blades)
        if structure is None:
            raise MarchError("the system is not block-circulant over the blades (a mistuned rotor?)")
        if hold not in HOLDS:
            raise MarchError(f"hold must be one of {HOLDS}, got {hold!r}")
        (self.ps, self.pi, self.po), (Ar, Br, Cr, Dr) = structure
        self.sys, self.n, self.dt, self.block = sys, n_blades, float(dt), int(block)
        # Σ_r X_r e^{-j2πrn/N} for n = 0..N/2 only: the system is real, so wave N-n is the
        # complex conjugate of wave n and real FFTs carry the rest
        f = lambda X: np.fft.rfft(X, axis=0)  # noqa: E731
        Ah, Bh, Ch, self.Dh = f(Ar), f(Br), f(Cr), f(Dr)
        lam, V = np.linalg.eig(Ah)  # (N, s), (N, s, s)
        Vi = np.linalg.inv(V)
        cond = np.linalg.norm(V, axis=(1, 2)) * np.linalg.norm(Vi, axis=(1, 2))
        if not np.all(np.isfinite(cond)) or np.max(cond) > max_condition:
            raise MarchError("a wave system is (nearly) defective; use LinearMarcher")
        self.a = lam.reshape(-1)
        self.lam, g0, g1 = phi_factors(self.a, self.dt)
        g0, g1 = g0.reshape(lam.shape), g1.reshape(lam.shape)
        VB = Vi @ Bh  # (N, s, m)
        self.G0 = g0[:, :, None] * VB
        self.G1 = (g1[:, :, None] * VB) if hold == "foh" else np.zeros_like(VB)
        self.CV, self.V, self.Vi = Ch @ V, V, Vi

    def _modal(self, W: NDArray, z0: NDArray, nt: int) -> NDArray:
        """Modal coordinates z (n_modes, n_t) of z_{k+1} = λ z_k + W_k: the compiled scan (each
        complex mode a 2×2 rotation block on (Re z, Im z)) when available, else the numpy one."""

        lib = _kernels.library()
        if lib is None:
            self.kernel = "numpy"
            return self._modal_numpy(W, z0, nt)
        self.kernel = "compiled"
        n = W.shape[0]
        steps = nt - 1
        if getattr(self, "_rot", None) is None:
            lam = self.lam
            blk = np.empty((n, 2, 2))
            blk[:, 0, 0] = blk[:, 1, 1] = lam.real
            blk[:, 0, 1], blk[:, 1, 0] = -lam.imag, lam.imag
            self._rot = (np.arange(0, 2 * n + 1, 2, dtype=np.int32), np.ascontiguousarray(blk.ravel()),
                         np.ascontiguousarray(4 * np.arange(n, dtype=np.int32)))
        off, phi, poff = self._rot
        Wt = np.ascontiguousarray(W[:, :steps].T, dtype=complex)  # (steps, n), time-major
        r = np.array(z0, dtype=complex)
        R = np.empty((steps, n), dtype=complex)
        P = _kernels.ptr
        lib.cs_scan(2 * n, n, P(off), P(phi), P(poff), 0, None, P(Wt), steps, P(r), P(R))
        Z = np.empty((n, nt), dtype=complex)
        Z[:, 0] = z0
        Z[:, 1:] = R.T
        return Z

    def _modal_numpy(self, W: NDArray, z0: NDArray, nt: int) -> NDArray:
        """Modal coordinates z (n_modes, n_t) of z_{k+1} = λ z_k + W_k (numpy).

        The record is cut into n_c chunks of m ≈ √n_t steps.  First the response of
        every chunk from a zero start is marched, all chunks at once (m vectorised
        steps); then the chunks' initial states are handed over (n_c vectorised
        steps); finally λ^j z_c is added.  Only non-negative powers of λ appear,
        so no stable mode overflows, and Python loops over ~2√n_t time steps.
        """
        n = W.shape[0]
        steps = nt - 1
        m = max(1, int(np.ceil(np.sqrt(steps))))
        nc = -(-steps // m)
        Wp = np.zeros((n, nc * m), dtype=complex)
        Wp[:, :steps] = W
        Wr = np.ascontiguousarray(Wp.reshape(n, nc, m).transpose(2, 0, 1))  # (m, n, nc), time-major
        lam = self.lam[:, None]
        F = np.empty((m + 1, n, nc), dtype=complex)
        F[0] = 0.0
        for j in range(m):  # inside every chunk at once (contiguous slices)
            np.multiply(lam, F[j], out=F[j + 1])
            F[j + 1] += Wr[j]
        last = np.ascontiguousarray(F[m].T)  # (nc, n): response after m steps from zero
        zc = np.empty((nc + 1, n), dtype=complex)
        zc[0] = z0
        lam_m = np.exp(self.a * self.dt * m)
        for c in range(nc):  # hand-over between chunks
            np.multiply(lam_m, zc[c], out=zc[c + 1])
            zc[c + 1] += last[c]
        powers = np.exp(self.a[None, :] * (self.dt * np.arange(m))[:, None])  # (m, n): λ^j, j < m
        Zt = F[:m] + powers[:, :, None] * zc[:nc].T[None, :, :]  # (m, n, nc)
        Z = Zt.transpose(1, 2, 0).reshape(n, nc * m)
        return np.concatenate([Z, zc[nc][:, None]], axis=1)[:, :nt]

    path = "travelling-wave"
    kernel = "numpy"

    def run(self, U: NDArray, x0: NDArray | None = None, return_states: bool = True,
            outputs: Sequence[int] | None = None) -> tuple[NDArray, NDArray | None]:
        """Outputs (n_req, n_t) and states (n_states, n_t), in the system's own signal order
        (``outputs``: indices of the outputs wanted, default all)."""
        n = self.n
        U = np.asarray(U, dtype=float)
        nt = U.shape[1]
        ns, s = self.sys.nstates, self.sys.nstates // n
        p = self.CV.shape[1]
        nw = self.CV.shape[0]  # waves kept: n = 0..N/2
        Uh = np.fft.rfft(U[self.pi].reshape(n, -1, nt), axis=0) / n  # û_n = (1/N) Σ_b u_b e^{-j2πbn/N}
        if x0 is None:
            z = np.zeros(nw * s, dtype=complex)
        else:
            xb = np.asarray(x0, dtype=float)[self.ps].reshape(n, s)
            z = np.einsum("nij,nj->ni", self.Vi, np.fft.rfft(xb, axis=0) / n).reshape(-1)
        Yh = np.empty((nw, p, nt), dtype=complex)
        Xh = np.empty((nw, s, nt), dtype=complex) if return_states else None
        for k0 in range(0, max(nt - 1, 1), self.block):
            k1 = min(k0 + self.block, nt - 1)
            u = Uh[:, :, k0:k1 + 1]
            W = self.G0 @ u[:, :, :-1] + self.G1 @ np.diff(u, axis=2)
            Z = self._modal(W.reshape(nw * s, -1), z, k1 - k0 + 1).reshape(nw, s, -1)
            Yh[:, :, k0:k1 + 1] = self.CV @ Z + self.Dh @ u
            if return_states:
                Xh[:, :, k0:k1 + 1] = self.V @ Z
            z = Z[:, :, -1].reshape(-1)
        Y = np.empty((n * p, nt))
        Y[self.po] = (np.fft.irfft(Yh, n=n, axis=0) * n).reshape(-1, nt)  # y_b = Σ_n ŷ_n e^{+j2πbn/N}
        X = None
        if return_states:
            X = np.empty((ns, nt))
            X[self.ps] = (np.fft.irfft(Xh, n=n, axis=0) * n).reshape(-1, nt)
        if outputs is not None:
            Y = Y[np.asarray(outputs, dtype=int)]
        return Y, X
