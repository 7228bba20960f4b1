"""Chen's g-method (stability/gmethod.py) against the exact roots of a closed form.

Reference: the Theodorsen typical section (Hodges & Pierce's HP-1, models/hp1_section.toml).
Theodorsen's function C = H₁⁽²⁾/(H₁⁽²⁾ + jH₀⁽²⁾) is analytic off the imaginary p axis (the
Hankel functions' cut is the negative real κ axis, p = jκ on the negative imaginary p axis,
away from the damped roots with Im p > 0), so the exact roots of
det[−Ω²M̂ + K̂ − (V²/μ)·k²A(κ)] = 0 at complex κ = Ω/V (the "p method", e.g. Kaiser & Quero,
Aerospace 9, 2022: the generalized aeroelastic analysis) are known to rounding.  p-k (Q at
p = jk) is off by O(g), the g-method (first order in g = Re p) by O(g²), its second order by
O(g³): the errors must fall in that order, and at ζ = 0 all three coincide.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest
from scipy import special

from cascade_sim.aero import make_source
from cascade_sim.aero.theodorsen import TheodorsenAero
from cascade_sim.config import load_model
from cascade_sim.errors import AnalysisError
from cascade_sim.rotor import FORCE_SIGN, Rotor
from cascade_sim.stability import flutter as fl
from cascade_sim.stability.gmethod import G_TOL, companion_roots, operator_derivative

from conftest import MODELS


def _k2a(kappa, a, dofs):
    """k²A(κ) of the Theodorsen section at complex κ (aero/theodorsen.py's formulas, C by
    the Hankel functions at complex argument), rows with FORCE_SIGN as Rotor.aero_rows."""
    h1, h0 = special.hankel2(1, kappa), special.hankel2(0, kappa)
    c = h1 / (h1 + 1j * h0)
    jk, k2 = 1j * kappa, kappa * kappa
    circ = 2.0 * c * (1.0 + (0.5 - a) * jk)
    q = np.array([[-k2 + 2.0 * jk * c, jk + a * k2 + circ],
                  [-a * k2 + 2.0 * (a + 0.5) * jk * c, -(0.5 - a) * jk + (0.125 + a * a) * k2 + (a + 0.5) * circ]])
    q = q * FORCE_SIGN[:, None]
    return q[np.ix_(dofs, dofs)]


@pytest.fixture(scope="module")
def hp1():
    m = load_model(MODELS / "hp1_section.toml")
    r, src = Rotor.from_model(m), make_source(m)
    dofs = list(r.dof_indices)
    # the complex-κ formula is the product's operator on the axis
    for k in (0.1, 0.4, 1.3):
        np.testing.assert_allclose(_k2a(k, r.elastic_axis, dofs), r.aero_k2l(src, [k])[0][0, 0], rtol=1e-13, atol=1e-14)
    return r, src, dofs


def _exact_roots(r, dofs, start, blades=None):
    """Roots of det[−Ω²M̂_i + K̂_i − c·k²A(Ω/V)] = 0 of blade i (``blades``, default 0 for every
    start) from ``start`` (Ω), by the fixed point Ω ← √λ(M̂⁻¹(K̂ − c·k²A(Ω/V))) on the eigenvalue
    nearest, then Newton (secant) on it."""
    V, c = r.reduced_velocity, r.reduced_velocity ** 2 / r.mass_ratio
    blades = np.zeros(len(start), int) if blades is None else blades

    def lam(om, i):
        M, K = r.mass_blocks()[i], r.stiffness_blocks(hysteretic=True)[i]
        ev = np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K - c * _k2a(om / V, r.elastic_axis, dofs))).astype(complex))
        return ev[np.argmin(np.abs(ev - om))]

    out = []
    for om, i in zip(start, blades):
        lam_i = functools.partial(lam, i=i)
        x0, x1 = om, lam_i(om)
        for _ in range(60):
            f0, f1 = lam_i(x0) - x0, lam_i(x1) - x1
            if abs(f1) < 1e-15:
                break
            x0, x1 = x1, x1 - f1 * (x1 - x0) / (f1 - f0)
        assert abs(lam_i(x1) - x1) < 1e-13
        out.append(x1)
    return np.array(out)


@pytest.mark.parametrize("U", [0.8, 1.5, 2.0])
def test_g_method_errors_fall_by_order_against_theodorsen_exact_roots(hp1, U):
    """Damped roots (ζ 0.03-0.30, U/bω_α 0.8-2.0): |Ω − Ω_exact|/|Ω| of p-k, g, g2, worst mode.
    Measured: U 0.8 (ζ 0.065, 0.031) p-k 5.0e-3, g 1.2e-4, g2 6.4e-7; U 1.5 (ζ 0.16, 0.069)
    2.4e-2, 6.9e-4, 6.2e-6; U 2.0 (ζ 0.30, 0.084) 7.9e-2, 4.8e-3, 1.1e-3.  Bounds: each mode's
    g error at most 1/4 of its p-k error and g2's at most 1/3 of g's (one more order in
    g/k ≈ ζ: ≤ 0.3 here), and g2 within 3 % of p-k's worst error."""
    r0, src, dofs = hp1
    r = r0.with_flow(velocity=U)
    pk = fl.pk(r, src)
    g, g2 = fl.g_method(r, src, 1), fl.g_method(r, src, 2)
    exact = _exact_roots(r, dofs, g2.Omega)
    assert g.method == "g" and g2.method == "g2"
    err = {name: np.abs(res.Omega - exact) / np.abs(exact) for name, res in (("pk", pk), ("g", g), ("g2", g2))}
    assert np.all(err["g"] <= 0.25 * err["pk"]), err
    assert np.all(err["g2"] <= err["g"] / 3.0), err
    assert err["g2"].max() <= 0.03 * err["pk"].max(), err
    # each is a root in its own sense: Re Ω/V = k to tol·k, or to G_TOL·|g| (gmethod's docstring)
    V = r.reduced_velocity
    for res in (g, g2):
        assert np.all(np.abs(res.Omega.real / V - res.k) <= np.maximum(1e-10 * res.k, G_TOL * np.abs(res.Omega.imag) / V))


