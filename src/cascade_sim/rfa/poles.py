"""Complex-pole rational fits per travelling wave (issue 22): the family for compressible rotors.

Why.  The real lag roots of :mod:`cascade_sim.rfa` are shared by every interblade phase.
A compressible cascade's coefficients have square-root branch points at the acoustic
cut-on frequencies, which sit at a different k for every β: no set of real roots shared
by all β follows them (fan14: 93 % of max |Q| with 4 roots, 67 % with 12).  Here every
travelling wave gets its own poles, complex, placed where its data need them.

Model (seed eq.72-73 generalised; p = sb/U, p = jk on the imaginary axis)::

    Q_n(p) ≈ A0_n + A1_n p + A2_n p² + Σ_{m=1}^{M_n} R_{n,m} p/(p − a_{n,m}),   Re a_{n,m} < 0

for the wave β_n = 2πn/N, with complex A0_n, A1_n, A2_n, R_{n,m} (rows: the forces,
columns: the inputs of the wave's matrix; every entry shares the wave's poles).  The lag
basis p/(p − a) vanishes at p = 0, so Q_n(0) = A0_n: the k = 0 value is exact (issue 10's
steady handling gives A0_n).  ``proper`` fits (the gust) have no A1, A2.

Realness.  Q_n is not the response of a real operator; its value at negative frequency is
the partner wave's, Q_n(−jk) = conj Q_{N−n}(jk) (eq.20-21).  Wave n is therefore fitted
on the two-sided grid p = ±jk — the negative side supplied by conj Q_{N−n}(jk) — and the
partner's model is its conjugate, Q_{N−n}(p) = conj Q_n(conj p) (poles conj a_{n,m}).  The
self-conjugate waves n = 0 and n = N/2 (β = 0, π) are real operators: their pole sets are
closed under conjugation (conjugate pairs and real poles), their A's real.

Poles.  AAA (Nakatsukasa, Sète & Trefethen 2018; ``scipy.interpolate.AAA``) on a fixed
combination of the wave's entries gives the starting poles, relaxed vector fitting
(Gustavsen & Semlyen 1999; Gustavsen 2006) with every entry of the wave's matrix moves
them to poles common to all entries; unstable poles are reflected into the left half
plane (counted in :attr:`WaveFit.reflected`) and a damping floor Re a ≤ −ζ_min|a| is
imposed; after the fit every pole is checked to lie strictly in the left half plane
(:class:`~cascade_sim.errors.FitError` otherwise).  Residues and A1, A2 (A0 when free) by
linear least squares with the poles fixed.

Order.  The fewest poles M_n (1, 2, ... up to ``max_poles``) whose fit meets the aim
:data:`AIM` × ``tol`` on every entry of both waves of the pair (the margin keeps the model
within ``tol`` between the fitted k; a wave that cannot reach the aim keeps the best order
meeting ``tol``): the error of entry e is |Q_fit − Q| at every
fitted k, relative to that entry's largest |Q| over the fitted k (floored at a tenth of
the wave's largest entry, so that a nearly vanishing coefficient is held to the wave's
scale).  No order up to the cap meeting it raises FitError naming the wave, the k of the
worst error and the error reached.

Realisation (:meth:`WaveFit.state_space`).  Each wave gets a realisation with c states
per pole (c the input columns: z_{n,m} = p/(p − a_{n,m}) ũ_n, the seed's eq.74 per pole),
padded to the same size n_x per wave with decoupled states (pole −1, neither driven nor
seen).  Pair waves use the complex diagonal form; a self-conjugate wave's conjugate pair
(a, ā) uses the real coordinates (Re z, Im z) (the conjugate-pair similarity).  The
blade-coordinate states are x_b = Σ_n e^{jβ_n b} z_n (the inverse DFT, again the
conjugate-pair similarity, now between waves n and N − n), real, and the matrices are
block circulant with real blocks X_r = (1/N) Σ_n X_n e^{+jβ_n r} (eq.20): the same
``LagStateSpace`` as the real families, with A, B0, B1 given per r (shape (N, ·, ·))
instead of per blade.

References
----------
Gustavsen, B., Semlyen, A. (1999) Rational approximation of frequency domain responses by
vector fitting, IEEE Trans. Power Delivery 14(3), 1052-1061.
Gustavsen, B. (2006) Improving the pole relocating properties of vector fitting, IEEE Trans.
Power Delivery 21(3), 1587-1592 (relaxed vector fitting).
Nakatsukasa, Y., Sète, O., Trefethen, L.N. (2018) The AAA algorithm for rational
approximation, SIAM J. Sci. Comput. 40(3), A1494-A1522.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import lapack as _lapack

from ..errors import FitError
from ..limits import MAX_WAVE_POLES
from .aaa import aaa_pole_sequence
from .fit import LagStateSpace

__all__ = ["WaveFit", "fit_waves", "DEFAULT_TOL", "MAX_POLES", "DAMPING_FLOOR", "wave_error_scale"]

#: default tolerance: 1 % of each coefficient's largest |Q_β| over the fitted k
DEFAULT_TOL = 0.01
#: the order search aims at AIM × tol at the fitted k, so that the model meets tol between
#: them too (the tolerance's claim is over k ≤ k_max, not at the points only).  Measured on
#: fan14_supersonic's operator fit aimed at tol itself: 0.997 % at the gust grid's points and
#: 1.05 % at held-out midpoints (wave 11, 0.0075 from its cut-on), a ratio of 1.053; the
#: verification case ``fan14_supersonic_operator`` checks the held-out k.  A wave that
#: cannot reach the aim up to the cap keeps the best order meeting tol (FitError only above tol).
AIM = 0.9
#: the most poles per wave
MAX_POLES = 24
#: the damping floor: every pole has Re a ≤ −DAMPING_FLOOR·|a|
DAMPING_FLOOR = 1e-4
#: the pole of the padding states (decoupled, neither driven nor observed)
PAD_POLE = -1.0
#: relative floor of an entry's error scale (a tenth of the wave's largest entry)
SCALE_FLOOR = 0.1
#: floor of the least-squares weights' local scale, relative to the entry's error scale
REL_WEIGHT_FLOOR = 0.05
_VF_ITER = 4
#: a relocation to a tolerance gives up once its best error after a VF step is still above
#: GIVE_UP × tol: such a probe does not come below tol in the steps left (measured on fan14 and
#: compressor24_m07 before the descent: the same orders and errors as running every step, 19 % /
#: 24 % fewer VF steps); a wave whose search then misses tol is searched again without it
GIVE_UP = 3.0
#: relocation steps of a descent probe (:func:`_descend`): on fan14 the probes that met tol
#: did so within 2 steps (13 of 14; 9 with none), those that missed ran all 4 to 1-1.7 tol
DESCENT_ITER = 2
#: a pole's distance from the imaginary axis is at least RESOLVE × the local k spacing
RESOLVE = 0.25


def wave_error_scale(data: NDArray) -> NDArray[np.float64]:
    """The error scale of every entry of every wave: max_k |Q_{n,e}| floored at
    :data:`SCALE_FLOOR` × the wave's largest entry (shape ``data.shape[1:]``)."""
    a = np.abs(data).max(axis=0)                     # (N, R, c)
    wmax = a.reshape(a.shape[0], -1).max(axis=1)
    floor = SCALE_FLOOR * wmax.reshape((-1,) + (1,) * (a.ndim - 1))
    s = np.maximum(a, floor)
    return np.where(s > 0, s, 1.0)


