"""Mistuning design and statistics (seed eq.63, 85-92; Crawley & Hall 1985; Whitehead 1966).

Aerodynamics: the seed's fan (models/fan14_incompressible.toml: torsion, k = 0.495, μ = 182,
r_α = 0.4731) with β-dependent operators, because a β-independent one (the isolated
airfoil) gives [L] = L_0·I, all eigenvalues equal, and nothing for mistuning to do:

- ``SyntheticCascade`` (conftest): Theodorsen times a trigonometric factor in β; the
  blades are self-damped (Im A_0 < 0) and the tuned rotor flutters (margin -0.0087).
- ``Reactive`` (here): Im ℓ(β) the same for every β, Re ℓ(β) varying — the
  aerodynamic coupling is conservative and every travelling wave has the same
  damping.  That is the class in which Whitehead's bound is a theorem (see
  ``test_whitehead_bound_never_exceeded``).
"""

from __future__ import annotations


import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cascade_sim.stability import flutter as fl
from cascade_sim import mistuning as mt
from cascade_sim.aero import TheodorsenAero
from cascade_sim.aero.source import AeroSource, as_beta, as_k
from cascade_sim.config import load_model
from cascade_sim.errors import AnalysisError, ModelError
from cascade_sim.rotor import Rotor

from conftest import MODELS, SyntheticCascade


class Reactive(AeroSource):
    """Torsion-only operator ℓ_αα(β) = a0 + c cos(β - β_c) + j b (b < 0: damping), ℓ_αw = 1.

    Im ℓ is independent of β, so i[A] has Hermitian part b·I: uniform damping in every
    travelling wave, conservative coupling between blades.  Symmetric about β_c."""

    def __init__(self, c: float = 1.0, b: float = -0.003, a0: float = 2.7, beta_c: float = 0.0):
        self.c, self.b, self.a0, self.beta_c = c, b, a0, beta_c

    def k2l(self, beta, k):
        beta, k = as_beta(beta), as_k(k)
        ell = self.a0 + self.c * np.cos(beta - self.beta_c) + 1j * self.b
        q = np.zeros((beta.size, k.size, 2, 3), dtype=complex)
        q[:, :, 1, 1] = ell[:, None] * k[None] ** 2
        q[:, :, 1, 2] = k[None] ** 2
        return q


@pytest.fixture(scope="module")
def fan():
    return Rotor.from_model(load_model(MODELS / "fan14_incompressible.toml"))


@pytest.fixture(scope="module")
def cascade():
    return SyntheticCascade(elastic_axis=0.0, coupling=0.5)


@pytest.fixture(scope="module")
def kernel(fan, cascade):
    return mt.StabilityKernel.from_rotor(fan, cascade)


@pytest.fixture(scope="module")
def designs_002(fan, cascade, kernel):
    """The optimal (6 starts, with its p-k check) and the alternate design for ζ̄ = 0.002: two
    tests read them (verify_pk only adds ``margin_pk``, the design is the same)."""
    return (mt.optimal_mistuning(fan, cascade, 0.002, starts=6, kernel=kernel, verify_pk=True),
            mt.alternate_mistuning(fan, cascade, 0.002, kernel=kernel, verify_pk=False))


# ============================================================================ eigenvalues
def _pk_form_omegas(rotor, src, k):
    """Reference for the p-k form at one frozen k: Ω² of the generalized problem
    (K - (k/k_R)²[A(k)]/μ) q = Ω² M q with the rotor's own full matrices (scipy), not the
    kernel's blade-by-blade batched assembly."""
    import scipy.linalg as sla
    from cascade_sim.transforms import aero_matrix_blade

    La = aero_matrix_blade(fl.travelling_wave_aero(rotor, src, k)[0]) / rotor.mass_ratio
    lam = sla.eigvals(rotor.stiffness_matrix() - (k / rotor.k_ref) ** 2 * La, rotor.mass_matrix())
    return np.sort_complex(np.sqrt(lam.astype(complex)))


@pytest.mark.parametrize("dofs", [("torsion",), ("bending", "torsion")])
@pytest.mark.parametrize("form", ["eq63", "pk"])
def test_batched_kernel_equals_a_direct_solution(make_model, dofs, form):
    # Reference, eq.63: flutter.fixed_k (a different route: Mt⁻¹K instead of K⁻¹Mt, per
    # pattern); p-k form: scipy's generalized eigensolver on the full matrices.  Same
    # eigenvalues to rounding: 1e-10 relative for a 16×16 problem.
    model = make_model(n=8, dofs=dofs, structural_damping=0.01)
    rotor = Rotor.from_model(model)
    src = SyntheticCascade(elastic_axis=model.blade.elastic_axis)
    ker = mt.StabilityKernel.from_rotor(rotor, src, k=None, form=form)
    rng = np.random.default_rng(3)
    eps = 0.03 * rng.standard_normal((5, 8))
    dlt = 0.02 * rng.standard_normal((5, 8))
    om = ker.omegas(eps, dlt)
    for s in range(5):
        r = rotor.with_mistuning(eps[s], dlt[s])
        ref = np.sort_complex(fl.fixed_k(r, src).Omega) if form == "eq63" else _pk_form_omegas(r, src, rotor.k_ref)
        assert np.max(np.abs(np.sort_complex(om[s]) - ref) / np.abs(ref)) < 1e-10


