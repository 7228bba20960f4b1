"""Tests of cascade_sim.fmu (FMU export of linear state-space systems).

Reference: an independent exact zero-order-hold march in NumPy/SciPy
(scipy.linalg.expm of the augmented matrix [[AΔ, BΔ], [0, 0]], computed in
Python for the communication step itself, not for the FMU's internal Δ).

Tolerances:
- co-simulation vs reference, 1e-10 relative to max|y|: both sides are exact
  ZOH; they differ only by rounding in e^{AΔ} (Padé-13 scaling and squaring,
  backward error ~1e-16·‖AΔ‖ per exponential) accumulated over ~2000 internal
  steps of lightly damped modes (ζ ≥ 0.002, so errors are barely damped):
  ~2000 · 1e-16 · (modal condition ~10-100) ≲ 1e-11; measured 2.5e-11.
- communication steps that are not multiples of Δ: the remainder uses a
  freshly computed exponential, equally exact: 1e-9 (measured ~1e-11).
- model exchange with CVode (fmpy, relative_tolerance 1e-10, atol = rtol ·
  nominal): the error is the integrator's global error over 25 periods of
  lightly damped 50 Hz modes; measured 1.3e-7 (step) and 3.6e-7 (free),
  scaling like rtol^0.8 (8e-4, 1.3e-5, 3.6e-7, 7.5e-9 for rtol 1e-6 … 1e-12),
  so the bound 2e-6 at rtol 1e-10 checks the model, not the solver.
- C expm vs scipy.linalg.expm: 1e-12 relative (Frobenius) for well-conditioned
  and stiff matrices (both are backward stable to ~1e-15 ‖X‖; the forward
  error may be amplified by the exponential's condition number).
- derivatives, state round trips: exact (bitwise): they are table look-ups and
  memcpy's.
"""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import control
import numpy as np
import pytest
import scipy.linalg as la

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from conftest import validate_fmu  # noqa: E402  (fmpy's, names parsed once a session)

from cascade_sim.errors import CascadeSimError  # noqa: E402
from cascade_sim.fmu import (FMUError, ParametricSystem, export_fmu, platform_directory,  # noqa: E402
                             read_model_data, write_crosscheck_files, zoh_march)
from cascade_sim.fmu.examples import oscillator_bank  # noqa: E402

from conftest import get, init, instantiate, put, slave, unzip  # noqa: E402

CC = shutil.which("cc") or shutil.which("gcc")
pytestmark = pytest.mark.skipif(CC is None or not sys.platform.startswith("linux"),
                                reason="needs a C compiler on Linux")

VERSIONS = ["2.0", "3.0"]
DT = 1e-3          # communication step of the tests
STEP = DT / 4      # the FMU's internal ZOH step Δ (communication step = 4Δ)
T_END = 0.5
RTOL_CS = 1e-10
TOKEN_NAME = {"2.0": "guid", "3.0": "instantiationToken"}


# ------------------------------------------------------------------ fixtures


@pytest.fixture(scope="module")
def system():
    # 20 mistuned lightly damped oscillators (~50 Hz ± 2 %, ζ 0.002-0.012),
    # 8 real lags (-20 … -400 1/s), weakly coupled: 48 states, 3 inputs, 4 outputs, D[0, 0] ≠ 0.
    return oscillator_bank(20, 8, 3, 4, coupling=0.01, seed=1)


@pytest.fixture(scope="module")
def fmus(system, tmp_path_factory):
    d = tmp_path_factory.mktemp("fmu")
    units = {"u[0]": "N", "y[0]": "m", "blade_h[0]": "m", "blade_v[0]": "m/s"}
    return {v: export_fmu(system, d / f"bank{v[0]}.fmu", v, step=STEP, units=units,
                          description="oscillator bank test model") for v in VERSIONS}


@pytest.fixture(scope="module")
def unzipped(fmus, tmp_path_factory):
    out = {}
    for v, p in fmus.items():
        out[v] = unzip(p, tmp_path_factory.mktemp(f"unz{v[0]}"))
    return out


