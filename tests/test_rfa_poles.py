"""Complex poles per travelling wave (issue 22): fits, realisation, against closed forms and data.

References used here (never the fit itself):
* closed-form rational data (known poles and residues, realness Q_{N-n}(p) = conj Q_n(conj p)):
  the fit must recover them to rounding;
* the shipped table of the seed's supersonic fan (models/fan14.toml) and the subsonic
  operator of compressor24_m07, re-evaluated here at the fit's points;
* p-k on the same table (cascade_sim.flutter.pk), the frequency-domain method.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from cascade_sim.rfa import poles as rp
from cascade_sim import statespace as ss
from cascade_sim.stability.statespace_eigen import statespace_eigen
from cascade_sim.aero import make_source
from cascade_sim.config import load_model
from cascade_sim.errors import FitError, FitWarning
from cascade_sim.fitdata import evaluate_points
from cascade_sim.stability.flutter import pk
from cascade_sim.rotor import Rotor
from cascade_sim import statespace_poles as ss_poles
from cascade_sim.statespace_poles import FitSource, WaveRotorFit
from cascade_sim.transforms import circulant
from cascade_sim.verification.cases_supersonic import held_out_k, near_cut_k

from conftest import MODELS


# ----------------------------------------------------------------------------- closed forms
def _synthetic(N=5, k=None):
    """Data of known per-wave rational functions obeying the realness condition."""
    k = np.linspace(0.0, 2.0, 81) if k is None else k
    p = 1j * k
    rng = np.random.default_rng(3)
    poles, res, A0, A1 = [None] * N, [None] * N, np.zeros((N, 2, 1), complex), np.zeros((N, 2, 1), complex)
    for n in range(N // 2 + 1):
        q = (-n) % N
        if q == n:   # self-conjugate: a conjugate pair and a real pole, real residues for the real pole
            a = np.array([-0.3, -0.1 + 0.8j, -0.1 - 0.8j])
            r1 = rng.standard_normal((2, 1)) + 1j * rng.standard_normal((2, 1))
            r = np.stack([rng.standard_normal((2, 1)) + 0j, r1, r1.conj()])
            A0[n] = rng.standard_normal((2, 1)); A1[n] = rng.standard_normal((2, 1))
        else:
            a = np.array([-0.2 + 0.5j, -0.05 - 1.1j]) * (1 + 0.2 * n)
            r = rng.standard_normal((2, 2, 1)) + 1j * rng.standard_normal((2, 2, 1))
            A0[n] = rng.standard_normal((2, 1)) + 1j * rng.standard_normal((2, 1))
            A1[n] = rng.standard_normal((2, 1)) + 1j * rng.standard_normal((2, 1))
        poles[n], res[n] = a, r
        if q != n:
            poles[q], res[q], A0[q], A1[q] = a.conj(), r.conj(), A0[n].conj(), A1[n].conj()
    data = np.zeros((k.size, N, 2, 1), complex)
    for n in range(N):
        data[:, n] = A0[n][None] + p[:, None, None] * A1[n][None] + np.einsum(
            "pm,mij->pij", p[:, None] / (p[:, None] - poles[n][None]), res[n])
    return k, data, poles, A0


def test_closed_form_recovered():
    k, data, poles, A0 = _synthetic()
    f = rp.fit_waves(k, data, A0=A0, tol=1e-8)
    assert f.wave_error.max() < 1e-8
    for n in range(5):
        assert f.poles[n].size == poles[n].size  # the fewest poles meeting tol: the true order
        got, want = np.sort_complex(f.poles[n]), np.sort_complex(poles[n])
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)
    # realness: Q_n(-jk) = conj Q_{N-n}(jk)
    qm, qp = f.evaluate(-1j * k[1:]), f.evaluate(1j * k[1:])
    np.testing.assert_allclose(qm, np.conj(qp[:, (-np.arange(5)) % 5]), atol=1e-12)
    # the k = 0 limit is the anchor exactly
    np.testing.assert_allclose(f.evaluate(np.zeros(1))[0], A0, atol=1e-14)


def test_unstable_pole_is_reflected_never_passed():
    """Data of an unstable wave (a pole at +0.1 + 0.7j) cannot be followed by stable poles: the
    fit reflects the poles the relocation finds in the right half plane and, missing the data,
    raises FitError — never an unstable pole in the model."""
    k = np.linspace(0.0, 2.0, 61)
    p = 1j * k
    a = 0.1 + 0.7j
    data = np.zeros((k.size, 3, 1, 1), complex)
    data[:, 1, 0, 0] = p / (p - a)
    data[:, 2, 0, 0] = p / (p - np.conj(a))
    data[:, 0, 0, 0] = p / (p + 0.5)
    with pytest.raises(FitError, match="wave n = 1"):
        rp.fit_waves(k, data, A0=np.zeros((3, 1, 1)), tol=0.05)
    z, n_ref = rp._stabilise(np.array([0.1 + 0.7j, -0.2 - 1j, 1e-9 + 2j]), 1e-4)
    assert n_ref == 2 and np.all(z.real < 0)
    np.testing.assert_allclose(z[:2], [-0.1 + 0.7j, -0.2 - 1j])
    assert z[2].real == pytest.approx(-1e-4 * 2.0, rel=1e-6)      # the damping floor ζ_min|a|


def test_unreachable_tolerance_names_wave_and_k():
    k, data, _, A0 = _synthetic()
    with pytest.raises(FitError, match=r"wave n = \d+ \(β = .*at k = "):
        rp.fit_waves(k, data, A0=A0, tol=1e-6, max_poles=1)


def test_realisation_similarity_and_response():
    """The real blade-coordinate realisation (block circulant) and the per-wave complex one have
    the same eigenvalues, and its response to a travelling wave is the wave's model."""
    k, data, _, A0 = _synthetic()
    N = 5
    f = rp.fit_waves(k, data, A0=A0, tol=1e-8)
    scale = 3.7
    lss = f.state_space(scale)
    A = circulant(lss.A)
    assert np.isrealobj(A)
    want = np.concatenate([np.linalg.eigvals(f.wave_statespace(n, scale)[0]) for n in range(N)])
    ref = np.concatenate([scale * f.poles[n] for n in range(N)]
                         + [np.full(N * f.n_states - sum(x.size for x in f.poles), scale * rp.PAD_POLE)])
    got = np.linalg.eigvals(A)
    for x in (got, want):
        x_s, r_s = np.sort_complex(np.round(x, 8)), np.sort_complex(np.round(ref, 8))
        np.testing.assert_allclose(x_s, r_s, atol=1e-6)
    B0, B1, C = circulant(lss.B0), circulant(lss.B1), circulant(lss.C)
    D0, D1, D2 = circulant(lss.D0), circulant(lss.D1), circulant(lss.D2)
    for n in range(N):
        u = np.exp(1j * 2 * np.pi * n / N * np.arange(N))    # travelling wave β_n on the blades
        for kk in (0.3, 1.1):
            s = 1j * kk * scale
            x = np.linalg.solve(s * np.eye(A.shape[0]) - A, (B0 + s * B1) @ u)
            y = C @ x + (D0 + s * D1 + s * s * D2) @ u
            # blade 0's force per unit wave amplitude = Q_n(jk) (rows h, α)
            np.testing.assert_allclose(y.reshape(N, 2)[0], f.evaluate(1j * kk)[0, n, :, 0], atol=1e-10)


