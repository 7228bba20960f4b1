"""Hostile input (issue 11): every bad value is refused where the file is read, as one line
naming the file and the key, with exit 2; sizes are estimated and refused before anything
is allocated; output names are file names; result folders hold one consistent set.

Each case below was a traceback, a memory blow-up or a wrong result with exit 0 before
(the issue lists them); the tests assert the refusal and its message, not numbers.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import stat
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from cascade_sim.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]

# A small, fast rotor (4 blades, bending-torsion, Theodorsen) and scenarios on it.
SMALL_MODEL = """\
[rotor]
name = "small"
blades = 4
[blade]
dofs = ["bending", "torsion"]
semi_chord = 0.04
mass_ratio = 120.0
elastic_axis = -0.2
static_unbalance = 0.1
radius_of_gyration = 0.5
bending_frequency = 120.0
torsion_frequency = 310.0
structural_damping = 0.004
[mistuning]
pattern = "alternate"
amplitude = 0.01
[flow]
density = 1.2
velocity = 150.0
[aero]
model = "theodorsen"
"""

IMPACT = """\
[scenario]
model = "small.toml"
duration = 0.004
time_step = 4.0e-5
[fit]
method = "roger"
lags = 2
[[disturbance]]
kind = "impact"
blades = [0]
dof = "bending"
peak = 100.0
duration = 4.0e-4
start = 0.0
[output]
file = "impact"
plots = false
"""

RUB = """\
[scenario]
model = "small.toml"
duration = 0.004
time_step = 2.0e-5
[fit]
method = "roger"
lags = 2
[[disturbance]]
kind = "rub"
rotor_speed = 6000.0
blade_radius = 0.3
zone_extent = 30.0
depth = 2.5e-4
tip_clearance = 5.0e-5
stiffness = 4.0e6
damping = 0.05
friction = 0.3
[output]
file = "rub"
plots = false
"""


def _sub(text: str, old: str, new: str) -> str:
    out, n = re.subn(old, lambda m: new, text, count=1, flags=re.M)
    assert n == 1, f"pattern {old!r} not found"
    return out


@pytest.fixture()
def shipped(tmp_path):
    """Copies of the shipped models and scenarios (scenarios refer to ../models/)."""
    for d in ("models", "scenarios"):
        shutil.copytree(ROOT / d, tmp_path / d)
    (tmp_path / "small.toml").write_text(SMALL_MODEL)
    return tmp_path


def _one_line_error(capsys, rc, file_name: str, key: str | None, fragment: str) -> str:
    err = capsys.readouterr().err.strip()
    assert rc == 2, err
    assert len(err.splitlines()) == 1, err
    assert err.startswith("cascade-sim: error: ")
    assert "Traceback" not in err
    if file_name:
        assert file_name in err, err
    if key:
        assert f"[{key}]" in err, err
    assert fragment in err, err
    return err


# ------------------------------------------------------------------ model files
MODEL_CASES = [
    # (case, base model, regex, replacement, key, fragment)
    ("density 1e308", "fan14_incompressible.toml", r"^density = .*", "density = 1e308", "flow.density", "range"),
    ("velocity 1e308", "fan14_incompressible.toml", r"^velocity = .*", "velocity = 1e308", "flow.velocity", "range"),
    ("velocity 1e-9 (2 TiB)", "fan14_incompressible.toml", r"^velocity = .*", "velocity = 1e-9", "flow.velocity", "range"),
    ("velocity low: k > 10", "fan14_incompressible.toml", r"^velocity = .*", "velocity = 0.5", "flow.velocity",
     "reduced frequency"),
    ("gap/chord 1e308", "fan14_incompressible.toml", r"^gap_chord = .*", "gap_chord = 1e308", "aero.gap_chord", "range"),
    ("semi-chord 1e308", "fan14_incompressible.toml", r"^semi_chord = .*", "semi_chord = 1e308", "blade.semi_chord", "range"),
    ("damping 1e308", "fan14_incompressible.toml", r"^structural_damping = .*", "structural_damping = 1e308",
     "blade.structural_damping", "range"),
    ("stagger 89.7", "fan14_incompressible.toml", r"^stagger = .*", "stagger = 89.7", "aero.stagger", "0.5°"),
    ("n_panels 2000 (4.6 GB)", "fan14_incompressible.toml", r"^stagger = .*", "stagger = 60.0\nn_panels = 2000",
     "aero.n_panels", "GiB"),
    ("rotor name path", "fan14_incompressible.toml", r"^name = .*", 'name = "../../x"', "rotor.name", "not a path"),
    ("rotor name NUL", "fan14_incompressible.toml", r"^name = .*", 'name = "a\\u0000b"', "rotor.name", "NUL"),
    ("rotor name dot (export-fmu)", "fan14_incompressible.toml", r"^name = .*", 'name = "fan.v2"', "rotor.name", "'.'"),
    ("rotor name 300 chars", "fan14_incompressible.toml", r"^name = .*", f'name = "{"x" * 300}"', "rotor.name", "too long"),
    ("mistuning 1e308", "compressor24.toml", r"^amplitude = .*", "amplitude = 0.01\n", None, ""),
    ("blades 1e9", "fan14_incompressible.toml", r"^blades = .*", "blades = 1000000000", "rotor.blades", "at most"),
]


@pytest.mark.parametrize("case,base,old,new,key,fragment", MODEL_CASES, ids=[c[0] for c in MODEL_CASES])
def test_bad_model_is_one_line_with_file_and_key(shipped, capsys, case, base, old, new, key, fragment):
    if key is None:  # mistuning arrays: replace the pattern by explicit huge values
        text = (shipped / "models" / base).read_text()
        text = re.sub(r'^pattern = .*\n^amplitude = .*\n^applies_to = .*\n',
                      "stiffness = [" + ", ".join(["1e308"] * 24) + "]\n", text, flags=re.M)
        key, fragment = "mistuning.stiffness", "range"
    else:
        text = _sub((shipped / "models" / base).read_text(), old, new)
    path = shipped / "models" / "bad.toml"
    path.write_text(text)
    rc = main(["flutter", str(path), "--method", "fixed-k", "--quiet"])
    _one_line_error(capsys, rc, "bad.toml", key, fragment)


def test_deeply_nested_toml_is_one_line(tmp_path, capsys):
    # tomllib recurses per nesting level: 5000 levels raised RecursionError (exit 1)
    path = tmp_path / "deep.toml"
    path.write_text("[rotor]\nblades = " + "[" * 5000 + "]" * 5000 + "\n")
    rc = main(["flutter", str(path), "--quiet"])
    _one_line_error(capsys, rc, "deep.toml", None, "nested too deeply")


# ------------------------------------------------------------------ scenario files
SCENARIO_CASES = [
    ("fit.k_max 1e-9 (a 'perfect' fit of nothing)", "fod_impact.toml", r"^lags = 4", "lags = 4\nk_max = 1e-9",
     "fit.k_max", "natural frequencies"),
    ("fit.k_max 1e308", "fod_impact.toml", r"^lags = 4", "lags = 4\nk_max = 1e308", "fit.k_max", "at most"),
    ("fit.k_points 3", "fod_impact.toml", r"^lags = 4", "lags = 4\nk_points = 3", "fit.k_points", "least-squares"),
    ("fit.lags 0", "fod_impact.toml", r"^lags = 4", "lags = 0", "fit.lags", "[1, 24]"),
    ("fit.tol 2", "fod_impact.toml", r"^lags = 4", "lags = 4\ntol = 2.0", "fit.tol", "(0, 1)"),
    ("fit.method bogus", "fod_impact.toml", r'^method = .*', 'method = "bogus"', "fit.method", "roger"),
    ("duration 1000 (27 GiB)", "fod_impact.toml", r"^duration = 0.1 .*", "duration = 1000.0",
     "scenario.duration", "max_steps"),
    ("duration 1e308", "fod_impact.toml", r"^duration = 0.1 .*", "duration = 1e308", "scenario.duration", "range"),
    ("time_step 1e-308", "fod_impact.toml", r"^time_step = .*", "time_step = 1e-308", "scenario.time_step",
     "range"),
    ("start after the end", "fod_impact.toml", r"^start = .*", "start = 5.0", "disturbance[0].start",
     "never act"),
    ("output.file absolute", "fod_impact.toml", r'^file = .*', 'file = "/tmp/x"', "output.file", "not a path"),
    ("output.file ..", "fod_impact.toml", r'^file = .*', 'file = "../x"', "output.file", "not a path"),
    ("output.file NUL", "fod_impact.toml", r'^file = .*', 'file = "a\\u0000b"', "output.file", "NUL"),
    ("output.file 300 chars", "fod_impact.toml", r'^file = .*', f'file = "{"y" * 300}"', "output.file",
     "too long"),
    ("output.signals no match", "fod_impact.toml", r"^signals = .*", 'signals = ["nothing[*]"]',
     "output.signals", "matches no output"),
    ("peak 1e308", "fod_impact.toml", r"^peak = .*", "peak = 1e308", "disturbance[0].peak", "magnitude"),
    ("wakes phases shorter than harmonics", "stator_wakes.toml", r"^width = .*\n^depth = .*",
     "harmonics = [1.0, 0.5, 0.2]\nphases = [0.0]", "disturbance[0].phases", "one per harmonic"),
    ("wakes phases longer than harmonics", "stator_wakes.toml", r"^width = .*\n^depth = .*",
     "harmonics = [1.0]\nphases = [0.0, 1.0, 2.0]", "disturbance[0].phases", "one per harmonic"),
    ("wakes count 1e6", "stator_wakes.toml", r"^count = .*", "count = 1000000", "disturbance[0].count",
     "magnitude"),
    ("wakes unresolved by the step", "stator_wakes.toml", r"^count = .*", "count = 400", "disturbance[0].count",
     "4 steps a period"),
    ("stall cells 1e9", "rotating_stall.toml", r"^cells = .*", "cells = 1000000000", "disturbance[0].cells",
     "magnitude"),
    ("rub blade_radius 0", "casing_rub.toml", r"^blade_radius = .*", "blade_radius = 0.0",
     "disturbance[0].blade_radius", "> 0"),
    ("rub negative depth", "casing_rub.toml", r"^depth = .*", "depth = [0.0, -2.5e-4, 2.5e-4]",
     "disturbance[0].depth", ">= 0"),
    ("max_steps 0", "fod_impact.toml", r"^time_step = .*", "time_step = 2.0e-5\nmax_steps = 0",
     "scenario.max_steps", "positive"),
]


@pytest.mark.parametrize("case,base,old,new,key,fragment", SCENARIO_CASES, ids=[c[0] for c in SCENARIO_CASES])
def test_bad_scenario_is_one_line_with_file_and_key(shipped, capsys, case, base, old, new, key, fragment):
    path = shipped / "scenarios" / "bad.toml"
    path.write_text(_sub((shipped / "scenarios" / base).read_text(), old, new))
    out = shipped / "out"
    rc = main(["run", str(path), "--out", str(out), "--quiet"])
    _one_line_error(capsys, rc, "bad.toml", key, fragment)
    assert not out.exists() or not any(out.iterdir()), "nothing may be written for a refused scenario"


def test_seed_fit_on_fod_impact_refused_before_assembly(shipped):
    """The seed method's 672 lag states a blade make the 24-blade mistuned rotor 16224
    states: the dense march needs ~19 GiB.  Refused before the state matrix is built."""
    from cascade_sim.errors import SizeError
    from cascade_sim.rotor import Rotor
    from cascade_sim.scenario import load_scenario
    from cascade_sim.simulation import _check_size

    path = shipped / "scenarios" / "seed.toml"
    path.write_text(_sub((shipped / "scenarios" / "fod_impact.toml").read_text(), r'^method = .*',
                         'method = "seed"'))
    scen = load_scenario(path)
    rotor = Rotor.from_model(scen.model)
    with pytest.raises(SizeError, match=r"16224 states.*GiB.*limit of 4 GiB.*max_memory") as exc:
        _check_size(scen, rotor, SimpleNamespace(n_lag_states=672), rub=False)
    assert exc.value.key == "scenario.max_memory" and "seed.toml" in str(exc.value)
    # the default fit (roger-opt, 4 lags: 14 lag states a blade) is far inside the limit
    _check_size(scen, rotor, SimpleNamespace(n_lag_states=14), rub=False)


def test_rub_non_convergence_names_file_and_key(tmp_path, capsys):
    (tmp_path / "small.toml").write_text(SMALL_MODEL)
    path = tmp_path / "stiff.toml"
    path.write_text(_sub(RUB, r"^stiffness = .*", "stiffness = 1e12"))
    rc = main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    _one_line_error(capsys, rc, "stiff.toml", "disturbance[0].stiffness", "did not converge")


# ------------------------------------------------------------------ fit options
def test_fit_k_max_bound_is_the_blades_reduced_frequency(tmp_path):
    """k_max is accepted from 1.25·ωb/U of the stiffest blade (mistuning included) up."""
    from cascade_sim.config import load_model
    from cascade_sim.errors import ModelError
    from cascade_sim.limits import FIT_K_MARGIN, check_fit_k_max

    (tmp_path / "small.toml").write_text(SMALL_MODEL)
    model = load_model(tmp_path / "small.toml")
    k_blade = 2 * np.pi * 310.0 * np.sqrt(1.01) * 0.04 / 150.0  # stiffness +1 % on even blades
    assert check_fit_k_max(FIT_K_MARGIN * k_blade * 1.0001, model, "f", "fit.k_max") > 0
    with pytest.raises(ModelError, match=f"{k_blade:.4g}"):
        check_fit_k_max(FIT_K_MARGIN * k_blade * 0.999, model, "f", "fit.k_max")


def test_fit_cli_k_max_refused(capsys):
    rc = main(["fit", str(ROOT / "models" / "fan14_incompressible.toml"), "--k-max", "1e-9", "--quiet"])
    _one_line_error(capsys, rc, "", None, "--k-max")


def test_k_points_sets_the_fit_grid(tmp_path):
    """[fit] k_points was accepted and ignored; now it is the size of the motion fit's grid
    (k_points evenly spaced on [0, k_max], plus 8 log-spaced points near 0)."""
    from cascade_sim.aero import make_source
    from cascade_sim.rotor import Rotor
    from cascade_sim.scenario import load_scenario
    from cascade_sim.simulation import _fit

    (tmp_path / "small.toml").write_text(SMALL_MODEL)
    sizes = {}
    for n in (20, 60):
        path = tmp_path / f"k{n}.toml"
        path.write_text(_sub(IMPACT, r"^lags = 2", f"lags = 2\nk_points = {n}"))
        scen = load_scenario(path)
        rotor = Rotor.from_model(scen.model)
        sizes[n] = _fit(scen, rotor, make_source(scen.model)).motion.k.size
    assert sizes[20] == 20 + 8 and sizes[60] == 60 + 8


# ------------------------------------------------------------------ command line
def test_sweep_too_fine_refused_before_allocating(capsys):
    # 0.5:3:1e-9 is 2.5e9 velocities (20 GB for the grid alone)
    rc = main(["flutter", str(ROOT / "models" / "fan14_incompressible.toml"), "--sweep-velocity", "0.5:3:1e-9", "--quiet"])
    err = _one_line_error(capsys, rc, "", None, "--sweep-velocity")
    assert "2.5e+09" in err and "5000" in err


@pytest.mark.parametrize("argv,option", [
    (["flutter", "{model}", "--method", "fixed-k", "--json", "{dir}"], "--json"),
    (["flutter", "{model}", "--method", "fixed-k", "--plot", "{file}"], "--plot"),
    (["flutter", "{model}", "--method", "fixed-k", "--json", "{file}/x.json"], "--json"),
    (["fit", "{model}", "--json", "{dir}"], "--json"),
    (["aero", "{model}", "--out", "{dir}"], "--out"),
    (["run", "{scenario}", "--out", "{file}"], "--out"),
    (["mistune", "{model}", "--target-damping", "0.001", "--plot", "{file}"], "--plot"),
])
def test_output_paths_checked_before_any_work(tmp_path, capsys, argv, option):
    (tmp_path / "small.toml").write_text(SMALL_MODEL)
    (tmp_path / "impact.toml").write_text(IMPACT)
    (tmp_path / "a_dir").mkdir()
    (tmp_path / "a_file").write_text("keep")
    subs = {"{model}": str(tmp_path / "small.toml"), "{scenario}": str(tmp_path / "impact.toml"),
            "{dir}": str(tmp_path / "a_dir"), "{file}": str(tmp_path / "a_file")}
    args = [a for a in argv]
    for i, a in enumerate(args):
        for k, v in subs.items():
            a = a.replace(k, v)
        args[i] = a
    rc = main(args)
    _one_line_error(capsys, rc, "", None, option)
    assert (tmp_path / "a_file").read_text() == "keep" and not any((tmp_path / "a_dir").iterdir())


def test_every_option_has_help_and_top_level_help_is_plain_text(capsys):
    import argparse

    parser = build_parser()
    missing = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                missing += [f"{name} {b.option_strings or b.dest}" for b in sub._actions if not b.help]
        elif not action.help:
            missing.append(str(action.option_strings))
    assert not missing
    with pytest.raises(SystemExit):
        parser.parse_args(["--help"])
    text = capsys.readouterr().out
    assert "``" not in text and ":class:" not in text and "one line" in text


def test_every_command_help_formats(capsys):
    """``cascade-sim COMMAND --help`` prints its usage and exits 0 for every command.

    argparse %-formats each help string; a bare '%' in one (e.g. "1 % of max |Q|") made
    ``flutter --help`` and ``fit --help`` raise instead of printing (found by hand,
    session 7). The check formats each command's help as the command line would."""
    import argparse

    parser = build_parser()
    subs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    bad = {}
    for name in subs.choices:
        try:
            with pytest.raises(SystemExit) as exc:
                parser.parse_args([name, "--help"])
            if exc.value.code != 0:
                bad[name] = f"exit {exc.value.code}"
        except (TypeError, ValueError, KeyError) as err:   # argparse's %-formatting failed
            bad[name] = repr(err)
        out = capsys.readouterr().out
        if name not in bad and not out.startswith("usage: "):
            bad[name] = "no usage line"
    assert not bad, bad
    assert len(subs.choices) >= 14


