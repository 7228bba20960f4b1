"""The user's own table in the time domain (issue 10): fits on the data's own k range, the
steady limit, the valid range, noise, and the path table → fit → state space → scenario → FMU."""

from __future__ import annotations

import math
import warnings

import control as ct
import numpy as np
import pytest

from cascade_sim.stability import flutter as fl
from cascade_sim.aero import make_source
from cascade_sim.aero.flatplate import FlatPlateCascade
from cascade_sim.aero.indicial import wagner
from cascade_sim.aero.table import AeroTable
from cascade_sim.aero.theodorsen import TheodorsenAero
from cascade_sim.config import model_from_dict
from cascade_sim.errors import FitWarning, ModelError, RangeWarning
from cascade_sim.fitdata import steady_trend
from cascade_sim.rotor import Rotor
from cascade_sim.scenario import scenario_from_dict
from cascade_sim.simulation import simulate
from cascade_sim.stability.statespace_eigen import statespace_evaluator
from cascade_sim.statespace import aero_statespace, fit_rotor_aero, rotor_statespace
from cascade_sim.transforms import interblade_phases

from conftest import airfoil_dict, compressor_dict

K_CFD = np.round(np.arange(1, 31) * 0.05, 10)        # k = 0.05 ... 1.5, as CFD gives it (no k = 0)


def _noisy(table: AeroTable, level: float, seed: int) -> AeroTable:
    rng = np.random.default_rng(seed)
    n = (rng.standard_normal(table.data.shape) + 1j * rng.standard_normal(table.data.shape)) / np.sqrt(2)
    return AeroTable(table.beta_deg, table.k, table.data * (1 + level * n), elastic_axis=table.elastic_axis,
                     gust_reference=table.gust_reference, degrees=True)


@pytest.fixture(scope="module")
def compressor6():
    """A tuned 6-blade bending-torsion compressor rotor, its exact cascade and the cascade
    tabulated on k = 0.05 ... 1.5 (ℓ-notation), plus the p-k flutter speed on the exact cascade."""
    m = model_from_dict(compressor_dict(n=6, mist=False))
    rotor, src = Rotor.from_model(m), make_source(m)
    table = AeroTable.from_source(src, interblade_phases(6), K_CFD, convention="ell")
    ref = fl.sweep(rotor, src, [150.0, 200.0, 250.0], "pk")
    return m, rotor, src, table, ref.flutter_velocity


@pytest.fixture(scope="module")
def airfoil():
    m = model_from_dict(airfoil_dict())
    return m, Rotor.from_model(m), TheodorsenAero(-0.5)


# ------------------------------------------------------------------------------- grids
def test_fit_stays_on_the_tables_grid(compressor6):
    # The failure: every time-domain path asked the table for k = 0, 0.002, ... and
    # for the gust up to ~5.  Now the fit grid is the table's own points (plus the k = 0
    # anchor of the steady limit), and the model says it is valid to the table's k_max.
    m, rotor, _, table, _ = compressor6
    with warnings.catch_warnings():
        warnings.simplefilter("error", FitWarning)
        rf = fit_rotor_aero(rotor, table)
    for f, g in ((rf.motion, rf.motion_grid), (rf.gust, rf.gust_grid)):
        assert f.k[0] == 0.0 and np.array_equal(f.k[1:], K_CFD)
        assert g.steady == "continued" and g.k_data == (0.05, 1.5)
    assert rf.k_max == rf.gust_k_max == 1.5 and rf.finite_data
    # valid circular frequency k_max U / b
    assert rf.valid_frequency(150.0, 0.04) == pytest.approx(1.5 * 150.0 / 0.04, rel=1e-15)
    # a steady plunge makes no steady force: those columns are zero at k = 0 exactly
    assert np.all(rf.motion.evaluate(np.zeros(1))[0][..., 0] == 0)


def test_explicit_k_max_beyond_the_table_warns_and_is_cut(compressor6):
    _, rotor, _, table, _ = compressor6
    with pytest.warns(FitWarning, match=r"k_max = 3 lies beyond the data \(\[0.05, 1.5\]\)"):
        rf = fit_rotor_aero(rotor, table, k_max=3.0, lags=2)
    assert rf.k_max == 1.5
    rf = fit_rotor_aero(rotor, table, k_max=1.0, lags=2)        # a k_max inside the data cuts the grid
    assert rf.motion.k.max() == pytest.approx(1.0) and rf.k_max == pytest.approx(1.0)


