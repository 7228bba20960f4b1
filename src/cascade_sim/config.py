"""Model files: TOML (SI units) → validated :class:`Model`.

A model file has the tables ``[rotor]``, ``[blade]``, ``[flow]``, ``[aero]`` and,
optionally, ``[mistuning]``, ``[speed]``, ``[stations]``, ``[coupling]`` or ``[structure]``
(the structural coupling of the blades, :func:`cascade_sim.config_blade.parse_coupling`); see ``models/*.toml`` and the
README for every key.  Unknown keys, wrong types, missing keys, non-positive
masses or frequencies, NaN or inf, mistuning arrays of the wrong length: a
:class:`~cascade_sim.errors.ModelError` that names the file, the key, the
value and what was expected.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import limits
from .config_blade import parse_coupling, parse_modal_blade, parse_mode_mistuning, parse_speed
from .config_values import finite_number, input_file, model_error
from .errors import CascadeSimError, ModelError
from .io_utils import read_text
from .errors import AeroError

DOF_CHOICES = (("torsion",), ("bending",), ("bending", "torsion"))
AERO_MODELS = ("theodorsen", "flat_plate_cascade", "possio", "table", "modal_table")
GUST_REFERENCES = ("midchord", "leading_edge")


@dataclass(frozen=True)
class Blade:
    """Typical-section blade (per unit span, SI).

    ``mass`` is kg/m; ``elastic_axis`` a in semi-chords aft of mid-chord;
    ``static_unbalance`` x_α = S/(m b) (positive when the centre of mass is aft
    of the elastic axis); ``radius_of_gyration`` r_α = sqrt(I_α/(m b²)) about
    the elastic axis; frequencies in Hz in vacuum; ``structural_damping`` the
    hysteretic loss factor g per DOF (in ``dofs`` order).
    """

    dofs: tuple[str, ...]
    semi_chord: float
    mass: float
    elastic_axis: float
    static_unbalance: float
    radius_of_gyration: float
    bending_frequency: float | None
    torsion_frequency: float | None
    structural_damping: tuple[float, ...]
    # spanwise blades ([blade] model = "beam" | "modes", see cascade_sim.config_blade); the
    # section fields above then hold the reference station's values
    model: str = "section"
    stations: dict | None = None
    n_modes: int | None = None
    modes_file: Path | None = None
    reference_station: int = -1
    reference_mode: int = 0


@dataclass(frozen=True)
class Flow:
    """Free stream: ``density`` kg/m³, ``velocity`` m/s (relative to the blade section)."""

    density: float
    velocity: float


@dataclass(frozen=True)
class Aero:
    """Aerodynamic operator choice and its parameters (see :func:`cascade_sim.aero.make_source`)."""

    model: str
    gap_chord: float | None = None
    stagger: float | None = None  # degrees
    file: Path | None = None
    gust_reference: str = "midchord"
    options: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Model:
    """A validated rotor model.

    Attributes
    ----------
    name : str
    file : str
        Where it came from (a path or ``"<dict>"``), for error messages.
    blades : int
        N, the number of blades.
    blade : Blade
    mass_mistuning, stiffness_mistuning : ndarray, shape (N,)
        Fractional ε_i and δ_i (eq.63): blade i has mass (1+ε_i)m and stiffness (1+δ_i)k.
    flow : Flow
    aero : Aero
    """

    name: str
    file: str
    blades: int
    blade: Blade
    mass_mistuning: np.ndarray
    stiffness_mistuning: np.ndarray
    flow: Flow
    aero: Aero
    mode_mistuning: np.ndarray | None = None  # δ_ip (N, P) per blade and mode, or None
    speed: dict | None = None  # [speed]: Southwell coefficients and the operating line
    coupling: dict | None = None  # [coupling] springs or [structure] cyclic_modes (config_blade.parse_coupling)

    @property
    def mass_ratio(self) -> float:
        """μ = m/(πρb²)."""
        return self.blade.mass / (math.pi * self.flow.density * self.blade.semi_chord**2)

    @property
    def is_tuned(self) -> bool:
        return not (np.any(self.mass_mistuning) or np.any(self.stiffness_mistuning))

    def with_flow(self, velocity: float | None = None, density: float | None = None) -> "Model":
        """A copy at another flow velocity and/or density (the blade mass is kept)."""
        v = self.flow.velocity if velocity is None else _positive(velocity, "flow.velocity", self.file)
        r = self.flow.density if density is None else _positive(density, "flow.density", self.file)
        return _replace(self, flow=Flow(density=r, velocity=v))

    def with_mistuning(self, mass=None, stiffness=None) -> "Model":
        """A copy with other mass/stiffness mistuning arrays (validated)."""
        eps = self.mass_mistuning if mass is None else _mistuning_array(mass, "mistuning.mass", self.blades, self.file)
        dlt = self.stiffness_mistuning if stiffness is None else _mistuning_array(stiffness, "mistuning.stiffness", self.blades, self.file)
        return _replace(self, mass_mistuning=eps, stiffness_mistuning=dlt)


def _replace(model: Model, **changes) -> Model:
    import dataclasses

    return dataclasses.replace(model, **changes)


# --------------------------------------------------------------------------- checks

_SCHEMA: dict[str, dict[str, Any]] = {
    "rotor": {"blades": int, "name": str},
    "blade": {
        "dofs": list, "semi_chord": float, "mass_ratio": float, "mass": float,
        "elastic_axis": float, "static_unbalance": float, "radius_of_gyration": float,
        "bending_frequency": float, "torsion_frequency": float, "structural_damping": (float, list),
        "model": str,
    },
    "stations": {},  # validated by cascade_sim.config_blade
    "speed": {},  # validated by cascade_sim.config_blade (rotor speed, operating line)
    "coupling": {},  # validated by cascade_sim.config_blade (disk/shroud neighbour springs)
    "structure": {},  # validated by cascade_sim.config_blade (cyclic-symmetry modes)
    "mistuning": {"mass": list, "stiffness": list, "pattern": str, "amplitude": float, "applies_to": str,
                  "mode_stiffness": list, "mode_frequency": list},
    "flow": {"density": float, "velocity": float},
    "aero": {"model": str, "gap_chord": float, "stagger": float, "file": str, "gust_reference": str,
             "n_panels": int, "circulation": str, "steady_lift_slope": (float, list),
             "steady_moment_slope": (float, list), "mach": float},
}
_REQUIRED = {
    "rotor": ("blades",),
    "blade": ("dofs", "semi_chord", "elastic_axis", "radius_of_gyration"),
    "flow": ("density", "velocity"),
    "aero": ("model",),
}


def _positive(value: Any, key: str, file: str) -> float:
    x = finite_number(value, key, file)
    if x <= 0:
        raise model_error(f"value {value!r} must be > 0", file, key)
    if key in limits.RANGES:
        limits.in_range(x, key, file)
    return x


def _mistuning_array(values: Any, key: str, n: int, file: str) -> np.ndarray:
    if not isinstance(values, (list, tuple, np.ndarray)):
        raise model_error(f"value {values!r} is not a list (expected {n} fractional values, one per blade)", file, key)
    arr = [finite_number(v, key, file) for v in values]
    if len(arr) != n:
        raise model_error(f"has {len(arr)} values, expected {n} (one per blade, [rotor] blades = {n})", file, key)
    a = np.asarray(arr, dtype=float)
    if np.any(a <= -1.0):
        bad = float(a[a <= -1.0][0])
        raise model_error(f"value {bad!r} makes a blade's mass or stiffness non-positive (expected > -1)", file, key)
    if np.any(a > 10.0):
        bad = float(a[a > 10.0][0])
        raise model_error(f"value {bad!r} is outside the range (-1, 10] (a blade 11× heavier or stiffer "
                    "is not mistuning)", file, key)
    return a


def _check_table(data: dict, table: str, file: str) -> dict:
    if table not in data:
        if table in _REQUIRED:
            raise model_error(f"missing table [{table}]", file, table)
        return {}
    sub = data[table]
    if not isinstance(sub, dict):
        raise model_error(f"{table!r} must be a table, got {sub!r}", file, table)
    allowed = _SCHEMA[table]
    for key, value in sub.items():
        full = f"{table}.{key}"
        if key not in allowed:
            raise model_error(f"unknown key (expected one of: {', '.join(sorted(allowed))})", file, full)
        want = allowed[key]
        if want is float or (isinstance(want, tuple) and float in want and not isinstance(value, list)):
            finite_number(value, full, file)
        elif want is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise model_error(f"value {value!r} is not an integer", file, full)
        elif want is str:
            if not isinstance(value, str):
                raise model_error(f"value {value!r} is not a string", file, full)
        elif want is list:
            if not isinstance(value, list):
                raise model_error(f"value {value!r} is not a list", file, full)
    for key in _REQUIRED.get(table, ()):
        if key not in sub:
            raise model_error("missing key", file, f"{table}.{key}")
    return sub


def model_from_dict(data: dict, file: str = "<dict>", base_dir: Path | None = None) -> Model:
    """Validate a parsed model file and build a :class:`Model`.

    Parameters
    ----------
    data : dict
        The parsed TOML document.
    file : str
        Its name, used in error messages.
    base_dir : Path, optional
        Directory relative paths (``[aero] file``) are resolved against.
    """
    if not isinstance(data, dict):
        raise model_error("a model must be a TOML table", file, "")
    for table in data:
        if table not in _SCHEMA:
            raise model_error(f"unknown table (expected one of: {', '.join(_SCHEMA)})", file, table)
    rotor = _check_table(data, "rotor", file)
    raw_blade = data.get("blade")
    spanwise = isinstance(raw_blade, dict) and raw_blade.get("model", "section") != "section"
    if "stations" in data and not spanwise:
        raise model_error("only used by [blade] model = 'beam' or 'modes'", file, "stations")
    blade_t = raw_blade if spanwise else _check_table(data, "blade", file)
    mist = _check_table(data, "mistuning", file)
    flow_t = _check_table(data, "flow", file)
    aero_t = _check_table(data, "aero", file)

    n = rotor["blades"]
    if not 1 <= n <= limits.MAX_BLADES:
        raise model_error(f"value {n!r} must be a positive integer, at most {limits.MAX_BLADES}", file, "rotor.blades")
    if "name" in rotor:
        name = limits.check_name(rotor["name"], "rotor.name", file, allow_dot=False)
    else:
        name = Path(file).stem if file != "<dict>" else "rotor"
        name = "".join(c if c.isalnum() or c in "_-+" else "_" for c in name)[:limits.MAX_NAME_BYTES // 4] or "rotor"

    flow = Flow(density=_positive(flow_t["density"], "flow.density", file),
                velocity=_positive(flow_t["velocity"], "flow.velocity", file))
    if spanwise:

        blade = Blade(**parse_modal_blade(blade_t, data, file, base_dir))
        eps, dlt = _mistuning(mist, n, file)
        model = Model(name=name, file=file, blades=n, blade=blade, mass_mistuning=eps, stiffness_mistuning=dlt,
                      flow=flow, aero=_aero(aero_t, file, base_dir),
                      mode_mistuning=parse_mode_mistuning(mist, n, file), speed=parse_speed(data, file),
                      coupling=parse_coupling(data, n, len(blade.dofs), file, base_dir))
        _check_model_sizes(model, file)
        return model

    dofs = tuple(blade_t["dofs"])
    if dofs not in DOF_CHOICES:
        raise model_error(f"value {list(dofs)!r} is not one of {[list(d) for d in DOF_CHOICES]}", file, "blade.dofs")

    b = _positive(blade_t["semi_chord"], "blade.semi_chord", file)

    if ("mass" in blade_t) == ("mass_ratio" in blade_t):
        raise model_error("give exactly one of mass (kg/m) or mass_ratio (m/(πρb²))", file, "blade.mass")
    if "mass" in blade_t:
        mass = _positive(blade_t["mass"], "blade.mass", file)
    else:
        mass = _positive(blade_t["mass_ratio"], "blade.mass_ratio", file) * math.pi * flow.density * b * b
    mu = mass / (math.pi * flow.density * b * b)
    limits.in_range(mu, "blade.mass_ratio", file)

    a = finite_number(blade_t["elastic_axis"], "blade.elastic_axis", file)
    if not -1.0 <= a <= 1.0:
        raise model_error(f"value {a!r} must lie on the chord, in [-1, 1] semi-chords", file, "blade.elastic_axis")
    x_a = limits.in_range(finite_number(blade_t.get("static_unbalance", 0.0), "blade.static_unbalance", file),
                          "blade.static_unbalance", file)
    r_a = _positive(blade_t["radius_of_gyration"], "blade.radius_of_gyration", file)
    if "bending" in dofs and "torsion" in dofs and r_a**2 <= x_a**2:
        raise model_error(f"value {r_a!r}: the section mass matrix is not positive definite "
                    f"(expected radius_of_gyration² > static_unbalance² = {x_a**2:g})", file,
                    "blade.radius_of_gyration")

    fb = ft = None
    if "bending" in dofs:
        if "bending_frequency" not in blade_t:
            raise model_error("missing key (needed for a bending DOF)", file, "blade.bending_frequency")
        fb = _positive(blade_t["bending_frequency"], "blade.bending_frequency", file)
    if "torsion" in dofs:
        if "torsion_frequency" not in blade_t:
            raise model_error("missing key (needed for a torsion DOF)", file, "blade.torsion_frequency")
        ft = _positive(blade_t["torsion_frequency"], "blade.torsion_frequency", file)

    g = blade_t.get("structural_damping", 0.0)
    if isinstance(g, list):
        if len(g) != len(dofs):
            raise model_error(f"has {len(g)} values, expected {len(dofs)} (one per DOF in {list(dofs)}) or one number",
                        file, "blade.structural_damping")
        gs = tuple(finite_number(v, "blade.structural_damping", file) for v in g)
    else:
        gs = (finite_number(g, "blade.structural_damping", file),) * len(dofs)
    if any(v < 0 for v in gs):
        raise model_error(f"value {g!r} must be >= 0", file, "blade.structural_damping")
    for v in gs:
        limits.in_range(v, "blade.structural_damping", file)

    blade = Blade(dofs=dofs, semi_chord=b, mass=mass, elastic_axis=a, static_unbalance=x_a,
                  radius_of_gyration=r_a, bending_frequency=fb, torsion_frequency=ft,
                  structural_damping=gs)

    eps, dlt = _mistuning(mist, n, file)
    aero = _aero(aero_t, file, base_dir)

    model = Model(name=name, file=file, blades=n, blade=blade, mass_mistuning=eps,
                  stiffness_mistuning=dlt, flow=flow, aero=aero, mode_mistuning=parse_mode_mistuning(mist, n, file),
                  speed=parse_speed(data, file), coupling=parse_coupling(data, n, len(dofs), file, base_dir))
    _check_model_sizes(model, file)
    return model


def _check_model_sizes(model: Model, file: str) -> None:
    """Checks that need the whole model: the blades' reduced frequency at the flow velocity
    (section and spanwise blades alike), and the memory of a compressible (Possio-based)
    operator at the highest reduced frequency the analyses ask for by default (the default
    fit's k_max = max(2, 3 k_R Ω_max), :func:`cascade_sim.limits.check_compressible_cost`)."""
    try:
        k_blade = limits.blade_k_max(model)
    except CascadeSimError:
        raise
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
        raise _fail(f"the blade's natural frequencies cannot be computed ({exc})", file, "blade") from None
    limits.check_velocity(model.flow.velocity, model, "", file, "flow.velocity")
    mach = model.aero.options.get("mach", 0.0)
    machs = [mach]
    st = model.blade.stations
    if st is not None and "mach" in st:
        machs += [float(m) for m in st["mach"]]
    k_need = max(2.0, 3.0 * k_blade)
    for m in machs:
        if 0.0 < m < 1.0:
            grid = 400 if model.aero.model == "flat_plate_cascade" else 0
            limits.check_compressible_cost(m, k_need, file, "aero.mach" if m == mach else "stations.mach",
                                           n_grid=grid)


def _mistuning(mist: dict, n: int, file: str) -> tuple[np.ndarray, np.ndarray]:
    eps = np.zeros(n)
    dlt = np.zeros(n)
    if "pattern" in mist:
        if "mass" in mist or "stiffness" in mist:
            raise model_error("give either a pattern or explicit mass/stiffness arrays, not both", file, "mistuning.pattern")
        pattern = mist["pattern"]
        if pattern != "alternate":
            raise model_error(f"value {pattern!r} is not a known pattern (expected 'alternate')", file, "mistuning.pattern")
        if "amplitude" not in mist:
            raise model_error("missing key (the alternate pattern needs an amplitude)", file, "mistuning.amplitude")
        amp = finite_number(mist["amplitude"], "mistuning.amplitude", file)
        if not -1.0 < amp < 1.0:
            raise model_error(f"value {amp!r} must lie in (-1, 1)", file, "mistuning.amplitude")
        applies = mist.get("applies_to", "stiffness")
        if applies not in ("mass", "stiffness"):
            raise model_error(f"value {applies!r} is not 'mass' or 'stiffness'", file, "mistuning.applies_to")
        pat = amp * np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
        if applies == "mass":
            eps = pat
        else:
            dlt = pat
    else:
        for key in ("amplitude", "applies_to"):
            if key in mist:
                raise model_error("only meaningful with pattern = 'alternate'", file, f"mistuning.{key}")
        if "mass" in mist:
            eps = _mistuning_array(mist["mass"], "mistuning.mass", n, file)
        if "stiffness" in mist:
            dlt = _mistuning_array(mist["stiffness"], "mistuning.stiffness", n, file)
    return eps, dlt


def _aero(aero_t: dict, file: str, base_dir: Path | None) -> Aero:
    model = aero_t["model"]
    if model not in AERO_MODELS:
        raise model_error(f"value {model!r} is not one of {list(AERO_MODELS)}", file, "aero.model")
    gref = aero_t.get("gust_reference", "midchord")
    if gref not in GUST_REFERENCES:
        raise model_error(f"value {gref!r} is not one of {list(GUST_REFERENCES)}", file, "aero.gust_reference")
    allowed = {"theodorsen": {"model", "gust_reference", "circulation"},
               "flat_plate_cascade": {"model", "gust_reference", "gap_chord", "stagger", "n_panels", "mach"},
               "possio": {"model", "gust_reference", "mach", "n_panels"},
               "table": {"model", "file", "steady_lift_slope", "steady_moment_slope"},
               "modal_table": {"model", "file"}}[model]
    for key in aero_t:
        if key not in allowed:
            raise model_error(f"not used by model {model!r} (expected one of: {', '.join(sorted(allowed))})",
                        file, f"aero.{key}")
    mach = 0.0
    if "mach" in aero_t or model == "possio":
        if "mach" not in aero_t:
            raise model_error("missing key (needed by model 'possio')", file, "aero.mach")
        mach = finite_number(aero_t["mach"], "aero.mach", file)
        if mach < 0.0:
            raise model_error(f"value {mach!r} must be >= 0 (the relative Mach number)", file, "aero.mach")
        limits.check_mach_band(mach, file=file, key="aero.mach")
        if mach >= 1.0 and model == "possio":
            raise model_error(f"value {mach!r}: Possio's airfoil is subsonic (expected 0 <= mach < 1; a "
                        "supersonic row is model 'flat_plate_cascade' with mach >= 1.1)", file, "aero.mach")
    if model == "possio":
        options = {"mach": mach}
        if "n_panels" in aero_t:
            if aero_t["n_panels"] < 4:
                raise model_error(f"value {aero_t['n_panels']!r} must be >= 4", file, "aero.n_panels")
            options["n_points"] = aero_t["n_panels"]
        return Aero(model=model, gust_reference=gref, options=options)
    if model == "flat_plate_cascade":
        for key in ("gap_chord", "stagger"):
            if key not in aero_t:
                raise model_error("missing key (needed by model 'flat_plate_cascade')", file, f"aero.{key}")
        sc = _positive(aero_t["gap_chord"], "aero.gap_chord", file)
        st = finite_number(aero_t["stagger"], "aero.stagger", file)
        if abs(st) > 90.0:
            raise model_error(f"value {st!r} must lie in [-90, 90] degrees", file, "aero.stagger")
        if abs(st) == 90.0 and sc <= 1.0:
            raise model_error(f"stagger ±90° (a tandem row) needs gap_chord > 1, got {sc!r}", file, "aero.gap_chord")
        _flat_plate_geometry(aero_t, sc, st, file)
        options = {}
        if "n_panels" in aero_t:
            if aero_t["n_panels"] < 4:
                raise model_error(f"value {aero_t['n_panels']!r} must be >= 4", file, "aero.n_panels")
            options["n_panels"] = aero_t["n_panels"]
        if mach >= 1.0:
            # the supersonic cascade's regime (transonic band, subsonic axial Mach) is checked
            # by its constructor; refuse it here, with the file and the key
            from .aero.supersonic import SupersonicCascade
            try:
                SupersonicCascade(sc, st, mach)
            except AeroError as exc:
                raise model_error(str(exc), file, "aero.mach") from None
            options["mach"] = mach
        elif mach > 0.0:
            if abs(st) > 85.0:
                raise model_error(f"value {st!r}: the compressible cascade (mach = {mach!r}) needs "
                            f"|stagger| <= 85 degrees", file, "aero.stagger")
            options["mach"] = mach
        return Aero(model=model, gap_chord=sc, stagger=st, gust_reference=gref, options=options)
    if model in ("table", "modal_table"):
        if "file" not in aero_t:
            raise model_error(f"missing key (needed by model {model!r})", file, "aero.file")
        path = input_file(aero_t["file"], base_dir, file, "aero.file")
        return Aero(model=model, file=path, options=_steady_keys(aero_t, file))
    circ = aero_t.get("circulation", "exact")
    if circ not in ("exact", "jones"):
        raise model_error(f"value {circ!r} is not 'exact' or 'jones'", file, "aero.circulation")
    return Aero(model=model, gust_reference=gref, options={"circulation": circ})


def _steady_keys(aero_t: dict, file: str) -> dict:
    """``[aero] steady_lift_slope`` and ``steady_moment_slope`` of a table model: the steady
    (k = 0) limit of a table without a k = 0 row, dC_L/dα and dC_M/dα per radian (C_L on the
    chord 2b, C_M = M/(½ρU²(2b)²) nose up about the blade's elastic axis); one number for
    every interblade phase, or a list with one value per β of the table."""
    keys = ("steady_lift_slope", "steady_moment_slope")
    given = [k for k in keys if k in aero_t]
    if not given:
        return {}
    if len(given) == 1:
        missing = ({*keys} - {*given}).pop()
        raise model_error(f"missing key: {given[0]} is given, so {missing} is needed too (the steady "
                    "limit needs both the lift and the moment)", file, f"aero.{missing}")
    out = {}
    for k in keys:
        v = aero_t[k]
        if isinstance(v, (list, tuple)):
            if not v:
                raise model_error("empty list (expected a number or one value per β of the table)",
                            file, f"aero.{k}")
            out[k] = [finite_number(x, f"aero.{k}", file) for x in v]
        else:
            out[k] = finite_number(v, f"aero.{k}", file)
    return {"steady": (out["steady_lift_slope"], out["steady_moment_slope"])}
def parse_toml(text: bytes | str, file: str,
               expected: str = "a model's tables [rotor], [blade], [flow], [aero]") -> dict:
    """Parse a TOML document; invalid TOML, non-UTF-8 text, arrays nested too deeply for
    the parser and an empty document (no table and no key: an empty file, or only comments
    and blank lines) are a :class:`ModelError` naming the file.

    Parameters
    ----------
    text : bytes or str
        The document.
    file : str
        Its file, for the messages.
    expected : str
        What the file should hold, for the message of an empty one.

    Returns
    -------
    dict
        The parsed tables.
    """
    try:
        data = tomllib.loads(text.decode("utf-8") if isinstance(text, bytes) else text)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ModelError(f"not valid TOML: {exc}", file=file) from None
    except RecursionError:
        raise ModelError("not valid TOML for cascade_sim: arrays or tables nested too deeply "
                         "(no key takes more than two levels)", file=file) from None
    if not data:
        what = "empty" if not text.strip() else "empty of tables and keys (only comments or blank lines)"
        raise ModelError(f"the file is {what}; expected {expected}", file=file)
    return data


def _flat_plate_geometry(aero_t: dict, sc: float, st: float, file: str) -> None:
    """Checks of the flat-plate cascade that its constructor would make later (without
    the file and key): near-tandem stagger, the lattice size, the default vortex count."""
    from .aero.flatplate import NEAR_TANDEM_DEG, default_n_vortices
    limits.in_range(sc, "aero.gap_chord", file)
    if 0.0 < 90.0 - abs(st) < NEAR_TANDEM_DEG:
        raise model_error(f"value {st!r} is within {NEAR_TANDEM_DEG}° of ±90° (the lattice cost grows as "
                    f"1/cos ξ); expected |stagger| <= {90 - NEAR_TANDEM_DEG:g} or exactly ±90",
                    file, "aero.stagger")
    n = aero_t.get("n_panels")
    if n is not None and n > limits.MAX_N_PANELS:
        raise limits.SizeError(
            f"value {n!r}: the vortex lattice needs about {limits.gib(1e3 * n * n)} and time ∝ n² per 40 "
            f"reduced frequencies (≈{(n / 400) ** 2 * 1.7:.3g} s each), above the limit n_panels <= "
            f"{limits.MAX_N_PANELS} (the default, 24-{limits.MAX_N_PANELS // 2}, is converged to ~1e-7)",
            file=file, key="aero.n_panels")
    if n is None:
        try:
            default_n_vortices(sc, st)
        except AeroError as exc:
            raise model_error(str(exc), file, "aero.gap_chord") from None


def load_model(path: str | Path) -> Model:
    """Read and validate a model file (TOML, SI units).

    Raises
    ------
    ModelError
        On any invalid content, naming the file, the key and the value.
    """
    path = Path(path)
    text = read_text(path, "model file")
    data = parse_toml(text, str(path))
    return model_from_dict(data, file=str(path), base_dir=path.parent)