# ----------------------------------------------------------------------------- fan14 (table)
@pytest.fixture(scope="module")
def fan14():
    m = load_model(MODELS / "fan14.toml")
    rotor, src = Rotor.from_model(m), make_source(m)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        fit = ss.fit_rotor_aero(rotor, src)                    # method "auto"
    text = [str(w.message) for w in rec]
    # no accuracy, conditioning or between-points warning: the shipped table resolves the
    # acoustic cut-ons of the 14 waves (points at k_c ± 0.5e-3 ... 3.5e-3, make_fan14_supersonic.py)
    assert not [t for t in text if "misses its data" in t or "badly conditioned" in t
                or "between its points" in t], text
    return rotor, src, fit


def test_coarse_table_between_points_is_warned(fan14):
    """A table too coarse across the cut-ons (fan14's shipped table with every 3rd k only; with
    every 4th the fit misses tol at the points and FitError names the wave and k): the fit
    meets tol at the points and FitWarning names the wave and interval where it leaves both the spline and the
    bracketing values (against the limit 3 tol = 0.03)."""
    from cascade_sim.aero.table import AeroTable

    rotor, src, fit = fan14
    keep = np.zeros(src.k.size, bool)
    keep[::3] = True
    keep[-1] = True
    coarse = AeroTable(src.beta_deg, src.k[keep], src.data[:, keep], elastic_axis=src.elastic_axis,
                       gust_reference=src.gust_reference, convention=src.convention, degrees=True,
                       source="coarse")
    with pytest.warns(FitWarning, match=r"departs from the table between its points k = .* on wave n = \d+"):
        ss.fit_rotor_aero(rotor, coarse, cache=False)
    # the shipped table: every wave within 3 tol between its points (measured 6.7e-3 at most)
    for f in (fit.motion, fit.gust):
        e = np.array(f.info["between_points"]["error"])
        assert e.max() <= ss_poles.BETWEEN_LIMIT * fit.tol, e


def test_fan14_auto_gives_poles_within_tolerance_of_the_table(fan14):
    rotor, src, fit = fan14
    assert isinstance(fit, WaveRotorFit)
    for part, f, cols in (("motion", fit.motion, slice(0, 1)), ("gust", fit.gust, slice(1, 2))):
        g = fit.motion_grid if part == "motion" else fit.gust_grid
        ks = g.k_source                                        # the table's own points
        table = rotor.aero_rows(src, ks, leading_edge_gust=True)[..., cols]
        model = f.evaluate(1j * ks)
        scale = rp.wave_error_scale(table)
        err = (np.abs(model - table) / scale[None]).reshape(ks.size, 14, -1).max(axis=(0, 2))
        assert err.max() <= 0.01, (part, err)
        assert all(np.all(a.real < 0) for a in f.poles)
    rep = fit.report()
    assert len(rep["motion"]["waves"]["poles_per_wave"]) == 14
    assert rep["motion"]["waves"]["worst_error"] <= 0.01