#: every command's most obvious mistaken use that argparse itself refuses: a missing
#: positional or required option, or an option's value of the wrong type
_MISTAKES = {
    "flutter": ["flutter", "m.toml", "--velocity", "abc"],
    "fit": ["fit", "m.toml", "--lags", "x"],
    "aero": ["aero", "m.toml"],
    "run": ["run"],
    "mistune": ["mistune", "m.toml", "--target-damping", "abc"],
    "montecarlo": ["montecarlo", "m.toml", "--rms", "0.01", "--samples", "1.5"],
    "export-fmu": ["export-fmu", "m.toml", "-o", "x.fmu", "--step", "abc"],
    "cosim": ["cosim", "s.toml"],
    "campbell": ["campbell", "m.toml", "--engine-orders", "1,x"],
    "modes": ["modes", "m.toml", "--seed", "x"],
    "response": ["response", "m.toml", "--engine-order", "x"],
    "map": ["map", "m.toml", "--speeds", "1:2:3", "--flow", "1:2:3", "--batch", "x"],
    "verify": ["verify", "--case"],
    "demo": ["demo", "--out"],
}


@pytest.mark.parametrize("argv", [v for v in _MISTAKES.values()]
                         + [[c] for c in _MISTAKES if c not in ("verify", "demo")]
                         + [[], ["nosuchcommand"], ["verify", "extra"]],
                         ids=lambda a: " ".join(a) or "(none)")
