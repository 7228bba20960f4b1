"""[coupling] springs in model files: SI → nondimensional with the blade's scales, and bad input.

References (independent of coupling.nondimensional): the closed forms of a spring ring
computed by hand from the SI inputs, ω²(β) = ω_b² + 2k(1 − cos β)/m_gen with m_gen the
coordinate's SI generalised mass — for a section's torsion I_α = m r_α² b² (per span), for
its plunge m, for a beam blade's mode its modal mass m_R b_R² L_R (blade.py's scaling).
"""

import copy
import math

import numpy as np
import pytest

from cascade_sim.config import load_model, model_from_dict
from cascade_sim.errors import ModelError
from cascade_sim.rotor import Rotor

from conftest import MODELS, base_dict


def _freqs_hz(r: Rotor) -> np.ndarray:
    lam = np.linalg.eigvals(np.linalg.solve(r.mass_matrix(), r.stiffness_matrix(hysteretic=False)))
    return np.sort(np.sqrt(lam.real)) * r.omega_ref / (2 * math.pi)


def _betas(n):
    return 2 * np.pi * np.arange(n) / n


def test_torsion_spring_in_si_gives_the_ring_closed_form_in_hz():
    # 1e-12: both sides are the same closed form up to rounding (eigvals of an O(1) matrix).
    n, f_a, m, b, r_a, k_a = 11, 100.0, 3.0, 0.05, 0.5, 40.0  # k_a in N·m/rad per unit span
    d = base_dict(dofs=("torsion",), n=n, mass=m, semi_chord=b, radius_of_gyration=r_a, torsion_frequency=f_a)
    d["blade"].pop("mass_ratio")
    d["coupling"] = {"model": "springs", "stiffness": [k_a]}
    r = Rotor.from_model(model_from_dict(d))
    assert r.is_coupled
    I_a = m * r_a**2 * b**2
    ref = np.sqrt((2 * np.pi * f_a) ** 2 + 2 * k_a * (1 - np.cos(_betas(n))) / I_a) / (2 * np.pi)
    assert np.allclose(_freqs_hz(r), np.sort(ref), rtol=1e-12, atol=0)
    assert ref.max() > 1.05 * f_a  # the springs matter at this level (not a vacuous test)


def test_bending_and_torsion_springs_of_a_section_without_unbalance():
    # x_α = 0 decouples h and α, so each has its own ring closed form (1e-12: rounding).
    n, m, b = 8, 2.0, 0.1
    d = base_dict(n=n, mass=m, semi_chord=b, static_unbalance=0.0, bending_frequency=40.0, torsion_frequency=100.0)
    d["blade"].pop("mass_ratio")
    k_h, k_a = 5.0e4, 12.0  # N/m per span, N·m/rad per span
    d["coupling"] = {"model": "springs", "stiffness": [k_h, k_a], "loss_factor": 0.01}
    r = Rotor.from_model(model_from_dict(d))
    I_a = m * 0.5**2 * b**2
    c = 2 * (1 - np.cos(_betas(n)))
    ref = np.concatenate([np.sqrt((2 * np.pi * 40.0) ** 2 + c * k_h / m),
                          np.sqrt((2 * np.pi * 100.0) ** 2 + c * k_a / I_a)]) / (2 * np.pi)
    assert np.allclose(_freqs_hz(r), np.sort(ref), rtol=1e-12, atol=0)
    assert r.coupling.loss_factor == 0.01


def test_beam_blade_modal_springs():
    # A modal blade: k per unit modal amplitude against its modal mass m_R b_R² L_R (1e-10:
    # eigenvalues of a 4N×4N matrix whose entries span the modes' frequency ratio² ~ 50).
    m = load_model(MODELS / "fan_blade_beam.toml")
    r0 = Rotor.from_model(m)
    bl = r0.blade
    unit = bl.mass_per_span * bl.semi_chord**2 * bl.span
    k = [0.3 * unit * bl.omega[0] ** 2, 0.0, 0.1 * unit * bl.omega[2] ** 2, 0.0]
    d = {"coupling": {"model": "springs", "stiffness": k}}
    import dataclasses

    from cascade_sim.config_blade import parse_coupling

    spec = parse_coupling(d, m.blades, 4, "x.toml", None)
    r = Rotor.from_model(dataclasses.replace(m, coupling=spec))
    c = 2 * (1 - np.cos(_betas(m.blades)))
    ref = np.sqrt(bl.omega[None, :] ** 2 + c[:, None] * np.asarray(k)[None, :] / unit) / (2 * np.pi)
    assert np.allclose(_freqs_hz(r), np.sort(ref.ravel()), rtol=1e-10, atol=0)


def _bad(mutate, key, *frags):
    d = base_dict()
    d["coupling"] = {"model": "springs", "stiffness": [1.0e3, 5.0]}
    mutate(d)
    with pytest.raises(ModelError) as exc:
        Rotor.from_model(model_from_dict(copy.deepcopy(d), file="bad.toml"))
    msg = str(exc.value)
    assert "bad.toml" in msg and key in msg, msg
    for f in frags:
        assert f in msg, msg


@pytest.mark.parametrize("mutate, key, frags", [
    (lambda d: d["coupling"].update(stiffness=[1.0]), "coupling.stiffness", ["[1.0]", "2 values"]),
    (lambda d: d["coupling"].update(stiffness=[1.0, -2.0]), "coupling.stiffness", ["positive semi-definite"]),
    (lambda d: d["coupling"].update(stiffness=[[1.0, 2.0], [0.0, 1.0]]), "coupling.stiffness", ["symmetric"]),
    (lambda d: d["coupling"].update(stiffness=[1.0, float("nan")]), "coupling.stiffness", ["finite"]),
    (lambda d: d["coupling"].update(mass=[1.0, True]), "coupling.mass", ["True"]),
    (lambda d: d["coupling"].update(model="shroud"), "coupling.model", ["'shroud'", "springs"]),
    (lambda d: d["coupling"].update(loss_factor=-0.1), "coupling.loss_factor", ["-0.1"]),
    (lambda d: d["coupling"].update(damping=0.1), "coupling.damping", ["unknown key"]),
    (lambda d: d["coupling"].pop("stiffness"), "coupling.stiffness", ["missing key"]),
    (lambda d: d["rotor"].update(blades=1), "coupling", ["blades >= 2"]),
    (lambda d: d.update(structure={"model": "cyclic_modes"}), "structure", ["not both"]),
    (lambda d: (d.pop("coupling"), d.update(structure={"model": "cyclic_modes", "file": "nope.csv"})),
     "structure.file", ["nope.csv", "no such"]),
])
def test_bad_coupling_names_file_key_value(mutate, key, frags):
    _bad(mutate, key, *frags)


def test_cli_exits_2_with_one_line(tmp_path):
    import subprocess
    import sys

    text = (MODELS / "compressor24.toml").read_text() + '\n[coupling]\nmodel = "springs"\nstiffness = [1, -1]\n'
    p = tmp_path / "bad.toml"
    p.write_text(text)
    out = subprocess.run([sys.executable, "-m", "cascade_sim.cli", "flutter", str(p)], capture_output=True, text=True)
    assert out.returncode == 2, out.stderr
    assert "coupling.stiffness" in out.stderr and len(out.stderr.strip().splitlines()) == 1, out.stderr