@dataclass
class WaveFit:
    """A per-wave complex-pole fit of travelling-wave data (module docstring).

    Attributes
    ----------
    k : ndarray (n_k,)
        The fitted reduced frequencies (k ≥ 0; the model is also fitted at −k, through
        the partner wave).
    data : ndarray (n_k, N, R, c)
        Q(β_n, k) on the grid.
    A0, A1, A2 : ndarray (N, R, c), complex
        Polynomial terms per wave (A1 = A2 = 0 when ``proper``).
    poles : list of ndarray
        Per wave n, the M_n poles a_{n,m} in p (Re < 0).  A self-conjugate wave's are
        ordered [real..., a₁, ā₁, a₂, ā₂, ...].
    residues : list of ndarray
        Per wave n, R_{n,m}, shape (M_n, R, c).
    proper : bool
        No A1, A2 (the gust column: no ẇ input).
    tol : float
        The tolerance the order was chosen to.
    reflected : int
        Unstable poles reflected into the left half plane during the fit.
    weights : ndarray (n_k,) or None
        Per-k least-squares weights (noise), None for uniform.
    method : str
        ``"poles"``.
    valid : ndarray of bool (n_k, N) or None
        Per k and wave, whether the data hold that wave there (an operator that refused one
        wave at a k gives the others: :func:`fit_waves`); None: every wave at every k.
    """

    k: NDArray
    data: NDArray
    A0: NDArray
    A1: NDArray
    A2: NDArray
    poles: list
    residues: list
    proper: bool = False
    tol: float = DEFAULT_TOL
    reflected: int = 0
    weights: NDArray | None = None
    method: str = "poles"
    info: dict = field(default_factory=dict)
    influence_fit: None = None
    check: NDArray | None = None
    valid: NDArray | None = None
    # filled by __post_init__
    error: NDArray = field(default=None, repr=False)
    norm_error: NDArray = field(default=None, repr=False)
    wave_norm_error: NDArray = field(default=None, repr=False)
    wave_error: NDArray = field(default=None, repr=False)
    wave_k: NDArray = field(default=None, repr=False)
    rms_norm: float = math.nan
    max_norm: float = math.nan

    def __post_init__(self) -> None:
        err = self.evaluate(1j * self.k) - self.data
        self.error = err
        scale = np.abs(self.data).max(axis=0)
        self.norm_error = np.abs(err) / np.where(scale > 0, scale, 1.0)   # per coefficient (as rfa)
        self.wave_norm_error = np.abs(err) / wave_error_scale(self.data)[None]
        e = self.wave_norm_error.reshape(self.k.size, self.n_waves, -1).max(axis=2)  # (n_k, N)
        if self.check is not None:   # the tolerance's points (a table's own), not the points between
            e = np.where(np.asarray(self.check, bool)[:, None], e, 0.0)
        if self.valid is not None:   # a wave's error at the k it has only
            e = np.where(np.asarray(self.valid, bool), e, 0.0)
        self.wave_error = e.max(axis=0)
        self.wave_k = self.k[np.argmax(e, axis=0)]
        if self.valid is None:
            self.rms_norm = float(np.sqrt(np.mean(self.norm_error ** 2)))
            self.max_norm = float(self.norm_error.max())
            return
        v = np.asarray(self.valid, bool)
        ne = np.where(v.reshape(v.shape + (1,) * (self.norm_error.ndim - 2)), self.norm_error, 0.0)
        self.rms_norm = float(np.sqrt(np.sum(ne ** 2) / (np.sum(v) * ne[0, 0].size)))
        self.max_norm = float(ne.max())

    # -- sizes ------------------------------------------------------------------
    @property
    def shape(self) -> tuple:
        """Trailing shape of the data (N, R, c)."""
        return tuple(self.data.shape[1:])

    @property
    def n_waves(self) -> int:
        return int(self.data.shape[1])

    @property
    def n_inputs(self) -> int:
        return int(self.data.shape[-1])

    @property
    def poles_per_wave(self) -> NDArray[np.int64]:
        """M_n, the poles of every wave."""
        return np.array([p.size for p in self.poles], dtype=int)

    @property
    def wave_states(self) -> NDArray[np.int64]:
        """States of every wave's realisation before padding: M_n·c."""
        return self.poles_per_wave * self.n_inputs

    @property
    def n_states(self) -> int:
        """Lag states per blade of the realisation: max_n M_n·c (every wave padded to it)."""
        return int(self.wave_states.max(initial=0))

    @property
    def n_lags(self) -> int:
        """The largest pole count of a wave."""
        return int(self.poles_per_wave.max(initial=0))

    @property
    def lag_roots(self) -> NDArray[np.complex128]:
        """Every pole of every wave (p-plane), concatenated."""
        return np.concatenate([np.asarray(p, complex) for p in self.poles]) if self.poles else np.zeros(0, complex)

    @property
    def D(self) -> NDArray[np.complex128]:
        """Every residue (for the amplitude check), shape (Σ M_n, R, c)."""
        return np.concatenate(self.residues) if self.residues else np.zeros((0,) + self.shape[1:], complex)

    @property
    def is_complex(self) -> bool:
        return True

    # -- evaluation -------------------------------------------------------------
    def evaluate(self, p: ArrayLike) -> NDArray[np.complex128]:
        """Q_n(p) of every wave, shape (n_p, N, R, c) (p = jk on the imaginary axis)."""
        p = np.atleast_1d(np.asarray(p, dtype=complex)).ravel()
        out = (self.A0[None] + p[:, None, None, None] * self.A1[None]
               + (p ** 2)[:, None, None, None] * self.A2[None]).astype(complex)
        for n, (a, r) in enumerate(zip(self.poles, self.residues)):
            if a.size:
                phi = p[:, None] / (p[:, None] - a[None, :])          # (n_p, M)
                out[:, n] += np.einsum("pm,mij->pij", phi, r)
        return out

    # -- realisation ------------------------------------------------------------
    def wave_statespace(self, n: int, scale: float = 1.0, form: str | None = None, pad: bool = True):
        """The realisation of wave n in its own (complex for pair waves, real for the
        self-conjugate ones) coordinates: (A, B0, B1, C, D0, D1, D2), ẋ = A x + B0 ũ + B1 ũ̇,
        f̃ = C x + D0 ũ + D1 ũ̇ + D2 ũ̈ (t = τ b/U with ``scale`` = U/b).

        Rate form (motion, seed eq.74 per pole): (b/U)ż = a z + (b/U)ũ̇, f̃ += R z.  Proper
        form (``proper`` fits, the gust): p/(p − a) = 1 + a/(p − a), (b/U)ż = a z + ũ,
        f̃ += R a z and D0 += R.  A conjugate pair (a, ā) of a self-conjugate wave with
        real input: y = (Re z, Im z), (b/U)ẏ = [[σ, −ω], [ω, σ]] y + [ũ̇, 0], output
        R z + R̄ z̄ = 2 Re R y₁ − 2 Im R y₂.
        """
        if form not in (None, "rate", "proper"):
            raise FitError(f"state_space form must be 'rate' or 'proper', got {form!r}")
        if form is None or self.proper:
            # a proper fit's columns are driven by u itself in either form (as rfa's proper columns)
            form = "proper" if self.proper else "rate"
        N, R, c = self.shape
        a, res = self.poles[n], self.residues[n]
        self_conj = (-n) % N == n
        nx = self.n_states if pad else a.size * c
        dt = float if self_conj else complex
        A = np.zeros((nx, nx), dt); E = np.zeros((nx, c), dt); C = np.zeros((R, nx), dt)
        D0 = (self.A0[n].real if self_conj else self.A0[n]).astype(dt).copy()
        eye = np.eye(c)
        prop = form == "proper"
        i, m = 0, 0
        while m < a.size:
            am, rm = a[m], res[m]
            if self_conj and abs(am.imag) > 0:
                # conjugate pair (a, ā) at m, m+1: real coordinates (Re z, Im z)
                sg, om = am.real, am.imag
                blk = slice(i, i + c), slice(i + c, i + 2 * c)
                A[blk[0], blk[0]] = sg * eye; A[blk[0], blk[1]] = -om * eye
                A[blk[1], blk[0]] = om * eye; A[blk[1], blk[1]] = sg * eye
                E[blk[0]] = eye
                w = rm * am if prop else rm
                C[:, blk[0]] = 2 * w.real; C[:, blk[1]] = -2 * w.imag
                if prop:
                    D0 = D0 + 2 * rm.real
                i += 2 * c; m += 2
            else:
                val = am.real if self_conj else am
                r_ = rm.real if self_conj else rm
                sl = slice(i, i + c)
                A[sl, sl] = val * eye
                E[sl] = eye
                C[:, sl] = r_ * val if prop else r_
                if prop:
                    D0 = D0 + r_
                i += c; m += 1
        for j in range(i, nx):            # padding: decoupled, undriven, unobserved
            A[j, j] = PAD_POLE
        A = scale * A
        if prop:
            B0, B1 = scale * E, np.zeros_like(E)
        else:
            B0, B1 = np.zeros_like(E), E
        D1 = self.A1[n] / scale
        D2 = self.A2[n] / scale ** 2
        if self_conj:
            D1, D2 = D1.real, D2.real
        return A, B0, B1, C, D0, D1, D2

    def state_space(self, scale: float = 1.0, form: str | None = None) -> LagStateSpace:
        """The real blade-coordinate realisation as influence-coefficient blocks (module
        docstring): A, B0, B1 of shape (N, n_x, n_x), (N, n_x, c); C (N, R, n_x); D0, D1, D2
        (N, R, c); the rotor's matrices are their block-circulants (eq.19).

        Parameters
        ----------
        scale : float
            U/b for dimensional time (1: reduced time τ).
        form : {"rate", "proper"}, optional
            Default "proper" for a proper fit, "rate" otherwise.
        """
        if not (np.isfinite(scale) and scale > 0):
            raise FitError(f"state_space scale (U/b) must be a positive finite number, got {scale!r}")
        N = self.n_waves
        waves = [self.wave_statespace(n, scale, form) for n in range(N)]
        out = []
        for j in range(7):
            X = np.stack([np.asarray(w[j], dtype=complex) for w in waves])   # (N, ...)
            Xr = np.fft.ifft(X, axis=0)                     # X_r = (1/N) Σ_n X_n e^{+j2πnr/N}
            big = float(np.abs(Xr).max(initial=0.0))
            if np.abs(Xr.imag).max(initial=0.0) > 1e-9 * max(big, 1e-300):
                raise FitError("the per-wave fits are not conjugate-symmetric (Q_{N-n} = conj Q_n): "
                               "the blade-coordinate realisation would be complex")
            out.append(Xr.real.copy())
        A, B0, B1, C, D0, D1, D2 = out
        return LagStateSpace(A=A, B0=B0, B1=B1, C=C, D0=D0, D1=D1, D2=D2, scale=float(scale),
                             form=form or ("proper" if self.proper else "rate"), shape=self.shape)

    def report(self) -> dict:
        """Poles, states and errors per wave (JSON-ready: complex as [re, im])."""
        N = self.n_waves
        aim = self.info.get("aim")
        return {"method": self.method, "tol": float(self.tol),
                "aim": None if aim is None else float(aim),
                "missed_aim": list(self.info.get("missed_aim", [])),
                "poles_per_wave": self.poles_per_wave.tolist(),
                "states_per_wave": self.wave_states.tolist(),
                "states_per_blade": self.n_states,
                "wave_error": [float(x) for x in self.wave_error],
                "wave_error_k": [float(x) for x in self.wave_k],
                "worst_wave": int(np.argmax(self.wave_error)),
                "worst_error": float(self.wave_error.max()),
                "reflected_poles": int(self.reflected),
                "least_damping": float(max((float(a.real.max()) for a in self.poles if a.size), default=-1.0)),
                "poles": [[[float(z.real), float(z.imag)] for z in self.poles[n]] for n in range(N)]}

    def summary(self) -> str:
        return (f"poles: {self.poles_per_wave.tolist()} per wave, {self.n_states} states/blade, "
                f"worst wave error {self.wave_error.max():.3e} (wave {int(np.argmax(self.wave_error))}, "
                f"k = {self.wave_k[int(np.argmax(self.wave_error))]:.4g})")


