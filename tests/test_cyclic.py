"""Cyclic-symmetry modal data ([structure] model = "cyclic_modes", structure/cyclic.py).

Reference: a lumped spring-coupled model built in blade coordinates (DiskCoupling.springs /
.links, assembled into the N·P × N·P matrices), whose own nodal-diameter modes are written
in the file format and read back.  The file path reconstructs the coupling from the modes
alone (eq.(1) of structure/cyclic.py), so agreement of the whole rotor's matrices,
eigenvalues and forced response (a direct frequency-domain solve, (K̂(1+jg) − Ω²M̂)x = f)
is a check by a second construction.
"""

import copy
import sys

import numpy as np
import pytest
import scipy.linalg as sla

from cascade_sim.config import load_model, model_from_dict
from cascade_sim.errors import ModelError
from cascade_sim.rotor import Rotor
from cascade_sim.structure.coupling import DiskCoupling, nondimensional
from cascade_sim.structure.cyclic import assembly_modes, cyclic_coupling, read_cyclic_modes, write_cyclic_modes

from conftest import MODELS

sys.path.insert(0, str(MODELS / "tables"))
import make_cyclic_modes  # noqa: E402


def _eig(r: Rotor) -> np.ndarray:
    return np.sort(sla.eigvalsh(r.stiffness_matrix(hysteretic=False).real, r.mass_matrix()))


def _forced(r: Rotor, f: np.ndarray, omegas) -> np.ndarray:
    K, M = r.stiffness_matrix(hysteretic=True), r.mass_matrix()
    return np.array([np.linalg.solve(K - w * w * M, f) for w in omegas])


def test_shipped_example_reproduces_the_lumped_ring():
    lumped = make_cyclic_modes.lumped_rotor()
    model = load_model(MODELS / "cyclic12.toml")
    r = Rotor.from_model(model)
    assert r.is_coupled and not r.has_coupling_mass  # springs and links only: no coupling mass
    # the example file is up to date with its generator (17 significant digits written)
    om, sh = assembly_modes(lumped.blade, lumped.coupling)
    back = read_cyclic_modes(MODELS / "tables" / "cyclic_modes_section12.csv", 12, 2)
    assert np.allclose(back.omega, om, rtol=1e-14, atol=0)
    # 1e-10: the reconstruction Φ^{-H}Ω²Φ^{-1} of 2×2 blocks with cond(Φ) ~ 50 loses ~1e-13
    K0 = lumped.stiffness_matrix(hysteretic=False)
    assert np.abs(r.stiffness_matrix(hysteretic=False) - K0).max() <= 1e-10 * np.abs(K0).max()
    lam0 = _eig(lumped)
    assert np.allclose(_eig(r), lam0, rtol=1e-10, atol=0)
    # the coupling is not trivial: it spreads the bending family by > 50 %
    assert lam0[11] / lam0[0] > 2.0
    # complex ΔK̂ (the shroud link): cos and sin parts both present for 0 < n < N/2
    col = np.abs(back.shapes[1:6].imag).max(axis=1) / np.abs(back.shapes[1:6]).max(axis=1)
    assert col.max() > 0.1
    # forced response, blade coordinates, hysteretic damping of the blades (g) and the coupling
    # (g_c = 0.002 in the model; the lumped ring given the same): 1e-10 relative (near-resonant
    # solves amplify the 1e-13 matrix difference by the peak factor ~1/g = 500)
    lumped = lumped.with_coupling(DiskCoupling(lumped.coupling.stiffness, lumped.coupling.mass, 0.002))
    rng = np.random.default_rng(3)
    f = rng.standard_normal(24) + 1j * rng.standard_normal(24)
    w = np.sqrt(lam0[[0, 5, 11, 12, 20]]) * (1 + 1e-4)
    x0, x1 = _forced(lumped, f, w), _forced(r, f, w)
    assert np.abs(x1 - x0).max() <= 1e-10 * np.abs(x0).max()