def _moment_response(rotor, fit, ks):
    """Blade 0's aerodynamic moment of the realised blade-coordinate aero model
    (``aero_statespace``) per unit travelling-wave torsion, over πρU²b², for every wave at ks:
    the k²ℓ_αα(β_n, k) it models (shape (N, n_k))."""
    U, rho, b = rotor.velocity, rotor.density, rotor.semi_chord
    sys = ss.aero_statespace(rotor, fit)
    A, B, C, D = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    N = rotor.n_blades
    names = sys.input_labels
    ia = [names.index(f"motion_alpha[{i}]") for i in range(N)]
    iad = [names.index(f"motion_alpha_dot[{i}]") for i in range(N)]
    iadd = [names.index(f"motion_alpha_ddot[{i}]") for i in range(N)]
    im = [sys.output_labels.index(f"moment[{i}]") for i in range(N)]
    beta = 2 * np.pi * np.arange(N) / N
    lam, V = np.linalg.eig(A)                                   # (sI − A)⁻¹ = V (s − λ)⁻¹ V⁻¹
    CV, ViB = C[im] @ V, np.linalg.solve(V, B)
    out = np.zeros((N, ks.size), complex)
    for n in range(N):
        u = np.exp(1j * beta[n] * np.arange(N))
        s = 1j * ks * U / b                                      # (n_k,)
        uin = np.zeros((B.shape[1], ks.size), complex)
        uin[ia], uin[iad], uin[iadd] = u[:, None], u[:, None] * s, u[:, None] * s * s
        x = (ViB @ uin) / (s[None, :] - lam[:, None])
        out[n] = (CV @ x + D[im] @ uin)[0] / (np.pi * rho * U * U * b * b)   # blade 0 (the wave's phase 0)
    return out


def test_fan14_moment_response_matches_table(fan14):
    """Frequency response of the realised blade-coordinate aero model (travelling-wave torsion,
    moment output) against πρU²b²·k²ℓ_αα(β, k) of the table at its points k ≤ 1.5, worst wave
    (issue 22; roger-opt with 4 lags: 85 %, this fit: 0.86 % measured, 0.99 % before the order's
    aim of 0.9 tol, rfa.poles.AIM)."""
    rotor, src, fit = fan14
    ks = fit.motion_grid.k_source[fit.motion_grid.k_source <= 1.5]
    beta = 2 * np.pi * np.arange(14) / 14
    ell = src.k2l(beta, ks)[:, :, 1, 1]                          # k²ℓ_αα (N, n_k), the table
    got = _moment_response(rotor, fit, ks)
    worst = float(np.max(np.abs(got - ell) / np.abs(ell).max(axis=1, keepdims=True)))
    assert worst <= 0.01, worst


#: k between the shipped table's points, ≥ 0.01 from every cut-on of the 14 waves (the
#: operator refuses points near one)
OFF_GRID_K = np.array([0.3625, 0.4625, 0.5625, 0.87, 1.17, 1.57])


def test_fan14_supersonic_operator_at_points_the_fit_did_not_use(fan14):
    """models/supersonic/fan14_supersonic.toml, the operator itself (the supersonic cascade the
    shipped table was computed from), at 6 k between the table's points: the complex-pole fit
    (made on the table's points, where the operator and the table agree to rounding — checked
    here at one point) is within 1 % per wave of the operator, motion and gust (the tolerance
    of the fit's order, issue 22 item 5), and its realised state-space model's moment response
    matches the operator's k²ℓ_αα within the same 1 % (measured: see the assertion messages).

    (The fit made on the operator's own default grid is not tested: that grid starts at
    k = 0, where β = 0 is the unique-incidence point the operator refuses.)"""
    rotor, src, fit = fan14
    m = load_model(MODELS / "supersonic" / "fan14_supersonic.toml")
    op = _remembering(make_source(m))     # the rows and k²ℓ_αα below: one operator call at ks
    r_op = Rotor.from_model(m)
    assert (r_op.velocity, r_op.semi_chord, r_op.n_blades) == (rotor.velocity, rotor.semi_chord, rotor.n_blades)
    ks = OFF_GRID_K
    assert np.min(np.abs(ks[:, None] - src.k[None, :])) > 2e-3          # not the fit points
    # the table is the operator at its points (one point, 0.5 ms of the 0.3 s operator call each)
    k0 = src.k[np.argmin(np.abs(src.k - 0.495))]
    q_t, q_o = rotor.aero_rows(src, [k0]), r_op.aero_rows(op, [k0])
    assert np.max(np.abs(q_t - q_o)) <= 1e-10 * np.max(np.abs(q_o))
    data = r_op.aero_rows(op, ks, leading_edge_gust=True)               # (n_k, N, 2, 2)
    for f, cols in ((fit.motion, slice(0, 1)), (fit.gust, slice(1, 2))):
        err = np.abs(f.evaluate(1j * ks) - data[..., cols]) / rp.wave_error_scale(f.data)[None]
        per_wave = err.reshape(ks.size, 14, -1).max(axis=(0, 2))
        assert per_wave.max() <= 0.01, per_wave
    beta = 2 * np.pi * np.arange(14) / 14
    ell = op.k2l(beta, ks)[:, :, 1, 1]
    got = _moment_response(rotor, fit, ks)
    scale = np.abs(src.k2l(beta, fit.motion_grid.k_source)[:, :, 1, 1]).max(axis=1, keepdims=True)
    worst = float(np.max(np.abs(got - ell) / scale))
    assert worst <= 0.01, worst


