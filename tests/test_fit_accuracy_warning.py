"""A fit that misses its data is flagged (FitWarning), a good one is not.

The seed's supersonic fan (models/fan14.toml, the shipped table of the supersonic cascade)
has coefficients with square-root jumps at the acoustic cut-offs that a rational function
of a few lags cannot follow (max error ~90 % of the largest coefficient); the incompressible
stand-in's fit is within 1 %.  The threshold (25 % of the largest coefficient) lies between.
"""

import warnings

import pytest

from cascade_sim import statespace as ss
from cascade_sim.aero import make_source
from cascade_sim.config import load_model
from cascade_sim.errors import FitWarning
from cascade_sim.rotor import Rotor

from conftest import MODELS


def _fit(name):
    m = load_model(MODELS / name)
    return ss.fit_rotor_aero(Rotor.from_model(m), make_source(m), "roger-opt", 4)


def test_supersonic_fan_fit_is_flagged():
    with pytest.warns(FitWarning, match="misses its data by up to"):
        f = _fit("fan14.toml")
    assert f.motion.max_norm > 0.25


def test_good_fit_is_not_flagged():
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        f = _fit("fan14_incompressible.toml")
    assert f.motion.max_norm < 0.05 and f.gust.max_norm < 0.25
    assert not [w for w in rec if "misses its data" in str(w.message)]
