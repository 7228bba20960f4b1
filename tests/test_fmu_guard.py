"""Tests of the FMU's guards: non-finite inputs and states, parameter ranges, overflow,
and the error state that FMI prescribes after an Error status.

References:
- FMI 2.0, 2.1.3 (fmi2Error: "the simulation cannot be continued with this FMU instance
  ... it can be tried to restart the simulation from a formerly stored FMU state by
  calling fmi2SetFMUstate ... If not, ... fmi2FreeInstance or fmi2Reset must be called
  afterwards"; the state-machine tables allow the fmi2GetXXX functions in the error
  state, "usable for debugging only");
- FMI 3.0, 2.2.3 (fmi3Error: "it is possible to restore a previously retrieved FMU state
  by calling fmi3SetFMUState. Otherwise fmi3FreeInstance or fmi3Reset must be called").
- The rotor's velocity range: the motion fit is valid for k = ωb/U ≤ k_max, so the
  highest structural frequency ω_max (here from the eigenvalues of M⁻¹K of
  :func:`cascade_sim.statespace.structural_matrices`, independent of the
  ``Rotor.blade_frequencies`` the exporter uses) needs U ≥ ω_max b/k_max.

Tolerances: the co-simulation after a recovery is compared with the exact ZOH march at
the 1e-10 of tests/test_fmu.py (same system, same reason); U_min to 1e-12 relative (two
eigenvalue routines on a 2×2 / 1×1 blade problem).
"""

from __future__ import annotations

import shutil
import sys

import control
import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Model  # noqa: E402
from conftest import validate_fmu  # noqa: E402  (fmpy's, names parsed once a session)

from cascade_sim.aero import make_source  # noqa: E402
from cascade_sim.config import model_from_dict  # noqa: E402
from cascade_sim.fmu import FMUError, export_fmu, read_model_data, zoh_march  # noqa: E402
from cascade_sim.fmu.examples import oscillator_bank  # noqa: E402
from cascade_sim.fmu.rotor import export_rotor_fmu  # noqa: E402
from cascade_sim.rotor import Rotor  # noqa: E402
from cascade_sim.statespace import fit_rotor_aero, structural_matrices  # noqa: E402

from conftest import base_dict, unzip  # noqa: E402
from conftest import get as fmu_get, init as fmu_init, instantiate as fmu_instantiate  # noqa: E402
from conftest import put as fmu_put, slave as fmu_slave  # noqa: E402

CC = shutil.which("cc") or shutil.which("gcc")
pytestmark = pytest.mark.skipif(CC is None or not sys.platform.startswith("linux"),
                                reason="needs a C compiler on Linux")
VERSIONS = ["2.0", "3.0"]
DT = 1e-3


class Slave:
    """fmpy slave of either version with the FMI 3 log messages collected (FMI 2 ones go to stdout)."""

    def __init__(self, version, unz, capsys):
        self.version, self.capsys, self.logs = version, capsys, []
        self.md, self.s = fmu_slave(version, unz, name="g")
        fmu_instantiate(version, self.s, self.logs)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.ins = [v.valueReference for v in self.md.modelVariables if v.causality == "input"]
        self.outs = [v.valueReference for v in self.md.modelVariables if v.causality == "output"]

    def text(self):
        out = self.capsys.readouterr().out + " ".join(self.logs)
        self.logs.clear()
        return out

    def put(self, vrs, vals):
        return fmu_put(self.version, self.s, list(vrs), [float(v) for v in vals])

    def get(self, vrs):
        return fmu_get(self.version, self.s, list(vrs))

    def init(self):
        fmu_init(self.version, self.s)

    def step(self, k):
        self.s.doStep(currentCommunicationPoint=k * DT, communicationStepSize=DT)

    def get_state(self):
        return self.s.getFMUstate() if self.version == "2.0" else self.s.getFMUState()

    def set_state(self, st):
        return self.s.setFMUstate(st) if self.version == "2.0" else self.s.setFMUState(st)


@pytest.fixture(scope="module")
def bank():
    return oscillator_bank(6, 3, 2, 3, coupling=0.01, seed=3)


@pytest.fixture(scope="module")
def bank_fmus(bank, tmp_path_factory):
    d = tmp_path_factory.mktemp("guard")
    return {v: unzip(export_fmu(bank, d / f"g{v[0]}.fmu", v, step=DT / 2), d / f"u{v[0]}") for v in VERSIONS}


