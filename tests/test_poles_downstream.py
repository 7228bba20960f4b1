"""Issue 22 item 5: the complex-pole family of compressible rotors downstream, in the time domain.

The steady-state amplitude of a time-domain engine-order wake run (``simulate`` of a
scenario, the model with the fit ``method = "auto"`` picks: complex poles per wave) against
the frequency-domain forced response (``cs.response``, :class:`cascade_sim.mistuning.forced.
ForcedKernel`: the table's or the operator's coefficients at k = ωb/U, never the fit), at
resonance and off it, on stable variants of the seed's fan (fan14, supersonic table) and of
compressor24_m07 (subsonic operator, 2 DOF), tuned and mistuned.

Structural damping: the frequency domain uses the hysteretic K(1 + jg), the time domain the
viscous c = g k/ω_d at each coordinate's uncoupled frequency ω_d
(:func:`cascade_sim.statespace.structural_matrices`); at the forcing ω the two are the same
dissipation when the frequency domain is given g·ω/ω_d (exact for uncoupled tuned blades;
a mistuned blade's own ω_d differs by √(1 + δ_i), ≤ 1 % of g here).  Without that
correction fan14 at resonance differs by 2.6 % (195 Hz against 200 Hz: 2.5 % less viscous
damping), which is the damping models' difference, not the fit's.

g = 0.1 (ζ ≈ 0.05) makes the forced runs settle in 0.15 s (fan14) and 0.1 s
(compressor24_m07); the residual transient, measured as the change of the fitted amplitude
from that duration to 0.3 s, is 8e-4 (fan14, EO 3 at resonance) — the tolerance is the
issue's 2 %.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import cascade_sim as cs
from cascade_sim.config import load_model
from cascade_sim.errors import FitWarning
from cascade_sim.scenario import scenario_from_dict
from cascade_sim.simulation import _fit as _ORIGINAL_FIT
from cascade_sim.simulation import simulate

MODELS = Path(__file__).resolve().parents[1] / "models"
WAKE = 0.1  # m/s upwash amplitude of the harmonic wakes


def _variant(path: str, g: float, stiffness_mistuning: float = 0.0):
    m = load_model(MODELS / path)
    m = dataclasses.replace(m, blade=dataclasses.replace(m.blade, structural_damping=(g,) * len(m.blade.dofs)))
    n = m.blades
    return dataclasses.replace(m, mass_mistuning=np.zeros(n),
                               stiffness_mistuning=stiffness_mistuning * (-1.0) ** np.arange(n))


def _hysteretic_equivalent(m, f_hz: float):
    """The frequency-domain model whose hysteretic g·ω/ω_d dissipates at f what the time
    domain's viscous g k/ω_d does."""
    fd = [m.blade.bending_frequency if d == "bending" else m.blade.torsion_frequency for d in m.blade.dofs]
    g = m.blade.structural_damping
    return dataclasses.replace(m, blade=dataclasses.replace(
        m.blade, structural_damping=tuple(gi * f_hz / x for gi, x in zip(g, fd))))


_FITS: dict = {}


def _cached_fit(scen, rotor, source, gk=None):
    """simulate()'s fit, once per model name and gust range, made for the first variant asked:
    tuned and mistuned fan14 share it (the same aerodynamics; the cut-off floor reads the first
    variant's blade modes)."""
    key = (scen.model.name, scen.model.flow.velocity, gk)
    if key not in _FITS:
        _FITS[key] = _ORIGINAL_FIT(scen, rotor, source, gk)
    return _FITS[key]


def _wake_run(m, cases, duration, dt):
    """Blade torsion amplitudes (per unit w̄/U) at each case's frequency, from the last 0.02 s
    of one run with one harmonic wake per case (linear: the cases superpose)."""
    dist = [{"kind": "wakes", "count": eo, "rotor_speed": f / eo * 60.0, "harmonics": [WAKE]} for eo, f in cases]
    scen = scenario_from_dict({"scenario": {"duration": duration, "time_step": dt}, "disturbance": dist,
                               "output": {"signals": ["blade_alpha[*]"]}}, model=m)
    from cascade_sim import simulation

    with warnings.catch_warnings(record=True) as caught, pytest.MonkeyPatch.context() as mp:
        warnings.simplefilter("always")
        mp.setattr(simulation, "_fit", _cached_fit)
        res = simulate(scen)
    # the fit is the complex-pole family (auto) and is within its tolerance at its points
    assert "poles" in res.info["fit"], res.info["fit"]
    t = res.time
    Y = np.array([res.output(f"blade_alpha[{b}]") for b in range(m.blades)])
    last = t >= t[-1] - 0.02
    basis = np.column_stack([e(2 * math.pi * f * t[last]) for _, f in cases for e in (np.cos, np.sin)])
    c, *_ = np.linalg.lstsq(basis, Y[:, last].T, rcond=None)
    U = m.flow.velocity
    return [np.hypot(c[2 * j], c[2 * j + 1]) / (WAKE / U) for j in range(len(cases))], caught


