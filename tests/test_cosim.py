"""Tests of cascade_sim.cosim: a rub scenario with the rotor as an FMU (fmpy) and the
contact law in the master.

Reference: the in-process ``simulate(scenario)`` (exact linear part, first-order
hold and implicit contact force, contact onsets located inside the step) on a
step 16 times finer than the scenario's (its own error there is ~5e-5 relative,
it is 7e-4 at the scenario's 2e-5 s).

Convergence: explicit coupling with a zero-order hold of the contact force is a
first-order scheme (the force lags by H/2 on average): the error must fall by
~2 per halving of H.  Measured (blade_h, max over blades and time, relative to
its peak) on the 4-blade, 10 ms rub below::

    H (s)     error      ratio
    8e-5      3.00e-2
    4e-5      1.52e-2    1.97
    2e-5      7.50e-3    2.03
    1e-5      3.75e-3    2.00

so the observed order is 1.0; the test asks for every ratio in [1.6, 2.5]
(order 0.7-1.3) and 1.5e-2 at the default step.
"""

from __future__ import annotations

import shutil
import sys
import tomllib

import numpy as np
import pytest

pytest.importorskip("fmpy")

from cascade_sim.aero import make_source  # noqa: E402
from cascade_sim.config import model_from_dict  # noqa: E402
from cascade_sim.cosim import cosimulate, run_cosim  # noqa: E402
from cascade_sim.errors import ModelError  # noqa: E402
from cascade_sim.fmu.rotor import export_rotor_fmu  # noqa: E402
from cascade_sim.rotor import Rotor  # noqa: E402
from cascade_sim.scenario import scenario_from_dict  # noqa: E402
from cascade_sim.simulation import _fit, _gust_k_max, simulate  # noqa: E402

from conftest import MODELS, ROOT  # noqa: E402

CC = shutil.which("cc") or shutil.which("gcc")
pytestmark = pytest.mark.skipif(CC is None or not sys.platform.startswith("linux"),
                                reason="needs a C compiler on Linux")

DT = 2e-5          # the scenario's time step (as scenarios/casing_rub.toml)
REF_DT = DT / 16
DURATION = 0.01    # one revolution at 6000 rpm: every blade passes the incursion once


def rub_model():
    data = tomllib.loads((MODELS / "compressor24.toml").read_text())
    data["rotor"]["blades"] = 4
    return model_from_dict(data)


def rub_scenario(model, dt=DT, **scen):
    data = tomllib.loads((ROOT / "scenarios" / "casing_rub.toml").read_text())
    data["scenario"] = {"duration": DURATION, "time_step": dt, **scen}
    rub = data["disturbance"][0]
    rub["depth"], rub["depth_times"] = [0.0, 2.5e-4, 2.5e-4], [0.0, 0.004, DURATION]
    data["output"]["blades"] = [0, 2]  # the shipped scenario plots blades of a 24-blade rotor
    return scenario_from_dict(data, model=model)


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    model = rub_model()
    scen = rub_scenario(model)
    rotor = Rotor.from_model(model)
    fit = _fit(scen, rotor, make_source(model), _gust_k_max(scen, rotor))   # the fit simulate() makes
    fmu = export_rotor_fmu(model, tmp_path_factory.mktemp("cosim") / "rotor4.fmu", fit=fit)
    ref = simulate(rub_scenario(model, REF_DT))
    return model, scen, fmu, ref


def blade_h_error(res, ref):
    labels = [f"blade_h[{i}]" for i in range(4)]
    stride = int(round(res.info["dt"] / REF_DT))
    yr = np.array([ref.output(lab) for lab in labels])[:, ::stride]
    y = np.array([res.output(lab) for lab in labels])
    assert y.shape == yr.shape
    return float(np.abs(y - yr).max() / np.abs(yr).max())


def test_cosim_converges_first_order(setup):
    model, scen, fmu, ref = setup
    steps = [8e-5, 4e-5, 2e-5, 1e-5]
    errs = []
    for H in steps:
        res = cosimulate(scen, fmu, comm_step=H)
        errs.append(blade_h_error(res, ref))
        assert sum(e["kind"] == "contact onset" for e in res.events) >= 3   # every blade that reaches the bump
    ratios = [a / b for a, b in zip(errs, errs[1:])]
    print("cosim vs simulate (H, error):", [(h, f"{e:.3e}") for h, e in zip(steps, errs)],
          "ratios", [f"{r:.2f}" for r in ratios], "order", [f"{np.log2(r):.2f}" for r in ratios])
    assert all(1.6 < r < 2.5 for r in ratios)
    # first order at H = 2e-5 s: measured 7.5e-3 (3.0e-2 at 8e-5, halving with H); the bound
    # is twice that, so a lost order (the error would stay near 3e-2) or a doubled constant fails
    assert errs[2] < 1.5e-2


def test_run_cosim_writes_the_run_csv(setup, tmp_path):
    model, scen, fmu, ref = setup
    res = run_cosim(scen, fmu, out_dir=tmp_path, quiet=True)
    path = tmp_path / f"{scen.output['file']}_cosim.csv"
    assert res.info["csv"] == str(path)
    head = path.read_text().splitlines()[0].split(",")
    # the columns of `cascade-sim run` for this scenario
    want = ["time"] + simulate(scen).select(scen.output["signals"]).output_labels
    assert head == want
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert data.shape == (int(round(DURATION / DT)) + 1, len(want))
    assert np.abs(data[:, head.index("contact_normal[0]")]).max() > 0


def test_cosim_rejects_bad_steps_and_fmus(setup, tmp_path):
    model, scen, fmu, ref = setup
    with pytest.raises(ModelError, match="multiple"):
        cosimulate(scen, fmu, comm_step=3e-4)
    other = export_rotor_fmu(model_from_dict({**tomllib.loads((MODELS / "compressor24.toml").read_text()),
                                              "rotor": {"blades": 3}}), tmp_path / "r3.fmu")
    from cascade_sim.fmu import FMUError

    with pytest.raises(FMUError, match="not the rotor"):
        cosimulate(scen, other)


def test_recorded_outputs_are_those_of_the_full_run(setup):
    # record=globs reads q, q̇ (the contact law needs them) and the matching outputs only; the
    # values are the same computations as the full run's: equal to the last bit
    model, scen, fmu, ref = setup
    full = cosimulate(scen, fmu)
    part = cosimulate(scen, fmu, record=["lift[1]"])
    assert "lift[1]" in part.output_labels and "lift[0]" not in part.output_labels
    assert "blade_alpha_dot[3]" in part.output_labels and "moment[0]" not in part.output_labels
    for lab in ("lift[1]", "blade_h[2]", "blade_alpha_dot[3]", "contact_normal[0]"):
        assert np.array_equal(part.output(lab), full.output(lab)), lab
