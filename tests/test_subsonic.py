"""Tests of cascade_sim.aero.subsonic (linearised compressible flat-plate cascade).

Each test names its reference and the reason for its tolerance.  Q = k²ℓ (rows
lift, moment; columns h, α, w), ``C_L/α = π Q_hα``; s in semi-chords is 2·gap_chord.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from cascade_sim.aero.conventions import shift_elastic_axis, shift_gust_reference
from cascade_sim.aero.flatplate import FlatPlateCascade, weinig_lift_slope
from cascade_sim.aero.possio import PossioAero
from cascade_sim.aero.subsonic import (AcousticResonanceWarning, SubsonicCascade, cut_on_band,
                                       resonance_k)
from cascade_sim.errors import AeroError

BETA = np.array([-2.6, -1.3, 0.05, 0.9, 2.2])
K = np.array([0.01, 0.2, 0.8, 1.6])


def rel_err(a, b):
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(np.asarray(b)).max())


@pytest.fixture(autouse=True)
def _no_resonance_warnings():
    # every test below picks (β, k) away from acoustic resonances; a warning is a failure
    with warnings.catch_warnings():
        warnings.simplefilter("error", AcousticResonanceWarning)
        yield


# ---------------------------------------------------------------- 1. the incompressible limit
@pytest.mark.parametrize("gap,stagger", [(0.9, 45.0), (1.0, 0.0), (0.6, 60.0), (2.0, -30.0)])
def test_small_mach_equals_incompressible_cascade(gap, stagger):
    # Reference: FlatPlateCascade, an independent discretisation (bound vortices with exact
    # row sums and Bloch-mode wakes) of the M = 0 problem.  Here the loading collocation with
    # Possio's kernel and the acoustic mode sum, at M = 1e-5, where compressibility is
    # O(M²) ≈ 1e-10.  Measured ≤ 6e-9 over k ≤ 2 (both discretisations ~1e-9).
    # Tolerance 1e-6 (the issue), every coefficient, several geometries; M = 0 is exact.
    k = np.array([0.0, *K])
    ref = FlatPlateCascade(gap, stagger, elastic_axis=0.2).k2l(BETA, k)
    q = SubsonicCascade(gap, stagger, 1e-5, elastic_axis=0.2).k2l(BETA, k)
    assert rel_err(q, ref) < 1e-6
    assert np.array_equal(SubsonicCascade(gap, stagger, 0.0, elastic_axis=0.2).k2l(BETA, k), ref)


# ---------------------------------------------------------------- 2. the isolated-airfoil limit
def test_wide_gap_tends_to_possio():
    # Reference: PossioAero.  In 2-D a neighbour's acoustic field decays like r^{-1/2}, so the
    # cascade effect falls like (K₀c/s)^{1/2} times the lattice phase sum Σ n^{-1/2} e^{jnφ},
    # which grows near the (ever denser) resonances — not like c/s as in incompressible
    # flow.  Estimate at s/c = 1e4, k = 1, M = 0.5: (0.67/2e4)^{1/2} ≈ 6e-3 times a phase sum
    # of O(1–4).  Measured max relative difference over (β, k) = (0.45, 2.0) × (0.3, 1.0):
    # 0.082, 0.050, 0.028, 0.024 for s/c = 10 … 1e4.  Checked: monotone decrease and < 0.03
    # at s/c = 1e4 (a missing or wrong image term would leave an O(1) difference).
    k = np.array([0.3, 1.0])
    beta = np.array([0.45, 2.0])
    ref = PossioAero(0.5, -0.2).k2l(beta, k)
    errs = []
    for gap in (1e1, 1e2, 1e3, 1e4):
        cs = SubsonicCascade(gap, 30.0, 0.5, elastic_axis=-0.2, resonance_tol=0.0)
        errs.append(rel_err(cs.k2l(beta, k), ref))
    assert all(a > b for a, b in zip(errs[:-1], errs[1:]))
    assert errs[-1] < 0.03


# ---------------------------------------------------------------- 3. the steady limit
@pytest.mark.parametrize("gap,mach", [(1.0, 0.5), (0.7, 0.8), (1.5, 0.3)])
def test_steady_lift_is_prandtl_glauert_weinig(gap, mach):
    # Reference: the Prandtl–Glauert transformation maps the steady compressible cascade on
    # the incompressible one with chord c/B (same gap at ξ = 0), forces /B; Weinig's closed
    # form then gives C_L = weinig(B·s/c, 0)/B (upstream reference).  k2l at k → 0⁺ through
    # the full unsteady mode-sum path (k = 1e-8) differs by O(k log k) ≈ 2e-8.
    # Tolerance 1e-6.
    B = math.sqrt(1 - mach ** 2)
    q = SubsonicCascade(gap, 0.0, mach).k2l([0.0], [0.0, 1e-8])[0]
    target = weinig_lift_slope(gap * B, 0.0) / B
    assert abs(math.pi * q[0, 0, 1] / target - 1) < 1e-12
    assert abs(math.pi * q[1, 0, 1] / target - 1) < 1e-6


@pytest.mark.parametrize("gap,stagger,mach", [(0.9, 45.0, 0.7), (1.2, -30.0, 0.6), (0.6, 60.0, 0.85)])
def test_quasi_steady_limit_with_plane_waves(gap, stagger, mach):
    # Reference: closed form.  β ≠ 0: the steady PG cascade (FlatPlateCascade at chord c/B,
    # offset (d/B, h)).  β = 0: the plane acoustic waves of mode 0 stay cut on as k → 0 and
    # change the inflow; mass and normal-momentum balance across the row (actuator disc,
    # waves p = ∓ρc u_n) give the factor 1/(1 + C_L M sin²ξ/(2s(1 − M cos ξ))).  (At ξ = 45°,
    # M = 0.7 this turns C_L = 3.717 into 2.167.)  The unsteady mode-sum path at k = 1e-8 must
    # reach both: O(k log k) ≈ 7e-8.  Tolerance 1e-6, all six coefficients.
    B = math.sqrt(1 - mach ** 2)
    s = 2 * gap
    xi = math.radians(stagger)
    d, h = s * math.sin(xi), s * math.cos(xi)
    pg = FlatPlateCascade(math.hypot(d / B, h) * B / 2, math.degrees(math.atan2(d / B, h)),
                          elastic_axis=0.3).k2l([0.0, 2.0], [0.0])[:, 0] / B
    cl = math.pi * pg[0, 0, 1].real
    pg[0] /= 1 + cl * mach * math.sin(xi) ** 2 / (2 * s * (1 - mach * math.cos(xi)))
    q = SubsonicCascade(gap, stagger, mach, elastic_axis=0.3).k2l([0.0, 2.0], [0.0, 1e-8])
    assert rel_err(q[:, 0], pg) < 1e-10
    assert rel_err(q[:, 1], pg) < 1e-6


# ---------------------------------------------------------------- 4. acoustics
def test_resonance_locations_are_the_cut_on_condition():
    # Reference: the closed-form cut-off condition (Kaji & Okazaki 1970; Whitehead 1987):
    # mode m is at cut-off when β + 2πm = kMs(M sin ξ ± √(1 − M²cos²ξ))/B².  Independently
    # of the operator, the dispersion relation M²(k+α)² − α² = ((t − αd)/h)² (a quadratic in α,
    # numpy.roots) must change from two complex roots to two real ones across each k_res, and
    # the operator must count one more cut-on mode there.  Exact (the root classification is
    # sign-of-discriminant; 1e-6 steps away from k_res).
    gap, stagger, M = 0.9, 45.0, 0.7
    cs = SubsonicCascade(gap, stagger, M)
    s, xi = 2 * gap, math.radians(stagger)
    d, h = s * math.sin(xi), s * math.cos(xi)
    beta = 2 * math.pi * 5 / 24
    kres = resonance_k(beta, M, gap, stagger, 6.0)
    assert kres.size >= 2
    for kr in kres:
        counts = []
        for kk in (kr - 1e-6, kr + 1e-6):
            lo, hi = cut_on_band(kk, M, gap, stagger)
            m = np.arange(-20, 21)
            t = beta + 2 * np.pi * m
            real = 0
            for tm in t:
                # M²(k+α)² − α² − ((t − αd)/h)² = 0
                c2 = M * M - 1 - (d / h) ** 2
                c1 = 2 * M * M * kk + 2 * tm * d / h ** 2
                c0 = (M * kk) ** 2 - (tm / h) ** 2
                r = np.roots([c2, c1, c0])
                real += int(np.all(np.abs(r.imag) < 1e-9 * (1 + np.abs(r.real))))
            assert real == int(np.sum((t > lo) & (t < hi)))
            counts.append(len(cs.acoustic_modes(beta, kk)))
        assert counts[1] == counts[0] + 1


def test_near_resonance_is_flagged_and_varies_like_a_square_root():
    # Reference: the square-root branch point of the modal amplitude at cut-off (the mode's
    # axial wavenumbers split like √(k − k_res)).  Across the resonance the coefficients stay
    # finite and jump by ∝ √δ: measured |Q(k_r+δ) − Q(k_r−δ)| = 0.80, 0.28, 0.093, 0.030 for
    # δ = 1e-3 … 1e-6 (ratio per decade 3.1 ≈ √10).  Checked: ratio in [2.5, 4] per decade,
    # the warning is raised near it, and exactly at it an AeroError.
    cs = SubsonicCascade(0.9, 45.0, 0.7)
    beta = 2 * math.pi * 5 / 24
    kr = float(resonance_k(beta, 0.7, 0.9, 45.0, 2.0)[0])
    jumps = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AcousticResonanceWarning)
        for dk in (1e-4, 1e-5, 1e-6):
            q = cs.k2l([beta], [kr - dk, kr + dk])[0]
            jumps.append(np.abs(q[1] - q[0]).max())
            assert np.all(np.isfinite(q))
    for a, b in zip(jumps[:-1], jumps[1:]):
        assert 2.5 < a / b < 4.0
    assert cs.near_resonance([beta], [kr + 1e-5])[0, 0]
    with pytest.warns(AcousticResonanceWarning, match="resonance"):
        cs.k2l([beta], [kr + 1e-5])
    with pytest.raises(AeroError, match="resonance"):
        cs.k2l([beta], [kr])


def test_exact_resonance_error_shows_the_point_as_written():
    """The error at an exact resonance printed ``beta = np.float64(1.309) rad`` (numpy 2's repr
    of an array element; found by hand, session 7): the point is shown as a number.  β = 5·2π/24
    and k_res from the cut-on condition (:func:`resonance_k`, checked above)."""
    cs = SubsonicCascade(0.9, 45.0, 0.7)
    beta = 2 * math.pi * 5 / 24
    kr = float(resonance_k(beta, 0.7, 0.9, 45.0, 2.0)[0])
    with pytest.raises(AeroError) as exc:
        cs.k2l([beta], [kr])
    msg = str(exc.value)
    assert f"beta = {beta:.6g} rad, k = {kr:.6g} (mach = 0.7, gap_chord = 0.9, stagger = 45 deg)" in msg, msg
    assert "np." not in msg and "float64" not in msg


def test_acoustic_power_is_outgoing_and_plane_waves_match_actuator_disc():
    # References: (i) radiation condition — the causal roots must carry energy away from the
    # row (Blokhintsev–Cantrell–Hart flux of each cut-on mode: W > 0 downstream, W < 0
    # upstream), checked over several (β, k) and all three columns; (ii) at β = 0, k → 0 the
    # plane waves of the actuator-disc balance (see the quasi-steady test): upstream
    # p = −L sin ξ/(2s(1 − M cos ξ)), downstream L sin ξ/(2s(1 + M cos ξ)), L = π Q_hα.
    # (ii) holds to O(k) (the waves' phase relative to the row: 6e-5 at k = 1e-4).  At
    # k = 1e-6 tolerance 1e-5.
    gap, stagger, M = 0.9, 45.0, 0.7
    cs = SubsonicCascade(gap, stagger, M)
    n = 0
    for beta, k in [(0.0, 0.5), (1.0, 2.0), (-2.0, 1.3), (0.5, 3.0)]:
        for mode in cs.acoustic_field(beta, k):
            sign = 1 if mode["side"] == "downstream" else -1
            assert np.all(sign * mode["power"] > 0)
            n += 1
    assert n >= 6
    k = 1e-6
    lift = math.pi * cs.k2l([0.0], [k])[0, 0, 0, 1]
    s, xi = 2 * gap, math.radians(stagger)
    modes = {m["side"]: m for m in cs.acoustic_field(0.0, k)}
    up = -lift * math.sin(xi) / (2 * s * (1 - M * math.cos(xi)))
    down = lift * math.sin(xi) / (2 * s * (1 + M * math.cos(xi)))
    assert abs(modes["upstream"]["pressure"][1] / up - 1) < 1e-5
    assert abs(modes["downstream"]["pressure"][1] / down - 1) < 1e-5


# ---------------------------------------------------------------- 5. identities and convergence
@pytest.mark.parametrize("gap,stagger,mach", [(0.8, 40.0, 0.7), (1.0, 20.0, 0.5)])
def test_mirror_symmetry(gap, stagger, mach):
    # Reference: the reflection y → −y maps the cascade (ξ, β) onto (−ξ, −β) and flips h, α,
    # w, L, M together, so all six coefficients are equal.  The implementation does not use
    # it (other roots, other signs of d).  Tolerance 1e-10 (measured ≈ 1e-13).
    k = np.array([0.0, 0.1, 0.7, 1.6])
    kw = dict(elastic_axis=0.3, gust_reference="leading_edge")
    q1 = SubsonicCascade(gap, stagger, mach, **kw).k2l(BETA, k)
    q2 = SubsonicCascade(gap, -stagger, mach, **kw).k2l(-BETA, k)
    assert rel_err(q2, q1) < 1e-10


def test_axis_and_gust_reference_shifts_are_exact():
    # Reference: rigid-body transfer of seed eq.B2 (conventions), independent of the
    # aerodynamics.  Tolerance 1e-11 (rounding; the force sums are exact quadratures).
    k = np.array([0.0, 0.4, 1.3])
    q0 = SubsonicCascade(0.9, 35.0, 0.6).k2l(BETA, k)
    q1 = SubsonicCascade(0.9, 35.0, 0.6, elastic_axis=0.4).k2l(BETA, k)
    assert rel_err(shift_elastic_axis(q0, 0.0, 0.4), q1) < 1e-11
    q_le = SubsonicCascade(0.9, 35.0, 0.6, gust_reference="leading_edge").k2l(BETA, k)
    assert rel_err(shift_gust_reference(q0, k[None, :], "midchord", "leading_edge"), q_le) < 1e-11


@pytest.mark.parametrize("gap,stagger,mach", [(0.9, 45.0, 0.7), (0.6, 60.0, 0.85), (1.5, 10.0, 0.5)])
def test_convergence_with_discretisation(gap, stagger, mach):
    # Reference: the same model at 2× the loading points (collocation converges spectrally:
    # measured 3e-15, 9e-8 (the tight s/c = 0.6, ξ = 60°, M = 0.85 row), 8e-15), and the
    # Euler–Maclaurin-accelerated interference kernel against the plain truncated mode sum
    # (all ~1e3 modes, to e^{−40} at the smallest |x|; measured ≤ 5e-12).  Tolerances 1e-6
    # and 1e-7.
    k = np.array([0.05, 0.6, 2.0])
    cs = SubsonicCascade(gap, stagger, mach)
    fine = SubsonicCascade(gap, stagger, mach, n_points=48)
    assert rel_err(cs.k2l(BETA, k), fine.k2l(BETA, k)) < 1e-6
    bm = np.mod(BETA, 2 * np.pi)
    for kk in (0.05, 1.3):
        fast = cs._image_kernel(bm, kk, cs._prepare_k(kk))
        slow = cs._image_kernel_direct(bm, kk)
        assert rel_err(fast, slow) < 1e-7


# ---------------------------------------------------------------- 6. input checks
def test_bad_input_is_refused():
    with pytest.raises(AeroError, match="supersonic"):
        SubsonicCascade(1.0, 30.0, 1.2)
    with pytest.raises(AeroError, match="stagger"):
        SubsonicCascade(1.5, 88.0, 0.5)
    with pytest.raises(AeroError, match="gap_chord"):
        SubsonicCascade(-1.0, 30.0, 0.5)


# ---------------------------------------------------------------- 7. model keys
def test_model_keys_select_the_compressible_operators():
    # [aero] mach on the flat-plate cascade selects SubsonicCascade (M = 0 stays the
    # incompressible FlatPlateCascade), model = "possio" the isolated airfoil; M ≥ 1 and a
    # missing Mach number are ModelErrors naming the key and the value.
    import copy

    from conftest import MODELS, compressor_dict

    from cascade_sim.aero import make_source
    from cascade_sim.config import load_model, model_from_dict
    from cascade_sim.errors import ModelError

    base = compressor_dict(4)
    d = copy.deepcopy(base)
    d["aero"]["mach"] = 0.7
    src = make_source(model_from_dict(d))
    assert isinstance(src, SubsonicCascade) and src.mach == 0.7 and src.elastic_axis == -0.2
    d["aero"]["mach"] = 0.0
    assert isinstance(make_source(model_from_dict(d)), FlatPlateCascade)
    # M = 1 lies in the transonic band; M = 1.4 at stagger 45° has a near-sonic axial Mach
    # (1.4 cos 45° = 0.99): both refused by the supersonic cascade's regime checks, at load
    for bad, frag in ((1.0, "transonic band"), (1.4, "axial Mach number"), (-0.2, "-0.2")):
        d["aero"]["mach"] = bad
        with pytest.raises(ModelError, match=frag) as e:
            model_from_dict(d)
        assert "aero.mach" in str(e.value)
    d = copy.deepcopy(base)
    d["aero"] = {"model": "possio", "mach": 0.6, "gust_reference": "leading_edge"}
    src = make_source(model_from_dict(d))
    assert isinstance(src, PossioAero) and src.mach == 0.6 and src.gust_reference == "leading_edge"
    d["aero"] = {"model": "possio"}
    with pytest.raises(ModelError, match="aero.mach"):
        model_from_dict(d)
    m = load_model(MODELS / "compressor24_m07.toml")
    src = make_source(m)
    assert isinstance(src, SubsonicCascade) and src.mach == 0.7 and src.gap_chord == 0.9


def test_cli_aero_lists_points_near_resonances_and_plots_the_lines(tmp_path, capsys):
    # `cascade-sim aero` on the shipped M = 0.7 rotor: the table point (β = 315°, k = 0.85) is
    # within proximity 0.02 of the cut-off of a mode (resonance_k(315°) = 0.8502), so it is
    # listed; the ℓ(β) plot is written with the resonance lines (resonance_beta at that k).
    from conftest import MODELS

    from cascade_sim.cli import main

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AcousticResonanceWarning)
        rc = main(["aero", str(MODELS / "compressor24_m07.toml"), "--out", str(tmp_path / "t.csv"),
                   "--k", "0.4,0.5,0.6,0.85", "--plot", str(tmp_path)])
    assert rc == 0
    out = capsys.readouterr().out
    assert "near an acoustic resonance" in out and "β = 315°, k = 0.85" in out
    assert (tmp_path / "compressor24_m07_aero_ell_vs_beta.png").is_file()
    assert abs(resonance_k(np.radians(315.0), 0.7, 0.9, 45.0, 1.0)[0] - 0.8502) < 1e-4
    cs = SubsonicCascade(0.9, 45.0, 0.7)
    # at the returned β the proximity is √(rounding of t±) ≈ 1e-8
    assert np.all(cs.resonance_proximity(cs.resonance_beta(0.5), [0.5]) < 1e-6)