def test_each_family_is_evaluated_at_its_own_k(make_model):
    # Two families (bending at ~0.39 ω_R, torsion at ~1.0): the matched kernel's bending modes
    # are the lower half of the problem solved at k_b, its torsion modes the upper half at k_t
    # (reference: the direct p-k-form solution at each k, 1e-10), and k_b/k_t is about the
    # frequency ratio (10 %: aerodynamic mass and coupling shift the families differently).
    model = make_model(n=8, dofs=("bending", "torsion"), structural_damping=0.01)
    rotor = Rotor.from_model(model)
    src = SyntheticCascade(elastic_axis=model.blade.elastic_axis)
    ker = mt.StabilityKernel.from_rotor(rotor, src)
    assert ker.form == "pk" and ker.k.size == 2
    eps = 0.03 * np.random.default_rng(4).standard_normal(8)
    om = ker.omegas(eps)
    r = rotor.with_mistuning(mass=eps)
    ref = np.r_[_pk_form_omegas(r, src, ker.k[0])[:8], _pk_form_omegas(r, src, ker.k[1])[8:]]
    assert np.max(np.abs(om - ref) / np.abs(ref)) < 1e-10
    f = rotor.blade_frequencies()[0]
    assert ker.k[0] / ker.k[1] == pytest.approx(f[0] / f[1], rel=0.1)


@pytest.mark.parametrize("dofs", [("torsion",), ("bending", "torsion")])
def test_matched_k_is_a_fixed_point(make_model, dofs):
    # k_f = k_R·mean(Re Ω) over family f of the tuned rotor (p-k's k = k_R Re Ω, averaged over
    # the travelling waves): iterated to 1e-12.
    model = make_model(n=7, dofs=dofs, structural_damping=0.01)
    rotor = Rotor.from_model(model)
    ker = mt.StabilityKernel.from_rotor(rotor, SyntheticCascade(elastic_axis=model.blade.elastic_axis))
    mean = ker.omegas().real.reshape(len(dofs), 7).mean(axis=1)
    assert np.allclose(ker.k, rotor.k_ref * mean, rtol=1e-10)


@pytest.mark.parametrize("dofs", [("torsion",), ("bending", "torsion")])
@pytest.mark.parametrize("form", ["pk", "eq63"])
def test_sensitivities_match_finite_differences(make_model, dofs, form):
    # The design's analytic gradients are those of exactly what is evaluated (each family with
    # its own matrices).  Reference: central differences of the kernel's eigenvalues (h = 1e-6:
    # truncation O(h²) ~ 1e-12, rounding ~1e-16/h ~ 1e-10 of |∂ζ|), so 1e-6 of the largest.
    model = make_model(n=7, dofs=dofs, structural_damping=0.005)
    rotor = Rotor.from_model(model)
    ker = mt.StabilityKernel.from_rotor(rotor, SyntheticCascade(elastic_axis=model.blade.elastic_axis),
                                        form=form)
    assert ker.k.size == len(dofs)
    rng = np.random.default_rng(1)
    eps, dlt = 0.03 * rng.standard_normal(7), 0.02 * rng.standard_normal(7)
    z, dm, dk, om = ker.sensitivities(eps, dlt)
    order = np.argsort(om.real)
    h = 1e-6
    for j in (0, 4):
        for which, grad in (("m", dm), ("k", dk)):
            e1, e2, d1, d2 = eps.copy(), eps.copy(), dlt.copy(), dlt.copy()
            if which == "m":
                e1[j] += h
                e2[j] -= h
            else:
                d1[j] += h
                d2[j] -= h
            fd = (ker.damping(e1, d1) - ker.damping(e2, d2)) / (2 * h)  # sorted by Re Ω
            assert np.max(np.abs(fd - grad[order, j])) < 1e-6 * np.abs(grad).max()


def test_repeated_eigenvalues_get_the_cluster_mean_derivative(fan):
    # Isolated airfoil: [L] = L_0 I, all 14 eigenvalues equal (a 14-fold semisimple cluster);
    # individual derivatives do not exist but the cluster mean is analytic.  Reference: the
    # finite difference of the mean ζ along a direction (exact to O(h) ~ 1e-7 relative since
    # the cluster splits at second order in h for a 14-fold root).
    ker = mt.StabilityKernel.from_rotor(fan, TheodorsenAero(elastic_axis=0.0))
    v = np.random.default_rng(0).standard_normal(14)
    z, dm, _, _ = ker.sensitivities(np.zeros(14))
    assert np.ptp(z) < 1e-12
    assert np.all(np.isfinite(dm)) and np.ptp(dm, axis=0).max() < 1e-12  # same for all members
    h = 1e-6
    fd = (ker.damping(h * v).mean() - ker.damping(-h * v).mean()) / (2 * h)
    assert dm[0] @ v == pytest.approx(fd, rel=1e-5, abs=1e-9)


# ============================================================================ agreement with p-k
@pytest.fixture(scope="module")
def compressor():
    from cascade_sim.aero import make_source

    model = load_model(MODELS / "compressor24.toml")
    rotor, src = Rotor.from_model(model), make_source(model)
    return rotor, src, fl.pk(rotor, src)


def _pk_tolerance(ker, eps, dlt):
    """The kernel's stated accuracy against p-k at one pattern: the first-order change of the
    margin when every mode's aerodynamics move from its family's k to its own (pk_deviation),
    with 50 % on top for the second-order remainder, plus p-k's own convergence (1e-7)."""
    z, dz = ker.pk_deviation(eps, dlt)
    return z, dz, 1.5 * abs(np.min(z + dz) - np.min(z)) + 1e-7