def assert_in_error_state(sl, version):
    """Only reset / free / SetFMUstate-type calls are allowed; FMI 2 also lets the getters read."""
    with pytest.raises(Exception):
        sl.step(0)
    with pytest.raises(Exception):
        sl.put(sl.ins[:1], [0.0])
    with pytest.raises(Exception):
        sl.s.terminate()
    with pytest.raises(Exception):
        sl.get_state()
    if version == "2.0":
        assert np.all(np.isfinite(sl.get(sl.outs)))        # "usable for debugging only"
    else:
        with pytest.raises(Exception):
            sl.get(sl.outs)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")], ids=["nan", "inf", "-inf"])
def test_nonfinite_input_is_refused_and_enters_the_error_state(bank, bank_fmus, version, bad, capsys):
    sl = Slave(version, bank_fmus[version], capsys)
    sl.init()
    u = np.repeat(np.random.default_rng(1).uniform(-1, 1, (bank.ninputs, 5)), 6, axis=1)   # 30 samples
    ys = []
    for k in range(10):
        sl.put(sl.ins, u[:, k])
        ys.append(sl.get(sl.outs))
        sl.step(k)
    saved = sl.get_state()
    sl.text()
    with pytest.raises(Exception):
        sl.put(sl.ins, [bad, 0.0])
    msg = sl.text()
    assert "input u[0]" in msg and "refused" in msg and "not finite" in msg, msg
    assert_in_error_state(sl, version)
    # restart from the state stored before the error (the FMI-sanctioned recovery): exact again
    sl.set_state(saved)
    for k in range(10, 30):
        sl.put(sl.ins, u[:, k])
        ys.append(sl.get(sl.outs))
        sl.step(k)
    y = np.array(ys).T
    ref = zoh_march(bank, u, DT)
    assert np.abs(y - ref).max() < 1e-10 * np.abs(ref).max()
    # reset works too
    with pytest.raises(Exception):
        sl.put(sl.ins, [0.0, bad])
    sl.s.reset()
    sl.init()
    sl.step(0)
    sl.s.terminate()
    sl.s.freeInstance()


@pytest.mark.parametrize("version", VERSIONS)
def test_nonfinite_start_value_is_refused(bank_fmus, version, capsys):
    sl = Slave(version, bank_fmus[version], capsys)
    name = next(v.name for v in sl.md.modelVariables if v.causality == "local" and v.initial == "exact")
    with pytest.raises(Exception):
        sl.put([sl.vr[name]], [float("nan")])
    assert "refused" in sl.text()
    with pytest.raises(Exception):       # error state: initialisation refused until reset
        sl.init()
    sl.s.reset()
    sl.init()
    sl.s.terminate()
    sl.s.freeInstance()


def test_model_exchange_nonfinite_states_are_refused(bank_fmus, capsys):
    unz = bank_fmus["2.0"]
    md = read_model_description(str(unz))
    m = FMU2Model(guid=md.guid, unzipDirectory=str(unz), modelIdentifier=md.modelExchange.modelIdentifier,
                  instanceName="me")
    m.instantiate()
    m.setupExperiment(startTime=0.0)
    m.enterInitializationMode()
    m.exitInitializationMode()
    m.enterContinuousTimeMode()
    nx = len(md.derivatives)
    x = np.zeros(nx)
    m.setContinuousStates((fmpy.fmi2.fmi2Real * nx)(*x), nx)
    x[2] = float("nan")
    with pytest.raises(Exception):
        m.setContinuousStates((fmpy.fmi2.fmi2Real * nx)(*x), nx)
    assert "not finite" in capsys.readouterr().out
    with pytest.raises(Exception):       # error state
        m.setTime(0.1)
    m.freeInstance()


@pytest.mark.parametrize("version", VERSIONS)
def test_overflowing_response_is_an_error_not_ok(tmp_path, version, capsys):
    # ẋ = 700 x: e^{0.7 k} after k steps of 1 ms overflows near k = 1014; the FMU must not go on
    # returning OK with infinite outputs
    s = control.ss([[700.0]], [[1.0]], [[1.0]], [[0.0]])
    sl = Slave(version, unzip(export_fmu(s, tmp_path / "u.fmu", version, step=DT,
                                         start_values={"x[0]": 1.0}), tmp_path / "u"), capsys)
    sl.init()
    failed_at = None
    for k in range(2000):
        y = sl.get(sl.outs)
        assert np.all(np.isfinite(y)), k
        try:
            sl.step(k)
        except Exception:
            failed_at = k
            break
    assert failed_at is not None and 900 < failed_at < 1100, failed_at
    assert "no longer finite" in sl.text()
    sl.s.freeInstance()


