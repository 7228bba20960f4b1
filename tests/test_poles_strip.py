"""Complex-pole fits of a strip blade with compressible stations, and of an operator on its own
default grid (issue 22 item 5: "a strip blade with compressible stations"; "fitting on the
operator's own default grid").

The model: models/fan_blade_beam.toml cut to 3 stations (hub, mid, tip), 2 modes, 4 blades,
station Mach numbers 0.421 / 0.567 / 0.75 (proportional to the stations' relative velocity,
tip 0.75): every station is the subsonic compressible cascade, each with its own acoustic
resonances at its own k.  (4 blades, not 18: the fixture's fit stays under 10 s; the 18
blades' 126 cut-ons in k ≤ k_max cost the operator ~800 evaluations.  Measured as well, held-out
worst motion / gust: 6 blades 0.40 % / 0.84 %, 8 blades 0.68 % / 0.83 %, 4 blades 0.66 % / 0.72 %.)

References (never the fit itself):
* the operator (cascade_sim.aero.subsonic.SubsonicCascade through strip theory), evaluated
  at k the fit did NOT use: the midpoints of the default uniform grid;
* the closed-form resonance k of the subsonic cascade (``resonance_k``) against the
  operator's own resonance proximity;
* the strip sum (eq.54) itself: the station terms must add up to the source to rounding.
"""

from __future__ import annotations

import tomllib
import warnings

import numpy as np
import pytest

from cascade_sim import fitdata
from cascade_sim import statespace as ss
from cascade_sim.aero import make_source
from cascade_sim.aero.supersonic import SupersonicCascade
from cascade_sim.config import load_model, model_from_dict
from cascade_sim.errors import AeroError
from cascade_sim.rfa import poles as rp
from cascade_sim.rotor import Rotor
from cascade_sim.statespace_poles import WaveRotorFit

from conftest import MODELS

TIP_MACH = 0.75
#: held-out points closer than this to a cut-on are not used: the operator is singular there
#: (a square-root corner, the coefficients turn by a tenth of their size within 1e-4 of it);
#: 0.01 as the fan14_supersonic operator check (tests/test_rfa_poles.py OFF_GRID_K)
HELD_OUT_GAP = 0.01


def strip_model(n_stations=3, modes=2, blades=4):
    d = tomllib.loads((MODELS / "fan_blade_beam.toml").read_text())
    st = d["stations"]
    n = len(st["radius"])
    idx = np.linspace(0, n - 1, n_stations).round().astype(int)
    for key, v in list(st.items()):
        if isinstance(v, list) and len(v) == n:
            st[key] = [v[i] for i in idx]
    st["mach"] = [round(v * TIP_MACH / st["velocity"][-1], 4) for v in st["velocity"]]
    d["blade"]["modes"] = modes
    d["rotor"]["blades"] = blades
    d.pop("speed", None)                       # the Southwell data are for 4 modes
    return model_from_dict(d, base_dir=MODELS)


@pytest.fixture(scope="module")
def strip():
    m = strip_model()
    rotor, src = Rotor.from_model(m), make_source(m)
    fit = ss.fit_rotor_aero(rotor, src, cache=False)              # method "auto"
    return rotor, src, fit


def _held_out(fit, src, n_blades):
    """Midpoints of the default uniform grid (k the fit did not use), away from the cut-ons."""
    km = fit.k_max
    h = km / 40
    k = (np.arange(40) + 0.5) * h
    kc = np.unique(np.concatenate(src.branch_points(2 * np.pi * np.arange(n_blades) / n_blades, km)))
    k = k[np.min(np.abs(k[:, None] - kc[None, :]), axis=1) >= HELD_OUT_GAP]
    used = np.concatenate([fit.motion_grid.k, fit.gust_grid.k])
    assert np.min(np.abs(k[:, None] - used[None, :])) > 1e-6           # not fit points
    return k


def test_station_terms_add_up_to_the_strip_source():
    m = strip_model()
    src = make_source(m)
    parts = src.station_parts()
    assert len(parts) == 3
    beta, k = 2 * np.pi * np.arange(4) / 4, np.array([0.0, 0.3, 1.7])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        total = src.k2q(beta, k, leading_edge_gust=True)
        terms = sum(p.k2q(beta, k, leading_edge_gust=True) for p in parts)
    np.testing.assert_allclose(terms, total, rtol=0, atol=1e-13 * np.abs(total).max())


def test_branch_points_are_the_operators_resonances():
    """Every branch point the strip source reports is an acoustic resonance of a station's own
    operator: its resonance proximity (the operator's measure, 0 at resonance) vanishes there
    to rounding, and a point 1e-3 away is off it."""
    m = strip_model()
    src = make_source(m)
    beta = 2 * np.pi * np.arange(4) / 4
    bp = src.branch_points(beta, 2.0)
    assert sum(b.size for b in bp) > 10
    for n, ks in enumerate(bp):
        for kc in ks:
            prox = min(float(s.resonance_proximity([beta[n]], [kc * src.k_factor[i]])[0, 0])
                       for i, s in enumerate(src.sections))
            assert prox < 1e-6, (n, kc, prox)