def test_compressor24_default_margin_is_the_pk_margin(compressor, tmp_path):
    # The defect of issue 11: one k for every mode (k_R·mean Re Ω = 0.345, between the bending
    # family at ~0.20 and the torsion family at ~0.51) gave the nominal margin -0.0062 and
    # P(flutter) = 1, while p-k (flutter.pk, every mode at its own k) gives +0.0054.  Now the
    # kernel's default (each family at its own k, p-k's equation) gives the p-k margin within
    # its stated accuracy (_pk_tolerance; here 1.4e-5 of a 2e-5 tolerance) - from the library,
    # `montecarlo` and `mistune` alike - and the first-order estimate recovers the rest (10 %
    # of the difference: the remainder is second order in the k spread).
    import json

    from cascade_sim.mistuning_cli import run_mistune, run_montecarlo

    rotor, src, pk_res = compressor
    ker = mt.StabilityKernel.from_rotor(rotor, src)
    eps, dlt = rotor.mass_mistuning, rotor.stiffness_mistuning
    z, dz, tol = _pk_tolerance(ker, eps, dlt)
    assert ker.k.size == 2 and ker.k[0] < 0.25 < 0.45 < ker.k[1]
    assert abs(ker.margin(eps, dlt) - pk_res.margin) <= tol
    assert abs(np.min(z + dz) - pk_res.margin) <= 0.1 * abs(np.min(z) - pk_res.margin) + 1e-8
    mc = run_montecarlo(str(MODELS / "compressor24.toml"), 0.001, 16, engine_order=None, parallel=False,
                        quiet=True, json_path=str(tmp_path / "mc.json"))
    data = json.loads((tmp_path / "mc.json").read_text())
    assert abs(data["nominal_margin"] - pk_res.margin) <= tol and data["p_flutter"] == 0.0
    assert abs(data["aerodynamics"]["nominal_margin_pk_first_order"] - pk_res.margin) < 1e-6
    # mistune designs from the tuned rotor: its reported tuned margin against p-k of the tuned rotor
    tuned = rotor.with_mistuning(np.zeros(24), np.zeros(24))
    pk_t = fl.pk(tuned, src, start=pk_res).margin
    md = run_mistune(str(MODELS / "compressor24.toml"), 0.0, quiet=True, verify_pk=False)
    assert abs(md["tuned_margin"] - pk_t) <= _pk_tolerance(ker, None, None)[2]
    assert md["psi"] == 0.0  # stable tuned: nothing to design


def test_users_table_model_margin_is_the_pk_margin():
    # The same compressor with its aerodynamics from a user's table (1 % noise, k = 0.05-1.5,
    # splined): the same statement as for the built-in operator (kernel 0.005326, p-k 0.005300,
    # the first-order estimate 0.0053002).
    from cascade_sim.aero import make_source

    model = load_model(MODELS / "compressor24_table.toml")
    rotor, src = Rotor.from_model(model), make_source(model)
    eps, dlt = rotor.mass_mistuning, rotor.stiffness_mistuning
    ref = fl.pk(rotor, src).margin
    ker = mt.StabilityKernel.from_rotor(rotor, src)
    z, dz, tol = _pk_tolerance(ker, eps, dlt)
    assert abs(ker.margin(eps, dlt) - ref) <= tol
    assert abs(np.min(z + dz) - ref) <= 0.1 * abs(np.min(z) - ref) + 1e-8


@pytest.mark.parametrize("pattern", ["tuned", "alternate 5 %"])
def test_one_dof_fan_margin_is_the_pk_margin(fan, pattern):
    # One family: the matched k is the old one's fixed point k_R·mean(Re Ω).  With p-k's
    # equation the margin is p-k's within the stated accuracy (tuned: 7e-5 of the -0.0161; with
    # 5 % alternate mistuning the frequencies, hence the k, spread by 5 %), and the first-order
    # estimate recovers 90 % of the rest.  The seed's eq.63 form is kept (form="eq63"): it scales
    # the aerodynamic force with the complex Ω², which moves ζ by O(ζ Re A/(μ r_α²)) — 1.3e-3 here,
    # far outside the p-k form's tolerance for the tuned rotor (so the test tells the forms apart).
    from cascade_sim.aero import make_source

    src = make_source(load_model(MODELS / "fan14_incompressible.toml"))
    eps = np.zeros(14) if pattern == "tuned" else mt.alternate_pattern(14, 0.05)
    ref = fl.pk(fan.with_mistuning(mass=eps), src).margin
    ker = mt.StabilityKernel.from_rotor(fan, src)
    z, dz, tol = _pk_tolerance(ker, eps, None)
    assert abs(ker.margin(eps) - ref) <= tol
    assert abs(np.min(z + dz) - ref) <= 0.1 * abs(np.min(z) - ref) + 1e-8
    if pattern == "tuned":
        old = mt.StabilityKernel.from_rotor(fan, src, form="eq63")
        assert abs(old.margin(eps) - ref) > 10 * tol


# ============================================================================ seed's mechanisms
def test_zero_mean_mistuning_leaves_the_centroid(kernel):
    # eq.85 exactly: Σ 1/Ω_k² = tr(K⁻¹M_t) is linear in ε, so zero-mean mass mistuning leaves
    # it unchanged (1e-12 relative, rounding); the centroid ⟨s⟩ (eq.88) then moves only at
    # second order: doubling the RMS quadruples the shift (3.5-4.5 allows the O(ε³) term).
    rng = np.random.default_rng(5)
    v = rng.standard_normal(14)
    v -= v.mean()
    v /= np.sqrt(np.mean(v * v))
    om0 = kernel.omegas()
    for t in (0.01, 0.03):
        om = kernel.omegas(t * v)
        assert np.sum(1 / om**2) == pytest.approx(np.sum(1 / om0**2), rel=1e-12)
    c0 = kernel.centroid()
    d1 = abs(kernel.centroid(0.01 * v) - c0)
    d2 = abs(kernel.centroid(0.02 * v) - c0)
    assert 3.5 < d2 / d1 < 4.5
    # non-zero mean does move it, by eq.88: Im⟨s⟩ changes by about -⟨ε⟩/2 (10 %: eq.88 is first order
    # and uses Ω_R = 1)
    shift = kernel.centroid(np.full(14, 0.01)) - c0
    assert shift.imag == pytest.approx(-0.01 / 2 * c0.imag, rel=0.1)