def grid_input(nu, nt, seed=5, hold=7):
    """Piecewise-constant input on the communication grid (random levels held `hold` samples)."""
    rng = np.random.default_rng(seed)
    return np.repeat(rng.uniform(-1, 1, (nu, nt // hold + 1)), hold, axis=1)[:, :nt]


def input_signal(md, t, u):
    names = [v.name for v in md.modelVariables if v.causality == "input"]
    sig = np.zeros(t.size, dtype=[("time", float)] + [(n, float) for n in names])
    sig["time"] = t
    for i, n in enumerate(names):
        sig[n] = u[i]
    return sig


def outputs_of(md):
    return [v.name for v in md.modelVariables if v.causality == "output"]


def vr_of(md, names=None, causality=None):
    vs = md.modelVariables
    if causality:
        return [v.valueReference for v in vs if v.causality == causality]
    by = {v.name: v.valueReference for v in vs}
    return [by[n] for n in names]


def rel_err(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(b).max()


def lib_path(version, unzipdir):
    md = read_model_description(str(unzipdir))
    return Path(unzipdir) / "binaries" / platform_directory(version) / (md.coSimulation.modelIdentifier + ".so")


# ---------------------------------------------------------- validation/layout


@pytest.mark.parametrize("version", VERSIONS)
def test_validate_fmu(fmus, version):
    assert validate_fmu(str(fmus[version])) == []


@pytest.mark.parametrize("version", VERSIONS)
def test_layout_and_model_structure(fmus, system, version):
    p = fmus[version]
    with zipfile.ZipFile(p) as zf:
        names = set(zf.namelist())
    plat = "linux64" if version == "2.0" else "x86_64-linux"
    md = read_model_description(str(p))
    ident = md.coSimulation.modelIdentifier
    assert md.modelExchange is not None and md.coSimulation is not None
    assert f"binaries/{plat}/{ident}.so" in names
    assert "resources/model.bin" in names and "sources/cascade_ss.c" in names
    if version == "3.0":
        assert "sources/buildDescription.xml" in names
    else:
        assert [f for f in md.buildConfigurations[0].sourceFileSets[0].sourceFiles] == ["fmu2.c"]
    import xml.etree.ElementTree as ET
    with zipfile.ZipFile(p) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    flags = (("canGetAndSetFMUstate", "canSerializeFMUstate", "providesDirectionalDerivative") if version == "2.0"
             else ("canGetAndSetFMUState", "canSerializeFMUState", "providesDirectionalDerivatives"))
    for kind in ("CoSimulation", "ModelExchange"):
        assert all(root.find(kind).get(f) == "true" for f in flags)
    # names, units, nominals, default experiment
    by_name = {v.name: v for v in md.modelVariables}
    assert by_name["u[0]"].unit == "N" and by_name["blade_v[0]"].unit == "m/s"
    assert "der(blade_h[0])" in by_name and by_name["fmu.step"].variability == "fixed"
    assert float(by_name["fmu.step"].start) == STEP
    assert float(md.defaultExperiment.stepSize) == STEP and float(md.defaultExperiment.stopTime) > 0
    nom = [float(by_name[s].nominal) for s in system.state_labels]
    assert all(1e-6 < x < 1e3 for x in nom)           # realistic (RMS response), not all 1
    assert len(set(nom)) > 10
    # ModelStructure: exact sparsity of C, D (outputs) and A, B (derivatives)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    u_vr = [vr[n] for n in system.input_labels]
    x_vr = [vr[n] for n in system.state_labels]
    for i, o in enumerate(md.outputs):
        deps = {d.valueReference for d in o.dependencies}
        expect = {u_vr[j] for j in np.flatnonzero(system.D[i])} | {x_vr[j] for j in np.flatnonzero(system.C[i])}
        assert deps == expect
    assert {d.valueReference for d in md.outputs[1].dependencies}.isdisjoint(u_vr)   # D row 0: no loop
    for i, der in enumerate(md.derivatives):
        deps = {d.valueReference for d in der.dependencies}
        expect = {u_vr[j] for j in np.flatnonzero(system.B[i])} | {x_vr[j] for j in np.flatnonzero(system.A[i])}
        assert deps == expect


# ------------------------------------------------------------------ numerics


@pytest.mark.parametrize("version", VERSIONS)
def test_cosimulation_equals_exact_zoh(fmus, system, version):
    nt = int(round(T_END / DT)) + 1
    t = np.arange(nt) * DT
    u = grid_input(system.ninputs, nt)
    md = read_model_description(str(fmus[version]))
    res = simulate_fmu(str(fmus[version]), stop_time=T_END, output_interval=DT, input=input_signal(md, t, u),
                       output=outputs_of(md))
    y = np.array([res[o] for o in outputs_of(md)])
    yref = zoh_march(system, u, DT, fmpy_convention=True)
    err = rel_err(y, yref)
    print(f"FMI {version} co-simulation vs exact ZOH: max rel error {err:.2e}")
    assert err < RTOL_CS


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("case", ["step", "free"])
def test_model_exchange(fmus, system, version, case):
    nt = int(round(T_END / DT)) + 1
    md = read_model_description(str(fmus[version]))
    if case == "step":      # u = (1, -0.5, 0.25) from t = 0, x(0) = 0
        u = np.tile(np.array([[1.0], [-0.5], [0.25]]), (1, nt))
        sig = input_signal(md, np.array([0.0, T_END]), u[:, :2])
        x0 = np.zeros(system.nstates)
        start = {}
    else:                   # free response from start values
        u = np.zeros((system.ninputs, nt))
        sig = None
        x0 = np.zeros(system.nstates)
        x0[0], x0[3], x0[-1] = 1e-3, 0.2, 0.5
        start = {system.state_labels[i]: x0[i] for i in np.flatnonzero(x0)}
    res = simulate_fmu(str(fmus[version]), fmi_type="ModelExchange", stop_time=T_END, output_interval=DT,
                       input=sig, start_values=start, relative_tolerance=1e-10, output=outputs_of(md))
    y = np.array([res[o] for o in outputs_of(md)])
    yref = zoh_march(system, u, DT, x0)      # constant input: ZOH is the exact solution
    err = rel_err(y, yref)
    print(f"FMI {version} model exchange ({case}) vs exact: max rel error {err:.2e}")
    assert err < 2e-6


@pytest.mark.parametrize("version", VERSIONS)
def test_non_multiple_communication_steps(unzipped, system, version):
    # Δ = 0.25 ms; steps of 0.37, 0.1, 1.013 ms ... are not multiples: exact remainder exponential.
    md, s = slave(version, unzipped[version])
    instantiate(version, s)
    init(version, s)
    y_vr, u_vr = vr_of(md, causality="output"), vr_of(md, causality="input")
    steps = np.array([0.37e-3, 0.1e-3, 1.013e-3, 0.25e-3, 2.6e-3, 0.37e-3, 1e-5, 3.3e-3] * 5)
    rng = np.random.default_rng(3)
    us = rng.uniform(-1, 1, (steps.size, system.ninputs))
    phi_gam = {}
    x = np.zeros(system.nstates)
    t = 0.0
    errs = []
    for h, uk in zip(steps, us):
        put(version, s, u_vr, uk)
        s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        if h not in phi_gam:
            n, m = system.nstates, system.ninputs
            aug = np.zeros((n + m, n + m))
            aug[:n, :n], aug[:n, n:] = system.A * h, system.B * h
            e = la.expm(aug)
            phi_gam[h] = (e[:n, :n], e[:n, n:])
        phi, gam = phi_gam[h]
        x = phi @ x + gam @ uk
        yref = system.C @ x + system.D @ uk
        errs.append(np.abs(get(version, s, y_vr) - yref).max())
    err = max(errs) / np.abs(system.C @ x).max()
    print(f"FMI {version} non-multiple steps: max rel error {err:.2e}")
    assert err < 1e-9
    s.terminate()
    s.freeInstance()


@pytest.mark.parametrize("version", VERSIONS)
def test_step_parameter_recomputes_zoh(unzipped, system, version):
    # fmu.step is tunable before initialisation; Φ, Γ are recomputed in C: the answer stays exact.
    md, s = slave(version, unzipped[version])
    instantiate(version, s)
    put(version, s, vr_of(md, ["fmu.step"]), [DT / 3])
    init(version, s)
    assert get(version, s, vr_of(md, ["fmu.step"]))[0] == DT / 3
    u_vr, y_vr = vr_of(md, causality="input"), vr_of(md, causality="output")
    nt = 100
    u = grid_input(system.ninputs, nt, seed=9)
    ys = []
    for k in range(nt):
        put(version, s, u_vr, u[:, k])
        ys.append(get(version, s, y_vr))
        s.doStep(currentCommunicationPoint=k * DT, communicationStepSize=DT)
    y = np.array(ys).T
    yref = zoh_march(system, u, DT)
    assert rel_err(y, yref) < RTOL_CS
    # after initialisation the parameter is fixed: refused, and the instance is in the error state
    with pytest.raises(Exception):
        put(version, s, vr_of(md, ["fmu.step"]), [DT])
    with pytest.raises(Exception):
        s.terminate()
    s.freeInstance()


def test_c_expm_against_scipy(tmp_path):
    # the C scaling-and-squaring Padé-13 exponential, compiled from the packaged source
    from importlib import resources
    for name in ("cascade_ss.c", "ss_modal.c"):
        src = resources.files("cascade_sim.fmu").joinpath("templates", name).read_text()
        (tmp_path / name).write_text(src)
    (tmp_path / "h.c").write_text(r'''
#include <stdlib.h>
#include "cascade_ss.c"
static void *a(size_t n, size_t s) { return calloc(n, s); }
int harness_expm(int n, double *x) {
    SSModel m; memset(&m, 0, sizeof m); m.alloc = a; m.dealloc = free;
    return ss_expm(&m, n, x);
}
int harness_unused(void) { (void)ss_new; (void)ss_do_step; (void)ss_partial; (void)ss_state_check;
    (void)ss_state_save; (void)ss_state_restore; (void)ss_derivatives; (void)ss_get_vr; (void)ss_set_vr; return 0; }
''')
    so = tmp_path / "h.so"
    subprocess.run([CC, "-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-fPIC", "-shared",
                    "-o", str(so), str(tmp_path / "h.c")], check=True, cwd=tmp_path)
    lib = ctypes.CDLL(str(so))
    lib.harness_expm.argtypes = [ctypes.c_int, np.ctypeslib.ndpointer(np.float64, flags="C_CONTIGUOUS")]
    rng = np.random.default_rng(0)
    sysA = oscillator_bank(5, 3, 1, 1).A
    cases = {
        "random": rng.standard_normal((6, 6)),
        "tiny": 1e-8 * rng.standard_normal((4, 4)),
        "rotation": np.array([[0.0, 30.0], [-30.0, 0.0]]),
        "nilpotent": np.triu(rng.standard_normal((5, 5)), 1) * 3,
        "oscillator bank ×1ms": sysA * 1e-3,
        "stiff lag": np.diag([-1e6, -1.0, -1e3]) * 1e-3 + np.triu(np.ones((3, 3)), 1),
        "zero": np.zeros((3, 3)),
    }
    for name, x in cases.items():
        ref = la.expm(x)
        y = np.ascontiguousarray(x.copy())
        assert lib.harness_expm(x.shape[0], y) == 1, name
        err = np.linalg.norm(y - ref) / max(np.linalg.norm(ref), 1e-300)
        print(f"C expm vs scipy ({name}): {err:.1e}")
        assert err < 1e-12, name


# ------------------------------------------------- FMU interface behaviour


@pytest.mark.parametrize("version", VERSIONS)
def test_fmu_state_round_trip_bitwise(unzipped, system, version):
    md, s = slave(version, unzipped[version])
    instantiate(version, s)
    init(version, s)
    u_vr, y_vr = vr_of(md, causality="input"), vr_of(md, causality="output")
    u = grid_input(system.ninputs, 60, seed=11)

    def run(k0, k1):
        out = []
        for k in range(k0, k1):
            put(version, s, u_vr, u[:, k])
            s.doStep(currentCommunicationPoint=k * DT, communicationStepSize=DT)
            out.append(get(version, s, y_vr))
        return np.array(out)

    run(0, 20)
    st = s.getFMUstate() if version == "2.0" else s.getFMUState()
    blob = s.serializeFMUstate(st) if version == "2.0" else s.serializeFMUState(st)
    first = run(20, 60)
    # restore from the state and from the deserialised bytes: bitwise identical outputs
    s.setFMUstate(st) if version == "2.0" else s.setFMUState(st)
    again = run(20, 60)
    st2 = s.deSerializeFMUstate(blob) if version == "2.0" else s.deserializeFMUState(blob)
    s.setFMUstate(st2) if version == "2.0" else s.setFMUState(st2)
    third = run(20, 60)
    assert np.array_equal(first, again) and np.array_equal(first, third)
    for x in (st, st2):
        s.freeFMUstate(x) if version == "2.0" else s.freeFMUState(x)
    s.terminate()
    s.freeInstance()


@pytest.mark.parametrize("version", VERSIONS)
def test_directional_derivatives_are_the_matrices(unzipped, system, version):
    md, s = slave(version, unzipped[version])
    instantiate(version, s)
    init(version, s)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    knowns = [vr[n] for n in system.state_labels] + [vr[n] for n in system.input_labels]
    unknowns = [vr[f"der({n})"] for n in system.state_labels] + [vr[n] for n in system.output_labels]
    full = np.block([[system.A, system.B], [system.C, system.D]])
    jac = np.empty_like(full)
    for j in range(len(knowns)):
        seed = np.zeros(len(knowns))
        seed[j] = 1.0
        if version == "2.0":
            jac[:, j] = s.getDirectionalDerivative(unknowns, knowns, list(seed))
        else:
            jac[:, j] = s.getDirectionalDerivative(unknowns, knowns, list(seed), len(unknowns))
    assert np.array_equal(jac, full)
    s.terminate()
    s.freeInstance()


@pytest.mark.parametrize("version", VERSIONS)
def test_two_instances_are_independent(unzipped, system, version):
    md, s1 = slave(version, unzipped[version], "one")
    _, s2 = slave(version, unzipped[version], "two")
    for s in (s1, s2):
        instantiate(version, s)
        init(version, s)
    u_vr, y_vr = vr_of(md, causality="input"), vr_of(md, causality="output")
    nt = 80
    u1, u2 = grid_input(system.ninputs, nt, seed=1), grid_input(system.ninputs, nt, seed=2)
    y1, y2 = [], []
    for k in range(nt):       # interleaved calls
        put(version, s1, u_vr, u1[:, k])
        put(version, s2, u_vr, u2[:, k])
        y1.append(get(version, s1, y_vr))
        s1.doStep(currentCommunicationPoint=k * DT, communicationStepSize=DT)
        y2.append(get(version, s2, y_vr))
        s2.doStep(currentCommunicationPoint=k * DT, communicationStepSize=DT)
    assert rel_err(np.array(y1).T, zoh_march(system, u1, DT)) < RTOL_CS
    assert rel_err(np.array(y2).T, zoh_march(system, u2, DT)) < RTOL_CS
    for s in (s1, s2):
        s.terminate()
        s.freeInstance()


@pytest.mark.parametrize("version", VERSIONS)
def test_wrong_token_fails_with_log(unzipped, version, capsys):
    md, s = slave(version, unzipped[version], token="{00000000-0000-0000-0000-000000000000}")
    logs = []
    with pytest.raises(Exception):
        instantiate(version, s, logs)
    text = " ".join(logs) + capsys.readouterr().out
    assert "wrong instantiation token" in text


def test_missing_or_corrupt_resources_fail_cleanly(unzipped, tmp_path, capsys):
    # instantiate returns NULL with a log message for a missing, truncated or altered model.bin
    d = tmp_path / "copy"
    shutil.copytree(unzipped["2.0"], d)
    data = (d / "resources" / "model.bin").read_bytes()
    cases = {"missing": None, "empty": b"", "magic": b"XXXXXXXX" + data[8:]}
    for cut in (9, 30, 64, 200, len(data) // 2, len(data) - 1):
        cases[f"truncated at {cut}"] = data[:cut]
    flipped = bytearray(data)
    flipped[28:32] = b"\xff\xff\xff\x7f"          # an absurd number of terms
    cases["sizes"] = bytes(flipped)
    for name, blob in cases.items():
        f = d / "resources" / "model.bin"
        if blob is None:
            f.unlink(missing_ok=True)
        else:
            f.write_bytes(blob)
        _, s = slave("2.0", d)
        with pytest.raises(Exception):
            instantiate("2.0", s)
        out = capsys.readouterr().out
        assert "[ERROR]" in out, name
    (d / "resources" / "model.bin").write_bytes(data)
    _, s = slave("2.0", d)
    instantiate("2.0", s)                    # intact again: works
    s.freeInstance()


@pytest.mark.parametrize("version", VERSIONS)
def test_bad_calls_return_error(unzipped, system, version, capsys):
    lib = ctypes.CDLL(str(lib_path(version, unzipped[version])))
    p = "fmi2" if version == "2.0" else "fmi3"
    # NULL instance
    getattr(lib, f"{p}DoStep").restype = ctypes.c_int
    if version == "2.0":
        lib.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
        assert lib.fmi2DoStep(None, 0.0, DT, 1) == 3
        lib.fmi2GetReal.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p]
        assert lib.fmi2GetReal(None, None, 0, None) == 3
        lib.fmi2EnterInitializationMode.argtypes = [ctypes.c_void_p]
        assert lib.fmi2EnterInitializationMode(None) == 3
        lib.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
        lib.fmi2FreeInstance(None)
    else:
        lib.fmi3DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_bool] + \
            [ctypes.c_void_p] * 4
        assert lib.fmi3DoStep(None, 0.0, DT, True, None, None, None, None) == 3
        lib.fmi3GetFloat64.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p,
                                       ctypes.c_size_t]
        assert lib.fmi3GetFloat64(None, None, 0, None, 0) == 3
        lib.fmi3FreeInstance.argtypes = [ctypes.c_void_p]
        lib.fmi3FreeInstance(None)

    md, s = slave(version, unzipped[version])
    logs = []
    instantiate(version, s, logs)
    step = vr_of(md, ["fmu.step"])

    def refused(call, initialised):
        # every refused call returns Error and leaves the instance in the error state (FMI 2.0 2.1.3,
        # FMI 3.0 2.2.3): a valid doStep is refused too until fmi2Reset/fmi3Reset
        with pytest.raises(Exception):
            call()
        with pytest.raises(Exception):
            s.doStep(currentCommunicationPoint=0.0, communicationStepSize=DT)
        s.reset()
        if initialised:
            init(version, s)

    refused(lambda: s.doStep(currentCommunicationPoint=0.0, communicationStepSize=DT), False)  # before init
    refused(lambda: s.exitInitializationMode(), False)                  # exit before enter
    refused(lambda: put(version, s, step, [0.0]), False)                # fmu.step <= 0
    refused(lambda: put(version, s, step, [-1e-3]), False)
    init(version, s)
    refused(lambda: s.enterInitializationMode() if version == "2.0" else s.enterInitializationMode(startTime=0.0),
            True)                                                       # enter initialisation twice
    refused(lambda: get(version, s, [999999]), True)                    # unknown value reference
    refused(lambda: put(version, s, vr_of(md, causality="output")[:1], [1.0]), True)   # an output
    for h in (0.0, -DT, float("nan")):      # zero, negative, NaN communication step
        refused(lambda: s.doStep(currentCommunicationPoint=0.0, communicationStepSize=h), True)
    refused(lambda: s.doStep(currentCommunicationPoint=1.0, communicationStepSize=DT), True)  # wrong time
    # after fmi2Reset / fmi3Reset the instance steps exactly again
    u = grid_input(system.ninputs, 20, seed=4)
    ys = []
    for k in range(20):
        put(version, s, vr_of(md, causality="input"), u[:, k])
        ys.append(get(version, s, vr_of(md, causality="output")))
        s.doStep(currentCommunicationPoint=k * DT, communicationStepSize=DT)
    assert rel_err(np.array(ys).T, zoh_march(system, u, DT)) < RTOL_CS
    s.terminate()
    s.freeInstance()
    out = capsys.readouterr().out + " ".join(logs)   # fmpy prints FMI 2 messages; FMI 3 ones collected
    for msg in ("must not be called in the current state", "unknown value reference", "cannot be set",
                "must be positive", "does not match the FMU time"):
        assert msg in out, msg


@pytest.mark.parametrize("version", VERSIONS)
def test_no_static_mutable_data(unzipped, version):
    # every instance owns its memory: the binary has no writable data of its own
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm not installed")
    out = subprocess.run([nm, "--defined-only", str(lib_path(version, unzipped[version]))],
                         capture_output=True, text=True, check=True).stdout
    toolchain = {"_DYNAMIC", "_GLOBAL_OFFSET_TABLE_", "__TMC_END__", "__dso_handle", "completed.0",
                 "__do_global_dtors_aux_fini_array_entry", "__frame_dummy_init_array_entry"}
    own = [ln for ln in out.splitlines() if re.match(r"^\S+ [bBdD] ", ln) and ln.split()[-1] not in toolchain]
    assert own == []


@pytest.mark.parametrize("version", VERSIONS)
def test_interface_type_misuse_is_rejected(unzipped, version):
    # Model Exchange calls on a Co-Simulation instance are errors, not crashes
    md, s = slave(version, unzipped[version])
    instantiate(version, s)
    init(version, s)
    nx = len(md.derivatives)
    lib = ctypes.CDLL(str(lib_path(version, unzipped[version])))   # the same loaded library
    p = "fmi2" if version == "2.0" else "fmi3"
    set_time = getattr(lib, f"{p}SetTime")
    set_time.argtypes, set_time.restype = [ctypes.c_void_p, ctypes.c_double], ctypes.c_int
    set_x = getattr(lib, f"{p}SetContinuousStates")
    set_x.argtypes, set_x.restype = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t], ctypes.c_int
    x = (ctypes.c_double * nx)()
    assert set_time(s.component, 0.1) == 3
    assert set_x(s.component, x, nx) == 3   # (also refused in the error state the first error left)
    s.reset()
    init(version, s)
    s.terminate()
    with pytest.raises(Exception):          # doStep after terminate
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=DT)
    s.freeInstance()