def _beam_ring(tmp_path, n_blades=7):
    """A 4-mode beam blade (fan_blade_beam) on an odd ring with springs *and* a coupling mass."""
    m = load_model(MODELS / "fan_blade_beam.toml")
    import dataclasses

    m = dataclasses.replace(m, blades=n_blades, mass_mistuning=np.zeros(n_blades),
                            stiffness_mistuning=np.zeros(n_blades), speed=None)
    r = Rotor.from_model(m)
    unit = r.blade.mass_per_span * r.blade.semi_chord**2 * r.blade.span
    kc = unit * r.blade.omega[0] ** 2 * np.array([[0.2, 0.05, 0, 0], [0.05, 0.1, 0, 0.02], [0, 0, 0.3, 0],
                                                   [0, 0.02, 0, 0.1]])
    mc = unit * np.diag([0.05, 0.02, 0.01, 0.03])
    lumped = r.with_coupling(DiskCoupling.springs(n_blades, nondimensional(r.blade, kc, "stiffness"),
                                                  nondimensional(r.blade, mc, "mass")))
    om, sh = assembly_modes(lumped.blade, lumped.coupling)
    path = tmp_path / "beam_cyclic.csv"
    write_cyclic_modes(path, om, sh)
    return m, lumped, path


def test_modal_blade_with_coupling_mass_round_trip(tmp_path):
    m, lumped, path = _beam_ring(tmp_path)
    import dataclasses

    from cascade_sim.config_blade import parse_coupling

    spec = parse_coupling({"structure": {"model": "cyclic_modes", "file": str(path)}}, 7, 4, "x.toml", None)
    r = Rotor.from_model(dataclasses.replace(m, coupling=spec))
    assert r.has_coupling_mass
    # 1e-10: eigenvalues spanning (ω_4/ω_1)² ~ 40 of matrices rebuilt from 4×4 mode blocks
    assert np.allclose(_eig(r), _eig(lumped), rtol=1e-10, atol=0)
    assert np.allclose(r.coupling.mass, lumped.coupling.mass, rtol=0, atol=1e-10 * np.abs(lumped.coupling.mass).max())
    # mistuning acts on the blades only, identically in both
    d = np.linspace(-0.03, 0.03, 7)
    assert np.allclose(_eig(r.with_mistuning(stiffness=d)), _eig(lumped.with_mistuning(stiffness=d)),
                       rtol=1e-10, atol=0)


