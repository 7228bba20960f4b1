"""Tests of cascade_sim.fmu.rotor: the rotor model as a parametric FMU in (U, ρ).

Reference: the in-process model, ``rotor_statespace(rotor.with_flow(U, ρ), fit)``
marched by ``cascade_sim.march.march(..., hold="zoh")``.

Tolerances:
- parametric rebuild vs rotor_statespace, 1e-12 relative per matrix: the same
  pieces, the monomials factored out analytically (divided at the default flow
  and multiplied back), and E⁻¹ applied by LU instead of an explicit inverse;
  measured ≲ 5e-16.
- co-simulation vs ZOH march (well-scaled fit, see FIT), 1e-8 relative (per
  signal kind, to its max over the blades): both are the exact zero-order hold of
  the same matrices (the FMU's matrices equal the python ones to 5e-16, checked
  through the directional derivatives), computed by different exponentials (C
  Padé-13 over 2000 steps of Δ = 0.25 ms; SciPy/modal over 500 of 1 ms).  The
  rotor's A is far from normal (‖A‖₁ ~ 1e6 in SI against max|λ| ~ 1e3,
  eigenvector condition ~4e3), so even the Python references (expm of the
  whole augmented matrix at 1 ms vs at 0.25 ms, the modal march) spread by
  2-6e-10; the FMU's dense Φ, Γ were within 1e-10 at the default flow and 2.3e-9
  at U = 45 m/s, ρ = 0.9 (its modal form, used since, within 1.9e-13 and 3.9e-13: the
  same basis as the march's); a bound of 2000·1e-16·‖AΔ‖₁·cond(V) ~ 1e-7.  1e-8 checks
  the model (a wrong monomial gives > 1e-2) while allowing the exponential's
  conditioning.
- model exchange with CVode (rtol 1e-10, fmpy's atol = rtol·nominal): the
  integrator's global error on a step response over 0.5 s (20-50 periods of the
  blade modes); it scales like rtol^0.87 (measured 3e-2, 8.7e-4, 1.6e-5 at rtol
  1e-8, 1e-10, 1e-12 for a step too small for the nominals, 4.7e-7 at 1e-10 for
  the step used, sized to the nominals); bound 5e-6.
"""

from __future__ import annotations

import shutil
import sys

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402
from conftest import validate_fmu  # noqa: E402  (fmpy's, names parsed once a session)

from cascade_sim.aero import make_source  # noqa: E402
from cascade_sim.config import model_from_dict  # noqa: E402
from cascade_sim.fmu import read_model_data  # noqa: E402
from cascade_sim.api.run import export_fmu  # noqa: E402
from cascade_sim.fmu.rotor import STATE_PREFIX, export_rotor_fmu, rotor_parametric  # noqa: E402
from cascade_sim.march import march  # noqa: E402
from cascade_sim.rotor import Rotor  # noqa: E402
from cascade_sim.statespace import fit_rotor_aero, rotor_statespace  # noqa: E402

from conftest import base_dict, unzip  # noqa: E402

CC = shutil.which("cc") or shutil.which("gcc")
pytestmark = pytest.mark.skipif(CC is None or not sys.platform.startswith("linux"),
                                reason="needs a C compiler on Linux")

VERSIONS = ["2.0", "3.0"]
DT = 1e-3            # communication step
STEP = DT / 4        # the FMU's ZOH step
NT = 501             # 0.5 s
RTOL_CS = 1e-8       # see the module docstring
NEW_FLOW = {"flow.velocity": 45.0, "flow.density": 0.9}
# The gust fit's default grid (to 4·k_max = 8) is poor for this wide-chord test blade (rms 0.34,
# lag amplitudes ~1e6 that nearly cancel, ‖A‖₁ ~ 1e9 against max|λ| ~ 5e3): the exponentials of
# such an A differ by ~1e-5 between any two algorithms.  Fitted to k = 4 the gust is accurate
# (rms 1e-4) and A well scaled (‖A‖₁ ~ 1e6, max|λ| ~ 1e3).
FIT = {"lags": 4, "gust_k_max": 4.0}


def cascade_model(dofs=("bending", "torsion"), n=5):
    d = base_dict(dofs=dofs, n=n)
    d["aero"] = {"model": "flat_plate_cascade", "gap_chord": 1.0, "stagger": 30.0}
    d["mistuning"] = {"stiffness": [0.01, -0.02, 0.015, 0.0, -0.01][:n]}
    return model_from_dict(d)


@pytest.fixture(scope="module", params=[("bending", "torsion"), ("torsion",)], ids=["2dof", "torsion"])
def setup(request):
    model = cascade_model(request.param)
    rotor = Rotor.from_model(model)
    fit = fit_rotor_aero(rotor, make_source(model), **FIT)
    return model, rotor, fit


@pytest.fixture(scope="module")
def rotor2():
    model = cascade_model()
    rotor = Rotor.from_model(model)
    fit = fit_rotor_aero(rotor, make_source(model), **FIT)
    return model, rotor, fit


