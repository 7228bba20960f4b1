"""One-sided (added-only) mistuning patterns, the seed's Fig. 14 reading (issue 16, item 4)."""

import numpy as np
import pytest

from cascade_sim import mistuning as mt
from cascade_sim.aero import make_source
from cascade_sim.config import load_model
from cascade_sim.errors import AnalysisError
from cascade_sim.rotor import Rotor

from conftest import MODELS


@pytest.fixture(scope="module")
def fan():
    m = load_model(MODELS / "fan14_incompressible.toml")
    r, src = Rotor.from_model(m), make_source(m)
    return r, src, mt.StabilityKernel.from_rotor(r, src)


def test_one_sided_alternate_is_added_mass_on_every_other_blade(fan):
    r, src, ker = fan
    d = mt.alternate_mistuning(r, src, 0.002, "mass", kernel=ker, verify_pk=False, sided="one")
    x = d.values
    delta = x.max()
    # Δ, 0, Δ, 0 ... (or shifted by one blade): half the blades nominal
    assert np.all((np.isclose(x, 0.0, atol=0)) | np.isclose(x, delta, rtol=1e-12))
    assert np.count_nonzero(x) == r.n_blades // 2 and np.all(x[::2] == x[0]) and np.all(x[1::2] == x[1])
    # eq.90a, ψ = [(1/N) Σ x⁴]^{1/4} = Δ/2^{1/4} for N even
    assert d.psi == pytest.approx(delta / 2 ** 0.25, rel=1e-12)
    # Δ is Brent's root of margin(Δ) = ζ̄ with xtol 1e-12, so the margin misses ζ̄ by
    # ~|dζ/dΔ|·1e-12 (measured 1e-15); 1e-9 leaves room for eigensolver rounding
    assert ker.margin(x, np.zeros(r.n_blades)) == pytest.approx(0.002, abs=1e-9)


def test_one_sided_optimum_adds_only_and_beats_its_alternate(fan):
    # The optimum is bounded to x ≥ 0; it meets ζ̄ (within optimal_mistuning's feasibility
    # slack of 1e-6) and costs no more than the one-sided alternate pattern: the starts at
    # 0.8× that pattern converge back to it (measured ψ = 0.13412 for both, = alt.psi to
    # 1e-11), the random ones lower (the optimum, ψ = 0.11198).
    r, src, ker = fan
    alt = mt.alternate_mistuning(r, src, 0.002, "mass", kernel=ker, verify_pk=False, sided="one")
    opt = mt.optimal_mistuning(r, src, 0.002, "mass", kernel=ker, verify_pk=False, sided="one", starts=4)
    assert opt.values.min() >= 0.0
    assert opt.margin >= 0.002 - 1e-6
    assert opt.psi <= alt.psi * (1 + 1e-9)
    # added-only patterns (x ≥ 0) are a subset of the two-sided ones, so their least ψ cannot
    # be smaller (for the global optima; both runs are local, measured 0.112 against 0.062)
    two = mt.optimal_mistuning(r, src, 0.002, "mass", kernel=ker, verify_pk=False, starts=4)
    assert opt.psi > two.psi


def test_sided_errors(fan):
    r, src, ker = fan
    with pytest.raises(AnalysisError, match="sided = 'three'"):
        mt.alternate_mistuning(r, src, 0.002, "mass", kernel=ker, sided="three")
    with pytest.raises(AnalysisError, match="needs kind 'mass' or 'stiffness'"):
        mt.optimal_mistuning(r, src, 0.002, "both", kernel=ker, sided="one")
