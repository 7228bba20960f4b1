"""The augmented state-space rotor (seed eq.71-81) against independent references."""

import control as ct
import numpy as np
import pytest

from cascade_sim.stability import flutter as fl
from cascade_sim import statespace as ss
from cascade_sim.stability.statespace_eigen import statespace_eigen, statespace_evaluator
from cascade_sim.aero import TheodorsenAero, make_source
from cascade_sim.aero.indicial import kussner, wagner
from cascade_sim.config import load_model, model_from_dict
from cascade_sim.march import march
from cascade_sim.rotor import Rotor
from cascade_sim.verification.references import extra, value

from conftest import MODELS, airfoil_dict

# p-k flutter speed of hp1_section (tests/test_flutter.py, exact determinant), 2.183915
HP1_PK = extra("hp1_flutter_speed", "pk_6digit")


def _section(**over):
    d = airfoil_dict()
    for k, v in over.items():
        d[k].update(v)
    return model_from_dict(d)


@pytest.fixture(scope="module")
def hp1():
    m = load_model(MODELS / "hp1_section.toml")
    return m, Rotor.from_model(m), make_source(m)


def test_hp1_statespace_flutter_converges_to_pk(hp1):
    # Issue 4: with 4 optimised lags within 0.5 % of p-k, and converging as lags are added.
    m, r, src = hp1
    errs = []
    for lags in (2, 4, 6):
        ev = statespace_evaluator(m, src, "roger-opt", lags)
        sw = fl.sweep(r, src, np.arange(1.0, 3.01, 0.2), evaluate=ev)
        errs.append(abs(sw.flutter_velocity / HP1_PK - 1))
    assert errs[1] < 5e-3
    assert errs[2] < errs[0] and errs[2] < 1e-3


def test_lee_price_wong_flutter_speed():
    # Lee, Price & Wong (1999, Prog. Aerosp. Sci. 35) linear 2-DOF section, μ = 100, a = -0.5,
    # x_α = 0.25, r_α = 0.5, ω_h/ω_α = 0.2, Wagner's function by Jones's two lags: U* = 6.2851.
    # Those aerodynamics are exactly rational with Jones's roots, so a Roger fit with the roots
    # given reproduces them to rounding error; 0.05 % is the tolerance, we see ~1e-6.
    m = _section(blade={"semi_chord": 1.0, "bending_frequency": 0.2 / (2 * np.pi),
                        "torsion_frequency": 1 / (2 * np.pi)},
                 flow={"density": 1.0, "velocity": 5.0}, aero={"circulation": "jones"})
    r, src = Rotor.from_model(m), make_source(m)
    ev = statespace_evaluator(m, src, "roger", 2, poles=[0.0455, 0.3])
    assert ev.fit.motion.max_norm < 1e-10
    sw = fl.sweep(r, src, np.arange(5.0, 7.01, 0.25), evaluate=ev)
    assert sw.flutter_velocity == pytest.approx(value("lee_price_wong"), rel=5e-4)  # 6.2851


def _indicial(gust_reference):
    m = _section(aero={"gust_reference": gust_reference})
    r = Rotor.from_model(m)
    src = TheodorsenAero(-0.5, gust_reference=gust_reference)
    fit = ss.fit_rotor_aero(r, src, "roger-opt", 6)
    return r, ss.aero_statespace(r, fit)


