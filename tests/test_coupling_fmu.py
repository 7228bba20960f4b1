"""FMU export of a structurally coupled rotor: the parametric system equals rotor_statespace,
the exported FMU co-simulates as the exact ZOH march (the same checks and tolerances as
tests/test_fmu_rotor.py for uncoupled rotors), and the valid-velocity range uses the
assembly's highest frequency (Rotor.assembly_frequencies)."""

import numpy as np
import pytest

pytest.importorskip("fmpy")

from cascade_sim.aero import make_source  # noqa: E402
from cascade_sim.config import model_from_dict  # noqa: E402
from cascade_sim.fmu.rotor import export_rotor_fmu, flow_ranges, rotor_parametric  # noqa: E402
from cascade_sim.march import march  # noqa: E402
from cascade_sim.rotor import Rotor  # noqa: E402
from cascade_sim.statespace import fit_rotor_aero, rotor_statespace  # noqa: E402

from conftest import base_dict, unzip  # noqa: E402
from test_fmu_rotor import DT, FIT, RTOL_CS, STEP, cosim, grid_input, rel_err_per_kind  # noqa: E402

NT = 201  # 0.2 s (test_fmu_rotor's 0.5 s; the coupling changes nothing in the FMU's stepping)


@pytest.fixture(scope="module")
def coupled():
    d = base_dict(n=5)
    d["aero"] = {"model": "flat_plate_cascade", "gap_chord": 1.0, "stagger": 30.0}
    d["mistuning"] = {"stiffness": [0.01, -0.02, 0.015, 0.0, -0.01]}
    # strong springs (per span; m = 37.7 kg/m, I_α = 2.36 kg·m): every family spreads by 10-30 %
    d["coupling"] = {"model": "springs", "stiffness": [4.0e5, 2.5e4], "loss_factor": 0.01}
    model = model_from_dict(d)
    rotor = Rotor.from_model(model)
    return model, rotor, fit_rotor_aero(rotor, make_source(model), **FIT)


def test_parametric_system_of_a_coupled_rotor(coupled):
    # 1e-12: the same matrices assembled twice (rounding)
    model, rotor, fit = coupled
    ref = rotor_statespace(rotor, fit)
    got = rotor_parametric(rotor, fit).system(ref, {"flow.velocity": rotor.velocity, "flow.density": rotor.density})
    for a, b in ((got.A, ref.A), (got.B, ref.B), (got.C, ref.C), (got.D, ref.D)):
        assert np.abs(np.asarray(a) - np.asarray(b)).max() <= 1e-12 * max(1.0, np.abs(np.asarray(b)).max())


def test_velocity_range_uses_the_assembly_frequency(coupled):
    _, rotor, fit = coupled
    rng = flow_ranges(rotor, fit)["flow.velocity"]
    w = rotor.assembly_frequencies().max() * rotor.omega_ref
    assert rng.min == pytest.approx(w * rotor.semi_chord / fit.k_max, rel=1e-12)
    assert rotor.assembly_frequencies().max() > 1.01 * rotor.blade_frequencies().max()


def test_coupled_fmu_cosimulates_as_the_zoh_march(coupled, tmp_path):
    model, rotor, fit = coupled
    p = export_rotor_fmu(model, tmp_path / "c.fmu", "2.0", step=STEP, fit=fit)
    u = grid_input(rotor_statespace(rotor, fit).ninputs, NT, seed=3)
    sys_ = rotor_statespace(rotor, fit)
    y = cosim("2.0", unzip(p, tmp_path / "u"), u, DT)
    ref = march(sys_, np.arange(NT) * DT, u, hold="zoh").outputs
    assert rel_err_per_kind(y, ref, sys_.output_labels) < RTOL_CS
