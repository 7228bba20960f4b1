"""The exact variable-projection Jacobian of ``roger-opt`` (issue 26 item 3).

References: (1) central finite differences of the residual of
:func:`cascade_sim.rfa.linear.lin_all` (the linear least squares the optimiser projects out), a
second method; h = 1e-6 in log γ gives a truncation error ~h²·|∂³r| ≈ 1e-11 and a rounding
error ~1e-16/h = 1e-10, so 1e-8 of max|J| is the tolerance.  (2) The identity the rank
reduction rests on: r(YV) = r(Y)V for the right singular vectors V of the data, so cost, JᵀJ
and Jᵀr are unchanged (to rounding, 1e-12).  (3) The optimum against scipy's own
finite-difference Jacobian on Theodorsen's function (Theodorsen 1935, closed form), the
FD code path of before: the same minimum (cost to 1e-9 relative: both stop on ftol = 1e-14
of a flat valley; roots to 1e-4, the flat direction of the valley).  (4) The normal-equation
form the trust region is given (``group_normal``, ``trust_rows``): ‖r‖², JᵀJ and Jᵀr equal
those of the explicit residual and Jacobian of (1) (a second method: the rank-2 structure is
not used there) to rounding, 1e-12 of the largest entry; the n + 1 rows reproduce them to
1e-12, also for a rank-deficient J; for an ill-conditioned J they are numpy's QR factor of
[J r] (a second implementation) to 1e-9.
"""

import numpy as np
import pytest
from scipy import optimize

from cascade_sim.aero.theodorsen import theodorsen
from cascade_sim.rfa import fit_rfa, roger
from cascade_sim.rfa.linear import PROPER, REGULAR, STRICT, Opts, lin_all

RNG = np.random.default_rng(7)
K = np.linspace(0.0, 2.0, 25)
Y = RNG.standard_normal((25, 6)) + 1j * RNG.standard_normal((25, 6))
Y[0] = Y[0].real
Q0 = Y[0].real.copy()
CTYPES = np.array([REGULAR, REGULAR, PROPER, PROPER, STRICT, STRICT])
SW = np.sqrt(RNG.uniform(0.5, 1.5, 25))
X = np.log(np.array([0.1, 0.5, 1.7]))


def _fd(o, h=1e-6):
    r = lambda x: lin_all(1j * K, Y, Q0, CTYPES, np.exp(x), SW, o)[4]  # noqa: E731
    return np.stack([(r(X + h * e) - r(X - h * e)) / (2 * h) for e in np.eye(X.size)])


@pytest.mark.parametrize("exact_k0", [False, True])
@pytest.mark.parametrize("drop_a1", [False, True])
def test_jacobian_against_finite_differences(exact_k0, drop_a1):
    o = Opts(exact_k0, drop_a1, False)
    for t in (REGULAR, PROPER, STRICT):
        sel = np.flatnonzero(CTYPES == t)
        r, J = roger.group_residual_jacobian(1j * K, Y[:, sel], Q0[sel], t, np.exp(X), SW, o)
        r_ref = lin_all(1j * K, Y, Q0, CTYPES, np.exp(X), SW, o)[4][:, sel]
        assert np.abs(r - r_ref).max() <= 1e-12 * np.abs(r_ref).max()
        J_ref = _fd(o)[:, :, sel]
        assert np.abs(J - J_ref).max() <= 1e-8 * np.abs(J_ref).max(), t


@pytest.mark.parametrize("exact_k0", [False, True])
def test_rank_reduction_keeps_cost_and_normal_equations(exact_k0):
    o = Opts(exact_k0, False, False)
    Yl = np.repeat(Y, 4, axis=1) * RNG.uniform(0.5, 2.0, 24)     # 24 elements of rank 6
    Ql, cl = Yl[0].real.copy(), np.repeat(CTYPES, 4)
    groups = roger.compress_groups(1j * K, Yl, Ql, cl, SW, o)
    assert sum(g[1].shape[1] for g in groups) < Yl.shape[1]       # it did reduce
    rc, Jc = roger.residual_jacobian(1j * K, groups, np.exp(X), SW)
    r = lin_all(1j * K, Yl, Ql, cl, np.exp(X), SW, o)[4].ravel()
    full = [roger.group_residual_jacobian(1j * K, Yl[:, cl == t], Ql[cl == t], t, np.exp(X), SW, o)[1]
            for t in (REGULAR, PROPER, STRICT)]
    J = np.concatenate([j.reshape(X.size, -1) for j in full], axis=1).T
    r_sorted = np.concatenate([lin_all(1j * K, Yl, Ql, cl, np.exp(X), SW, o)[4][:, cl == t].ravel()
                               for t in (REGULAR, PROPER, STRICT)])
    assert abs(rc @ rc - r @ r) <= 1e-12 * (r @ r)
    assert np.allclose(Jc.T @ Jc, J.T @ J, rtol=0, atol=1e-12 * np.abs(J.T @ J).max())
    assert np.allclose(Jc.T @ rc, J.T @ r_sorted, rtol=0, atol=1e-12 * np.abs(J.T @ J).max())


