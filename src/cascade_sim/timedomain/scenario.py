"""Scenario files (TOML) and the disturbances they describe, as input signals.

A scenario names a model file, a duration and a time step, and any number of
``[[disturbance]]`` entries; each disturbance is turned into samples of the
rotor state-space inputs (``force.h[i]``, ``force.alpha[i]`` in N/m and N·m/m,
``gust.w[i]`` in m/s, see :mod:`cascade_sim.statespace`), into state jumps
(initial conditions, velocity jumps), or into a contact law (``rub``, see
:mod:`cascade_sim.timedomain.contact`); a ``blade_loss`` switches the structure
(:mod:`cascade_sim.timedomain.bladeloss`) and a ``surge`` varies the flow velocity
(:mod:`cascade_sim.timedomain.surge`, :mod:`cascade_sim.timedomain.lpv`).

Circumferential disturbances (``wakes``, ``distortion``, ``rotating_stall``) are
patterns w(θ) of upwash over the annulus angle θ, fixed in the stator frame or
rotating at a fraction of rotor speed; blade i sits at θ_i(t) = 2πi/N + Ω_r t
(rotor speed Ω_r), so it sees w_i(t) = w(θ_i(t) − Ω_p t), Ω_p the pattern's own
speed.  A pattern of circumferential order e then reaches blade i with the phase
e·2πi/N: the interblade phase of engine order e.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import limits
from ..config import Model, input_file, load_model, parse_toml
from ..config import model_error as _err
from ..errors import ModelError, SizeError
from ..io_utils import read_text
from ..structure.blade import SECTION_SYMBOL
from .march import MarchError, select_outputs
from .speed_profile import parse_run_up

KINDS = ("impact", "rub", "wakes", "distortion", "rotating_stall", "gust", "prescribed", "initial",
         "blade_loss", "surge")
DOFS = ("bending", "torsion")


@dataclass
class Disturbance:
    """One validated ``[[disturbance]]`` entry: its kind and its parameters (SI)."""

    kind: str
    params: dict
    index: int


@dataclass
class Scenario:
    """A validated scenario.

    Attributes
    ----------
    file : str
    model : Model
    duration, time_step : float (s)
    fit : dict
        Options for the rational fit (method, lags, k_max, ...).
    disturbances : list of Disturbance
    output : dict
        ``signals`` (globs), ``file``, ``format`` (list), ``plots`` (bool), ``blades`` (plotted).
    aero : bool
        False switches the aerodynamics off (structure in vacuum).
    clamped : bool
        True clamps the structure: the aerodynamic operator alone is driven by the
        prescribed motions and gusts (indicial tests).  Implied by ``prescribed``.
    limits : dict
        ``max_steps`` and ``max_memory`` (GiB): the size limits of the run.
    """

    file: str
    model: Model
    duration: float
    time_step: float
    fit: dict
    disturbances: list[Disturbance]
    output: dict
    aero: bool = True
    name: str = "scenario"
    hold: str = "foh"
    clamped: bool = False
    limits: dict = field(default_factory=lambda: {"max_steps": limits.MAX_STEPS,
                                                  "max_memory": limits.MAX_MEMORY_GIB})
    speed_profile: dict | None = None  # [speed_profile]: a run through resonance (cascade_sim.runup)

    @property
    def time(self) -> NDArray[np.float64]:
        n = int(round(self.duration / self.time_step))
        return self.time_step * np.arange(n + 1)

    def of_kind(self, kind: str) -> list[Disturbance]:
        return [d for d in self.disturbances if d.kind == kind]


# ---------------------------------------------------------------------------- validation
_SCEN_KEYS = {"model": str, "duration": float, "time_step": float, "name": str, "aero": bool,
              "hold": str, "clamped": bool, "max_steps": int, "max_memory": float, "linear_range": dict}
FIT_METHODS = ("auto", "poles", "roger", "roger-opt", "seed", "minimum-state")
#: the most lag roots (or lag states) a scenario's fit may ask for
MAX_LAGS = 24
#: the most reduced frequencies of the motion fit's grid (``[fit] k_points``)
MAX_K_POINTS = 1000
#: the largest magnitude of a disturbance number (forces, speeds, amplitudes...), except
#: those listed in _DIST_LIMITS; outputs stay finite far beyond any physical load
MAX_DISTURBANCE_VALUE = 1e9
_DIST_LIMITS = {"stiffness": 1e12, "rotor_speed": 1e6, "count": 10_000, "cells": 10_000}
_FIT_KEYS = {"method": str, "lags": int, "k_max": float, "k_points": int, "steady": str, "noise": float,
             "tol": float, "cutoff_poles": int, "speeds": int, "speed_of_sound": float,
             "gust_k_max": float}
_OUT_KEYS = {"signals": list, "file": str, "format": (str, list), "plots": bool, "blades": list}

_DIST_KEYS: dict[str, dict[str, Any]] = {
    "impact": {"blades": (int, list), "dof": str, "shape": str, "peak": float, "duration": float,
               "start": float, "velocity": float, "station": int, "chord_point": float},
    "rub": {"rotor_speed": float, "zone_start": float, "zone_extent": float, "depth": (float, list),
            "depth_times": list, "stiffness": float, "damping": float, "friction": float,
            "slip_velocity": float, "contact_point": float, "tip_clearance": float, "blade_radius": float,
            "lean": float, "stagger": float},
    "wakes": {"count": int, "rotor_speed": float, "width": float, "depth": float, "harmonics": list,
              "phases": list, "start": float},
    "distortion": {"rotor_speed": float, "orders": list, "amplitudes": list, "phases": list, "start": float},
    "rotating_stall": {"rotor_speed": float, "cells": int, "speed_fraction": float, "amplitude": float,
                       "width": float, "start": float},
    "gust": {"shape": str, "amplitude": float, "length": float, "start": float, "blade_delay": float,
             "velocity": float},
    "prescribed": {"blade": int, "dof": str, "signal": str, "amplitude": float, "start": float,
                   "frequency": float},
    "initial": {"pattern": str, "nodal_diameter": int, "blade": int, "dof": str, "amplitude": float},
    # blade loss and surge: see cascade_sim.timedomain.bladeloss and cascade_sim.timedomain.surge
    "blade_loss": {"blade": int, "time": float, "struck_blade": int, "fragment_mass": float,
                   "fragment_speed": float, "restitution": float, "strike_delay": float, "duration": float,
                   "peak": float, "shape": str, "dof": str, "station": int, "chord_point": float, "span": float,
                   "stub_mass": float, "stub_stiffness": float, "stub_frequency": float},
    "surge": {"times": list, "flow": list, "B": float, "helmholtz_frequency": float, "throttle": float,
              "convention": str, "gamma": float, "psi0": float, "H": float, "W": float, "compressor_lag": float,
              "perturbation": float,
              "design_flow": float, "start": float, "min_velocity": float, "max_incidence": float,
              "velocity_nodes": int},
}
_DIST_REQUIRED = {
    "impact": ("blades",), "rub": ("rotor_speed", "zone_extent", "depth", "stiffness"),
    "wakes": ("count", "rotor_speed"), "distortion": ("rotor_speed", "orders", "amplitudes"),
    "rotating_stall": ("rotor_speed", "cells", "speed_fraction", "amplitude"),
    "gust": ("shape", "amplitude"), "prescribed": ("blade", "dof", "signal", "amplitude"),
    "initial": ("pattern", "dof", "amplitude"),
    "blade_loss": ("blade", "time"), "surge": (),
}
_CHOICES = {
    ("impact", "shape"): ("half_sine", "rectangle", "triangle"),
    ("gust", "shape"): ("sharp", "one_minus_cos"),
    ("prescribed", "signal"): ("step", "ramp", "impulse", "sine"),
    ("initial", "pattern"): ("travelling_wave", "standing_wave", "blade"),
    ("blade_loss", "shape"): ("half_sine", "rectangle", "triangle"),
}


def _check_value(value: Any, want: Any, key: str, file: str) -> Any:
    wants = want if isinstance(want, tuple) else (want,)
    for w in wants:
        if w is float and isinstance(value, (int, float)) and not isinstance(value, bool):
            if not math.isfinite(float(value)):
                raise _err(f"value {value!r} is not finite (expected a finite real number)", file, key)
            return float(value)
        if w is int and isinstance(value, int) and not isinstance(value, bool):
            return value
        if w is bool and isinstance(value, bool):
            return value
        if w is str and isinstance(value, str):
            return value
        if w is dict and isinstance(value, dict):
            return value
        if w is list and isinstance(value, list):
            for v in value:
                if isinstance(v, float) and not math.isfinite(v):
                    raise _err(f"value {value!r} holds a non-finite number", file, key)
            return value
    names = " or ".join({float: "a number", int: "an integer", bool: "true/false", str: "a string",
                         list: "a list", dict: "a table"}[w] for w in wants)
    raise _err(f"value {value!r} has the wrong type (expected {names})", file, key)


def _table(data: dict, name: str, schema: dict, file: str, required=()) -> dict:
    sub = data.get(name, {})
    if not isinstance(sub, dict):
        raise _err(f"{name!r} must be a table", file, name)
    out = {}
    for key, value in sub.items():
        full = f"{name}.{key}"
        if key not in schema:
            raise _err(f"unknown key (expected one of: {', '.join(sorted(schema))})", file, full)
        out[key] = _check_value(value, schema[key], full, file)
    for key in required:
        if key not in out:
            raise _err("missing key", file, f"{name}.{key}")
    return out


def _positive(p: dict, key: str, where: str, file: str, allow_zero: bool = False) -> None:
    if key in p:
        v = p[key]
        if (v < 0) if allow_zero else (v <= 0):
            raise _err(f"value {v!r} must be {'>= 0' if allow_zero else '> 0'}", file, f"{where}.{key}")


def _disturbance(d: Any, i: int, model: Model, file: str) -> Disturbance:
    where = f"disturbance[{i}]"
    if not isinstance(d, dict):
        raise _err("each [[disturbance]] must be a table", file, where)
    kind = d.get("kind")
    if kind not in KINDS:
        raise _err(f"kind {kind!r} is not one of {list(KINDS)}", file, f"{where}.kind")
    schema = dict(_DIST_KEYS[kind], kind=str)
    p = _table({where: d}, where, schema, file, _DIST_REQUIRED[kind])
    p.pop("kind")
    for (k, key), choices in _CHOICES.items():
        if k == kind and key in p and p[key] not in choices:
            raise _err(f"value {p[key]!r} is not one of {list(choices)}", file, f"{where}.{key}")
    for key in ("harmonics", "phases", "amplitudes", "depth", "depth_times", "orders", "times", "flow"):
        if isinstance(p.get(key), list):
            vals = p[key]
            if not vals or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
                raise _err(f"value {vals!r} must be a non-empty list of numbers", file, f"{where}.{key}")
            if key == "orders" and not all(isinstance(v, int) and v > 0 for v in vals):
                raise _err(f"value {vals!r} must be positive integers (engine orders)", file, f"{where}.{key}")
    n = model.blades
    dofs = model.blade.dofs
    if "dof" in p and p["dof"] not in dofs:
        raise _err(f"value {p['dof']!r}: the model's blades have DOFs {list(dofs)}", file, f"{where}.dof")
    for key in ("duration", "rotor_speed", "stiffness", "length", "width", "frequency", "count", "cells",
                "zone_extent", "slip_velocity", "speed_fraction"):
        _positive(p, key, where, file)
    for key in ("fragment_mass", "span", "helmholtz_frequency", "throttle", "B", "H", "W", "max_incidence",
                "design_flow"):
        _positive(p, key, where, file)
    for key in ("start", "damping", "friction", "blade_delay", "tip_clearance", "time", "strike_delay",
                "compressor_lag", "min_velocity"):
        _positive(p, key, where, file, allow_zero=True)
    _positive(p, "blade_radius", where, file)
    for key, v in p.items():
        vals = v if isinstance(v, list) else [v]
        lim = _DIST_LIMITS.get(key, MAX_DISTURBANCE_VALUE)
        for x in vals:
            if isinstance(x, (int, float)) and not isinstance(x, bool) and abs(x) > lim:
                raise _err(f"value {x!r} is too large (expected a magnitude of at most {lim:g})", file, f"{where}.{key}")
    if kind == "blade_loss" and "struck_blade" in p:
        b = p["struck_blade"]
        if not 0 <= b < n or b == p["blade"]:
            raise _err(f"value {b!r} is not a blade index in 0..{n - 1} other than the lost blade {p['blade']}",
                       file, f"{where}.struck_blade")
    blades = p.get("blades", p.get("blade"))
    if blades is not None:
        lst = blades if isinstance(blades, list) else [blades]
        for b in lst:
            if isinstance(b, bool) or not isinstance(b, int) or not 0 <= b < n:
                raise _err(f"value {b!r} is not a blade index in 0..{n - 1}", file,
                           f"{where}.{'blades' if 'blades' in p else 'blade'}")
    if kind == "impact":
        # a force on one coordinate (dof), or a point force normal to the chord at a spanwise
        # station (station, chord_point), distributed to the coordinates through the mode shapes
        if ("dof" in p) == ("station" in p):
            raise _err("give either dof (a force on one blade coordinate) or station (a point force at a "
                       "spanwise station, with chord_point)", file, f"{where}.dof")
        if "station" in p:
            ns = model.blade.stations["radius"].size if model.blade.stations is not None else 1
            if not -ns <= p["station"] < ns:
                raise _err(f"value {p['station']!r} is not a station index in [-{ns}, {ns - 1}]", file,
                           f"{where}.station")
            if "velocity" in p:
                raise _err("a velocity jump needs a dof, not a station", file, f"{where}.velocity")
            p.setdefault("chord_point", model.blade.elastic_axis if model.blade.stations is None
                         else float(model.blade.stations["elastic_axis"][p["station"]]))
            limits.check_number(p["chord_point"], "chord_point", file=file, key=f"{where}.chord_point",
                                low=limits.RANGES["disturbance.chord_point"][0],
                                high=limits.RANGES["disturbance.chord_point"][1],
                                unit=limits.RANGES["disturbance.chord_point"][2])
        elif "chord_point" in p:
            raise _err("only used with station", file, f"{where}.chord_point")
        if ("peak" in p) == ("velocity" in p):
            raise _err("give either peak (force pulse) or velocity (velocity jump)", file, f"{where}.peak")
        if "peak" in p and "duration" not in p:
            raise _err("missing key (a force pulse needs a duration)", file, f"{where}.duration")
        p.setdefault("shape", "half_sine")
        p.setdefault("start", 0.0)
        p["blades"] = blades if isinstance(blades, list) else [blades]
    elif kind == "wakes":
        if "harmonics" not in p and ("width" not in p or "depth" not in p):
            raise _err("give harmonics (amplitudes, m/s) or width (rad) and depth (m/s)", file, f"{where}.harmonics")
        if "phases" in p and ("harmonics" not in p or len(p["phases"]) != len(p["harmonics"])):
            n_h = len(p["harmonics"]) if "harmonics" in p else 0
            raise _err(f"has {len(p['phases'])} values, expected one per harmonic ({n_h}: "
                       "phases go with harmonics)", file, f"{where}.phases")
    elif kind == "distortion":
        if len(p["orders"]) != len(p["amplitudes"]) or ("phases" in p and len(p["phases"]) != len(p["orders"])):
            raise _err("orders, amplitudes (and phases) must have the same length", file, f"{where}.amplitudes")
    elif kind == "prescribed":
        if p["signal"] == "sine" and "frequency" not in p:
            raise _err("missing key (a sine needs a frequency in Hz)", file, f"{where}.frequency")
        p.setdefault("start", 0.0)
    elif kind == "initial":
        if p["pattern"] in ("travelling_wave", "standing_wave") and "nodal_diameter" not in p:
            raise _err(f"missing key (pattern {p['pattern']!r} needs a nodal_diameter)", file, f"{where}.nodal_diameter")
        if p["pattern"] == "blade" and "blade" not in p:
            raise _err("missing key (pattern 'blade' needs a blade index)", file, f"{where}.blade")
    elif kind == "gust":
        p.setdefault("start", 0.0)
        p.setdefault("blade_delay", 0.0)
        if p["shape"] == "one_minus_cos" and "length" not in p:
            raise _err("missing key (a 1-cos gust needs its length in m)", file, f"{where}.length")
    elif kind == "blade_loss":
        _blade_loss(p, model, file, where)
    elif kind == "surge":
        _surge(p, file, where)
    elif kind == "rub":
        depths = p["depth"] if isinstance(p["depth"], list) else [p["depth"]]
        if any(x < 0 for x in depths):
            raise _err(f"value {p['depth']!r} must be >= 0 (the casing bump's height, m)", file, f"{where}.depth")
        if p["zone_extent"] > 360.0:
            raise _err(f"value {p['zone_extent']!r} must be at most 360 degrees", file, f"{where}.zone_extent")
        if "depth_times" in p and np.any(np.diff(np.asarray(p["depth_times"], dtype=float)) <= 0):
            raise _err(f"value {p['depth_times']!r} must be strictly increasing", file, f"{where}.depth_times")
        if isinstance(p["depth"], list):
            times = p.get("depth_times")
            if times is None or len(times) != len(p["depth"]):
                raise _err("a depth history needs depth_times of the same length", file, f"{where}.depth_times")
    return Disturbance(kind, p, i)


def _blade_loss(p: dict, model: Model, file: str, where: str) -> None:
    """A ``blade_loss``: the strike is a fragment (fragment_mass, fragment_speed, duration) or a
    pulse (peak, duration), or absent; it acts at a point (station) or on a coordinate (dof)."""
    if model.blades < 2:
        raise _err("a blade loss needs a rotor of at least 2 blades", file, f"{where}.blade")
    if getattr(model, "coupling", None) is not None:
        raise _err("blade loss needs structurally uncoupled blades (the coupled model does not describe the "
                   "root stub left behind)", file, f"{where}.blade")
    if "stub_mass" in p and not 0 < p["stub_mass"] <= 1:
        raise _err(f"value {p['stub_mass']!r} must be in (0, 1] (the fraction of the blade's mass its root stub "
                   "keeps)", file, f"{where}.stub_mass")
    for key in ("stub_stiffness", "stub_frequency"):
        if key in p and "stub_mass" not in p:
            raise _err("only used with a root stub (stub_mass)", file, f"{where}.{key}")
        if key in p and not p[key] > 0:
            raise _err(f"value {p[key]!r} must be > 0", file, f"{where}.{key}")
    if "stub_stiffness" in p and "stub_frequency" in p:
        raise _err("give either stub_stiffness (a fraction of the blade's) or stub_frequency (Hz), not both",
                   file, f"{where}.stub_frequency")
    frag, pk = "fragment_mass" in p, "peak" in p
    if frag and pk:
        raise _err("give either fragment_mass (with fragment_speed) or peak, not both", file, f"{where}.peak")
    if frag and "fragment_speed" not in p:
        raise _err("missing key (a fragment needs its speed relative to the struck blade, m/s)", file,
                   f"{where}.fragment_speed")
    if "fragment_speed" in p and not frag:
        raise _err("only used with fragment_mass", file, f"{where}.fragment_speed")
    if "restitution" in p and not 0 <= p["restitution"] <= 1:
        raise _err(f"value {p['restitution']!r} must be in [0, 1] (coefficient of restitution)", file,
                   f"{where}.restitution")
    if not (frag or pk):
        for key in ("duration", "dof", "station", "span", "strike_delay", "shape", "struck_blade", "chord_point"):
            if key in p:
                raise _err("only used with a strike (fragment_mass or peak)", file, f"{where}.{key}")
        return
    if "duration" not in p:
        raise _err("missing key (the strike's contact time, s)", file, f"{where}.duration")
    if ("dof" in p) == ("station" in p):
        raise _err("give either dof (a force on one blade coordinate) or station (a point force at a spanwise "
                   "station, with chord_point)", file, f"{where}.dof")
    if "station" in p:
        ns = model.blade.stations["radius"].size if model.blade.stations is not None else 1
        if not -ns <= p["station"] < ns:
            raise _err(f"value {p['station']!r} is not a station index in [-{ns}, {ns - 1}]", file, f"{where}.station")
        if "span" in p:
            raise _err("a point force at a station needs no span", file, f"{where}.span")
        p.setdefault("chord_point", model.blade.elastic_axis if model.blade.stations is None
                     else float(model.blade.stations["elastic_axis"][p["station"]]))
    else:
        if "chord_point" in p:
            raise _err("only used with station", file, f"{where}.chord_point")
        if frag and "span" not in p:
            raise _err("missing key (a fragment's force on a coordinate is per unit span: give the span, m, "
                       "it is spread over, or a station)", file, f"{where}.span")
    p.setdefault("shape", "half_sine")
    p.setdefault("strike_delay", 0.0)


def _moore_greitzer_form(p: dict, file: str, where: str) -> None:
    """Greitzer's model given in Moore and Greitzer's (1986) form, converted in place.

    ``convention = "moore_greitzer"`` reads ``psi0``/``H`` in Ψ' = Δp/(ρU²) and the throttle
    as ``gamma`` of Φ_T = γ√Ψ' (Gravdahl 1998, eq. 2.6), and stores them in Greitzer's
    Ψ = Δp/(½ρU²) = 2Ψ' that the model marches: ψ₀ → 2ψ₀, H → 2H, K_T = 2/γ²
    (:meth:`cascade_sim.timedomain.surge.Greitzer.from_moore_greitzer`).  B, W and the
    Helmholtz frequency are the same in both forms."""
    conv = p.get("convention", "greitzer")
    if conv not in ("greitzer", "moore_greitzer"):
        raise _err(f"value {conv!r} is not 'greitzer' (Psi = dp/(rho U^2/2), throttle K_T) or 'moore_greitzer' "
                   "(Psi' = dp/(rho U^2), throttle gamma)", file, f"{where}.convention")
    if conv == "greitzer":
        if "gamma" in p:
            raise _err("gamma is the Moore-Greitzer throttle coefficient: give convention = \"moore_greitzer\" "
                       "or the throttle K_T", file, f"{where}.gamma")
        return
    if "throttle" in p or "gamma" not in p:
        raise _err("the Moore-Greitzer form takes the throttle as gamma (Phi_T = gamma sqrt(Psi')), not throttle",
                   file, f"{where}.{'throttle' if 'throttle' in p else 'gamma'}")
    if not 1e-3 <= p["gamma"] <= 1e3:
        raise _err(f"value {p['gamma']!r} is outside [0.001, 1000] (the throttle coefficient gamma)",
                   file, f"{where}.gamma")
    p["throttle"] = 2.0 / p.pop("gamma") ** 2
    for key, default in (("psi0", 0.3), ("H", 0.18)):
        p[key] = 2.0 * p.get(key, default)
    p["convention"] = "greitzer"        # converted: a second validation leaves it as it is


def _surge(p: dict, file: str, where: str) -> None:
    """A ``surge``: a flow-coefficient table (times, flow) or Greitzer's model (B,
    helmholtz_frequency, throttle and the characteristic)."""
    table = "times" in p or "flow" in p
    greitzer = "B" in p
    g_keys = ("B", "helmholtz_frequency", "throttle", "gamma", "convention", "psi0", "H", "W", "compressor_lag",
              "perturbation")
    if table == greitzer:
        raise _err("give either a table (times, flow: flow coefficients c_x/U_b over time) or Greitzer's "
                   "model (B, helmholtz_frequency, throttle)", file, f"{where}.B")
    if table:
        for key in g_keys:
            if key in p:
                raise _err("only used with Greitzer's model (B)", file, f"{where}.{key}")
        if "times" not in p or "flow" not in p or len(p["times"]) != len(p["flow"]) or len(p["times"]) < 2:
            raise _err("a flow table needs times and flow of the same length (at least 2)", file, f"{where}.flow")
        if np.any(np.diff(np.asarray(p["times"], dtype=float)) <= 0):
            raise _err(f"value {p['times']!r} must be strictly increasing", file, f"{where}.times")
        if "design_flow" not in p and not p["flow"][0] > 0:
            raise _err(f"value {p['flow'][0]!r}: the first flow coefficient is the design flow and must be > 0 "
                       "(or give design_flow)", file, f"{where}.flow")
    else:
        _moore_greitzer_form(p, file, where)
        for key in ("helmholtz_frequency", "throttle"):
            if key not in p:
                raise _err("missing key (Greitzer's model needs B, helmholtz_frequency in Hz and throttle K_T)",
                           file, f"{where}.{key}")
        # the model's ranges: B of real compression systems (Greitzer's 0.1-5, with margin),
        # a characteristic of order-one coefficients, a throttle that crosses it
        for key, lo, hi in (("B", 0.01, 100.0), ("throttle", 1e-3, 1e3), ("psi0", 0.0, 10.0), ("H", 1e-3, 10.0),
                            ("W", 1e-3, 10.0), ("compressor_lag", 0.0, 100.0), ("perturbation", -1.0, 1.0)):
            if key in p and not lo <= p[key] <= hi:
                raise _err(f"value {p[key]!r} is outside [{lo:g}, {hi:g}] (Greitzer's nondimensional model)",
                           file, f"{where}.{key}")
    if "velocity_nodes" in p and not 2 <= p["velocity_nodes"] <= 100_000:
        raise _err(f"value {p['velocity_nodes']!r} must be an integer in [2, 100000]", file, f"{where}.velocity_nodes")
    p.setdefault("start", 0.0)


def scenario_from_dict(data: dict, file: str = "<dict>", base_dir: Path | None = None,
                       model: Model | None = None) -> Scenario:
    """Validate a parsed scenario and load its model (relative to the scenario's folder)."""
    for top in data:
        if top not in ("scenario", "fit", "disturbance", "output", "speed_profile"):
            raise _err("unknown table (expected scenario, fit, disturbance, output, speed_profile)", file, top)
    sc = _table(data, "scenario", _SCEN_KEYS, file, ("duration", "time_step") + (() if model else ("model",)))
    fit = _table(data, "fit", _FIT_KEYS, file)
    if fit.get("steady", "auto") not in ("auto", "extrapolate", "free"):
        raise _err(f"value {fit['steady']!r} is not 'auto', 'extrapolate' or 'free'", file, "fit.steady")
    if "noise" in fit and not (0 < fit["noise"] < 1):
        raise _err(f"value {fit['noise']!r}: expected a relative noise level in (0, 1), e.g. 0.01",
                   file, "fit.noise")
    out = _table(data, "output", _OUT_KEYS, file)
    _positive(sc, "duration", "scenario", file)
    _positive(sc, "time_step", "scenario", file)
    for key in ("duration", "time_step"):
        limits.in_range(sc[key], f"scenario.{key}", file)
    if sc["time_step"] > sc["duration"]:
        raise _err(f"value {sc['time_step']!r} is longer than the duration {sc['duration']!r}", file,
                   "scenario.time_step")
    max_steps = sc.get("max_steps", limits.MAX_STEPS)
    if max_steps < 1:
        raise _err(f"value {max_steps!r} must be a positive integer", file, "scenario.max_steps")
    sc.setdefault("max_memory", limits.MAX_MEMORY_GIB)
    _positive(sc, "max_memory", "scenario", file)
    n_steps = sc["duration"] / sc["time_step"]
    if n_steps > max_steps:
        raise SizeError(f"value {sc['duration']!r}: {n_steps:.4g} time steps of {sc['time_step']:g} s, more "
                        f"than the limit max_steps = {max_steps} (each step keeps every signal: about "
                        f"{limits.gib(8.0 * n_steps * 100)} per 100 signals); set [scenario] max_steps "
                        "higher to run it anyway, or lengthen the time step", file=file, key="scenario.duration")
    if sc.get("hold", "foh") not in ("zoh", "foh"):
        raise _err(f"value {sc['hold']!r} is not 'zoh' or 'foh'", file, "scenario.hold")
    if model is None:
        model = load_model(input_file(sc["model"], base_dir, file, "scenario.model", "model file"))
    dists = data.get("disturbance", [])
    if not isinstance(dists, list):
        raise _err("use [[disturbance]] (an array of tables)", file, "disturbance")
    disturbances = [_disturbance(d, i, model, file) for i, d in enumerate(dists)]
    fit = _fit_options(fit, model, file)
    for d in disturbances:
        _check_timing(d, sc["duration"], sc["time_step"], model, file)
    for d in disturbances:
        if d.kind in ("impact", "blade_loss") and "duration" in d.params and d.params["duration"] < 4 * sc["time_step"]:
            raise _err(f"value {d.params['duration']!r}: a pulse needs at least 4 time steps "
                       f"({4 * sc['time_step']:g} s) to be resolved; shorten scenario.time_step",
                       file, f"disturbance[{d.index}].duration")
        if not sc.get("aero", True) and d.kind in ("wakes", "distortion", "rotating_stall", "gust", "surge"):
            raise _err("gusts act through the aerodynamics, which aero = false switches off", file,
                       f"disturbance[{d.index}].kind")
    _check_transients(disturbances, file)
    fmt = out.get("format", ["csv"])
    fmt = [fmt] if isinstance(fmt, str) else fmt
    for f in fmt:
        if f not in ("csv", "netcdf", "npz"):
            raise _err(f"value {f!r} is not one of csv, netcdf, npz", file, "output.format")
    if "csv" not in fmt:
        fmt = ["csv"] + fmt
    out["format"] = fmt
    out.setdefault("signals", ["*"])
    sig = out["signals"]
    if not sig or not all(isinstance(x, str) for x in sig):
        raise _err(f"value {sig!r} must be a non-empty list of signal-name globs (strings)", file, "output.signals")
    clamped = sc.get("clamped", False) or any(d.kind == "prescribed" for d in disturbances)
    if not clamped:
        _check_signals(sig, model, any(d.kind == "rub" for d in disturbances), file,
                       any(d.kind == "blade_loss" for d in disturbances))
    if "file" in out:
        stem = out["file"][:-4] if out["file"].lower().endswith(".csv") else out["file"]
        out["file"] = limits.check_name(stem, "output.file", file)
    if "name" in sc:
        limits.check_name(sc["name"], "scenario.name", file)
    for b in out.get("blades", []):
        if isinstance(b, bool) or not isinstance(b, int) or not 0 <= b < model.blades:
            raise _err(f"value {b!r} is not a blade index in 0..{model.blades - 1}", file, "output.blades")
    out.setdefault("plots", True)
    name = sc.get("name", Path(file).stem if file != "<dict>" else "scenario")
    if "file" not in out:
        try:
            out["file"] = limits.check_name(name, "scenario.name", file)
        except ModelError:
            out["file"] = "".join(c if c.isalnum() or c in "_-+." else "_" for c in name)[:100].lstrip(".-") or "scenario"
    scen = Scenario(file=file, model=model, duration=sc["duration"], time_step=sc["time_step"], fit=fit,
                    disturbances=disturbances, output=out, aero=sc.get("aero", True), name=name,
                    hold=sc.get("hold", "foh"), clamped=sc.get("clamped", False),
                    limits={"max_steps": max_steps, "max_memory": sc["max_memory"],
                            "linear_range": _linear_range(sc.get("linear_range", {}), model, file)})
    if "speed_profile" in data:  # a run-up/run-down: the rotor speed follows a profile (cascade_sim.runup)
        scen.speed_profile = parse_run_up(data["speed_profile"], scen, file)
    return scen


def _linear_range(given: dict, model: Model, file: str) -> dict:
    """``[scenario] linear_range``: a bound > 0 per DOF name of the model (m, rad, modal units),
    the amplitude beyond which the run stops (:mod:`cascade_sim.timedomain.watch`)."""
    dofs = list(model.blade.dofs)
    out = {}
    for dof, v in given.items():
        key = f"scenario.linear_range.{dof}"
        if dof not in dofs:
            raise _err(f"unknown DOF {dof!r} (expected one of the model's: {', '.join(dofs)})", file, key)
        v = _check_value(v, float, key, file)
        if not v > 0:
            raise _err(f"value {v!r} must be > 0 (the amplitude where the linear model ends)", file, key)
        out[dof] = v
    return out


def _check_transients(disturbances: list[Disturbance], file: str) -> None:
    """At most one blade loss or surge per scenario, not with a rub or prescribed motion, and
    not both (each changes the model its own way)."""
    special = [d for d in disturbances if d.kind in ("blade_loss", "surge")]
    if not special:
        return
    if len(special) > 1:
        raise _err("only one blade_loss or surge per scenario", file, f"disturbance[{special[1].index}].kind")
    for d in disturbances:
        if d.kind in ("rub", "prescribed") or (d.kind == "impact" and "velocity" in d.params and d.params["start"] > 0):
            raise _err(f"{d.kind!r} cannot be combined with a {special[0].kind} yet", file, f"disturbance[{d.index}].kind")


def _fit_options(fit: dict, model: Model, file: str) -> dict:
    """``[fit]``: method, lags, k_max (must cover the modes' reduced frequencies), k_points, tol,
    cutoff_poles (the complex-pole fit's cut-off floor, :mod:`cascade_sim.cutoff_order`)."""
    if "method" in fit and fit["method"] not in FIT_METHODS:
        raise _err(f"value {fit['method']!r} is not one of {list(FIT_METHODS)}", file, "fit.method")
    if "lags" in fit and not 1 <= fit["lags"] <= MAX_LAGS:
        raise _err(f"value {fit['lags']!r} must be an integer in [1, {MAX_LAGS}] (lag roots of the fit)",
                   file, "fit.lags")
    if "speeds" in fit and not 1 <= fit["speeds"] <= 64:
        raise _err(f"value {fit['speeds']!r} must be an integer in [1, 64] (fit speeds along a run-up's profile)",
                   file, "fit.speeds")
    if "speed_of_sound" in fit and not (math.isfinite(fit["speed_of_sound"]) and fit["speed_of_sound"] > 0):
        raise _err(f"value {fit['speed_of_sound']!r} must be > 0 (m/s)", file, "fit.speed_of_sound")
    if "gust_k_max" in fit and not (math.isfinite(fit["gust_k_max"]) and fit["gust_k_max"] > 0):
        raise _err(f"value {fit['gust_k_max']!r} must be > 0 (the gust fit's upper reduced frequency)", file,
                   "fit.gust_k_max")
    if "tol" in fit and not (math.isfinite(fit["tol"]) and 0 < fit["tol"] < 1):
        raise _err(f"value {fit['tol']!r} must be a relative accuracy in (0, 1) (of each wave's fit)",
                   file, "fit.tol")
    if "cutoff_poles" in fit and not 1 <= fit["cutoff_poles"] <= limits.MAX_CUTOFF_POLES:
        raise _err(f"value {fit['cutoff_poles']!r} must be an integer in [1, {limits.MAX_CUTOFF_POLES}] (the fewest "
                   "poles of a wave pair on an acoustic cut-on; 1: the cut-off floor off)", file, "fit.cutoff_poles")
    if "k_max" in fit:
        limits.check_fit_k_max(fit["k_max"], model, file, "fit.k_max")
    if "k_points" in fit:
        lags = fit.get("lags", 4)
        lo = 2 * lags + 6
        if not lo <= fit["k_points"] <= MAX_K_POINTS:
            raise _err(f"value {fit['k_points']!r} must be an integer in [{lo}, {MAX_K_POINTS}] (the fit has "
                       f"about {lags + 3} unknowns per coefficient with {lags} lags; at least twice that "
                       "many reduced frequencies keep it a least-squares fit)", file, "fit.k_points")
    return fit


def excitation_hz(d: Disturbance) -> float:
    """The highest frequency (Hz, in the rotor frame) a circumferential disturbance
    excites: engine order × rotor speed (wakes: count × harmonics, 4 harmonics for
    Gaussian deficits; stall: cells × (1 − speed fraction)); 0 for the other kinds."""
    p = d.params
    if d.kind not in ("wakes", "distortion", "rotating_stall"):
        return 0.0
    rev = p["rotor_speed"] / 60.0
    if d.kind == "wakes":
        order = p["count"] * (len(p["harmonics"]) if "harmonics" in p else 4)
    elif d.kind == "distortion":
        order = max(p["orders"])
    else:
        order = p["cells"] * abs(1 - p["speed_fraction"])
    return order * rev


def _check_timing(d: Disturbance, duration: float, dt: float, model: Model, file: str) -> None:
    """A disturbance must act within the run, and its frequencies be resolved by the step
    (at least 4 steps a period) and lie inside the aerodynamic fit's range."""
    where = f"disturbance[{d.index}]"
    p = d.params
    if d.kind == "blade_loss":
        for key, t in (("time", p["time"]), ("strike_delay", p["time"] + p.get("strike_delay", 0.0))):
            if t >= duration:
                raise _err(f"value {p[key]!r}: {'the release' if key == 'time' else 'the strike'} at t = {t:g} s "
                           f"is not before the end of the run (duration {duration:g} s)", file, f"{where}.{key}")
        if p["time"] < dt:
            raise _err(f"value {p['time']!r}: the release must come after the first time step ({dt:g} s)",
                       file, f"{where}.time")
    if p.get("start", 0.0) >= duration:
        raise _err(f"value {p['start']!r} s is not before the end of the run (duration {duration:g} s): "
                   "the disturbance would never act", file, f"{where}.start")
    f = excitation_hz(d)
    if f > 0:
        key = {"wakes": "count", "distortion": "orders", "rotating_stall": "cells"}[d.kind]
        if f * dt > 0.25:
            raise _err(f"value {p[key]!r}: the disturbance excites {f:.4g} Hz (engine order × rotor speed), "
                       f"which a time step of {dt:g} s does not resolve (expected at least 4 steps a period, "
                       f"i.e. frequencies <= {0.25 / dt:.4g} Hz)", file, f"{where}.{key}")
        k = 1.5 * 2 * math.pi * f * model.blade.semi_chord / model.flow.velocity
        if k > limits.MAX_FIT_K:
            raise _err(f"value {p[key]!r}: the disturbance excites {f:.4g} Hz, reduced frequency "
                       f"{k / 1.5:.4g}, beyond what the gust fit covers (k <= {limits.MAX_FIT_K / 1.5:.4g})",
                       file, f"{where}.{key}")


def output_names(model: Model, rub: bool) -> list[str]:
    """The output signal names of a scenario's rotor model (see :mod:`cascade_sim.statespace`)."""
    spanwise = getattr(model.blade, "model", "section") != "section"
    # the rotor's own symbols (Rotor.dof_symbols: h, alpha; q1..qP by position), whatever the DOFs are named
    sym = [SECTION_SYMBOL[d] for d in model.blade.dofs] if not spanwise else \
        [f"q{p + 1}" for p in range(len(model.blade.dofs))]
    n = model.blades
    names = [f"blade_{s}[{i}]" for i in range(n) for s in sym]
    names += [f"blade_{s}_dot[{i}]" for i in range(n) for s in sym]
    forces = [f"force_aero_{s}" for s in sym] if spanwise else ["lift", "moment"]
    names += [f"{f}[{i}]" for f in forces for i in range(n)]
    if spanwise:  # the tip station's physical plunge and pitch (statespace.station_outputs)
        tip = model.blade.stations["radius"].size - 1
        names += [f"station{tip}_{c}[{i}]" for c in ("h", "alpha") for i in range(n)]
    if rub:
        names += [f"{f}[{i}]" for f in ("contact_normal", "contact_friction") for i in range(n)]
    return names


def _check_signals(patterns: list[str], model: Model, rub: bool, file: str, elastic: bool = False) -> None:
    names = output_names(model, rub)
    if elastic:  # a blade loss's elastic (root) loads, cascade_sim.timedomain.bladeloss
        names += [n.replace("blade_", "elastic_", 1) for n in names[:model.blades * len(model.blade.dofs)]]
    for pat in patterns:
        try:
            select_outputs(names, [pat])
        except MarchError:
            kinds = sorted({n.split("[")[0] + "[*]" for n in names})
            raise _err(f"value {pat!r} matches no output signal (expected globs over {', '.join(kinds)}, "
                       "e.g. 'blade_h[*]', 'lift[0]')", file, "output.signals") from None


def load_scenario(path: str | Path, **changes: Any) -> Scenario:
    """Read and validate a scenario file; its model path is relative to the scenario.
    ``changes`` replace keys of its ``[scenario]`` table before validation."""
    path = Path(path)
    text = read_text(path, "scenario file")
    data = parse_toml(text, str(path), "a [scenario] table and its [[disturbance]] tables")
    if changes:
        if not isinstance(data.get("scenario"), dict):
            raise ModelError("no [scenario] table to change", file=str(path), key="scenario")
        data["scenario"].update(changes)
    return scenario_from_dict(data, file=str(path), base_dir=path.parent)


# ---------------------------------------------------------------------------- signals
def pulse(t: NDArray, shape: str, peak: float, duration: float, start: float) -> NDArray:
    """Force pulse samples: half-sine, rectangle or (symmetric) triangle of given peak and duration."""
    tau = (t - start) / duration
    on = (tau >= 0) & (tau <= 1)
    if shape == "half_sine":
        f = np.sin(np.pi * np.clip(tau, 0, 1))
    elif shape == "rectangle":
        f = np.ones_like(t)
        on = (tau >= 0) & (tau < 1)
    else:
        f = 1 - np.abs(2 * tau - 1)
    return np.where(on, peak * f, 0.0)


def blade_angles(n_blades: int, t: NDArray, rotor_speed_rpm: float) -> NDArray:
    """θ_i(t) = 2πi/N + Ω_r t, shape (N, n_t)."""
    om = rotor_speed_rpm * 2 * np.pi / 60.0
    return 2 * np.pi * np.arange(n_blades)[:, None] / n_blades + om * t[None, :]


def circumferential_gust(d: Disturbance, n_blades: int, t: NDArray) -> NDArray:
    """Upwash seen by every blade (N, n_t) for wakes, distortion and rotating stall (module docstring)."""
    p = d.params
    theta = blade_angles(n_blades, t, p["rotor_speed"])
    start = p.get("start", 0.0)
    if d.kind == "wakes":
        ns = p["count"]
        if "harmonics" in p:
            amps = np.asarray(p["harmonics"], dtype=float)
            ph = np.asarray(p.get("phases", [0.0] * amps.size), dtype=float)
            h = np.arange(1, amps.size + 1)
            w = np.sum(amps[:, None, None] * np.cos(h[:, None, None] * ns * theta[None] + ph[:, None, None]), axis=0)
        else:
            # periodic Gaussian deficits of angular width (1/e half width) at θ = 2πj/N_s
            width, depth = p["width"], p["depth"]
            rel = np.angle(np.exp(1j * ns * theta)) / ns  # distance to the nearest wake centre
            w = -depth * np.exp(-(rel / width) ** 2)
    elif d.kind == "distortion":
        e = np.asarray(p["orders"], dtype=float)
        a = np.asarray(p["amplitudes"], dtype=float)
        ph = np.asarray(p.get("phases", [0.0] * e.size), dtype=float)
        w = np.sum(a[:, None, None] * np.cos(e[:, None, None] * theta[None] + ph[:, None, None]), axis=0)
    else:  # rotating stall: λ cells rotating at speed_fraction of rotor speed
        om = p["rotor_speed"] * 2 * np.pi / 60.0
        rel = theta - p["speed_fraction"] * om * t[None, :]
        lam = p["cells"]
        if "width" in p:
            r = np.angle(np.exp(1j * lam * rel)) / lam
            w = -p["amplitude"] * np.exp(-(r / p["width"]) ** 2)
        else:
            w = p["amplitude"] * np.cos(lam * rel)
    return np.where(t[None, :] >= start, w, 0.0)


def gust_signal(d: Disturbance, n_blades: int, t: NDArray, velocity: float) -> NDArray:
    """Sharp-edged or 1-cos gust reaching blade i at start + i·blade_delay, shape (N, n_t)."""
    p = d.params
    t0 = p["start"] + p["blade_delay"] * np.arange(n_blades)[:, None]
    s = t[None, :] - t0
    if p["shape"] == "sharp":
        return np.where(s >= 0, p["amplitude"], 0.0)
    u = p.get("velocity", velocity)
    x = u * s / p["length"]
    return np.where((x >= 0) & (x <= 1), 0.5 * p["amplitude"] * (1 - np.cos(2 * np.pi * x)), 0.0)