@pytest.mark.parametrize("which", ["mass", "stiffness"])
def test_first_order_change_is_zero_for_tuned_1dof_rotor(kernel, which):
    # Tuned travelling waves have uniform amplitude, y_i x_i = 1/N for every blade, so
    # ∂λ_n/∂ε_i is the same for every i: zero along every zero-mean direction (rounding,
    # 1e-9 of the gradient norm).  Hence the margin changes at second order: ratio 4 for
    # doubling (3.5-4.5 for the cubic term).
    eps = None
    z, dm, dk, _ = kernel.sensitivities(eps)
    g = dm if which == "mass" else dk
    g0 = g - g.mean(axis=1, keepdims=True)
    # (scale: the larger gradient.  With g = 0 and the p-k form a uniform mass change only
    # rescales Ω², leaving every ζ alone, so the whole mass gradient is rounding; with eq.63 the
    # same holds for a uniform stiffness change)
    assert np.abs(g0).max() < 1e-9 * max(np.abs(dm).max(), np.abs(dk).max())
    v = np.where(np.arange(14) % 2 == 0, 1.0, -1.0)  # alternate, zero mean
    m0 = kernel.margin()
    args = (lambda t: (t * v, None)) if which == "mass" else (lambda t: (None, t * v))
    r = (kernel.margin(*args(0.004)) - m0) / (kernel.margin(*args(0.002)) - m0)
    assert 3.5 < r < 4.5


def test_no_pattern_lifts_the_margin_past_the_centroid(kernel):
    # Seed ("Mechanisms and Limitations"): min ζ_i ≤ ζ of the centroid for any pattern; 500
    # random patterns up to 20 % RMS, some far stabler than tuned.
    rng = np.random.default_rng(2)
    rms = rng.uniform(0, 0.2, 500)[:, None]
    e = rms * rng.standard_normal((500, 14))
    e -= e.mean(axis=1, keepdims=True)
    m = kernel.margin(e)
    c = kernel.centroid(e)
    zc = -c.real / np.abs(c)
    assert np.all(m <= zc)
    assert m.max() > kernel.margin() + 0.005  # the patterns do stabilise
    # and, zero-mean mistuning leaving the centroid in place (eq.88), below the *tuned*
    # centroid's ζ too, up to 10 % RMS (where the centroid's second-order drift is still small)
    small = rms[:, 0] <= 0.1
    assert np.all(m[small] <= mt.centroid_damping(kernel))


def test_flat_plate_fan_is_self_damped_but_flutters_tuned(fan):
    # The seed's fan (Fig. 9-10) with the incompressible flat-plate cascade at solidity 1.404
    # (stagger 60°, not given by the seed): blades self-damped (Im A_0 < 0, eq.88-89), the tuned
    # rotor flutters with several unstable travelling waves (the seed has 4 of 14), and
    # alternate mistuning stabilises it — the premise of the whole mistuning design.
    flatplate = pytest.importorskip("cascade_sim.aero.flatplate")
    src = flatplate.FlatPlateCascade(1 / 1.404, 60.0, elastic_axis=0.0)
    assert fl.self_damped(fan, src)
    ker = mt.StabilityKernel.from_rotor(fan, src)
    z = ker.damping()
    assert 2 <= np.sum(z < 0) <= 7 and mt.centroid_damping(ker) > 0
    alt = mt.alternate_mistuning(fan, src, 0.0, kernel=ker, verify_pk=False)
    assert 0.01 < alt.psi < 0.1


# ============================================================================ design
def test_alternate_cost_is_the_crossing(fan, cascade, kernel):
    # Brent's root: the margin at Δ equals ζ̄ to 1e-9; 1 % less mistuning misses it.
    d = mt.alternate_mistuning(fan, cascade, 0.002, kernel=kernel, verify_pk=False)
    a = d.info["amplitude"]
    assert d.margin == pytest.approx(0.002, abs=1e-9)
    assert kernel.margin(mt.alternate_pattern(14, 0.99 * a)) < 0.002
    assert d.psi == pytest.approx(abs(a), rel=1e-12)


def test_mass_and_stiffness_together_need_half_the_level(fan, cascade, kernel):
    # One DOF, μ ≫ 1: what stabilises is the split of blade frequencies ω_i ∝ sqrt((1+δ)/(1+ε)).
    # ε = +Δ with δ = -Δ splits them twice as much as ε = +Δ alone, so the alternate design with
    # both needs about half the level (5 %: the aerodynamic mass ratio also changes with ε, O(1/μ)).
    m = mt.alternate_mistuning(fan, cascade, 0.0, "mass", kernel=kernel, verify_pk=False)
    b = mt.alternate_mistuning(fan, cascade, 0.0, "both", kernel=kernel, verify_pk=False)
    k = mt.alternate_mistuning(fan, cascade, 0.0, "stiffness", kernel=kernel, verify_pk=False)
    assert b.psi / m.psi == pytest.approx(0.5, rel=0.05)
    assert k.psi / m.psi == pytest.approx(1.0, rel=0.05)
    assert np.allclose(b.stiffness, -b.mass)


def test_optimal_mistuning_meets_target_and_beats_alternate(designs_002):
    # Crawley & Hall: the optimum satisfies every ζ_i ≥ ζ̄ (1e-6: SLSQP's feasibility
    # tolerance after scaling), has at least one active constraint (else ψ could shrink),
    # and costs less than alternate mistuning (the seed's Fig. 11: about half).  ψ_alt/ψ_opt
    # for this operator is 1.69; asserting > 1.3 leaves room for the optimiser's local optima.
    opt, alt = designs_002
    assert opt.margin >= 0.002 - 1e-6
    assert opt.active.sum() >= 1
    assert opt.psi == pytest.approx(mt.mistuning_cost(opt.mass), rel=1e-12)
    assert alt.psi / opt.psi > 1.3
    assert opt.margin_pk is not None and abs(opt.margin_pk - opt.margin) < 5e-3  # p-k: same sign of effect
    assert opt.margin <= opt.centroid_damping