# --------------------------------------------------------- names, sources


def test_hostile_names_build_and_validate(tmp_path):
    s = control.ss([[-1.0, 2.0], [-2.0, -1.0]], [[1.0], [0.0]], [[1.0, 0.0]], [[0.0]],
                   inputs=['in"put<&>'], outputs=["out'put\\"], states=["x 0", "x\t1"])
    name = 'a"; system("x'
    for v in VERSIONS:
        p = export_fmu(s, tmp_path / f"evil{v[0]}.fmu", v, model_name=name, step=1e-2,
                       description='</description> "quoted" & \x01 control')
        assert validate_fmu(str(p)) == []
        md = read_model_description(str(p))
        assert md.modelName == name
        assert re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", md.coSimulation.modelIdentifier)
        res = simulate_fmu(str(p), stop_time=0.1, output_interval=1e-2,
                           start_values={"'x 0'": 1.0})
        y = zoh_march(s, np.zeros((1, 11)), 1e-2, [1.0, 0.0])
        assert rel_err(res[md.outputs[0].variable.name], y[0]) < 1e-12


def test_signal_name_overrides(tmp_path, system):
    # python-control forbids '.', FMI structured names use it: the lead maps names explicitly.
    s = control.ss(system.A[:4, :4], system.B[:4, :1], system.C[:1, :4], system.D[:1, :1])
    p = export_fmu(s, tmp_path / "names.fmu", "2.0", input_names=["force.h[0]"], output_names=["blade[0].h"],
                   state_names=["blade[0].q[0]", "blade[0].q[1]", "blade[1].q[0]", "blade[1].q[1]"],
                   units={"force.h[0]": "N", "blade[0].h": "m"}, step=1e-3)
    assert validate_fmu(str(p)) == []
    by = {v.name: v for v in read_model_description(str(p)).modelVariables}
    assert by["force.h[0]"].unit == "N" and by["blade[0].h"].unit == "m" and "der(blade[1].q[0])" in by


