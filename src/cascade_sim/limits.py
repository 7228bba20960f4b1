"""Ranges of the physical inputs, and size estimates checked before anything is allocated.

Every number a model or scenario file gives is checked against a range wide enough for
any real blade row (and for the limits the tests take, e.g. s/c = 10³ for the isolated
airfoil) but narrow enough that nothing downstream overflows: a density of 1e308 or a
time step of 1e-308 is refused where the file is read, with the range in the message,
instead of overflowing inside LAPACK.  The sizes of the work a run asks for (time steps,
signal and matrix memory, velocity-sweep points) are estimated first and refused above
their limit, with the estimate, the limit and the key that raises it.
"""

from __future__ import annotations

import math

import numpy as np
from typing import Any

from .errors import InputTypeError, ModelError, OptionError, SizeError
from .structure import blade_from_model

#: key -> (low, high, unit, why): inclusive bounds of a physical input
RANGES: dict[str, tuple[float, float, str]] = {
    "flow.density": (1e-6, 2e4, "kg/m³"),
    "flow.velocity": (1e-3, 1e4, "m/s"),
    "blade.semi_chord": (1e-4, 1e2, "m"),
    "blade.mass": (1e-9, 1e9, "kg/m"),
    "blade.mass_ratio": (1e-2, 1e7, ""),
    "blade.static_unbalance": (-10.0, 10.0, "semi-chords"),
    "blade.radius_of_gyration": (1e-3, 10.0, "semi-chords"),
    "blade.bending_frequency": (1e-4, 1e6, "Hz"),
    "blade.torsion_frequency": (1e-4, 1e6, "Hz"),
    "blade.structural_damping": (0.0, 1.0, "(loss factor g)"),
    "aero.gap_chord": (1e-2, 1e4, ""),
    "scenario.duration": (1e-9, 1e5, "s"),
    "scenario.time_step": (1e-9, 1e3, "s"),
}

#: the largest reduced frequency k = ωb/U of a blade's natural frequency: beyond it the
#: aerodynamic operators (and the flat-plate lattice, whose cost grows with k) are asked
#: for reduced frequencies no incompressible cascade model represents
MAX_BLADE_K = 10.0
#: semi-chords b (m) of real blades and wings, from a small compressor blade (a few mm) to a
#: large wing (the Goland wing: 0.91 m; HP-1's nondimensional section: 1 m); outside it an
#: error that b helps set names b first
REAL_SEMI_CHORD = (1e-3, 5.0)
#: the largest reduced frequency any rational fit may be asked to cover
MAX_FIT_K = 200.0
#: the largest number of bound vortices per blade (memory ~1 kB·n² per 40 k, time ~n²)
MAX_N_PANELS = 512
#: the most blades in a rotor
MAX_BLADES = 1024
#: default limit on the time steps of a scenario (``[scenario] max_steps`` raises it)
MAX_STEPS = 1_000_000
#: default memory limit of a run in GiB (``[scenario] max_memory`` raises it)
MAX_MEMORY_GIB = 4.0
#: the most velocities of a ``--sweep-velocity``
MAX_SWEEP_POINTS = 5000
#: the most reduced frequencies of an ``aero --k START:STOP:N`` grid (N is allocated as given)
MAX_K_POINTS = 10000
#: the longest output file stem and rotor name (bytes of UTF-8): room for suffixes in 255
MAX_NAME_BYTES = 200


def in_range(value: float, key: str, file: str, low: float | None = None, high: float | None = None,
             unit: str | None = None) -> float:
    """Return ``value`` if it lies in the range of ``key`` (:data:`RANGES`), else raise.

    Raises
    ------
    ModelError
        Naming the file, the key, the value and the range.
    """
    lo, hi, u = RANGES.get(key, (low, high, unit or ""))
    lo = lo if low is None else low
    hi = hi if high is None else high
    u = u if unit is None else unit
    if not lo <= value <= hi:
        raise ModelError(f"value {value!r} is outside the range [{lo:g}, {hi:g}] {u}".rstrip(),
                         file=file, key=key)
    return value