def test_k2l_table_from_zero_to_four_gets_through(compressor6):
    # The issue: a k²ℓ table from k = 0 to 4 stopped because the gust fit asked for ~5.
    _, rotor, src, _, _ = compressor6
    table = AeroTable.from_source(src, interblade_phases(6), np.linspace(0.0, 4.0, 41), convention="k2l")
    rf = fit_rotor_aero(rotor, table)
    assert rf.gust_k_max == 4.0 and rf.motion_grid.steady == "table"
    # the table's own k = 0 row against the quadratic trend of its points k = 0.1 ... 0.4: the
    # trend misses the k² ln k wake terms, O(k²|ln k|) ≈ 2-3 % at this spacing (measured 2.6 %)
    assert rf.steady_vs_trend["motion"] < 0.05


# ------------------------------------------------------------------------------- steady limit
@pytest.mark.parametrize("src,bound", [(TheodorsenAero(-0.2), 6e-3), (FlatPlateCascade(0.9, 45.0, elastic_axis=-0.2), 8e-2)])
def test_polynomial_trend_recovers_the_steady_limit(src, bound):
    # The "extrapolate" choice: quadratic trend of Re L_r over the 4 lowest points (k = 0.05 ...
    # 0.2).  Exact Q(0) from the operator.  The trend misses the k² ln k (wake) terms, which
    # at k = 0.05 are O(k²|ln k|) ≈ 0.7 % of the coefficients: measured 4.9e-3 of max |Q(0)|
    # for Theodorsen.  The cascade (s/c 0.9, ξ 45°) has low-k structure below the data: for
    # β ≠ 0 the wakes' influence fades once k ≪ |β| b cos ξ / s (≈ 0.1 at β = 15°), so the
    # trend from k ≥ 0.05 misses it: measured 5.9e-2.  (Why "auto" uses the fit's own
    # continuation, and why a table for the time domain should start at low k.)
    beta = interblade_phases(24)
    q = src.k2l(beta, K_CFD).transpose(1, 0, 2, 3)
    exact = src.k2l(beta, [0.0])[:, 0]
    err = np.abs(steady_trend(K_CFD, q) - exact).max() / np.abs(exact).max()
    assert err < bound


def test_steady_keys_complete_a_table(tmp_path, airfoil):
    # [aero] steady_lift_slope / steady_moment_slope: Theodorsen's C_Lα = 2π, C_Mα = π(a + ½)
    # about the elastic axis give exactly its k = 0 coefficients (thin-airfoil theory).
    m, rotor, th = airfoil
    a = -0.5
    AeroTable.from_source(th, [0.0], K_CFD, convention="ell").to_csv(tmp_path / "t.csv")
    d = {"rotor": {"blades": 1}, "blade": dict(vars(m.blade)), "flow": {"density": 1.2, "velocity": 20.0},
         "aero": {"model": "table", "file": "t.csv", "steady_lift_slope": 2 * math.pi,
                  "steady_moment_slope": math.pi * (a + 0.5)}}
    d["blade"] = {k: d["blade"][k] for k in ("semi_chord", "elastic_axis", "static_unbalance",
                                              "radius_of_gyration", "bending_frequency", "torsion_frequency")}
    d["blade"].update(dofs=["bending", "torsion"], mass_ratio=100.0)
    model = model_from_dict(d, file="m.toml", base_dir=tmp_path)
    table = make_source(model)
    assert table.steady_origin == "keys" and table.k[0] == 0.0
    np.testing.assert_allclose(table.k2l([0.0], [0.0]), th.k2l([0.0], [0.0]), atol=1e-14)
    rf = fit_rotor_aero(rotor, table)
    assert rf.motion_grid.steady == "keys"
    # the given limit agrees with the data's trend: measured 3.4e-3 (the quadratic trend of the
    # 4 lowest points, k = 0.05..0.2, misses Theodorsen's k ln k term by that much); 1e-2 keeps 3x margin
    assert rf.steady_vs_trend["motion"] < 1e-2
    # wrong number of values, one key without the other: errors name the key
    d["aero"]["steady_lift_slope"] = [1.0, 2.0]
    with pytest.raises(Exception, match="steady_lift_slope"):
        make_source(model_from_dict(d, file="m.toml", base_dir=tmp_path))
    del d["aero"]["steady_lift_slope"]
    with pytest.raises(ModelError, match=r"\[aero.steady_lift_slope\] missing key"):
        model_from_dict(d, file="m.toml", base_dir=tmp_path)


