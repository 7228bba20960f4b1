"""The seed's fan at M = 1.317 (models/fan14.toml: the supersonic cascade's shipped table).

Issue 16 item 5: the mistuning findings of the seed's Figs 9-16 that are robust enough to
test, on the real (supersonic) fan rather than the incompressible stand-in.  The table is
checked against the operator it was generated from, so these tests cannot pass on a stale
or hand-edited table.  Stagger 55° and pitch axis a = 0 are ours (the seed gives
neither): the tolerances below are the seed's qualitative statements, with the margins we
measured beside them.
"""

from __future__ import annotations

import numpy as np
import pytest

from cascade_sim import flutter
from cascade_sim import mistuning as mt
from cascade_sim.aero import make_source
from cascade_sim.aero.supersonic import SupersonicCascade
from cascade_sim.aero.table import AeroTable
from cascade_sim.config import load_model
from cascade_sim.rotor import Rotor

from conftest import MODELS

FAN = MODELS / "fan14.toml"


@pytest.fixture(scope="module")
def fan():
    m = load_model(FAN)
    return m, Rotor.from_model(m), make_source(m)


def test_table_is_the_operator(fan):
    # Reference: SupersonicCascade itself with the generator's settings
    # (models/tables/make_fan14_supersonic.py): at table points the table returns its
    # knots, so the two agree to the CSV's printing precision (repr: ~1e-15 relative).
    m, rotor, src = fan
    assert isinstance(src, AeroTable)
    k = float(src.k[np.argmin(np.abs(src.k - 0.495))])
    beta = 2 * np.pi * np.array([0, 3, 13]) / 14
    op = SupersonicCascade(1 / 1.404, 55.0, 1.317, elastic_axis=0.0, n_panels=48)
    ref = op.k2l(beta, [k])
    got = src.k2l(beta, [k])
    assert np.abs(got - ref).max() < 1e-10 * np.abs(ref).max()


def test_fig9_fig10_influence_and_tuned_eigenvalues(fan):
    # Seed Figs 9-10: Im L_0 < 0 (self-damped), banded influence coefficients (the blade
    # and its two neighbours dominate), four of the 14 tuned eigenvalues unstable.
    # Measured (fixed-k, table): |L_r| = 1.79, 1.91, 0.34, 0.20 ... for r = 0..3.
    # Tolerance: the statements themselves (sign, ratio < 1/3, count).
    m, rotor, src = fan
    A = flutter.travelling_wave_aero(rotor, src, rotor.k_ref)[0][:, 0, 0]
    n = A.size
    L = np.array([np.mean(A * np.exp(2j * np.pi * r * np.arange(n) / n)) for r in range(n)])
    assert L[0].imag < 0
    assert np.abs(L[2:-1]).max() < max(abs(L[0]), abs(L[1]), abs(L[-1])) / 3
    res = flutter.tuned(rotor, src)
    assert int(np.sum((1j * res.Omega).real > 0)) == 4


@pytest.fixture(scope="module")
def designs(fan):
    m, rotor, src = fan
    ker = mt.StabilityKernel.from_rotor(rotor, src)
    opt = mt.optimal_mistuning(rotor, src, 0.002, "mass", starts=4, kernel=ker, verify_pk=False)
    alt = mt.alternate_mistuning(rotor, src, 0.002, "mass", kernel=ker, verify_pk=False)
    return ker, opt, alt


def test_fig11_optimal_cost_hardly_depends_on_blade_count(fan):
    # Seed Fig. 11: "the optimal cost for 12, 13 and 14-bladed rotors are very similar".
    # Measured at ζ̄ = 0.002 (4 starts): see the README table; asserted: the spread of
    # ψ_opt over N = 12, 13, 14 within 25 % of their mean, and alternate dearer than
    # optimal for N = 14 (the seed: nearly twice).
    m, rotor, src = fan
    curve = mt.cost_curve(rotor, src, [0.002], (12, 13, 14), "mass", starts=4, alternate_blades=(14,))
    psi = np.array([curve["optimal"][n][0] for n in (12, 13, 14)], dtype=float)
    assert np.all(np.isfinite(psi))
    assert (psi.max() - psi.min()) < 0.25 * psi.mean()
    assert curve["alternate"][14][0] > 1.1 * curve["optimal"][14][0]


def test_fig15_16_optimal_more_sensitive_to_scatter_than_alternate(designs):
    # Seed Figs 15-16: 1 % RMS mass scatter takes the optimal design from 0.002 to −0.00317
    # (worst case) and the alternate one from 0.00171 to 0.00047: the optimum loses far
    # more margin.  Asserted: the optimal design's worst-case loss is at least twice the
    # alternate design's (measured ratio in the README table), and both designs meet ζ̄.
    ker, opt, alt = designs
    assert opt.margin > 0.002 - 1e-5 and alt.margin > 0.002 - 1e-5
    w_opt = mt.worst_case_errors(ker, opt.mass, opt.stiffness, 0.01, "mass", starts=4).margin
    w_alt = mt.worst_case_errors(ker, alt.mass, alt.stiffness, 0.01, "mass", starts=4).margin
    assert (opt.margin - w_opt) > 2 * (alt.margin - w_alt)
    assert w_opt < 0 < w_alt + 1e-3


def test_fig14_optimal_pattern_is_nearly_alternate(designs):
    # Seed Fig. 14: the optimal patterns are "almost alternate" (neighbours mistuned
    # oppositely, broken at one or two points).  Asserted: the pattern's projection on the
    # alternate shape (−1)^i carries at least half of its energy.
    ker, opt, alt = designs
    x = np.asarray(opt.mass)
    n = x.size
    shape = (-1.0) ** np.arange(n) / np.sqrt(n)
    x0 = x - x.mean()
    assert (x0 @ shape) ** 2 > 0.5 * (x0 @ x0)