def _match(a, b):
    c = np.abs(a[None, :] - b[:, None])
    r, col = linear_sum_assignment(c)
    return a[col[np.argsort(r)]]


def _dz_df(s, ref):
    s = _match(s, ref)
    dz = np.abs(-s.real / np.abs(s) + ref.real / np.abs(ref))
    df = np.abs(s.imag - ref.imag) / np.abs(ref.imag)
    return dz.max(), df.max()


def test_fan14_statespace_against_pk(fan14):
    """The fit in p-k's own sense: p-k on the fitted model (FitSource) against p-k on the
    table, every mode.  (p-k is not a reference for the state space's roots once they are
    damped: see test_fan14_statespace_against_g_method.)"""
    rotor, src, fit = fan14
    fs = FitSource(fit)
    # 1e-3 in ζ and 3e-3 in f at k_R 0.5-0.7 (measured 4.4e-4 and 2.2e-3 at 0.5: the modes of
    # the waves whose cut-on lies at the modes' k, where the fit and the table's cubic spline
    # part between the table's points), 2e-4 / 1e-3 at 1.2 (measured 5.5e-5, 5.0e-5)
    for kr, tz, tf in ((0.5, 1e-3, 3e-3), (0.7, 1e-3, 3e-3), (1.2, 2e-4, 1e-3)):
        r = rotor.with_flow(velocity=rotor.velocity * rotor.k_ref / kr)
        ref = pk(r, src).s
        dz, df = _dz_df(pk(r, fs).s, ref)
        assert dz <= tz and df <= tf, (kr, dz, df)


def test_fan14_statespace_against_g_method(fan14):
    """Issue 22's target, every mode of fan14 at k_R 0.3, 0.5, 0.7, 1.2: the state-space roots
    (exact roots of the fitted model) against an independent second method on the TABLE, the
    second-order g-method (Chen 2000's damping perturbation carried to g²; stability/gmethod.py,
    checked against Theodorsen's exact roots in tests/test_gmethod.py).  p-k neglects the
    aerodynamic term in the decay rate g = Re p, and that is most of last session's gap:
    ss against p-k 1.1e-2 / 1.5e-3 / 4.0e-3 in ζ at k_R 0.3 / 0.7 / 0.5 (all 14 modes; measured
    on the 630-state fit), against the g-method on the modes below 1.1e-4 / 4.3e-5 / 6.6e-5
    (8.8e-5 / 4.3e-5 / 6.7e-5 on the 756-state fit of the cut-off floor; 1.5e-4 / 2.0e-5 / 5.0e-5
    since the order aims at 0.9 tol, rfa.poles.AIM: two waves' orders fell by one or two, two rose).

    The series about jk converges only within the distance d to the wave's nearest acoustic
    cut-off (a square-root branch point on the axis, cut_on_k in closed form from the cascade
    the table was generated from, models/supersonic/fan14_supersonic.toml).  Modes with
    |g| ≤ 0.2·d (the third-order term ≲ 1 %) must meet |Δζ| ≤ 2e-4 and |Δf|/f ≤ 1e-3
    (measured on those 13 of 14 per k_R on the 630-state fit: 1.1e-4 / 1.6e-4, 6.6e-5 / 7.9e-5,
    4.3e-5 / 2.6e-4, 1.4e-5 / 1.7e-5 at k_R 0.3 / 0.5 / 0.7 / 1.2; on the current one, the order
    aimed at 0.9 tol: 1.5e-4 / 1.7e-4, 5.0e-5 / 1.2e-4, 2.0e-5 / 5.8e-5, 1.5e-5 / 1.7e-5).  One mode per k_R lies nearer (measured:
    k_R 0.3 wave 11, |g|/d 0.33, Δζ 4.8e-4, Δf/f 9.6e-4; 0.5 wave 9, whose g-method root runs
    onto its cut-off at k 0.5066, 9.0e-3 / 7.8e-3 (against p-k 4.7e-4 / 5.7e-3); 0.7 wave 7,
    |g|/d 0.64, 1.6e-5 / 2.2e-4; 1.2 wave 2, |g|/d 0.39, 6.5e-5 / 3.0e-6): there the g-method
    is no reference (and the table's spline does not resolve the branch point), so those are
    bounded here only against regression, at 1e-2; their fit-free references, from the
    operator, are in tests/test_cutoff_reference.py and verify's compressible_time_domain."""
    from cascade_sim.verification.compressible import cut_on_k, statespace_against_g

    rotor, src, fit = fan14
    a = load_model(MODELS / "supersonic" / "fan14_supersonic.toml").aero
    cuts = cut_on_k(14, a.gap_chord, a.stagger, a.options["mach"])
    from cascade_sim.aero.supersonic import cutoff_discriminant
    for n in (7, 9, 11):   # the closed form is where the operator's own discriminant vanishes
        kc = cuts[n][0]
        disc = cutoff_discriminant([2 * np.pi * n / 14], kc, a.gap_chord, a.stagger, a.options["mach"])
        assert np.min(np.abs(disc)) <= 1e-9
    res = statespace_against_g(rotor, src, fit, (0.3, 0.5, 0.7, 1.2), cuts)
    for c in res:
        ok = ~c["near"]
        assert ok.sum() >= 13, (c["k_ref"], c["wave"][~ok])
        assert c["dzeta"][ok].max() <= 2e-4 and c["dfreq"][ok].max() <= 1e-3, \
            (c["k_ref"], c["dzeta"][ok].max(), c["dfreq"][ok].max())
        assert np.all(c["dzeta"] <= 1e-2) and np.all(c["dfreq"] <= 1e-2), c["k_ref"]
    # p-k is the worse reference wherever the roots are damped (k_R 0.3: ζ up to 0.045)
    assert res[0]["dzeta_pk"].max() >= 10 * res[0]["dzeta"][~res[0]["near"]].max()