@pytest.mark.parametrize("version", VERSIONS)
def test_source_fmu_rebuilds_with_fmpy(tmp_path, version):
    pytest.importorskip("cmake")
    from fmpy.build import build_platform_binary
    s = oscillator_bank(3, 2, 2, 2, seed=4)
    p = export_fmu(s, tmp_path / f"src{version[0]}.fmu", version, compile=False, step=1e-3)
    with zipfile.ZipFile(p) as zf:
        assert not [n for n in zf.namelist() if n.startswith("binaries/")]
        zf.extractall(tmp_path / "u")
    (tmp_path / "build").mkdir()
    build_platform_binary(tmp_path / "u", build_dir=tmp_path / "build", all_warnings=True)
    assert lib_path(version, tmp_path / "u").is_file()
    u = grid_input(2, 101)
    md = read_model_description(str(tmp_path / "u"))
    res = simulate_fmu(str(tmp_path / "u"), stop_time=0.1, output_interval=1e-3,
                       input=input_signal(md, np.arange(101) * 1e-3, u), output=outputs_of(md))
    y = np.array([res[o] for o in outputs_of(md)])
    assert rel_err(y, zoh_march(s, u, 1e-3, fmpy_convention=True)) < RTOL_CS


def test_large_block_system_is_stored_sparse(tmp_path):
    # 600 states in 300 independent 2x2 blocks: CSR resources, per-block ZOH in C.
    s = oscillator_bank(250, 100, 4, 6, coupling=0.0, seed=2)
    p = export_fmu(s, tmp_path / "big.fmu", "3.0", step=1e-3)
    with zipfile.ZipFile(p) as zf:
        size = zf.getinfo("resources/model.bin").file_size
        assert not any(n.endswith(".h") and zf.getinfo(n).file_size > 200_000 for n in zf.namelist())
    assert size < 0.1 * 8 * s.nstates ** 2            # far below one dense A
    data = read_model_data(p)
    assert np.array_equal(data["A"], s.A) and np.array_equal(data["D"], s.D)
    u = grid_input(4, 51)
    md = read_model_description(str(p))
    res = simulate_fmu(str(p), stop_time=0.05, output_interval=1e-3,
                       input=input_signal(md, np.arange(51) * 1e-3, u), output=outputs_of(md))
    y = np.array([res[o] for o in outputs_of(md)])
    assert rel_err(y, zoh_march(s, u, 1e-3, fmpy_convention=True)) < RTOL_CS


