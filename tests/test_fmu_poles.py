"""Issue 22 item 4/5/6: the FMU of the seed's fan with its complex-pole fit (one coupled block in blade coordinates, 756 states with the current fit (the cut-off floor, the order aimed at 0.9 tol)).

models/fan14_damped.toml (fan14 with g = 0.02, stable), the fit ``method = "auto"`` picks
(complex poles per travelling wave, realised in blade coordinates), exported as FMI 2.0 and
3.0 (CS and ME) and checked against the in-process model:

- validates (fmpy.validation);
- co-simulation against ``march(..., hold="zoh")`` of ``rotor_statespace`` and against the
  dense exact ZOH in NumPy (``zoh_march``: scipy's expm of the dense A, no modal form):
  1e-10 relative per signal kind.  The FMU steps the march's own real modal form (shipped in
  model.bin, cascade_sim.fmu.modal; cond₁(W) ≈ 7e4 on the 546-state fit), both are the exact ZOH, so they differ
  by rounding amplified by cond(W): ≲ 7e4 · n · ε ≈ 1e-11 (measured 4.2e-13; 3.2e-12 when the
  FMU stepped the dense Φ, Γ).  The same for a mistuned fan14 (±2 % stiffness) and the 1-DOF
  incompressible fan14 (Roger lags);
- the model description says which form each block is stepped in, and the FMU's log says it
  took the shipped form; the shipped W, L satisfy A W = W L and W⁻¹W = I (identities);
- the state semantics are the physical ones: states set before initialisation and read back
  after steps against the dense exact free response (1e-10), get/set/serialise FMU state
  bitwise (the modal coordinates are restored into the same form);
- at another flow (U 0.8×, ρ 0.9×, set before initialisation) against the rebuilt model:
  the shipped form does not fit that A, so the C core takes its own path (decomposition in C
  or the dense Φ, Γ), the reason of tests/test_fmu_rotor.py, its bound evaluated for this
  model (1e-7; measured 1.15e-8); the lag poles
  scale with U/b in the parametric FMU as in rotor_statespace;
- model exchange (CVode, rtol 1e-10) on a step response against the exact one: 5e-6, the
  bound of tests/test_fmu_rotor.py (the integrator's global error; measured 4.8e-7).
"""

from __future__ import annotations

import shutil
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from conftest import validate_fmu  # noqa: E402  (fmpy's, names parsed once a session)

from cascade_sim.aero import make_source  # noqa: E402
from cascade_sim.config import load_model  # noqa: E402
from cascade_sim.fmu import read_model_data, zoh_march  # noqa: E402
from cascade_sim.fmu.rotor import export_rotor_fmu  # noqa: E402
from cascade_sim.march import march  # noqa: E402
from cascade_sim.rotor import Rotor  # noqa: E402
from cascade_sim.statespace import fit_rotor_aero, rotor_statespace  # noqa: E402
from cascade_sim.statespace_poles import WaveRotorFit  # noqa: E402

from conftest import get, init, put, slave, unzip  # noqa: E402
from test_fmu_rotor import cosim, grid_input, rel_err_per_kind  # noqa: E402

CC = shutil.which("cc") or shutil.which("gcc")
pytestmark = pytest.mark.skipif(CC is None or not sys.platform.startswith("linux"),
                                reason="needs a C compiler on Linux")

MODEL = Path(__file__).resolve().parents[1] / "models" / "fan14_damped.toml"
DT = 2.5e-4          # communication step (20 a torsion period)
STEP = DT / 4        # the FMU's ZOH step
NT = 401             # 0.1 s
#: another flow: the C core's own path.  tests/test_fmu_rotor.py's reason, its bound evaluated for
#: this model: n_steps·ε·‖AΔ‖₁·cond(V) = 1604 · 2.2e-16 · 102 · 4.7e3 = 1.7e-7 (the rebuilt
#: 756-state A at U 0.8×, ρ 0.9×; measured 1.15e-8 on the current fit, the order aimed at 0.9
#: tol, against its 1e-8 for the smaller, better scaled rotor there); 1e-7 is 1.7× under that
#: worst-case bound and 9× over the measured value; a wrong monomial gives > 1e-2
RTOL_CS = 1e-7
RTOL_MODAL = 1e-10   # the shipped modal form against the march and the dense expm (module docstring)


