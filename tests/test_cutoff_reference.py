"""Issue 22 item 5: fan14's cut-off modes against a fit-free time-domain reference.

The machinery (verification/fitfree.py) is checked on exactly known cases first: the Poisson
continuation into the right half plane on Theodorsen's function (closed form at complex p,
Hankel functions), the Bromwich inversion and the right-half-plane root on a rational
aerodynamic model whose impulse response is a sum of residues, and the matrix-pencil estimator
on known damped exponentials.  Then the state space of fan14 against it (docs/compressible.md,
"the 14th mode").
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from cascade_sim.aero import make_source
from cascade_sim.config import load_model
from cascade_sim.rotor import Rotor
from cascade_sim import statespace as ss
from cascade_sim.verification import cutoff as co
from cascade_sim.verification import fitfree as ff

from conftest import MODELS


# ----------------------------------------------------------------------------- machinery
def _theodorsen_axis(t):
    C = np.ones(t.size, dtype=complex)                    # C(0) = 1
    C[t > 0] = ff.theodorsen(1j * t[t > 0])
    C[t < 0] = np.conj(ff.theodorsen(-1j * t[t < 0]))     # realness C(−jk) = conj C(jk)
    return C


def test_poisson_continuation_against_theodorsen_at_complex_p():
    """(P) from the axis values of Theodorsen's C against C at complex p in closed form
    (C = H₁⁽²⁾/(H₁⁽²⁾ + jH₀⁽²⁾) at k = −jp).  Measured: ≤ 5.1e-6 at Δk 1e-3 and k_max 20 for
    x = 0.01 … 0.2 (the linear interpolant's O(Δk²C″) near the log point k = 0, and the
    constant tail beyond k_max, 1e-6 at x = 0.2, 3e-7 with k_max 60); the k²-growing
    p²C + p (Theodorsen's added mass and circulatory terms) through Q/(p + 1)²: ≤ 6.3e-6
    relative.  Bounds 2× the measured.  poisson_points (any p) equals the gridded one."""
    dk = 1e-3
    t = ff.axis_grid(20.0, dk)
    C = _theodorsen_axis(t)
    sel = np.abs(t) <= 2.0
    for x in (0.01, 0.05, 0.2):
        F = ff.poisson_rhp(C, dk, x)
        assert np.max(np.abs(F[sel] - ff.theodorsen(x + 1j * t[sel]))) <= 1e-5, x
        pts = x + 1j * np.array([-1.3, 0.0007, 0.31])
        np.testing.assert_allclose(ff.poisson_points(C, t, pts), ff.theodorsen(pts), atol=1e-5)
    Q = (1j * t) ** 2 * C * 0.3 + 1j * t * C
    for x in (0.01, 0.05):
        p = x + 1j * t[sel]
        exact = 0.3 * p ** 2 * ff.theodorsen(p) + p * ff.theodorsen(p)
        err = np.max(np.abs(ff.continue_rhp(Q, t, x)[sel] - exact)) / np.max(np.abs(exact))
        assert err <= 1.3e-5, (x, err)
    i = np.flatnonzero(sel)[::97]
    np.testing.assert_allclose(ff.poisson_points(C, t, 0.05 + 1j * t[i]), ff.poisson_rhp(C, dk, 0.05)[i],
                               rtol=0, atol=1e-9)   # FFT convolution round-off: 1.0e-10 measured


# a wave's rational aerodynamics: two unstable roots (A1 > 0 feeds energy in) and a lightly
# damped lag pole near the axis, as the fit's poles at the cut-ons
_RAT = dict(A0=-0.2, A1=0.15, A2=0.05, R=0.1 + 0.05j, a=-0.003 + 0.45j)
_M, _K, _V, _C = 0.2238, 0.2238, 2.0, 0.05


def _rational_q(p):
    r = _RAT
    return r["A0"] + r["A1"] * p + r["A2"] * p ** 2 + r["R"] * p / (p - r["a"])


def _rational_exact():
    """Roots of P(s) = D(s)·(p − a) and the residues (p − a)/P′(s) of H = 1/D."""
    r, V, c = _RAT, _V, _C
    P = (np.polymul(np.poly1d([_M - c * r["A2"] / V ** 2, -c * r["A1"] / V, _K - c * r["A0"]]),
                    np.poly1d([1 / V, -r["a"]])) + np.poly1d([-c * r["R"] / V, 0]))
    s = np.roots(P.coeffs)
    return s, (s / V - r["a"]) / P.deriv()(s)


def test_bromwich_and_rhp_root_on_a_rational_model_with_known_impulse_response():
    """h(τ) = Σ residues·e^{sτ} of a 1-DOF wave with a rational Q (3 roots, two unstable, up
    to Re s 0.094: the Bromwich line at σ > that, Q there by (P) from the axis), against
    bromwich_impulse on Δk 2.5e-4, k_max 20, τ ≤ 150.  Measured 1.35e-5 of max|h| (7.0e-5 at
    Δk 5e-4, 7.2e-6 at 1.25e-4: the piecewise-linear axis data across the lag pole's peak,
    0.003 from the axis — the grid must resolve it, as fan14's must its cut-ons); 2.2e-9
    with Q evaluated exactly on the shifted line (no Poisson step: the Ω⁻⁴ truncation).  The
    unstable roots by rhp_root: 1.1e-7 relative (residues 2.9e-6).  Bounds ~3× the measured."""
    s, res = _rational_exact()
    grow = s[np.argmax(s.real)]
    assert grow.real > 0.05 and np.sum(s.real > 0) == 2 and np.sum(s.real < 0) == 1
    dk = 2.5e-4
    t = ff.axis_grid(20.0, dk)
    sigma = grow.real + co.WRAP * _V * dk / (2 * np.pi)
    M, K = np.array([[_M]]), np.array([[_K]])
    Q = _rational_q(1j * t)[:, None, None]
    tau, h = ff.bromwich_impulse(ff.continue_rhp(Q, t, sigma / _V), t, _V, _C, M, K, sigma, 150.0)
    exact = np.exp(np.outer(tau, s)) @ res
    assert np.max(np.abs(h - exact)) <= 4e-5 * np.max(np.abs(exact))
    q_line = _rational_q(sigma / _V + 1j * t)[:, None, None]
    h2 = ff.bromwich_impulse(q_line, t, _V, _C, M, K, sigma, 150.0)[1]
    assert np.max(np.abs(h2 - exact)) <= 1e-8 * np.max(np.abs(exact))
    for i in np.flatnonzero(s.real > 0):
        root = ff.rhp_root(Q, t, _V, _C, M, K, s[i] * (1 + 1e-3))
        assert abs(root - s[i]) <= 4e-7 * abs(s[i])
        assert abs(ff.rhp_residue(Q, t, _V, _C, M, K, root) - res[i]) <= 1e-5 * abs(res[i])


def test_matrix_pencil_recovers_known_damped_exponentials():
    """Two exponentials (ζ 0.01 at Ω 1, and a fast one at negative frequency), sampled as the
    fan14 estimator samples (every 0.6 over τ 20-150): recovered to 1e-9 with order 2 and
    with order 6 (the estimator's setting, four spurious terms of ~zero amplitude)."""
    s_true = np.array([-0.01 + 1.0j, -0.2 - 0.9j])
    tau = np.arange(20.0, 150.0, 0.6)
    y = np.exp(np.outer(tau - 20.0, s_true)) @ np.array([2.0, 0.5 + 0.3j])
    for order in (2, 6):
        s, r = ff.matrix_pencil(y, 0.6, order)
        for st in s_true:
            assert np.min(np.abs(s - st)) <= 1e-9, (order, st)


# ----------------------------------------------------------------------------- fan14
@pytest.fixture(scope="module")
def fan14():
    m = load_model(MODELS / "fan14.toml")
    rotor, src = Rotor.from_model(m), make_source(m)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = ss.fit_rotor_aero(rotor, src)
    ma = load_model(MODELS / "supersonic" / "fan14_supersonic.toml")
    from cascade_sim.verification.compressible import cut_on_k

    cuts = cut_on_k(14, ma.aero.gap_chord, ma.aero.stagger, ma.aero.options["mach"])
    return rotor, src, fit, make_source(ma), cuts


@pytest.fixture(scope="module", autouse=True)
def _operator_samples_once():
    """co.operator_patch answers a call it has answered before (same operator, flow, wave, k_c
    and sampling) from memory: the operator across wave 11's cut-off at k_R 0.3 every 1e-3 on
    k_c ± 0.02 is both ``patch03`` and cutoff_mode_references' right-half-plane samples (~3 s
    CPU, measured).  Every call with other arguments samples the operator as before."""
    seen, sample = {}, co.operator_patch

    def remembered(operator, rotor, wave, k_c, **kw):
        key = (id(operator), rotor.velocity, rotor.density, int(wave), float(k_c), tuple(sorted(kw.items())))
        if key not in seen:
            seen[key] = sample(operator, rotor, wave, k_c, **kw)
        return tuple(np.copy(x) for x in seen[key])

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(co, "operator_patch", remembered)
        yield


_EIGS: dict = {}


def _ss_eigs(r, fit):
    """The state space's roots at r's flow, nondimensional (once per flow and fit: k_R 0.3's
    are asked for by two tests)."""
    key = (r.velocity, r.density, id(fit))
    if key not in _EIGS:
        _EIGS[key] = np.linalg.eigvals(np.asarray(ss.rotor_statespace(r, fit).A)) / r.omega_ref
    return _EIGS[key].copy()


@pytest.fixture(scope="module")
def patch03(fan14):
    """The operator across wave 11's cut-off k_c 0.304 (k_c ± 0.02 every 1e-3; ~2 s)."""
    rotor, _, _, op, cuts = fan14
    r = rotor.with_flow(velocity=rotor.velocity * rotor.k_ref / 0.3)
    return co.operator_patch(op, r, 11, cuts[11][0], half=0.02, step=1e-3)


def _mode(rotor, src, kr, wave):
    """The g-method's root of ``wave`` near Ω = 1 and the largest growth in its response."""
    from cascade_sim.stability import flutter as fl
    from cascade_sim.verification.compressible import dominant_wave

    r = rotor.with_flow(velocity=rotor.velocity * rotor.k_ref / kr)
    g = fl.g_method(r, src, order=2)
    w = dominant_wave(g.vectors, r.n_blades)
    s = g.s[w == wave][0]
    partner = [np.conj(x) for x in g.s[w == (r.n_blades - wave) % r.n_blades]]
    return r, s, max([s.real] + [x.real for x in partner]), tuple(partner)


def test_fan14_cutoff_mode_k03_against_its_exact_root(fan14, patch03):
    """k_R 0.3, wave 11 (at its cut-off k_c 0.304, |g|/d 0.33; unstable, so its root lies in
    the right half plane where (P) is exact, no series about jk): the root of
    M s² + K − cQ₁₁(s/V) with Q₁₁ the TABLE outside k_c ± 0.02 and the OPERATOR the table was
    made from (models/supersonic/fan14_supersonic.toml) sampled every 1e-3 across it — the
    table's spline misses the operator there by up to 0.034 (measured), more than the fit.

    Measured (docs/compressible.md; the 630-state fit): state space against that root |Δζ|
    4.1e-5, |Δf|/f 7.4e-5 (6.5e-5 / 1.1e-4 on the previous 644-state fit); the root's own spread over the operator window and sampling (half 0.015-0.06,
    step 2.5e-4-1e-3, gap 2e-4-7.5e-4, Δk 1.25e-4/2.5e-4) ±5e-5 in ζ: issue 22's target
    |Δζ| ≤ 2e-4, |Δf|/f ≤ 1e-3 holds with that margin.  Against the table's spline alone:
    6.4e-4 / 3.0e-5; the g-method against the root: 5.2e-4 / 8.8e-4 (why it was "not
    verified").  The same Poisson root on the FIT's axis values equals the state space's
    eigenvalue (measured 1.4e-6): the machinery is not what differs."""
    rotor, src, fit, op, cuts = fan14
    r, s_g2, _, _ = _mode(rotor, src, 0.3, 11)
    V, c = r.reduced_velocity, r.reduced_velocity ** 2 / r.mass_ratio
    M, K = r.mass_blocks()[0], r.stiffness_blocks(hysteretic=True)[0]
    t = ff.axis_grid(5.5, 2.5e-4)
    patch = patch03
    exact = ff.rhp_root(ff.wave_axis_data(r, src, 11, t, patch=patch), t, V, c, M, K, s_g2)
    spline = ff.rhp_root(ff.wave_axis_data(r, src, 11, t), t, V, c, M, K, s_g2)
    ev = _ss_eigs(r, fit)
    s_ss = ev[np.argmin(np.abs(ev - exact))]
    z = co.zeta
    assert abs(z(s_ss) - z(exact)) <= 2e-4 and abs(s_ss.imag / exact.imag - 1) <= 1e-3
    assert abs(z(s_ss) - z(spline)) >= 3e-4            # the spline is not the reference here
    assert abs(z(s_g2) - z(exact)) >= 2e-4             # nor the g-method at |g| = 0.33 d
    fit_root = ff.rhp_root(ff.wave_axis_data(r, ss_fit_source(fit), 11, t, k_min=0.0), t, V, c, M, K, s_ss)
    assert abs(fit_root - s_ss) <= 1e-5


def ss_fit_source(fit):
    from cascade_sim.statespace_poles import FitSource

    return FitSource(fit)


@pytest.mark.parametrize("kr, wave, wave_err, mach, dzeta, est", [
    (0.3, 11, 2.2e-3, 1.9e-8, 8.2e-6, 2.8e-6),
    (0.495, 9, 1.7e-3, 2.0e-6, 1.8e-5, 4.5e-4),
    (0.7, 7, 1.7e-3, 1.1e-5, 1.3e-4, 1.9e-4),
    (1.2, 2, 3.0e-4, 1.4e-4, 5.4e-6, 5.2e-6)])
def test_fan14_cutoff_wave_impulse_response_against_the_table(fan14, patch03, kr, wave, wave_err, mach, dzeta,
                                                             est):
    """The state space's impulse response of the cut-off wave (rotor_statespace, input
    e^{jβ_n i}δ(t) on the blades' moments, output projected on the wave, exact matrix
    exponential) against the fit-free Bromwich inversion of the TABLE's H_n (Δk 2.5e-4,
    k_max 5.5; at k_R 0.3 with the operator across the cut-off, as in the test above: the
    table's spline alone gives Δζ 3.7e-4 there), τ = ω_R t ≤ 150 (~24 periods).  Measured on the
    current 756-state fit (the cut-off floor's, the order aimed at 0.9 tol, rfa.poles.AIM; the
    parameters, docs/compressible.md): k_R 0.3 and 0.495 as on the fit before the aim, k_R 0.7
    1.4e-4 / 2.1e-4 and k_R 1.2 4.3e-4 / 4.7e-5 / 1.3e-5 before it (wave_err / dzeta / est):
    ``wave_err`` max|Δy|/max|y| over τ ≥ 2π; ``mach`` the same for the Bromwich inversion of
    the fit's own Q at complex p (the inversion's error: the Ω⁻⁴ truncation at Ω_max = 5.5V);
    ``dzeta`` the damping from both responses by one estimator (matrix pencil, order 6,
    τ 20-150) and ``est`` that estimator's error on the state-space response against its
    exact eigenvalue.  Bounds: 1.5× the measured for the waveform (a regression bound: the
    fit's 1 % of max|Q| allows ~7 % near resonance, c·δQ/(2M̂ζ)), 3× for the inversion;
    the estimated Δζ within issue 22's 2e-4 plus the estimator's own error — which near a
    branch point (k_R 0.495: |g|/d 0.85) is larger than the target: there the response is
    the mode plus a non-exponential part of 29-62 % of it over τ 20-150 (the fit's lag
    states near the cut-off, measured by its modal decomposition), and no response
    estimator yields a damping to 2e-4."""
    rotor, src, fit, _, _ = fan14
    r, s_g2, growth, partner = _mode(rotor, src, kr, wave)
    o = co.cutoff_reference(rotor, src, fit, kr, wave, s_g2, growth, patch=patch03 if kr == 0.3 else None)
    assert o["wave_error"] <= 1.5 * wave_err, o["wave_error"]
    assert o["machinery_error"] <= 3 * mach + 1e-7, o["machinery_error"]
    assert o["estimator_error"][0] <= 1.5 * est + 1e-5
    pt, ps = o["s_pencil_table"], o["s_pencil_ss"]
    dz = abs(co.zeta(pt) - co.zeta(ps))
    assert dz <= 1.5 * dzeta + 1e-5
    assert dz <= 2e-4 + o["estimator_error"][0]
    assert abs(ps.imag / pt.imag - 1) <= 1e-3


def test_fan14_cutoff_modes_against_the_branch_point_expansion(fan14, patch03):
    """A second fit-free root, stable or not: the operator expanded about the branch point,
    Q = A(z) + √z·B(z), z = (p − jk_c)/w (the form of a function analytic in √(p − p_c): the
    cascade's axial wavenumber at cut-off is the square root of a discriminant linear in k),
    A, B of order 5 by least squares on operator samples every 1e-3 on k_c ± w (w 0.02), the
    root of M s² + K − cQ(s/V) with it (the cut from p_c to the left: a stable root is
    reached across the axis on its side of k_c).

    k_R 0.3 (unstable): it agrees with the Poisson root of the test above from the same samples
    (measured 1.3e-5 in Re s; over w 0.015-0.05 and orders 5-7 within 1.6e-5 of each other).
    k_R 1.2, wave 2 (stable, |g|/d 0.39): state space against it |Δζ| 4.2e-5, |Δf|/f 1.1e-5
    (measured on the current 756-state fit, the order aimed at 0.9 tol; 7.5e-5 / 8.2e-6 before
    the aim, on the 630- and 756-state fits, over w 0.03-0.05, orders 3-7: 7.5-7.6e-5,
    7.4-8.1e-6; the 644-state fit gave 1.2-1.4e-5, 6.1-6.2e-5): issue 22's target met.  The state space's
    root is the reference's moved by c·ΔQ/D′ with ΔQ = Q_fit − Q at the root (measured to
    9e-7): what differs is the fit's value there, not the notion of the root.  (k_R 0.7 and
    0.495, measured, docs/compressible.md: 1.5-1.8e-4 / 2.2-2.5e-4, met; and, before the cut-off
    floor, 3.1-5.4e-4 in ζ (median 4.2e-4), the one miss then, with ΔQ at the root 0.8-1.2e-2, 1.4-1.9× the fit's largest
    departure on the axis there.)  Bounds: the target; 4e-5 between the two references."""
    rotor, src, fit, op, cuts = fan14
    z = co.zeta
    r, s_g2, _, _ = _mode(rotor, src, 0.3, 11)
    V, c = r.reduced_velocity, r.reduced_velocity ** 2 / r.mass_ratio
    M, K = r.mass_blocks()[0], r.stiffness_blocks(hysteretic=True)[0]
    b = co.branch_reference(rotor, op, fit, 0.3, 11, cuts[11][0], s_g2, half=0.02, patch=patch03)
    t = ff.axis_grid(5.5, 2.5e-4)
    poisson = ff.rhp_root(ff.wave_axis_data(r, src, 11, t, patch=patch03), t, V, c, M, K, s_g2)
    assert abs(b["s_ref"] - poisson) <= 4e-5
    r, s_g2, _, _ = _mode(rotor, src, 1.2, 2)
    kc = cuts[2][np.argmin(np.abs(cuts[2] - s_g2.imag / r.reduced_velocity))]
    b = co.branch_reference(rotor, op, fit, 1.2, 2, kc, s_g2, half=0.02)
    assert b["s_ref"].real < 0                                      # a stable root, behind the axis
    assert abs(z(b["s_ss"]) - z(b["s_ref"])) <= 2e-4 and abs(b["s_ss"].imag / b["s_ref"].imag - 1) <= 1e-3
    assert abs(b["s_predicted"] - b["s_ss"]) <= 1e-5


def test_fan14_cutoff_mode_references_of_the_verify_case(fan14):
    """verify's compressible_time_domain row for k_R 0.3, wave 11 (cutoff_mode_references: 9
    branch roots, w 0.03/0.04/0.05 × orders 3/5/7, on one set of operator samples every 2e-3
    on k_c ± 0.05; and, the median being unstable, the right-half-plane root with the operator
    every 1e-3 on k_c ± 0.02).  Two fit-free references by different routes: the median branch
    root against the exact (P) root, measured 1.2e-5 in s (1.3e-5 between the single branch
    root and (P) in the test above), bound 4e-5 as there; the 9 roots' ζ within 1.5e-4 of each
    other (measured 9.6e-5, the spread the report gives), every one unstable as the mode.  The
    state space (its eigenvalue nearest the median) against the (P) root, measured 4.1e-5 /
    7.4e-5: issue 22's target."""
    rotor, src, fit, op, cuts = fan14
    r, s_g2, _, _ = _mode(rotor, src, 0.3, 11)
    ev = _ss_eigs(r, fit)
    o = co.cutoff_mode_references(rotor, op, src, fit, 0.3, 11, cuts[11][0], s_g2, eigs=ev)
    z = co.zeta
    assert o["s_branch"].size == 9 and np.all(o["s_branch"].real > 0)
    assert o["s_rhp"] is not None and abs(o["s_median"] - o["s_rhp"]) <= 4e-5
    assert np.ptp(z(o["s_branch"])) <= 1.5e-4
    assert o["s_ss"] == ev[np.argmin(np.abs(ev - o["s_median"]))]
    assert abs(z(o["s_ss"]) - z(o["s_rhp"])) <= 2e-4 and abs(o["s_ss"].imag / o["s_rhp"].imag - 1) <= 1e-3


def test_fan14_design_point_cutoff_mode_against_the_verify_reference(fan14):
    """verify's compressible_time_domain row for k_R 0.495 (the model's design point), wave 9
    at its cut-off k_c 0.5066 (|g|/d 0.85): the state space's root against the median of the 9
    branch-point roots of the OPERATOR (cutoff_mode_references, as the verify case), within
    issue 22's 2e-4 in ζ and 1e-3 in f of the median AND of every one of the 9 (their spread,
    ζ 0.01758-0.01781, is the reference's resolution; measured 3.5e-5 from the median, ≤ 1.5e-4
    from each, |Δf|/f 1.0e-4).  That holds because the fit raises wave pair 5/9 to 30 poles
    (cascade_sim.cutoff_order: the blade's torsion root sits on wave 9's cut-on): with the rule
    off the same fit (18 poles on the pair, the 1 % tolerance's order) misses it, 4.2e-4
    (4.2-5.4e-4 over the 9; measured), the check failing as it should."""
    rotor, src, fit, op, cuts = fan14
    assert 9 in fit.motion.info["cutoff"]["raised"] and fit.motion.poles_per_wave[9] >= 30
    r, s_g2, _, _ = _mode(rotor, src, 0.495, 9)
    ev = np.linalg.eigvals(np.asarray(ss.rotor_statespace(r, fit).A)) / r.omega_ref
    o = co.cutoff_mode_references(rotor, op, src, fit, 0.495, 9, cuts[9][0], s_g2, eigs=ev)
    z = co.zeta
    assert o["s_branch"].size == 9 and o["s_rhp"] is None            # a stable root: the branch roots
    assert abs(z(o["s_ss"]) - z(o["s_median"])) <= 2e-4
    assert np.max(np.abs(z(o["s_ss"]) - z(o["s_branch"]))) <= 2e-4
    assert abs(o["s_ss"].imag / o["s_median"].imag - 1) <= 1e-3
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        off = ss.fit_rotor_aero(rotor, src, cutoff_poles=1, cache=False)
    ev = np.linalg.eigvals(np.asarray(ss.rotor_statespace(r, off).A)) / r.omega_ref
    s_off = ev[np.argmin(np.abs(ev - o["s_median"]))]
    assert abs(z(s_off) - z(o["s_median"])) > 2e-4