def test_pk_corrected_optimum_holds_with_pk(fan, cascade):
    # Reference: flutter.pk on the returned design (the seed's eq.63 is fixed-k; with 4-6 %
    # frequency spread between the mistuned modes their k differ, and p-k moves the margin by
    # ~1e-3).  The corrected design's p-k margin meets ζ̄ (2e-5, the loop's tolerance).
    r12 = mt.rotor_with_blades(fan, 12)
    d = mt.optimal_mistuning_pk(r12, cascade, 0.0, starts=3)
    assert d.margin_pk >= -2e-5
    assert fl.pk(r12.with_mistuning(mass=d.mass), cascade).margin == pytest.approx(d.margin_pk, abs=1e-12)


def test_trust_constr_finds_a_comparable_optimum(fan, cascade, kernel):
    # A second optimiser on the same problem (N = 12, ζ̄ = 0): within 10 % of SLSQP's cost
    # (both are local; the problem has many local optima of similar cost, Fig. 14's "fine structure").
    r12 = mt.rotor_with_blades(fan, 12)
    ker = mt.StabilityKernel.from_rotor(r12, cascade)
    a = mt.optimal_mistuning(r12, cascade, 0.0, starts=3, kernel=ker, verify_pk=False)
    b = mt.optimal_mistuning(r12, cascade, 0.0, starts=3, kernel=ker, verify_pk=False, method="trust-constr")
    assert b.margin >= -1e-6
    assert b.psi == pytest.approx(a.psi, rel=0.1)


def test_unreachable_target_names_the_centroid_bound(fan, cascade, kernel):
    zc = mt.centroid_damping(kernel)
    with pytest.raises(AnalysisError, match="centroid") as exc:
        mt.optimal_mistuning(fan, cascade, zc + 0.001, kernel=kernel, verify_pk=False)
    assert "target_damping" in str(exc.value) and "best margin" in str(exc.value)


# ============================================================================ sensitivity (eq.92)
def test_worst_case_errors_beat_random_arrangements(kernel):
    # The worst case over the sphere of RMS r must be at least as bad as any of 400 random
    # points on that sphere (exactly RMS r), and itself have RMS r (1e-12).
    base = mt.alternate_pattern(14, 0.05)
    wc = mt.worst_case_errors(kernel, base, None, 0.01, starts=6)
    assert np.sqrt(np.mean(wc.errors**2)) == pytest.approx(0.01, rel=1e-9)
    rng = np.random.default_rng(7)
    e = rng.standard_normal((400, 14))
    e *= 0.01 / np.sqrt(np.mean(e * e, axis=1, keepdims=True))
    assert wc.margin <= kernel.margin(base[None] + e).min()
    assert wc.margin < wc.nominal_margin


def test_optimal_pattern_is_more_fragile_than_alternate(designs_002, kernel):
    # Seed Figs 15-16: under 1 % RMS worst-case errors the optimal design (ζ̄ = 0.002) loses
    # much more margin than the alternate design of the same nominal margin.
    opt, alt = designs_002
    w_opt = mt.worst_case_errors(kernel, opt.mass, None, 0.01, starts=6)
    w_alt = mt.worst_case_errors(kernel, alt.mass, None, 0.01, starts=6)
    assert (opt.margin - w_opt.margin) > 1.5 * (alt.margin - w_alt.margin)


# ============================================================================ forced response
def test_tuned_forced_response_is_the_travelling_wave_closed_form(fan, cascade):
    # Reference: the tuned rotor under engine order r responds in wave r alone:
    # q̄ = (Ω²/μ)A_w / (k̂(1+jg) - Ω²(m̂ + A(β_r)/μ)) on every blade (rounding, 1e-11).
    fk = mt.ForcedKernel.from_rotor(fan, cascade, engine_order=3, k=fan.k_ref)
    Om = np.linspace(0.9, 1.0, 7)
    a = fk.response(None, None, Om)
    motion, gust = fan.aero_k2l(cascade, fan.k_ref)
    A = motion[0, 3, 0, 0] / fan.k_ref**2
    Aw = gust[0, 3, 0] / fan.k_ref**2
    mu, m, k = fan.mass_ratio, fan.section_mass()[0, 0], fan.section_stiffness()[0, 0]
    ref = np.abs(Om**2 * Aw / mu / (k - Om**2 * (m + A / mu)))
    assert np.allclose(a, ref[:, None], rtol=1e-11)


@pytest.mark.parametrize("model", ["fan14_incompressible", "compressor24", "compressor24_table"])
def test_forced_response_sees_the_aerodynamics_at_the_forcing_frequency(model):
    # Reference: the tuned rotor under engine order r responds in wave r alone, so per
    # frequency a d×d solve with A(β_r, k_R Ω) evaluated directly at that Ω:
    # [K̂(1+jg) - Ω²(M̂ + A/μ)] x = (Ω²/μ) A_w.  The kernel interpolates the aerodynamics in Ω
    # (cubic spline on 257 points, 1e-7 of |A| for these smooth flat-plate coefficients; the
    # response near resonance amplifies that by |Z|/|ΔZ| ~ 1/(2ζ) ≤ 100): 1e-5.  Both families
    # of the 2-DOF blade (bending near Ω = 0.39, torsion near 1.0) are swept; the user's table
    # (compressor24_table) is splined in k itself, and the band stops where the table's k does.
    # Frozen at k_R the bending resonance would be off (checked: ≥ 1e-3 different).
    from cascade_sim.aero import make_source

    m = load_model(MODELS / f"{model}.toml")
    rotor, src = Rotor.from_model(m), make_source(m)
    r = 3
    fk = mt.ForcedKernel.from_rotor(rotor, src, engine_order=r)
    Om = np.linspace(*fk.window(0.0), 60)
    a = fk.response(None, None, Om)
    motion, gust = rotor.aero_k2l(src, rotor.k_ref * Om)
    kk = (rotor.k_ref * Om)[:, None, None]
    A, Aw = motion[:, r] / kk**2, gust[:, r] / kk[:, :, 0] ** 2
    mu, M = rotor.mass_ratio, rotor.section_mass()
    K = rotor.section_stiffness() * (1 + 1j * rotor.damping)[:, None]
    Z = K[None] - (Om**2)[:, None, None] * (M[None] + A / mu)
    x = np.linalg.solve(Z, ((Om**2)[:, None] * Aw / mu)[..., None])[..., 0]
    ref = np.abs(x[:, rotor.dofs.index("torsion")])
    assert np.allclose(a, ref[:, None], rtol=1e-5)
    frozen = mt.ForcedKernel.from_rotor(rotor, src, engine_order=r, k=rotor.k_ref).response(None, None, Om)
    assert np.max(np.abs(frozen[:, 0] - ref) / ref) > 1e-3


