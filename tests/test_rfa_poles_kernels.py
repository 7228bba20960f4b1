"""The complex-pole fit's linear-algebra kernels (issue 22, fit cost) against straightforward references.

The fast kernels of :mod:`cascade_sim.rfa.poles` and :mod:`cascade_sim.rfa.aaa` are checked
against independent, plainly written computations of the same mathematics, never against
themselves:

* the residue least squares (R-only QR of the augmented [Φw | Yw]) against LAPACK's SVD
  least squares (``numpy.linalg.lstsq``) per entry, and against a constructed exact solution;
* the relaxed vector-fitting step (fast form: every entry's own unknowns eliminated by QR,
  either by its own QR or by continuing the residue solve's) against the full least-squares system of Gustavsen (2006) solved densely, and against the
  closed form: on exactly rational data of the model's order one step returns the true poles;
* the AAA sequence (the null vector from the SVD of the Loewner matrix's triangular factor)
  against ``scipy.interpolate.AAA`` run to each order, and against the closed form (the true
  poles of rational data at its order);
* the whole order search with the fast kernels against the same search with the reference
  kernels put in their place.

Tolerances are the perturbation bounds of the problems (Golub & Van Loan, Matrix
Computations, 4th ed., §5.3.7: a least-squares solution moves by ≲ ε(κ + κ²‖r‖/(‖A‖‖x‖))
under backward-stable solvers), with a factor of 100 for the constants those bounds leave out.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import AAA

from cascade_sim.rfa import aaa as raaa
from cascade_sim.rfa import poles as rp

EPS = np.finfo(float).eps


def _grid(n=120, kmax=2.0):
    k = np.linspace(0.0, kmax, n)
    return np.concatenate([1j * k, -1j * k[1:]])


def _rational(p, a, r, a0=0.0, a1=0.0):
    """Σ r_m/(p − a_m) + a0 + a1 p at p."""
    return (r[None, :] / (p[:, None] - a[None, :])).sum(axis=1) + a0 + a1 * p


def _lstsq_reference(Phi, Y, w, factors=False):
    """Weighted least squares per entry by the SVD (numpy.linalg.lstsq), no column scaling
    (no QR factors to hand on: the VF step then builds its own)."""
    x = np.column_stack([np.linalg.lstsq(Phi * w[:, e:e + 1], Y[:, e] * w[:, e], rcond=None)[0]
                         for e in range(Y.shape[1])])
    return (x, None) if factors else x


def _ls_bound(A, x, r):
    kappa = np.linalg.cond(A)
    return 100 * EPS * (kappa + kappa ** 2 * np.linalg.norm(r) / (np.linalg.norm(A, 2) * np.linalg.norm(x)))


@pytest.mark.parametrize("free,npoly", [(True, 2), (False, 2), (False, 0)])
def test_solve_equals_svd_least_squares(free, npoly):
    rng = np.random.default_rng(1)
    p = _grid()
    a = np.array([-0.05 + 0.4j, -0.1 - 0.9j, -0.02 + 1.5j, -0.3 + 0.1j, -0.2 - 1.7j])
    Phi = rp._basis(p, a, npoly, free)
    x_true = rng.standard_normal((Phi.shape[1], 3)) + 1j * rng.standard_normal((Phi.shape[1], 3))
    w = rng.uniform(0.2, 5.0, (p.size, 3))
    # exact data: the constructed solution, to the conditioning of the weighted problem
    Y = Phi @ x_true
    x = rp._solve(Phi, Y, w)
    for e in range(3):
        A = Phi * w[:, e:e + 1]
        assert np.linalg.norm(x[:, e] - x_true[:, e]) <= _ls_bound(A, x_true[:, e], 0) * np.linalg.norm(x_true[:, e])
    # data with a residual: the SVD's least squares, within the perturbation bound
    Y = Y + 0.05 * (rng.standard_normal(Y.shape) + 1j * rng.standard_normal(Y.shape))
    x, ref = rp._solve(Phi, Y, w), _lstsq_reference(Phi, Y, w)
    for e in range(3):
        A = Phi * w[:, e:e + 1]
        r = A @ ref[:, e] - Y[:, e] * w[:, e]
        assert np.linalg.norm(x[:, e] - ref[:, e]) <= _ls_bound(A, ref[:, e], r) * np.linalg.norm(ref[:, e])


def _vf_reference(p, Y, w, a, npoly, free, factors=None):
    """Relaxed VF (Gustavsen 2006, eq. 7-9) as one dense least-squares system: unknowns
    (c_e, d_e, poly_e) of every entry and the shared (c̃, d̃); rows w_e·[Φ_own c_e − Y_e σ] and
    the relaxation row Re Σ_i σ(p_i) = n_pts, weighted as the fast form weights it."""
    n_pts, n_e = Y.shape
    M = a.size
    cauchy = 1.0 / (p[:, None] - a[None, :])
    own = np.hstack([cauchy, np.ones((n_pts, 1))] + [(p ** d)[:, None] for d in range(1, npoly + 1)])
    sig = np.hstack([cauchy, np.ones((n_pts, 1))])
    n_own = own.shape[1]
    rows = []
    for e in range(n_e):
        blk = np.zeros((n_pts, n_e * n_own + M + 1), complex)
        blk[:, e * n_own:(e + 1) * n_own] = own
        blk[:, n_e * n_own:] = -Y[:, e:e + 1] * sig
        rows.append(blk * w[:, e:e + 1])
    A = np.vstack(rows)
    wt = np.sqrt(np.sum(np.abs(A) ** 2)) / n_pts
    relax = np.zeros((1, A.shape[1]), complex)
    relax[0, n_e * n_own:n_e * n_own + M] = cauchy.sum(axis=0).real
    relax[0, -1] = n_pts
    A = np.vstack([A, wt * relax / n_pts])
    b = np.zeros(A.shape[0], complex)
    b[-1] = wt
    cs = np.linalg.norm(A, axis=0)
    x = np.linalg.lstsq(A / cs, b, rcond=None)[0] / cs
    ct, dt = x[n_e * n_own:n_e * n_own + M], x[-1]
    return np.linalg.eigvals(np.diag(a) - np.outer(np.ones(M), ct) / dt)


def _match(z, ref):
    """Largest distance from a pole of ``ref`` to the nearest of ``z``, relative to |ref|."""
    return float(np.max(np.min(np.abs(ref[:, None] - z[None, :]), axis=1) / np.abs(ref)))


@pytest.mark.parametrize("npoly,free", [(2, True), (2, False), (0, False), (0, True)])
def test_vf_step_equals_full_system_and_recovers_true_poles(npoly, free):
    """Both forms of the step: one QR per entry's block, and the continuation of the residue
    solve's QR (``factors``, with Φ of the Q(0)-free or Q(0)-fixed basis)."""
    rng = np.random.default_rng(2)
    p = _grid()
    a_true = np.array([-0.05 + 0.4j, -0.1 - 0.9j, -0.02 + 1.5j, -0.3 + 0.1j])
    Y = np.column_stack([_rational(p, a_true, rng.standard_normal(4) + 1j * rng.standard_normal(4),
                                   rng.standard_normal(), rng.standard_normal() if npoly else 0.0)
                         for _ in range(2)])
    w = 1.0 / np.maximum(np.abs(Y), 0.05 * np.abs(Y).max(axis=0))
    start = np.array([-0.1 + 0.3j, -0.1 - 0.6j, -0.1 + 1.2j, -0.2 - 1.5j])
    Phi = rp._basis(p, start, npoly, free)

    def steps(Y):
        fac = rp._solve(Phi, Y, w, factors=True)[1]
        assert fac is not None
        return rp._vf_step(p, Y, w, start, npoly, free), rp._vf_step(p, Y, w, start, npoly, free, fac)

    # closed form: data exactly rational of the model's order -> one step gives its poles
    for z in steps(Y):
        assert _match(z, a_true) < 1e-9
    # noisy data: the dense full system's solution (the fast forms eliminate exactly)
    Yn = Y + 0.01 * (rng.standard_normal(Y.shape) + 1j * rng.standard_normal(Y.shape))
    ref = _vf_reference(p, Yn, w, start, npoly, free)
    for z in steps(Yn):
        assert _match(z, ref) < 1e-9


