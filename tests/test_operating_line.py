"""Modes at several rotor speeds (issue 25 item 1): the spinning beam, the family file, the
interpolation in speed with MAC tracking, veerings and crossings, the Southwell fallback."""

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest

from cascade_sim.config import load_model
from cascade_sim.errors import AnalysisError, ModelError
from cascade_sim.rotor import Rotor
from cascade_sim.structure.beam import beam_modes, uniform_stations
from cascade_sim.structure.modal_family import (mac, modes_at_speed, read_modal_family, speed_model,
                                                station_vectors, track, write_modal_family_csv)
from cascade_sim.structure.rotating_beam import rotating_beam_modes

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "models"))
from make_fan_blade_speeds import family_arrays, fan_beam  # noqa: E402


@pytest.fixture(scope="module")
def fan():
    rotor = Rotor.from_model(load_model(ROOT / "models" / "fan_blade_speeds.toml"))
    return rotor, fan_beam()


def test_rotating_uniform_cantilever_wright_1982():
    """Uniform cantilever, zero hub radius, first flap frequency ω̄ = ω sqrt(mL⁴/EI) against the
    rotation parameter Ω̄ = Ω sqrt(mL⁴/EI): Wright, Smith, Thresher & Wang (1982), "Vibration
    modes of centrifugally stiffened beams", J. Appl. Mech. 49:197 (the values quoted by later
    rotating-beam papers, e.g. Hodges & Rutkowski 1981).  Tolerance 2e-4: the table's 5 digits
    and the Hermite element at 32 elements (h⁴ convergence, 3e-6 at rest)."""
    table = {0.0: 3.5160, 1.0: 3.6816, 2.0: 4.1373, 3.0: 4.7973, 4.0: 5.5850, 5.0: 6.4495}
    st = uniform_stations(1.0, 32, semi_chord=0.05, elastic_axis=0.0, mass=1.0, static_unbalance=0.0,
                          torsional_inertia=1e-3, EI=1.0, GJ=1e3)
    for om_bar, w_bar in table.items():
        rpm = om_bar * 60 / (2 * np.pi)
        w = rotating_beam_modes(st, 1, rpm).omega[0]
        assert abs(w / w_bar - 1) < 2e-4, (om_bar, w, w_bar)
    # at rest the spinning beam is the beam
    np.testing.assert_allclose(rotating_beam_modes(st, 3, 0.0).omega, beam_modes(st, 3).omega, rtol=1e-12)


def test_family_file_round_trip(fan, tmp_path):
    rotor, st = fan
    fam = read_modal_family(ROOT / "models" / "fan_blade_modes_speeds.csv", rotor.blade.stations.radius)
    assert fam.rpm.tolist() == [0.0, 1750.0, 2800.0, 3500.0, 3850.0] and fam.n_modes == 6
    f, h, a = family_arrays(st, fam.rpm)
    np.testing.assert_allclose(fam.frequency, f, rtol=1e-11)
    np.testing.assert_allclose(fam.h, h, rtol=1e-9, atol=1e-12)
    # the NPZ form reads the same
    np.savez(tmp_path / "fam.npz", rpm=fam.rpm, frequency=fam.frequency, h=fam.h, alpha=fam.alpha,
             radius=fam.radius, damping=fam.damping)
    f2 = read_modal_family(tmp_path / "fam.npz", rotor.blade.stations.radius)
    np.testing.assert_array_equal(f2.frequency, fam.frequency)


def test_interpolated_modes_match_the_spinning_beam(fan):
    """Against the beam solved directly at speeds between the file's (0, 50, 80, 100, 110 %):
    frequencies within 0.5 % (issue 25), MAC ≥ 0.99 outside the veering windows reported."""
    rotor, st = fan
    sm = rotor.speed_modes
    bl = rotor.blade
    S = bl.stations
    tr = track(sm, np.linspace(0, 3850, 309))
    windows = [v["window_rpm"] for v in tr["veerings"]]
    worst_f, worst_mac = 0.0, 1.0
    for r in np.linspace(0, 3850, 23)[1:]:
        f, h, a = modes_at_speed(sm, bl, r)
        md = rotating_beam_modes(st, 6, r)
        err = np.abs(f[:4] / (md.omega[:4] / (2 * np.pi)) - 1)
        worst_f = max(worst_f, err.max())
        m = np.diag(mac(station_vectors(h, a, S.semi_chord, S.width),
                        station_vectors(md.h, md.alpha, S.semi_chord, S.width)))[:4]
        if not any(lo <= r <= hi for lo, hi in windows):
            worst_mac = min(worst_mac, m.min())
    assert worst_f <= 5e-3, worst_f
    assert worst_mac >= 0.99, worst_mac
    print(f"fan family: worst frequency error {worst_f:.2e}, worst MAC {worst_mac:.6f}")