# ---------------------------------------------------------------------------------- fitting
def _stabilise(a: NDArray, floor: float, spacing=None) -> tuple[NDArray, int]:
    """Reflect unstable poles (Re a > 0 → −Re a) and impose Re a ≤ −floor·|a| and
    Re a ≤ −RESOLVE·h(|Im a|), h the data's local k spacing there (a pole closer to the
    axis than the points are apart makes a peak the data cannot see)."""
    a = np.asarray(a, complex).copy()
    bad = a.real > 0
    a[bad] = -a[bad].real + 1j * a[bad].imag
    lim = -floor * np.maximum(np.abs(a), 1e-8)
    if spacing is not None:
        lim = np.minimum(lim, -RESOLVE * spacing(np.abs(a.imag)))
    a = np.where(a.real > lim, lim + 1j * a.imag, a)
    return a, int(bad.sum())


def _conj_close(a: NDArray, rtol: float = 1e-7) -> NDArray:
    """A self-conjugate wave's pole set closed under conjugation: [real..., a₁, ā₁, ...]."""
    a = np.asarray(a, complex)
    thr = rtol * np.maximum(np.abs(a), 1e-12)
    real = np.sort(a[np.abs(a.imag) <= thr].real)
    up = a[a.imag > thr]
    up = up[np.argsort(up.imag)]
    pairs = np.column_stack([up, up.conj()]).ravel() if up.size else np.zeros(0, complex)
    return np.concatenate([real.astype(complex), pairs])