def test_wagner_and_kussner_from_aero_statespace():
    # Issue 4: the step responses of the 6-lag model reproduce the exact Wagner and Küssner
    # functions (numerical inverse transforms, cascade_sim.aero.indicial) within 0.3 % for
    # s = Ut/b >= 0.5.  Küssner's function is for a gust front reaching the leading edge at
    # s = 0, hence the leading-edge gust reference.
    r, sys = _indicial("leading_edge")
    U, b, rho = r.velocity, r.semi_chord, r.density
    s = np.linspace(0, 20, 2001)
    t = s * b / U
    u = np.zeros((sys.ninputs, t.size))
    rate = 0.1  # plunge ramp h = rate·t: ḣ steps to `rate`, ḧ = 0 for t > 0
    u[sys.input_labels.index("motion_h[0]")] = rate * t
    u[sys.input_labels.index("motion_h_dot[0]")] = rate
    phi = march(sys, t, u).output("lift[0]") / (2 * np.pi * rho * U * b * rate)
    on = s >= 0.5
    assert np.max(np.abs(phi[on] / wagner(s[on]) - 1)) < 3e-3
    u = np.zeros((sys.ninputs, t.size))
    u[sys.input_labels.index("gust_w[0]")] = 1.0  # sharp-edged gust, held (ZOH) from t = 0
    psi = march(sys, t, u, hold="zoh").output("lift[0]") / (2 * np.pi * rho * U * b)
    assert np.max(np.abs(psi[on] / kussner(s[on]) - 1)) < 3e-3


@pytest.mark.parametrize("b", [1.0, 0.04])
def test_rotor_frequency_response_equals_fitted_frequency_domain(b):
    # Second method: the state-space transfer function from the forces to the displacements
    # equals the frequency-domain solution [-ω²M + jωC + K - πρU²·diag(b,b²) Q_fit(jk) diag(1/b,1)] q = F
    # written out here in SI from the textbook section (m, S = m x_α b, I = m r² b²), with the
    # *fitted* coefficients: the same model solved by a linear solve, rounding only.  b ≠ 1
    # checks every semi-chord scaling.
    m = _section(blade={"semi_chord": b, "structural_damping": 0.01})
    r, src = Rotor.from_model(m), make_source(m)
    fit = ss.fit_rotor_aero(r, src, "roger-opt", 4)
    sys = ss.rotor_statespace(r, fit)
    mass = m.blade.mass
    S, I = mass * 0.25 * b, mass * 0.25 * b * b
    M = np.array([[mass, S], [S, I]])
    wh, wa = 2 * np.pi * 2.0, 2 * np.pi * 5.0
    K = np.diag([mass * wh**2, I * wa**2])
    C = 0.01 * np.diag([mass * wh, I * wa])  # equivalent viscous: c = g k/ω at each DOF's frequency
    U, rho = r.velocity, r.density
    for w in (0.3 * wa, 0.7 * wa, 1.3 * wa):
        k = w * b / U
        Q = fit.motion.evaluate(1j * k)[0, 0]  # (2, 2) generalized k²A, travelling wave β = 0
        Qsi = np.pi * rho * U**2 * np.diag([b, b * b]) @ Q @ np.diag([1 / b, 1.0])
        H = np.linalg.solve(-w**2 * M + 1j * w * C + K - Qsi, np.eye(2))
        G = sys(1j * w)
        assert np.allclose(G[:2, :2], H, rtol=1e-9, atol=1e-9 * np.abs(H).max())


def test_vacuum_model_has_structural_frequencies(make_model):
    # fit=None: the blades in vacuum; eigenvalues are ±jω of each mistuned blade and the
    # equivalent viscous damping gives ζ = g/2 at the blade's own frequency.
    model = make_model(n=5, dofs=("torsion",), structural_damping=0.02,
                       mistuning={"stiffness": [0.0, 0.01, -0.01, 0.02, -0.02]})
    r = Rotor.from_model(model)
    sys = ss.rotor_statespace(r, None)
    lam = np.linalg.eigvals(sys.A)
    lam = lam[lam.imag > 0]
    wn = np.sort(np.abs(lam))
    expect = np.sort(2 * np.pi * 100.0 * np.sqrt(1 + r.stiffness_mistuning))
    assert np.allclose(wn, expect, rtol=1e-12)
    assert np.allclose(-lam.real / np.abs(lam), 0.01, rtol=1e-12)