def test_veering_reported_where_the_beam_veers(fan):
    """2F/1T veer (x_α ≠ 0 couples flap and torsion): the reported speed is where the directly
    solved beam's gap between branches 2 and 3 is least (within the grid step)."""
    rotor, st = fan
    grid = np.linspace(0, 3850, 309)
    tr = track(rotor.speed_modes, grid)
    v = [x for x in tr["veerings"] if x["branches"] == [2, 3]]
    assert len(v) == 1 and v[0]["exchange_mac"] > 0.5
    fine = np.linspace(0, 1750, 141)
    gap = [np.diff(rotating_beam_modes(st, 3, r).omega[1:3])[0] for r in fine]
    r_direct = fine[int(np.argmin(gap))]
    assert abs(v[0]["rpm"] - r_direct) <= 2 * (grid[1] - grid[0]), (v[0]["rpm"], r_direct)
    assert not tr["crossings"]


def test_uncoupled_flap_and_torsion_cross_not_veer(tmp_path):
    """x_α = 0: flap and torsion are uncoupled, so 2F stiffens through 1T: a crossing (each mode
    keeps its shape, MAC ≥ 0.9) and no veering; the tracked frequencies follow the directly
    solved modes of the same character."""
    st = uniform_stations(0.5, 10, semi_chord=0.06, elastic_axis=-0.4, mass=4.0, static_unbalance=0.0,
                          torsional_inertia=0.01, EI=800.0, GJ=2500.0, root=0.25)
    rpms = np.array([0.0, 2000.0, 3000.0, 4000.0])
    f, h, a = family_arrays(st, rpms, n_modes=3)
    path = write_modal_family_csv(tmp_path / "f.csv", rpms, f, h, a, st.radius)
    from cascade_sim.structure.blade import Stations, modal_blade
    from cascade_sim.structure.beam import strip_widths

    md0 = beam_modes(st, 3)
    one = np.ones(st.n_stations)
    stations = Stations(radius=st.radius, semi_chord=st.semi_chord, elastic_axis=st.elastic_axis,
                        width=strip_widths(st.radius), h=md0.h, alpha=md0.alpha, velocity_ratio=one,
                        density_ratio=one, gust_shape=one)
    blade = modal_blade("beam", md0.omega, md0.modal_mass, np.zeros(3), stations, mass_per_span=4.0)
    sm = speed_model(read_modal_family(path), blade)
    tr = track(sm, np.linspace(0, 4000, 201))
    assert tr["crossings"] and not tr["veerings"], (tr["crossings"], tr["veerings"])
    # which modes cross, and where: from the direct solve, by character (torsion has h = 0)
    c = tr["crossings"][0]
    assert sorted(c["modes"]) == [2, 3]
    fine = np.linspace(0, 4000, 401)
    d = []
    for r in fine:
        m = rotating_beam_modes(st, 3, r)
        tors = np.argmax(np.abs(m.alpha).max(0) * 0.06 - np.abs(m.h).max(0))
        flap2 = [p for p in range(3) if p != tors][1]
        d.append(m.omega[flap2] - m.omega[tors])
    r_direct = np.interp(0, d, fine) if d[0] < 0 else fine[np.flatnonzero(np.diff(np.sign(d)))[0]]
    assert abs(c["rpm"] - r_direct) < 30.0, (c["rpm"], r_direct)