# ------------------------------------------------------------------ rotor parameters


@pytest.fixture(scope="module")
def rotor_fmus(tmp_path_factory):
    d = base_dict(dofs=("bending", "torsion"), n=3)
    d["aero"] = {"model": "flat_plate_cascade", "gap_chord": 1.0, "stagger": 30.0}
    d["mistuning"] = {"stiffness": [0.01, -0.02, 0.015]}
    model = model_from_dict(d)
    rotor = Rotor.from_model(model)
    fit = fit_rotor_aero(rotor, make_source(model), lags=4, gust_k_max=4.0)
    out = tmp_path_factory.mktemp("rotorguard")
    fmus = {v: unzip(export_rotor_fmu(model, out / f"r{v[0]}.fmu", v, step=DT / 4, fit=fit), out / f"u{v[0]}")
            for v in VERSIONS}
    return model, rotor, fit, fmus


def u_min_reference(rotor, fit):
    M, _, K = structural_matrices(rotor)
    w_max = np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K)).real.max())
    return w_max * rotor.semi_chord / fit.motion.k.max()


@pytest.mark.parametrize("version", VERSIONS)
def test_flow_parameter_ranges(rotor_fmus, version, capsys):
    model, rotor, fit, fmus = rotor_fmus
    u_min = u_min_reference(rotor, fit)
    assert 0 < u_min < model.flow.velocity
    md = read_model_description(str(fmus[version]))
    by = {v.name: v for v in md.modelVariables}
    assert abs(float(by["flow.velocity"].min) - u_min) < 1e-12 * u_min
    assert float(by["flow.density"].min) == 0.0
    rng = read_model_data(fmus[version])["ranges"]
    assert abs(rng["flow.velocity"].min - u_min) < 1e-12 * u_min and not rng["flow.velocity"].min_exclusive
    assert validate_fmu(str(fmus[version])) == []
    for name, bad in [("flow.velocity", -1.5), ("flow.velocity", 0.0), ("flow.velocity", 0.99 * u_min),
                      ("flow.velocity", float("nan")), ("flow.density", -1.0), ("flow.density", float("inf"))]:
        sl = Slave(version, fmus[version], capsys)
        with pytest.raises(Exception):
            sl.put([sl.vr[name]], [bad])
        msg = sl.text()
        assert f"parameter {name}" in msg and "refused" in msg and "valid range" in msg, (name, bad, msg)
        if name == "flow.velocity":
            assert f"{u_min:.6g}" in msg and "k = omega b/U" in msg, msg
        with pytest.raises(Exception):   # the error state: no initialisation
            sl.init()
        sl.s.freeInstance()
    # in range: just above U_min, and the vacuum rho = 0, step with finite outputs
    for pars in ({"flow.velocity": 1.01 * u_min}, {"flow.density": 0.0}):
        sl = Slave(version, fmus[version], capsys)
        sl.put([sl.vr[k] for k in pars], list(pars.values()))
        sl.init()
        u = np.zeros(len(sl.ins))
        u[0] = 100.0
        for k in range(50):
            sl.put(sl.ins, u)
            sl.step(k)
            assert np.all(np.isfinite(sl.get(sl.outs)))
        sl.s.terminate()
        sl.s.freeInstance()


def test_export_refuses_a_fit_that_does_not_cover_the_model_flow(rotor_fmus, tmp_path):
    model, rotor, _, _ = rotor_fmus
    k_s = float(np.max(rotor.blade_frequencies())) * rotor.k_ref     # the highest structural k at U0
    fit = fit_rotor_aero(rotor, make_source(model), lags=2, k_max=0.5 * k_s, gust_k_max=4.0)
    with pytest.raises(FMUError, match="flow.velocity.*outside its valid range"):
        export_rotor_fmu(model, tmp_path / "r.fmu", "2.0", fit=fit, compile=False)