def test_command_line_mistake_is_one_line_exit_2(capsys, argv):
    """A mistaken command line (argparse's own refusals) is one line and exit 2, as every
    other error: argparse printed its whole usage block first (up to 11 lines for
    ``montecarlo``, found by hand, session 7), so the error was the last of many lines."""
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    command = argv[0] if argv and argv[0] in _MISTAKES and argv != ["verify", "extra"] else ""
    assert err.startswith("cascade-sim: error: " + (f"{command}: " if command else "")), err
    assert "--help' lists the options" in err and "usage:" not in err and "Traceback" not in err


@pytest.mark.parametrize("bad", ["missing", "misspelt"])
def test_demo_refuses_a_bad_scenario_before_any_work(tmp_path, capsys, bad):
    """``demo --scenarios`` with a missing or misspelt scenario file ran the whole flutter
    analysis, the table and the fit (writing their files) and only then refused the scenario
    (found by hand, session 7); now the scenarios are read first."""
    (tmp_path / "small.toml").write_text(SMALL_MODEL)
    scen = tmp_path / "impact.toml"
    if bad == "misspelt":
        scen.write_text(_sub(IMPACT, r"^duration = 0.004", "duraton = 0.004"))
    out = tmp_path / "out"
    rc = main(["demo", str(tmp_path / "small.toml"), "--out", str(out), "--quiet", "--scenarios", str(scen)])
    _one_line_error(capsys, rc, "impact.toml", "scenario.duraton" if bad == "misspelt" else None,
                    "unknown key" if bad == "misspelt" else "cannot read scenario file")
    assert not out.exists() or not any(out.iterdir()), sorted(p.name for p in out.iterdir())


