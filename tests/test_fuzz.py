"""Mutation fuzzing of the inputs (issue 11): hypothesis mutates the shipped model,
scenario and table files and the command-line arguments, runs the command in process and
asserts the one contract there is:

* exit 0 with valid outputs: strict JSON (no NaN/Infinity), CSV files that read back with
  only finite numbers, a result folder whose summary says ``"complete": true``; or
* exit 2 with exactly one line ``cascade-sim: error: FILE: [KEY] ...`` (or ``--OPTION: ...``);

nothing else: no traceback (any other exception fails the test), no other exit status.

The inputs (issue 23 added the newer families and commands): every shipped model (beam,
FE modes, modal table, cyclic modes, coupling springs, ``[speed]``, subsonic, supersonic)
mutated key by key and run by ``flutter``, ``aero`` and, where they apply, ``campbell``,
``modes`` and ``response``; the shipped scenarios; the CSV inputs (2-D and modal tables,
cyclic modes, FE modes) edited cell by cell (NaN, ±inf, 1e308, 5e-324, text) and
re-encoded (UTF-16/32, Latin-1, a UTF-8 BOM, CRLF, a NUL byte, empty, header only); model
files re-encoded the same way; hostile options of every command (huge counts, NaN,
negative seeds, special and missing output paths, a file that is not an FMU for
``cosim``); and Python API calls with one hostile argument, which must return or raise one
of our errors (a ``ValueError`` or ``TypeError`` subclass with a one-line message).

``CASCADE_FUZZ_EXAMPLES`` sets the number of examples (default 250: about 25 s on this
machine when idle, a minute when loaded).  CI runs derandomised so that a failure
reproduces; ``CASCADE_FUZZ_SEED`` picks another deterministic sequence.  To keep each example cheap the scenarios are shortened to 40
steps with a 2-lag Roger fit and no plots, and their model is the shipped compressor24
on Theodorsen's aerodynamics (tuned); everything else of the shipped files is kept.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import tempfile
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, Phase, given, settings, strategies as st  # noqa: E402

from cascade_sim.cli import main  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = int(os.environ.get("CASCADE_FUZZ_EXAMPLES", "250"))
SEED = os.environ.get("CASCADE_FUZZ_SEED")

# ------------------------------------------------------------------ a small TOML writer


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        out = []
        for c in v:
            if c in '"\\':
                out.append("\\" + c)
            elif ord(c) < 32 or ord(c) == 127:
                out.append(f"\\u{ord(c):04x}")
            else:
                out.append(c)
        return '"' + "".join(out) + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else _toml_value(k)


def to_toml(doc: dict) -> str:
    lines = []
    for name, table in doc.items():
        if isinstance(table, list) and table and all(isinstance(t, dict) for t in table):
            for t in table:
                lines.append(f"[[{_key(name)}]]")
                lines += [f"{_key(k)} = {_toml_value(v)}" for k, v in t.items()]
        elif isinstance(table, dict):
            lines.append(f"[{_key(name)}]")
            lines += [f"{_key(k)} = {_toml_value(v)}" for k, v in table.items()]
        else:
            lines.insert(0, f"{_key(name)} = {_toml_value(table)}")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ the inputs
def _load(path: Path) -> dict:
    return tomllib.loads(path.read_text())


_FILE_KEYS = {"aero": "file", "structure": "file", "stations": "file", "blade": "file"}


def _absolute(doc: dict, base: Path) -> dict:
    """The document with its file references made absolute (it is written elsewhere)."""
    for table, key in _FILE_KEYS.items():
        t = doc.get(table)
        if isinstance(t, dict) and isinstance(t.get(key), str) and not Path(t[key]).is_absolute():
            t[key] = str(base / t[key])
    return doc


MODELS = {p.name: _absolute(_load(p), p.parent) for p in sorted((ROOT / "models").glob("*.toml"))}
MODELS["fan14_supersonic.toml"] = _absolute(_load(ROOT / "models" / "supersonic" / "fan14_supersonic.toml"),
                                            ROOT / "models" / "supersonic")
# the FE-modes blade: the beam's stations with its modes exported as CSV (models/fan_blade_modes.csv)
MODES_MODEL = json.loads(json.dumps(MODELS["fan_blade_beam.toml"]))
MODES_MODEL["blade"] = {"model": "modes", "file": "modes.csv", "mass": 2.7909, "structural_damping": 0.002}
SCENARIOS = {p.name: _load(p) for p in sorted((ROOT / "scenarios").glob("*.toml"))}

FAST_MODEL = dict(MODELS["compressor24.toml"])
FAST_MODEL.pop("mistuning", None)
FAST_MODEL["aero"] = {"model": "theodorsen"}


def _fast_scenario(doc: dict) -> dict:
    doc = json.loads(json.dumps(doc))
    sc = doc.setdefault("scenario", {})
    sc["duration"] = 40 * sc["time_step"]
    sc["model"] = "fast.toml" if "compressor24" in sc.get("model", "") else "airfoil.toml"
    doc["fit"] = {"method": "roger", "lags": 2}
    doc.setdefault("output", {})["plots"] = False
    for d in doc.get("disturbance", []):
        for key in ("start", "time", "strike_delay"):  # (time, strike_delay: a blade loss)
            if key in d:
                d[key] = min(d[key], 10 * sc["time_step"])
        if "depth_times" in d:
            d["depth_times"] = [t * 40 * sc["time_step"] / max(d["depth_times"]) for t in d["depth_times"]]
        if d.get("kind") in ("impact", "blade_loss") and "duration" in d:
            d["duration"] = 8 * sc["time_step"]
    return doc


HOSTILE = [0, -1, 1, 2, 10**18, -(10**18), 0.0, -0.0, -1.0, 1e-308, 5e-324, 1e308, -1e308, 1e9, 1e-9,
           math.nan, math.inf, -math.inf, True, "", "x", "../x", "/abs/x", "a\x00b", "y" * 300, "a.b",
           [], [0], [1e308], [-1.0, 1.0], [[1.0]], [[[[[]]]]], ["*"], {"a": 1}]
FACTORS = [1e-9, 1e-3, 0.1, 0.5, 0.999, 1.001, 2.0, 10.0, 1e3, 1e9]


def _paths(doc: dict):
    """(table, index-or-None, key) of every value of a document."""
    out = []
    for name, table in doc.items():
        if isinstance(table, list):
            for i, t in enumerate(table):
                out += [(name, i, k) for k in t]
        elif isinstance(table, dict):
            out += [(name, None, k) for k in table]
    return out


@st.composite
def mutated(draw, doc: dict) -> dict:
    doc = json.loads(json.dumps(doc))
    for _ in range(draw(st.integers(1, 2))):
        paths = _paths(doc)
        what = draw(st.sampled_from(["value", "value", "scale", "delete", "unknown"]))
        if not paths or what == "unknown":
            table = draw(st.sampled_from(sorted(doc) or ["x"]))
            target = doc.setdefault(table, {})
            target = target[0] if isinstance(target, list) and target else target
            if isinstance(target, dict):
                target[draw(st.sampled_from(["bogus", "k_points", "n_panels", "max_steps", "phases"]))] = \
                    draw(st.sampled_from(HOSTILE))
            continue
        name, i, key = draw(st.sampled_from(paths))
        table = doc[name] if i is None else doc[name][i]
        if what == "delete":
            del table[key]
        elif what == "scale" and isinstance(table[key], (int, float)) and not isinstance(table[key], bool):
            v = table[key] * draw(st.sampled_from(FACTORS))
            table[key] = int(v) if isinstance(table[key], int) and abs(v) < 2**62 else float(v)
        elif what == "scale" and isinstance(table[key], list) and table[key]:
            j = draw(st.integers(0, len(table[key]) - 1))
            x = table[key][j]
            if isinstance(x, (int, float)) and not isinstance(x, bool):
                table[key][j] = x * draw(st.sampled_from(FACTORS))
        else:
            table[key] = draw(st.sampled_from(HOSTILE))
    return doc


def _table_text() -> str:
    from cascade_sim.aero.table import AeroTable
    from cascade_sim.aero.theodorsen import TheodorsenAero

    k = np.linspace(0.05, 2.0, 12)
    with tempfile.TemporaryDirectory() as d:
        AeroTable.from_source(TheodorsenAero(0.2), 2 * np.pi * np.arange(14) / 14, k).to_csv(Path(d) / "t.csv")
        return (Path(d) / "t.csv").read_text()


TABLE = _table_text()
TABLE_MODEL = json.loads(json.dumps(MODELS["fan14_incompressible.toml"]))
TABLE_MODEL["aero"] = {"model": "table", "file": "t.csv"}


@st.composite
def table_edits(draw) -> list[tuple]:
    """Edits of the table's lines (drawn as small tuples so that a failure prints short)."""
    n = len(TABLE.splitlines())
    return [(draw(st.sampled_from(["drop", "dup", "cell", "cell", "swap", "truncate"])), draw(st.integers(0, n - 1)),
             draw(st.integers(0, 13)), draw(st.sampled_from(["nan", "inf", "1e308", "-1e308", "", "x", "0", "-5",
                                                              "360", "1e-308", "1,2"])))
            for _ in range(draw(st.integers(1, 2)))]