# scipy's AAA run to a fixed max_terms with rtol=0 "fails to converge" by construction (it
# stops at the order asked, not at a tolerance): the warning says nothing about this test
@pytest.mark.filterwarnings("ignore:AAA failed to converge:RuntimeWarning")
def test_aaa_sequence_against_scipy_and_closed_form():
    p = _grid(200)
    a_true = np.array([-0.05 + 0.4j, -0.1 - 0.9j, -0.02 + 1.5j, -0.3 + 0.1j, -0.15 - 0.3j])
    f = _rational(p, a_true, np.array([1.0, 0.5 - 0.2j, 0.3j, -0.8, 0.4 + 0.4j]), 0.7)
    f = f + 1e-3 * np.sqrt(1 + p ** 2 / 9)          # a smooth non-rational part: AAA keeps adding poles
    seq = raaa.aaa_pole_sequence(p, f, 8)
    # up to M = 8: past the five true poles the rest fit the 1e-3 smooth part, and the
    # Loewner matrix's smallest singular values close up (its null vector, and so the far
    # poles, then move by ε‖L‖/gap: 5e-8 at M = 9, 6e-6 at M = 10, measured)
    for M in range(1, 9):
        want = np.asarray(AAA(p, f, rtol=0.0, max_terms=M + 1, clean_up=False).poles(), complex)
        assert seq[M] is not None and seq[M].size == M == want.size
        assert _match(seq[M], want) < 1e-8, M
    exact = _rational(p, a_true, np.array([1.0, 0.5 - 0.2j, 0.3j, -0.8, 0.4 + 0.4j]), 0.7)
    assert _match(raaa.aaa_pole_sequence(p, exact, 5)[5], a_true) < 1e-9