@pytest.fixture(scope="module")
def fmus(rotor2, tmp_path_factory):
    model, _, fit = rotor2
    d = tmp_path_factory.mktemp("rotorfmu")
    out = {}
    for v in VERSIONS:
        p = export_rotor_fmu(model, d / f"rotor{v[0]}.fmu", v, step=STEP, fit=fit)
        u = unzip(p, d / f"u{v[0]}")
        out[v] = (p, u)
    return out


def rel_err_per_kind(y, yref, labels):
    """Max over signal kinds (blade_h, blade_alpha_dot, lift, ...) of max|y - y_ref| / max|y_ref|
    over all blades of that kind (an unforced blade's tiny response is judged on the kind's scale)."""
    kinds = np.array([lab.split("[")[0] for lab in labels])
    worst = 0.0
    for k in np.unique(kinds):
        rows = kinds == k
        scale = np.abs(yref[rows]).max()
        if scale > 0:
            worst = max(worst, float(np.abs(y[rows] - yref[rows]).max() / scale))
    return worst


def grid_input(nu, nt, seed=5, hold=7):
    """Piecewise-constant input on the communication grid (random levels held ``hold`` samples)."""
    rng = np.random.default_rng(seed)
    return np.repeat(rng.uniform(-1, 1, (nu, nt // hold + 1)), hold, axis=1)[:, :nt]


def cosim(version, unzipdir, u, dt, params=None):
    """A plain master: set u_k, read y_k = C x_k + D u_k, doStep(t_k, dt)."""
    md = read_model_description(str(unzipdir))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ins = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    cls = FMU2Slave if version == "2.0" else FMU3Slave
    s = cls(guid=md.guid, unzipDirectory=str(unzipdir), modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="rotor")
    s.instantiate()
    setr = s.setReal if version == "2.0" else s.setFloat64
    getr = s.getReal if version == "2.0" else s.getFloat64
    if params:
        setr([vr[k] for k in params], list(params.values()))
    if version == "2.0":
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
    else:
        s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    y = np.empty((len(outs), u.shape[1]))
    for k in range(u.shape[1]):
        setr(ins, list(u[:, k]))
        y[:, k] = getr(outs)
        s.doStep(k * dt, dt)
    s.terminate()
    s.freeInstance()
    return y


# ------------------------------------------------------------------ python side


def test_parametric_equals_rotor_statespace(setup):
    model, rotor, fit = setup
    s0 = rotor_statespace(rotor, fit)
    par = rotor_parametric(rotor, fit)
    assert par.units == {"flow.velocity": "m/s", "flow.density": "kg/m3"}
    assert par.has_mass_matrix and par.has_output_derivative
    for U, rho in [(60.0, 1.2), (35.0, 0.8), (110.0, 2.5), (20.0, 0.3)]:
        s1 = par.system(s0, {"flow.velocity": U, "flow.density": rho})
        ref = rotor_statespace(rotor.with_flow(U, rho), fit)
        for m in "ABCD":
            a, b = np.asarray(getattr(s1, m)), np.asarray(getattr(ref, m))
            err = np.abs(a - b).max() / np.abs(b).max()
            assert err < 1e-12, (m, U, rho, err)
    # the apparent mass really is in E and G: at ρ → 0 the lift loses its feedthrough
    s_vac = par.system(s0, {"flow.density": 1e-30})
    assert np.abs(s_vac.D[2 * rotor.size:]).max() < 1e-25


def test_aero_terms_are_stored_sparse(rotor2, fmus):
    # block-circulant aero couples the blades, but the lag dynamics and the structure are per blade:
    # the big A terms (structure, lag poles) go to CSR
    _, rotor, fit = rotor2
    data = read_model_data(fmus["2.0"][0])
    nnz = {}
    for letter, m, exps in data["terms"]:
        nnz.setdefault(letter, []).append(np.count_nonzero(m) / m.size)
    assert min(nnz["A"]) < 0.1 and "G" in nnz and "E" in nnz


# ------------------------------------------------------------------ FMU


@pytest.mark.parametrize("version", VERSIONS)
def test_validate_and_names(fmus, rotor2, version):
    p, _ = fmus[version]
    assert validate_fmu(str(p)) == []
    md = read_model_description(str(p))
    by = {v.name: v for v in md.modelVariables}
    assert by["flow.velocity"].unit == "m/s" and by["flow.density"].unit == "kg/m3"
    assert by["flow.velocity"].variability == "fixed"
    assert by["blade_h[0]"].causality == "output" and by["blade_h[0]"].unit == "m"
    assert by["blade_alpha_dot[4]"].unit == "rad/s" and by["moment[2]"].unit == "N.m/m"
    assert by["force_h[3]"].causality == "input" and by["force_h[3]"].unit == "N/m"
    assert by["gust_w[0]"].unit == "m/s" and by[f"{STATE_PREFIX}blade_h[0]"].causality == "local"
    assert all(v.description for v in md.modelVariables)
    assert float(md.defaultExperiment.stepSize) == STEP
    # lift depends on the inputs (apparent mass and gust feedthrough), blade_h does not
    in_vr = {v.valueReference for v in md.modelVariables if v.causality == "input"}
    deps = {o.variable.name: {d.valueReference for d in o.dependencies} for o in md.outputs}
    assert deps["lift[0]"] & in_vr and not deps["blade_h[0]"] & in_vr


@pytest.mark.parametrize("version", VERSIONS)
def test_cosimulation_equals_zoh_march(fmus, rotor2, version):
    _, rotor, fit = rotor2
    sys_ = rotor_statespace(rotor, fit)
    u = grid_input(sys_.ninputs, NT, seed=3)
    y = cosim(version, fmus[version][1], u, DT)
    ref = march(sys_, np.arange(NT) * DT, u, hold="zoh").outputs
    err = rel_err_per_kind(y, ref, sys_.output_labels)
    print(f"FMI {version} rotor co-simulation vs march(zoh): {err:.2e}")
    assert err < RTOL_CS


@pytest.mark.parametrize("version", VERSIONS)
def test_flow_parameters_before_initialisation(fmus, rotor2, version):
    _, rotor, fit = rotor2
    sys1 = rotor_statespace(rotor.with_flow(NEW_FLOW["flow.velocity"], NEW_FLOW["flow.density"]), fit)
    sys0 = rotor_statespace(rotor, fit)
    u = grid_input(sys1.ninputs, NT, seed=4)
    y = cosim(version, fmus[version][1], u, DT, params=NEW_FLOW)
    T = np.arange(NT) * DT
    err = rel_err_per_kind(y, march(sys1, T, u, hold="zoh").outputs, sys1.output_labels)
    print(f"FMI {version} rotor at U=45, rho=0.9 vs march of the rebuilt model: {err:.2e}")
    assert err < RTOL_CS
    assert rel_err_per_kind(y, march(sys0, T, u, hold="zoh").outputs, sys1.output_labels) > 1e-2


def test_model_exchange_step_response(fmus, rotor2):
    _, rotor, fit = rotor2
    sys_ = rotor_statespace(rotor, fit)
    p, _ = fmus["2.0"]
    md = read_model_description(str(p))
    names = [v.name for v in md.modelVariables if v.causality == "input"]
    outs = [v.name for v in md.modelVariables if v.causality == "output"]
    u0 = np.zeros(sys_.ninputs)
    # CVode's atol is rtol·nominal, the nominals the white-noise RMS of the states (h ~ 2e-3 m): a
    # step of this size gives responses of that order (a 1 N/m step would sit 1e4 below atol)
    u0[names.index("force_h[1]")] = 5e3
    u0[names.index("force_alpha[3]")] = 1.5e3
    start = {n: float(v) for n, v in zip(names, u0) if v}
    res = simulate_fmu(str(p), fmi_type="ModelExchange", stop_time=(NT - 1) * DT, output_interval=DT,
                       start_values=start, relative_tolerance=1e-10, output=outs)
    y = np.array([res[o] for o in outs])
    U = np.repeat(u0[:, None], NT, axis=1)
    ref = march(sys_, np.arange(NT) * DT, U, hold="zoh").outputs
    err = rel_err_per_kind(y[:, 1:], ref[:, 1:], sys_.output_labels)
    print(f"rotor model exchange (CVode, rtol 1e-10) vs exact step response: {err:.2e}")
    assert err < 5e-6


def test_export_fmu_summary_and_crosscheck(tmp_path, capsys):
    # a 3-blade torsion cascade written as a model TOML file
    mpath = tmp_path / "m.toml"
    d = base_dict(dofs=("torsion",), n=3)
    lines = []
    for table, vals in {**d, "aero": {"model": "flat_plate_cascade", "gap_chord": 1.0, "stagger": 30.0}}.items():
        lines.append(f"[{table}]")
        for k, v in vals.items():
            lines.append(f"{k} = {v!r}".replace("'", '"').replace("(", "[").replace(")", "]"))
    mpath.write_text("\n".join(lines) + "\n")
    # the API call behind `cascade-sim export-fmu` (the former fmu.rotor.run_export_fmu wrapper)
    p = export_fmu(mpath, tmp_path / "r.fmu", fmi="3.0", step=1e-4, crosscheck=True, verbose=True).path
    out = capsys.readouterr().out
    assert p.is_file() and "states" in out and "step 0.0001 s" in out and "KiB" in out
    assert validate_fmu(str(p)) == []
    ident = read_model_description(str(p)).coSimulation.modelIdentifier
    for suffix in ("_in.csv", "_ref.csv", "_ref.opt"):
        assert (tmp_path / f"{ident}{suffix}").is_file()
    assert read_model_data(p)["nu"] == 3 + 3          # force_alpha[0..2], gust_w[0..2]
