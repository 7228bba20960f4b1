"""Model-file parsing of the spanwise blades: ``[blade] model = "beam" | "modes"`` and ``[stations]``.

The typical section (``[blade] model = "section"``, the default) is parsed by
:mod:`cascade_sim.config` itself.  For the other two::

    [blade]
    model = "beam"            # or "modes"
    modes = 4                 # beam: P, the number of modes kept
    file = "blade_modes.npz"  # modes: the FE modes (format: cascade_sim.structure.modes)
    mass = 2.1                # modes: m_R, mass per span at the reference station, kg/m
    structural_damping = 0.002            # g, one number or one per mode (modes: default the file's)
    reference_station = -1                # b_R, U_R, ρ_R are this station's (default: the tip)
    reference_mode = 1                    # ω_R is this mode's frequency (1-based, default 1)

    [stations]                # arrays, hub (clamped) first, or file = "stations.csv" (same columns)
    radius = [...]            # m
    semi_chord = [...]        # m
    elastic_axis = [...]      # semi-chords aft of mid-chord
    mass = [...]              # beam: kg/m
    static_unbalance = [...]  # beam: x_α (default 0)
    torsional_inertia = [...] # beam: I_α about the elastic axis, kg·m²/m
    EI = [...]                # beam: N·m²
    GJ = [...]                # beam: N·m²
    velocity = [...]          # optional: relative velocity distribution (scaled so the
                              #   reference station has [flow] velocity)
    density = [...]           # optional: density distribution (likewise)
    gust = [...]              # optional: spanwise gust shape (default 1)
    gap_chord = [...]         # optional, flat-plate cascade: s/c per station (default [aero] gap_chord)
    stagger = [...]           # optional, flat-plate cascade: degrees (default [aero] stagger)
    mach = [...]              # optional, flat-plate cascade: relative Mach number (default [aero] mach)
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from . import limits
from .errors import ModelError
from .config_values import finite_number, input_file, model_error
from .structure.coupling import spring_matrix_problem
from .structure.cyclic import read_cyclic_modes
from .structure.modes import read_csv_table, read_modes
from .structure.sector import read_sector_modes

BLADE_MODELS = ("section", "beam", "modes")
STATION_COLUMNS = ("radius", "semi_chord", "elastic_axis", "mass", "static_unbalance", "torsional_inertia",
                   "EI", "GJ", "velocity", "density", "gust", "gap_chord", "stagger", "mach")
_BLADE_KEYS = {"beam": {"model", "modes", "structural_damping", "reference_station", "reference_mode"},
               "modes": {"model", "file", "mass", "structural_damping", "reference_station", "reference_mode"}}
_NEED = {"beam": ("radius", "semi_chord", "elastic_axis", "mass", "torsional_inertia", "EI", "GJ"),
         "modes": ("radius", "semi_chord", "elastic_axis")}


def _read_station_csv(path: Path, file: str) -> dict[str, np.ndarray]:
    try:
        tab = read_csv_table(path, "stations.file")
    except ModelError:
        raise
    except ValueError as exc:
        raise model_error(f"{path}: not a valid CSV station table ({exc})", file, "stations.file") from None
    return {name: np.asarray(tab[name], dtype=float) for name in (tab.dtype.names or ())}


def parse_stations(data: dict, kind: str, file: str, base_dir: Path | None) -> dict[str, np.ndarray]:
    """Validate ``[stations]`` (arrays or a CSV file) for a blade of model ``kind``."""
    if "stations" not in data:
        raise model_error(f"missing table [stations] (needed by [blade] model = {kind!r})", file, "stations")
    t = data["stations"]
    if not isinstance(t, dict):
        raise model_error(f"must be a table, got {t!r}", file, "stations")
    cols: dict[str, Any] = {}
    if "file" in t:
        if len(t) > 1:
            raise model_error("give either file or the column arrays, not both", file, "stations.file")
        cols = _read_station_csv(input_file(t["file"], base_dir, file, "stations.file"), file)
    else:
        cols = dict(t)
    out: dict[str, np.ndarray] = {}
    n = None
    for key, v in cols.items():
        full = f"stations.{key}"
        if key not in STATION_COLUMNS:
            raise model_error(f"unknown column (expected one of: {', '.join(STATION_COLUMNS)})", file, full)
        if isinstance(v, (list, tuple, np.ndarray)):
            vals = list(v)
        else:
            raise model_error(f"value {v!r} is not a list of numbers (one per station)", file, full)
        arr = []
        for x in vals:
            if isinstance(x, bool) or not isinstance(x, (int, float, np.floating)) or not math.isfinite(float(x)):
                raise model_error(f"value {x!r} is not a finite number", file, full)
            arr.append(float(x))
        a = np.asarray(arr)
        if n is None:
            n = a.size
        if a.size != n:
            raise model_error(f"has {a.size} values, expected {n} (one per station, like the other columns)", file, full)
        out[key] = a
    for key in _NEED[kind]:
        if key not in out:
            raise model_error(f"missing column (needed by [blade] model = {kind!r})", file, f"stations.{key}")
    r = out["radius"]
    if r.size < (2 if kind == "beam" else 1) or np.any(np.diff(r) <= 0):
        raise model_error(f"value {r.tolist()!r} must be strictly increasing (hub first; a beam needs >= 2 stations)",
                    file, "stations.radius")
    for key in ("semi_chord", "mass", "torsional_inertia", "EI", "GJ", "velocity", "density", "gap_chord"):
        if key in out and np.any(out[key] <= 0):
            raise model_error(f"value {float(out[key][out[key] <= 0][0])!r} must be > 0", file, f"stations.{key}")
    for key, a in out.items():  # the physical ranges (limits.RANGES), naming the column and the value
        if f"stations.{key}" in limits.RANGES:
            bad = [x for x in a if not limits.RANGES[f"stations.{key}"][0] <= x <= limits.RANGES[f"stations.{key}"][1]]
            if bad:
                limits.check_number(float(bad[0]), key, file=file, key=f"stations.{key}")
    if kind == "beam":  # the section mass matrix [[m, S], [S, I_α]] of every station, S = m x_α b
        s = out["mass"] * out.get("static_unbalance", 0.0 * out["mass"]) * out["semi_chord"]
        bad = np.flatnonzero(out["mass"] * out["torsional_inertia"] <= s * s)
        if bad.size:
            i = int(bad[0])
            raise model_error(f"value {float(out['torsional_inertia'][i])!r} at station {i}: the section mass matrix "
                        f"[[m, S], [S, I_α]] is not positive definite (expected I_α > m x_α² b² = "
                        f"{float(s[i] * s[i] / out['mass'][i]):.4g})", file, "stations.torsional_inertia")
    if np.any(np.abs(out["elastic_axis"]) > 1):
        raise model_error("values must lie on the chord, in [-1, 1] semi-chords", file, "stations.elastic_axis")
    if "stagger" in out and np.any(np.abs(out["stagger"]) > 90):
        raise model_error("values must lie in [-90, 90] degrees", file, "stations.stagger")
    if "mach" in out:
        m = out["mach"]
        if np.any(m < 0):
            raise model_error(f"value {float(m[m < 0][0])!r} must be >= 0 (the relative Mach number)", file, "stations.mach")
        for x in m:
            limits.check_mach_band(float(x), file=file, key="stations.mach")
    return out


def parse_modal_blade(blade_t: dict, data: dict, file: str, base_dir: Path | None) -> dict[str, Any]:
    """Validate ``[blade]`` of a beam or modes blade; returns the keyword arguments of
    :class:`cascade_sim.config.Blade` (reference-station values in the section fields)."""
    kind = blade_t.get("model")
    if kind not in BLADE_MODELS:
        raise model_error(f"value {kind!r} is not one of {list(BLADE_MODELS)}", file, "blade.model")
    allowed = _BLADE_KEYS[kind]
    for key in blade_t:
        if key not in allowed:
            raise model_error(f"not used by model {kind!r} (expected one of: {', '.join(sorted(allowed))})",
                        file, f"blade.{key}")
    st = parse_stations(data, kind, file, base_dir)
    ns = st["radius"].size
    rs = blade_t.get("reference_station", -1)
    if isinstance(rs, bool) or not isinstance(rs, int) or not -ns <= rs < ns:
        raise model_error(f"value {rs!r} is not a station index in [-{ns}, {ns - 1}]", file, "blade.reference_station")
    rm = blade_t.get("reference_mode", 1)
    modes_file = None
    if kind == "beam":
        if "modes" not in blade_t:
            raise model_error("missing key (the number of modes P of the beam blade)", file, "blade.modes")
        P = blade_t["modes"]
        if isinstance(P, bool) or not isinstance(P, int) or not 1 <= P <= 3 * (ns - 1):
            raise model_error(f"value {P!r} must be an integer in 1..{3 * (ns - 1)} (3 DOFs per free station)",
                        file, "blade.modes")
        mass = float(st["mass"][rs])
    else:
        for key in ("file", "mass"):
            if key not in blade_t:
                raise model_error("missing key (needed by model 'modes')", file, f"blade.{key}")
        modes_file = input_file(blade_t["file"], base_dir, file, "blade.file")
        m = blade_t["mass"]
        if isinstance(m, bool) or not isinstance(m, (int, float)) or not (math.isfinite(m) and m > 0):
            raise model_error(f"value {m!r} must be a positive number (kg/m)", file, "blade.mass")
        limits.check_number(m, "mass", file=file, key="blade.mass")
        mass = float(m)
        md = read_modes(modes_file, st["radius"])
        for name, v in (("frequency", md.omega / (2 * math.pi)), ("modal_mass", md.modal_mass), ("damping", md.damping)):
            for x in v:  # the physical ranges (limits.RANGES["modes.*"]): e.g. damping g <= 1
                limits.check_number(float(x), name, file=str(modes_file), key=f"modes.{name}")
        P = md.omega.size
    if isinstance(rm, bool) or not isinstance(rm, int) or rm < 1 or (P is not None and rm > P):
        raise model_error(f"value {rm!r} must be a mode number 1..P", file, "blade.reference_mode")
    g = blade_t.get("structural_damping")
    if g is None:
        gs: tuple[float, ...] = () if kind == "modes" else (0.0,) * P
    else:
        vals = g if isinstance(g, list) else [g] * (P or 1)
        if P is not None and len(vals) != P:
            raise model_error(f"has {len(vals)} values, expected {P} (one per mode) or one number", file,
                        "blade.structural_damping")
        for v in vals:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise model_error(f"value {v!r} must be a number >= 0", file, "blade.structural_damping")
            limits.check_number(v, "structural_damping", file=file, key="blade.structural_damping")
        gs = tuple(float(v) for v in vals)
    b = float(st["semi_chord"][rs])
    a = float(st["elastic_axis"][rs])
    x_a = float(st.get("static_unbalance", np.zeros(ns))[rs])
    r_a = float(math.sqrt(st["torsional_inertia"][rs] / (mass * b * b))) if "torsional_inertia" in st else 0.0
    n_modes = P
    dofs = tuple(f"mode{p + 1}" for p in range(P)) if P else ()
    return dict(dofs=dofs, semi_chord=b, mass=mass, elastic_axis=a, static_unbalance=x_a, radius_of_gyration=r_a,
                bending_frequency=None, torsion_frequency=None, structural_damping=gs, model=kind, stations=st,
                n_modes=n_modes, modes_file=modes_file, reference_station=rs, reference_mode=rm - 1)


def parse_mode_mistuning(mist: dict, n_blades: int, file: str) -> np.ndarray | None:
    """``[mistuning] mode_stiffness`` (δ_ip) or ``mode_frequency`` (Δf/f per blade and mode):
    N lists of P numbers; returns δ_ip (N, P) or None.  P is checked when the rotor is built."""
    keys = [k for k in ("mode_stiffness", "mode_frequency") if k in mist]
    if not keys:
        return None
    if len(keys) == 2:
        raise model_error("give either mode_stiffness or mode_frequency, not both", file, "mistuning.mode_frequency")
    key = f"mistuning.{keys[0]}"
    v = mist[keys[0]]
    if not isinstance(v, list) or len(v) != n_blades or not all(isinstance(r, list) for r in v):
        raise model_error(f"expected {n_blades} lists (one per blade) of one value per mode", file, key)
    P = len(v[0])
    rows = []
    for r in v:
        if len(r) != P:
            raise model_error(f"every blade needs the same number of modes ({P}), got {len(r)}", file, key)
        for x in r:
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or x <= -1:
                raise model_error(f"value {x!r} must be a finite number > -1", file, key)
        rows.append([float(x) for x in r])
    a = np.asarray(rows)
    return (1.0 + a) ** 2 - 1.0 if keys[0] == "mode_frequency" else a


def parse_speed(data: dict, file: str) -> dict | None:
    """``[speed]``: rotor speed effects (:mod:`cascade_sim.structure.speed`)::

        [speed]
        southwell = [1.2, 0.1]        # S_p per blade coordinate (or one number): f² = f0² + S Ω²
        rpm = [0, 2000, 3500]         # the operating line: rotor speeds (rpm), increasing
        velocity = [60, 150, 240]     # U_R at each speed (m/s), the reference station's
        density = 1.225               # ρ_R (kg/m³): one number or one per speed
        file = "modes_speeds.csv"     # or: blade modes at several speeds (structure.modal_family)

    Returns None without the table, else a dict with ``southwell`` (ndarray) and, when an
    operating line is given, ``rpm``, ``velocity``, ``density`` (ndarrays); ``file`` (a Path,
    relative to the model file) when modes at several speeds are given.
    """
    if "speed" not in data:
        return None
    t = data["speed"]
    if not isinstance(t, dict):
        raise model_error(f"must be a table, got {t!r}", file, "speed")
    allowed = ("southwell", "rpm", "velocity", "density", "file")
    for key in t:
        if key not in allowed:
            raise model_error(f"unknown key (expected one of: {', '.join(allowed)})", file, f"speed.{key}")

    def nums(key, v):
        vals = v if isinstance(v, list) else [v]
        out = []
        for x in vals:
            out.append(limits.check_number(finite_number(x, f"speed.{key}", file), key, file=file, key=f"speed.{key}"))
        if not out:
            raise model_error("empty list", file, f"speed.{key}")
        return np.asarray(out)

    out: dict[str, Any] = {"southwell": nums("southwell", t.get("southwell", 0.0))}
    if "file" in t:
        if not isinstance(t["file"], str) or not t["file"]:
            raise model_error(f"value {t['file']!r} must be a file name (modes at several speeds)", file, "speed.file")
        out["file"] = (Path(file).parent / t["file"]) if file else Path(t["file"])
    if np.any(out["southwell"] < 0):
        raise model_error("Southwell coefficients must be >= 0 (centrifugal stiffening)", file, "speed.southwell")
    if "rpm" in t or "velocity" in t:
        for key in ("rpm", "velocity"):
            if key not in t:
                raise model_error("missing key (an operating line needs rpm and velocity)", file, f"speed.{key}")
        rpm, vel = nums("rpm", t["rpm"]), nums("velocity", t["velocity"])
        if rpm.size < 2 or np.any(np.diff(rpm) <= 0) or rpm[0] < 0:
            raise model_error(f"value {rpm.tolist()!r} must be >= 0 and strictly increasing (at least 2 speeds)",
                        file, "speed.rpm")
        if vel.size != rpm.size or np.any(vel <= 0):
            raise model_error(f"expected {rpm.size} positive velocities (one per rpm)", file, "speed.velocity")
        if "density" in t:
            rho = nums("density", t["density"])
            if rho.size == 1:
                rho = np.full(rpm.size, rho[0])
            if rho.size != rpm.size or np.any(rho <= 0):
                raise model_error(f"expected one positive density or {rpm.size} (one per rpm)", file, "speed.density")
        else:
            rho = None
        out.update(rpm=rpm, velocity=vel, density=rho)
    elif "density" in t:
        raise model_error("only used with an operating line (rpm, velocity)", file, "speed.density")
    return out


_COUPLING_KEYS = ("model", "stiffness", "mass", "loss_factor")
_STRUCTURE_KEYS = ("model", "file", "loss_factor")


def parse_coupling(data: dict, n_blades: int, n_dof: int, file: str, base_dir: Path | None) -> dict | None:
    """``[coupling]`` (neighbour springs) or ``[structure]`` (cyclic-symmetry modes), SI::

        [coupling]
        model = "springs"        # springs between blade i and i+1 (disk, shroud), cyclic
        stiffness = [k1, k2]     # one value per blade coordinate (a diagonal k_c) or a P×P
                                 #   symmetric positive semi-definite matrix; SI: N/m for a
                                 #   section's h and N·m/rad for its α (per unit span, like the
                                 #   section's mass), a modal blade's generalised stiffness per
                                 #   unit modal amplitude (the units of its modal K)
        mass = [m1, m2]          # optional, the same form (kg/m, kg·m²/m, modal mass)
        loss_factor = 0.0        # hysteretic loss factor g_c of the springs

        [structure]
        model = "cyclic_modes"   # the assembly's modes per nodal diameter (cascade_sim.structure.cyclic)
        file = "disk_modes.csv"
        loss_factor = 0.0        # g_c of the coupling part ΔK of the assembly stiffness

    Returns None when neither table is given, else a dict: ``model``, ``loss_factor`` and
    ``stiffness``/``mass`` (P×P SI arrays, mass None) for springs, ``modes`` (a
    :class:`~cascade_sim.structure.cyclic.CyclicModes`) and ``file`` for cyclic modes.
    The nondimensional :class:`~cascade_sim.structure.coupling.DiskCoupling` is built
    with the blade's scales by :func:`cascade_sim.structure.cyclic.coupling_from_spec`.
    """
    have = [t for t in ("coupling", "structure") if t in data]
    if not have:
        return None
    if len(have) == 2:
        raise model_error("give either [coupling] (springs) or [structure] (cyclic modes, which already hold "
                    "the coupling), not both", file, "structure")
    table = have[0]
    t = data[table]
    if not isinstance(t, dict):
        raise model_error(f"must be a table, got {t!r}", file, table)
    allowed = _COUPLING_KEYS if table == "coupling" else _STRUCTURE_KEYS
    for key in t:
        if key not in allowed:
            raise model_error(f"unknown key (expected one of: {', '.join(allowed)})", file, f"{table}.{key}")
    want = "springs" if table == "coupling" else "cyclic_modes"
    model = t.get("model")
    if table == "structure" and model == "cyclic_sector":  # sector modes with disk DOFs (structure.sector)
        want = model
    if model != want:
        raise model_error(f"value {model!r} is not {want!r} (the only [{table}] model"
                    + (", or 'cyclic_sector')" if table == "structure" else ")"), file, f"{table}.model")
    g = t.get("loss_factor", 0.0)
    if isinstance(g, bool) or not isinstance(g, (int, float)) or not math.isfinite(g) or not 0 <= g < 1:
        raise model_error(f"value {g!r} must be a number in [0, 1) (a hysteretic loss factor)", file,
                    f"{table}.loss_factor")
    if n_blades < 2:
        raise model_error(f"structural coupling between blades needs [rotor] blades >= 2, got {n_blades}", file, table)
    if table == "structure":
        if "file" not in t or not isinstance(t["file"], str):
            raise model_error("missing key (the cyclic-symmetry modes file, a string)", file, "structure.file")
        path = input_file(t["file"], base_dir, file, "structure.file")
        if want == "cyclic_sector":
            return {"model": want, "file": path, "loss_factor": float(g),
                    "sector": read_sector_modes(path, n_blades, n_dof)}
        return {"model": want, "file": path, "loss_factor": float(g),
                "modes": read_cyclic_modes(path, n_blades, n_dof)}
    if "stiffness" not in t:
        raise model_error("missing key (the spring stiffness, one value per blade coordinate or a P×P matrix)", file,
                    "coupling.stiffness")
    out = {"model": want, "loss_factor": float(g), "mass": None}
    for key in ("stiffness", "mass"):
        if key in t:
            out[key] = _spring_matrix(t[key], n_dof, file, f"coupling.{key}")
    return out


def _spring_matrix(v: Any, n_dof: int, file: str, key: str) -> np.ndarray:
    """P values (a diagonal) or P lists of P values: symmetric, positive semi-definite, SI."""
    def num(x):
        return finite_number(x, key, file)

    expect = f"{n_dof} values (one per blade coordinate) or {n_dof} lists of {n_dof} (a P×P matrix)"
    if not isinstance(v, list) or len(v) != n_dof:
        raise model_error(f"value {v!r}: expected {expect}", file, key)
    if all(isinstance(r, list) for r in v):
        if any(len(r) != n_dof for r in v):
            raise model_error(f"value {v!r}: expected {expect}", file, key)
        a = np.array([[num(x) for x in r] for r in v])
    elif not any(isinstance(r, list) for r in v):
        a = np.diag([num(x) for x in v])
    else:
        raise model_error(f"value {v!r}: expected {expect}", file, key)
    why = spring_matrix_problem(a)
    if why:
        raise model_error(f"value {v!r}: the matrix {why}", file, key)
    return 0.5 * (a + a.T)