def test_fan14_tuned_march_of_the_poles_model_equals_forced_response(fan14):
    """The tuned rotor's circulant march (travelling-wave coordinates) takes the block-circulant
    complex-pole realisation: a moment pulse on one blade, every output, against python-control's
    forced_response of the same state-space model (a second, independent integrator; measured
    6e-12 of the largest output)."""
    import control as ct

    from cascade_sim import march

    rotor, src, fit = fan14
    r = rotor.with_flow(velocity=rotor.velocity * rotor.k_ref / 1.2)
    sys = ss.rotor_statespace(r, fit)
    dt, nt = 1e-4, 400
    mk = march.make_marcher(sys, dt, n_blades=14)
    assert isinstance(mk, march.CirculantMarcher)
    u = np.zeros((sys.ninputs, nt))
    u[sys.input_labels.index("force_alpha[3]"), :20] = 1.0
    y = mk.run(u, return_states=False)[0]
    ref = ct.forced_response(sys, T=np.arange(nt) * dt, U=u).outputs
    assert np.max(np.abs(y - ref)) <= 1e-9 * np.max(np.abs(ref))


# ----------------------------------------------------------------------------- incompressible
@pytest.mark.parametrize("name", ["hp1_section.toml"])
def test_auto_keeps_todays_fit_bit_for_bit(name):
    m = load_model(MODELS / name)
    rotor, src = Rotor.from_model(m), make_source(m)
    a = ss.fit_rotor_aero(rotor, src)
    b = ss.fit_rotor_aero(rotor, src, method="roger-opt")
    assert not isinstance(a, WaveRotorFit)
    for x, y in ((a.motion, b.motion), (a.gust, b.gust)):
        assert np.array_equal(x.lag_roots, y.lag_roots) and np.array_equal(x.D, y.D)
        assert np.array_equal(x.A0, y.A0) and x.max_norm == y.max_norm


# ----------------------------------------------------------------------------- compressor24_m07
@pytest.fixture(scope="module")
def m07():
    m = load_model(MODELS / "compressor24_m07.toml")           # 2 DOF, mistuned, subsonic operator M 0.7
    rotor, src = Rotor.from_model(m), make_source(m)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")                        # the operator's resonance-proximity note
        fit = ss.fit_rotor_aero(rotor, src)
    return rotor, _remembering(src), fit


def _remembering(src):
    """A copy of the operator whose ``k2l`` answers a call it has answered before from memory
    (the same (β, k) arrays, bit for bit).  m07: p-k on the operator at k_R is the same
    computation in test_m07_mistuned_statespace_against_pk and in statespace_against_g, as is
    the first step of the first- and second-order g-methods from it (the three m07 tests: 29 s
    CPU without, 24 s with, measured); fan14's operator: the rows and k²ℓ_αα at the same 6 k
    (1.75 s CPU a call, measured).  Every value is still the operator's own; the fits were made
    on the sources themselves."""
    import copy

    seen, k2l = {}, src.k2l

    def remembered(beta, k):
        b, kk = np.asarray(beta, dtype=float), np.asarray(k, dtype=float)
        key = (b.shape, b.tobytes(), kk.shape, kk.tobytes())
        if key not in seen:
            seen[key] = k2l(beta, k)
        return seen[key].copy()

    out = copy.copy(src)
    out.k2l = remembered
    return out