def check_name(value: Any, key: str, file: str, allow_dot: bool = True) -> str:
    """A name used as a file name inside an output folder: never a path.

    Refuses ``/``, ``\\``, NUL and other control characters, ``..``, a leading ``.`` or
    ``-``, the empty string and names over :data:`MAX_NAME_BYTES` bytes.
    """
    if not isinstance(value, str):
        raise ModelError(f"value {value!r} is not a string", file=file, key=key)
    what = "a file name inside the output folder, not a path"
    shown = value if len(value) <= 60 else value[:57] + "..."
    if not value:
        raise ModelError(f"value {value!r} is empty (expected {what})", file=file, key=key)
    if any(c in value for c in "/\\") or value in (".", "..") or ".." in value:
        raise ModelError(f"value {shown!r} contains '/', '\\' or '..' (expected {what})", file=file, key=key)
    if any(ord(c) < 32 or ord(c) == 127 for c in value):
        raise ModelError(f"value {shown!r} contains a control character such as NUL (expected {what})",
                         file=file, key=key)
    if value[0] in ".-":
        raise ModelError(f"value {shown!r} starts with {value[0]!r} (expected {what}, visible and not "
                         "an option)", file=file, key=key)
    if not allow_dot and "." in value:
        raise ModelError(f"value {shown!r} contains '.', which python-control reserves for "
                         "'system.signal' names (the rotor name names the state-space system and the "
                         "FMU); use '_' or '-'", file=file, key=key)
    n = len(value.encode("utf-8"))
    if n > MAX_NAME_BYTES:
        raise ModelError(f"value of {n} bytes is too long (expected at most {MAX_NAME_BYTES} bytes: "
                         "the file names built from it must fit the file system's 255)", file=file, key=key)
    return value


def gib(n_bytes: float) -> str:
    """A byte count for messages (``27 GiB``, ``648 MiB``)."""
    for unit, scale in (("TiB", 2.0**40), ("GiB", 2.0**30), ("MiB", 2.0**20), ("KiB", 2.0**10)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:.3g} {unit}"
    return f"{n_bytes:.0f} B"


def march_bytes(n_states: int, n_inputs: int, n_outputs: int, n_times: int, dense: bool) -> float:
    """Estimated peak memory (bytes) of marching a state-space model.

    The signals: inputs, outputs and states over every time instant (float64), plus a
    modal copy of the states (complex) for the exact march; the matrices: the state
    matrix and, for a mistuned (dense) rotor, its eigenvector basis, inverse and the
    discretised matrices (complex, about 8 n² numbers), for a tuned one per-wave blocks.
    """
    signals = 8.0 * n_times * (n_inputs + n_outputs + 3 * n_states)
    matrices = 8.0 * n_states**2 * (9 if dense else 1)
    return signals + matrices


def check_memory(estimate: float, limit_gib: float, file: str, key: str, what: str) -> None:
    """Refuse a run whose memory estimate exceeds the limit (``[scenario] max_memory``)."""
    if estimate > limit_gib * 2.0**30:
        raise SizeError(f"{what} needs about {gib(estimate)} of memory, more than the limit of "
                        f"{limit_gib:g} GiB; set [scenario] max_memory (GiB) higher to run it anyway",
                        file=file, key=key)


def blade_k_max(model) -> float:
    """The highest reduced frequency k = ωb/U of a blade's in-vacuum natural frequency,
    mistuning included (frequencies move by sqrt((1+δ_i)/(1+ε_i)))."""
    bl = model.blade
    shift = max(math.sqrt((1.0 + d) / (1.0 + e)) for e, d in zip(model.mass_mistuning, model.stiffness_mistuning))
    if getattr(bl, "model", "section") != "section":
        # a spanwise blade: its highest mode (per-mode mistuning included) at the station with
        # the largest b_s/U_s (k_s = k_R (b_s/b_R)(U_R/U_s))
        b = blade_from_model(model)
        st = b.stations
        mm = getattr(model, "mode_mistuning", None)
        mode_shift = 1.0 if mm is None else math.sqrt(1.0 + max(0.0, float(np.max(mm))))
        kf = float(np.max(st.semi_chord / b.semi_chord / st.velocity_ratio))
        return float(np.max(b.omega)) * shift * mode_shift * b.semi_chord * kf / model.flow.velocity
    f = max(x for x in (bl.bending_frequency, bl.torsion_frequency) if x is not None)
    return 2.0 * math.pi * f * shift * bl.semi_chord / model.flow.velocity