def test_g_method_equals_pk_at_the_flutter_point(hp1):
    """At ζ = 0 the aerodynamics are on the axis: g, g2, p-k and the exact root are one root.
    HP-1's p-k flutter speed by the sweep (Hodges & Pierce: U/bω_α ≈ 2.17)."""
    r0, src, dofs = hp1
    sw = fl.sweep(r0, src, np.linspace(2.0, 2.3, 4), "pk")
    r = r0.with_flow(velocity=sw.flutter_velocity)
    pk, g = fl.pk(r, src), fl.g_method(r, src, 1)
    i = int(np.argmin(np.abs(pk.damping_ratio)))
    assert abs(pk.damping_ratio[i]) < 1e-6
    j = int(np.argmin(np.abs(g.Omega - pk.Omega[i])))
    assert abs(g.Omega[j] - pk.Omega[i]) <= 1e-5 * abs(pk.Omega[i])
    exact = _exact_roots(r, dofs, [pk.Omega[i]])[0]
    assert abs(g.Omega[j] - exact) <= 1e-5 * abs(exact)


class _QuadratureNoise(TheodorsenAero):
    """Theodorsen's coefficients with the rounding noise of a quadrature: 2e-13 of max |Q| at
    each k (the subsonic cascade operator's, measured as the residual of a quartic through 11
    points 1e-7 apart in k), a fixed pseudo-random value per k, so that a repeated k agrees
    and the neighbours of a difference stencil do not."""

    def k2l(self, beta, k):
        q = super().k2l(beta, k)
        seeds = np.frombuffer(np.atleast_1d(np.asarray(k, dtype=float)).tobytes(), dtype=np.uint64)
        z = np.array([np.random.default_rng(int(sd)).standard_normal((2, 2, 3)) for sd in seeds])
        scale = np.abs(q).max(axis=(0, 2, 3))[:, None, None]
        return q + (2e-13 * scale * (z[:, 0] + 1j * z[:, 1]))[None]