def _m07_held_out(rotor, src, fit):
    """k the m07 fit did not see, chosen as verify's fan14_supersonic_operator case chooses
    them (:func:`~cascade_sim.verification.cases_supersonic.held_out_k`,
    :func:`~cascade_sim.verification.cases_supersonic.near_cut_k`): every 6th midpoint of its
    motion grid, less those on a resonance (the midpoint of the innermost refinement pair is
    k_c itself, where a mode is exactly at cut-off and the linear theory is singular: the
    operator refuses k_c, or gives the square-root corner's tip, which no finite rational
    model reaches), and k_c ± 5e-4, 1.5e-3, 3.5e-3 of every 3rd resonance (distances off the
    refinement offsets, so that none is a fit point)."""
    km, kg = fit.motion_grid.k_source, fit.gust_grid.k_source
    cuts = src.branch_points(2 * np.pi * np.arange(rotor.n_blades) / rotor.n_blades, float(km.max()))
    kc = np.unique(np.concatenate(cuts))
    mid = held_out_k(km, [kg])[::6]
    mid = mid[np.min(np.abs(mid[:, None] - kc[None, :]), axis=1) > 1e-6]
    near = near_cut_k([kc[::3]], float(km.max()), [km, kg], distances=(5e-4, 1.5e-3, 3.5e-3))
    return mid, near


def test_m07_fit_within_tolerance_of_operator_at_and_between_its_points(m07):
    """Issue 22 item 5 on compressor24_m07: per wave ≤ 1 % of each entry's largest |Q| against the
    subsonic operator re-evaluated, motion and gust, at every 4th of the fit's own motion points
    and at k it did not see (:func:`_m07_held_out`).  Measured on the grid refined at the
    resonances (139 of its 556 points, 89 midpoints, 66 k next to the resonances): 0.82 % / 0.88 %
    at the points, 0.85 % / 0.87 % at the midpoints, 0.46 % / 0.69 % next to the resonances
    (motion / gust; the gust's own points are those of its grid, so the motion points are held
    out for it).  On the former uniform grid (every 0.05; the same selection, 12 / 8 / 66 k) the
    fit met tol at its points and missed between them: 8.3 % / 6.6 % at the midpoints, 39 % / 39 %
    next to the resonances (16.8 % / 22.3 % over every midpoint): what the refinement is for, and
    how this test fails."""
    rotor, src, fit = m07
    assert isinstance(fit, WaveRotorFit)
    assert fit.motion.n_states == 2 * fit.motion.n_lags        # two input columns: 2 states per pole
    d = rotor.n_dof
    mid, near = _m07_held_out(rotor, src, fit)
    pts = fit.motion_grid.k_source[::4]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")                        # the operator's resonance-proximity note
        k, q, refused = evaluate_points(lambda x: rotor.aero_rows(src, x, leading_edge_gust=True),
                                        np.concatenate([pts, mid, near]))
    assert len(refused) <= 2, refused                          # an exact resonance at most
    for f, cols in ((fit.motion, slice(0, d)), (fit.gust, slice(d, d + 1))):
        scale = rp.wave_error_scale(f.data)                    # the fit's own measure (fit_waves)
        err = np.abs(f.evaluate(1j * k) - q[..., cols]) / scale[None]
        err = err.reshape(k.size, rotor.n_blades, -1).max(axis=2)
        for name, sel in (("points", np.isin(k, pts)), ("midpoints", np.isin(k, mid)), ("near", np.isin(k, near))):
            assert err[sel].max() <= 0.01, (f.proper, name, err[sel].max())
            assert sel.sum() >= 60, (name, sel.sum())            # the held-out set described above


