"""The worked examples (examples/*.py) run, small (CASCADE_SIM_EXAMPLE_SMALL=1), and write
their figures; the numbers they print are checked where an independent value exists."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = sorted(p for p in (ROOT / "examples").glob("*.py") if not p.name.startswith("_"))

#: figures each example must write (in OUT/<example name>/)
FIGURES = {
    "flutter_boundary_table": ["flutter_boundary.png", "compressor24_table_pk_vg_vf.png"],
    "controller_interconnect": ["damping_vs_gain.png", "gust_pulse_response.png"],
    "casing_rub_map": ["rub_map.png", "run/casing_rub_summary.json"],
    "mistuning_robustness": ["robustness.png", "fan14_incompressible_mistune_pattern.png", "fan14_incompressible_mc_margin.png"],
    "fmu_fmpy": ["fmu_step_response.png", "hp1_section.fmu"],
    "campbell_beam": ["fan_blade_beam_campbell.png", "campbell.json"],
}


def test_every_example_is_listed():
    assert sorted(p.stem for p in EXAMPLES) == sorted(FIGURES)


def _run(path: Path, out: Path) -> str:
    env = dict(os.environ, CASCADE_SIM_EXAMPLE_SMALL="1", MPLBACKEND="Agg",
               PYTHONPATH=os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]))
    p = subprocess.run([sys.executable, str(path), str(out)], capture_output=True, text=True, env=env,
                       timeout=300, cwd=ROOT)
    assert p.returncode == 0, f"{path.name} failed:\n{p.stdout[-2000:]}\n{p.stderr[-3000:]}"
    return p.stdout


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs_and_writes_its_figures(path, tmp_path):
    out = _run(path, tmp_path)
    for name in FIGURES[path.stem]:
        f = tmp_path / path.stem / name
        assert f.is_file() and f.stat().st_size > 1000, f"{path.stem}: {name} missing or empty"
    if path.stem == "fmu_fmpy":
        # the FMU marches the state-space model's exact zero-order-hold step: rounding only
        err = float(re.search(r"max \|Δα\| / max \|α\| = (\S+)", out).group(1))
        assert err < 1e-9
    if path.stem == "controller_interconnect":
        # the open loop is the fan's flutter: its least damping ratio (the rational-fit model's
        # eigenvalue) against the p-k margin of the frequency-domain aerodynamics, a second
        # method; 3e-4: the fit's error at the mode's k (1e-2 of |ζ|, about 1e-4 seen)
        import cascade_sim as cs

        z0 = float(re.search(r"open loop least damping ratio (\S+);", out).group(1))
        pk = cs.flutter(ROOT / "models" / "fan14_incompressible.toml", method="pk").analysis.margin
        assert z0 < 0 and abs(z0 - pk) < 3e-4
    if path.stem == "flutter_boundary_table":
        # the table was sampled from the flat-plate theory with 1 % relative noise on every
        # coefficient (models/tables/make_example_cfd.py, NOISE = 0.01), so the boundaries agree
        # to that noise level, 1 %; measured: 0.07 % (185.46 vs 185.59 m/s, both sweep steps)
        u = [float(v) for v in re.findall(r"flutter at U = (\S+) m/s", out)]
        assert len(u) == 2 and abs(u[0] - u[1]) < 0.01 * u[1]