@pytest.fixture(scope="module")
def fan(tmp_path_factory):
    model = load_model(MODEL)
    rotor = Rotor.from_model(model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # the table's between-points FitWarning (docs/compressible.md)
        fit = fit_rotor_aero(rotor, make_source(model))
    assert isinstance(fit, WaveRotorFit)
    d = tmp_path_factory.mktemp("fanfmu")
    fmus = {}
    for v in ("2.0", "3.0"):
        p = export_rotor_fmu(model, d / f"fan14_{v[0]}.fmu", v, step=STEP, fit=fit)
        fmus[v] = (p, unzip(p, d / f"u{v[0]}"))
    return model, rotor, fit, fmus


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_fan14_fmu_validates_and_equals_the_march(fan, version):
    model, rotor, fit, fmus = fan
    p, u = fmus[version]
    assert validate_fmu(str(p)) == []
    sys_ = rotor_statespace(rotor, fit)
    assert sys_.nstates == 14 * (2 + fit.n_lag_states)
    md = read_model_description(str(p))
    assert sum(v.causality == "output" for v in md.modelVariables) == sys_.noutputs
    U = grid_input(sys_.ninputs, NT, seed=3)
    y = cosim(version, u, U, DT)
    ref = march(sys_, np.arange(NT) * DT, U, hold="zoh").outputs
    err = rel_err_per_kind(y, ref, sys_.output_labels)
    dense = rel_err_per_kind(y, zoh_march(sys_, U, DT), sys_.output_labels)
    print(f"fan14 poles FMI {version} co-simulation vs march(zoh): {err:.2e}, vs dense expm: {dense:.2e}")
    assert err < RTOL_MODAL and dense < RTOL_MODAL
    if version == "3.0":   # flow parameters before initialisation: the rebuilt model
        flow = {"flow.velocity": 0.8 * model.flow.velocity, "flow.density": 0.9 * model.flow.density}
        sys1 = rotor_statespace(rotor.with_flow(flow["flow.velocity"], flow["flow.density"]), fit)
        y1 = cosim(version, u, U, DT, params=flow)
        T = np.arange(NT) * DT
        err1 = rel_err_per_kind(y1, march(sys1, T, U, hold="zoh").outputs, sys1.output_labels)
        assert err1 < RTOL_CS
        assert rel_err_per_kind(y1, ref, sys1.output_labels) > 1e-2


def test_fan14_fmu_model_exchange_step_response(fan):
    _, rotor, fit, fmus = fan
    p, _ = fmus["2.0"]
    sys_ = rotor_statespace(rotor, fit)
    md = read_model_description(str(p))
    names = [v.name for v in md.modelVariables if v.causality == "input"]
    outs = [v.name for v in md.modelVariables if v.causality == "output"]
    u0 = np.zeros(sys_.ninputs)
    u0[names.index("force_alpha[2]")] = 50.0   # N m/m: blade_alpha ~ 1e-3 rad, the nominals' order
    res = simulate_fmu(str(p), fmi_type="ModelExchange", stop_time=(NT - 1) * DT, output_interval=DT,
                       start_values={"force_alpha[2]": 50.0}, relative_tolerance=1e-10, output=outs)
    y = np.array([res[o] for o in outs])
    ref = march(sys_, np.arange(NT) * DT, np.repeat(u0[:, None], NT, axis=1), hold="zoh").outputs
    err = rel_err_per_kind(y[:, 1:], ref[:, 1:], sys_.output_labels)
    print(f"fan14 poles model exchange (CVode, rtol 1e-10) vs exact step response: {err:.2e}")
    assert err < 5e-6


def test_fan14_bird_strike_cosimulation_equals_simulate(fan, monkeypatch):
    # `cosim` of the demo's transient (scenarios/fan14_bird_strike.toml, first 0.03 s) with the
    # fan's FMU against `run`'s march of the same scenario with a zero-order hold: the same
    # matrices and the same exact ZOH, so they agree to rounding (measured 1.1e-14; bound
    # 1e-10, the conditioning allowance of tests/test_fmu_rotor.py's 1e-8 is not needed for
    # one exponential at the same step).  With the scenario's default hold the two differ by
    # 1.2 % (the hold, not the model).
    import dataclasses

    from cascade_sim.cosim import cosimulate
    from cascade_sim.scenario import load_scenario
    from cascade_sim.simulation import simulate

    from cascade_sim import simulation

    _, _, fit, fmus = fan
    # the scenario has no gust, so simulate() makes this very fit (the defaults); reuse it
    monkeypatch.setattr(simulation, "_fit", lambda scen, rotor, source, gk=None: fit if gk is None else None)
    scen = load_scenario(MODEL.parents[1] / "scenarios" / "fan14_bird_strike.toml")
    scen = dataclasses.replace(scen, duration=0.03, hold="zoh")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = simulate(scen)
    assert "poles" in ref.info["fit"]
    res = cosimulate(scen, fmus["2.0"][0])
    labels = [f"blade_alpha[{i}]" for i in range(14)]
    y = np.array([res.output(lab) for lab in labels])
    yr = np.array([ref.output(lab) for lab in labels])
    assert y.shape == yr.shape and np.abs(yr).max() > 1e-3
    assert np.abs(y - yr).max() < 1e-10 * np.abs(yr).max()


def _logged_forms(version, unzipdir, params=None):
    """The FMU's log lines on the form of each block (logging on, FMI 3 log callback)."""
    assert version == "3.0"
    md, s = slave(version, unzipdir)
    logs = []
    s.instantiate(loggingOn=True, logMessage=lambda env, status, cat, msg: logs.append(msg.decode()))
    if params:
        vr = {v.name: v.valueReference for v in md.modelVariables}
        put(version, s, [vr[k] for k in params], params.values())
    init(version, s)
    s.doStep(0.0, DT)
    s.terminate()
    s.freeInstance()
    return [m for m in logs if "form" in m]


def test_fan14_fmu_ships_and_steps_the_march_modal_form(fan):
    # the model description names the form per block (FMI 2 VendorAnnotations, FMI 3 Annotations),
    # the FMU's log says it took the shipped one, and the shipped form is a similarity of the
    # FMU's own A (identities A W = W L, W⁻¹W = I, checked here in NumPy, not by the C code)
    model, rotor, fit, fmus = fan
    n = rotor_statespace(rotor, fit).nstates                         # one coupled block
    for v in ("2.0", "3.0"):
        xml = (fmus[v][1] / "modelDescription.xml").read_text()
        assert '<Block firstState="' in xml and f'states="{n}" form="modal"' in xml
    data = read_model_data(fmus["2.0"][0])
    (blk,) = data["modal"]
    A = data["A"][np.ix_(blk["idx"], blk["idx"])]
    W, Wi, lam, kind = blk["W"], blk["Wi"], blk["lam"], blk["kind"]
    L = np.zeros_like(A)
    for j in range(A.shape[0]):
        if kind[j] == 0:
            L[j, j] = lam[2 * j]
        elif kind[j] == 1:
            s_, w_ = lam[2 * j], lam[2 * j + 1]
            L[j:j + 2, j:j + 2] = [[s_, w_], [-w_, s_]]
    scale = np.abs(A).sum(0).max() * np.abs(W).sum(0).max()
    assert np.abs(A @ W - W @ L).sum(0).max() < 1e-12 * scale       # backward stable eig: ~1e-15
    assert np.abs(Wi @ W - np.eye(A.shape[0])).max() < 1e-9          # cond(W) ≈ 7e4: ~1e-11
    assert np.abs(np.diag(L)).min() > 0 and (kind == 1).sum() > n // 4  # the complex pairs are 2×2 blocks
    logs = _logged_forms("3.0", fmus["3.0"][1])
    assert any(f"({n} states): real modal form (shipped" in m for m in logs), logs
    flow = {"flow.velocity": 0.8 * model.flow.velocity}
    logs = _logged_forms("3.0", fmus["3.0"][1], flow)
    assert any("does not fit the assembled A" in m for m in logs), logs


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_fan14_fmu_states_are_physical(fan, version):
    # states set before initialisation (x0), read back after 40 steps with zero input, against the
    # dense exact free response e^{A t} x0 (zoh_march: scipy expm, no modal form); then the FMU state
    # round trip (get, serialise, set) continues bitwise
    _, rotor, fit, fmus = fan
    sys_ = rotor_statespace(rotor, fit)
    md, s = slave(version, fmus[version][1])
    vr = {v.name: v.valueReference for v in md.modelVariables}
    x_vr = [d.variable.derivative.valueReference for d in md.derivatives]
    y_vr = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    rng = np.random.default_rng(7)
    nom = read_model_data(fmus[version][0])["nominal"]
    x0 = nom * rng.standard_normal(sys_.nstates)
    s.instantiate()
    put(version, s, x_vr, x0)
    init(version, s)
    nt = 40
    ref_y, ref_x = zoh_march(sys_, np.zeros((sys_.ninputs, nt + 1)), DT, x0, return_states=True)
    assert np.array_equal(get(version, s, x_vr), x0)                # read back before any step: exact
    for k in range(nt):
        s.doStep(k * DT, DT)
    x = get(version, s, x_vr)
    y = get(version, s, y_vr)
    scale = np.abs(ref_x[:, nt] / nom).max()
    assert np.abs((x - ref_x[:, nt]) / nom).max() < RTOL_MODAL * scale
    assert rel_err_per_kind(y[:, None], ref_y[:, nt:], sys_.output_labels) < RTOL_MODAL
    # FMU state: continue, restore, continue again (and from the serialised bytes): bitwise equal
    get_st = s.getFMUstate if version == "2.0" else s.getFMUState
    set_st = s.setFMUstate if version == "2.0" else s.setFMUState
    ser = s.serializeFMUstate if version == "2.0" else s.serializeFMUState
    deser = s.deSerializeFMUstate if version == "2.0" else s.deserializeFMUState
    st = get_st()
    blob = ser(st)
    u = grid_input(sys_.ninputs, 20, seed=4)
    u_vr = [v.valueReference for v in md.modelVariables if v.causality == "input"]

    def run():
        out = []
        for k in range(20):
            put(version, s, u_vr, u[:, k])
            s.doStep((nt + k) * DT, DT)
            out.append(np.concatenate([get(version, s, y_vr), get(version, s, x_vr)]))
        return np.array(out)

    first = run()
    set_st(st)
    again = run()
    set_st(deser(blob))
    third = run()
    assert np.array_equal(first, again) and np.array_equal(first, third)
    s.terminate()
    s.freeInstance()


def _variant_fmu(tmp, name, toml_extra, fit=None, method=None):
    """A variant of fan14_damped.toml (extra TOML appended; the table path made absolute),
    its rotor, fit and FMI 2.0 FMU."""
    text = MODEL.read_text().replace('file = "tables/', f'file = "{MODEL.parent.as_posix()}/tables/')
    path = tmp / f"{name}.toml"
    path.write_text(text + toml_extra)
    model = load_model(path)
    rotor = Rotor.from_model(model)
    if fit is None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fit = fit_rotor_aero(rotor, make_source(model), **({"method": method} if method else {}))
    p = export_rotor_fmu(model, tmp / f"{name}.fmu", "2.0", step=STEP, fit=fit)
    return rotor, fit, p, unzip(p, tmp / f"u_{name}")


def test_mistuned_fan14_fmu_equals_the_march(fan, tmp_path):
    # ±2 % blade stiffness mistuning: the modes are no longer travelling waves, A (in blade
    # coordinates) gets its own modal form; the same bound against the march and the dense expm
    _, _, fit, _ = fan
    mist = "\n[mistuning]\nstiffness = [0.01, -0.02, 0.015, 0.0, -0.01, 0.02, -0.015, 0.005, 0.0, -0.005, 0.01, -0.01, 0.02, -0.02]\n"
    rotor, fit, p, u = _variant_fmu(tmp_path, "fan14_mistuned", mist, fit=fit)
    assert not rotor.is_tuned
    sys_ = rotor_statespace(rotor, fit)
    assert 'form="modal"' in (u / "modelDescription.xml").read_text()
    U = grid_input(sys_.ninputs, NT, seed=9)
    y = cosim("2.0", u, U, DT)
    err = rel_err_per_kind(y, march(sys_, np.arange(NT) * DT, U, hold="zoh").outputs, sys_.output_labels)
    dense = rel_err_per_kind(y, zoh_march(sys_, U, DT), sys_.output_labels)
    print(f"mistuned fan14 FMU vs march(zoh): {err:.2e}, vs dense expm: {dense:.2e}")
    assert err < RTOL_MODAL and dense < RTOL_MODAL


def test_incompressible_fan14_fmu_equals_the_march(tmp_path):
    # the 1-DOF incompressible fan (models/fan14_incompressible.toml, Roger lags): its coupled
    # block is shipped and stepped in the march's modal form too
    m = load_model(MODEL.parent / "fan14_incompressible.toml")
    rotor = Rotor.from_model(m)
    fit = fit_rotor_aero(rotor, make_source(m))
    p = export_rotor_fmu(m, tmp_path / "inc.fmu", "3.0", step=STEP, fit=fit)
    u = unzip(p, tmp_path / "u")
    sys_ = rotor_statespace(rotor, fit)
    xml = (u / "modelDescription.xml").read_text()
    assert f'states="{sys_.nstates}" form="modal"' in xml
    U = grid_input(sys_.ninputs, NT, seed=2)
    y = cosim("3.0", u, U, DT)
    err = rel_err_per_kind(y, march(sys_, np.arange(NT) * DT, U, hold="zoh").outputs, sys_.output_labels)
    dense = rel_err_per_kind(y, zoh_march(sys_, U, DT), sys_.output_labels)
    print(f"incompressible fan14 ({sys_.nstates} states) FMU vs march(zoh): {err:.2e}, vs dense expm: {dense:.2e}")
    assert err < RTOL_MODAL and dense < RTOL_MODAL