def test_null_vector_equals_full_svd():
    rng = np.random.default_rng(4)
    L = rng.standard_normal((300, 9)) + 1j * rng.standard_normal((300, 9))
    L[:, -1] = L[:, :-1] @ (rng.standard_normal(8) + 0j) + 1e-6 * L[:, -1]   # a small last singular value
    v = raaa._null_vector(L)
    ref = np.linalg.svd(L, full_matrices=False)[2][-1].conj()
    phase = np.vdot(ref, v) / abs(np.vdot(ref, v))                         # a singular vector's phase is free
    s = np.linalg.svd(L, compute_uv=False)
    # the smallest singular vector moves by ≲ ε‖L‖/gap (Wedin), the gap to the next value
    assert np.linalg.norm(v - phase * ref) <= 100 * EPS * s[0] / (s[-2] - s[-1])


def _search_with(monkeypatch, kernels, k, data, A0, tol):
    with monkeypatch.context() as m:
        for name, fn in kernels.items():
            m.setattr(*name, fn)
        return rp.fit_waves(k, data, A0=A0, tol=tol)


def test_order_search_with_fast_kernels_equals_reference_kernels(monkeypatch):
    """The whole search (scan, bisection, relocation, final relocation) with the fast kernels
    and with the references above: the same poles per wave, the same errors.  Data: the
    realness-obeying synthetic waves of test_rfa_poles plus a branch-point term (the order
    search then runs through its scan and bisection, not straight to an exact order)."""
    from test_rfa_poles import _synthetic

    k, data, _, A0 = _synthetic(N=5, k=np.linspace(0.0, 2.0, 101))
    # 0.05·sqrt(p² + 0.3p + 1.21) at p = jk: branch points at p = −0.15 ± 1.09j (a damped
    # cut-on near k 1.1); real coefficients, so every wave keeps the realness condition
    br = 0.05 * np.sqrt(1.21 - k ** 2 + 0.3j * k)
    data = data + br[:, None, None, None]
    A0 = A0 + 0.05 * np.sqrt(1.21)
    tol = 3e-4
    fast = rp.fit_waves(k, data, A0=A0, tol=tol)
    ref = _search_with(monkeypatch, {(rp, "_solve"): _lstsq_reference, (rp, "_vf_step"): _vf_reference,
                                     (raaa, "_null_vector"):
                                         lambda L: np.linalg.svd(L, full_matrices=False)[2][-1].conj()},
                       k, data, A0, tol)
    assert fast.poles_per_wave.tolist() == ref.poles_per_wave.tolist()
    assert fast.poles_per_wave.min() > 3                                   # more than the rational part's: a search
    np.testing.assert_allclose(fast.wave_error, ref.wave_error, rtol=1e-6)
    for a, b in zip(fast.poles, ref.poles):
        assert _match(a, b) < 1e-6


def test_vf_step_without_poles_to_continue_from():
    """M = 0 with Q(0) fixed and no polynomial terms (a proper fit's first order): Φ has no
    columns, so there is no QR to continue; the step falls back to its own QR (no poles)."""
    p = _grid(30)
    Y = np.column_stack([1.0 / (p + 0.5)])
    w = np.ones_like(Y.real)
    fac = rp._solve(rp._basis(p, np.zeros(0, complex), 0, False), Y, w, factors=True)[1]
    z = rp._vf_step(p, Y, w, np.zeros(0, complex), 0, False, fac)
    assert z is not None and z.size == 0
