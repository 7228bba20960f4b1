"""The raised pole count at a blade mode's acoustic cut-on (cascade_sim.cutoff_order, issue 22).

References: the g-method's roots on the table (Chen 2000, second order; an independent
root, not the first-order estimate the rule uses) classified by the verify case's own
criterion |g| > 0.2·d; a rational model with known poles for the per-wave floor; the
complex-pole fit without the rule for "bit for bit"."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from cascade_sim import statespace as ss
from cascade_sim.aero import make_source
from cascade_sim.config import load_model
from cascade_sim.cutoff_order import CUT_ON_RATIO, CUTOFF_POLES, MIN_POINTS, cutoff_floors, first_order_roots
from cascade_sim.errors import FitError
from cascade_sim.rfa.poles import fit_waves
from cascade_sim.rotor import Rotor

MODELS = Path(__file__).resolve().parents[1] / "models"


@pytest.fixture(scope="module")
def fan14():
    m = load_model(MODELS / "fan14.toml")
    return Rotor.from_model(m), make_source(m)


@pytest.mark.parametrize("kr, wave", [(0.3, 11), (0.495, 9), (0.7, 7), (1.2, 2)])
def test_fan14_rule_raises_the_cutoff_mode_the_g_method_finds(fan14, kr, wave):
    """At each k_R of the verify case the rule (first-order roots, the table's stated cascade,
    its k points) raises exactly the pair of the one wave whose g-method root (second order,
    on the table: a different, converged root) has |g| > 0.2·d from that wave's nearest
    cut-on — the verify case's cut-off mode (docs/verify.md: waves 11, 9, 7, 2).  Measured:
    first-order ratios 1.72 / 0.70 / 0.58 / 0.39 (g-method 0.33 / 0.85 / 0.64 / 0.39), every
    other wave at most 0.158 (g-method 0.183: wave 10 at k_R 0.495, the closest call; the
    classification has that 9 % margin); 8-9 table points within d of each k_c (≥ MIN_POINTS = 8).
    The first-order root against the g-method's off the cut-off wave: measured ≤ 2.1e-3 in p
    (≤ 15 % of |g|; wave 10 at k_R 0.495, the next-nearest to a cut-on, where Q varies fast);
    bound 2.5e-3, a regression bound on the estimate the classification rests on."""
    from cascade_sim.stability import flutter as fl
    from cascade_sim.verification.compressible import dominant_wave

    rotor, src = fan14
    r = rotor.with_flow(velocity=rotor.velocity * rotor.k_ref / kr)
    k = src.k[src.k <= 2.0]
    floors, info = cutoff_floors(r, src, 14, k_grid=k)
    assert info["raised"] == [wave] and not info["unresolved"]
    raised = {wave, (-wave) % 14}
    assert all(floors[n] == (CUTOFF_POLES if n in raised else 1) for n in range(14))
    g = fl.g_method(r, src, order=2)
    w = dominant_wave(g.vectors, 14)
    cuts = src.cut_ons(2 * np.pi * np.arange(14) / 14, 3.0)
    near = set()
    for s_, n in zip(g.s, w):
        p = s_ / r.reduced_velocity
        if abs(p.real) > CUT_ON_RATIO * np.min(np.abs(cuts[n] - p.imag)):
            near.add(int(n))
    assert near == {wave}
    # the first-order root against the g-method's root, every other wave
    kj, p1 = first_order_roots(r, src)
    for n in range(14):
        pw = g.s[w == n] / r.reduced_velocity
        pg = pw[np.argmin(np.abs(pw - p1[n, 0]))]         # wave n's g-method root of that mode
        if n != wave:
            assert abs(p1[n, 0] - pg) <= 2.5e-3, (n, p1[n, 0], pg)


def test_an_unresolved_cut_on_is_listed_not_raised(fan14):
    # the same design point on a grid every 0.05 (4 of fan14's table's points kept near k_c):
    # fewer than MIN_POINTS within d of wave 9's cut-on, so its pair keeps the tolerance's order
    rotor, src = fan14
    coarse = np.arange(0.05, 2.0, 0.05)
    floors, info = cutoff_floors(rotor, src, 14, k_grid=coarse)
    assert np.all(floors == 1) and info["raised"] == []
    u = info["unresolved"]
    assert [x["wave"] for x in u] == [9] and u[0]["points"] < MIN_POINTS
    assert abs(u[0]["cut_on"] - 0.5066) < 1e-3 and u[0]["ratio"] > CUT_ON_RATIO


def test_sources_without_cut_ons_raise_nothing():
    # incompressible (Theodorsen) and a table that does not state its cascade
    for name in ("hp1_section", "fan14_incompressible"):
        m = load_model(MODELS / f"{name}.toml")
        floors, info = cutoff_floors(Rotor.from_model(m), make_source(m), Rotor.from_model(m).n_blades)
        assert np.all(floors == 1) and info["raised"] == [] and info["unresolved"] == []


def _rational_waves(N=6, k=np.linspace(0.0, 2.0, 60)):
    """Q_n(p) = A0 + A1 p + Σ R p/(p − a) with two poles per wave and Q_{N−n}(−jk) = conj Q_n(jk)."""
    rng = np.random.default_rng(3)
    data = np.zeros((k.size, N, 1, 1), complex)
    p = 1j * k
    for n in range(N // 2 + 1):
        a = np.array([-0.2 + 0.4j + 0.05 * n, -0.5 - 0.9j])
        res = rng.standard_normal(2) + 1j * rng.standard_normal(2)
        q = 0.3 + 0.1 * p + (res[None] * p[:, None] / (p[:, None] - a[None])).sum(axis=1)
        qc = 0.3 + 0.1 * p + (np.conj(res)[None] * p[:, None] / (p[:, None] - np.conj(a)[None])).sum(axis=1)
        if (-n) % N == n:
            q = 0.5 * (q + qc)
        data[:, n, 0, 0] = q
        data[:, (-n) % N, 0, 0] = np.conj(0.3 - 0.1 * p + (res[None] * (-p)[:, None] / ((-p)[:, None] - a[None])).sum(axis=1)) \
            if (-n) % N != n else q
    return k, data


def test_fit_waves_per_wave_floor_raises_only_that_pair():
    # A per-wave min_poles raises the pair (n, N − n) to it and leaves every other wave's fit
    # bit for bit; a scalar 1 and an array of ones are the same fit.
    k, data = _rational_waves()
    base = fit_waves(k, data, A0=data[0], tol=1e-3)
    same = fit_waves(k, data, A0=data[0], tol=1e-3, min_poles=np.ones(6, int))
    assert all(np.array_equal(a, b) for a, b in zip(base.poles, same.poles))
    floor = np.ones(6, int)
    floor[2] = 8
    up = fit_waves(k, data, A0=data[0], tol=1e-3, min_poles=floor)
    assert up.poles_per_wave[2] >= 8 and up.poles_per_wave[4] == up.poles_per_wave[2]
    for n in (0, 1, 3, 5):
        assert np.array_equal(up.poles[n], base.poles[n])
    assert up.wave_error.max() <= 1e-3
    with pytest.raises(FitError, match="min_poles"):
        fit_waves(k, data, A0=data[0], min_poles=np.ones(5, int))
    with pytest.raises(FitError, match="min_poles"):
        fit_waves(k, data, A0=data[0], min_poles=0)


def test_compressor24_m07_raises_the_waves_whose_resonance_its_refined_grid_resolves():
    # The subsonic operator's near-resonance roots (five waves at the design point: 3, 6, 7, 8,
    # 22) were on its former uniform grid (every 0.05: 0-4 points within d) and listed
    # unresolved; on the grid refined at its resonances (SubsonicCascade.grid_refinement) each
    # has at least MIN_POINTS points within d, so the rule raises exactly those pairs to
    # CUTOFF_POLES and fits every other wave bit for bit as with the rule off (its documented
    # property); the gust has no floor.  The rule-on fit is the default fit, which the session's
    # fit cache holds once any test made it (test_rfa_poles's m07 fixture; a cached fit is bit
    # for bit the computed one, test_fitcache.py); the rule-off one is computed.
    m = load_model(MODELS / "compressor24_m07.toml")
    rotor = Rotor.from_model(m)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        on = ss.fit_rotor_aero(rotor, make_source(m))
        off = ss.fit_rotor_aero(rotor, make_source(m), cache=False, cutoff_poles=1)
    cut = on.motion.info["cutoff"]
    assert cut["raised"] == [3, 6, 7, 8, 22] and cut["unresolved"] == [], cut
    N = rotor.n_blades
    pairs = {w for n in cut["raised"] for w in (n, (-n) % N)}
    m_on, m_off = on.motion.poles_per_wave, off.motion.poles_per_wave
    assert np.all(m_on[sorted(pairs)] >= CUTOFF_POLES), m_on
    assert np.all(m_off[sorted(pairs)] < CUTOFF_POLES), m_off
    for n in sorted(set(range(N)) - pairs):
        assert np.array_equal(on.motion.poles[n], off.motion.poles[n]), n
        assert np.array_equal(on.motion.residues[n], off.motion.residues[n]), n
    for x, y in zip(on.gust.poles, off.gust.poles):
        assert np.array_equal(x, y)
