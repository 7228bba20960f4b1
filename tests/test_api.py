"""The Python API (``import cascade_sim as cs``): docstrings of every public name, the same
JSON as the command line, paths and loaded models alike, and physics checks of the calls
that are more than a wrapper (the rotor's state-space model, the one-call build)."""

from __future__ import annotations

import inspect
import json
import math
import re
import tomllib
import types

import numpy as np
import pytest

import cascade_sim as cs
from cascade_sim.cli import main
from cascade_sim.config import model_from_dict
from cascade_sim.errors import AnalysisError, CascadeSimError, ModelError, OptionError
from conftest import MODELS

ROOT = MODELS.parent


# ---------------------------------------------------------------------------- docstrings
def _target(name: str):
    """The object documented for a public name."""
    obj = getattr(cs, name)
    assert not isinstance(obj, types.ModuleType), f"cs.{name} is a module"
    return obj


def _sections(doc: str) -> set[str]:
    """numpydoc section titles: a line followed by a line of dashes of the same length."""
    lines = inspect.cleandoc(doc).splitlines()
    return {a.strip() for a, b in zip(lines, lines[1:]) if b.strip() and set(b.strip()) == {"-"}
            and len(b.strip()) == len(a.strip())}


@pytest.mark.parametrize("name", cs.__all__)
def test_every_public_name_has_a_numpydoc_docstring(name):
    # As python-control's docstring test: a summary line, a Parameters section naming every
    # parameter of the signature, a Returns section (classes: Parameters or Attributes).
    obj = _target(name)
    doc = obj.__doc__
    assert doc and doc.strip(), f"cs.{name} has no docstring"
    sections = _sections(doc)
    if inspect.isclass(obj):
        assert sections & {"Parameters", "Attributes"}, f"cs.{name}: no Parameters/Attributes section"
        for meth_name, meth in vars(obj).items():
            if not meth_name.startswith("_") and inspect.isfunction(meth):
                assert "Returns" in _sections(meth.__doc__ or ""), f"cs.{name}.{meth_name}: no Returns section"
        return
    assert {"Parameters", "Returns"} <= sections, f"cs.{name}: sections {sorted(sections)}"
    text = inspect.cleandoc(doc).split("Parameters\n----------", 1)[1].split("Returns\n-------", 1)[0]
    for p in inspect.signature(obj).parameters:
        bare = p.lstrip("*")
        assert re.search(rf"(^|[ ,*]){re.escape(bare)}\b", text, re.M), f"cs.{name}: parameter {p} not documented"