# ------------------------------------------------------------------------------- flutter
def test_statespace_flutter_from_a_table_without_k0(compressor6):
    # Issue 10, item 4: the cascade sampled only on k ∈ [0.05, 1.5]: state-space flutter speed
    # within 0.5 % of p-k on the exact cascade (measured −0.20 %: the fit's rms error 5e-4 and
    # its k = 0 continuation).
    m, rotor, _, table, u_ref = compressor6
    ev = statespace_evaluator(m, table)
    sw = fl.sweep(rotor, table, [150.0, 200.0, 250.0], "statespace", evaluate=ev)
    assert abs(sw.flutter_velocity / u_ref - 1) < 5e-3


@pytest.mark.parametrize("noise", [None, 0.01])
def test_statespace_flutter_from_a_noisy_table(compressor6, noise):
    # The same table with 1 % relative noise: flutter speed within 1 % (measured −0.25 % and,
    # with the noise level declared, −0.39 %), every pole stable, no FitWarning.
    m, rotor, _, table, u_ref = compressor6
    noisy = _noisy(table, 0.01, seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error", FitWarning)
        ev = statespace_evaluator(m, noisy, noise=noise)
        sw = fl.sweep(rotor, noisy, [150.0, 200.0, 250.0], "statespace", evaluate=ev)
    assert abs(sw.flutter_velocity / u_ref - 1) < 1e-2
    for f in (ev.fit.motion, ev.fit.gust):
        assert np.all(f.influence_fit.lag_roots > 0)
    assert np.linalg.eigvals(rotor_statespace(rotor.with_flow(velocity=150.0), ev.fit).A).real.max() < 0
    if noise:
        rep = ev.fit.report()
        assert 0.5 < rep["motion"]["rms_over_noise"] < 1.5   # the residual sits at the noise floor


# ------------------------------------------------------------------------------- indicial
@pytest.mark.parametrize("level,lags,bound", [(0.0, 4, 5e-4), (0.0, 6, 1e-4), (0.01, 4, 2e-2)])
def test_wagner_from_a_table_without_k0(airfoil, level, lags, bound):
    # Theodorsen tabulated on k ∈ [0.05, 1.5] (the isolated airfoil, the cascade's s/c → ∞
    # limit): the plunge-ramp lift of the fitted operator against the exact Wagner function
    # (cascade_sim.aero.indicial) for s ≥ 1.  Measured 3.4e-4 (4 lags) and 2e-5 (6 lags) for the
    # clean table; with 1 % noise 9.5e-3 — the ramp's long-time lift is the low-k slope of
    # Q_hh, which the noise perturbs at its own level (bound 2× the noise).  A steady value
    # anchored on the polynomial trend instead drifts to 10 % (tested below).
    m, rotor, th = airfoil
    table = AeroTable.from_source(th, [0.0], K_CFD, convention="ell")
    if level:
        table = _noisy(table, level, seed=1)
    a = aero_statespace(rotor, fit_rotor_aero(rotor, table, lags=lags))
    b, U, rho, hdot = 0.5, 20.0, 1.2, 0.1
    T = np.linspace(0.0, 0.5, 2001)
    u = np.zeros((a.ninputs, T.size))
    u[a.input_labels.index("motion_h_dot[0]")] = hdot
    y = ct.forced_response(a, T, u).outputs[0] / (2 * math.pi * rho * U * b * hdot)
    s = U * T / b
    on = s >= 1
    assert np.max(np.abs(y[on] / wagner(s[on]) - 1)) < bound


def test_polynomial_steady_anchor_makes_the_plunge_ramp_drift(airfoil):
    # Why "auto" does not anchor on the polynomial trend: Q_hh(0) comes out 0.0098 instead of
    # 0 and the ramp's lift grows without bound (> 5 % off Wagner at s = 19).
    m, rotor, th = airfoil
    table = AeroTable.from_source(th, [0.0], K_CFD, convention="ell")
    rf = fit_rotor_aero(rotor, table, steady="extrapolate")
    assert rf.motion_grid.steady == "extrapolated"
    assert abs(rf.motion.evaluate(np.zeros(1))[0][0, 0, 0]) > 5e-3


# ------------------------------------------------------------------------------- valid range
def test_scenario_beyond_the_tables_range_warns_with_the_frequency(tmp_path, compressor6):
    # A table with k_max = 1 and a scenario exciting 3× that frequency: the warning names it.
    m, rotor, src, _, _ = compressor6
    k = np.round(np.arange(1, 21) * 0.05, 10)
    AeroTable.from_source(src, interblade_phases(6), k, convention="ell").to_csv(tmp_path / "t1.csv")
    d = compressor_dict(n=6, mist=False)
    d["aero"] = {"model": "table", "file": "t1.csv"}
    model = model_from_dict(d, file="m.toml", base_dir=tmp_path)
    f_lim = 1.0 * 150.0 / 0.04 / (2 * math.pi)          # k_max U / (2π b) = 596.8 Hz
    scen = scenario_from_dict({"scenario": {"duration": 0.01, "time_step": 2e-5}, "fit": {"lags": 2},
                               "disturbance": [{"kind": "impact", "blades": [0], "dof": "bending",
                                                "shape": "half_sine", "peak": 1.0,
                                                "duration": 5.0 / (3 * f_lim)}]},
                              model=model, file="s.toml")
    with pytest.warns(RangeWarning) as rec:
        simulate(scen)
    msg = str(rec[0].message)
    assert f"{3 * f_lim:.6g} Hz" in msg and f"{f_lim:.6g} Hz" in msg and "disturbance[0]" in msg
    # inside the range: no warning
    scen = scenario_from_dict({"scenario": {"duration": 0.01, "time_step": 2e-5}, "fit": {"lags": 2},
                               "disturbance": [{"kind": "impact", "blades": [0], "dof": "bending",
                                                "shape": "half_sine", "peak": 1.0,
                                                "duration": 5.0 / (0.5 * f_lim)}]},
                              model=model, file="s.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RangeWarning)
        simulate(scen)


def test_statespace_warns_when_a_blade_mode_leaves_the_fit(compressor6):
    # The fit is valid for ω ≤ k_max U/b: at U = 150 m/s and k_max = 1.5 that is 895 Hz, above
    # both blade frequencies (≈ 320 Hz); at U = 40 m/s it is 239 Hz, below the torsion mode.
    m, rotor, _, table, _ = compressor6
    rf = fit_rotor_aero(rotor, table, lags=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RangeWarning)
        rotor_statespace(rotor, rf)
    with pytest.warns(RangeWarning, match=r"valid for U ≥ 5\d\.\d+ m/s"):
        rotor_statespace(rotor.with_flow(velocity=40.0), rf)


def test_evaluate_points_leaves_out_only_the_refused_points():
    """fitdata.evaluate_points (the per-point fallback of evaluate_on_grid and of the verify
    cases): an evaluator that refuses a batch holding k = 0.3 or 0.7 gives every other point
    its own value (here the closed form 1/(1 + jk)), the refused ones listed with their message."""
    from cascade_sim import fitdata
    from cascade_sim.errors import AeroError

    def ev(k):
        k = np.asarray(k, float)
        if np.any(np.isin(k, (0.3, 0.7))):
            raise AeroError(f"k = {k[np.isin(k, (0.3, 0.7))][0]}: near a singularity")
        return 1.0 / (1.0 + 1j * k)[:, None]

    k = np.array([0.1, 0.3, 0.5, 0.7, 0.9])
    ok, rows, refused = fitdata.evaluate_points(ev, k)
    assert list(ok) == [0.1, 0.5, 0.9] and [r[0] for r in refused] == [0.3, 0.7]
    assert refused[0][1] == "k = 0.3"
    np.testing.assert_allclose(rows[:, 0], 1.0 / (1.0 + 1j * ok), rtol=0, atol=0)
    ok2, rows2, ref2 = fitdata.evaluate_points(ev, np.array([0.1, 0.5]))      # no refusal: one call
    assert ref2 == [] and rows2.shape == (2, 1)