@pytest.mark.parametrize("option, value, fragment", [("--step", "-1", "--step: value -1"),
                                                      ("--step", "nan", "--step: value nan is not finite")])
def test_export_fmu_step_refused_with_its_option_before_the_fit(tmp_path, capsys, monkeypatch, option, value,
                                                                 fragment):
    """``export-fmu --step -1`` fitted the aerodynamics and then said "step must be positive
    and finite" without naming the option; the API's ``step="abc"`` raised float()'s bare
    ValueError (found by hand, session 7).  Now both are checked before any work."""
    import cascade_sim.fmu.rotor as fmu_rotor

    def no_fit(*a, **k):
        raise AssertionError("the fit ran before the step was checked")

    monkeypatch.setattr(fmu_rotor, "fit_rotor_aero", no_fit)
    (tmp_path / "small.toml").write_text(SMALL_MODEL)
    rc = main(["export-fmu", str(tmp_path / "small.toml"), "-o", str(tmp_path / "x.fmu"), option, value, "--quiet"])
    _one_line_error(capsys, rc, "", None, fragment)
    assert not (tmp_path / "x.fmu").exists()


def test_api_wrong_types_are_type_errors_naming_the_parameter(tmp_path, monkeypatch):
    """reliability.md: a bad type is an InputTypeError (a TypeError) naming the parameter.
    ``cs.export_fmu(step="abc")`` raised float()'s ValueError, ``cs.fit(tol="x")`` an
    OptionError (a ValueError), ``cs.export_fmu(fmi="4.0")`` only after the fit."""
    import cascade_sim as cs
    import cascade_sim.fmu.rotor as fmu_rotor
    from cascade_sim.errors import InputTypeError, OptionError

    monkeypatch.setattr(fmu_rotor, "fit_rotor_aero", lambda *a, **k: pytest.fail("fit before the check"))
    (tmp_path / "small.toml").write_text(SMALL_MODEL)
    model = str(tmp_path / "small.toml")
    with pytest.raises(InputTypeError, match="--step"):
        cs.export_fmu(model, tmp_path / "x.fmu", step="abc")
    with pytest.raises(OptionError, match="--fmi"):
        cs.export_fmu(model, tmp_path / "x.fmu", fmi="4.0")
    with pytest.raises(InputTypeError, match="--tol"):
        cs.fit(model, tol="x")
    with pytest.raises(OptionError, match="--tol"):
        cs.fit(model, tol=2.0)


