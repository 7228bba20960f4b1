"""The flutter map over the operating range: rotor speed × flow, from velocity triangles.

At a map point (rotor speed Ω in rpm, axial velocity V_x — or the flow coefficient
φ = V_x/U_tip, U_tip = Ω r_tip) every strip station s of a spanwise blade sees, for axial
inflow without swirl (the rotor-relative velocity triangle)::

    U_s = Ω r_s,    W_s = sqrt(V_x² + U_s²),    M_s = W_s/a,    β_s = atan(U_s/V_x)

(W_s the relative velocity, M_s the relative Mach number with a the speed of sound, β_s the
relative flow angle from the axis; the cascade keeps its geometric stagger — linear
theory at zero mean incidence; the incidence β_s − ξ_s is reported).  Each mode p has at
each station the reduced frequency k_ps = ω_p(Ω) b_s/W_s (ω_p(Ω) the speed-stiffened
in-vacuum frequency: modes at several speeds or Southwell, ``Rotor.with_speed``).

The rotor at the point: the blade at speed Ω, U_R = W at the reference station, the stations'
velocity ratios W_s/W_R, the model's density; the aerodynamics per station at its own Mach
number M_s:

- ``aero="tables"`` (default): the flat-plate cascade of each station tabulated once on a
  (β, k) grid at a few Mach numbers (``mach_nodes``) and interpolated in Mach by a cubic
  spline (linear with two nodes) at every point; the interpolation error is measured at
  the midpoints between the nodes against the operator itself and reported
  (``mach_interpolation_error``, max |Δ(k²ℓ)|/max |k²ℓ| per station);
- ``aero="auto"``: the tables where their measured error (below) at the station's Mach
  interval is within ``mach_threshold``, the operator itself at the station's own Mach number
  where it is not (near the acoustic resonances) or where the tables do not reach (a Mach
  number beyond the nodes; the operator's own range then decides): the operator is chosen
  station by station;
- ``aero="operator"``: the operator at every point at the stations' Mach numbers (exact,
  slow for the compressible cascade);
- ``aero="incompressible"``: the incompressible cascade tabulated once (tables at Mach 0
  only, exact for it up to the k interpolation): the relative Mach numbers are reported but
  do not enter (a stand-in where they are high, as the shipped fan's ``[aero]`` is).

Near the subsonic cascade's acoustic resonances the coefficients vary like the square root
of the distance to them, so a Mach interpolation across them is poor; the reported error
says how poor (on the shipped fan with nodes 0, 0.3, 0.6, 0.9 it is O(1): use more nodes
or the operator).  The error is measured per station and per Mach interval (at the
interval's midpoint, ``MachTables.interval_error``) and reported **per map point**
(``FlutterMap.mach_error``: the largest over the stations that use the tables of the
error of the interval their Mach number lies in; 0 where every station uses the operator,
NaN for the incompressible stand-in, whose error is that of ignoring the Mach number and
is not measured); points above ``mach_threshold`` are flagged (``mach_flagged``, a CSV
column and crosses on the plot).

Then p-k (:func:`cascade_sim.flutter.pk`) gives every aeroelastic root; the margin is the
least damping ratio ζ = −Re s/|s| and its travelling wave n (β_n = 2πn/N: the wave holding
most of the root's eigenvector energy, E⁻¹q).  A point where p-k does not converge or
the aerodynamics are out of their range (k beyond the table, a Mach number outside
0 … 0.9) is kept as NaN with the reason.

The points run serially or on Dask (a LocalCluster by default, its workers with glibc's default
malloc, :func:`~cascade_sim.mistuning.scatter.connect`, or a scheduler address; the
rotor and the tables scattered to the workers once; the points in batches of ``batch`` per
task, default a quarter of an equal share per worker, so that the scheduler's per-task cost
stays small against a task; the same function on the same inputs, so the numbers are
identical).  Each task's CPU time is summed (``FlutterMap.cpu_seconds``: the computing
thread's; ``process_cpu_seconds``: its process's) so that a parallel run's efficiency can be
told apart from the machine's load.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .aero import cascade_source
from .aero.strip import StripSource, section_sources
from .aero.table import AeroTable
from .config import load_model
from .errors import AeroError, AnalysisError, ModelError
from .io_utils import write_atomic
from .mistuning.scatter import connect, run_tasks
from .plots.figures import load_pyplot as _plt, save_figure as _save
from .rotor import Rotor
from .stability import flutter as fl
from .structure import blade_from_model
from .transforms import interblade_phases

SPEED_OF_SOUND = 340.294  # m/s, ISA sea level (15 °C)
FLOW_KINDS = ("coefficient", "axial")


# ---------------------------------------------------------------------------- velocity triangles
def velocity_triangles(radius: ArrayLike, rpm: float, axial_velocity: float,
                       speed_of_sound: float = SPEED_OF_SOUND) -> dict:
    """Relative velocity, Mach number and flow angle at each station (module docstring).

    Parameters
    ----------
    radius : array_like (S,)
        Station radii r_s (m).
    rpm : float
        Rotor speed (rev/min).
    axial_velocity : float
        V_x (m/s), > 0.
    speed_of_sound : float
        a (m/s).

    Returns
    -------
    dict
        ``blade_speed`` U_s, ``relative_velocity`` W_s (m/s), ``relative_mach`` M_s,
        ``flow_angle_deg`` β_s (from the axis), each (S,).
    """
    r = np.asarray(radius, dtype=float)
    if not (np.isfinite(axial_velocity) and axial_velocity > 0):
        raise AnalysisError(f"axial velocity must be > 0 m/s, got {axial_velocity!r}")
    if not (np.isfinite(rpm) and rpm >= 0):
        raise AnalysisError(f"rotor speed must be >= 0 rpm, got {rpm!r}")
    u = 2 * math.pi * rpm / 60.0 * r
    w = np.hypot(axial_velocity, u)
    return {"blade_speed": u, "relative_velocity": w, "relative_mach": w / speed_of_sound,
            "flow_angle_deg": np.degrees(np.arctan2(u, axial_velocity))}


# ---------------------------------------------------------------------------- Mach tables
@dataclass
class MachTables:
    """Per-station flat-plate cascade tables at several Mach numbers (module docstring).

    Attributes
    ----------
    mach : ndarray (n_M,)
    beta, k : ndarray
        The tables' grids (rad; reduced frequency at the station, k_s = ω b_s/W_s).
    data : ndarray (S, n_M, n_beta, n_k, 2, 3) complex
        k²ℓ of each station at each Mach node.
    elastic_axis : ndarray (S,)
    gust_reference : str
    error : ndarray (S,)
        Max over the midpoints between nodes of max|k²ℓ_interp − k²ℓ_operator|/max|k²ℓ_operator|
        (NaN when not checked).
    interval_error : ndarray (S, n_M − 1)
        The same at each interval's midpoint (NaN when not checked).
    """

    mach: NDArray[np.float64]
    beta: NDArray[np.float64]
    k: NDArray[np.float64]
    data: NDArray[np.complex128]
    elastic_axis: NDArray[np.float64]
    gust_reference: str
    error: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    interval_error: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))
    _splines: list = field(default_factory=list, repr=False)

    def estimated_error(self, s: int, mach: float) -> float:
        """The measured interpolation error of station s in the Mach interval holding ``mach``
        (its midpoint's; 0 with one node, where the table is the operator at that Mach; NaN
        when not checked or when ``mach`` lies outside the nodes: the tables do not cover it).

        Parameters
        ----------
        s : int
        mach : float

        Returns
        -------
        float
        """
        if self.mach.size < 2:
            return 0.0
        if self.interval_error.size == 0:
            return math.nan
        if not self.mach[0] - 1e-12 <= mach <= self.mach[-1] + 1e-12:
            return math.nan
        j = int(np.clip(np.searchsorted(self.mach, mach, side="right") - 1, 0, self.mach.size - 2))
        return float(self.interval_error[s, j])

    def __post_init__(self) -> None:
        from scipy.interpolate import CubicSpline, make_interp_spline

        m = self.mach
        if m.size < 2:
            self._splines = []
            return
        mk = (lambda y: CubicSpline(m, y, axis=0)) if m.size >= 4 else (lambda y: make_interp_spline(m, y, k=1, axis=0))
        self._splines = [mk(self.data[s]) for s in range(self.data.shape[0])]

    def station(self, s: int, mach: float):
        """The station's :class:`~cascade_sim.aero.table.AeroTable` at Mach ``mach`` (interpolated;
        the last few per station are kept: a map at one Mach, e.g. incompressible, builds each once)."""

        key = (int(s), float(mach))
        cache = self.__dict__.setdefault("_cache", {})
        if key in cache:
            return cache[key]
        if len(cache) > 64:
            cache.clear()
        lo, hi = self.mach[0], self.mach[-1]
        if not lo - 1e-12 <= mach <= hi + 1e-12:
            raise AeroError(f"station {s + 1}: relative Mach number {mach:.4g} outside the tables' "
                            f"[{lo:g}, {hi:g}] (add Mach nodes, or stay subsonic below 0.9)")
        d = self.data[s, 0] if self.mach.size == 1 else self._splines[s](mach)
        cache[key] = AeroTable(self.beta, self.k, d, elastic_axis=float(self.elastic_axis[s]),
                               gust_reference=self.gust_reference, convention="k2l",
                               source=f"station {s + 1} at M = {mach:.4g} (Mach-interpolated)")
        return cache[key]


def _station_geometry(aero, stations, s: int) -> tuple[float, float]:
    sc = aero.gap_chord if stations.gap_chord is None else float(stations.gap_chord[s])
    xi = aero.stagger if stations.stagger is None else float(stations.stagger[s])
    if sc is None or xi is None:
        raise ModelError("the flat-plate cascade needs gap_chord and stagger ([aero] or per station)",
                         key="aero.gap_chord")
    return sc, xi


def mach_tables(model, mach_nodes: ArrayLike, k: ArrayLike, check: bool = True,
                progress: Callable[[int, int], None] | None = None) -> MachTables:
    """Tabulate each station's flat-plate cascade (``[aero] model = "flat_plate_cascade"``) at
    the Mach nodes on the grid of all N interblade phases and ``k``; with ``check`` the error
    of the Mach interpolation at the midpoints between nodes (module docstring).

    Parameters
    ----------
    model : Model
        A spanwise-blade model with the flat-plate cascade.
    mach_nodes : array_like
        Increasing Mach numbers in [0, 0.9] (the subsonic operator's range).
    k : array_like
        Increasing reduced frequencies (at the stations) from 0.
    check : bool

    Returns
    -------
    MachTables
    """
    import warnings


    if model.aero.model != "flat_plate_cascade":
        raise ModelError(f"Mach tables are made of the flat-plate cascade, the model's [aero] is "
                         f"{model.aero.model!r}", file=model.file, key="aero.model")
    mach = np.asarray(mach_nodes, dtype=float)
    if mach.ndim != 1 or mach.size < 1 or np.any(np.diff(mach) <= 0) or mach[0] < 0 or mach[-1] > 0.9:
        raise AnalysisError(f"Mach nodes must increase within [0, 0.9], got {mach.tolist()}")
    kk = np.asarray(k, dtype=float)
    st = blade_from_model(model).stations
    beta = interblade_phases(model.blades)
    opts = dict(model.aero.options)
    opts.pop("mach", None)
    gref = model.aero.gust_reference
    S = st.n_stations
    data = np.empty((S, mach.size, beta.size, kk.size, 2, 3), complex)
    err = np.full(S, np.nan)
    ierr = np.full((S, max(mach.size - 1, 0)), np.nan)
    total = S * (mach.size + (mach.size - 1 if check else 0))
    done = 0
    cache: dict = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # acoustic-resonance proximity: the check below measures its effect
        for s in range(S):
            sc, xi = _station_geometry(model.aero, st, s)
            a = float(st.elastic_axis[s])
            for j, m in enumerate(mach):
                key = (sc, xi, a, float(m))
                if key not in cache:
                    cache[key] = cascade_source(sc, xi, float(m), a, gref, **opts).k2l(beta, kk)
                data[s, j] = cache[key]
                done += 1
                if progress:
                    progress(done, total)
    mt = MachTables(mach=mach, beta=beta, k=kk, data=data, elastic_axis=np.asarray(st.elastic_axis, float),
                    gust_reference=gref, error=err)
    if check and mach.size >= 2:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for s in range(S):
                sc, xi = _station_geometry(model.aero, st, s)
                a = float(st.elastic_axis[s])
                for j, m in enumerate(0.5 * (mach[1:] + mach[:-1])):
                    ref = cascade_source(sc, xi, float(m), a, gref, **opts).k2l(beta, kk)
                    got = mt._splines[s](m)
                    ierr[s, j] = float(np.abs(got - ref).max() / np.abs(ref).max())
                    done += 1
                    if progress:
                        progress(done, total)
                err[s] = ierr[s].max()
    mt.error = err
    mt.interval_error = ierr
    return mt


# ---------------------------------------------------------------------------- one map point
@dataclass(frozen=True)
class _Task:
    rotor: object
    aero: object  # the model's [aero] spec
    tables: MachTables | None
    speed_of_sound: float
    incompressible: bool = False
    auto: bool = False  # the operator at stations whose table error exceeds the threshold
    threshold: float = 0.05


def dominant_wave(vectors: NDArray, n_blades: int) -> NDArray[np.int64]:
    """The travelling wave n (0..N−1, β_n = 2πn/N) holding most of each eigenvector's energy:
    q̄_n = (1/N) Σ_i q_i e^{−jiβ_n} (DESIGN.md: blade i moves as q̄ e^{jiβ_n})."""
    V = np.asarray(vectors).reshape(n_blades, -1, vectors.shape[-1])
    E = np.sum(np.abs(np.fft.fft(V, axis=0)) ** 2, axis=1)
    return np.argmax(E, axis=0)


def map_point(task: _Task, rpm: float, axial_velocity: float) -> dict:
    """The velocity triangles, reduced frequencies and p-k margin at one map point (module
    docstring); a failure is returned as NaN with its ``note``."""

    rot = task.rotor.with_speed(float(rpm))
    bl = rot.blade
    st = bl.stations
    tri = velocity_triangles(st.radius, rpm, axial_velocity, task.speed_of_sound)
    w, mach = tri["relative_velocity"], tri["relative_mach"]
    rs = bl.reference_station
    omega = np.sqrt(np.abs(np.linalg.eigvals(np.linalg.solve(bl.mass, bl.stiffness)).real)) * bl.omega_ref
    omega = np.sort(omega)
    out = {"rpm": float(rpm), "axial_velocity": float(axial_velocity), "relative_velocity": w,
           "relative_mach": mach, "flow_angle_deg": tri["flow_angle_deg"],
           "reduced_frequency": omega[None, :] * st.semi_chord[:, None] / w[:, None],
           "min_damping_ratio": math.nan, "wave": -1, "frequency_hz": math.nan, "note": "",
           "mach_error": math.nan, "operator_stations": 0}
    try:
        st2 = dataclasses.replace(st, velocity_ratio=w / w[rs], mach=None if task.incompressible else mach)
        rot = dataclasses.replace(rot, blade=dataclasses.replace(bl, stations=st2)).with_flow(velocity=float(w[rs]))
        if task.tables is not None:
            sections, errs = [], []
            for s in range(st.n_stations):
                e = 0.0 if task.incompressible else task.tables.estimated_error(s, float(mach[s]))
                if task.auto and not e <= task.threshold:  # NaN (not checked) counts as too large
                    sc, xi = _station_geometry(task.aero, st, s)
                    opts = dict(task.aero.options)
                    opts.pop("mach", None)
                    sections.append(cascade_source(sc, xi, float(mach[s]), float(st.elastic_axis[s]),
                                                   task.aero.gust_reference, **opts))
                    out["operator_stations"] += 1
                else:
                    sections.append(task.tables.station(s, 0.0 if task.incompressible else float(mach[s])))
                    errs.append(e)
            out["mach_error"] = (math.nan if task.incompressible else max(errs) if errs else 0.0)
        else:
            sections = section_sources(task.aero, st2)
            out["mach_error"] = 0.0
        src = StripSource(sections, st2, bl.semi_chord, bl.span)
        res = fl.pk(rot, src)
        s = 1j * res.Omega
        z = -s.real / np.abs(s)
        i = int(np.argmin(z))
        out.update(min_damping_ratio=float(z[i]), wave=int(dominant_wave(res.vectors[:, [i]], rot.n_blades)[0]),
                   frequency_hz=float(abs(s[i].imag) * rot.omega_ref / (2 * np.pi)))
    except (AnalysisError, AeroError, ModelError) as exc:
        out["note"] = str(exc)
    return out


def map_chunk(task: _Task, points: list) -> tuple[list, float, float]:
    """:func:`map_point` over a batch of (rpm, V_x) points (one Dask task), and the CPU time the
    batch took (s): the computing thread's, and its process's (on a Dask worker the latter also
    holds the worker's own threads: communication, heartbeats).

    Parameters
    ----------
    task : _Task
    points : list of (float, float)

    Returns
    -------
    tuple
        (results, thread_cpu_seconds, process_cpu_seconds).
    """
    import time

    c0, p0 = time.thread_time(), time.process_time()
    res = [map_point(task, r, v) for r, v in points]
    return res, time.thread_time() - c0, time.process_time() - p0


# ---------------------------------------------------------------------------- the map
@dataclass
class FlutterMap:
    """A flutter map (module docstring): arrays (n_rpm, n_flow[, S[, P]]).

    Attributes
    ----------
    rpm, flow : ndarray
        The axes; ``flow_kind`` "coefficient" (φ = V_x/U_tip) or "axial" (V_x, m/s).
    axial_velocity : ndarray (n_rpm, n_flow)
    relative_velocity, relative_mach, flow_angle_deg : ndarray (n_rpm, n_flow, S)
    reduced_frequency : ndarray (n_rpm, n_flow, S, P)
    min_damping_ratio, frequency_hz : ndarray (n_rpm, n_flow)
    wave : ndarray of int (n_rpm, n_flow), −1 where the point failed
    notes : list of str (flattened, "" where fine)
    mach_interpolation_error : ndarray (S,) or None
        The tables' worst error per station over all intervals.
    mach_error : ndarray (n_rpm, n_flow)
        The interpolation error at each point (module docstring).
    mach_flagged : ndarray of bool (n_rpm, n_flow)
        ``mach_error`` > ``mach_threshold`` (a property; NaN, not measured, is not flagged).
    operator_stations : ndarray of int (n_rpm, n_flow)
        Stations given the operator instead of the tables (``aero="auto"``).
    mode : str
        "serial" or "dask (n workers)".
    cpu_seconds : float
        The computing threads' CPU time summed over the tasks (the workers' on Dask).
    process_cpu_seconds : float
        The same for the whole processes (on Dask: with the workers' own threads).
    n_tasks : int
    """

    rpm: NDArray
    flow: NDArray
    flow_kind: str
    n_blades: int
    axial_velocity: NDArray
    relative_velocity: NDArray
    relative_mach: NDArray
    flow_angle_deg: NDArray
    reduced_frequency: NDArray
    min_damping_ratio: NDArray
    frequency_hz: NDArray
    wave: NDArray
    notes: list
    mach_interpolation_error: NDArray | None
    mode: str = "serial"
    seconds: float = 0.0
    mach_error: NDArray | None = None
    mach_threshold: float = 0.05
    operator_stations: NDArray | None = None
    cpu_seconds: float = 0.0
    process_cpu_seconds: float = 0.0
    n_tasks: int = 0

    @property
    def mach_flagged(self) -> NDArray:
        """Points whose Mach-interpolation error exceeds the threshold (module docstring)."""
        if self.mach_error is None:
            return np.zeros(self.min_damping_ratio.shape, bool)
        e = np.asarray(self.mach_error, float)
        return np.where(np.isnan(e), False, e > self.mach_threshold)

    def boundary(self) -> list[dict]:
        """The flutter boundary: for each speed, the flows where ζ changes sign (linear interpolation)."""
        out = []
        for i, r in enumerate(self.rpm):
            z = self.min_damping_ratio[i]
            for j in range(z.size - 1):
                if np.isfinite(z[j]) and np.isfinite(z[j + 1]) and z[j] * z[j + 1] < 0:
                    t = z[j] / (z[j] - z[j + 1])
                    out.append({"rpm": float(r), "flow": float(self.flow[j] + t * (self.flow[j + 1] - self.flow[j]))})
        return out

    def to_dict(self) -> dict:
        """JSON-ready (NaN → None with the point's note)."""
        def clean(a):
            a = np.asarray(a, dtype=float)
            return np.where(np.isfinite(a), a, None).tolist()

        return {"rpm": self.rpm.tolist(), "flow": self.flow.tolist(), "flow_kind": self.flow_kind,
                "n_blades": self.n_blades, "axial_velocity": clean(self.axial_velocity),
                "min_damping_ratio": clean(self.min_damping_ratio), "frequency_hz": clean(self.frequency_hz),
                "wave": self.wave.tolist(), "relative_mach": clean(self.relative_mach),
                "relative_velocity": clean(self.relative_velocity),
                "reduced_frequency": clean(self.reduced_frequency), "notes": self.notes,
                "boundary": self.boundary(), "mode": self.mode,
                "mach_error": None if self.mach_error is None else clean(self.mach_error),
                "mach_threshold": self.mach_threshold, "mach_flagged": self.mach_flagged.tolist(),
                "operator_stations": None if self.operator_stations is None else self.operator_stations.tolist(),
                "cpu_seconds": self.cpu_seconds, "process_cpu_seconds": self.process_cpu_seconds,
                "n_tasks": self.n_tasks,
                "mach_interpolation_error": None if self.mach_interpolation_error is None
                else clean(self.mach_interpolation_error)}

    def to_csv(self, path) -> Path:
        """One row per map point: rpm, flow, V_x, ζ_min, its wave and frequency, the tip's W, M and
        the largest station k of each mode, and the note (written to a temporary file, renamed)."""

        P = self.reduced_frequency.shape[-1]
        head = (["rpm", "flow_coefficient" if self.flow_kind == "coefficient" else "axial_velocity_m_s",
                 "axial_velocity_m_s", "min_damping_ratio", "wave", "frequency_hz", "tip_relative_velocity_m_s",
                 "tip_relative_mach"] + [f"k_max_mode{p + 1}" for p in range(P)]
                + ["mach_interpolation_error", "mach_flagged", "note"])
        rows = [",".join(head)]
        me = (np.full(self.min_damping_ratio.shape, np.nan) if self.mach_error is None
              else np.asarray(self.mach_error, float))
        flag = self.mach_flagged
        for i in range(self.rpm.size):
            for j in range(self.flow.size):
                def f(x):
                    return "" if not np.isfinite(x) else f"{x:.10g}"
                note = self.notes[i * self.flow.size + j].replace('"', "'")
                rows.append(",".join([f(self.rpm[i]), f(self.flow[j]), f(self.axial_velocity[i, j]),
                                      f(self.min_damping_ratio[i, j]),
                                      str(self.wave[i, j]) if self.wave[i, j] >= 0 else "",
                                      f(self.frequency_hz[i, j]), f(self.relative_velocity[i, j, -1]),
                                      f(self.relative_mach[i, j, -1])]
                                     + [f(v) for v in self.reduced_frequency[i, j].max(axis=0)]
                                     + [f(me[i, j]), str(int(flag[i, j]))]
                                     + [f'"{note}"' if note else ""]))
        return write_atomic(path, "\n".join(rows) + "\n")

    def to_netcdf(self, path) -> Path | None:
        """NetCDF through xarray (None when xarray is not installed), temporary file then renamed."""
        try:
            import xarray as xr
        except ImportError:
            return None
        path = Path(path)
        ds = xr.Dataset(
            {"min_damping_ratio": (("rpm", "flow"), self.min_damping_ratio),
             "frequency_hz": (("rpm", "flow"), self.frequency_hz), "wave": (("rpm", "flow"), self.wave),
             "axial_velocity": (("rpm", "flow"), self.axial_velocity),
             "mach_interpolation_error": (("rpm", "flow"), np.full(self.min_damping_ratio.shape, np.nan)
                                          if self.mach_error is None else np.asarray(self.mach_error, float)),
             "mach_flagged": (("rpm", "flow"), self.mach_flagged.astype(np.int8)),
             "relative_mach": (("rpm", "flow", "station"), self.relative_mach),
             "relative_velocity": (("rpm", "flow", "station"), self.relative_velocity),
             "reduced_frequency": (("rpm", "flow", "station", "mode"), self.reduced_frequency)},
            coords={"rpm": self.rpm, "flow": self.flow},
            attrs={"flow_kind": self.flow_kind, "mach_threshold": self.mach_threshold})
        tmp = path.with_name(path.name + ".tmp")
        ds.to_netcdf(tmp)
        tmp.replace(path)
        return path

    def plot(self, path, title: str = "") -> Path:
        """Contour map of the least damping ratio over (flow, rpm), the flutter boundary ζ = 0 drawn
        thick, failed points crossed."""

        plt = _plt()
        fig, ax = plt.subplots(figsize=(8, 5.5))
        X, Y = np.meshgrid(self.flow, self.rpm)
        Z = np.ma.masked_invalid(self.min_damping_ratio)
        lim = float(np.nanmax(np.abs(self.min_damping_ratio))) if np.isfinite(self.min_damping_ratio).any() else 1.0
        cs = ax.contourf(X, Y, Z, levels=np.linspace(-lim, lim, 21), cmap="RdYlGn")
        fig.colorbar(cs, ax=ax, label="least damping ratio ζ (p-k)")
        if np.nanmin(self.min_damping_ratio) < 0 < np.nanmax(self.min_damping_ratio):
            ax.contour(X, Y, Z, levels=[0.0], colors="k", linewidths=2.0)
            ax.plot([], [], "k-", lw=2, label="flutter boundary ζ = 0")
        bad = ~np.isfinite(self.min_damping_ratio)
        if bad.any():
            ax.plot(X[bad], Y[bad], "kx", ms=5, label="no result (see notes)")
        flag = self.mach_flagged & ~bad
        if flag.any():
            ax.plot(X[flag], Y[flag], "o", mfc="none", mec="m", ms=6,
                    label=f"Mach-interpolation error > {self.mach_threshold:g}")
        ax.set_xlabel("flow coefficient V_x/U_tip" if self.flow_kind == "coefficient" else "axial velocity (m/s)")
        ax.set_ylabel("rotor speed (rpm)")
        ax.set_title(title or "flutter map: least damping ratio")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="upper right")
        return _save(fig, path)


def flutter_map(model, rpm: ArrayLike, flow: ArrayLike, flow_kind: str = "coefficient", aero: str = "tables",
                mach_nodes: ArrayLike | None = None, k: ArrayLike | None = None, tables: MachTables | None = None,
                speed_of_sound: float = SPEED_OF_SOUND, client=None, parallel: bool = False,
                scheduler: str | None = None, workers: int | None = None,
                progress: Callable[[int, int], None] | None = None, mach_threshold: float = 0.05,
                batch: int | None = None) -> FlutterMap:
    """The flutter map over rotor speed × flow (module docstring).

    Parameters
    ----------
    model : path-like or Model
        A spanwise blade (beam or modes) with the flat-plate cascade per station.
    rpm : array_like (n_rpm,)
        Rotor speeds (rev/min), > 0.
    flow : array_like (n_flow,)
        Flow coefficients φ = V_x/U_tip (``flow_kind="coefficient"``) or axial velocities V_x
        (m/s, ``"axial"``), > 0.
    flow_kind : {"coefficient", "axial"}
        What ``flow`` holds.
    aero : {"tables", "auto", "operator", "incompressible"}
        The aerodynamics per station (module docstring).
    mach_nodes, k : array_like, optional
        The tables' Mach nodes (default 0, 0.15 … 0.9 by 0.15) and station reduced frequencies
        (default 0 … 4, 41 points).
    tables : MachTables, optional
        Tables made before (:func:`mach_tables`), reused.
    speed_of_sound : float
    client : dask.distributed.Client, optional
    parallel : bool
        Without a client: start a LocalCluster (``workers`` processes).
    scheduler : str, optional
        Without a client: the address of a Dask scheduler to run on.
    workers : int, optional
        Processes of the LocalCluster (default: the cores).
    progress : callable(done, total), optional
    mach_threshold : float
        The Mach-interpolation error above which a point is flagged (and, with ``aero="auto"``,
        a station given the operator).
    batch : int, optional
        Points per Dask task (default ceil(points / (4 × workers))); serially every point is
        its own call either way.

    Returns
    -------
    FlutterMap
    """
    import time


    t0 = time.perf_counter()
    if not hasattr(model, "blade"):
        model = load_model(model)
    if getattr(model.blade, "model", "section") == "section":
        raise ModelError("the flutter map needs a spanwise blade ([blade] model = 'beam' or 'modes') for its "
                         "velocity triangles per station", file=model.file, key="blade.model")
    if flow_kind not in FLOW_KINDS:
        raise AnalysisError(f"flow_kind must be one of {FLOW_KINDS}, got {flow_kind!r}")
    if aero not in ("tables", "auto", "operator", "incompressible"):
        raise AnalysisError(f"aero must be 'tables', 'auto', 'operator' or 'incompressible', got {aero!r}")
    if not (np.isfinite(mach_threshold) and mach_threshold >= 0):
        raise AnalysisError(f"--mach-threshold: expected a number >= 0 (the largest Mach-interpolation "
                            f"error accepted), got {mach_threshold!r}")
    rpm = np.atleast_1d(np.asarray(rpm, dtype=float))
    flow = np.atleast_1d(np.asarray(flow, dtype=float))
    for name, v in (("rpm", rpm), ("flow", flow)):
        if v.ndim != 1 or v.size == 0 or not np.all(np.isfinite(v)) or np.any(v <= 0) or np.any(np.diff(v) <= 0):
            raise AnalysisError(f"{name} = {v.tolist()}: expected increasing values > 0")
    rotor = Rotor.from_model(model)
    if not rotor.is_tuned:
        raise AnalysisError("the flutter map is for a tuned rotor (its least-damped travelling wave); "
                            "mistuned margins: cascade-sim mistune")
    if aero == "incompressible":
        mach_nodes = [0.0]
    if aero != "operator" and tables is None:
        tables = mach_tables(model, np.arange(0.0, 0.9001, 0.15) if mach_nodes is None else mach_nodes,
                             np.linspace(0.0, 4.0, 41) if k is None else k, progress=progress)
    task = _Task(rotor, model.aero, tables if aero != "operator" else None, float(speed_of_sound),
                 aero == "incompressible", aero == "auto", float(mach_threshold))
    r_tip = float(rotor.blade.stations.radius[-1])
    vx = (flow[None, :] * (2 * math.pi * rpm[:, None] / 60.0) * r_tip if flow_kind == "coefficient"
          else np.broadcast_to(flow[None, :], (rpm.size, flow.size)).copy())
    points = [(i, j) for i in range(rpm.size) for j in range(flow.size)]
    own = False
    if client is None and (parallel or scheduler):
        client = connect(scheduler, workers)
        own = True
    args = [(float(rpm[i]), float(vx[i, j])) for i, j in points]
    if client is None:
        per = 1
    else:
        nw = max(1, len(client.scheduler_info().get("workers", {})))
        per = int(batch) if batch else max(1, math.ceil(len(args) / (4 * nw)))
        if per < 1:
            raise AnalysisError(f"batch must be >= 1 point per task, got {batch!r}")
    chunks = [(args[i:i + per],) for i in range(0, len(args), per)]
    step = (lambda d, n: progress(min(d * per, len(args)), len(args))) if progress else None
    out, mode = run_tasks(map_chunk, task, chunks, client, own, step)
    results = [r for part, _, _ in out for r in part]
    cpu = float(sum(c for _, c, _ in out))
    pcpu = float(sum(c for _, _, c in out))
    shape = (rpm.size, flow.size)

    def grab(key, dtype=float):
        return np.array([r[key] for r in results], dtype=dtype).reshape(shape + np.shape(results[0][key]))

    return FlutterMap(rpm=rpm, flow=flow, flow_kind=flow_kind, n_blades=rotor.n_blades, axial_velocity=vx,
                      relative_velocity=grab("relative_velocity"), relative_mach=grab("relative_mach"),
                      flow_angle_deg=grab("flow_angle_deg"), reduced_frequency=grab("reduced_frequency"),
                      min_damping_ratio=grab("min_damping_ratio"), frequency_hz=grab("frequency_hz"),
                      wave=grab("wave", int), notes=[r["note"] for r in results],
                      mach_interpolation_error=None if task.tables is None else task.tables.error,
                      mode=mode, seconds=time.perf_counter() - t0, mach_error=grab("mach_error"),
                      mach_threshold=float(mach_threshold), operator_stations=grab("operator_stations", int),
                      cpu_seconds=cpu, process_cpu_seconds=pcpu, n_tasks=len(chunks))