@pytest.mark.parametrize("U", [0.8, 1.5, 2.0])
def test_g_methods_converge_on_a_noisy_mistuned_rotor_to_the_exact_roots(hp1, U):
    """Issue 22 (g2 on compressor24_m07 "did not converge", 5-9 of 48 roots): the differences
    amplify a quadrature source's rounding, A″ by 4ε/h², and at h = 1e-4·k that noise kept
    F = Re Ω/V − k above 1e-10·k (the iteration's old test).  Here four HP-1 blades, stiffness
    mistuned +5, −5, +2, −3 % (a mistuned problem in blade coordinates, 8 modes), on Theodorsen with that
    noise: the old step and test failed to converge at every U (3-8 roots, g2; measured).  The
    exact roots are each blade's (Theodorsen is independent of β, so the blades do not couple):
    measured g2 errors 7.3e-7 / 7.5e-6 / 2.1e-3 at U 0.8 / 1.5 / 2.0 (g 1.3e-4 / 7.4e-4 /
    9.2e-3), i.e. the noise-free orders of accuracy; bounds as in the test above (each order's
    error ≤ 1/4, 1/3 of the one below) and the roots within 5e-7 of the noise-free ones (the
    noise through A″ at h = 1e-3·k, 4ε/h²·g²/2 ≈ 5e-8 of |Q| at ζ 0.3; measured ≤ 1.4e-7, at
    U 2.0, 1e-4 of the g2 error there)."""
    r0, _, dofs = hp1
    r = dataclasses.replace(r0.with_flow(velocity=U), n_blades=4, mass_mistuning=np.zeros(4),
                            stiffness_mistuning=np.zeros(4)).with_mistuning(stiffness=[0.05, -0.05, 0.02, -0.03])
    assert not r.is_tuned
    noisy, clean = _QuadratureNoise(r.elastic_axis), make_source(load_model(MODELS / "hp1_section.toml"))
    def on_blade(res):   # each mode's blade (it moves one blade only), modes sorted by (blade, Re Ω)
        blade = np.argmax(np.sum(np.abs(res.vectors.reshape(4, 2, -1)) ** 2, axis=1), axis=0)
        assert sorted(blade.tolist()) == [0, 0, 1, 1, 2, 2, 3, 3]
        o = np.lexsort((res.Omega.real, blade))
        return res.Omega[o], blade[o]

    g2 = fl.g_method(r, noisy, 2)
    om2, blade = on_blade(g2)
    exact = _exact_roots(r, dofs, om2, blade)
    err = {}
    for name, res, ref in (("pk", fl.pk(r, noisy), None), ("g", fl.g_method(r, noisy, 1), fl.g_method(r, clean, 1)),
                           ("g2", g2, fl.g_method(r, clean, 2))):
        err[name] = np.abs(on_blade(res)[0] - exact) / np.abs(exact)
        if ref is not None:
            same = np.min(np.abs(res.Omega[:, None] - ref.Omega[None]), axis=1) / np.abs(res.Omega)
            assert same.max() <= 5e-7, (name, same)
    assert np.all(err["g"] <= 0.25 * err["pk"]) and np.all(err["g2"] <= err["g"] / 3.0), err


def test_companion_solves_the_quadratic_and_derivatives_are_second_order():
    """(g2)'s eigenvalues solve Ω² q̄ = [A + (Ω/V − k)A′]q̄ (residual to rounding); the central
    differences of a quadratic operator A(k) = A0 + kA1 + k²A2 are exact (A′, A″)."""
    rng = np.random.default_rng(0)
    A0, A1, A2 = (rng.standard_normal((3, 3)) + 1j * rng.standard_normal((3, 3)) for _ in range(3))

    def ops(k, jobs):
        return A0[None] + k[:, None, None] * A1[None] + (k ** 2)[:, None, None] * A2[None]

    k = np.array([0.0, 0.7])
    A, dA, d2A = operator_derivative(ops, k, np.zeros(2, int))
    np.testing.assert_allclose(dA, A1[None] + 2 * k[:, None, None] * A2[None], atol=1e-8)
    # h = 1e-3·max(k, 0.01): rounding 4ε/h² ≈ 1e-5 at k = 0 (h 1e-5, one-sided), 2e-9 at 0.7 (measured 4.9e-6, 1.1e-9)
    np.testing.assert_allclose(d2A[0], 2 * A2, atol=3e-5)
    np.testing.assert_allclose(d2A[1], 2 * A2, atol=1e-8)
    V = np.array([1.3, 1.3])
    om, X = companion_roots(A, dA, None, k, V)
    for j in range(2):
        for i in range(6):
            T = om[j, i] ** 2 * np.eye(3) - (A[j] + (om[j, i] / V[j] - k[j]) * dA[j])
            assert np.linalg.norm(T @ X[j, :, i]) <= 1e-10 * np.linalg.norm(T)
    with pytest.raises(AnalysisError, match="order"):
        fl.g_method(None, None, 3)


def test_flutter_command_method_g(hp1, tmp_path):
    """`cascade-sim flutter --method g` / cs.flutter(model, "g"): the JSON names the method and
    its modes are g_method's roots."""
    import json

    import cascade_sim as cs
    from cascade_sim.cli import main

    r, src, _ = hp1
    want = fl.g_method(r, src, 1)
    res = cs.flutter(MODELS / "hp1_section.toml", "g")
    assert res.data["method"] == "g"
    got = np.array([complex(*m["s"]) for m in res.data["modes"]])
    np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(want.s), rtol=1e-9)
    path = tmp_path / "g.json"
    assert main(["flutter", str(MODELS / "hp1_section.toml"), "--method", "g2", "--json", str(path), "--quiet"]) == 0
    assert json.loads(path.read_text())["method"] == "g2"