@settings(max_examples=40, deadline=None)
@given(n=st.integers(3, 16), rms=st.floats(0.0, 0.08), seed=st.integers(0, 2**31 - 1),
       kind=st.sampled_from(["mass", "stiffness"]), c=st.floats(0.1, 2.0), b=st.floats(-0.2, -0.001),
       order=st.integers(0, 20))
def test_whitehead_bound_never_exceeded(fan, n, rms, seed, kind, c, b, order):
    # Whitehead (1966) bound (1+√N)/2, the setting where it is a theorem: one DOF per blade;
    # the dynamic stiffness Z(Ω) = H + jγI with H Hermitian (any mass or stiffness mistuning,
    # conservative aerodynamic coupling, no structural damping g) and γ the same for every
    # travelling wave (Im ℓ(β) = b for all β); forcing of equal amplitude on every blade
    # (an engine-order gust).  Energy: γ|q|² = Im(qᴴf) gives
    # max_i|q_i| ≤ (1+√N)/2 · |f_i|/γ, and |f_i|/γ = |ℓ_w/b| is exactly the tuned peak.
    # Checked at every frequency of a grid through the band (no peak search involved),
    # 20 patterns per example; 1e-9 relative for rounding.
    rotor = mt.rotor_with_blades(fan, n)
    fk = mt.ForcedKernel.from_rotor(rotor, Reactive(c=c, b=b), engine_order=order)
    x = mt.random_pattern(n, rms, seed, size=20)
    x = np.clip(x, -0.5, 0.5)
    Om = np.linspace(*fk.window(0.2), 301)
    a = fk.response(x, None, Om) if kind == "mass" else fk.response(None, x, Om)
    tuned_peak = 1.0 / abs(b)
    assert a.max() <= mt.whitehead_bound(n) * tuned_peak * (1 + 1e-9)
    # the peak search agrees with this tuned peak (5 zooms of 10×: 1e-6)
    assert fk.tuned_peak() == pytest.approx(tuned_peak, rel=1e-6)


def test_montecarlo_amplification_respects_whitehead_in_his_setting(fan):
    # The Monte Carlo path (batched peak search) in the theorem's setting (see above): no sample
    # above (1+√N)/2 (1e-9), and the distribution is non-trivial (some samples amplify > 1.2).
    r = mt.montecarlo(fan, Reactive(c=1.0, b=-0.01), 0.02, 256, engine_order=0, batch_size=128, seed=4)
    assert np.all(np.isfinite(r.amplification))
    assert r.amplification.max() <= mt.whitehead_bound(14) * (1 + 1e-9)
    assert r.amplification.max() > 1.2 and r.to_dict()["amplification"]["exceeds_bound"] == 0


def test_whitehead_worst_case_comes_close_where_theory_says(fan):
    # Whitehead (1998): the bound is approached for small damping with mistuning comparable to
    # the coupling and coupling symmetric about the excited wave.  Here ζ ≈ 4e-5, coupling spread
    # of the tuned frequencies ≈ 1.2 %, mass RMS 2 % (frequency RMS 1 %): the worst case found
    # reaches ≥ 97 % of (1+√14)/2 = 2.371 (it reaches 99.9 %).  Random patterns of the same RMS
    # stay far below (≤ 85 %), so the search is doing the work.  The search is local: with 8
    # starts one seed stopped at 93 % or 98.5 % depending on the BLAS threads' rounding; with
    # the default 16 starts both seeds reach 99.9 % either way.
    fk = mt.ForcedKernel.from_rotor(fan, Reactive(c=1.0, b=-0.003), engine_order=0)
    wc = mt.worst_case_amplification(fk, 0.02)
    assert wc.amplification <= wc.bound * (1 + 1e-6)
    assert wc.amplification >= 0.97 * wc.bound
    rnd = mt.amplification(fk, mt.random_pattern(14, 0.02, 1, size=50), None)
    assert rnd.max() < 0.9 * wc.bound


# ============================================================================ Monte Carlo
def _mc(fan, cascade, **kw):
    return mt.montecarlo(fan, cascade, 0.01, 300, base_mass=mt.alternate_pattern(14, 0.05), batch_size=64,
                         engine_order=2, seed=11, **kw)


def test_montecarlo_is_reproducible_and_seeded(fan, cascade):
    # Same seed → identical arrays; another seed → different; samples count and batches as asked.
    a, b = _mc(fan, cascade), _mc(fan, cascade)
    assert np.array_equal(a.margin, b.margin)
    assert np.array_equal(a.amplification, b.amplification, equal_nan=True)
    c = mt.montecarlo(fan, cascade, 0.01, 300, base_mass=mt.alternate_pattern(14, 0.05), batch_size=64, seed=12)
    assert not np.array_equal(a.margin, c.margin)
    assert a.margin.size == 300 and a.n_batches == 5
    # batched evaluation equals per-sample fixed_k (the reference), sample 0 of batch 0
    e = 0.01 * np.random.default_rng(np.random.SeedSequence(11).spawn(5)[0]).standard_normal((64, 14))
    pat = mt.alternate_pattern(14, 0.05) + e[0]
    ker = mt.StabilityKernel.from_rotor(fan, cascade)
    om = _pk_form_omegas(fan.with_mistuning(mass=pat), cascade, ker.k[0])
    assert a.margin[0] == pytest.approx(np.min(om.imag / np.abs(om)), rel=1e-10)