def test_modal_mass_column_rescales_the_shapes(tmp_path):
    # a mode given at twice the amplitude with modal mass 4 is the same mode (exact up to rounding)
    lumped = make_cyclic_modes.lumped_rotor()
    om, sh = assembly_modes(lumped.blade, lumped.coupling)
    p1 = tmp_path / "a.csv"
    write_cyclic_modes(p1, om, 2.0 * sh)
    text = p1.read_text().replace(",1\n", ",4\n")
    p1.write_text(text)
    c = cyclic_coupling(read_cyclic_modes(p1, 12, 2), lumped.blade)
    assert np.allclose(c.stiffness, lumped.coupling.stiffness, rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------- bad files
def _rows(tmp_path):
    lumped = make_cyclic_modes.lumped_rotor()
    om, sh = assembly_modes(lumped.blade, lumped.coupling)
    p = tmp_path / "m.csv"
    write_cyclic_modes(p, om, sh)
    return p, p.read_text().splitlines()


def _expect(tmp_path, lines, *frags):
    p = tmp_path / "bad.csv"
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(ModelError) as exc:
        read_cyclic_modes(p, 12, 2)
    msg = str(exc.value)
    assert "bad.csv" in msg and "structure.file" in msg, msg
    for f in frags:
        assert f in msg, msg


def _with_field(lines, i, col, value):
    """``lines`` with field ``col`` of CSV row ``i`` set to ``value``."""
    f = lines[i].split(",")
    f[col] = value
    return lines[:i] + [",".join(f)] + lines[i + 1:]


def test_missing_nodal_diameter_or_mode_is_incomplete(tmp_path):
    _, lines = _rows(tmp_path)
    _expect(tmp_path, [ln for ln in lines if not ln.startswith("6,")], "nodal diameter 6", "completeness")
    _expect(tmp_path, [ln for ln in lines if not ln.startswith("3,2,")], "nodal diameter 3, mode 2", "exactly P")
    _expect(tmp_path, lines + [lines[-1]], "appears 2 times")


def test_sine_part_at_zero_and_half_nodal_diameter_refused(tmp_path):
    _, lines = _rows(tmp_path)
    i = next(j for j, ln in enumerate(lines) if ln.startswith("0,1,"))
    _expect(tmp_path, _with_field(lines, i, 5, "0.3"), "nodal diameter 0", "sin = 0")


def test_inconsistent_frequency_and_dependent_modes_refused(tmp_path):
    _, lines = _rows(tmp_path)
    i = next(j for j, ln in enumerate(lines) if ln.startswith("2,1,"))
    _expect(tmp_path, _with_field(lines, i, 2, "150.0"), "frequency", "one value per mode")
    # nodal diameter 4: mode 2's blade part a copy of mode 1's → linearly dependent
    rows4 = {(ln.split(",")[1], ln.split(",")[3]): ln.split(",") for ln in lines if ln.startswith("4,")}
    out = []
    for ln in lines:
        f = ln.split(",")
        if ln.startswith("4,2,"):
            src = rows4[("1", f[3])]
            f[4], f[5] = src[4], src[5]
        out.append(",".join(f))
    _expect(tmp_path, out, "nodal diameter 4", "linearly dependent")


def test_bad_columns_and_values(tmp_path):
    _, lines = _rows(tmp_path)
    head = [j for j, ln in enumerate(lines) if ln.startswith("nodal_diameter")][0]
    _expect(tmp_path, [ln if j != head else ln.replace("cos", "real") for j, ln in enumerate(lines)], "missing column")
    _expect(tmp_path, _with_field(lines, head + 1, 0, "7"), "nodal_diameter", "0..6")  # > N/2
    _expect(tmp_path, _with_field(lines, head + 1, 2, "-3"), "> 0")


def test_model_file_errors_name_the_model_key(tmp_path):
    d = {"rotor": {"blades": 12}, "blade": {"dofs": ["torsion"], "semi_chord": 0.04, "mass": 0.7,
                                            "elastic_axis": -0.2, "radius_of_gyration": 0.5,
                                            "torsion_frequency": 310.0},
         "flow": {"density": 1.2, "velocity": 150.0}, "aero": {"model": "theodorsen"},
         "structure": {"model": "cyclic_modes", "file": str(MODELS / "tables" / "cyclic_modes_section12.csv")}}
    # a 1-coordinate blade with a 2-coordinate file: the coordinate index 2 is out of range
    with pytest.raises(ModelError, match="coordinate"):
        model_from_dict(copy.deepcopy(d), file="m.toml")
    d["structure"]["loss_factor"] = 1.5
    with pytest.raises(ModelError, match=r"m.toml: \[structure.loss_factor\] value 1.5"):
        model_from_dict(copy.deepcopy(d), file="m.toml")


def test_links_match_the_hand_assembled_strain_energy():
    # ½ Σ_i Δ_iᵀ k Δ_i with Δ_i = A q_{i+1} − B q_i assembled blade by blade (independent of the
    # travelling-wave formula): K_{i+1,i+1} += AᵀkA, K_ii += BᵀkB, K_{i+1,i} −= AᵀkB, K_{i,i+1} −= BᵀkA.
    # 1e-13: DFT rounding of O(1) blocks.  N = 5 and N = 2 (both links join the same pair).
    k = np.array([[2.0, 0.3], [0.3, 1.0]])
    A = np.array([[1.0, 0.0], [0.2, 0.5]])
    B = np.array([[0.0, 0.4], [0.1, 1.0]])
    for n in (5, 2):
        c = DiskCoupling.links(n, k, A, B)
        K = c.blade_matrices(hysteretic=False)[1]
        hand = np.zeros((2 * n, 2 * n))
        for i in range(n):
            j = (i + 1) % n
            sl_i, sl_j = slice(2 * i, 2 * i + 2), slice(2 * j, 2 * j + 2)
            hand[sl_j, sl_j] += A.T @ k @ A
            hand[sl_i, sl_i] += B.T @ k @ B
            hand[sl_j, sl_i] -= A.T @ k @ B
            hand[sl_i, sl_j] -= B.T @ k @ A
        assert np.abs(K - hand).max() < 1e-13 * np.abs(hand).max()


def _write_stations(path, om, sh, blade):
    """The blade parts as plunge/pitch at the blade's stations (the station variant of the format)."""
    st = blade.stations
    q = sh / np.asarray(blade.si_scale)[None, :, None]  # nondimensional coordinates per mode
    uh, ua = st.h[None] @ q, st.alpha[None] @ q  # (n_nd, S, P)
    lines = ["nodal_diameter,mode,frequency,station,h_cos,h_sin,alpha_cos,alpha_sin"]
    for n in range(sh.shape[0]):
        for m in range(sh.shape[2]):
            for s in range(st.n_stations):
                lines.append(f"{n},{m + 1},{om[n, m] / (2 * np.pi):.17g},{s + 1},{uh[n, s, m].real:.17g},"
                             f"{uh[n, s, m].imag:.17g},{ua[n, s, m].real:.17g},{ua[n, s, m].imag:.17g}")
    path.write_text("\n".join(lines) + "\n")
    return lines


def test_modes_given_at_the_stations_are_projected(tmp_path):
    # The beam ring's modes written as h, α at the 11 stations: the projection onto the blade's
    # 4 modes is exact (their shapes are the blade's own), so the rotor is the lumped one (1e-10,
    # as the coordinate variant); a blade part off the modes' span, and a wrong station count,
    # are refused.
    import dataclasses

    from cascade_sim.config_blade import parse_coupling

    m, lumped, _ = _beam_ring(tmp_path)
    om, sh = assembly_modes(lumped.blade, lumped.coupling)
    path = tmp_path / "st.csv"
    lines = _write_stations(path, om, sh, lumped.blade)
    spec = parse_coupling({"structure": {"model": "cyclic_modes", "file": str(path)}}, 7, 4, "x.toml", None)
    r = Rotor.from_model(dataclasses.replace(m, coupling=spec))
    assert np.allclose(_eig(r), _eig(lumped), rtol=1e-10, atol=0)
    # a 30 % pitch error at the mid station of ND 2, mode 3: no combination of the blade's modes
    bad = []
    for ln in lines:
        f = ln.split(",")
        if f[:2] == ["2", "3"] and f[3] == "6":
            f[6] = repr(1.3 * float(f[6]) + 0.05)
        bad.append(",".join(f))
    path.write_text("\n".join(bad) + "\n")
    spec = parse_coupling({"structure": {"model": "cyclic_modes", "file": str(path)}}, 7, 4, "x.toml", None)
    with pytest.raises(ModelError, match=r"nodal diameter 2, mode 3: .* not a combination"):
        Rotor.from_model(dataclasses.replace(m, coupling=spec))
    # 10 stations in the file, 11 on the blade
    path.write_text("\n".join(ln for ln in lines if ln.split(",")[3] != "11") + "\n")
    spec = parse_coupling({"structure": {"model": "cyclic_modes", "file": str(path)}}, 7, 4, "x.toml", None)
    with pytest.raises(ModelError, match=r"st.csv: \[structure.file\] the modes are given at 10 stations"):
        Rotor.from_model(dataclasses.replace(m, coupling=spec))


def test_assembly_modes_are_the_nodal_diameter_modes_in_si():
    # One per-wave eigenproblem (structure.cyclic.wave_modes): cyclic.assembly_modes (SI, ND
    # 0..N/2) and assembly.nodal_diameter_modes (every wave, nondimensional) of the lumped
    # ring: the same frequencies (Ω ω_R, 1e-14) and blade parts (S Φ̂/√(m_R b_R² L_R), 1e-12)
    # up to nothing (the same phase rule), and the backward waves mirror the forward ones.
    from cascade_sim.assembly import nodal_diameter_modes

    lumped = make_cyclic_modes.lumped_rotor()
    om, sh = assembly_modes(lumped.blade, lumped.coupling)
    tm = nodal_diameter_modes(lumped)
    nd = om.shape[0]
    assert np.allclose(om, tm.omega[:nd] * lumped.omega_ref, rtol=1e-14, atol=0)
    si = np.asarray(lumped.blade.si_scale, float)[None, :, None] * tm.shapes[:nd] / np.sqrt(lumped.blade.modal_mass_unit)
    assert np.allclose(sh, si, rtol=0, atol=1e-12 * np.abs(sh).max())
    assert np.allclose(tm.omega, tm.omega[(-np.arange(12)) % 12], rtol=1e-13)