@pytest.mark.parametrize("argv, fragment", [
    (["montecarlo", "{small}", "--rms", "-0.01", "--samples", "10", "--serial"], "--rms: value -0.01: expected a finite number >= 0"),
    (["montecarlo", "{small}", "--rms", "0.01", "--samples", "10", "--serial", "--pattern", "measured"],
     "--measured: --pattern measured needs the file"),
    (["map", str(ROOT / "models" / "fan_blade_speeds.toml"), "--speeds", "1500:3800:2", "--flow", "0.3:0.9:2",
      "--mach-threshold", "-1"], "--mach-threshold: expected a number >= 0"),
])
def test_bad_option_value_names_the_option(tmp_path, capsys, argv, fragment):
    """The README: "a bad value is one line naming ... the option".  These three named the
    API's parameter instead (``rms = -0.01``, ``needs measured_file``, ``mach_threshold must
    be >= 0``; found by hand, session 7); now as every other, ``--OPTION: ...``."""
    (tmp_path / "small.toml").write_text(SMALL_MODEL)
    rc = main([a.replace("{small}", str(tmp_path / "small.toml")) for a in argv])
    err = _one_line_error(capsys, rc, "", None, fragment)
    assert re.match(r"cascade-sim: error: --[a-z-]+: ", err), err   # test_fuzz's form of an option's error


@pytest.mark.parametrize("old, new, key, fragment", [
    ("mass = [4.46544", "mass = [-4.46544", "stations.mass", "value -4.46544 must be > 0"),
    ("semi_chord = [", "semi_chord = [-", "stations.semi_chord", "must be > 0"),
])
def test_bad_station_value_is_shown_as_written(shipped, capsys, old, new, key, fragment):
    """A negative station mass was reported as ``value np.float64(-4.46544)`` (numpy 2's repr
    of the element; found by hand, session 7): the value is shown as the file has it."""
    path = shipped / "models" / "fan_blade_beam.toml"
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    err = _one_line_error(capsys, main(["campbell", str(path)]), "fan_blade_beam.toml", key, fragment)
    assert "np." not in err and "float64" not in err


def test_bad_mistuning_value_is_shown_as_written(tmp_path, capsys):
    """``[mistuning] mass = [-1.5, ...]`` was reported as ``value np.float64(-1.5)`` (the
    element of the parsed array; found by hand, session 7)."""
    path = tmp_path / "small.toml"
    path.write_text(SMALL_MODEL.replace('pattern = "alternate"\namplitude = 0.01', "mass = [-1.5, 0.0, 0.0, 0.0]"))
    err = _one_line_error(capsys, main(["flutter", str(path)]), "small.toml", "mistuning.mass",
                          "value -1.5 makes a blade's mass or stiffness non-positive")
    assert "np." not in err and "float64" not in err


