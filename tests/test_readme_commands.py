"""The README's "your own model" commands, run as a new user would: in an empty folder with
a copy of the model and the scenario (its ``model`` pointed at the copy), every line of the
block exactly as printed.

Found by hand (session 7): the block wrote into ``out/mine`` of a folder without ``out/``,
and every command refused it (only the last folder of an output path is created,
docs/reliability.md), so the README's three commands failed as written outside the
repository.  The reference is the README's own text: what it says each command writes."""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
from pathlib import Path

from cascade_sim.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _own_model_block() -> list[list[str]]:
    text = (ROOT / "README.md").read_text()
    block = text.split("**Your own model", 1)[1].split("```sh", 1)[1].split("```", 1)[0]
    return [shlex.split(line.split("#", 1)[0]) for line in block.splitlines() if line.split("#", 1)[0].strip()]


def test_readme_own_model_commands_run_as_written(tmp_path, monkeypatch):
    shutil.copy(ROOT / "models" / "fan14_incompressible.toml", tmp_path / "my_rotor.toml")
    scen = (ROOT / "scenarios" / "flutter_onset.toml").read_text()
    scen, n = re.subn(r'^model = ".*"', 'model = "my_rotor.toml"', scen, flags=re.M)
    assert n == 1
    (tmp_path / "my_scenario.toml").write_text(scen)
    monkeypatch.chdir(tmp_path)
    lines = _own_model_block()
    assert [a[:2] for a in lines if a[0] == "cascade-sim"] == [["cascade-sim", "flutter"], ["cascade-sim", "fit"],
                                                               ["cascade-sim", "run"]]
    for argv in lines:
        if argv[0] == "cascade-sim":
            assert main(argv[1:] + ["--quiet"]) == 0, argv
        else:  # a shell step (mkdir)
            subprocess.run(argv, check=True, cwd=tmp_path)
    names = {p.name for p in (tmp_path / "out" / "mine").iterdir()}
    # flutter: "flutter speed, V-g, root loci"; fit: "the rational fit, against its data";
    # run: "the transient: CSV, plots, summary"
    assert {"fan14_incompressible_pk_vg_vf.png", "fan14_incompressible_pk_root_locus.png",
            "fan14_incompressible_fit_motion_beta0.png", "flutter_onset.csv",
            "flutter_onset_summary.json", "flutter_onset_time.png"} <= names, sorted(names)