#: the fit must reach this multiple of the highest blade reduced frequency: the aeroelastic
#: modes sit near the blades' natural frequencies, moved by the aerodynamic stiffness (and
#: mistuning) by some tens of per cent at most in the shipped rotors
FIT_K_MARGIN = 1.25


def check_fit_k_max(k_max: float, model, file: str, key: str) -> float:
    """Validate the upper end of a rational fit's reduced-frequency range.

    A fit is only valid for k ≤ k_max; the rotor's aeroelastic modes oscillate near the
    blades' natural frequencies, at k ≈ ω_max b/U = k_R·Ω_max, so k_max must cover that
    with a margin (:data:`FIT_K_MARGIN`), and stay below :data:`MAX_FIT_K`.
    """
    if isinstance(k_max, bool) or not isinstance(k_max, (int, float)) or not math.isfinite(k_max):
        raise ModelError(f"value {k_max!r} is not a finite number", file=file, key=key)
    need = FIT_K_MARGIN * blade_k_max(model)
    if k_max < need:
        raise ModelError(f"value {k_max!r} is too small: the fit is valid only up to k_max, and the "
                         f"rotor's modes oscillate near the blades' natural frequencies, at reduced "
                         f"frequency k_R·Ω_max = ωb/U up to {need / FIT_K_MARGIN:.4g}; expected k_max >= "
                         f"{need:.4g} ({FIT_K_MARGIN:g}× that, for the aerodynamic frequency shift); "
                         "leave it out for the default max(2, 3·k_R·Ω_max)", file=file, key=key)
    if k_max > MAX_FIT_K:
        raise ModelError(f"value {k_max!r} is too large (expected at most {MAX_FIT_K:g}: beyond it the "
                         "incompressible aerodynamics and the fit's grid are meaningless)", file=file, key=key)
    return float(k_max)


def check_velocity(u: float, model, where: str, file: str | None = None, key: str | None = None) -> None:
    """Refuse a flow velocity at which the blades' reduced frequency exceeds :data:`MAX_BLADE_K`."""
    lo, hi, _ = RANGES["flow.velocity"]
    if not (lo <= u <= hi):
        raise ModelError(f"{where}velocity {u!r} m/s is outside the range [{lo:g}, {hi:g}] m/s",
                         file=file, key=key)
    k = blade_k_max(model) * model.flow.velocity / u
    if k > MAX_BLADE_K:
        u_min = blade_k_max(model) * model.flow.velocity / MAX_BLADE_K
        b = getattr(model.blade, "semi_chord", None)
        if b is None or not math.isfinite(b) or b <= 0:
            raise ModelError(f"{where}velocity {u!r} m/s makes the blades' reduced frequency k = ωb/U = {k:.3g}, "
                             f"above {MAX_BLADE_K:g} (the range of the aerodynamic operators); expected U >= "
                             f"{u_min:.4g} m/s", file=file, key=key)
        f_hz = k * u / b / (2 * math.pi)  # the highest blade frequency that sets k
        b_max = MAX_BLADE_K * u / (2 * math.pi * f_hz)
        sets = (f"k = ωb/U is set by three parameters: blade.semi_chord b = {b:g} m, the highest blade "
                f"frequency {f_hz:.4g} Hz and flow.velocity U = {u:g} m/s")
        if not (REAL_SEMI_CHORD[0] <= b <= REAL_SEMI_CHORD[1]):
            lo, hi = REAL_SEMI_CHORD
            mm = f" (if {b:g} is in mm: semi_chord = {b / 1000:g})" if b > hi else ""
            raise ModelError(f"blade.semi_chord = {b:g} m is outside the range of a real blade ({lo:g} to "
                             f"{hi:g} m){mm}: with it the blades' reduced frequency is k = {k:.3g}, above "
                             f"{MAX_BLADE_K:g} (the range of the aerodynamic operators). {sets}; expected "
                             f"b <= {b_max:.4g} m at this speed, or U >= {u_min:.4g} m/s",
                             file=file, key="blade.semi_chord")
        raise ModelError(f"{where}velocity {u!r} m/s makes the blades' reduced frequency k = ωb/U = {k:.3g}, "
                         f"above {MAX_BLADE_K:g} (the range of the aerodynamic operators). {sets}; expected "
                         f"U >= {u_min:.4g} m/s, b <= {b_max:.4g} m, or a lower frequency", file=file, key=key)