def test_optimum_equals_the_finite_difference_optimiser():
    k = np.linspace(0.0, 2.0, 40)
    data = theodorsen(k)
    fit = fit_rfa(k, data, "roger-opt", n_lags=3, drop_a1=True, drop_a2=True)
    # the path of before: least_squares with its own 2-point Jacobian on lin_all's residual
    o, p = Opts(False, True, True), 1j * k
    ct, sw = np.array([REGULAR]), np.ones(k.size)

    def fun(x):
        r = lin_all(p, data[:, None], np.zeros(1), ct, np.exp(x), sw, o)[4].ravel()
        gap = np.abs(x[:, None] - x[None, :])[np.triu_indices(x.size, 1)]
        return np.concatenate([r, roger.ROOT_PENALTY * np.maximum(0.0, np.log(roger.MIN_ROOT_RATIO) - gap)])

    lo, hi = np.log(0.1 * k[1]), np.log(10.0 * k[-1])
    best = min((optimize.least_squares(fun, np.clip(np.log(g), lo + 1e-9, hi - 1e-9), bounds=(lo, hi),
                                       xtol=1e-12, ftol=1e-14, gtol=1e-12)
                for g in (np.geomspace(k[1], 2.0, 3), 1.7 * 2.0 * (np.arange(1, 4) / 4) ** 2,
                          np.geomspace(k[1] / 3, 6.0, 3))), key=lambda r: r.cost)
    cost = min(s["cost"] for s in fit.info["starts"] if s["joined"] is None)
    assert abs(cost - 2 * best.cost) <= 1e-9 * 2 * best.cost
    assert np.allclose(fit.poles, np.sort(np.exp(best.x)), rtol=1e-4)


@pytest.mark.parametrize("exact_k0", [False, True])
@pytest.mark.parametrize("drop_a1", [False, True])
def test_normal_form_equals_the_explicit_jacobian(exact_k0, drop_a1):
    o = Opts(exact_k0, drop_a1, False)
    for t in (REGULAR, PROPER, STRICT):
        sel = np.flatnonzero(CTYPES == t)
        r, J = roger.group_residual_jacobian(1j * K, Y[:, sel], Q0[sel], t, np.exp(X), SW, o)
        Jf, rf = J.reshape(X.size, -1), r.ravel()
        cost, G, g = roger.group_normal(1j * K, Y[:, sel], Q0[sel], t, np.exp(X), SW, o)
        scale = np.abs(Jf @ Jf.T).max()
        assert abs(cost - rf @ rf) <= 1e-12 * (rf @ rf), t
        assert np.abs(G - Jf @ Jf.T).max() <= 1e-12 * scale, t
        assert np.abs(g - Jf @ rf).max() <= 1e-12 * np.sqrt(scale * (rf @ rf)), t
        rt, Jt = roger.trust_rows(cost, G, g, lambda: (rf, Jf.T))
        assert Jt.shape == (X.size + 1, X.size) and rt.shape == (X.size + 1,)
        assert np.abs(Jt.T @ Jt - G).max() <= 1e-12 * scale
        assert np.abs(Jt.T @ rt - g).max() <= 1e-12 * np.sqrt(scale * cost)
        assert abs(rt @ rt - cost) <= 1e-12 * cost


def test_trust_rows_of_a_rank_deficient_jacobian():
    # a zero column (a root that moves nothing) and two equal ones: JᵀJ singular, the augmented
    # Gram matrix has an exactly zero pivot, the Cholesky fails and the rows are the QR's
    J = RNG.standard_normal((30, 4))
    J[:, 2] = J[:, 1]
    J[:, 3] = 0.0
    r = RNG.standard_normal(30)
    rt, Jt = roger.trust_rows(float(r @ r), J.T @ J, J.T @ r, lambda: (r, J))
    scale = np.abs(J.T @ J).max()
    assert np.abs(Jt.T @ Jt - J.T @ J).max() <= 1e-12 * scale
    assert np.abs(Jt.T @ rt - J.T @ r).max() <= 1e-12 * np.sqrt(scale * (r @ r))
    assert abs(rt @ rt - r @ r) <= 1e-12 * (r @ r)


def test_trust_rows_take_the_qr_of_an_ill_conditioned_jacobian():
    # κ(J) = 1e7: the Gram matrix's Cholesky factor would carry ε·κ² ≈ 1e-2 relative error in
    # the small directions; the rows must be the Householder R of [J r] (reference: numpy's
    # QR, a second implementation), equal up to row signs (to 1e-9 relative, 1e-12 of the largest
    # entry; the Gram path is off by ~1e-9 absolute in the 1e-7 direction)
    U, _ = np.linalg.qr(RNG.standard_normal((40, 4)))
    V, _ = np.linalg.qr(RNG.standard_normal((3, 3)))
    J = U[:, :3] @ np.diag([1.0, 1e-3, 1e-7]) @ V.T
    r = 0.3 * U[:, 3] + J @ np.array([0.2, -0.1, 0.4])
    rt, Jt = roger.trust_rows(float(r @ r), J.T @ J, J.T @ r, lambda: (r, J))
    R = np.linalg.qr(np.column_stack([J, r]), mode="r")
    assert np.allclose(np.abs(np.column_stack([Jt, rt])), np.abs(R), rtol=1e-9, atol=1e-12 * np.abs(R).max())


def test_trust_rows_of_a_well_conditioned_jacobian_need_no_explicit_jacobian():
    J = RNG.standard_normal((40, 3))
    r = RNG.standard_normal(40)

    def explicit():
        raise AssertionError("the explicit Jacobian was asked for a well-conditioned problem")
    rt, Jt = roger.trust_rows(float(r @ r), J.T @ J, J.T @ r, explicit)
    assert np.abs(Jt.T @ Jt - J.T @ J).max() <= 1e-12 * np.abs(J.T @ J).max()
    assert np.abs(Jt.T @ rt - J.T @ r).max() <= 1e-12 * np.sqrt(np.abs(J.T @ J).max() * (r @ r))
    assert abs(rt @ rt - r @ r) <= 1e-12 * (r @ r)