@pytest.mark.parametrize("name", ["t.txt", "t", "t.csv.bak"])
def test_aero_out_with_an_unknown_extension_is_refused_before_work(tmp_path, capsys, name):
    """``aero --out t.txt`` wrote CSV into t.txt (the help says .csv or .json; found by hand,
    session 7): refused before any work, naming --out, the value and the extensions, and
    nothing written."""
    (tmp_path / "small.toml").write_text(SMALL_MODEL)
    out = tmp_path / name
    err = _one_line_error(capsys, main(["aero", str(tmp_path / "small.toml"), "--out", str(out)]), "", None,
                          "expected .csv or .json (the table's format)")
    assert re.match(r"cascade-sim: error: --out: ", err) and repr(str(out)) in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["small.toml"]


def test_aero_table_save_takes_the_extension_in_any_case_and_refuses_others(tmp_path):
    """The API's ``.save``: ``.JSON`` is JSON (it was written as CSV, which read_table then
    failed to read as JSON), another extension an OptionError naming --out, nothing written."""
    import cascade_sim as cs
    from cascade_sim.aero.table import read_table
    from cascade_sim.errors import OptionError

    (tmp_path / "small.toml").write_text(SMALL_MODEL)
    res = cs.aero_table(tmp_path / "small.toml", k=[0.1, 0.2, 0.4, 0.8])
    with pytest.raises(OptionError, match=r"^--out: .*'\.txt'; expected \.csv or \.json"):
        res.save(tmp_path / "t.txt")
    assert not (tmp_path / "t.txt").exists()
    res.save(tmp_path / "t.JSON")
    assert (tmp_path / "t.JSON").read_text().lstrip().startswith("{")
    assert np.array_equal(read_table(tmp_path / "t.JSON").k, [0.1, 0.2, 0.4, 0.8])


@pytest.mark.parametrize("argv", [
    ["mistune", "{small}", "--target-damping", "-1"],
    ["mistune", "{small}", "--target-damping", "1"],
    ["mistune", "{small}", "--target-damping", "0.002", "--cost-curve=-1.5,0.002"],
    ["montecarlo", "{small}", "--rms", "0.01", "--samples", "4", "--serial", "--pattern", "optimal",
     "--target-damping", "-1.2"],
])
def test_target_damping_outside_a_damping_ratio_is_refused(tmp_path, capsys, argv):
    """A design's target ζ̄ is a damping ratio, -1 < ζ̄ < 1 (1 is critical damping); outside it
    the design means nothing and is refused in the --OPTION form with the range (found by hand,
    session 7).  Negative targets inside it are real designs: they only reduce an instability
    (the seed's Fig. 11 cost curve; models/supersonic/seed_figures.py asks ζ̄ = -0.002)."""
    (tmp_path / "small.toml").write_text(SMALL_MODEL)
    err = _one_line_error(capsys, main([a.replace("{small}", str(tmp_path / "small.toml")) for a in argv]), "",
                          None, "is outside the range (-1, 1) (the least damping ratio ζ̄ the design buys")
    assert re.match(r"cascade-sim: error: --(target-damping|cost-curve): value -?[0-9.]+ is outside", err), err


def test_api_target_damping_outside_a_damping_ratio_is_refused(tmp_path):
    """The Python API paths of the above: ``cs.mistune`` (a numpy scalar shown as a number,
    not ``np.float64(-1.5)``) and the library's designs (``mt.optimal_mistuning``,
    ``mt.alternate_mistuning``).  ζ̄ = 0 (the flutter boundary) and a negative ζ̄ inside the
    range are accepted: a design that only reduces the instability (the seed's ζ̄ = -0.002)."""
    import cascade_sim as cs
    import cascade_sim.mistuning as mt
    from cascade_sim.aero import make_source
    from cascade_sim.config import load_model
    from cascade_sim.errors import AnalysisError, OptionError
    from cascade_sim.rotor import Rotor

    path = tmp_path / "small.toml"
    path.write_text(SMALL_MODEL)
    with pytest.raises(OptionError, match=r"^--target-damping: value -1\.5 is outside the range \(-1, 1\)"):
        cs.mistune(path, np.float64(-1.5))
    model = load_model(path)
    rotor, src = Rotor.from_model(model), make_source(model)
    for fn in (mt.optimal_mistuning, mt.alternate_mistuning):
        with pytest.raises(AnalysisError, match=r"^target_damping: value -1\.5 is outside the range \(-1, 1\)"):
            fn(rotor, src, -1.5, verify_pk=False)
    assert mt.alternate_mistuning(rotor, src, -0.002, verify_pk=False).margin >= -0.002 - 1e-9
    assert mt.alternate_mistuning(rotor, src, 0.0, verify_pk=False).margin >= -1e-9


@pytest.mark.parametrize("text, what", [("", "the file is empty;"),
                                        ("# a comment\n\n   \n", "the file is empty of tables and keys")])
@pytest.mark.parametrize("command", ["flutter", "run"])
def test_empty_input_file_says_it_is_empty(tmp_path, capsys, text, what, command):
    """An empty model file said "[rotor] missing table [rotor]" (found by hand, session 7):
    it says the file is empty, naming it (a scenario file the same)."""
    path = tmp_path / "e.toml"
    path.write_text(text)
    err = _one_line_error(capsys, main([command, str(path)]), "e.toml", None, what)
    assert "[rotor]" not in err or command == "flutter"
    assert "missing table" not in err, err


