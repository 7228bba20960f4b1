"""`cascade-sim verify` / cs.verify (issue 27): the report's files, its verdicts, its exit status.

The cases' numbers are the test suite's own checks (tests/test_flutter.py, test_indicial.py, ...);
here the report machinery: every case passes or fails as its rows say, a broken case is a
failure (never a silent pass), a feature missing from the build is "not available" (not a
pass), the JSON is strict (no NaN: null with the reason), the exit status is 1 on a failure
and 2 on bad input, and the references have sources.  A few fast cases run for real.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import cascade_sim as cs
from cascade_sim.cli import main
from cascade_sim.verification import load_cases, select_cases
from cascade_sim.verification.references import REF
from cascade_sim.verification.registry import GROUPS, Outcome, Row, case, check, compare

# issue 22's compressible_time_domain case is in the full report only (its fan14 fit takes ~10 s)
FAST = ["theodorsen_sears", "weinig", "hp1", "trace_eq85"]


def _strict_load(text: str) -> dict:
    def refuse(name):
        raise ValueError(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("verify")
    return out, cs.verify(out, cases=FAST)


def test_fast_cases_pass_and_the_files_are_written(report):
    out, res = report
    data = _strict_load((out / "report.json").read_text())
    names = [c["name"] for c in data["cases"]]
    assert sorted(names) == sorted(FAST)
    status = {c["name"]: c["status"] for c in data["cases"]}
    for name in FAST:
        assert status[name] == "pass", (name, [c for c in data["cases"] if c["name"] == name])
    assert data["summary"]["all_passed"] is True and res.data["passed"] is True
    for c in data["cases"]:
        assert c["source"] and c["tolerance_reason"] and c["checks"]
        for r in c["rows"]:
            assert r["passed"] is True
            assert r["measure"] == "statement" or r["error"] is not None
        for f in c["figures"]:
            assert (out / "figures" / f).stat().st_size > 5000
    # the HP-1 row carries the reference number of references.py and our number within 1e-5
    hp1 = next(c for c in data["cases"] if c["name"] == "hp1")
    assert hp1["rows"][0]["reference"] == REF["hp1_flutter_speed"].value
    assert abs(hp1["rows"][0]["ours"] - 2.18391) < 1e-5
    md = (out / "report.md").read_text()
    for c in data["cases"]:
        assert f"## {c['title']}" in md
        for f in c["figures"]:
            assert f"(figures/{f})" in md
    html = (out / "report.html").read_text()
    assert '<meta name="viewport"' in html and "http://" not in html and "https://" not in html
    assert html.count('src="data:image/png;base64,') == sum(len(c["figures"]) for c in data["cases"])


def test_not_available_is_not_a_pass(tmp_path, monkeypatch):
    # a build without issue 22's complex-pole fits: the case says so and is not counted as a pass
    monkeypatch.setattr("cascade_sim.verification.cases_statespace.compressible_available",
                        lambda: "pretended missing for this test")
    cs.verify(tmp_path, cases=["compressible_time_domain"])
    data = _strict_load((tmp_path / "report.json").read_text())
    c = data["cases"][0]
    assert c["status"] == "not available" and c["passed"] is False and c["rows"] == []
    assert "not available in this build" in c["remarks"][0]
    assert data["summary"]["not available"] == 1  # reported apart: neither a pass nor a failure
    assert "NOT AVAILABLE" in (tmp_path / "report.html").read_text()
    assert not load_cases()["compressible_time_domain"].quick


@pytest.fixture
def temporary_cases(monkeypatch):
    """Register throw-away cases (a failing one, a raising one, one with a NaN) for the duration
    of a test; the registry is restored after it."""
    registry = dict(load_cases())   # every real case registered first (they import once)
    monkeypatch.setattr("cascade_sim.verification.registry.CASES", registry)
    monkeypatch.setattr("cascade_sim.verification.CASES", registry)

    @case("t_fail", "a failing case", "closed forms", "1 + 1", "arithmetic", "exact")
    def _fail(ctx):
        return Outcome([compare("1 + 1", 1 + 1, 3.0, 1e-12)])

    @case("t_raise", "a broken case", "closed forms", "nothing", "none", "none")
    def _raise(ctx):
        raise RuntimeError("boom")

    @case("t_nan", "a case with a NaN", "structure", "nothing", "none", "none")
    def _nan(ctx):
        return Outcome([Row("nan", math.nan, 1.0, math.nan, 1e-3), check("a statement", 3, "odd", True)])

    @case("t_pass", "a passing case", "structure", "2 = 2", "arithmetic", "exact")
    def _pass(ctx):
        return Outcome([compare("2", 2.0, 2.0, 0.0, "abs")])


def test_failed_or_broken_case_exits_1_and_json_stays_strict(temporary_cases, tmp_path, capsys):
    assert main(["verify", "--out", str(tmp_path), "--case", "t_pass", "--quiet"]) == 0
    assert main(["verify", "--out", str(tmp_path), "--case", "t_pass", "t_fail", "--quiet"]) == 1
    data = _strict_load((tmp_path / "report.json").read_text())
    fail = next(c for c in data["cases"] if c["name"] == "t_fail")
    assert fail["status"] == "fail" and fail["rows"][0]["error"] == pytest.approx(1 / 3)
    assert main(["verify", "--out", str(tmp_path), "--case", "t_raise", "--quiet"]) == 1
    data = _strict_load((tmp_path / "report.json").read_text())
    assert data["cases"][0]["status"] == "error" and "boom" in data["cases"][0]["remarks"][0]
    # a NaN error fails its row and is written as null with the reason
    assert main(["verify", "--out", str(tmp_path), "--case", "t_nan", "--quiet"]) == 1
    data = _strict_load((tmp_path / "report.json").read_text())
    row = data["cases"][0]["rows"][0]
    assert row["ours"] is None and row["error"] is None and row["passed"] is False
    assert "not finite" in row["null_reason"]
    assert "FAIL" in (tmp_path / "report.html").read_text()


def test_bad_input_exits_2(tmp_path, capsys):
    assert main(["verify", "--out", str(tmp_path), "--case", "no_such_case"]) == 2
    err = capsys.readouterr().err
    assert "--case" in err and "no_such_case" in err and "hp1" in err
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["verify", "--out", str(blocker), "--case", "hp1"]) == 2
    assert "--out" in capsys.readouterr().err


def test_chosen_cases_are_not_announced_as_the_full_report(tmp_path, capsys):
    """``verify --case hp1`` announced "(full: this takes minutes)" for one 0.1 s case (found
    by hand, session 7): the header says what was chosen."""
    assert main(["verify", "--out", str(tmp_path / "v"), "--case", "hp1"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first == "cascade-sim verify: 1 cases (chosen with --case)", first


def test_docs_table_names_every_case_and_marks_the_full_ones():
    """docs/verify.md's table of cases is the reader's list: it lacked statespace_vs_data and
    runup_speed_fits and called compressible_time_domain "not available" (session 7)."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "verify.md").read_text()
    table = text.split("## What each case gives", 1)[1].split("\n## ", 1)[0]
    assert "not available in this build\" until" not in table
    for c in load_cases().values():
        assert f"`{c.name}`" in table, c.name
        cell = table.split(f"`{c.name}`", 1)[1][:12]
        assert ("*full*" in cell) == (not c.quick), (c.name, cell)