def test_fitting_loads_no_python_control():
    """A rational fit needs no python-control: importing the fit's modules (statespace,
    statespace_poles, the API's fit) leaves ``control`` unloaded; it costs ~1.3 s of
    ``cascade-sim fit`` (measured with -X importtime: 1.30 s of 3.5 s on fan14) and is imported
    where a StateSpace is built (rotor_statespace, aero_statespace)."""
    import subprocess
    import sys

    code = ("import sys, cascade_sim.statespace, cascade_sim.statespace_poles, cascade_sim.api.core; "
            "import cascade_sim.statespace as s; print('control' in sys.modules, callable(s.rotor_statespace))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "True"]


def test_all_lists_the_names_of_the_namespace_and_loads_them_lazily():
    # every name in __all__ resolves; importing the package (and the CLI) loads none of the
    # analyses, nor scipy or matplotlib (the command line starts fast)
    import subprocess
    import sys

    code = ("import sys, cascade_sim, cascade_sim.cli; "
            "print([m for m in ('cascade_sim.stability.flutter', 'cascade_sim.api', 'scipy', 'matplotlib', 'control') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
    for name in cs.__all__:
        assert getattr(cs, name) is not None
    assert set(cs.__all__) <= set(dir(cs))
    assert {"load_model", "load_scenario", "build", "flutter", "fit", "rotor_statespace", "simulate",
            "export_fmu", "mistune", "montecarlo", "campbell"} <= set(cs.__all__)
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        cs.nonexistent  # noqa: B018


def test_flutter_is_a_plain_function_and_the_numerics_a_module():
    # cs.flutter is the API function (no callable module, issue 21); the eigen-analyses are the
    # module cascade_sim.stability.flutter, and the analysis returns what that module computes.
    from cascade_sim.stability import flutter as fl

    assert isinstance(cs.flutter, types.FunctionType) and cs.flutter.__module__ == "cascade_sim.api.core"
    assert isinstance(fl, types.ModuleType) and not callable(fl) and callable(fl.pk)
    import cascade_sim

    assert cascade_sim.flutter is cs.flutter  # importing the numerics does not rebind the name
    res = cs.flutter(MODELS / "fan14_incompressible.toml", method="fixed-k")
    b = cs.build(MODELS / "fan14_incompressible.toml")
    direct = fl.fixed_k(b.rotor, b.source)
    np.testing.assert_allclose(np.sort_complex(res.analysis.s), np.sort_complex(direct.s), rtol=0, atol=0)


# ---------------------------------------------------------------------------- API == CLI
def _cli_json(tmp_path, argv: list[str]) -> dict:
    path = tmp_path / "cli.json"
    assert main([*argv, "--json", str(path), "--quiet"]) == 0
    return json.loads(path.read_text())


@pytest.mark.parametrize("argv,call", [
    # 1-DOF tuned rotor, built-in aerodynamics, one velocity
    (["flutter", "fan14_incompressible.toml", "--method", "fixed-k"], lambda m: cs.flutter(m, method="fixed-k")),
    # 2-DOF mistuned rotor, a user's table, a p-k sweep
    (["flutter", "compressor24_table.toml", "--method", "pk", "--sweep-velocity", "120:240:40"],
     lambda m: cs.flutter(m, method="pk", sweep_velocity="120:240:40")),
    (["fit", "compressor24_table.toml", "--lags", "3"], lambda m: cs.fit(m, lags=3)),
    (["campbell", "fan_blade_beam.toml", "--engine-orders", "1,2,3"],
     lambda m: cs.campbell(m, engine_orders=[1, 2, 3])),
    (["mistune", "fan14_incompressible.toml", "--target-damping", "0", "--pattern", "alternate"],
     lambda m: cs.mistune(m, 0.0, pattern="alternate")),
])
def test_result_json_is_the_json_the_command_writes(tmp_path, argv, call):
    # The command is a thin layer over the call: the same fields and numbers (the same
    # deterministic computation, so exact equality), text identical to the file.
    model = str(MODELS / argv[1])
    cli = _cli_json(tmp_path, [argv[0], model, *argv[2:]])
    res = call(model)
    assert json.loads(res.to_json()) == cli
    res.to_json(tmp_path / "api.json")
    assert (tmp_path / "api.json").read_text() == (tmp_path / "cli.json").read_text()


def test_result_to_json_checks_its_path_as_the_command_does(tmp_path):
    # Result.to_json(path) and the command's --json are one writer (io_utils.write_json):
    # a missing parent folder is refused (not created), a folder is refused, nothing is
    # left behind; a good path gets the text to_json returns
    res = cs.Result("x", {"a": 1.0, "b": float("nan")})
    for bad, why in ((tmp_path / "missing" / "r.json", "does not exist"), (tmp_path, "is a folder")):
        with pytest.raises(OptionError, match=why) as e:
            res.to_json(bad)
        assert str(e.value).startswith("path: ")
    assert not (tmp_path / "missing").exists() and list(tmp_path.iterdir()) == []
    text = res.to_json(tmp_path / "r.json")
    assert (tmp_path / "r.json").read_text() == text
    assert json.loads((tmp_path / "r.json").read_text())["b"] is None
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]


def test_the_command_prints_the_results_summary(tmp_path, capsys):
    # `cascade-sim flutter` prints the report of cs.flutter, then the files it wrote
    model = str(MODELS / "fan14_incompressible.toml")
    assert main(["flutter", model, "--method", "pk", "--json", str(tmp_path / "f.json")]) == 0
    out = capsys.readouterr().out.rstrip("\n").split("\n")
    res = cs.flutter(model, method="pk")
    assert out == res.lines + [f"wrote {tmp_path / 'f.json'}"]
    assert res.summary() == "\n".join(res.lines) and str(res) == res.summary()


def test_a_loaded_model_and_its_path_give_the_same_result():
    path = MODELS / "compressor24.toml"
    model = cs.load_model(path)
    a = cs.flutter(path, method="fixed-k")
    b = cs.flutter(model, method="fixed-k")
    assert a.modes == b.modes and a.model == str(path)
    built = cs.build(model)
    c = cs.flutter(built, method="fixed-k")
    assert c.modes == a.modes


def test_result_fields_read_as_attributes_and_items_and_plots_are_written(tmp_path):
    res = cs.flutter(MODELS / "fan14_incompressible.toml", method="pk", sweep_velocity="100:300:50")
    assert res.flutter_velocity == res["flutter_velocity"] == res.data["flutter_velocity"]
    assert "modes" in res and "sweep" in res.keys()
    with pytest.raises(AttributeError, match="no field 'nope'"):
        res.nope  # noqa: B018
    files = res.plot(tmp_path / "figs")
    assert files and all(p.is_file() and p.stat().st_size > 1000 for p in files)
    assert "flutter result" in repr(res)


def test_to_json_is_strict():
    # A non-finite number in a result is written as null, its key listed (no NaN in JSON)
    res = cs.Result("x", {"a": float("nan"), "b": [1.0, math.inf]})
    data = json.loads(res.to_json(), parse_constant=lambda c: pytest.fail(f"non-standard constant {c}"))
    assert data == {"a": None, "b": [1.0, None], "null_means_not_finite": ["a", "b[1]"]}


# ---------------------------------------------------------------------------- physics
def _tuned_untouched(name: str, **blade) -> "cs.Built":
    data = tomllib.loads((MODELS / name).read_text())
    data.pop("mistuning", None)
    data["blade"].update(blade)
    return cs.build(model_from_dict(data, file=name, base_dir=MODELS))


def test_rotor_statespace_in_vacuum_has_the_blades_natural_frequencies():
    # Closed form. 1-DOF (fan14, torsion, g = 0): every pole is ±i·2π·f_α.  2-DOF typical
    # section (compressor24, g = 0): ω² are the roots of (ω_h² - ω²)(ω_α² - ω²) = ω⁴ x_α²/r_α²
    # (the coupled mass matrix [[1, x_α], [x_α, r_α²]]).  Tolerance: eigenvalue rounding.
    fan = _tuned_untouched("fan14_incompressible.toml")
    sys = cs.rotor_statespace(fan.model, aero=False)
    p = sys.poles()
    np.testing.assert_allclose(np.abs(p.imag), 2 * np.pi * 200.0, rtol=1e-9)
    np.testing.assert_allclose(p.real, 0.0, atol=1e-6)
    comp = _tuned_untouched("compressor24.toml", structural_damping=0.0)
    p = cs.rotor_statespace(comp.model, aero=False).poles()
    wh, wa, xa, ra = 2 * np.pi * 120.0, 2 * np.pi * 310.0, 0.1, 0.5
    w2 = np.roots([1 - xa ** 2 / ra ** 2, -(wh ** 2 + wa ** 2), wh ** 2 * wa ** 2])
    want = np.sort(np.sqrt(w2.real))
    got = np.unique(np.round(np.abs(p.imag[p.imag > 0]), 6))
    np.testing.assert_allclose(got, want, rtol=1e-9)


def test_rotor_statespace_poles_are_the_statespace_flutter_eigenvalues():
    # Two routes to one model: the poles of cs.rotor_statespace (fit given as cs.fit's
    # result) and cs.flutter(method="statespace") with the same fit options (1e-8: the
    # eigen-solver's rounding on 48 modes; lag roots are excluded by the flutter method).
    path = MODELS / "compressor24.toml"
    fit = cs.fit(path, lags=4)
    sys = cs.rotor_statespace(path, fit)
    res = cs.flutter(path, method="statespace", fit_options={"lags": 4})
    b = cs.build(path)
    s = res.analysis.s * b.rotor.omega_ref          # rad/s
    poles = sys.poles()
    for si in s:
        assert np.min(np.abs(poles - si)) <= 1e-8 * abs(si)
    # with no fit given, rotor_statespace fits the same way (roger-opt, 4 lags)
    again = cs.rotor_statespace(path)
    np.testing.assert_allclose(np.sort_complex(again.poles()), np.sort_complex(poles), rtol=1e-10)


def test_build_with_a_velocity_is_the_model_at_that_velocity():
    b = cs.build(MODELS / "fan14_incompressible.toml", velocity=100.0)
    assert b.rotor.velocity == 100.0 and b.model.flow.velocity == 100.0
    direct = cs.flutter(MODELS / "fan14_incompressible.toml", method="fixed-k", velocity=100.0)
    assert cs.flutter(b, method="fixed-k").modes == direct.modes


# ---------------------------------------------------------------------------- bad input
def test_bad_input_raises_our_errors_naming_what_is_wrong(tmp_path):
    # a wrong type is a TypeError of ours (issue 23), naming the parameter
    from cascade_sim.errors import InputTypeError

    with pytest.raises(InputTypeError, match="model: expected a model file path or a loaded Model, got int"):
        cs.flutter(42)
    with pytest.raises(ModelError, match="cannot read model file"):
        cs.load_model(tmp_path / "missing.toml")
    with pytest.raises(OptionError, match="sweep_velocity: expected increasing positive velocities"):
        cs.flutter(MODELS / "fan14_incompressible.toml", sweep_velocity=[200.0, 100.0])
    with pytest.raises(AnalysisError, match="fit: expected a RotorFit"):
        cs.rotor_statespace(MODELS / "fan14_incompressible.toml", fit="roger")
    with pytest.raises(OptionError, match="--lags: 30 is not in"):
        cs.fit(MODELS / "fan14_incompressible.toml", lags=30)
    with pytest.raises(OptionError, match="--engine-orders: value 1.5 is not a whole number"):
        cs.campbell(MODELS / "fan_blade_beam.toml", engine_orders=[1.5])
    with pytest.raises(ModelError, match="duration"):
        cs.load_scenario(ROOT / "scenarios" / "wagner_step.toml", duration=-1.0)
    assert issubclass(ModelError, CascadeSimError)


def test_load_scenario_with_changes_and_simulate(tmp_path):
    # a shortened run: its time axis ends at the new duration; the summary and files as `run`
    scen = cs.load_scenario(ROOT / "scenarios" / "flutter_onset.toml", duration=0.01)
    assert scen.duration == 0.01 and cs.load_scenario(ROOT / "scenarios" / "flutter_onset.toml").duration == 0.2
    run = cs.simulate(scen)
    assert run.history.time[-1] == pytest.approx(0.01, abs=scen.time_step)
    assert run["interrupted"] is False and len(run["summary"]) == scen.model.blades
    files = run.save(tmp_path / "run")
    assert files[-1].name.endswith("_summary.json") and all(f.is_file() for f in files)
    assert json.loads(files[-1].read_text())["summary"] == json.loads(run.to_json())["summary"]


def test_montecarlo_result_is_the_commands_json_but_for_the_wall_time(tmp_path):
    # the same seeded samples (serial both): every field equal but the run's own timing
    model = str(MODELS / "fan14_incompressible.toml")
    cli = _cli_json(tmp_path, ["montecarlo", model, "--rms", "0.002", "--samples", "40", "--serial"])
    res = cs.montecarlo(model, 0.002, 40, parallel=False)
    api = json.loads(res.to_json())
    assert set(api) == set(cli)
    differ = {k for k in api if api[k] != cli[k]}
    assert differ <= {"seconds", "cpu_seconds"}, differ
    assert res["samples"] == 40 and res.p_flutter == cli["p_flutter"]