@pytest.mark.parametrize("method", ["pk", "fixed-k"])
def test_api_flutter_refuses_unknown_coordinates_for_every_method(tmp_path, method):
    """``cs.flutter(model, method="pk", coordinates="x")`` ran and ignored the typo (only
    fixed-k checked it; found by hand, session 7)."""
    import cascade_sim as cs
    from cascade_sim.errors import OptionError

    (tmp_path / "small.toml").write_text(SMALL_MODEL)
    with pytest.raises(OptionError, match="--coordinates: expected one of blade, travelling"):
        cs.flutter(str(tmp_path / "small.toml"), method=method, coordinates="travelling-wave")


def test_every_command_has_a_mistake_case():
    import argparse

    subs = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert set(subs.choices) == set(_MISTAKES)


# ------------------------------------------------------------------ results
def _run_small(tmp_path, scenario_text: str, name: str, out: Path, extra=()) -> int:
    (tmp_path / "small.toml").write_text(SMALL_MODEL)
    path = tmp_path / f"{name}.toml"
    path.write_text(scenario_text)
    return main(["run", str(path), "--out", str(out), "--quiet", *extra])


def _strict_load(path: Path):
    def no_constant(c):
        raise ValueError(f"non-standard JSON constant {c}")

    return json.loads(path.read_text(), parse_constant=no_constant)


def test_output_file_with_extension_and_usual_modes(tmp_path):
    """``file = "x.csv"`` wrote x.csv.csv; CSV/JSON/NPZ were mode 0600 while PNGs were 0644."""
    out = tmp_path / "out"
    text = _sub(_sub(IMPACT, r'^file = .*', 'file = "x.csv"\nformat = ["csv", "npz"]'), r"^plots = false", "")
    old = os.umask(0o022)
    try:
        assert _run_small(tmp_path, text, "x", out) == 0
    finally:
        os.umask(old)
    names = sorted(p.name for p in out.iterdir())
    assert names == ["x.csv", "x.npz", "x_blade_map.png", "x_spectrum.png", "x_summary.json", "x_time.png"]
    for p in out.iterdir():
        assert stat.S_IMODE(p.stat().st_mode) == 0o644, p.name


def test_summary_is_strict_json_and_a_manifest(tmp_path):
    """A growth rate with too few peaks is NaN: the summary says null (and why), never NaN."""
    out = tmp_path / "out"
    assert _run_small(tmp_path, IMPACT, "impact", out) == 0
    summary = _strict_load(out / "impact_summary.json")
    assert any(v is None for row in summary["summary"] for v in row.values())
    assert any("growth_rate" in k for k in summary["null_means_not_finite"])
    from cascade_sim.io_utils import sha256

    assert set(summary["manifest"]) == {"impact.csv"}
    for name, entry in summary["manifest"].items():
        assert sha256(out / name) == entry["sha256"] and (out / name).stat().st_size == entry["bytes"]


def test_rerun_replaces_the_set_and_removes_files_no_longer_written(tmp_path):
    out = tmp_path / "out"
    with_npz = _sub(IMPACT, r'^file = .*', 'file = "impact"\nformat = ["csv", "npz"]')
    assert _run_small(tmp_path, with_npz, "impact", out) == 0
    assert (out / "impact.npz").exists()
    assert _run_small(tmp_path, _sub(IMPACT, r"^peak = .*", "peak = 200.0"), "impact", out) == 0
    assert sorted(p.name for p in out.iterdir()) == ["impact.csv", "impact_summary.json"]


def test_ctrl_c_while_writing_leaves_previous_set_and_no_temporaries(tmp_path, monkeypatch, capsys):

    out = tmp_path / "out"
    assert _run_small(tmp_path, IMPACT, "impact", out) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    import cascade_sim.api.run as api_run

    monkeypatch.setattr(api_run, "transient_plots", interrupted)   # the name the run draws through
    text = _sub(_sub(IMPACT, r"^peak = .*", "peak = 300.0"), r"^plots = false", "plots = true")
    assert _run_small(tmp_path, text, "impact", out) == 130
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_interrupted_rub_writes_flagged_results_and_exits_130(tmp_path, monkeypatch):
    from cascade_sim.contact import RubMarcher

    step = RubMarcher._step
    calls = {"n": 0}

    def step_then_interrupt(self, *a, **k):
        calls["n"] += 1
        if calls["n"] == 60:
            raise KeyboardInterrupt
        return step(self, *a, **k)

    monkeypatch.setattr(RubMarcher, "_step", step_then_interrupt)
    monkeypatch.setenv("CASCADE_SIM_NO_KERNELS", "1")  # the Python loop, whose step is _step (the
    # compiled loop's interruption: tests/test_march_kernels.py)
    out = tmp_path / "out"
    assert _run_small(tmp_path, RUB, "rub", out) == 130
    summary = _strict_load(out / "rub_summary.json")
    assert summary["interrupted"] is True
    assert (out / "rub.csv").read_text().startswith("# interrupted")


