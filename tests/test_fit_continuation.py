"""The k = 0 value of a complex-pole fit from data without k = 0, and ``auto`` on a table that
states its Mach number (issue 22 deliverable 6: the fit's cost).

The complex-pole family anchors a table without k = 0 at the data's rational continuation
(issue 10's steady handling).  That value now comes from AAA interpolation across p = 0 on
the lowest points (:mod:`cascade_sim.rfa.continuation`) instead of a whole order search with
A0 free.  Checked against the exact k = 0 value of the operator each table was made from,
never against the fit."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from cascade_sim import statespace_poles as sp
from cascade_sim.aero import make_source
from cascade_sim.aero.table import AeroTable
from cascade_sim.aero.theodorsen import TheodorsenAero
from cascade_sim.config import load_model, model_from_dict
from cascade_sim.errors import AeroError
from cascade_sim.rfa.continuation import continuation_at_zero
from cascade_sim.rotor import FORCE_SIGN, Rotor
from cascade_sim.rotorfit import RotorFit, rotor_aero_data
from cascade_sim.statespace import fit_rotor_aero
from cascade_sim.transforms import interblade_phases

from conftest import airfoil_dict, compressor_dict

MODELS = Path(__file__).resolve().parents[1] / "models"
K_CFD = np.round(np.arange(1, 31) * 0.05, 10)        # k = 0.05 ... 1.5, as CFD gives it (no k = 0)


def _airfoil():
    m = model_from_dict(airfoil_dict())
    return Rotor.from_model(m), TheodorsenAero(-0.5)


def _rel(a, b, data):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(data)))


def test_theodorsen_steady_value_from_a_table_starting_at_005():
    # Theodorsen tabulated on k = 0.05 ... 1.5 against its closed-form k = 0 value (the steady
    # lift and moment slopes, TheodorsenAero at k = 0).  The coefficients have k² ln k wake
    # terms, not rational: the interpolant across (−0.05j, 0.05j) misses them by a little,
    # measured 1.9e-3 (motion) and 3.0e-3 (gust) of max |Q|; the order search's own
    # continuation (A0 free, 1 % fit) misses by 2.6e-2 and 2.4e-2 (measured), which this bound
    # would fail.
    rotor, th = _airfoil()
    table = AeroTable.from_source(th, [0.0], K_CFD, convention="ell")
    q = rotor_aero_data(rotor, table, K_CFD)
    exact = rotor_aero_data(rotor, th, np.zeros(1))[0]
    for cols in (slice(0, 2), slice(2, 3)):
        q0 = continuation_at_zero(K_CFD, q[..., cols], 0.01)
        assert q0 is not None
        assert _rel(q0, exact[..., cols], q[..., cols]) < 4e-3


def test_flat_plate_cascade_steady_value_is_recovered():
    # The incompressible flat-plate cascade (6 blades, bending-torsion) tabulated from k = 0.05:
    # the interpolant reproduces the operator's k = 0 value to rounding (measured 1.9e-15 of
    # max |Q|); the order search's continuation was 1.3e-3 off (measured).
    m = model_from_dict(compressor_dict(n=6, mist=False))
    rotor, src = Rotor.from_model(m), make_source(m)
    table = AeroTable.from_source(src, interblade_phases(6), K_CFD, convention="ell")
    q = rotor_aero_data(rotor, table, K_CFD)
    exact = rotor_aero_data(rotor, src, np.zeros(1))[0]
    q0 = continuation_at_zero(K_CFD, q, 0.01)
    assert q0 is not None and _rel(q0, exact, q) < 1e-8
    # the realness condition: the blade-coordinate influence coefficients at k = 0 are real
    L = np.fft.ifft(q0, axis=0)
    assert np.max(np.abs(L.imag)) < 1e-12 * np.max(np.abs(L))


def test_fan14_table_steady_value_against_its_supersonic_operator():
    # fan14's shipped table (k = 0.02 ...) against the supersonic operator it was made from,
    # at k = 0 for every β ≠ 0 (β = 0, k = 0 is the operator's unique-incidence point, not
    # defined).  The table's points carry the operator's image-sum error (estimate ≤ 1e-3 at
    # the low k, models/tables/make_fan14_supersonic.py), so 1e-3 of max |Q| is the bound;
    # measured 3.9e-4 (motion) and 3.8e-4 (gust).  The order search's continuation: 4.2e-3
    # and 5.2e-3 (measured), which this bound fails.
    m = load_model(MODELS / "fan14.toml")
    rotor, table = Rotor.from_model(m), make_source(m)
    k = table.k[table.k <= 2.0]
    q = rotor_aero_data(rotor, table, k)
    op = make_source(load_model(MODELS / "supersonic" / "fan14_supersonic.toml"))
    beta = interblade_phases(14)[1:]
    ref = (op.k2l(beta, np.zeros(1)) * FORCE_SIGN[None, None, :, None])[:, 0][:, :, list(rotor.dof_indices) + [2]]
    for cols in (slice(0, 1), slice(1, 2)):
        q0 = continuation_at_zero(k, q[..., cols], 0.01)
        assert q0 is not None
        assert _rel(q0[1:], ref[..., cols], q[..., cols]) < 1e-3


def test_declared_noise_keeps_the_least_squares_continuation(monkeypatch):
    # An interpolant follows the noise: with `noise` given (or weights) the anchor is the
    # order search's least-squares continuation, as before; the interpolant is never asked.
    # Too few points for the window: no value.
    rotor, th = _airfoil()
    table = AeroTable.from_source(th, [0.0], K_CFD, convention="ell")
    q = rotor_aero_data(rotor, table, K_CFD)
    assert continuation_at_zero(K_CFD[:10], q, 0.01) is None
    monkeypatch.setattr(sp, "continuation_at_zero", lambda *a, **k: (_ for _ in ()).throw(AssertionError))
    rf = fit_rotor_aero(rotor, table, method="poles", noise=0.01, cache=False)
    assert rf.motion_grid.steady == "continued" and np.all(rf.motion.evaluate(np.zeros(1))[0][..., 0] == 0.0)


def test_anchored_fit_of_the_table_meets_tol_with_the_interpolated_anchor():
    # The anchored complex-pole fit of Theodorsen's table is exact at k = 0 (A0 = the anchor,
    # with the steady plunge column zero) and within tol at every table point; its k = 0
    # value is the closed form's to the interpolant's accuracy (bound as above).
    rotor, th = _airfoil()
    table = AeroTable.from_source(th, [0.0], K_CFD, convention="ell")
    rf = fit_rotor_aero(rotor, table, method="poles", cache=False)
    assert rf.motion_grid.steady == "continued"
    assert rf.motion.wave_error.max() <= 0.01 and rf.gust.wave_error.max() <= 0.01
    exact = rotor_aero_data(rotor, th, np.zeros(1))[0][..., :2]
    a0 = rf.motion.evaluate(np.zeros(1))[0]
    assert np.all(a0[..., 0] == 0.0)                       # zero steady plunge force, exactly
    q = rotor_aero_data(rotor, table, K_CFD)[..., :2]
    assert _rel(a0[..., 1], exact[..., 1], q) < 4e-3


def test_auto_skips_the_real_root_trial_only_for_a_table_stating_its_mach(monkeypatch):
    # deliverable 3: a table that says nothing keeps today's roger-opt trial (and fit); one
    # whose metadata states mach > 0 goes straight to complex poles, like a compressible
    # operator.  The trial is made to fail loudly where it must not run.
    m = model_from_dict(compressor_dict(n=6, mist=False))
    rotor, src = Rotor.from_model(m), make_source(m)
    plain = AeroTable.from_source(src, interblade_phases(6), K_CFD, convention="ell")
    stated = AeroTable(plain.beta_deg, plain.k, plain.data, elastic_axis=plain.elastic_axis,
                       gust_reference=plain.gust_reference, convention=plain.convention, degrees=True,
                       mach=0.3)
    calls = []
    real = sp.fit_rotor_real
    monkeypatch.setattr(sp, "fit_rotor_real", lambda *a, **k: calls.append(1) or real(*a, **k))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rf = sp.fit_rotor_auto(rotor, plain)
    assert calls == [1] and not isinstance(rf, sp.WaveRotorFit) and isinstance(rf, RotorFit)

    def no_trial(*a, **k):
        raise AssertionError("the real-root trial ran for a table stating its Mach number")

    monkeypatch.setattr(sp, "fit_rotor_real", no_trial)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rf = sp.fit_rotor_auto(rotor, stated)
    assert isinstance(rf, sp.WaveRotorFit) and rf.motion.wave_error.max() <= 0.01


def test_fan14_supersonic_operator_steady_value_on_its_own_grid():
    # models/supersonic/fan14_supersonic.toml fitted on the operator's own default grids (no
    # table; issue 22 deliverable 5, the full report's fan14_supersonic_operator case): the
    # k = 0 value the fit is anchored to is the interpolant on the lowest 16 points of each grid
    # (k = 0.0061 ... for motion, 0.0057 ... for the gust).  Before it, the order search's
    # continuation left the gust fit of wave 4 at 1.34 % (FitError).  Reference: the operator's
    # own steady solution at k = 0 for every β ≠ 0 (β = 0, k = 0 is its unique-incidence
    # point); bound 1e-3 of max |Q| over the window, the operator's image-sum tolerance at
    # these k (as for fan14's table above); measured 1.4e-4 (motion) and 1.2e-4 (gust; wave 4
    # 9.7e-5).  The lowest point's value taken as Q(0) is 1.3e-2 and 1.7e-2 off (measured):
    # the bound tells them apart.
    from cascade_sim.rotorfit import gust_grid, motion_grid

    m = load_model(MODELS / "supersonic" / "fan14_supersonic.toml")
    rotor, op = Rotor.from_model(m), make_source(m)
    # fit_rotor_aero's defaults: the grids refined at the cut-ons (the operator's grid_refinement;
    # wave 13's first cut-on 0.1013 puts refinement points among the lowest 16, which the
    # continuation leaves out, statespace_poles._fit_data: with them the two AAA windows
    # disagree and it gives None, measured)
    mg, explicit = motion_grid(rotor, op, None, None, 41, "auto", refine=True)
    assert mg.refined > 0
    # the gust grid ends at the motion grid's highest point the operator accepts: 1.85 (it
    # refuses 1.9-2.0 near wave 9's and wave 10's cut-ons, 1.925 and 1.824; `fit`'s valid_k_max)
    gg = gust_grid(op, None, 1.85, explicit, "auto", beta=interblade_phases(14))
    assert mg.steady == gg.steady == "continued"          # the operator is not asked for k = 0
    beta = interblade_phases(14)[1:]
    ref = (op.k2l(beta, np.zeros(1)) * FORCE_SIGN[None, None, :, None])[:, 0][:, :, list(rotor.dof_indices) + [2]]
    for grid, cols in ((mg, slice(0, 1)), (gg, slice(1, 2))):
        k, q = [], []                        # the lowest 16 base points the operator accepts, as the fit
        for kk in np.setdiff1d(grid.k_source, grid.refinement):   # (0.002 and 0.0035 are refused,
            try:                             # the image sum near β = 0's unique-incidence point)
                q.append(rotor_aero_data(rotor, op, np.array([kk]))[0])
                k.append(kk)
            except AeroError:
                pass
            if len(k) == 16:
                break
        k, q = np.array(k), np.array(q)[..., cols]
        q0 = continuation_at_zero(k, q, 0.01)
        assert q0 is not None
        err = np.abs(q0[1:] - ref[..., cols]).reshape(13, -1).max(axis=1) / np.max(np.abs(q))
        assert err.max() < 1e-3, err
