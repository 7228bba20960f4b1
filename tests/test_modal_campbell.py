"""Rotor speed: Southwell stiffening, the Campbell diagram's crossings, the campbell command."""

import json
import subprocess
import sys

import numpy as np
import pytest

from cascade_sim.config import model_from_dict
from cascade_sim.errors import ModelError
from cascade_sim.rotor import Rotor
from cascade_sim.structure.speed import campbell, crossing_closed_form, southwell_frequencies

from conftest import ROOT, compressor_dict
from test_modal_statespace import _uniform_beam


def _beam_with_speed(S=(1.8, 6.0, 0.2)):
    d = _uniform_beam(n_blades=1, stations=6, modes=3)
    d["speed"] = {"southwell": list(S), "rpm": [0.0, 3000.0, 6000.0], "velocity": [20.0, 40.0, 60.0]}
    return model_from_dict(d)


def test_southwell_stiffening_of_a_modal_blade_is_exact():
    # Modal blade (K̂ diagonal): every in-vacuum frequency follows f² = f0² + S Ω² exactly.
    model = _beam_with_speed()
    rotor = Rotor.from_model(model)
    f0 = rotor.omega_dofs / (2 * np.pi)
    for rpm in (1000.0, 5000.0):
        f = np.sort(rotor.with_speed(rpm).blade_frequencies()[0]) * rotor.omega_ref / (2 * np.pi)
        np.testing.assert_allclose(np.sort(f), np.sort(southwell_frequencies(f0, rotor.southwell, rpm / 60)[0]),
                                   rtol=1e-12)


def test_campbell_crossings_equal_the_closed_form():
    # Crossings of Southwell-stiffened modes with engine order e: Ω_× = f0/sqrt(e² − S)
    # (rev/s).  Located by bisection to 1e-10: 1e-9 relative.  Every (mode, e) with a
    # closed-form crossing inside the speed range is found, and no other.
    model = _beam_with_speed()
    rotor = Rotor.from_model(model)
    f0 = rotor.omega_dofs / (2 * np.pi)
    rpm = np.linspace(0.0, 60.0 * f0.max() * 1.5, 301)
    eos = [1, 2, 3, 5, 8]
    data = campbell(rotor, rpm, eos)
    expect = {}
    for p, name in enumerate(rotor.dofs):
        for e in eos:
            om = crossing_closed_form(f0[p], rotor.southwell[p], e)
            if om is not None and 60 * om <= rpm[-1]:
                expect[(name, e)] = 60 * om
    got = {(c["mode"], c["engine_order"]): c["rpm"] for c in data["crossings"]}
    assert set(got) == set(expect) and len(expect) >= 5
    for key, r in expect.items():
        assert got[key] == pytest.approx(r, rel=1e-9), key
    # e² ≤ S: the mode stiffens at least as fast as the engine order line, no crossing
    assert crossing_closed_form(100.0, 4.0, 2) is None


def test_campbell_of_a_coupled_section_uses_its_coupled_frequencies():
    # The 2-DOF section (x_α ≠ 0): the diagram follows the eigenvalues of M̂⁻¹K̂(Ω); at each
    # crossing the coupled frequency equals e·Ω (its definition) to the bisection tolerance.
    d = compressor_dict(n=1, mist=False)
    d["speed"] = {"southwell": [4.0, 0.5]}
    rotor = Rotor.from_model(model_from_dict(d))
    data = campbell(rotor, np.linspace(0, 15000, 61), [2, 3, 4])
    assert data["crossings"]
    for c in data["crossings"]:
        f = rotor.with_speed(c["rpm"]).blade_frequencies()[0] * rotor.omega_ref / (2 * np.pi)
        assert np.min(np.abs(f - c["frequency_hz"])) < 1e-7 * c["frequency_hz"]


def test_speed_table_errors_name_the_key():
    d = _uniform_beam(n_blades=1, stations=4, modes=2)
    d["speed"] = {"southwell": [1.0, 2.0, 3.0]}
    with pytest.raises(ModelError, match=r"\[speed.southwell\].*3 values"):
        Rotor.from_model(model_from_dict(d))
    d["speed"] = {"southwell": 1.0, "rpm": [0.0, 100.0], "velocity": [10.0]}
    with pytest.raises(ModelError, match=r"\[speed.velocity\]"):
        model_from_dict(d)
    d["speed"] = {"southwell": 1.0, "rpm": [100.0, 50.0], "velocity": [10.0, 20.0]}
    with pytest.raises(ModelError, match=r"\[speed.rpm\]"):
        model_from_dict(d)


def test_campbell_command_writes_json_and_plot(tmp_path):
    cmd = [sys.executable, "-m", "cascade_sim.cli", "campbell", str(ROOT / "models" / "fan_blade_beam.toml"),
           "--speeds", "0:4200:50", "--engine-orders", "2,4,8", "--json", str(tmp_path / "c.json"),
           "--plot", str(tmp_path), "--quiet"]
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    data = json.loads((tmp_path / "c.json").read_text())
    assert data["engine_orders"] == [2, 4, 8] and data["crossings"]
    assert (tmp_path / "fan_blade_beam_campbell.png").is_file()
    bad = subprocess.run(cmd[:5] + ["--engine-orders", "1.5"], capture_output=True, text=True, cwd=ROOT)
    assert bad.returncode == 2 and "engine-orders" in bad.stderr