def test_stale_temporaries_of_dead_processes_are_cleaned(tmp_path):
    from cascade_sim.io_utils import TMP_PREFIX, clean_stale

    dead = 2 ** 22 + 12345  # above the default pid_max (4194304): no such process
    (tmp_path / f"{TMP_PREFIX}{dead}-abc").mkdir()
    (tmp_path / f"{TMP_PREFIX}{dead}-abc" / "x.csv").write_text("1")
    (tmp_path / f"{TMP_PREFIX}{dead}-f.tmp").write_text("1")
    alive = tmp_path / f"{TMP_PREFIX}{os.getppid()}-other"
    alive.mkdir()
    (tmp_path / "user.txt").write_text("mine")
    removed = clean_stale(tmp_path)
    assert len(removed) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([alive.name, "user.txt"])


def test_write_json_never_writes_nan():
    from cascade_sim.io_utils import to_strict_json

    text = to_strict_json({"a": float("nan"), "b": [1.0, np.inf], "c": np.float64(2.0), "z": 1 + 2j})
    data = json.loads(text, parse_constant=lambda c: pytest.fail(c))
    assert data["a"] is None and data["b"] == [1.0, None] and data["c"] == 2.0 and data["z"] == [1.0, 2.0]
    assert data["null_means_not_finite"] == ["a", "b[1]"]


def test_table_with_a_missing_beta_block_is_refused(tmp_path):
    """Rows of one interblade phase lost from a file were papered over by periodic
    interpolation (with only a warning); a deliberately non-uniform grid is still read."""
    from cascade_sim.aero.table import AeroTable, read_table
    from cascade_sim.aero.theodorsen import TheodorsenAero
    from cascade_sim.errors import AeroError

    src = TheodorsenAero(-0.2)
    k = np.linspace(0.1, 1.0, 6)
    full = AeroTable.from_source(src, 2 * np.pi * np.arange(8) / 8, k)
    full.to_csv(tmp_path / "full.csv")
    lines = (tmp_path / "full.csv").read_text().splitlines(keepends=True)
    kept = [ln for ln in lines if not ln.startswith("135.0,")]
    assert len(kept) == len(lines) - k.size
    (tmp_path / "missing.csv").write_text("".join(kept))
    with pytest.raises(AeroError, match=r"\[beta_deg\].*135.*missing"):
        read_table(tmp_path / "missing.csv")
    odd = AeroTable.from_source(src, np.deg2rad([0.0, 10.0, 20.0, 45.0, 90.0, 180.0, 270.0]), k)
    odd.to_csv(tmp_path / "odd.csv")
    assert read_table(tmp_path / "odd.csv").beta.size == 7


def test_ctrl_c_during_a_plot_leaves_no_temporary(tmp_path, monkeypatch):
    """``flutter --plot``: a Ctrl-C while a PNG is being saved left ``*.tmp.png`` behind."""

    def interrupted_save(result, path, *a, **k):
        Path(path).with_name(Path(path).stem + ".tmp.png").write_bytes(b"partial")
        raise KeyboardInterrupt

    import cascade_sim.api.core as api_core

    monkeypatch.setattr(api_core, "s_plane", interrupted_save)   # the name flutter --plot draws through
    (tmp_path / "small.toml").write_text(SMALL_MODEL)
    (tmp_path / "plots").mkdir()
    (tmp_path / "plots" / "old.tmp.png").write_bytes(b"not ours")
    os.utime(tmp_path / "plots" / "old.tmp.png", (1e9, 1e9))  # from long before this command
    rc = main(["flutter", str(tmp_path / "small.toml"), "--method", "fixed-k", "--plot", str(tmp_path / "plots"),
               "--quiet"])
    assert rc == 130
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == ["old.tmp.png"]


def test_aero_cli_k_grid_size_refused(capsys, tmp_path):
    # a START:STOP:N grid above limits.MAX_K_POINTS is refused before np.linspace allocates it
    # (1e12 points would be 8 TB); N at the limit still parses
    from cascade_sim.api_run import parse_k
    from cascade_sim.limits import MAX_K_POINTS

    assert parse_k(f"0.1:1:{MAX_K_POINTS}").size == MAX_K_POINTS
    rc = main(["aero", str(ROOT / "models" / "fan14_incompressible.toml"), "--out", str(tmp_path / "a.csv"),
               "--k", "0.1:1:1000000000000", "--quiet"])
    _one_line_error(capsys, rc, "", None, "--k")


def test_negative_target_is_a_design_that_only_reduces_the_instability():
    """The seed's ζ̄ = -0.002 design and a cost curve from ζ̄ = -0.002 through ``cs.mistune``
    (what models/supersonic/seed_figures.py asks for Figs 11 and 14; a range check of this
    session refused it and broke ``make demo``, which no suite test ran).  Physics: fan14's
    tuned margin is below -0.002 (4 of 14 modes unstable, the seed's Fig. 10), so buying
    ζ̄ = -0.002 needs some mistuning, and less than buying ζ̄ = 0 (the cost curve rises with
    ζ̄, the seed's Fig. 11)."""
    import cascade_sim as cs

    res = cs.mistune(str(ROOT / "models" / "fan14_incompressible.toml"), -0.002, starts=1, verify_pk=False,
                     cost_curve_targets=[-0.002, 0.0], cost_curve_blades=(14,))
    d = res.data
    assert d["margin"] >= -0.002 - 1e-9 and d["psi"] > 0
    lo, hi = d["cost_curve"]["optimal"][14]
    assert 0 < lo < hi