def test_registry_covers_the_issue_and_quick_subset():
    # every group of the issue has a case; the slow ones are outside --quick; sources present
    CASES = load_cases()
    groups = {c.group for c in CASES.values()}
    assert groups == set(GROUPS)
    quick = [c.name for c in select_cases(None, quick=True)]
    full = [c.name for c in select_cases(None, quick=False)]
    assert set(quick) < set(full)
    assert {"rub_convergence", "fmi_validation", "seed_fig11_16"} <= set(full) - set(quick)
    for c in CASES.values():
        assert c.checks and c.source and c.tolerance_reason, c.name
    for name, r in REF.items():
        assert r.source, name
    # --case picks cases whatever --quick says, in report order
    assert [c.name for c in select_cases(["hp1", "theodorsen_sears"], quick=True)] == ["theodorsen_sears", "hp1"]


def test_list_prints_every_case(capsys):
    assert main(["verify", "--list"]) == 0
    out = capsys.readouterr().out
    for name in load_cases():
        assert name in out


def test_state_space_wave_check_can_fail():
    # The check of statespace_vs_data / compressible_time_domain goes through the state space, not
    # the fit's own report: a 4-lag fit of the incompressible fan meets it (measured 4e-5), the
    # 4-lag roger-opt fit of the supersonic fan's table does not (measured 0.73: real lag roots
    # cannot follow the acoustic branch points, issue 22), so the check is not one that cannot fail.
    from cascade_sim.verification.paths import MODELS
    from cascade_sim.verification.cases_statespace import wave_response_errors

    good, *_ = wave_response_errors(MODELS / "fan14_incompressible.toml", cs.fit(MODELS / "fan14_incompressible.toml"))
    assert good.max() < 1e-3
    with pytest.warns(UserWarning, match="misses its data"):
        bad_fit = cs.fit(MODELS / "fan14.toml", method="roger-opt")
    bad, *_ = wave_response_errors(MODELS / "fan14.toml", bad_fit)
    assert bad.max() > 0.3


def test_figures_have_titles_labels_legends_and_data(tmp_path):
    # every figure of these cases is checked from its data before it is saved: a title, both axis
    # labels with their quantity, a legend, and lines or bars that hold finite data
    from cascade_sim.verification.registry import Context, run_case

    seen = []

    class Recording(Context):
        def save(self, fig, path):
            for ax in fig.axes:
                seen.append((path.name, ax.get_title(), ax.get_xlabel(), ax.get_ylabel(), ax.get_legend(),
                             [ln.get_ydata() for ln in ax.get_lines()], len(ax.patches)))
            return super().save(fig, path)

    ctx = Recording(tmp_path, quick=True)
    for name in ("theodorsen_sears", "weinig", "gap_to_infinity", "seed_fig9_10"):
        assert run_case(load_cases()[name], ctx).status == "pass", name
    assert {s[0] for s in seen} == {"theodorsen_sears.png", "weinig.png", "gap_to_infinity.png",
                                    "seed_fig09.png", "seed_fig10.png"}
    for name, title, xl, yl, legend, lines, patches in seen:
        assert title and xl and yl and legend is not None, name
        data = [y for y in lines if len(y) > 1]
        assert data or patches, name
        for y in data:
            import numpy as np

            assert np.all(np.isfinite(np.asarray(y, dtype=float))), name
        assert (tmp_path / name).stat().st_size > 5000