def test_strip_fit_within_tolerance_of_the_operator_at_points_it_did_not_use(strip):
    """Issue 22 item 5: 1 % of max |Q_β| per wave over k ≤ k_max, against the operator at the
    midpoints of the default grid (the tolerance of the fit's order; measured: see the message).
    Before this change (main) the fit raised FitError: this model's gust 5.9 % at 24 poles
    (6 blades: 1.65 %); 4 modes and 18 blades, the motion 4.3 %."""
    rotor, src, fit = strip
    assert isinstance(fit, WaveRotorFit)
    # two station terms: the hub station is clamped (no modal motion there, a zero term)
    assert fit.motion_grid.refined > 0 and fit.motion.info["station_terms"]["groups"] == 2
    ks = _held_out(fit, src, rotor.n_blades)
    assert ks.size >= 20
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        q = rotor.aero_rows(src, ks, leading_edge_gust=True)
    P = rotor.n_dof
    for f, cols in ((fit.motion, slice(0, P)), (fit.gust, slice(P, P + 1))):
        err = np.abs(f.evaluate(1j * ks) - q[..., cols]) / rp.wave_error_scale(f.data)[None]
        per_wave = err.reshape(ks.size, rotor.n_blades, -1).max(axis=(0, 2))
        assert per_wave.max() <= 0.01, per_wave
        assert all(np.all(a.real < 0) for a in f.poles)
        # the sum's aim (rp.AIM × tol) is judged on the sum's own error at its points, both
        # waves of each pair (n, N − n), not on the terms' (each aimed at AIM × its share of tol:
        # their errors add about in quadrature).  Measured: motion within it (0.77 % worst),
        # the gust's pair 1/3 over it at 0.918 % (wave 3), within tol
        N = rotor.n_blades
        pair = np.maximum(f.wave_error, f.wave_error[(-np.arange(N)) % N])
        assert f.info["aim"] == pytest.approx(rp.AIM * f.tol)
        assert f.info["missed_aim"] == [n for n in range(N // 2 + 1) if pair[n] > f.info["aim"]]
        assert f.info["missed_aim"] == ([1] if f.proper else [])


def _modal_response(rotor, fit, ks):
    """The realised blade-coordinate aero model (``aero_statespace``): generalised forces of
    blade 0 per unit travelling-wave modal displacement of mode p, in the operator's
    normalisation Q = F/(πρU² force_scale) · si_scale_p, shape (N, n_k, P, P)."""
    U, rho = rotor.velocity, rotor.density
    sys = ss.aero_statespace(rotor, fit)
    A, B, C, D = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    N, P = rotor.n_blades, rotor.n_dof
    sym = rotor.dof_symbols
    names, outs = sys.input_labels, sys.output_labels
    lam, V = np.linalg.eig(A)
    CV, ViB = C @ V, np.linalg.solve(V, B)
    rows = [outs.index(f"{name}[0]") for name, _ in rotor.blade.row_outputs]
    fs = rotor.force_scale() * np.pi * rho * U * U
    out = np.zeros((N, ks.size, P, P), complex)
    s = 1j * ks * U / rotor.semi_chord
    for n in range(N):
        u = np.exp(2j * np.pi * n / N * np.arange(N))
        for p in range(P):
            uin = np.zeros((B.shape[1], ks.size), complex)
            for suffix, fac in (("", 1.0), ("_dot", s), ("_ddot", s * s)):
                idx = [names.index(f"motion_{sym[p]}{suffix}[{i}]") for i in range(N)]
                uin[idx] = u[:, None] * fac
            x = (ViB @ uin) / (s[None, :] - lam[:, None])
            y = (CV @ x + D @ uin)[rows]                       # (P, n_k), blade 0
            out[n, :, :, p] = (y / fs[:, None]).T * rotor.si_scale()[p]
    return out


def test_strip_statespace_frequency_response_matches_the_operator(strip):
    """The state space, not the coefficients: the frequency response of the realised real
    blade-coordinate model (block circulant, every wave's complex poles) to a travelling-wave
    modal motion, against the operator's generalised forces k²A(β_n, k) at the held-out k.
    Tolerance 1 % of max |Q_β| per wave: the fit's own tolerance (the realisation is exact, an
    identity of the conjugate-pair similarity, so it adds only rounding)."""
    rotor, src, fit = strip
    ks = _held_out(fit, src, rotor.n_blades)[::3]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        q = rotor.aero_rows(src, ks)[..., :rotor.n_dof]                # (n_k, N, P, P)
    got = _modal_response(rotor, fit, ks).transpose(1, 0, 2, 3)
    scale = rp.wave_error_scale(fit.motion.data)[None]
    per_wave = (np.abs(got - q) / scale).reshape(ks.size, rotor.n_blades, -1).max(axis=(0, 2))
    assert per_wave.max() <= 0.01, per_wave


def test_operator_default_grid_never_evaluates_the_unique_incidence_point():
    """The supersonic cascade refuses β = 0, k = 0 (unique incidence: no steady solution): its
    default fit grid starts above k = 0 with the steady handling of issue 10 (the rational
    continuation, "continued"), and points the operator refuses (its image sum near the
    unique-incidence point at small k) are left out and listed, not filled in."""
    m = load_model(MODELS / "supersonic" / "fan14_supersonic.toml")
    rotor, src = Rotor.from_model(m), make_source(m)
    assert isinstance(src, SupersonicCascade) and src.steady_singular
    with pytest.raises(AeroError, match="unique-incidence"):           # what the grid must avoid
        rotor.aero_rows(src, [0.0])
    grid = fitdata.fit_grid(src, 2.0, n=41)
    assert grid.steady == "continued" and grid.k[0] == 0.0 and grid.k_source[0] > 0.0
    # a short grid through the refusal handling: k = 0.002 is refused at β = 0 (image sum short
    # of the operator's tol), 0.1 and 0.2 are accepted
    g = fitdata.FitGrid(k=np.array([0.0, 0.002, 0.1, 0.2, 0.3, 0.4]), steady="continued")
    calls = []

    def data(k):
        calls.append(np.asarray(k).copy())
        return rotor.aero_rows(src, k)

    g2, q = fitdata.evaluate_on_grid(data, g)
    assert g2.dropped == (0.002,) and list(g2.k) == [0.0, 0.1, 0.2, 0.3, 0.4]
    assert q.shape[0] == 4 and all(0.0 not in c for c in calls)
