"""The complex-pole fit's cut-off floor as a fit option (``cutoff_poles``): ``fit --cutoff-poles N``,
a scenario's ``[fit] cutoff_poles`` and ``cs.fit(cutoff_poles=)``, checked and carried like ``tol``.

References (none of them the fit compared with itself):
- the floor's rule as documented (docs/compressible.md "The cut-off floor", cascade_sim.cutoff_order):
  on fan14 at its design point the rule raises exactly wave pair 5/9 (the g-method's cut-off wave 9
  at k_R 0.495, the doc's "Selection, checked") to at least ``poles`` poles, and every other wave's
  fit is bit for bit the fit without the floor (its tolerance order is searched first), so the
  floor off (``cutoff_poles = 1``) differs from the default only on that pair, whose order is then
  the tolerance's, at most the search's cap ``rfa.poles.MAX_POLES`` = 24 < 30;
- the tolerance contract: every wave's error within ``tol`` (default 0.01) either way;
- the cache's contract (cascade_sim.fitcache): a changed option is a new fit, the same option a
  stored one (counted by the calls of ``fit_rotor_poles``);
- the input rules (RULES.md): a bad value exits 2 before any fit, naming the file, the key, the
  value and what was expected.
fan14's fit is ~1.5-2.5 s; the module makes two of them (floor on, floor off), once, in its own cache.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import cascade_sim as cs
import cascade_sim.statespace as statespace
import cascade_sim.statespace_poles as statespace_poles
import cascade_sim.timedomain.simulation as simulation
from cascade_sim import fitcache, limits
from cascade_sim.aero import make_source
from cascade_sim.cli.commands import main
from cascade_sim.config import model_from_dict
from cascade_sim.cutoff_order import CUTOFF_POLES
from cascade_sim.errors import CascadeSimError, FitError
from cascade_sim.rfa.poles import MAX_POLES
from cascade_sim.rotor import Rotor

from conftest import base_dict

ROOT = Path(__file__).resolve().parents[1]
FAN14 = str(ROOT / "models" / "fan14.toml")
FAN14_DAMPED = ROOT / "models" / "fan14_damped.toml"
#: fan14's design-point cut-off pair (docs/compressible.md: wave 9's cut-on 0.5066, its partner 14 − 9)
PAIR = (5, 9)


@pytest.fixture(scope="module")
def fan14_fits(tmp_path_factory):
    """fan14 fitted with the floor (``cs.fit(cutoff_poles=30)``) and without it (``fit --cutoff-poles 1``,
    then ``cs.fit(cutoff_poles=1)`` again), in a cache of their own, counting the complex-pole fits made."""
    d = tmp_path_factory.mktemp("cutoff_config")
    calls = []
    real = statespace_poles.fit_rotor_poles

    def counting(*a, **k):
        calls.append(k.get("cutoff_poles"))
        return real(*a, **k)

    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("CASCADE_SIM_FIT_CACHE_DIR", str(d / "fits"))
        mp.delenv(fitcache.ENV_OFF, raising=False)
        mp.setattr(statespace_poles, "fit_rotor_poles", counting)
        on = cs.fit(FAN14, cutoff_poles=CUTOFF_POLES)
        after_on = (list(calls), len(list((d / "fits").glob("*.npz"))))
        cs.fit(FAN14)                      # unset: the default, the same entry as cutoff_poles=30
        after_default = (list(calls), len(list((d / "fits").glob("*.npz"))))
        js = d / "off.json"
        rc = main(["fit", FAN14, "--cutoff-poles", "1", "--json", str(js), "--quiet"])
        after_cli = (list(calls), len(list((d / "fits").glob("*.npz"))))
        off = cs.fit(FAN14, cutoff_poles=1)
        after_api = (list(calls), len(list((d / "fits").glob("*.npz"))))
    return {"on": on, "off": off, "rc": rc, "json": json.loads(js.read_text()),
            "counts": (after_on, after_cli, after_api), "cache": d / "fits", "default": after_default}


def test_the_floor_off_is_the_tolerance_fit_on_the_cut_off_pair_only(fan14_fits):
    on, off = fan14_fits["on"].rotor_fit.motion, fan14_fits["off"].rotor_fit.motion
    c_on, c_off = on.info["cutoff"], off.info["cutoff"]
    assert c_on["poles"] == CUTOFF_POLES and c_on["raised"] == [PAIR[1]], c_on
    assert c_off["poles"] == 1 and c_off["raised"] == [] and c_off["root"] == [], c_off
    m_on = np.array([p.size for p in on.poles])
    m_off = np.array([p.size for p in off.poles])
    assert np.all(m_on[list(PAIR)] >= CUTOFF_POLES), m_on
    assert np.all(m_off[list(PAIR)] <= MAX_POLES), m_off          # the tolerance's order, within its cap
    others = [n for n in range(m_on.size) if n not in PAIR]
    for n in others:                                               # bit for bit (the rule's documented property)
        assert np.array_equal(on.poles[n], off.poles[n]), n
        assert np.array_equal(on.residues[n], off.residues[n]), n
    for f in (on, off):
        assert f.wave_error.max() <= f.tol, f.wave_error           # the tolerance met either way
    # fewer motion states without the floor: every wave's realisation is padded to the largest order
    s_on = fan14_fits["on"].data["fits"]["motion"]["states_per_blade"]
    s_off = fan14_fits["off"].data["fits"]["motion"]["states_per_blade"]
    assert s_off == m_off.max() < CUTOFF_POLES <= s_on == m_on.max(), (s_on, s_off)


def test_the_flag_reaches_the_fit_and_its_report(fan14_fits):
    assert fan14_fits["rc"] == 0
    j, api = fan14_fits["json"], fan14_fits["off"].data
    assert j["cutoff"]["poles"] == 1 and j["cutoff"]["raised"] == []
    assert j["states_per_blade"] == api["states_per_blade"]
    assert j["fits"]["motion"]["waves"]["poles_per_wave"] == api["fits"]["motion"]["waves"]["poles_per_wave"]
    assert fan14_fits["on"].data["cutoff"]["poles"] == CUTOFF_POLES


def test_the_cache_tells_the_values_apart(fan14_fits):
    (c1, n1), (c2, n2), (c3, n3) = fan14_fits["counts"]
    assert c1 == [CUTOFF_POLES] and n1 == 1          # the floor's fit made and stored
    assert fan14_fits["default"] == (c1, n1)         # the default asked unset: that entry, no new fit
    assert c2 == [CUTOFF_POLES, 1] and n2 == 2       # another value: a new fit, not the stored one
    assert c3 == c2 and n3 == 2                      # the same value again: the stored fit


def _scenario(path: Path, fit_lines: str) -> Path:
    path.write_text(f'[scenario]\nmodel = "{FAN14_DAMPED.as_posix()}"\nduration = 0.01\ntime_step = 5.0e-5\n\n'
                    f"[fit]\n{fit_lines}\n\n"
                    '[[disturbance]]\nkind = "impact"\nblades = [0]\ndof = "torsion"\nshape = "half_sine"\n'
                    "peak = 200.0\nduration = 8.0e-3\nstart = 0.002\n")
    return path


class _Stop(Exception):
    pass


@pytest.mark.parametrize("lines,want", [("cutoff_poles = 1", 1), ("cutoff_poles = 64", 64), ('method = "auto"', None)])
def test_the_scenario_key_reaches_the_fit(tmp_path, monkeypatch, lines, want):
    seen = {}

    def spy(rotor, source, **kw):
        seen.update(kw)
        raise _Stop

    monkeypatch.setattr(simulation, "fit_rotor_aero", spy)
    scen = cs.load_scenario(_scenario(tmp_path / "s.toml", lines))
    with pytest.raises(_Stop):
        cs.simulate(scen)
    # unset: not passed, so the fit (and its cache key) is the default's
    assert seen.get("cutoff_poles", None) == want and (want is not None or "cutoff_poles" not in seen)


@pytest.fixture
def no_fit(monkeypatch):
    """Fails the test if any fit is made (every command's fit goes through fit_rotor_aero)."""
    def refuse(*a, **k):
        raise AssertionError("a fit was made before the bad value was refused")

    monkeypatch.setattr(statespace, "fit_rotor_aero", refuse)
    monkeypatch.setattr(simulation, "fit_rotor_aero", refuse)


@pytest.mark.parametrize("value,shown,expected", [
    ('"abc"', "'abc'", "expected an integer"), ("2.5", "2.5", "expected an integer"),
    ("true", "True", "expected an integer"), ("30.0", "30.0", "expected an integer"),
    ("0", "0", "[1, 64]"), ("65", "65", "[1, 64]"), ("-3", "-3", "[1, 64]")])
def test_bad_scenario_value_exits_2_naming_file_key_value(tmp_path, capsys, no_fit, value, shown, expected):
    path = _scenario(tmp_path / "bad_cutoff.toml", f"cutoff_poles = {value}")
    rc = main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert str(path) in err and "[fit.cutoff_poles]" in err and f"value {shown} " in err and expected in err, err


@pytest.mark.parametrize("value,expected", [("abc", "expected an integer in [1, 64]"),
                                            ("2.5", "expected an integer in [1, 64]"),
                                            ("true", "expected an integer in [1, 64]"),
                                            ("0", "outside the range [1, 64]"), ("65", "outside the range [1, 64]")])
def test_bad_flag_exits_2_naming_option_value(capsys, no_fit, value, expected):
    try:
        rc = main(["fit", FAN14, "--cutoff-poles", value, "--quiet"])
    except SystemExit as exc:        # argparse's own refusal (a value that is not an integer)
        rc = exc.code
    err = capsys.readouterr().err.strip()
    assert rc == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert "--cutoff-poles" in err and value in err and expected in err, err


@pytest.mark.parametrize("value", [True, 2.5, "30", 0, limits.MAX_CUTOFF_POLES + 1, float("nan")])
def test_bad_api_value_raises_before_any_fit(no_fit, value):
    with pytest.raises(CascadeSimError, match="--cutoff-poles"):
        cs.fit(FAN14, cutoff_poles=value)


@pytest.mark.parametrize("value", [True, 2.5, 0, 65])
def test_fit_rotor_poles_refuses_a_bad_floor(value):
    # the library entry point checks it too (a FitError, like its tol), before any source evaluation
    model = model_from_dict(base_dict(n=4))
    with pytest.raises(FitError, match="cutoff_poles"):
        statespace_poles.fit_rotor_poles(Rotor.from_model(model), make_source(model), cutoff_poles=value)


def test_real_root_families_ignore_it_as_they_ignore_tol(recwarn):
    """Like tol: accepted, silent, and the fit unchanged (bit for bit, computed with the cache off)."""
    model = model_from_dict(base_dict(n=4))
    rotor, source = Rotor.from_model(model), make_source(model)
    for method in ("roger", "roger-opt", "minimum-state"):
        ref = statespace.fit_rotor_aero(rotor, source, method=method, cache=False)
        n_warn = len(recwarn)
        with_tol = statespace.fit_rotor_aero(rotor, source, method=method, tol=0.5, cache=False)
        with_floor = statespace.fit_rotor_aero(rotor, source, method=method, cutoff_poles=5, cache=False)
        assert len(recwarn) == n_warn, [str(w.message) for w in recwarn]
        for f in (with_tol, with_floor):
            assert f.motion.method == ref.motion.method
            for part in ("motion", "gust"):
                a, b = getattr(f, part), getattr(ref, part)
                for name in ("A0", "A1", "A2", "lag_roots", "D"):
                    assert np.array_equal(getattr(a, name), getattr(b, name)), (method, part, name)


def test_the_report_states_the_order_s_aim(fan14_fits, capsys, monkeypatch):
    """The order is searched to rfa.poles.AIM × tol at the fitted k (the margin that keeps the
    model within tol between them): the JSON states the aim and the waves that missed it (none on
    fan14: every wave within the aim), and ``fit`` prints it (read from the fixture's cache)."""
    from cascade_sim.rfa.poles import AIM

    j = fan14_fits["json"]
    for part in ("motion", "gust"):
        w = j["fits"][part]["waves"]
        assert w["aim"] == pytest.approx(AIM * j["tol"]) and w["missed_aim"] == []
        assert max(w["wave_error"]) <= w["aim"]
    monkeypatch.setenv("CASCADE_SIM_FIT_CACHE_DIR", str(fan14_fits["cache"]))
    monkeypatch.delenv(fitcache.ENV_OFF, raising=False)
    assert main(["fit", FAN14, "--cutoff-poles", "1"]) == 0
    out = capsys.readouterr().out
    assert f"the order aimed at {AIM * j['tol']:.3g} at the fitted k" in out
    assert "the aim is not reached" not in out