def test_signal_names_work_with_python_control(hp1):
    m, r, src = hp1
    fit = ss.fit_rotor_aero(r, src, "roger", 2)
    sys = ss.rotor_statespace(r, fit)
    assert sys.input_labels == ["force_h[0]", "force_alpha[0]", "gust_w[0]"]
    assert sys.output_labels[:2] == ["blade_h[0]", "blade_alpha[0]"]
    # a user can close a loop on the named signals with python-control itself
    ctrl = ct.ss([], [], [], [[-5.0]], inputs="blade_alpha_dot[0]", outputs="force_alpha[0]", name="damper")
    cl = ct.interconnect([sys, ctrl], inputs=["force_h[0]"], outputs=["blade_h[0]"], check_unused=False)
    assert cl.nstates == sys.nstates
    assert np.all(np.linalg.eigvals(cl.A).real < 0)


def test_mistuned_cascade_statespace_damping_matches_pk_near_neutral():
    # The seed's claim (after eq.70): near neutral stability the time-domain model's damping
    # and the frequency-domain (p-k) margin agree.  A mistuned 8-blade 2-DOF flat-plate-cascade
    # rotor close to its flutter speed; the least stable mode's damping ratio within 1e-4
    # absolute (the figure; p-k is exact only at ζ = 0 and the fit has ~1e-4 error).
    # No structural damping here: hysteretic g (frequency domain) and its viscous equivalent at
    # each blade's own frequency (time domain) differ by ~g/2·(1 - ω/ω_i) ≈ 1e-4 on a coupled
    # mode, which would blur the aerodynamic comparison this test is about.
    from conftest import compressor_dict

    d = compressor_dict(8, g=0.0, mist=False)
    d["mistuning"] = {"stiffness": [0.01, -0.01, 0.02, -0.015, 0.0, 0.005, -0.02, 0.01]}
    m = model_from_dict(d)
    r, src = Rotor.from_model(m), make_source(m)
    sw = fl.sweep(r, src, [150.0, 175.0, 200.0, 225.0], "pk")
    assert sw.flutter_velocity is not None
    r = r.with_flow(velocity=sw.flutter_velocity)
    pkr = fl.pk(r, src)
    fit = ss.fit_rotor_aero(r, src, "roger-opt", 6)
    e = statespace_eigen(ss.rotor_statespace(r, fit), r, src)
    i = pkr.least_stable
    j = int(np.argmin(np.abs(e.s - pkr.s[i])))
    assert j == e.least_stable
    assert abs(e.damping_ratio[j] - pkr.damping_ratio[i]) < 1e-4
    assert abs(pkr.damping_ratio[i]) < 1e-9  # at the p-k flutter point


def test_cli_statespace_method_same_json(tmp_path):
    # `flutter --method statespace` writes the same JSON keys as the frequency-domain methods,
    # and its flutter speed is within the 0.5 % of p-k (4 lags).
    import json

    from cascade_sim.cli import main

    j = tmp_path / "ss.json"
    assert main(["flutter", str(MODELS / "hp1_section.toml"), "--method", "statespace", "--lags", "4",
                 "--sweep-velocity", "1:3:0.25", "--json", str(j), "--quiet"]) == 0
    data = json.loads(j.read_text())
    assert set(data) >= {"method", "velocity", "modes", "centroid", "flutter_velocity", "flutter_frequency_hz"}
    assert data["method"] == "statespace"
    assert data["flutter_velocity"] == pytest.approx(HP1_PK, rel=5e-3)


def test_badly_conditioned_fit_warns(hp1):
    # Two given roots 1e-5 apart (relative) fit the data no better than one but need huge cancelling
    # amplitudes: the model would be nearly defective, so fit_rotor_aero warns.
    from cascade_sim.errors import FitWarning

    m, r, src = hp1
    with pytest.warns(FitWarning, match="lag amplitudes"):
        ss.fit_rotor_aero(r, src, "roger", 2, poles=[0.1, 0.100001])
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", FitWarning)
        ss.fit_rotor_aero(r, src, "roger-opt", 4)  # a sound fit stays silent