def test_montecarlo_parallel_equals_serial(fan, cascade):
    pytest.importorskip("dask.distributed")
    from dask.distributed import Client, LocalCluster

    serial = _mc(fan, cascade)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cl, \
            Client(cl) as client:
        par = _mc(fan, cascade, client=client)
    assert par.parallel.startswith("dask")
    assert np.array_equal(serial.margin, par.margin)
    assert np.array_equal(serial.amplification, par.amplification, equal_nan=True)


def test_velocity_sweep_of_patterns(fan, cascade):
    # Reference: a kernel built at each velocity by hand; serial sweep equals it exactly, and
    # the margin falls with velocity for the tuned rotor here (flutter gets worse as k drops).
    pats = np.vstack([np.zeros(14), mt.alternate_pattern(14, 0.05)])
    U = fan.velocity * np.array([0.8, 1.0, 1.2])
    m = mt.sweep_margin(fan, cascade, U, pats)
    for i, u in enumerate(U):
        ker = mt.StabilityKernel.from_rotor(fan.with_flow(velocity=u), cascade)
        assert np.array_equal(m[i], ker.margin(pats))
    assert m.shape == (3, 2) and np.all(np.diff(m[:, 0]) < 0)


def test_unreachable_scheduler_fails_fast():
    pytest.importorskip("dask.distributed")
    import time

    t0 = time.perf_counter()
    with pytest.raises(AnalysisError, match="could not reach the Dask scheduler"):
        mt.connect("tcp://127.0.0.1:9", timeout=1.0)
    assert time.perf_counter() - t0 < 10


def test_without_dask_runs_serially_and_says_so(fan, cascade, monkeypatch):
    monkeypatch.setattr(mt.scatter, "dask_available", lambda: False)
    notes = []
    r = mt.montecarlo(fan, cascade, 0.01, 50, parallel=True, say=notes.append)
    assert r.parallel == "serial" and any("serially" in n for n in notes)


# ============================================================================ patterns, bad input
def test_measured_frequencies_give_the_blade_frequencies(fan, tmp_path):
    # Reference: Rotor.blade_frequencies, ω_i = ω_0 sqrt((1+δ)/(1+ε)): the pattern built from
    # measured frequencies reproduces their ratios to the nominal (rounding, 1e-12).
    f = 200.0 * (1 + 0.01 * np.sin(np.arange(14)))
    p = tmp_path / "freqs.csv"
    p.write_text("# blade frequencies, Hz\nfrequency\n" + "\n".join(f"{v:.15g}" for v in f) + "\n")
    for applies in ("stiffness", "mass"):
        eps, dlt = mt.measured_pattern(p, "frequency", nominal=200.0, applies_to=applies)
        om = fan.with_mistuning(eps, dlt).blade_frequencies()[:, 0]
        assert np.allclose(om, f / 200.0, rtol=1e-12)
    eps, _ = mt.measured_pattern([1.0, 1.1, 0.9], "mass")
    assert np.allclose(eps, [0.0, 0.1, -0.1])


def test_random_pattern_is_seeded_with_the_rms():
    a, b = mt.random_pattern(14, 0.01, 3, size=2000), mt.random_pattern(14, 0.01, 3, size=2000)
    assert np.array_equal(a, b)
    assert np.sqrt(np.mean(a * a)) == pytest.approx(0.01, rel=0.03)  # 28000 draws: ±1.3 % at 3σ


@pytest.mark.parametrize("bad", [-0.01, float("nan"), float("inf")])
def test_bad_rms_is_rejected(fan, cascade, bad):
    with pytest.raises(AnalysisError, match="rms"):
        mt.montecarlo(fan, cascade, bad, 10)
    with pytest.raises(AnalysisError, match="rms"):
        mt.random_pattern(14, bad)


def test_non_positive_mass_is_rejected(kernel):
    x = np.zeros(14)
    x[3] = -1.0
    with pytest.raises(ModelError, match="blade 3.*non-positive"):
        kernel.margin(x)
    with pytest.raises(ModelError, match="stiffness"):
        kernel.margin(None, x)


def test_cli_functions_write_json_and_plots(fan, cascade, tmp_path):
    import json

    from cascade_sim.mistuning_cli import run_mistune, run_montecarlo

    out = run_mistune(str(MODELS / "fan14_incompressible.toml"), 0.0, pattern="alternate", plot_dir=str(tmp_path),
                      json_path=str(tmp_path / "m.json"), quiet=True, source=cascade, verify_pk=False)
    data = json.loads((tmp_path / "m.json").read_text())
    assert data["pattern"] == "alternate" and data["margin"] == pytest.approx(0.0, abs=1e-9)
    assert len(out["plots"]) == 2 and all(__import__("os").path.getsize(p) > 1000 for p in out["plots"])
    mc = run_montecarlo(str(MODELS / "fan14_incompressible.toml"), 0.01, 100, pattern="alternate", amplitude=0.05,
                        parallel=False, plot_dir=str(tmp_path), json_path=str(tmp_path / "mc.json"),
                        quiet=True, source=cascade)
    data = json.loads((tmp_path / "mc.json").read_text())
    assert data["samples"] == 100 and 0 <= data["p_flutter"] <= 1 and len(mc["plots"]) == 2


# ============================================================================ strict JSON, bad input, sizes
def _strict_load(path):
    """json.loads that refuses NaN/Infinity (as JavaScript's JSON.parse and jq do)."""
    import json

    def no(c):
        raise ValueError(f"{path}: non-standard JSON constant {c}")

    return json.loads(path.read_text(), parse_constant=no)