def test_rerun_replaces_its_own_figures_only(tmp_path):
    # a second report in the same folder removes the figures the first one listed (none stale),
    # leaves other files alone, and leaves no temporary file behind
    assert main(["verify", "--out", str(tmp_path), "--case", "weinig", "--quiet"]) == 0
    assert (tmp_path / "figures" / "weinig.png").is_file()
    mine = tmp_path / "figures" / "mine.png"
    mine.write_bytes(b"not ours")
    assert main(["verify", "--out", str(tmp_path), "--case", "hp1", "--quiet"]) == 0
    assert not (tmp_path / "figures" / "weinig.png").exists() and mine.is_file()
    assert not list(tmp_path.rglob("*.tmp*"))


def test_registering_the_command_loads_no_case():
    # the parser (every command, verify included) is built without the cases, scipy or matplotlib:
    # `cascade-sim --help` stays fast; the cases load on first use (load_cases)
    import subprocess
    import sys

    code = ("import sys, cascade_sim.cli as c; c.build_parser(); "
            "print([m for m in ('scipy', 'matplotlib', 'cascade_sim.verification.cases_cascade') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_fan14_supersonic_figure_names_the_row_and_column_it_draws(tmp_path):
    """The full case's figure (cases_supersonic._figure) on a 1-DOF torsion rotor draws the
    moment per torsion (its only row); its label said "lift" for row 0 whatever the DOF.
    Checked from the figure's data: labels, the three data series and the cut-on lines."""
    from cascade_sim.verification import cases_supersonic as csu
    from cascade_sim.verification.registry import Context

    kept = {}

    class Keep(Context):
        def save(self, fig, path):
            kept["fig"] = fig
            return path

    class Part:                                  # a fit stand-in: Q_n(jk) = 1 + jk, every wave
        def evaluate(self, p):
            return np.broadcast_to((1 + p)[:, None, None, None], (p.size, 3, 1, 1))

    k = np.linspace(0.1, 1.0, 10)
    q = np.ones((k.size, 3, 1, 1), complex)
    ctx = Keep(figure_dir=tmp_path, quick=False)
    csu._figure(ctx, k, q, k[:-1] + 0.05, q[:-1], Part(), 2, 0, np.array([0.45, 0.8]), ("torsion",))
    ax = kept["fig"].axes[0]
    assert ax.get_ylabel() == "|k²A|, moment per torsion, wave 2"
    assert ax.get_xlabel() == "reduced frequency k = ωb/U" and "wave 2" in ax.get_title()
    labels = [ln.get_label() for ln in ax.get_lines()]
    assert labels[:3] == ["the fit (complex poles)", "operator at the fit's points", "operator at held-out k"]
    assert sorted(ln.get_xdata()[0] for ln in ax.get_lines()[3:]) == [0.45, 0.8]
    np.testing.assert_allclose(ax.get_lines()[0].get_ydata(), np.abs(1 + 1j * ax.get_lines()[0].get_xdata()))
    # the case's own call: a section blade has the rows (lift, moment) whatever its DOFs (a torsion
    # blade's moment row is row 1; with dofs alone, as main had it, the case raised IndexError)
    q2 = np.ones((k.size, 3, 2, 1), complex)

    class Part2:
        def evaluate(self, p):
            return np.broadcast_to((1 + p)[:, None, None, None], (p.size, 3, 2, 1))

    csu._figure(ctx, k, q2, k[:-1] + 0.05, q2[:-1], Part2(), 2, 1, np.array([0.45]), ("torsion",),
                ("lift", "moment"))
    assert kept["fig"].axes[0].get_ylabel() == "|k²A|, moment per torsion, wave 2"


def test_fan14_supersonic_held_out_points_near_the_cut_ons_are_not_fit_points():
    """The case's held-out points beside the cut-ons (cases_supersonic.near_cut_k): k_c ± d for
    every d of NEAR_CUT, inside (0, k_max], and none within SAME_K of a fit point (identity)."""
    from cascade_sim.verification import cases_supersonic as csu

    cuts = [np.array([0.3, 1.9]), np.array([0.01])]
    fit_k = [np.array([0.3 + csu.NEAR_CUT[0], 0.5])]
    k = csu.near_cut_k(cuts, 1.91, fit_k)
    want = sorted({round(c + s * d, 12) for c in (0.3, 1.9, 0.01) for d in csu.NEAR_CUT for s in (-1, 1)
                   if 0 < c + s * d <= 1.91} - {round(0.3 + csu.NEAR_CUT[0], 12)})
    np.testing.assert_allclose(k, want, rtol=0, atol=1e-12)