# ---------------------------------------------------------------------------- one validation layer
#: ranges of the spanwise-blade, operating-line, modes-file and scenario inputs (the same
#: form as :data:`RANGES`): wide enough for any real blade, narrow enough that the beam's
#: stiffness matrix, the modal matrices and p-k's ρU² never overflow or underflow
RANGES.update({
    "stations.radius": (0.0, 1e3, "m"),
    "stations.semi_chord": (1e-4, 1e2, "m"),
    "stations.mass": (1e-9, 1e9, "kg/m"),
    "stations.torsional_inertia": (1e-15, 1e9, "kg·m²/m"),
    "stations.EI": (1e-6, 1e15, "N·m²"),
    "stations.GJ": (1e-6, 1e15, "N·m²"),
    "stations.velocity": (1e-3, 1e4, "m/s"),
    "stations.density": (1e-6, 2e4, "kg/m³"),
    "stations.gust": (-1e6, 1e6, ""),
    "stations.gap_chord": (1e-2, 1e4, ""),
    "stations.static_unbalance": (-10.0, 10.0, "semi-chords"),
    "speed.southwell": (0.0, 1e6, "(f² = f0² + S (rpm/60)²)"),
    "speed.rpm": (0.0, 1e7, "rpm"),
    "speed.velocity": (1e-3, 1e4, "m/s"),
    "speed.density": (1e-6, 2e4, "kg/m³"),
    "modes.frequency": (1e-4, 1e6, "Hz"),
    "modes.modal_mass": (1e-12, 1e12, "(kg·m² per unit amplitude²)"),
    "modes.damping": (0.0, 1.0, "(loss factor g)"),
    "blade.modal_mass": (1e-9, 1e9, "kg/m"),
    "disturbance.chord_point": (-1.0, 1.0, "semi-chords aft of mid-chord (on the chord)"),
})

#: the smallest relative noise level of ``fit --noise`` (its weights are 1/σ²: 1e-300 overflows)
MIN_NOISE = 1e-9
#: the most poles of the complex-pole fit's cut-off floor (``fit --cutoff-poles``, a scenario's
#: ``[fit] cutoff_poles``; :data:`cascade_sim.cutoff_order.CUTOFF_POLES`): the per-wave floor
#: the most poles per wave a complex-pole fit takes (:func:`cascade_sim.rfa.poles.fit_waves`'
#: ``max_poles`` and ``min_poles``)
MAX_WAVE_POLES = 64
#: the cut-off floor's pole count (``cutoff_poles``) is a ``min_poles``: the same ceiling
MAX_CUTOFF_POLES = MAX_WAVE_POLES
#: the most rotor speeds of a Campbell diagram (``--speeds``)
MAX_SPEEDS = 100_000
#: the most engine orders of one command, and the highest engine order (whole numbers
#: 0..MAX_ENGINE_ORDER: a wake count no machine has beyond it, and E·Ω stays finite)
MAX_ENGINE_ORDERS = 1000
MAX_ENGINE_ORDER = 10_000
#: relative Mach numbers refused as transonic (open band): linearised (small-disturbance)
#: theory, subsonic and supersonic alike, drops the term (γ+1)M²φ_x φ_xx of the transonic
#: small-disturbance equation; it is small against (1−M²)φ_xx only while |1−M²| ≫
#: ((γ+1)τ)^(2/3) for a blade of thickness or incidence ratio τ: for τ ≈ 0.05-0.1 that
#: is |1−M²| ≳ 0.2, i.e. M ≲ 0.9 or M ≳ 1.1 (Landahl 1961, "Unsteady transonic flow")
TRANSONIC_BAND = (0.9, 1.1)


def _shown(value: Any) -> str:
    """The value as written (a numpy scalar as its Python number: ``-0.5``, not numpy 2's
    ``np.float64(-0.5)``), cut to 60 characters."""
    text = repr(value.item() if isinstance(value, np.generic) else value)
    return text if len(text) <= 60 else text[:57] + "..."


def _raise(msg: str, name: str, file: str | None, key: str | None, kind: type = ValueError):
    if file is not None or key is not None:
        raise ModelError(msg, file=file, key=key if key is not None else name)
    if kind is TypeError:
        raise InputTypeError(f"{name}: {msg}")
    raise OptionError(f"{name}: {msg}")