# ------------------------------------------------------------- parametric


def rotor_like(seed=3, mass=False):
    """A(U, ρ) = A0 + ρU² A1 + ρU A2 + U A3, B = B0 + ρU² B1, C = C0, D = ρ D1 (8 states),
    with ``mass``: E(ρ) = I + ρ E1 (apparent mass coupling the velocity rows)."""
    rng = np.random.default_rng(seed)
    n, m, p = 8, 2, 3
    a0 = np.zeros((n, n))
    for i in range(n // 2):
        w = 2 * np.pi * (10 + i)
        a0[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0, 1], [-w * w, -0.02 * w]]
    a1 = np.zeros((n, n)); a1[1::2, 0::2] = 1e-3 * rng.standard_normal((n // 2, n // 2))
    a2 = np.zeros((n, n)); a2[1::2, 1::2] = -1e-3 * np.abs(rng.standard_normal((n // 2, n // 2)))
    a3 = np.zeros((n, n)); a3[1::2, 1::2] = -1e-3 * np.eye(n // 2)
    b0 = np.zeros((n, m)); b0[1::2] = rng.standard_normal((n // 2, m))
    b1 = np.zeros((n, m)); b1[1::2] = 1e-4 * rng.standard_normal((n // 2, m))
    c0 = rng.standard_normal((p, n))
    d1 = np.zeros((p, m)); d1[0, 1] = 0.1
    extra = []
    if mass:
        e1 = np.zeros((n, n))
        g = 0.05 * rng.standard_normal((n // 2, n // 2))
        e1[1::2, 1::2] = g @ g.T
        extra = [("E", np.eye(n), {}), ("E", e1, {"flow.density": 1})]
    par = ParametricSystem(
        terms=extra + [("A", a0, {}), ("A", a1, {"flow.density": 1, "flow.velocity": 2}),
               ("A", a2, {"flow.density": 1, "flow.velocity": 1}), ("A", a3, {"flow.velocity": 1}),
               ("B", b0, {}), ("B", b1, {"flow.density": 1, "flow.velocity": 2}),
               ("C", c0, {}), ("D", d1, {"flow.density": 1})],
        parameters={"flow.velocity": 100.0, "flow.density": 1.2},
        units={"flow.velocity": "m/s", "flow.density": "kg/m3"})
    like = control.ss(np.zeros((n, n)), np.zeros((n, m)), np.zeros((p, n)), np.zeros((p, m)))
    return par.system(like), par


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("mass", [False, True], ids=["E=I", "E(rho)"])
def test_parametric_fmu_matches_python_rebuild(tmp_path, version, mass):
    # the C code assembles A(U, ρ) … (and solves E(ρ)⁻¹A, E⁻¹B) at initialisation and recomputes Φ, Γ
    s0, par = rotor_like(mass=mass)
    p = export_fmu(s0, tmp_path / f"par{version[0]}.fmu", version, parametric=par, step=1e-3)
    assert validate_fmu(str(p)) == []
    md = read_model_description(str(p))
    by = {v.name: v for v in md.modelVariables}
    assert by["flow.velocity"].variability == "fixed" and by["flow.density"].unit == "kg/m3"
    values = {"flow.velocity": 80.0, "flow.density": 0.9}
    s1 = par.system(s0, values)
    nt = 301
    u = grid_input(2, nt, seed=8)
    res = simulate_fmu(str(p), stop_time=0.3, output_interval=1e-3, start_values=values,
                       input=input_signal(md, np.arange(nt) * 1e-3, u), output=outputs_of(md))
    y = np.array([res[o] for o in outputs_of(md)])
    yref1 = zoh_march(s1, u, 1e-3, fmpy_convention=True)
    yref0 = zoh_march(s0, u, 1e-3, fmpy_convention=True)
    err = rel_err(y, yref1)
    print(f"FMI {version} parametric ({'E(rho)' if mass else 'E=I'}, U=80, rho=0.9) vs python rebuild: {err:.2e}")
    assert err < RTOL_CS
    assert rel_err(y, yref0) > 1e-3                # the parameters really changed the model
    # the Jacobian after the parameter change is the rebuilt matrices
    unzip(p, tmp_path / f"pu{version[0]}")
    md, s = slave(version, tmp_path / f"pu{version[0]}")
    instantiate(version, s)
    put(version, s, vr_of(md, list(values)), list(values.values()))
    init(version, s)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    x_vr = [vr[n] for n in s0.state_labels]
    dx_vr = [vr[f"der({n})"] for n in s0.state_labels]
    for j in range(s0.nstates):
        seed = [0.0] * s0.nstates
        seed[j] = 1.0
        col = s.getDirectionalDerivative(dx_vr, x_vr, seed) if version == "2.0" else \
            s.getDirectionalDerivative(dx_vr, x_vr, seed, len(dx_vr))
        # exact look-up for E = I; with E(ρ) both sides solve E⁻¹A by LU (rounding ~1e-15)
        np.testing.assert_allclose(col, s1.A[:, j], rtol=1e-13, atol=1e-13 * np.abs(s1.A).max())
    s.terminate()
    s.freeInstance()


def test_parametric_must_match_system():
    s0, par = rotor_like()
    bad = control.ss(s0.A * 1.01, s0.B, s0.C, s0.D)
    with pytest.raises(FMUError, match="differs"):
        export_fmu(bad, "/nonexistent/x.fmu", parametric=par, compile=False)


# ------------------------------------------------------------ crosscheck


def test_crosscheck_files(fmus, system, tmp_path):
    paths = write_crosscheck_files(fmus["2.0"], tmp_path, stop_time=0.2)
    assert {k: v.name.split("_")[-1] for k, v in paths.items()} == {"in": "in.csv", "ref": "ref.csv",
                                                                     "opt": "ref.opt"}
    opt = dict(line.split(", ") for line in paths["opt"].read_text().splitlines())
    assert float(opt["StepSize"]) == STEP and float(opt["StopTime"]) == 0.2
    uin = np.genfromtxt(paths["in"], delimiter=",", names=True, deletechars="")
    ref = np.genfromtxt(paths["ref"], delimiter=",", names=True, deletechars="")
    assert uin.dtype.names[1:] == tuple(system.input_labels)
    assert ref.dtype.names[1:] == tuple(system.output_labels)
    res = simulate_fmu(str(fmus["2.0"]), stop_time=0.2, output_interval=STEP, input=uin,
                       output=list(system.output_labels))
    for o in system.output_labels:
        assert rel_err(res[o], ref[o]) < RTOL_CS


# --------------------------------------------------------------- errors


def test_export_errors(tmp_path, system):
    with pytest.raises(FMUError):
        export_fmu(control.ss(system.A, system.B, system.C, system.D, dt=0.1), tmp_path / "d.fmu")
    with pytest.raises(FMUError):
        export_fmu(system, tmp_path / "v.fmu", "1.0")
    with pytest.raises(FMUError, match="step"):
        export_fmu(system, tmp_path / "s.fmu", step=-1.0, compile=False)
    with pytest.raises(FMUError, match="duplicate"):
        export_fmu(control.ss(-1.0, 1.0, 1.0, 0.0), tmp_path / "n.fmu", input_names=["q"], state_names=["q"],
                   compile=False)
    with pytest.raises(FMUError, match="compil"):
        export_fmu(control.ss(-1.0, 1.0, 1.0, 0.0), tmp_path / "c.fmu", cc="false")
    err = FMUError("x")
    assert isinstance(err, CascadeSimError) and isinstance(err, RuntimeError)


# --------------------------------------------------------------- valgrind

HARNESS = r'''
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...) {
    (void)e; (void)n; (void)s; (void)c; (void)m;
}
#define SYM(T, f) T *f; *(void **)(&f) = dlsym(h, #f); if (!f) { fprintf(stderr, "missing %s\n", #f); return 2; }
int main(int argc, char **argv) {
    void *h = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    int cycles = atoi(argv[4]), i, k;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    if (argc != 5) return 2;
    if (!h) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    {
    SYM(fmi2InstantiateTYPE, fmi2Instantiate) SYM(fmi2FreeInstanceTYPE, fmi2FreeInstance)
    SYM(fmi2SetupExperimentTYPE, fmi2SetupExperiment) SYM(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode)
    SYM(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode) SYM(fmi2DoStepTYPE, fmi2DoStep)
    SYM(fmi2GetFMUstateTYPE, fmi2GetFMUstate) SYM(fmi2SetFMUstateTYPE, fmi2SetFMUstate)
    SYM(fmi2FreeFMUstateTYPE, fmi2FreeFMUstate) SYM(fmi2SerializedFMUstateSizeTYPE, fmi2SerializedFMUstateSize)
    SYM(fmi2SerializeFMUstateTYPE, fmi2SerializeFMUstate) SYM(fmi2DeSerializeFMUstateTYPE, fmi2DeSerializeFMUstate)
    SYM(fmi2TerminateTYPE, fmi2Terminate) SYM(fmi2GetRealTYPE, fmi2GetReal) SYM(fmi2ResetTYPE, fmi2Reset)
    for (i = 0; i < cycles; i++) {
        int full = (i % 50) == 0;
        fmi2Component c = fmi2Instantiate("v", i % 2 ? fmi2ModelExchange : fmi2CoSimulation, argv[2], argv[3], &cb, 0, 0);
        fmi2Component bad = fmi2Instantiate("bad", fmi2CoSimulation, "{wrong}", argv[3], &cb, 0, 0);
        if (!c || bad) return 3;
        if (full && i % 2 == 0) {
            fmi2FMUstate st = NULL, st2 = NULL; size_t n = 0; char *buf; fmi2Real y; fmi2ValueReference vr = 1;
            if (fmi2DoStep(c, 0.0, 1e-3, 1) != fmi2Error) return 4;   /* before init: the error state */
            if (fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) != fmi2Error) return 8;
            if (fmi2Reset(c) != fmi2OK) return 9;
            fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
            fmi2EnterInitializationMode(c);
            if (fmi2ExitInitializationMode(c) != fmi2OK) return 5;
            for (k = 0; k < 10; k++) if (fmi2DoStep(c, k * 1e-3, 1e-3, 1) != fmi2OK) return 6;
            if (fmi2DoStep(c, 1e-2, 3.7e-4, 1) != fmi2OK) return 7;   /* remainder path */
            fmi2GetReal(c, &vr, 1, &y);
            fmi2GetFMUstate(c, &st);
            fmi2SerializedFMUstateSize(c, st, &n);
            buf = (char *)malloc(n);
            fmi2SerializeFMUstate(c, st, buf, n);
            fmi2DeSerializeFMUstate(c, buf, n, &st2);
            fmi2SetFMUstate(c, st2);
            free(buf);
            fmi2FreeFMUstate(c, &st);
            fmi2FreeFMUstate(c, &st2);
            fmi2Terminate(c);
        }
        fmi2FreeInstance(c);
    }
    }
    dlclose(h);
    return 0;
}
'''


HARNESS3 = r'''
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"
static void logger(fmi3InstanceEnvironment e, fmi3Status s, fmi3String c, fmi3String m) {
    (void)e; (void)s; (void)c; (void)m;
}
#define SYM(T, f) T *f; *(void **)(&f) = dlsym(h, #f); if (!f) { fprintf(stderr, "missing %s\n", #f); return 2; }
int main(int argc, char **argv) {
    void *h = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    int cycles = atoi(argv[4]), i, k;
    fmi3Boolean b; fmi3Float64 last;
    if (argc != 5) return 2;
    if (!h) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    {
    SYM(fmi3InstantiateCoSimulationTYPE, fmi3InstantiateCoSimulation)
    SYM(fmi3InstantiateModelExchangeTYPE, fmi3InstantiateModelExchange) SYM(fmi3FreeInstanceTYPE, fmi3FreeInstance)
    SYM(fmi3EnterInitializationModeTYPE, fmi3EnterInitializationMode)
    SYM(fmi3ExitInitializationModeTYPE, fmi3ExitInitializationMode) SYM(fmi3DoStepTYPE, fmi3DoStep)
    SYM(fmi3GetFMUStateTYPE, fmi3GetFMUState) SYM(fmi3SetFMUStateTYPE, fmi3SetFMUState)
    SYM(fmi3FreeFMUStateTYPE, fmi3FreeFMUState) SYM(fmi3SerializedFMUStateSizeTYPE, fmi3SerializedFMUStateSize)
    SYM(fmi3SerializeFMUStateTYPE, fmi3SerializeFMUState) SYM(fmi3DeserializeFMUStateTYPE, fmi3DeserializeFMUState)
    SYM(fmi3TerminateTYPE, fmi3Terminate) SYM(fmi3GetFloat64TYPE, fmi3GetFloat64) SYM(fmi3ResetTYPE, fmi3Reset)
    for (i = 0; i < cycles; i++) {
        int full = (i % 50) == 0;
        fmi3Instance c = i % 2 ? fmi3InstantiateModelExchange("v", argv[2], argv[3], 0, 0, NULL, logger)
                               : fmi3InstantiateCoSimulation("v", argv[2], argv[3], 0, 0, 0, 0, NULL, 0, NULL, logger, NULL);
        fmi3Instance bad = fmi3InstantiateCoSimulation("bad", "{wrong}", argv[3], 0, 0, 0, 0, NULL, 0, NULL, logger, NULL);
        if (!c || bad) return 3;
        if (full && i % 2 == 0) {
            fmi3FMUState st = NULL, st2 = NULL; size_t n = 0; fmi3Byte *buf; fmi3Float64 y; fmi3ValueReference vr = 1;
            if (fmi3DoStep(c, 0.0, 1e-3, 1, &b, &b, &b, &last) != fmi3Error) return 4;   /* before init: the error state */
            if (fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0) != fmi3Error) return 8;
            if (fmi3Reset(c) != fmi3OK) return 9;
            fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0);
            if (fmi3ExitInitializationMode(c) != fmi3OK) return 5;
            for (k = 0; k < 10; k++) if (fmi3DoStep(c, k * 1e-3, 1e-3, 1, &b, &b, &b, &last) != fmi3OK) return 6;
            if (fmi3DoStep(c, 1e-2, 3.7e-4, 1, &b, &b, &b, &last) != fmi3OK) return 7;   /* remainder path */
            fmi3GetFloat64(c, &vr, 1, &y, 1);
            fmi3GetFMUState(c, &st);
            fmi3SerializedFMUStateSize(c, st, &n);
            buf = (fmi3Byte *)malloc(n);
            fmi3SerializeFMUState(c, st, buf, n);
            fmi3DeserializeFMUState(c, buf, n, &st2);
            fmi3SetFMUState(c, st2);
            free(buf);
            fmi3FreeFMUState(c, &st);
            fmi3FreeFMUState(c, &st2);
            fmi3Terminate(c);
        }
        fmi3FreeInstance(c);
    }
    }
    dlclose(h);
    return 0;
}
'''


@pytest.mark.parametrize("version, model", [("2.0", "bank"), ("3.0", "bank"), ("2.0", "mass")])
def test_valgrind_instantiate_free_cycles(unzipped, tmp_path, version, model):
    # 1000 instantiate/free cycles (CS and ME alternating, plus a rejected wrong-token
    # instantiation each cycle; every 50th cycle initialises, steps (incl. a remainder step)
    # and round-trips a serialized FMU state): no leaks, no invalid accesses.
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind not installed")
    if model == "bank":
        d = unzipped[version]
    else:   # parametric with a mass matrix E(ρ): exercises assembly and the E⁻¹ solve in C
        s0, par = rotor_like(mass=True)
        p = export_fmu(s0, tmp_path / "mass.fmu", version, parametric=par, step=1e-3)
        d = unzip(p, tmp_path / "mass")
    md = read_model_description(str(d))
    (tmp_path / "harness.c").write_text(HARNESS if version == "2.0" else HARNESS3)
    exe = tmp_path / "harness"
    subprocess.run([CC, "-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-I", str(d / "sources"),
                    "-o", str(exe), str(tmp_path / "harness.c"), "-ldl"], check=True)
    uri = (d / "resources").as_uri() if version == "2.0" else str(d / "resources") + os.sep
    res = subprocess.run([valgrind, "--leak-check=full", "--show-leak-kinds=definite,indirect",
                          "--errors-for-leak-kinds=definite,indirect", "--error-exitcode=99",
                          str(exe), str(lib_path(version, d)), md.guid, uri, "1000"],
                         capture_output=True, text=True, timeout=300)
    print(f"valgrind FMI {version} {model}:", *[ln for ln in res.stderr.splitlines() if "lost" in ln or "SUMMARY" in ln
                                            or "freed" in ln or "heap usage" in ln], sep="\n")
    assert res.returncode == 0, res.stderr[-3000:]
    assert re.search(r"definitely lost: 0 bytes|no leaks are possible", res.stderr)
    assert "ERROR SUMMARY: 0 errors" in res.stderr


# ------------------------------------------------- output derivative (G)


def rotor_like_g(seed=4):
    """:func:`rotor_like` with E(ρ) and an output-derivative term y += ρ G1 ẋ (an apparent-mass
    force reading the accelerations): C_eff = C + G E⁻¹A, D_eff = D + G E⁻¹B."""
    _, par = rotor_like(seed=seed, mass=True)
    rng = np.random.default_rng(seed + 10)
    n, p = 8, 3
    g1 = np.zeros((p, n))
    g1[1:, 1::2] = rng.standard_normal((2, n // 2))   # outputs 1, 2 read the velocity derivatives
    par = ParametricSystem(terms=list(par.terms) + [("G", g1, {"flow.density": 1})], parameters=par.parameters,
                           units=par.units)
    like = control.ss(np.zeros((n, n)), np.zeros((n, 2)), np.zeros((p, n)), np.zeros((p, 2)))
    return par.system(like), par, g1


def test_output_derivative_python_side():
    s0, par, g1 = rotor_like_g()
    vals = {"flow.velocity": 70.0, "flow.density": 1.7}
    s1 = par.system(s0, vals)
    # the descriptor form, assembled by hand
    terms = {k: sum(t.coefficient({**par.parameters, **vals}) * np.asarray(t.value) for t in par.terms
                    if t.matrix == k) for k in "ABCDEG"}
    ea, eb = la.solve(terms["E"], terms["A"]), la.solve(terms["E"], terms["B"])
    np.testing.assert_allclose(s1.A, ea, rtol=0, atol=1e-14 * np.abs(ea).max())
    np.testing.assert_allclose(s1.C, terms["C"] + terms["G"] @ ea, rtol=0, atol=1e-13 * np.abs(s1.C).max())
    np.testing.assert_allclose(s1.D, terms["D"] + terms["G"] @ eb, rtol=0, atol=1e-13 * np.abs(s1.D).max())
    assert par.has_output_derivative and np.abs(s1.D[1:]).max() > 0   # G E⁻¹B brings feedthrough
    with pytest.raises(FMUError, match="G has shape"):
        ParametricSystem(terms=[t for t in par.terms if t.matrix != "G"] + [("G", np.ones((2, 8)), {})],
                         parameters=par.parameters).matrices()


@pytest.mark.parametrize("version", VERSIONS)
def test_output_derivative_fmu_matches_python_rebuild(tmp_path, version):
    # C assembles C_eff = C + G E⁻¹A, D_eff = D + G E⁻¹B after the parameters are set
    s0, par, _ = rotor_like_g()
    p = export_fmu(s0, tmp_path / f"g{version[0]}.fmu", version, parametric=par, step=1e-3)
    assert validate_fmu(str(p)) == []
    data = read_model_data(p)
    for m in "ABCD":
        np.testing.assert_allclose(data[m], getattr(s0, m), rtol=0, atol=1e-13 * max(np.abs(getattr(s0, m)).max(), 1))
    md = read_model_description(str(p))
    # ModelStructure from C_eff, D_eff: outputs 1, 2 now depend on the inputs (through G E⁻¹B)
    deps = [o.dependencies for o in md.outputs]
    in_vr = set(vr_of(md, causality="input"))
    assert not any(d.valueReference in in_vr for d in deps[0]) or s0.D[0].any()
    assert all(any(d.valueReference in in_vr for d in deps[i]) for i in (1, 2))
    values = {"flow.velocity": 80.0, "flow.density": 0.9}
    s1 = par.system(s0, values)
    nt = 301
    u = grid_input(2, nt, seed=9)
    res = simulate_fmu(str(p), stop_time=0.3, output_interval=1e-3, start_values=values,
                       input=input_signal(md, np.arange(nt) * 1e-3, u), output=outputs_of(md))
    y = np.array([res[o] for o in outputs_of(md)])
    err = rel_err(y, zoh_march(s1, u, 1e-3, fmpy_convention=True))
    print(f"FMI {version} parametric with G (U=80, rho=0.9) vs python rebuild: {err:.2e}")
    assert err < RTOL_CS
    # the output Jacobians after the parameter change are C_eff, D_eff (LU rounding ~1e-15)
    unzip(p, tmp_path / f"gu{version[0]}")
    md, s = slave(version, tmp_path / f"gu{version[0]}")
    instantiate(version, s)
    put(version, s, vr_of(md, list(values)), list(values.values()))
    init(version, s)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    y_vr = [vr[n] for n in s0.output_labels]
    for known, mat in (([vr[n] for n in s0.state_labels], s1.C), ([vr[n] for n in s0.input_labels], s1.D)):
        for j in range(len(known)):
            seed = [0.0] * len(known)
            seed[j] = 1.0
            col = s.getDirectionalDerivative(y_vr, known, seed) if version == "2.0" else \
                s.getDirectionalDerivative(y_vr, known, seed, len(y_vr))
            np.testing.assert_allclose(col, mat[:, j], rtol=1e-12, atol=1e-12 * np.abs(mat).max())
    s.terminate()
    s.freeInstance()