def edit_table(edits: list[tuple]) -> str:
    return edit_lines(TABLE, edits)


def edit_lines(text: str, edits: list[tuple]) -> str:
    lines = text.splitlines()
    for what, i, j, value in edits:
        if not lines:
            break
        i = min(i, len(lines) - 1)
        if what == "drop":
            del lines[i]
        elif what == "dup":
            lines.insert(i, lines[i])
        elif what == "swap" and i + 1 < len(lines):
            lines[i], lines[i + 1] = lines[i + 1], lines[i]
        elif what == "truncate":
            lines[i] = lines[i][: j * len(lines[i]) // 14]
        else:
            cells = lines[i].split(",")
            cells[min(j, len(cells) - 1)] = value
            lines[i] = ",".join(cells)
    return "\n".join(lines) + "\n"


#: the CSV inputs of the newer families: (file name, shipped text, model document, command)
CSV_INPUTS = {
    "cyclic": ("c.csv", (ROOT / "models" / "tables" / "cyclic_modes_section12.csv").read_text(),
               "cyclic12.toml", "structure", ["modes", "--aero", "none"]),
    "modal_table": ("t.csv", (ROOT / "models" / "tables" / "fan_blade_modal.csv").read_text(),
                    "fan_blade_modal_table.toml", "aero", ["flutter", "--method", "fixed-k"]),
    "modes": ("modes.csv", (ROOT / "models" / "fan_blade_modes.csv").read_text(), None, "blade",
              ["campbell", "--speeds", "0:3000:500"]),
}
ENCODINGS = ["utf-16", "utf-32", "latin-1", "bom", "empty", "header", "nul", "crlf"]


def encode_text(text: str, how: str | None) -> bytes:
    """A mutation of a text file's bytes: another encoding, a BOM, empty, header only, a NUL."""
    if how is None:
        return text.encode("utf-8")
    if how in ("utf-16", "utf-32"):
        return text.encode(how)
    if how == "latin-1":
        return ("# é\n" + text).encode("latin-1")
    if how == "bom":
        return b"\xef\xbb\xbf" + text.encode("utf-8")
    if how == "empty":
        return b""
    if how == "header":
        lines = [ln for ln in text.splitlines() if ln.strip()]
        head = next((i for i, ln in enumerate(lines) if not ln.startswith("#")), 0)
        return ("\n".join(lines[: head + 1]) + "\n").encode("utf-8")
    if how == "nul":
        return text.encode("utf-8")[:200] + b"\x00" + text.encode("utf-8")[200:]
    return text.replace("\n", "\r\n").encode("utf-8")


@st.composite
def csv_case(draw):
    """A CSV input of a newer family, edited cell by cell (NaN, extreme values...) and/or re-encoded."""
    name = draw(st.sampled_from(sorted(CSV_INPUTS)))
    text = CSV_INPUTS[name][1]
    n = len(text.splitlines())
    edits = [(draw(st.sampled_from(["drop", "dup", "cell", "cell", "cell", "swap", "truncate"])),
              draw(st.integers(0, n - 1)), draw(st.integers(0, 13)),
              draw(st.sampled_from(["nan", "inf", "-inf", "1e308", "-1e308", "", "x", "0", "-5", "1e6", "1e-300",
                                    "5e-324", "1,2"])))
             for _ in range(draw(st.integers(0, 2)))]
    how = draw(st.sampled_from([None, None, *ENCODINGS]))
    return name, edits, how


HUGE = ["1e308", "-1", "nan", "inf", "0", "1e9", "1e-300", "1.5", "a", ""]
FAMILY_FLAGS = {
    "campbell": (["fan_blade_beam.toml", "fan_blade_modal_table.toml"], [
        [], ["--speeds", "0:1e308:1"], ["--speeds", "0:1e7:1"], ["--speeds", "0:1e9:1e-3"], ["--speeds", "5:1:1"],
        ["--speeds", "a:b:c"], ["--speeds", "0:nan:1"], ["--engine-orders", "1e308"], ["--engine-orders", "0"],
        ["--engine-orders", "1.5"], ["--engine-orders", ",".join(["1"] * 2000)], ["--json", "{dir}"],
        ["--plot", "{file}"], ["--json", "/proc/x.json"], ["--json", "{out}/no/x.json"],
        ["--plot", "{out}/no/such/dir"]]),
    "modes": (["cyclic12.toml", "bladed_disk24.toml"], [
        ["--aero", "none"], ["--aero", "none", "--seed", "-1", "--scatter", "0.01"],
        ["--aero", "none", "--scatter", "nan"], ["--aero", "none", "--scatter", "1e308"],
        ["--aero", "none", "--scatter", "-1"], ["--aero", "none", "--rpm", "1e308"], ["--aero", "none", "--rpm", "-1"],
        ["--aero", "none", "--rpm", "nan"], ["--aero", "none", "--engine-orders", "1000000000"],
        ["--aero", "none", "--json", "/proc/x.json"], ["--aero", "none", "--json", "{dir}"],
        ["--aero", "none", "--plot", "{file}"], ["--aero", "none", "--json", "{out}/no/x.json"]]),
    "response": (["cyclic12.toml"], [
        ["--engine-order", "1"], ["--engine-order", "-1"], ["--engine-order", "100000"],
        ["--engine-order", "1", "--sweep", "1:2:1000000000"], ["--engine-order", "1", "--sweep", "nan:1:10"],
        ["--engine-order", "1", "--sweep", "1e308:1e309:5"], ["--engine-order", "1", "--samples", "-5"],
        ["--engine-order", "1", "--rms", "nan"], ["--engine-order", "1", "--scatter", "1e308"],
        ["--engine-order", "1", "--dof", "bogus"], ["--engine-order", "1", "--seed", "-3", "--scatter", "0.01"],
        ["--engine-order", "1", "--json", "/proc/x.json"], ["--engine-order", "1", "--json", "{dir}"]]),
    "cosim": ([], [["--fmu", "{file}"], ["--fmu", "{dir}"], ["--fmu", "{out}/none.fmu"], ["--fmu", "{file}", "--comm-step", "nan"],
                   ["--fmu", "{file}", "--out", "/proc/x"]]),
}

FLAGS = st.sampled_from([
    [], ["--velocity", "1e308"], ["--velocity", "1e-9"], ["--velocity", "-1"], ["--velocity", "nan"],
    ["--velocity", "200"], ["--sweep-velocity", "0.5:3:1e-9"], ["--sweep-velocity", "100:300:50"],
    ["--sweep-velocity", "3:1:1"], ["--sweep-velocity", "1e-300:1e308:1e307"], ["--sweep-velocity", "a:b:c"],
    ["--lags", "0"], ["--lags", "1000000"], ["--json", "{dir}"], ["--plot", "{file}"], ["--json", "{out}/r.json"],
])


# ------------------------------------------------------------------ the contract
LINE = re.compile(r"^cascade-sim: error: (--[a-z-]+: .+|\S.*?: \[.+?\] .+|\S.*?: lines? \d+.+|\S.*?: (not valid TOML|cannot read|the file is empty).+)$")
# (a table file's "key" is its line: "t.csv: line 35: ...")


def _check_outputs(folder: Path) -> None:
    # a beam/FE-mode model's `aero` output is a modal table (read_table refuses those since
    # the reshape): read either kind with the one reader that takes both
    from cascade_sim.aero.modal_table import read_coefficient_table as read_table

    for p in folder.rglob("*"):
        if p.relative_to(folder).parts[0] == "in":
            continue
        if p.suffix == ".json":
            json.loads(p.read_text(), parse_constant=lambda c: pytest.fail(f"{p.name}: JSON constant {c}"))
        elif p.suffix == ".csv" and p.name.endswith("_aero.csv"):
            read_table(p)
        elif p.suffix == ".csv":
            rows = [ln for ln in p.read_text().splitlines() if ln and not ln.startswith("#")]
            data = np.array([[float(v) for v in ln.split(",")] for ln in rows[1:]])
            assert data.size and np.all(np.isfinite(data)), f"{p.name}: non-finite values"
    for p in folder.rglob("*_summary.json"):
        assert json.loads(p.read_text())["complete"] is True


def _run(argv: list[str], folder: Path) -> None:
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rc = main(argv)
    text = err.getvalue().strip()
    if rc == 0:
        _check_outputs(folder)
        return
    assert rc == 2, f"exit {rc}: {argv}\n{text}"
    lines = text.splitlines()
    assert len(lines) == 1, f"{argv}: {len(lines)} lines:\n{text}"
    assert LINE.match(lines[0]), f"{argv}: not 'file: [key]' or '--option:':\n{lines[0]}"


def _workspace() -> tuple[tempfile.TemporaryDirectory, Path]:
    tmp = tempfile.TemporaryDirectory(prefix="cascade-fuzz-")
    d = Path(tmp.name)
    (d / "fast.toml").write_text(to_toml(FAST_MODEL))
    (d / "airfoil.toml").write_text(to_toml(MODELS["airfoil.toml"]))
    (d / "a_dir").mkdir()
    (d / "a_file").write_text("x")
    return tmp, d


def _fill(argv: list[str], d: Path) -> list[str]:
    return [a.replace("{dir}", str(d / "a_dir")).replace("{file}", str(d / "a_file")).replace("{out}", str(d / "out"))
            for a in argv]


API_HOSTILE = [None, 0, -1, 1, 2, 1.5, 4, 1e308, -1e308, 1e-300, math.nan, math.inf, "4", "a", True, [], [1.0],
               [math.nan], [0.1, 0.2, 0.3], [1e308], {"a": 1}, object()]


@st.composite
def api_call(draw):
    """(function name, keyword arguments) of a Python API call with one hostile argument."""
    fn, params = draw(st.sampled_from([
        ("fit", ["lags", "k_max", "noise", "method", "steady"]),
        ("aero_table", ["k"]),
        ("campbell", ["speeds", "engine_orders"]),
        ("montecarlo", ["rms", "samples", "engine_order", "seed", "amplitude"]),
        ("mistune", ["target_damping", "starts", "seed", "scatter_rms"]),
        ("flutter", ["velocity", "sweep_velocity", "method"]),
        ("modes", ["rpm", "scatter", "seed", "engine_orders"]),
    ]))
    return fn, draw(st.sampled_from(params)), draw(st.sampled_from(range(len(API_HOSTILE))))


def _api_run(fn: str, param: str, which: int) -> None:
    """The API's contract: a result, or one of our errors (a ValueError or TypeError), never another exception."""
    import cascade_sim as cs
    from cascade_sim.errors import CascadeSimError

    value = API_HOSTILE[which]
    model = {"campbell": "fan_blade_beam.toml", "modes": "cyclic12.toml"}.get(fn, "fan14_incompressible.toml")
    path = ROOT / "models" / model
    base = {"fit": dict(method="roger", lags=2), "aero_table": dict(k=[0.1, 0.5]), "campbell": dict(speeds=[0.0, 1000.0]),
            "montecarlo": dict(rms=0.01, samples=4, parallel=False, engine_order=None),
            "mistune": dict(target_damping=0.01, starts=1, verify_pk=False),
            "flutter": dict(method="fixed-k"), "modes": dict(aero="none")}[fn]
    kwargs = {**base, param: value}
    args = []
    if fn == "mistune":
        args = [kwargs.pop("target_damping")]
    if fn == "montecarlo":
        args = [kwargs.pop("rms"), kwargs.pop("samples")]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            getattr(cs, fn)(path, *args, **kwargs)
    except CascadeSimError as exc:
        assert isinstance(exc, (ValueError, TypeError)), f"{fn}({param}={value!r}): {type(exc).__name__}"
        assert str(exc) and "\n" not in str(exc).strip(), f"{fn}({param}={value!r}): {exc!r}"


# no shrinking: an example costs up to a second, and the failing input is printed as drawn
_settings = settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=SEED is None,
                     suppress_health_check=list(HealthCheck), print_blob=True,
                     phases=[Phase.explicit, Phase.generate])