def test_m07_mistuned_statespace_against_pk(m07):
    """The mistuned 2-DOF rotor (k_R 0.52): p-k of the fitted model against p-k on the operator
    for all 48 modes, and the state-space roots against p-k of the fit for the lightly damped
    modes (ζ < 0.02: p-k evaluates Q at p = jk, so it is only first-order accurate in the
    damping; measured |Δζ| up to 2e-2 on the modes damped at 0.08) clear of an acoustic
    resonance (|g| ≤ 0.2·d, d to the nearest resonance of a wave holding ≥ 1 % of the mode:
    the g-method test's criterion, for the same reason: the first-order step from p = jk does
    not reach across a branch point).

    Measured on the fit of the refined grid (SubsonicCascade.grid_refinement): the two p-k
    within 1.8e-4 in ζ and 1.9e-4 in f on all 48, the resonant mode (wave 7, d 0.0016, ζ −0.004)
    included (on the former uniform grid the fit, smooth there, put it at −0.01 and the others
    within 1.3e-3); the 5 clear light modes 1.5e-4 / 3.6e-4; the resonant one, near, 3.4e-3 (p-k's
    own error there, not checked).  Bounds: issue 22's 2e-4 / 1e-3."""
    from cascade_sim.verification.compressible import near_singularity

    rotor, src, fit = m07
    fs = FitSource(fit)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = pk(rotor, src).s
        fitpk = pk(rotor, fs)
        e = statespace_eigen(ss.rotor_statespace(rotor, fit), rotor, fs).s
    y = _match(fitpk.s, ref)
    dz = np.abs(-y.real / np.abs(y) + ref.real / np.abs(ref))
    df = np.abs(y.imag - ref.imag) / ref.imag
    assert dz.max() <= 2e-4 and df.max() <= 1e-3, (np.sort(dz)[-3:], np.sort(df)[-3:])
    cuts = src.branch_points(2 * np.pi * np.arange(rotor.n_blades) / rotor.n_blades, 3.0)
    _, near = near_singularity(fitpk.s / rotor.reduced_velocity, fitpk.vectors, rotor.n_blades, cuts)
    z = _match(e, fitpk.s)
    zeta = -fitpk.s.real / np.abs(fitpk.s)
    light = (zeta < 0.02) & ~near
    dz2 = np.abs(-z.real / np.abs(z) - zeta)[light]
    df2 = (np.abs(z.imag - fitpk.s.imag) / fitpk.s.imag)[light]
    assert light.sum() >= 4 and dz2.max() <= 2e-4 and df2.max() <= 1e-3, (light.sum(), dz2.max(), df2.max())
    assert np.sum((zeta < 0.02) & near) <= 2          # the resonant mode (measured: one)


def test_m07_mistuned_statespace_against_g_method(m07):
    """Issue 22 deliverable 5 on compressor24_m07 (mistuned, k_R 0.52, 48 modes, ζ −0.001 …
    0.086): the state-space roots (exact roots of the fitted model) against the second-order
    g-method on the OPERATOR (fit-free; stability/gmethod.py, tests/test_gmethod.py), split by
    the distance d to the acoustic resonances (square-root branch points of the subsonic
    cascade, closed form: SubsonicCascade.branch_points) of every wave holding ≥ 1 % of the
    mode (alternate mistuning mixes n and n + 12).  Near: |g| > 0.2·d, or d < 10 difference
    steps (verification.compressible; 8 modes, among them the resonant wave 7 at d 0.0018).

    Measured on the fit of the refined grid (SubsonicCascade.grid_refinement, the cut-off floor
    raising waves 3, 6, 7, 8, 22): the 40 clear modes max |Δζ| 4.4e-4, |Δf|/f 3.0e-4, so issue
    22's target (stated for fan14: 2e-4, 1e-3) is met in f, missed in ζ on 10 modes (2.1e-4 …
    4.4e-4, ζ 0.036 … 0.086; on the former uniform grid 4.1e-4 on 9); the 8 near modes
    1.3e-3 / 1.6e-3 (uniform grid: 5.5e-3 / 3.8e-3).  The excess is the fit's, not the
    reference's: the g2 root's own next term, estimated by the ratio of successive terms of the
    series (p-k → g → g2), is ≤ 0.26 of Δζ on 9 of the 10 (measured; bound 0.5: the reference's
    error cannot explain them); on the tenth (Δζ 2.1e-4) it is 1.3e-4, 0.64 of Δζ and larger
    than its excess over the target (9e-6), which it may explain (bound: one such mode, its
    excess within its next term); g2 on the
    fit (FitSource) against g2 on the operator, i.e. the fit's 1 % error through the same
    method, was up to 2.6e-4 on the uniform grid's fit (measured once; docs/compressible.md).
    Bounds: clear Δζ ≤ 5e-4 (a regression bound, not the target) and Δf/f ≤ 1e-3 (issue 22's
    target); near modes only against regression, 3e-3.  p-k is the worse reference: ss
    against p-k on the clear modes 3.2e-3 in ζ (measured)."""
    from cascade_sim.verification.compressible import statespace_against_g

    rotor, src, fit = m07
    cuts = src.branch_points(2 * np.pi * np.arange(rotor.n_blades) / rotor.n_blades, 3.0)
    for n in (7, 22):   # the closed form is where the operator's own resonance proximity vanishes
        assert src.resonance_proximity([2 * np.pi * n / 24], [cuts[n][0]])[0, 0] <= 1e-6
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")                        # the operator's resonance-proximity note
        c = statespace_against_g(rotor, src, fit, [rotor.k_ref], cuts, next_term=True)[0]
    ok = ~c["near"]
    assert ok.sum() >= 40 and c["near"][np.argmin(c["zeta"])], (ok.sum(), c["zeta"].min())
    dz, df = c["dzeta"][ok], c["dfreq"][ok]
    assert dz.max() <= 5e-4 and df.max() <= 1e-3, (dz.max(), df.max())
    nxt = c["dzeta_next"][ok]
    over = dz > 2e-4
    explained = nxt[over] <= 0.5 * dz[over]                  # the excess is the fit's
    assert over.sum() >= 8 and (~explained).sum() <= 1, (dz[over], nxt[over])
    assert np.all(dz[over][~explained] - 2e-4 <= nxt[over][~explained])
    assert np.all(c["dzeta"] <= 3e-3) and np.all(c["dfreq"] <= 3e-3)
    assert c["dzeta_pk"][ok].max() >= 5 * dz.max()