def test_montecarlo_json_is_strict_when_no_sample_is_stable(fan, tmp_path):
    # fan14 with its flat-plate aerodynamics flutters tuned (margin -0.016), so with 0.1 % scatter
    # no sample is stable and there is no amplification: the JSON says null and why, never NaN.
    from cascade_sim.mistuning_cli import run_montecarlo

    out = run_montecarlo(str(MODELS / "fan14_incompressible.toml"), 0.001, 20, pattern="tuned", parallel=False, quiet=True,
                         json_path=str(tmp_path / "mc.json"))
    data = _strict_load(tmp_path / "mc.json")
    am = data["amplification"]
    assert data["p_flutter"] == 1.0 and am["stable_samples"] == 0
    assert am["mean"] is None and am["max"] is None and "no sample is stable" in am["reason"]
    assert out["amplification"]["q95"] is None and "null_means_not_finite" not in data


def test_mistune_json_is_strict_with_unreachable_cost_curve_targets(fan, cascade, tmp_path):
    # ζ̄ = 0.5 is far past the centroid bound: the cost curve has null there, with the reason.
    from cascade_sim.mistuning_cli import run_mistune

    run_mistune(str(MODELS / "fan14_incompressible.toml"), 0.0, pattern="alternate", quiet=True, source=cascade,
                verify_pk=False, cost_curve_targets=[0.0, 0.5], cost_curve_blades=(6,), starts=2,
                json_path=str(tmp_path / "m.json"), plot_dir=str(tmp_path))
    data = _strict_load(tmp_path / "m.json")
    cc = data["cost_curve"]
    assert cc["optimal"]["6"][0] > 0 and cc["optimal"]["6"][1] is None and cc["ratio"]["6"][1] is None
    assert any(u["target"] == 0.5 and "centroid" in u["reason"] for u in cc["unreachable"])


def test_strict_writer_replaces_any_non_finite_number(tmp_path):
    # The safety net under the producers: NaN/inf anywhere become null, their paths listed.
    from cascade_sim.io_utils import write_json

    write_json(str(tmp_path / "x.json"), {"a": float("nan"), "b": [1.0, np.inf], "c": np.float64(2.0)})
    data = _strict_load(tmp_path / "x.json")
    assert data["a"] is None and data["b"] == [1.0, None] and data["c"] == 2.0
    assert data["null_means_not_finite"] == ["a", "b[1]"]


def _cli(argv, capsys):
    from cascade_sim.cli import main

    code = main(argv)
    return code, capsys.readouterr().err.strip().splitlines()


@pytest.mark.parametrize("argv,expected", [
    (["mistune", str(MODELS / "fan14_incompressible.toml"), "--target-damping", "0", "--starts", "0"],
     "--starts: value 0: expected an integer >= 1 (the number of optimisation starts)"),
    (["mistune", str(MODELS / "fan14_incompressible.toml"), "--target-damping", "0", "--starts", "-3"],
     "--starts: value -3: expected an integer >= 1 (the number of optimisation starts)"),
    (["montecarlo", str(MODELS / "fan14_incompressible.toml"), "--rms", "0.01", "--samples", "0", "--serial"],
     "--samples: value 0: expected an integer >= 1 (the number of Monte Carlo samples)"),
    (["montecarlo", str(MODELS / "fan14_incompressible.toml"), "--rms", "0.01", "--samples", "-3", "--serial"],
     "--samples: value -3: expected an integer >= 1 (the number of Monte Carlo samples)"),
])
def test_cli_refuses_counts_below_one(argv, expected, capsys):
    # in the '--OPTION: ...' form of every other option error (was "--samples = -3: ...")
    code, err = _cli(argv, capsys)
    assert code == 2 and err == [f"cascade-sim: error: {expected}"], err


def test_montecarlo_refuses_a_run_over_the_memory_limit(fan, cascade):
    # 10⁹ samples hold 8 GB of margins alone (8 bytes each): refused before any work, with the
    # number, the limit and how to override; the limits can be moved or lifted.
    with pytest.raises(AnalysisError) as exc:
        mt.montecarlo(fan, cascade, 0.01, 10**9, parallel=False)
    msg = str(exc.value)
    assert "1000000000" in msg and "memory limit of 2 GiB" in msg and "--force" in msg
    with pytest.raises(AnalysisError, match="time limit"):
        mt.montecarlo(fan, cascade, 0.01, 50, parallel=False, max_seconds=1e-9)
    assert mt.montecarlo(fan, cascade, 0.01, 50, parallel=False, max_seconds=1e-9, force=True).margin.size == 50


def test_montecarlo_estimate_scales_with_samples(fan, cascade):
    # The memory estimate is exact arithmetic: 8 bytes per sample and result array plus one
    # batch's work arrays, so 10⁶ more samples add 8 MB per array.
    task = mt.scatter._Batch(mt.StabilityKernel.from_rotor(fan, cascade), None, None, None, np.zeros(14),
                             np.zeros(14), 0.01, "mass")
    a = mt.estimate_montecarlo(task, 10**6, 256)
    b = mt.estimate_montecarlo(task, 2 * 10**6, 256)
    assert b.bytes - a.bytes == pytest.approx(8e6, rel=1e-12)
    assert a.seconds_per_sample > 0 and a.calibration_samples == 8 and "ms a sample" in a.describe()


def test_cli_montecarlo_refuses_huge_sample_counts(capsys):
    # `--samples 1e9` (scientific notation accepted for a whole number): one line, exit 2.
    code, err = _cli(["montecarlo", str(MODELS / "fan14_incompressible.toml"), "--rms", "0.01", "--samples", "1e9",
                      "--serial"], capsys)
    assert code == 2 and len(err) == 1 and "1000000000" in err[0] and "--force" in err[0]


def test_library_refuses_zero_starts(fan, cascade, kernel):
    for call in (lambda: mt.optimal_mistuning(fan, cascade, 0.002, starts=0, kernel=kernel, verify_pk=False),
                 lambda: mt.worst_case_errors(kernel, None, None, 0.01, starts=0),
                 lambda: mt.max_margin(fan, cascade, 0.05, starts=0, kernel=kernel)):
        with pytest.raises(AnalysisError, match="^starts: value 0: expected an integer >= 1"):
            call()