#: the commands of a mutated model: every model gets the first three, a model with [speed]
#: also campbell, one with [coupling]/[structure] also modes and response
MODEL_COMMANDS = [["flutter", "--method", "fixed-k"], ["flutter", "--method", "tuned"],
                  ["aero", "--k", "0.1:1:5", "--out", "{out}/m_aero.csv"]]


def _commands(doc: dict) -> list[list[str]]:
    out = list(MODEL_COMMANDS)
    if "speed" in doc:
        out.append(["campbell", "--speeds", "0:3000:500"])
    if "coupling" in doc or "structure" in doc:
        out += [["modes", "--aero", "none"], ["response", "--engine-order", "1", "--sweep", "100:200:20"]]
    return out


@st.composite
def case(draw):
    target = draw(st.sampled_from(["model", "model", "scenario", "scenario", "table", "flags", "csv", "family",
                                   "family", "encoding", "api"]))
    if target == "model":
        name = draw(st.sampled_from(sorted(MODELS)))
        doc = MODELS[name]
        cmd = draw(st.sampled_from(_commands(doc)))
        if name == "fan14_supersonic.toml":  # its flutter analysis costs ~10 s: the table at one k only
            cmd = ["aero", "--k", "0.5", "--out", "{out}/m_aero.csv"]
        return target, draw(mutated(doc)), cmd, []
    if target == "csv":
        return target, draw(csv_case()), None, []
    if target == "family":
        cmd = draw(st.sampled_from(sorted(FAMILY_FLAGS)))
        names, flags = FAMILY_FLAGS[cmd]
        return target, draw(st.sampled_from(names)) if names else None, [cmd], draw(st.sampled_from(flags))
    if target == "encoding":  # a model file in another encoding (or empty, or with a NUL)
        name = draw(st.sampled_from(sorted(MODELS)))
        return target, (name, draw(st.sampled_from(ENCODINGS))), ["flutter", "--method", "tuned"], []
    if target == "api":
        return target, draw(api_call()), None, []
    if target == "scenario":
        name = draw(st.sampled_from(sorted(SCENARIOS)))
        return target, draw(mutated(_fast_scenario(SCENARIOS[name]))), ["run"], []
    if target == "table":
        return target, draw(table_edits()), ["flutter", "--method", "fixed-k"], []
    return target, None, draw(st.sampled_from([["flutter", "--method", "fixed-k"], ["flutter", "--method", "pk"]])), \
        draw(FLAGS)