def _reference(m, eo, f):
    r = cs.response(_hysteretic_equivalent(m, f), engine_order=eo, sweep_hz=[0.9999 * f, f], dof="torsion")
    return np.asarray(r["blade_amplitude"][-1])


@pytest.mark.parametrize("mistuning", [0.0, 0.02], ids=["tuned", "mistuned_alternate_2pct"])
def test_fan14_wakes_match_the_frequency_domain_response(mistuning):
    # EO 3 at its resonance (cs.response's peak of the g = 0.1 variant: 195 Hz) and EO 5 off it
    # (150 Hz, peak 180 Hz).  Measured (the order aimed at 0.9 tol, rfa.poles.AIM): tuned
    # 0.17 % / 0.30 %, mistuned (alternate ±2 % stiffness) 0.79 % / 0.32 % (worst blade).
    m = _variant("fan14_damped.toml", 0.1, mistuning)
    peak = cs.response(m, engine_order=3, sweep_hz=np.linspace(180.0, 210.0, 61), dof="torsion")
    assert peak["tuned_peak_frequency_hz"] == pytest.approx(195.0, abs=1.0)
    cases = [(3, 195.0), (5, 150.0)]
    amps, _ = _wake_run(m, cases, 0.15, 5e-5)
    for (eo, f), a in zip(cases, amps):
        ref = _reference(m, eo, f)
        assert np.max(np.abs(a / ref - 1)) < 0.02, (eo, f, np.max(np.abs(a / ref - 1)))


def test_compressor24_m07_wakes_match_the_frequency_domain_response():
    # 2 DOF, subsonic operator (M 0.7), tuned, g = 0.1: EO 4 at its torsion resonance (peak of
    # cs.response 306 Hz) and EO 3 at 200 Hz, off the resonances (its peak 260 Hz).
    # Measured on the grid refined at the operator's resonances (77 lag states/blade, 1944
    # states): 0.23 % and 0.71 % (worst of 24 blades; on the former uniform grid 0.07 % and
    # 0.64 %, and 0.31 % and 0.99 % with the order aimed at tol itself).
    m = _variant("compressor24_m07.toml", 0.1)
    cases = [(4, 306.0), (3, 200.0)]
    amps, _ = _wake_run(m, cases, 0.1, 2e-5)
    for (eo, f), a in zip(cases, amps):
        ref = _reference(m, eo, f)
        assert np.max(np.abs(a / ref - 1)) < 0.02, (eo, f, np.max(np.abs(a / ref - 1)))


def test_gust_fit_range_is_the_scenarios_content_for_a_table():
    # hand-off of the core: wakes on fan14 asked for gust k >= 8 (cut to the table's 5.5),
    # where the complex-pole gust fit fails; the fit now covers 1.5 x the content, bounded by
    # the table, and content beyond the table warns.
    from cascade_sim.aero import make_source
    from cascade_sim.errors import RangeWarning
    from cascade_sim.rotor import Rotor
    from cascade_sim.simulation import _gust_k_max

    m = _variant("fan14_damped.toml", 0.1)
    rotor, src = Rotor.from_model(m), make_source(m)

    def scen(rpm, count):
        return scenario_from_dict({"scenario": {"duration": 0.01, "time_step": 1e-5},
                                   "disturbance": [{"kind": "wakes", "count": count, "rotor_speed": rpm,
                                                    "harmonics": [0.1]}]}, model=m)

    kc = 2 * math.pi * 200.0 * m.blade.semi_chord / m.flow.velocity
    assert _gust_k_max(scen(4000.0, 3), rotor, src) == pytest.approx(1.5 * kc)
    with pytest.warns(RangeWarning, match=r"disturbance\[0\]\] wakes excites reduced frequencies up to k = "):
        assert _gust_k_max(scen(60000.0, 14), rotor, src) == pytest.approx(5.5)
    # an incompressible operator keeps the floor k = 8 (results bit for bit)
    inc = load_model(MODELS / "fan14_incompressible.toml")
    r2 = Rotor.from_model(inc)
    s2 = scenario_from_dict({"scenario": {"duration": 0.01, "time_step": 1e-5},
                             "disturbance": [{"kind": "wakes", "count": 3, "rotor_speed": 4000.0,
                                              "harmonics": [0.1]}]}, model=inc)
    assert _gust_k_max(s2, r2, make_source(inc)) == 8.0
    assert issubclass(RangeWarning, FitWarning)
