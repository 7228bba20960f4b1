"""Shared fixtures.

``SyntheticCascade`` is a test-only aerodynamic source that depends on the
interblade phase (Theodorsen's airfoil times a smooth trigonometric factor in β),
so that the coordinate-transform identities are exercised with a full [L]; the
identities tested with it hold for any ℓ(β), so the particular numbers do not matter.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

from cascade_sim.aero.source import AeroSource, as_beta
from cascade_sim.aero.theodorsen import theodorsen_k2l
from cascade_sim.config import model_from_dict

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"


def pytest_configure(config):
    # One fit cache for the whole session (cascade_sim.fitcache), shared by the xdist workers and
    # the commands the tests start (they inherit the environment), new for every session: a fit
    # is computed once per session and input, its result bit-identical (test_fitcache.py).
    import os
    import tempfile

    if "CASCADE_SIM_FIT_CACHE_DIR" not in os.environ:
        os.environ["CASCADE_SIM_FIT_CACHE_DIR"] = tempfile.mkdtemp(prefix="cascade_sim_test_fits_")
        config._cascade_fit_cache = os.environ["CASCADE_SIM_FIT_CACHE_DIR"]


def pytest_unconfigure(config):
    import os
    import shutil

    d = getattr(config, "_cascade_fit_cache", None)
    if d:
        shutil.rmtree(d, ignore_errors=True)
        os.environ.pop("CASCADE_SIM_FIT_CACHE_DIR", None)


class SyntheticCascade(AeroSource):
    def __init__(self, elastic_axis: float = 0.0, coupling: float = 0.3):
        self.elastic_axis = elastic_axis
        self.coupling = coupling

    def k2l(self, beta, k):
        beta = as_beta(beta)
        q = theodorsen_k2l(k, self.elastic_axis)
        c = self.coupling
        fac = 1 + c * np.exp(1j * beta) + 0.4 * c * np.exp(-2j * beta) - 0.2j * c * np.cos(3 * beta)
        return fac[:, None, None, None] * q[None]


def base_dict(dofs=("bending", "torsion"), n=7, **blade):
    b = {"dofs": list(dofs), "semi_chord": 0.5, "mass_ratio": 40.0, "elastic_axis": -0.3,
         "static_unbalance": 0.15, "radius_of_gyration": 0.5, "bending_frequency": 40.0,
         "torsion_frequency": 100.0, "structural_damping": 0.0}
    b.update(blade)
    if "bending" not in dofs:
        b.pop("bending_frequency")
        b.pop("static_unbalance")
    if "torsion" not in dofs:
        b.pop("torsion_frequency")
    return {"rotor": {"blades": n}, "blade": b, "flow": {"density": 1.2, "velocity": 60.0},
            "aero": {"model": "theodorsen"}}


def airfoil_dict():
    """The 2-DOF typical section on Theodorsen's aerodynamics (b 0.5 m, μ 100, a −0.5, x_α 0.25,
    r_α 0.5, 2 and 5 Hz, 20 m/s) as a model dict: the incompressible reference section of the
    fit tests (a fresh dict each call)."""
    return {"rotor": {"blades": 1},
            "blade": {"dofs": ["bending", "torsion"], "semi_chord": 0.5, "mass_ratio": 100.0,
                      "elastic_axis": -0.5, "static_unbalance": 0.25, "radius_of_gyration": 0.5,
                      "bending_frequency": 2.0, "torsion_frequency": 5.0},
            "flow": {"density": 1.2, "velocity": 20.0}, "aero": {"model": "theodorsen"}}


def compressor_dict(n=6, dofs=("bending", "torsion"), g=0.004, aero="flat_plate_cascade", mist=True):
    """A compressor-like rotor (models/compressor24.toml's section, N blades) as a model dict;
    ``mist`` adds a small alternate-like stiffness mistuning."""
    d = {"rotor": {"blades": n},
         "blade": {"dofs": list(dofs), "semi_chord": 0.04, "mass_ratio": 120.0, "elastic_axis": -0.2,
                   "static_unbalance": 0.1, "radius_of_gyration": 0.5, "bending_frequency": 120.0,
                   "torsion_frequency": 310.0, "structural_damping": g},
         "flow": {"density": 1.2, "velocity": 150.0},
         "aero": {"model": aero, "gap_chord": 0.9, "stagger": 45.0} if aero == "flat_plate_cascade"
         else {"model": aero}}
    if "bending" not in dofs:
        d["blade"].pop("bending_frequency"); d["blade"].pop("static_unbalance")
    if "torsion" not in dofs:
        d["blade"].pop("torsion_frequency")
    if mist:
        d["mistuning"] = {"stiffness": [0.01 * ((-1) ** i) * (1 + 0.3 * i / n) for i in range(n)]}
    return d


@pytest.fixture
def synthetic():
    return SyntheticCascade


@pytest.fixture
def make_model():
    def make(**kw):
        mist = kw.pop("mistuning", None)
        d = base_dict(**kw)
        if mist is not None:
            d["mistuning"] = mist
        return model_from_dict(d)

    return make



def eo_heave_reference(ss, rpm, dt, n_steps, n_blades, amplitude=50.0, engine_order=2):
    """The fixed-speed march of `ss` under an engine-order heave force, every blade's h.

    The force on blade i is ``amplitude·cos(EO·Ωt + 2π·EO·i/N)`` (Ω from `rpm`), marched by
    :class:`cascade_sim.march.LinearMarcher` with a first-order hold: the reference the
    speed-dependent march must equal when its ramp is flat.  Returns ``(N, n_steps)``.
    """
    from cascade_sim.march import LinearMarcher

    T = dt * np.arange(n_steps)
    U = np.zeros((ss.ninputs, T.size))
    th = 2 * np.pi * rpm / 60 * T
    names = list(ss.input_labels)
    for i in range(n_blades):
        U[names.index(f"force_h[{i}]")] = amplitude * np.cos(engine_order * th + 2 * np.pi * engine_order * i / n_blades)
    ref = LinearMarcher(ss, dt, hold="foh").run(U)
    ref = ref[0] if isinstance(ref, tuple) else ref
    out = list(ss.output_labels)
    return np.asarray(getattr(ref, "outputs", ref))[[out.index(f"blade_h[{i}]") for i in range(n_blades)]]

_NAME_PARSES: dict = {}


def validate_fmu(filename):
    """fmpy.validation.validate_fmu(filename), every check fmpy makes, with one shortcut: the
    structured-naming check parses each variable name with fmpy's Lark grammar (Earley, ~2 ms
    a name; fan14's FMU has 1600 names, ~4.3 s CPU of its 4.5 s validation, measured), and a name
    string already parsed by that grammar in this process gets the same answer (the same tree,
    or the same exception, which fmpy reports as the problem) without parsing it again: the FMI
    2.0 and 3.0 FMUs of one model share nearly all their names."""
    from unittest import mock

    import lark
    from fmpy.validation import validate_fmu as fmpy_validate_fmu

    class RememberingLark(lark.Lark):
        def parse(self, text, start=None, on_error=None):
            key = (self.source_grammar, str(self.options.start), start, on_error, text)
            if key not in _NAME_PARSES:
                try:
                    _NAME_PARSES[key] = (super().parse(text, start, on_error), None)
                except Exception as e:      # noqa: BLE001 (re-raised below, as fmpy saw it)
                    _NAME_PARSES[key] = (None, e)
            tree, err = _NAME_PARSES[key]
            if err is not None:
                raise err
            return tree

    with mock.patch.object(lark, "Lark", RememberingLark):
        return fmpy_validate_fmu(filename)


def unzip(path, d):
    """Extract the FMU (zip) ``path`` into directory ``d``; returns ``d`` (the FMU tests' helper)."""
    with zipfile.ZipFile(path) as zf:
        zf.extractall(d)
    return d


# ------------------------------------------------------------ FMU co-simulation helpers (fmpy, FMI 2 or 3)


def slave(version, unzipdir, name="inst", token=None):
    """(model description, fmpy co-simulation slave) of an extracted FMU; ``token`` overrides the GUID."""
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(unzipdir))
    cls = FMU2Slave if version == "2.0" else FMU3Slave
    ident = md.coSimulation.modelIdentifier
    s = cls(guid=token or md.guid, unzipDirectory=str(unzipdir), modelIdentifier=ident, instanceName=name)
    return md, s


def instantiate(version, s, logs=None):
    """Instantiate; FMI 3 log messages are appended to ``logs`` (FMI 2 ones go to stdout)."""
    if version == "2.0":
        s.instantiate()
    else:
        def log(env, status, category, message):
            if logs is not None:
                logs.append(message.decode())
        s.instantiate(logMessage=log)


def init(version, s, t0=0.0):
    """Initialise at start time ``t0``."""
    if version == "2.0":
        s.setupExperiment(startTime=t0)
        s.enterInitializationMode()
        s.exitInitializationMode()
    else:
        s.enterInitializationMode(startTime=t0)
        s.exitInitializationMode()


def get(version, s, vrs):
    """Real values of the value references ``vrs``."""
    return np.array(s.getReal(vrs) if version == "2.0" else s.getFloat64(vrs))


def put(version, s, vrs, vals):
    """Set real values; returns the fmpy status."""
    return s.setReal(vrs, list(vals)) if version == "2.0" else s.setFloat64(vrs, list(vals))