def check_number(value: Any, name: str, low: float | None = None, high: float | None = None, unit: str = "",
                 *, integer: bool = False, low_open: bool = False, high_open: bool = False,
                 file: str | None = None, key: str | None = None, none: bool = False) -> Any:
    """The one check of a numeric input: its type, finiteness and physical range.

    Parameters
    ----------
    value : Any
        What was given (a file value, a command-line option's value, an API argument).
    name : str
        The command-line option (``"--lags"``) or API parameter it came from; with
        ``file``/``key`` the model-file key instead.
    low, high : float, optional
        Bounds, inclusive unless ``low_open``/``high_open``; the :data:`RANGES` entry of
        ``key`` (or ``name``) when not given.
    unit : str
        Printed after the range.
    integer : bool
        Require a whole number (an int, or a float with an integral value, e.g. 1e3).
    file, key : str, optional
        The model or scenario file and key: errors are then :class:`ModelError`.
    none : bool
        Accept None (returned as is).

    Returns
    -------
    float or int
        The value as a Python float (int when ``integer``).

    Raises
    ------
    InputTypeError
        (a ``TypeError``) for a value that is not a number, naming the parameter and the type expected.
    OptionError, ModelError
        (``ValueError``) for NaN, ±inf, a fractional value where a whole number is needed,
        or a value outside the range; the message names the option or key, the value and the range.
    """
    if value is None and none:
        return None
    want = "a whole number" if integer else "a real number"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        _raise(f"expected {want}, got {_shown(value)} of type {type(value).__name__}", name, file, key, TypeError)
    x = float(value)
    if not math.isfinite(x):
        _raise(f"value {_shown(value)} is not finite (expected {want})", name, file, key)
    if integer and x != math.floor(x):
        _raise(f"value {_shown(value)} is not a whole number", name, file, key)
    lo, hi, u = RANGES.get(key or name, (None, None, ""))
    lo = lo if low is None else low
    hi = hi if high is None else high
    u = unit or u
    bad = (lo is not None and (x < lo or (low_open and x == lo))) or \
          (hi is not None and (x > hi or (high_open and x == hi)))
    if bad:
        left = "-inf" if lo is None else f"{lo:g}"
        right = "inf" if hi is None else f"{hi:g}"
        rng = f"{'(' if low_open or lo is None else '['}{left}, {right}{')' if high_open or hi is None else ']'}"
        _raise(f"value {_shown(value)} is outside the range {rng} {u}".rstrip(), name, file, key)
    return int(x) if integer else x


def check_array(values: Any, name: str, low: float | None = None, high: float | None = None, unit: str = "",
                *, integer: bool = False, file: str | None = None, key: str | None = None,
                min_size: int = 1, max_size: int | None = None, low_open: bool = False,
                high_open: bool = False) -> np.ndarray:
    """:func:`check_number` for every element of a sequence (a list, tuple or 1-D array);
    refuses an empty one (``min_size``) and one longer than ``max_size`` before converting."""
    if isinstance(values, (str, bytes, dict)) or not hasattr(values, "__len__"):
        _raise(f"expected a list of numbers, got {_shown(values)} of type {type(values).__name__}",
               name, file, key, TypeError)
    n = len(values)
    if n < min_size:
        _raise(f"has {n} values, expected at least {min_size}", name, file, key)
    if max_size is not None and n > max_size:
        _raise(f"has {n} values, more than the limit of {max_size}", name, file, key)
    arr = np.asarray(values, dtype=object).ravel() if np.ndim(values) != 1 else list(values)
    out = [check_number(v, name, low, high, unit, integer=integer, file=file, key=key, low_open=low_open,
                        high_open=high_open) for v in arr]
    return np.asarray(out, dtype=int if integer else float)


def check_seed(seed: Any, name: str = "--seed") -> int:
    """A random seed: a whole number 0 <= seed < 2**63 (numpy's SeedSequence refuses negative ones)."""
    return check_number(seed, name, 0, 2.0**63 - 1, integer=True)