def test_southwell_fallback_and_errors(fan, tmp_path):
    rotor, st = fan
    # one speed: Southwell stays the model
    f, h, a = family_arrays(st, [0.0])
    write_modal_family_csv(tmp_path / "one.csv", [0.0], f, h, a, st.radius)
    from cascade_sim.structure.modal_family import attach_family

    plain = dataclasses.replace(rotor, speed_modes=None, southwell=np.full(6, 2.0))
    r1 = attach_family(plain, tmp_path / "one.csv")
    assert r1.speed_modes is None
    k = r1.with_speed(3000.0).stiffness_blocks(hysteretic=False)[0]
    f0 = r1.omega_dofs / (2 * np.pi)
    np.testing.assert_allclose(np.sqrt(np.diag(k)) * r1.blade.omega_ref / (2 * np.pi),
                               np.sqrt(f0**2 + 2.0 * 50.0**2), rtol=1e-12)
    # several speeds and Southwell coefficients: refused
    with pytest.raises(ModelError, match="Southwell"):
        attach_family(plain, ROOT / "models" / "fan_blade_modes_speeds.csv")
    # outside the family's speeds: refused, not extrapolated
    with pytest.raises(AnalysisError, match="outside"):
        rotor.with_speed(4000.0)
    # modes out of ascending order at a speed
    f2 = f.copy()
    f2[0, [0, 1]] = f2[0, [1, 0]]
    write_modal_family_csv(tmp_path / "bad.csv", [0.0], f2, h, a, st.radius)
    with pytest.raises(ModelError, match="ascending"):
        read_modal_family(tmp_path / "bad.csv")
    with pytest.raises(ModelError, match="radii"):
        read_modal_family(ROOT / "models" / "fan_blade_modes_speeds.csv", st.radius * 1.01)


def test_api_campbell_reports_the_veerings(fan):
    """cs.campbell on the family model: the default speeds stay inside the family's (0..3850 rpm),
    the veerings found by tracking are in the result, and the blade's 1F × EO 2 crossing is where
    the spinning beam solved directly crosses (bisection on the direct solve, 1e-3 relative:
    the interpolation's frequency error is 5e-7)."""
    from scipy.optimize import brentq

    import cascade_sim as cs

    res = cs.campbell(ROOT / "models" / "fan_blade_speeds.toml", engine_orders=[2])
    assert res["rpm"][-1] <= 3850.0 and [v["branches"] for v in res["veerings"]] == [[2, 3], [4, 5]]
    c = [x for x in res["crossings"] if x["mode"] == "mode1" and x["engine_order"] == 2][0]
    st = fan[1]
    direct = brentq(lambda r: rotating_beam_modes(st, 1, r).omega[0] / (2 * np.pi) - 2 * r / 60, 1000, 2500)
    assert abs(c["rpm"] / direct - 1) < 1e-3, (c["rpm"], direct)


def test_campbell_with_modes_at_speeds_prints_no_southwell_coefficients():
    """A model with modes at several speeds was reported as "Southwell S = [0.0, 0.0, ...]"
    (found by hand, session 7): false, since its frequencies are not Southwell's at all (the
    eigenvalues of the interpolated M̂(Ω), K̂(Ω)) and they rise with speed, which S = 0 denies.
    Reference (a limit): the spinning cantilever's 1F stiffens, f(Ω) > f(0) (here 39 Hz at
    rest, the EO crossings' frequencies grow with their speed).  The report says where the
    frequencies come from; the JSON's ``southwell`` is null; a Southwell model still prints S."""
    import cascade_sim as cs

    res = cs.campbell(ROOT / "models" / "fan_blade_speeds.toml")
    f1 = sorted((c["rpm"], c["frequency_hz"]) for c in res["crossings"] if c["mode"] == "mode1")
    assert len(f1) >= 3 and all(b[1] > a[1] for a, b in zip(f1, f1[1:])), f1   # stiffening: S = 0 was false
    assert res["southwell"] is None
    head = res.lines[0]
    assert "Southwell S" not in head and "modes at 5 speeds of the file (no Southwell coefficients)" in head, head
    beam = cs.campbell(ROOT / "models" / "fan_blade_beam.toml", speeds=[0.0, 1000.0])
    assert beam["southwell"] == [2.0, 7.0, 0.3, 17.0] and "Southwell S = [2.0, 7.0, 0.3, 17.0]" in beam.lines[0]