def _basis(p: NDArray, a: NDArray, npoly: int, free: bool) -> NDArray:
    cols = [p[:, None] / (p[:, None] - a[None, :])]
    if free:
        cols.append(np.ones((p.size, 1)))
    for d in range(1, npoly + 1):
        cols.append((p ** d)[:, None])
    return np.hstack(cols)


def _solve(Phi: NDArray, Y: NDArray, w: NDArray, factors: bool = False):
    """Weighted complex least squares for every column of Y (rows weighted by w, (n_pts, n_e)):
    per entry e the column-scaled Φ·w_e (Φ has full column rank: distinct poles and the
    polynomial columns) by Householder QR (LAPACK zgeqrf) of the augmented [Φ·w_e | Y_e·w_e]:
    its last column above the diagonal is Qᴴ(Y_e·w_e), so x_e = R₁₁⁻¹ r₁₂ without forming Q.

    With ``factors``, returns (x, factors) with the entries' Householder factors (reflectors
    and τ, for :func:`_vf_step` to continue the same QR); factors is None when Φ·w is
    numerically rank-deficient (coincident poles), where the SVD's least squares is used."""
    cs = np.linalg.norm(Phi, axis=0)
    cs = np.where(cs > 0, cs, 1.0)
    n_pts, n_b = Phi.shape
    n_e = Y.shape[1]
    Pw = Phi / cs
    x = np.full((n_e, n_b), np.nan, complex)
    fac = []
    if n_pts > n_b:
        with np.errstate(all="ignore"):
            for e in range(n_e):
                aug = np.empty((n_pts, n_b + 1), complex, order="F")
                aug[:, :n_b] = Pw * w[:, e:e + 1]
                aug[:, n_b] = Y[:, e] * w[:, e]
                qr, tau, _, info = _lapack.zgeqrf(aug, lwork=64 * (n_b + 1), overwrite_a=1)
                R = np.triu(qr[:n_b, :n_b])
                if info == 0 and np.all(np.diag(R) != 0):
                    x[e] = np.linalg.solve(R, qr[:n_b, n_b])
                fac.append((qr, tau))
    if not np.all(np.isfinite(x)):            # rank-deficient (coincident poles): the SVD's least squares
        out = np.empty((n_b, n_e), complex)
        for e in range(n_e):
            out[:, e] = np.linalg.lstsq(Pw * w[:, e:e + 1], Y[:, e] * w[:, e], rcond=None)[0] / cs
        return (out, None) if factors else out
    out = x.T / cs[:, None]
    return (out, fac) if factors else out


def _vf_step(p, Y, w, a, npoly, free, factors=None):
    """One relaxed vector-fitting pole relocation (Gustavsen 2006) with all entries sharing
    the poles: Σ c_e/(p−a) + d_e + poly_e − Y_e (Σ c̃/(p−a) + d̃) = 0, Re Σ_i σ(p_i) = n.

    Solved in the fast form (Deschrijver et al. 2008): every entry's own unknowns (c_e, d_e,
    poly_e) are eliminated by one batched QR of its block [own | −Y_e·(cauchy, 1)], leaving
    the (M + 1)-row block R₂₂ of each entry for the shared σ unknowns (c̃, d̃); the stacked
    R₂₂ and the relaxation row are the least-squares problem of the full system's σ part.

    ``factors`` (from :func:`_solve` on the same poles, Y and w): the QR of each entry's
    [Φ·w_e | ·] is continued instead of redone: Φ = (p/(p − a), [1], p, p²) spans the own
    basis (less the constant when Q(0) is fixed, which then leads the rest), so R₂₂ is the R
    of Q₁ᴴ[(1·w_e), σ_e] below Φ's rows (LAPACK zunmqr, then a QR of that block), equal to
    the one-block QR's R₂₂ up to its rows' phases, which the σ problem does not see."""
    n_pts, n_e = Y.shape
    M = a.size
    n_own = M + 1 + npoly
    if n_pts < n_own + M + 1:
        return None
    cauchy = 1.0 / (p[:, None] - a[None, :])                       # (n_pts, M)
    if factors is not None and M + npoly + int(free) > 0:     # Φ has columns to continue from
        red, wt = _vf_reduced(p, Y, w, cauchy, npoly, free, factors)
    else:
        red, wt = _vf_reduced_full(p, Y, w, cauchy, npoly)
    relax = np.zeros((1, M + 1), complex)
    relax[0, :M] = cauchy.sum(axis=0).real
    relax[0, -1] = n_pts
    big = np.vstack([red, wt * relax / n_pts])
    b = np.zeros(big.shape[0], complex)
    b[-1] = wt
    cs = np.linalg.norm(big, axis=0)
    cs = np.where(cs > 0, cs, 1.0)
    x = np.linalg.lstsq(big / cs, b, rcond=None)[0] / cs
    ct, dt = x[:M], x[-1]
    if not np.isfinite(dt) or abs(dt) < 1e-8:
        return None
    z = np.linalg.eigvals(np.diag(a) - np.outer(np.ones(M), ct) / dt)
    return z if np.all(np.isfinite(z)) else None


def _vf_reduced_full(p, Y, w, cauchy, npoly):
    """R₂₂ of every entry (stacked) and ‖[own | σ]‖_F / n_pts by one QR of each entry's block."""
    n_pts, n_e = Y.shape
    M = cauchy.shape[1]
    n_own = M + 1 + npoly
    wT = w.T                                                       # (n_e, n_pts)
    mY = -Y.T
    # the block [own | σ] of every entry, filled in place: own = (cauchy, 1, p, p²)·w_e,
    # σ = −Y_e·(cauchy, 1)·w_e
    blk = np.empty((n_e, n_pts, n_own + M + 1), complex)
    blk[:, :, :M] = cauchy[None] * wT[:, :, None]
    blk[:, :, M] = wT
    for d in range(1, npoly + 1):
        blk[:, :, M + d] = p ** d * wT
    blk[:, :, n_own:n_own + M] = (mY[:, :, None] * cauchy[None]) * wT[:, :, None]
    blk[:, :, -1] = mY * wT
    wt = math.sqrt(np.vdot(blk, blk).real) / n_pts                 # ‖blk‖_F / n_pts
    R = np.linalg.qr(blk, mode="r")                                # (n_e, n_own + M + 1, ...)
    return R[:, n_own:, n_own:].reshape(-1, M + 1), wt