# ----------------------------------------------------------------------------- the command
def test_fit_command_poles_json_and_exit_codes(tmp_path, capsys):
    """`cascade-sim fit --method poles` on HP-1 (Theodorsen, one blade): the JSON names the
    family, its poles per wave and worst error (finite numbers, within tol); an impossible
    tolerance exits 2 naming the wave and the k; a bad --tol exits 2."""
    import json

    from cascade_sim.cli import main

    model = str(MODELS / "hp1_section.toml")
    path = tmp_path / "fit.json"
    assert main(["fit", model, "--method", "poles", "--json", str(path), "--quiet"]) == 0
    text = path.read_text()
    assert "NaN" not in text and "Infinity" not in text
    d = json.loads(text)
    w = d["fits"]["motion"]["waves"]
    assert d["method_used"] == "poles" and len(w["poles_per_wave"]) == 1
    assert 0 < w["worst_error"] <= 0.01 and d["states_per_blade"] == d["fits"]["motion"]["states_per_blade"] + \
        d["fits"]["gust"]["states_per_blade"]
    capsys.readouterr()
    assert main(["fit", model, "--method", "poles", "--tol", "1e-15", "--quiet"]) == 2   # below rounding
    err = capsys.readouterr().err
    assert "wave n = 0" in err and "at k = " in err and err.count("\n") == 1
    assert main(["fit", model, "--tol", "2", "--quiet"]) == 2
    assert "--tol" in capsys.readouterr().err


def test_wave_plots_and_pole_map_from_their_data(tmp_path, monkeypatch):
    """Each wave's figure is titled with the wave and ITS OWN error (issue 22: the β 0 plot was
    titled with the maximum over β), draws data, fit and error; the pole map holds every pole."""
    from cascade_sim.plots import figures as plots

    k, data, _, A0 = _synthetic()
    f = rp.fit_waves(k, data, A0=A0, tol=1e-8)
    figs = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, path: (figs.append(fig), path)[1])
    files = plots.wave_fit_plots(f, k, data, tmp_path, ["Q_hα", "Q_αα"], stem="t")
    assert len(files) == 5 and len(figs) == 5
    for n, fig in enumerate(figs):
        title = fig._suptitle.get_text()
        assert f"wave n = {n} " in title and f"{f.wave_error[n]:.2e}" in title
        top, bottom = fig.axes[0], fig.axes[2]
        assert top.get_xlabel() == "" and bottom.get_xlabel() == "k" and "scale" in bottom.get_ylabel()
        np.testing.assert_allclose(top.lines[0].get_ydata(), np.abs(data[:, n, 0, 0]))
        np.testing.assert_allclose(top.lines[1].get_ydata(), np.abs(f.evaluate(1j * k)[:, n, 0, 0]))
    figs.clear()
    plots.pole_map(f, tmp_path / "poles.png")
    ax = figs[0].axes[0]
    pts = np.concatenate([np.asarray(line.get_xdata(), float) + 1j * np.asarray(line.get_ydata(), float)
                          for line in ax.lines[:5]])
    np.testing.assert_allclose(np.sort_complex(pts), np.sort_complex(f.lag_roots))
    assert ax.get_xlabel().startswith("Re p") and ax.get_ylabel() == "Im p"


def test_wave_plot_error_axis_starts_where_the_content_is(tmp_path, monkeypatch):
    """The error axis's lower limit (issue 22 follow-up: it reached 1e-12): half the smallest
    error drawn, never below 1e-4 × tol; read from the figure's own lines, so the floor of
    the drawn data (1e-12 for exact points) cannot hide in it."""
    from cascade_sim.plots import figures as plots

    k, data, _, A0 = _synthetic(N=3)
    figs = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, path: (figs.append(fig), path)[1])
    for tol in (1e-6, 0.05):       # errors at rounding (floor 1e-4 tol) and errors near tol
        figs.clear()
        f = rp.fit_waves(k, data, A0=A0, tol=tol)
        plots.wave_fit_plots(f, k, data, tmp_path, ["Q_hα", "Q_αα"], stem="t")
        for fig in figs:
            for ax in fig.axes[2:]:
                drawn = np.concatenate([np.asarray(ln.get_ydata(), float) for ln in ax.lines[:2]])
                lo = ax.get_ylim()[0]
                content = drawn[drawn > 1e-12]            # 1e-12: how exact points are drawn
                want = max(1e-4 * tol, min(0.5 * content.min() if content.size else 0.0, tol))
                assert lo == pytest.approx(want, rel=1e-12)
                assert lo >= 1e-4 * tol * (1 - 1e-12) and ax.get_ylim()[1] > tol   # the tol line is inside
                if tol == 1e-6:        # errors at rounding: drawn below the floor, the axis cut there
                    assert drawn.min() < 1e-4 * tol and lo == pytest.approx(1e-4 * tol)