@pytest.mark.slow
@_settings
@given(case())
def test_fuzz_inputs_exit_0_with_valid_outputs_or_2_with_one_line(c):
    target, doc, cmd, flags = c
    tmp, d = _workspace()
    with tmp:
        if target == "scenario":
            (d / "s.toml").write_text(to_toml(doc))
            argv = ["run", str(d / "s.toml"), "--out", str(d / "out"), "--quiet"]
        elif target == "table":
            (d / "t.csv").write_text(edit_table(doc))
            (d / "m.toml").write_text(to_toml(TABLE_MODEL))
            argv = [cmd[0], str(d / "m.toml"), *cmd[1:], "--quiet"]
        elif target == "csv":
            name, edits, how = doc
            fname, text, model_name, table, cmd = CSV_INPUTS[name]
            (d / "in").mkdir()  # inputs, not checked as outputs
            (d / "in" / fname).write_bytes(encode_text(edit_lines(text, edits), how))
            mdoc = json.loads(json.dumps(MODELS[model_name] if model_name else MODES_MODEL))
            mdoc[table]["file"] = str(d / "in" / fname)
            (d / "m.toml").write_text(to_toml(mdoc))
            argv = [cmd[0], str(d / "m.toml"), *cmd[1:], "--quiet"]
        elif target == "encoding":
            name, how = doc
            (d / "m.toml").write_bytes(encode_text(to_toml(MODELS[name]), how))
            argv = [cmd[0], str(d / "m.toml"), *cmd[1:], "--quiet"]
        elif target == "api":
            _api_run(*doc)
            return
        elif target == "family":
            if cmd[0] == "cosim":
                (d / "s.toml").write_text(to_toml(_fast_scenario(SCENARIOS["casing_rub.toml"])))
                argv = ["cosim", str(d / "s.toml"), *_fill(flags, d), "--quiet"]
            else:
                (d / "m.toml").write_text(to_toml(MODELS[doc]))
                argv = [cmd[0], str(d / "m.toml"), *_fill(flags, d), "--quiet"]
        else:
            model = to_toml(doc) if doc is not None else (ROOT / "models" / "fan14_incompressible.toml").read_text()
            (d / "m.toml").write_text(model)
            argv = [cmd[0], str(d / "m.toml"), *_fill(cmd[1:], d), *_fill(flags, d), "--quiet"]
        _run(argv, d)


if SEED is not None:  # a different deterministic sequence, e.g. CASCADE_FUZZ_SEED=7
    test_fuzz_inputs_exit_0_with_valid_outputs_or_2_with_one_line = hypothesis.seed(int(SEED))(
        test_fuzz_inputs_exit_0_with_valid_outputs_or_2_with_one_line)