def _vf_reduced(p, Y, w, cauchy, npoly, free, factors):
    """R₂₂ of every entry (stacked) and ‖[own | σ]‖_F / n_pts, continuing :func:`_solve`'s QR."""
    n_pts, n_e = Y.shape
    M = cauchy.shape[1]
    lead = 0 if free else 1
    nb = M + 1 + npoly - lead
    red = np.empty((n_e, M + 1, M + 1), complex)
    ss = 0.0
    for e in range(n_e):
        qr, tau = factors[e]
        C = np.empty((n_pts, lead + M + 1), complex, order="F")
        if lead:
            C[:, 0] = w[:, e]
        C[:, lead:lead + M] = (-Y[:, e:e + 1] * cauchy) * w[:, e:e + 1]
        C[:, -1] = -Y[:, e] * w[:, e]
        ss += np.vdot(C[:, lead:], C[:, lead:]).real
        cq, _, _ = _lapack.zunmqr("L", "C", qr[:, :nb], tau[:nb], C, lwork=64 * C.shape[1], overwrite_c=1)
        red[e] = np.linalg.qr(cq[nb:], mode="r")[lead:, lead:]
    own = (np.abs(cauchy) ** 2).sum(axis=1) + 1.0 + sum(np.abs(p) ** (2 * d) for d in range(1, npoly + 1))
    ss += float(np.sum(w ** 2 * own[:, None]))
    return red.reshape(-1, M + 1), math.sqrt(ss) / n_pts


def _wave_problem(k, data, n, weights, check=None, scale=None, valid=None):
    """The two-sided grid of wave n: p = jk (wave n) and p = −jk, k > 0 (conj of the partner);
    with ``valid`` (n_k, N) only the k each side's wave holds."""
    N = data.shape[1]
    q = (-n) % N
    pos = k > 0
    p = np.concatenate([1j * k, -1j * k[pos]])
    Hn = data[:, n].reshape(k.size, -1)
    Hq = np.conj(data[pos, q].reshape(int(pos.sum()), -1))
    H = np.concatenate([Hn, Hq])
    sc = wave_error_scale(data) if scale is None else scale
    s = np.concatenate([np.broadcast_to(sc[n].ravel(), Hn.shape), np.broadcast_to(sc[q].ravel(), Hq.shape)])
    wk = np.ones(k.size) if weights is None else np.asarray(weights, float)
    wk = np.sqrt(wk / wk.mean())
    # least-squares weights: relative to the local size of each coefficient (floored at
    # REL_WEIGHT_FLOOR of its scale), so that the small low-k values — those that set the
    # flutter roots at low reduced frequency, Q = k²ℓ — are fitted as closely as the large ones
    loc = np.maximum(np.abs(H), REL_WEIGHT_FLOOR * s)
    w = np.concatenate([wk, wk[pos]])[:, None] / loc
    chk = np.ones(k.size, bool) if check is None else np.asarray(check, bool)
    chk = np.concatenate([chk, chk[pos]])
    if valid is not None:
        use = np.concatenate([valid[:, n], valid[pos, q]])
        p, H, s, w, chk = p[use], H[use], s[use], w[use], chk[use]
    return p, H, s, w, q == n, chk


def _aaa_poles(x: NDArray, y: NDArray, M: int) -> NDArray | None:
    """The M poles of ``scipy.interpolate.AAA``'s type (M, M) approximation of y(x), or None
    (the full search's start: scipy's run differs from :func:`_aaa_sequence`'s where the
    Loewner matrix is ill-conditioned, which it column-normalises)."""
    from scipy.interpolate import AAA

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            a = np.asarray(AAA(x, y, rtol=0.0, max_terms=M + 1, clean_up=False).poles(), complex)
    except Exception:  # noqa: BLE001 - AAA can fail on degenerate data; other starts remain
        return None
    a = a[np.isfinite(a)]
    return a if a.size == M else None