def check_engine_orders(values: Any, name: str = "--engine-orders") -> np.ndarray:
    """Engine orders: whole numbers 0..:data:`MAX_ENGINE_ORDER`, at most :data:`MAX_ENGINE_ORDERS` of them."""
    if np.ndim(values) == 0:
        values = [values]
    return check_array(values, name, 0, MAX_ENGINE_ORDER, integer=True, max_size=MAX_ENGINE_ORDERS)


def check_mach_band(mach: float, name: str = "mach", file: str | None = None, key: str | None = None) -> float:
    """Refuse a relative Mach number in the transonic band :data:`TRANSONIC_BAND` (open)."""
    lo, hi = TRANSONIC_BAND
    if lo < mach < hi:
        _raise(f"value {mach!r} is in the transonic band {lo:g} < M < {hi:g}, where linearised theory "
               f"does not apply (|1 - M²| must be well above the blade's thickness ratio^(2/3)); "
               f"expected 0 <= M <= {lo:g} (subsonic) or M >= {hi:g} (supersonic)", name, file, key)
    return mach


def possio_bytes(k: float, mach: float, n_min: int = 24, n_grid: int = 0) -> float:
    """Peak memory (bytes) of one reduced frequency of Possio's kernel (isolated airfoil or
    the subsonic cascade's isolated part): n loading points (``default_n_points``, growing as
    kM/B² and k/B²) give n² pairs, each integrated with 20 + 3(q + K₀) log-Gauss nodes, and
    about six complex arrays of that size are alive at once; ``n_grid`` adds the cascade's
    barycentric interpolation matrix (n² × n_grid floats, three copies)."""
    if not mach > 0:
        return 0.0
    b2 = max(1.0 - mach * mach, 1e-300)
    q, k0 = k / b2, k * mach / b2
    n = max(n_min, 8 * math.ceil((10 + 1.6 * (q + k0)) / 8))
    inner = 20 + math.ceil(3.0 * (q + k0))
    return 6 * 16.0 * n * n * inner + 3 * 8.0 * n * n * n_grid


def check_compressible_cost(mach: float, k_max: float, file: str | None, key: str | None, n_min: int = 24,
                            n_grid: int = 0, limit_gib: float | None = None) -> float:
    """Refuse a compressible (Possio-based) operator whose kernel at the highest reduced
    frequency it will be asked for needs more memory than ``limit_gib``; returns the estimate."""
    limit_gib = MAX_MEMORY_GIB if limit_gib is None else limit_gib
    est = possio_bytes(k_max, mach, n_min, n_grid)
    if est > limit_gib * 2.0**30:
        b2 = 1.0 - mach * mach
        _raise(f"value {mach!r}: the compressible kernel at k = {k_max:.3g} (the highest reduced frequency "
               f"the analyses ask for) needs about {gib(est)} of memory (the loading points grow as k/(1-M²) "
               f"= {k_max / b2:.3g}), more than the limit of {limit_gib:g} GiB; expected a lower Mach number or lower "
               "blade reduced frequencies (a higher [flow] velocity)", "mach", file, key)
    return est


def coefficient_grid_bytes(n_blades: int, n_k: int, n_dof: int, n_stations: int = 1) -> float:
    """Peak memory (bytes) of a rotor's aerodynamic coefficients on a k grid: the N × n_k ×
    P × (P + 1) complex force rows, and for strip theory the N × n_k × 2 × 3 section
    coefficients of every station; about four copies are alive at once (the coefficients,
    their transpose, the gust-referred copy and the caller's)."""
    return 4 * 16.0 * n_blades * n_k * (n_dof * (n_dof + 1) + 6 * n_stations)


def check_coefficient_grid(n_blades: int, n_k: int, n_dof: int, n_stations: int = 1,
                           what: str = "the aerodynamic coefficients", limit_gib: float | None = None) -> None:
    """Refuse, before anything is computed, a blades × modes × k grid over the memory limit."""
    limit_gib = MAX_MEMORY_GIB if limit_gib is None else limit_gib
    est = coefficient_grid_bytes(n_blades, n_k, n_dof, n_stations)
    if est > limit_gib * 2.0**30:
        raise SizeError(f"{what} on {n_blades} blades × {n_dof} coordinates × {n_k} reduced frequencies"
                        f"{f' × {n_stations} stations' if n_stations > 1 else ''} need about {gib(est)} of memory, "
                        f"more than the limit of {limit_gib:g} GiB; use fewer reduced frequencies or modes")