def _vf_start(p: NDArray, M: int, self_conj: bool) -> NDArray:
    """Gustavsen's start: weakly damped poles spread over the data's frequencies."""
    kk = float(np.abs(p.imag).max())
    if not self_conj:
        om = np.linspace(-kk, kk, M)
        return -0.01 * np.maximum(np.abs(om), 1e-3 * kk) + 1j * om
    om = np.linspace(0, kk, M // 2 + 1)[1:]
    pairs = np.column_stack([-0.01 * om + 1j * om, -0.01 * om - 1j * om]).ravel()
    return np.concatenate([pairs, [-kk / 2] * (M % 2)])


class _Wave:
    """One wave's least-squares problem (:func:`_wave_problem`), its settings, and its AAA
    pole sequences (one greedy run each, on y/p and on y, made when first asked for)."""

    def __init__(self, p, H, s, w, a0, npoly, self_conj, floor, comb, tol, spacing, chk, top):
        self.p, self.H, self.s, self.w, self.a0 = p, H, s, w, a0
        self.npoly, self.self_conj, self.floor, self.comb = npoly, self_conj, floor, comb
        self.tol, self.spacing, self.chk, self.top = tol, spacing, chk, top
        self.free = a0 is None
        self.Y = H if self.free else H - a0[None, :]
        self._seq: dict = {}
        self.give_up: float | None = GIVE_UP      # None: every relocation runs its steps

    def seq(self, over_p: bool):
        """AAA's poles of every order (:func:`_aaa_sequence`), from one run per ``over_p``."""
        if over_p not in self._seq:
            self._seq[over_p] = _aaa_sequence(self.p, self.H, self.s, self.a0, self.comb, self.top, over_p)
        return self._seq[over_p]

    def relocate(self, a, tol: float, vf_iter: int = _VF_ITER):
        """Relaxed VF from the poles ``a`` (stabilised, conjugate-closed for a self-conjugate
        wave), residues by least squares at every iterate, up to ``vf_iter`` relocations or
        the first iterate meeting ``tol``, or the first after a relocation whose best error is
        still above :data:`GIVE_UP` × tol (tol > 0).  Returns (error, poles, coefficients,
        reflected) of the best iterate (the first of equal errors), or None for no start."""
        if a is None:
            return None
        p, Y, s, w, chk = self.p, self.Y, self.s, self.w, self.chk
        a, nref = _stabilise(a, self.floor, self.spacing)
        if self.self_conj:
            a = _conj_close(a)
        best = None
        for it in range(vf_iter + 1):
            Phi = _basis(p, a, self.npoly, self.free)
            coef, fac = _solve(Phi, Y, w, factors=True)
            if self.self_conj:
                coef = _symmetrise(a, coef)
            err = float(np.max((np.abs(Phi @ coef - Y) / s)[chk]))
            if best is None or err < best[0]:
                best = (err, a.copy(), coef.copy(), nref)
            if it == vf_iter or err <= tol or (it > 0 and tol > 0 and self.give_up is not None
                                               and best[0] > self.give_up * tol):
                break
            z = _vf_step(p, Y, w, a, self.npoly, self.free, fac)       # continues the solve's QR
            if z is None:
                break
            a, nr = _stabilise(z, self.floor, self.spacing)
            nref += nr
            if self.self_conj:
                a = _conj_close(a)
        return best

    def start(self, kind, M: int):
        """The poles of a start at order M: ``True``/``False`` the AAA sequence's on y/p / on
        y, ``"scipy/p"``/``"scipy"`` scipy's AAA run to order M on y/p / on y (the full
        search's), ``"spread"`` Gustavsen's."""
        if kind == "spread":
            return _vf_start(self.p, M, self.self_conj)
        if kind in ("scipy/p", "scipy"):
            y = (self.Y / self.s) @ self.comb
            if kind == "scipy":
                return _aaa_poles(self.p, y, M)
            nz = self.p != 0
            return _aaa_poles(self.p[nz], y[nz] / self.p[nz], M)
        return self.seq(kind)[M] if M <= self.top else None

    def relocated(self, kind, M: int):
        """:meth:`relocate` of :meth:`start` (kind, M) to the wave's ``tol``."""
        return self.relocate(self.start(kind, M), self.tol)

    def fit_order(self, M: int):
        """The full search at order M: starts AAA on y/p (Q(0) fixed only: Y/p = A1 + A2 p +
        Σ R/(p − a) is nearly proper, so AAA's (M, M) type needs no spurious far pole for the
        growth of A1 p), AAA on y, Gustavsen's spread, each relocated; the first meeting
        ``tol`` ends it.  Returns the best of them (the first of equal errors), or None."""
        best = None
        for kind in (("scipy", "spread") if self.free else ("scipy/p", "scipy", "spread")):
            res = self.relocated(kind, M)
            if res is not None and (best is None or res[0] < best[0]):
                best = res
            if best is not None and best[0] <= self.tol:
                break
        return best


def _aaa_sequence(p: NDArray, H: NDArray, s: NDArray, A0, comb: NDArray, top: int, over_p: bool):
    """AAA's poles of every order 0 ... top for one wave, from one greedy run
    (:func:`cascade_sim.rfa.aaa.aaa_pole_sequence`) on the combination y = (Y/s)·comb of the
    wave's entries (Y = H − A0 when Q(0) is fixed), or on y/p (``over_p``, Q(0) fixed: with
    the A1 p + A2 p² growth y/p is nearly proper, as :meth:`_Wave.fit_order`'s start)."""
    y = (H / s) @ comb if A0 is None else ((H - A0[None, :]) / s) @ comb
    if not over_p:
        return aaa_pole_sequence(p, y, top)
    nz = p != 0
    return aaa_pole_sequence(p[nz], y[nz] / p[nz], top)


def _search_order(wave: _Wave, lo: int, min_poles: int, guess=None):
    """The fewest poles of one wave meeting ``tol`` (module docstring, Order).

    Fast path: the poles of one AAA run at every order (no relocation) with their residues
    by least squares, M = lo, lo + 1, ... until one meets tol (from a few below ``guess``, the
    order of the wave before, when given: the orders of neighbouring waves are close and
    the bisection below finds any fewer); when none does, AAA's poles at the cap relocated
    by relaxed VF.  Then the fewest poles below the order met which, relocated from AAA's
    poles of their order, still meet tol (bisection over the order: the error falls with M).
    The order met then descends (:func:`_descend`: the weakest pole dropped, the rest
    relocated, while tol is met), and a relocation probe gives up once it is
    :data:`GIVE_UP` × tol off after a step.
    The AAA run is on y/p for a model with the A1 p + A2 p² growth and Q(0) fixed, on y
    otherwise (the gust: y is proper; measured on fan14's gust, y/p needs more poles), and
    on the other of the two when the first misses at the cap (AAA's greedy run stagnates
    near 1 % on some of fan14's gust waves, the other start does not).  When neither meets
    tol, the full search of every order (AAA starts and relocation, :meth:`_Wave.fit_order`).
    Returns (error, poles, coefficients, reflected) of the order chosen, or the best reached
    (error > tol) when none meets it."""
    tol, top = wave.tol, wave.top
    got = None
    first = lo if guess is None else min(max(lo, guess - 3), top)
    primary = wave.a0 is not None and wave.npoly > 0
    for over_p in ((primary, not primary) if wave.a0 is not None else (False,)):
        seq = wave.seq(over_p)
        met = None
        for M in range(first, top + 1):
            if seq[M] is None:
                continue
            res = wave.relocate(seq[M], tol, vf_iter=0)
            if res is not None and (got is None or res[0] < got[0]):
                got = res
            if res is not None and res[0] <= tol:
                met, got = M, res
                break

        def relocated(M):
            if seq[M] is None or seq[M].size == 0:
                return None
            return wave.relocated(over_p, M)

        if met is None and top >= lo:         # AAA alone misses at every order: relocated at the cap
            res = relocated(top)
            if res is not None and (got is None or res[0] < got[0]):
                got = res
            if res is not None and res[0] <= tol:
                met = top
        if met is None:
            continue
        lo_b, hi_b = min_poles, met          # bisection: the fewest relocated poles meeting tol
        while lo_b < hi_b:
            M = (lo_b + hi_b) // 2
            res = relocated(M)
            if res is not None and res[0] <= tol:
                got, hi_b = res, M
            else:
                lo_b = M + 1
        got = _descend(wave, got, min_poles)
        hi_b = got[1].size
        if hi_b >= top or (guess is not None and hi_b > guess + 2):
            # only the cap met it, or far more poles than the wave before: fewer poles from the
            # full search's starts (AAA on y/p and y, Gustavsen's spread), by bisection from a few
            # below the wave before (compressor24_m07 waves 1, 4: 24 -> 13 and 19 -> 11 poles)
            lo_b = min_poles if guess is None else min(hi_b, max(min_poles, guess - 3))
            found = None
            while lo_b < hi_b:
                M = (lo_b + hi_b) // 2
                res = wave.fit_order(M)
                if res is not None and res[0] <= tol:
                    found, hi_b = res, M
                else:
                    lo_b = M + 1
            if found is not None:
                got = _descend(wave, found, min_poles)
        # the order chosen, relocated on from its poles to the best iterate (the search stops
        # at the first iterate meeting tol; the states stay, the error falls)
        res = wave.relocate(got[1], 0.0)
        return res if res is not None and res[0] < got[0] else got
    for M in range(lo, top + 1):
        res = wave.fit_order(M)
        if res is None:
            continue
        if got is None or res[0] < got[0]:
            got = res
        if res[0] <= tol:
            return res
    return got


def _descend(wave: _Wave, got, min_poles: int):
    """Fewer poles from the order found: its weakest pole dropped (a self-conjugate wave's
    weakest real pole or conjugate pair), the rest relocated as the start of the order below,
    while that still meets tol.  The bisection's probes start from AAA's poles of their order,
    cold; this start is the fit just made less one term (fan14: 46 -> 42 lag states per blade,
    compressor24_m07: 53 -> 49, every wave within tol).  The weakest pole is the one of least
    max_k |R_m p/(p - a_m)| (largest entry, on the error scale)."""
    tol = wave.tol
    while got[1].size > min_poles:
        err, a, coef, _ = got
        M = a.size
        amp = (np.abs(coef[:M]) / wave.s.max(axis=0)[None, :]).max(axis=1) * \
            np.abs(wave.p[:, None] / (wave.p[:, None] - a[None, :])).max(axis=0)
        groups, m = [], 0
        while m < M:                  # a self-conjugate wave's pair (a, ā) goes together
            n = 2 if wave.self_conj and abs(a[m].imag) > 0 and m + 1 < M else 1
            groups.append(list(range(m, m + n)))
            m += n
        drop = min(groups, key=lambda g: float(amp[g].sum()))
        if M - len(drop) < min_poles:
            break
        res = wave.relocate(np.delete(a, drop), tol, vf_iter=DESCENT_ITER)
        if res is None or res[0] > tol:
            break
        got = res
    return got


def _symmetrise(a: NDArray, coef: NDArray) -> NDArray:
    """Self-conjugate wave: the residues of a conjugate pair conjugate, of a real pole real,
    the polynomial terms real (the least-squares solution is so up to rounding)."""
    coef = coef.copy()
    M = a.size
    m = 0
    while m < M:
        if abs(a[m].imag) > 0 and m + 1 < M:
            r = 0.5 * (coef[m] + np.conj(coef[m + 1]))
            coef[m], coef[m + 1] = r, np.conj(r)
            m += 2
        else:
            coef[m] = coef[m].real
            m += 1
    coef[M:] = coef[M:].real
    return coef


def _wave_floors(min_poles, N: int, what: str) -> NDArray[np.int64]:
    """The fewest poles of every wave (``fit_waves``' ``min_poles``): one integer for all, or
    one per wave (N; a pair's floor is the larger of its two waves')."""
    m = np.asarray(min_poles)
    if m.ndim == 0:
        m = np.full(N, m)
    ok = m.shape == (N,) and np.issubdtype(m.dtype, np.integer) and np.all(m >= 1) and np.all(m <= MAX_WAVE_POLES)
    if not ok:
        raise FitError(f"the {what} fit's min_poles must be an integer in [1, {MAX_WAVE_POLES}] or {N} of them (one "
                       f"per wave), got {min_poles!r}")
    return m.astype(int)


def fit_waves(k: ArrayLike, data: ArrayLike, *, A0: ArrayLike | None = None, proper: bool = False,
              tol: float = DEFAULT_TOL, max_poles: int = MAX_POLES, weights: ArrayLike | None = None,
              damping_floor: float = DAMPING_FLOOR, what: str = "motion", min_poles: int = 1,
              check: ArrayLike | None = None, scale: ArrayLike | None = None,
              valid: ArrayLike | None = None, aim: float | None = None) -> WaveFit:
    """Fit travelling-wave data wave by wave with complex poles (module docstring).

    Parameters
    ----------
    k : array_like (n_k,)
        Reduced frequencies, k ≥ 0, increasing.
    data : array_like (n_k, N, R, c)
        Q(β_n, k), β_n = 2πn/N on axis 1 (rows: forces, columns: inputs).
    A0 : array_like (N, R, c), optional
        The k = 0 value (exact: A0_n = Q_n(0)); None fits it (no k = 0 constraint).
    proper : bool
        No A1 p, A2 p² terms (the gust column).
    tol : float
        Order chosen as the fewest poles per wave meeting it (see module docstring).
    max_poles : int
        Cap on M_n; no order up to it meeting ``tol`` raises FitError.
    weights : array_like (n_k,), optional
        Per-k least-squares weights (e.g. :func:`cascade_sim.statespace._noise_weights`).
    damping_floor : float
        ζ_min: every pole Re a ≤ −ζ_min|a|.
    what : str
        Name in messages ("motion", "gust").
    min_poles : int or array_like of int (N,)
        The fewest poles of every wave, or of each (a pair (n, N − n) takes the larger of its
        two): a wave whose floor is above the smallest is searched at the tolerance's order
        first (the next wave's search starts from that order, so the other waves' fits do not
        change) and then from its floor up, its cap raised to the floor if ``max_poles`` is
        below it (:mod:`cascade_sim.cutoff_order`'s raised waves).
    check : array_like of bool (n_k,), optional
        The k at which the tolerance is checked (default all): e.g. a table's own points
        when the fit also sees points between them at a lower weight.
    scale : array_like (N, R, c), optional
        The error scale of every entry (default :func:`wave_error_scale` of ``data``): e.g.
        the scale of a sum the data are one term of.
    valid : array_like of bool (n_k, N), optional
        Per k and wave, whether the data hold that wave (default all; ``data`` must be finite
        everywhere, zero where not valid): the pair (n, N − n) is fitted on wave n's k at p = jk
        and wave N − n's at p = −jk, its local spacing (the poles' distance from the axis,
        :data:`RESOLVE`) the coarser of the two, its order cap from its own point count.
    aim : float, optional
        The error the order search aims at (default :data:`AIM` × ``tol``; ``tol`` itself: no
        margin): the fewest poles meeting it, or, for a wave that cannot reach it up to the
        cap, the fewest meeting ``tol``.  The pairs whose kept fit misses it are listed in
        ``info["missed_aim"]`` (by their fitted wave n of (n, N − n)).

    Returns
    -------
    WaveFit
    """
    k = np.asarray(k, float)
    data = np.asarray(data, complex)
    if data.ndim != 4 or data.shape[0] != k.size:
        raise FitError(f"the {what} data must have shape (n_k, N, rows, columns) with n_k = {k.size}, "
                       f"got {data.shape}")
    if not (np.all(np.isfinite(k)) and np.all(np.isfinite(data))):
        raise FitError(f"the {what} data contain NaN or inf")
    if k.size < 4 or np.any(k < 0) or np.any(np.diff(k) <= 0):
        raise FitError(f"the {what} fit needs at least 4 increasing reduced frequencies k ≥ 0")
    if not (0 < tol < 1):
        raise FitError(f"tol must be a relative error in (0, 1), got {tol!r}")
    if aim is not None and not (0 < aim <= tol):
        raise FitError(f"the {what} fit's aim must be in (0, tol = {tol:.3g}], got {aim!r}")
    if not (isinstance(max_poles, (int, np.integer)) and 1 <= max_poles <= MAX_WAVE_POLES):
        raise FitError(f"max_poles must be an integer in [1, {MAX_WAVE_POLES}], got {max_poles!r}")
    if weights is not None and not callable(weights):
        weights = np.asarray(weights, float)
        if weights.shape != k.shape or np.any(~np.isfinite(weights)) or np.any(weights <= 0):
            raise FitError(f"the {what} fit's weights must be {k.size} positive finite numbers")
    elif callable(weights):
        weights = np.asarray(weights(k), float)
    n_k, N, R, c = data.shape
    if valid is not None:
        valid = np.asarray(valid, bool)
        if valid.shape != (n_k, N):
            raise FitError(f"the {what} fit's validity mask must have shape {(n_k, N)}, got {valid.shape}")
        if valid.all():
            valid = None
    scale_a = None
    if scale is not None:
        scale_a = np.asarray(scale, float)
        if scale_a.shape != (N, R, c) or not np.all(np.isfinite(scale_a)) or np.any(scale_a <= 0):
            raise FitError(f"the {what} fit's error scale must be {(N, R, c)} positive finite numbers")
    npoly = 0 if proper else 2
    A0a = None if A0 is None else np.asarray(A0, complex).reshape(N, R, c)
    rng = np.random.default_rng(22)
    comb = rng.standard_normal(R * c) + 1j * rng.standard_normal(R * c)
    poles, residues = [None] * N, [None] * N
    P0 = np.zeros((N, R, c), complex); P1 = np.zeros_like(P0); P2 = np.zeros_like(P0)
    reflected = 0
    n_pts = 2 * n_k - int(np.sum(k == 0))
    guess = None
    mid, h = 0.5 * (k[1:] + k[:-1]), np.diff(k)
    spacing = lambda x: np.interp(x, mid, h)
    floors = _wave_floors(min_poles, N, what)
    pair_spacing = lambda kn, kq: (lambda x: np.maximum(np.interp(x, 0.5 * (kn[1:] + kn[:-1]), np.diff(kn)),
                                                       np.interp(x, 0.5 * (kq[1:] + kq[:-1]), np.diff(kq))))
    base_floor = int(floors.min())
    aim = AIM * tol if aim is None else float(aim)
    missed_aim: list = []
    for n in range(N // 2 + 1):
        p, H, s, w, self_conj, chk = _wave_problem(k, data, n, weights, check, scale_a, valid)
        if valid is not None:                # the pair's own points (fit_waves' valid)
            kn, kq = k[valid[:, n]], k[valid[:, (-n) % N]]
            if min(kn.size, kq.size) < 2:
                raise FitError(f"the {what} fit of wave n = {n} has fewer than 2 valid points (wave pair "
                               f"{n}, {(-n) % N}: {kn.size}, {kq.size})")
            spacing = pair_spacing(kn, kq)
            n_pts = p.size
        a0 = None if A0a is None else A0a[n].ravel()
        if self_conj and a0 is not None:
            a0 = a0.real.astype(complex)
        n_unk = (1 if a0 is None else 0) + npoly
        lo_n = int(max(floors[n], floors[(-n) % N]))     # the pair's floor (both waves' fit)
        raised = lo_n > base_floor
        cap = max(1, (n_pts - n_unk) // 2 - 1)

        def search_to(lo, top, g, target):
            wave = _Wave(p, H, s, w, a0, npoly, self_conj, damping_floor, comb, target, spacing, chk, top)
            got = _search_order(wave, min(lo, top), min(lo, top), g)
            if got is None or got[0] > target:    # missed: again with every relocation run to its end
                wave.give_up = None
                again = _search_order(wave, min(lo, top), min(lo, top), g)
                if again is not None and (got is None or again[0] < got[0]):
                    got = again
            return got

        def search(lo, top, g):
            # the aim first; a wave that misses it up to the cap, the fewest poles meeting tol
            # (neither meeting tol: the smaller error, for the FitError's message)
            got = search_to(lo, top, g, aim)
            if aim < tol and (got is None or got[0] > aim):
                again = search_to(lo, top, g, tol)
                if again is not None:
                    if got is None:
                        got = again
                    elif again[0] <= tol:
                        if got[0] > tol or again[1].size < got[1].size:
                            got = again
                    elif got[0] > tol and again[0] < got[0]:
                        got = again
            return got, top

        if raised:
            # the tolerance's order first, exactly as without the floor (the next wave's search
            # starts from it: the other waves' fits stay bit for bit), then the floor's (its cap
            # is at least the floor), from no guess
            base, _ = search(base_floor, min(max_poles, cap), guess)
            next_guess = None if base is None else base[1].size
            got, top = search(lo_n, min(max(max_poles, lo_n), cap), None)
        else:
            got, top = search(lo_n, min(max_poles, cap), guess)
        if got is not None and aim < tol and got[0] > aim:     # the fit kept, not a probe
            missed_aim.append(n)
        if got is None or got[0] > tol:
            err = math.inf if got is None else got[0]
            beta = 360.0 * n / N
            if got is not None:
                a, coef = got[1], got[2]
                Y = H if a0 is None else H - a0[None, :]
                e = np.where(chk[:, None], np.abs(_basis(p, a, npoly, a0 is None) @ coef - Y) / s, 0.0)
                i = int(np.unravel_index(np.argmax(e), e.shape)[0])
                kw = float(p[i].imag)
                where = f"at k = {abs(kw):.4g}" + ("" if kw >= 0 or (-n) % N == n else
                                                   f" (of wave {(-n) % N}, fitted with it)")
            else:
                where = ""
            raise FitError(f"the {what} fit of wave n = {n} (β = {beta:.4g}°) misses the tolerance "
                           f"{tol:.3g}: the best error reached is {err:.3g} of the coefficient's max |Q| {where} with up to "
                           f"{top} poles; the data may not be resolved (a k grid too coarse across an "
                           "acoustic cut-on) or need a larger tol or max_poles")
        err, a, coef, nref = got
        reflected += nref
        guess = next_guess if raised else a.size
        M = a.size
        res_m = coef[:M].reshape(M, R, c)
        off = M
        if a0 is None:
            A0w = coef[off].reshape(R, c); off += 1
        else:
            A0w = a0.reshape(R, c)
        A1w = coef[off].reshape(R, c) if npoly >= 1 else np.zeros((R, c), complex)
        A2w = coef[off + 1].reshape(R, c) if npoly >= 2 else np.zeros((R, c), complex)
        if np.any(a.real >= 0) or not np.all(np.isfinite(a)):
            raise FitError(f"the {what} fit of wave n = {n} has an unstable or invalid pole "
                           f"({a[np.argmax(a.real)]:.4g}) after stabilisation")
        q = (-n) % N
        poles[n], residues[n] = a, res_m
        P0[n], P1[n], P2[n] = A0w, A1w, A2w
        if q != n:
            poles[q], residues[q] = np.conj(a), np.conj(res_m)
            P0[q], P1[q], P2[q] = np.conj(A0w), np.conj(A1w), np.conj(A2w)
        else:
            P0[n], P1[n], P2[n] = A0w.real, A1w.real, A2w.real
    return WaveFit(k=k, data=data, A0=P0, A1=P1, A2=P2, poles=poles, residues=residues, proper=proper,
                   tol=tol, reflected=reflected, weights=None if weights is None else np.asarray(weights, float),
                   info={"damping_floor": damping_floor, "max_poles": max_poles, "aim": aim,
                         "missed_aim": sorted(set(missed_aim))},
                   check=None if check is None else np.asarray(check, bool), valid=valid)
