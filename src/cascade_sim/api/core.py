"""The Python API: ``import cascade_sim as cs``; every ``cascade-sim`` command is one call here.

Each analysis takes a model file (a path) or an already loaded :class:`~cascade_sim.config.Model`
and returns a :class:`Result`: its :attr:`~Result.data` is the dict the command writes as JSON
(:meth:`Result.to_json` gives that exact text), :meth:`Result.plot` writes the command's figures
into a folder, and :meth:`Result.summary` is the table the command prints.  With
``verbose=True`` the lines are printed as they are computed (the command line's behaviour,
with progress bars on a terminal).  ``cli.py`` only parses arguments, calls these functions,
writes the files and prints: the analysis lives here and in the modules these functions call.

Here: the result class, loading and building, flutter, the rational fit and the rotor's
state-space model; the tabulated aerodynamics, the time simulation, the FMU export and the
Campbell diagram are in :mod:`cascade_sim.api.run`, the mistuning analyses in
:mod:`cascade_sim.api.mistuning`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from .. import limits
from ..errors import AnalysisError, CascadeSimError, InputTypeError, OptionError
from ..io_utils import announce, dense_eig_seconds, printer, progress_bar, to_strict_json, write_json
from ..options import parse_range
from .. import config
from ..aero import make_source
from ..heartbeat import heartbeat
from ..plots.figures import fit_plots, pole_map, s_plane, sweep_plots, vg_plots, wave_fit_plots
from ..rotor import Rotor
from ..stability import flutter as fl

__all__ = ["Result", "Built", "load_model", "load_scenario", "build", "flutter", "fit", "rotor_statespace"]

PathLike = str | os.PathLike


# ---------------------------------------------------------------------------- results
class Log:
    """The lines of a result's report: kept, and printed as they come when ``verbose``."""

    def __init__(self, verbose: bool = False):
        self.lines: list[str] = []
        self.verbose = verbose
        self._print = printer(not verbose)

    def __call__(self, text: str = "") -> None:
        self.lines.extend(str(text).split("\n"))
        self._print(text)

    def progress(self, label: str):
        """A progress bar (stderr, a terminal only) when verbose, else None."""
        return progress_bar(label, not self.verbose)

    def estimate(self, label: str, seconds: float) -> None:
        """Say how long a step will take when it is over ~10 s (:func:`cascade_sim.io_utils.announce`)."""
        if announce(label, seconds, not self.verbose):
            self.lines.append(f"{label}: about {seconds:.0f} s (estimated)")


class Result:
    """The outcome of one analysis: the JSON fields of its command, its report, its plots.

    Parameters
    ----------
    kind : str
        The analysis (``"flutter"``, ``"fit"``, ...).
    data : dict
        The JSON-ready fields, exactly those the command writes (numpy values allowed;
        :meth:`to_json` writes non-finite numbers as null).
    lines : list of str
        The report, the lines the command prints.
    plotter : callable, optional
        ``plotter(folder) -> list[Path]`` writing the command's figures.
    analysis, rotor, source, rotor_fit, design, alternate, kernel, table, history, scenario, path, save
        The underlying objects of the analyses that have them (keyword only; the others
        are None): see the attributes.

    Attributes
    ----------
    kind : str
    data : dict
    lines : list of str
    analysis : object or None
        The analysis' own result (``EigenResult``, ``SweepResult``, ``VgResult``,
        ``MonteCarloResult``, ``ModesResult``, ``ResponseResult``).
    rotor : Rotor or None
    source : AeroSource or None
    rotor_fit : RotorFit or None
        ``cs.fit``: the fit (for :func:`rotor_statespace`).
    design, alternate, kernel : object or None
        ``cs.mistune``: the optimal design, the alternate pattern's, the stability kernel.
    table : AeroTable or ModalTable or None
        ``cs.aero_table``.
    history : cascade_sim.timedomain.march.Result or None
        ``cs.simulate``: the time history.
    scenario : Scenario or None
        ``cs.simulate``.
    path : pathlib.Path or None
        ``cs.export_fmu``: the FMU written.
    save : callable or None
        ``cs.aero_table``, ``cs.simulate``: ``save(path)`` writes the table or the result folder.

    Notes
    -----
    A field of :attr:`data` also reads as an attribute or an item: ``res.flutter_velocity``,
    ``res["flutter_velocity"]``; a field named as a method or an object of the result (the
    ``summary`` of :func:`cascade_sim.api.run.simulate`) reads as an item only.
    """

    def __init__(self, kind: str, data: dict, lines: Sequence[str] = (),
                 plotter: Callable[[Path], list[Path]] | None = None, *, analysis: Any = None,
                 rotor: Any = None, source: Any = None, rotor_fit: Any = None, design: Any = None,
                 alternate: Any = None, kernel: Any = None, table: Any = None, history: Any = None,
                 scenario: Any = None, path: Path | None = None,
                 save: Callable[..., Any] | None = None):
        self.kind = kind
        self.data = data
        self.lines = list(lines)
        self._plotter = plotter
        self.analysis = analysis
        self.rotor = rotor
        self.source = source
        self.rotor_fit = rotor_fit
        self.design = design
        self.alternate = alternate
        self.kernel = kernel
        self.table = table
        self.history = history
        self.scenario = scenario
        self.path = path
        self.save = save

    def __getattr__(self, name: str) -> Any:
        data = self.__dict__.get("data")
        if data is not None and name in data:
            return data[name]
        raise AttributeError(f"{type(self).__name__} ({self.__dict__.get('kind')}) has no field {name!r}")

    def __getitem__(self, key: str) -> Any:
        return self.data[key]

    def __contains__(self, key: str) -> bool:
        return key in self.data

    def keys(self):
        """The JSON fields' names.

        Returns
        -------
        dict_keys
        """
        return self.data.keys()

    def to_json(self, path: PathLike | None = None) -> str:
        """The JSON text the command writes (strict: NaN and ±inf as null, listed under
        ``null_means_not_finite``); also written to ``path`` when given, by the writer of
        the command line's ``--json`` (:func:`cascade_sim.io_utils.write_json`: the path
        checked first, a missing parent folder refused, then an atomic write).

        Parameters
        ----------
        path : path-like, optional
            The file to write.

        Returns
        -------
        str
            The JSON text.

        Raises
        ------
        OptionError
            ``path`` cannot be written as a file (error names ``path``).
        """
        text = to_strict_json(self.data)
        if path is not None:
            write_json(path, text)
        return text

    def plot(self, folder: PathLike = ".") -> list[Path]:
        """Write the command's figures (PNG) into ``folder`` (created if missing).

        Parameters
        ----------
        folder : path-like

        Returns
        -------
        list of pathlib.Path
            The files written.
        """
        if self._plotter is None:
            return []
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        files = list(self._plotter(folder))
        if "plots" in self.data:  # a command whose JSON lists its figures
            self.data["plots"] = [str(p) for p in files]
        return files

    def summary(self) -> str:
        """The report the command prints.

        Returns
        -------
        str
        """
        return "\n".join(self.lines)

    def __repr__(self) -> str:
        return f"<cascade_sim {self.kind} result: {', '.join(list(self.data)[:8])}{', ...' if len(self.data) > 8 else ''}>"

    def __str__(self) -> str:
        return self.summary()


@dataclass(frozen=True)
class Built:
    """A model with its rotor and aerodynamic source (:func:`build`).

    Attributes
    ----------
    model : Model
    rotor : Rotor
        Structure, mistuning and flow of the rotor (:class:`cascade_sim.rotor.Rotor`).
    source : AeroSource
        The model's aerodynamic operator (:func:`cascade_sim.aero.make_source`).
    """

    model: Any
    rotor: Any
    source: Any


def as_model(model) -> tuple[Any, str]:
    """(Model, the label the JSON's ``model`` field gets) of a path or a loaded model."""
    if isinstance(model, Built):
        model = model.model
    if isinstance(model, config.Model):
        return model, str(model.file)
    if isinstance(model, (str, os.PathLike)):
        return load_model(model), str(model)
    raise InputTypeError(f"model: expected a model file path or a loaded Model, got {type(model).__name__}")


# ---------------------------------------------------------------------------- loading
def load_model(path: PathLike):
    """Read and validate a model file (TOML, SI units; the README's "Model file" tables).

    Parameters
    ----------
    path : path-like

    Returns
    -------
    Model
        :class:`cascade_sim.config.Model`.

    Raises
    ------
    ModelError
        Naming the file, the key, the value and what was expected.
    """
    return config.load_model(path)


def load_scenario(path: PathLike, **changes: Any):
    """Read and validate a scenario file (its model path is relative to the scenario).

    Parameters
    ----------
    path : path-like
    **changes
        Keys of its ``[scenario]`` table to replace before validation, e.g.
        ``duration=0.01`` for a short trial run.

    Returns
    -------
    Scenario
        :class:`cascade_sim.timedomain.scenario.Scenario`, its ``model`` loaded.

    Raises
    ------
    ModelError
        Naming the file, the key, the value and what was expected.
    """
    from ..timedomain.scenario import load_scenario as _load

    return _load(path, **changes)


def build(model, velocity: float | None = None, density: float | None = None) -> Built:
    """The rotor and the aerodynamic source of a model, in one call.

    Parameters
    ----------
    model : path-like or Model
    velocity, density : float, optional
        Flow velocity (m/s) and density (kg/m³) instead of the model's ``[flow]``.

    Returns
    -------
    Built
        ``.model``, ``.rotor`` (:meth:`cascade_sim.rotor.Rotor.from_model`) and ``.source``
        (:func:`cascade_sim.aero.make_source`).
    """
    m, _ = as_model(model)
    if velocity is not None or density is not None:
        m = m.with_flow(velocity=velocity, density=density)
    return Built(m, Rotor.from_model(m), make_source(m))


# ---------------------------------------------------------------------------- flutter
def mode_table(result) -> str:
    """A readable table of an eigen-result's modes sorted by frequency.

    Parameters
    ----------
    result : EigenResult

    Returns
    -------
    str
    """
    idx = np.argsort(result.frequency_hz)
    lines = [f"{'mode':>4}  {'freq (Hz)':>12}  {'damping ζ':>12}  {'Re s':>12}  {'Im s':>12}"]
    least = result.least_stable
    for j, i in enumerate(idx):
        s = result.s[i]
        mark = "  <- least stable" if (i == least and not result.divergence.size) else ""
        lines.append(f"{j:4d}  {result.frequency_hz[i]:12.6g}  {result.damping_ratio[i]:12.5g}  "
                     f"{s.real:12.5g}  {s.imag:12.6g}{mark}")
    for sd in result.divergence:  # static divergence: a real root s > 0, the least stable of all
        lines.append(f"{'div':>4}  {0.0:12.6g}  {-1.0:12.5g}  {float(sd):12.5g}  {0.0:12.6g}"
                     "  <- least stable (static divergence: a real root, 0 Hz)")
    c = result.centroid
    lines.append(f"centroid ⟨s⟩ = {c.real:.6g} {c.imag:+.6g}j   margin min ζ = {result.margin:.6g}"
                 + ("  (-1: static divergence)" if result.divergence.size else ""))
    return "\n".join(lines)


def check_sweep(text: str, model) -> np.ndarray:
    """The velocities of ``START:STOP:STEP`` (m/s), checked before anything is computed: at
    most :data:`~cascade_sim.limits.MAX_SWEEP_POINTS` velocities, both ends in the model's range.

    Parameters
    ----------
    text : str
    model : Model

    Returns
    -------
    numpy.ndarray
        The velocities (STOP included when it falls on the grid).

    Raises
    ------
    OptionError
    """
    U = parse_range(text, "--sweep-velocity", unit="m/s", what="velocities", max_points=limits.MAX_SWEEP_POINTS)
    limits.check_velocity(U[0], model, "--sweep-velocity: START ")
    limits.check_velocity(float(text.split(":")[1]), model, "--sweep-velocity: STOP ")
    return U


def check_lags(lags: int) -> None:
    """Check the number of lag roots of a rational fit, 1-24 (``--lags``).

    Parameters
    ----------
    lags : int

    Returns
    -------
    None

    Raises
    ------
    OptionError
    """
    limits.check_number(lags, "--lags", integer=True)
    if not 1 <= lags <= 24:
        raise OptionError(f"--lags: {lags} is not in [1, 24] (lag roots of the fit)")


def _vg_k_grid(rotor, u_lo: float, u_hi: float, source=None) -> np.ndarray:
    """The k grid of the V-g (k) method for velocities [u_lo, u_hi], inside the source's range
    (a table is never asked for k outside its data)."""
    om = rotor.assembly_frequencies()  # the blades' own, or the assembly's when coupled structurally
    lo = 0.5 * om.min() * rotor.omega_ref * rotor.semi_chord / u_hi
    hi = 1.5 * om.max() * rotor.omega_ref * rotor.semi_chord / u_lo
    if source is not None:
        k_lo, k_hi = source.k_range()
        lo, hi = max(lo, k_lo, 1e-9), min(hi, k_hi)
        if lo >= hi:
            raise AnalysisError(f"the V-g method needs k from {lo:.4g} to {hi:.4g} for these velocities, "
                                f"outside the aerodynamic data ([{k_lo:.4g}, {k_hi:.4g}])")
    return np.geomspace(lo, hi, 400)


def flutter(model, method: str = "pk", velocity: float | None = None,
            sweep_velocity: str | Sequence[float] | None = None, coordinates: str = "blade",
            fit_options: dict | None = None, source=None, verbose: bool = False) -> Result:
    """Flutter analysis of a rotor (``cascade-sim flutter``): eigenvalues at one velocity, or
    the flutter point of a velocity sweep.

    The aeroelastic eigenproblem is eq.18 (blade coordinates; eq.13/26/30 in travelling,
    standing-wave or modal coordinates for ``fixed-k``), s = iΩ ω_R with the reduced
    frequency k = Ω k_R; damping ratio ``ζ = -Re s / |s|``, flutter where the least ζ crosses 0.

    Parameters
    ----------
    model : path-like or Model
    method : {"tuned", "fixed-k", "vg", "pk", "g", "g2", "fit", "statespace"}
        ``tuned``: one travelling wave at a time (tuned rotor only); ``fixed-k``: the
        aerodynamics at k_R; ``vg``: the k method (neutral point on a k grid); ``pk``: each
        mode at its own k; ``g``/``g2``: Chen's g-method, the p-k roots with the aerodynamics
        continued to first/second order in the decay rate (:mod:`cascade_sim.stability.gmethod`); ``fit``: a quadratic fit of the aerodynamics in k;
        ``statespace``: eigenvalues of the rational-fit state-space model (:func:`fit`).
    velocity : float, optional
        Flow velocity U (m/s) instead of the model's.
    sweep_velocity : str or sequence of float, optional
        ``"START:STOP:STEP"`` (m/s) or the velocities: the flutter point of the sweep.
    coordinates : {"blade", "travelling", "standing", "modal"}
        Formulation of the fixed-k problem.
    fit_options : dict, optional
        For ``statespace``: ``method`` (default ``"auto"``), ``lags`` (4) and the other
        keywords of :func:`cascade_sim.statespace.fit_rotor_aero`.
    source : AeroSource, optional
        Overrides the model's aerodynamic operator.
    verbose : bool
        Print the report as it is computed (the command's output).

    Returns
    -------
    Result
        The command's JSON fields: ``modes``, ``centroid``, ``margin`` (min ζ) at one
        velocity; ``velocities``, ``damping_ratio``, ``flutter_velocity`` (m/s or None),
        ``flutter_frequency_hz`` for a sweep; plus ``method`` and ``model``.
        ``.analysis`` is the :class:`~cascade_sim.stability.results.EigenResult`,
        :class:`~cascade_sim.stability.results.SweepResult` or :class:`~cascade_sim.stability.results.VgResult`.

    Raises
    ------
    OptionError, AnalysisError
        A method that does not apply, a velocity or sweep out of the model's range.
    """
    model, label = as_model(model)
    if coordinates not in fl.COORDINATES:  # for every method (only fixed-k uses them; a typo is not ignored)
        raise OptionError(f"--coordinates: expected one of {', '.join(fl.COORDINATES)}, got {coordinates!r}")
    velocity = limits.check_number(velocity, "--velocity", unit="m/s", none=True)
    if velocity is not None:
        limits.check_velocity(velocity, model, "--velocity: ")
        model = model.with_flow(velocity=velocity)
    if isinstance(sweep_velocity, str):   # START:STOP:STEP text; a sequence is taken as given
        U = check_sweep(sweep_velocity, model)
    elif sweep_velocity is not None:
        sweep_velocity = limits.check_array(sweep_velocity, "--sweep-velocity", 0.0, unit="m/s",
                                            max_size=limits.MAX_SWEEP_POINTS)
        U = np.asarray(sweep_velocity, dtype=float)
        if U.ndim != 1 or U.size < 2 or not np.all(np.isfinite(U)) or np.any(np.diff(U) <= 0) or U[0] <= 0:
            raise OptionError(f"sweep_velocity: expected increasing positive velocities, got {sweep_velocity!r}")
        if U.size > limits.MAX_SWEEP_POINTS:
            raise OptionError(f"sweep_velocity: {U.size} velocities, more than the limit of {limits.MAX_SWEEP_POINTS}")
        limits.check_velocity(U[0], model, "sweep_velocity: START ")
        limits.check_velocity(U[-1], model, "sweep_velocity: STOP ")
    else:
        U = None
    if method == "tuned" and not model.is_tuned:
        raise OptionError(f"--method: 'tuned' needs a tuned rotor, but {label} has [mistuning]; "
                          "use fixed-k, pk or fit")
    rotor = Rotor.from_model(model)
    source = make_source(model) if source is None else source
    say = Log(verbose)
    say(f"{model.name}: N = {rotor.n_blades}, DOFs {list(rotor.dofs)}, μ = {rotor.mass_ratio:.5g}, "
        f"ω_R = {rotor.omega_ref / (2 * np.pi):.5g} Hz, aero = {model.aero.model}, method = {method}")
    evaluate = None
    if method == "statespace":
        from ..statespace import default_k_max
        from ..stability.statespace_eigen import statespace_evaluator

        opts = dict(fit_options or {})
        if U is not None and "k_max" not in opts and math.isinf(source.k_range()[1]):
            # the fit must cover the reduced frequencies of the lowest velocity of the sweep
            opts["k_max"] = default_k_max(rotor, velocity=U[0])
        evaluate = statespace_evaluator(model, source, method=opts.pop("method", "auto"),
                                        lags=opts.pop("lags", 4), **opts)
        say(f"state-space model: {evaluate.fit.summary()}")
    if method in ("fixed-k", "pk", "g", "g2", "statespace") and not (model.is_tuned and model.coupling is None):
        # a mistuned (or structurally coupled) rotor: the blade-coordinate problem is dense
        n = rotor.n_blades * rotor.n_dof * (1 if method != "statespace" else 4)
        what = "each p-k iteration" if method == "pk" else "the eigenvalue problem"
        say.estimate(f"{method}: {what} of {n} coupled blade coordinates", dense_eig_seconds(n))
    stem = f"{model.name}_{method}"
    if method == "vg":
        lo, hi = (U[0], U[-1]) if U is not None else (0.3 * rotor.velocity, 3.0 * rotor.velocity)
        analysis = fl.vg(rotor, source, _vg_k_grid(rotor, lo, hi, source))
        out = analysis.to_dict()
        out["velocity"] = rotor.velocity if U is None else None
        if analysis.flutter_velocity is not None:
            say(f"k method neutral point: U = {analysis.flutter_velocity:.8g} m/s, "
                f"f = {analysis.flutter_frequency_hz:.6g} Hz, k = {analysis.flutter_k:.6g}")
        else:
            say("k method: no neutral point on the k grid")
        at = fl.vg_at_velocity(analysis, analysis.flutter_velocity or rotor.velocity)
        if at is not None:
            at_dict = at.to_dict()
            out["modes"], out["centroid"] = at_dict["modes"], at_dict["centroid"]

        def plotter(d: Path) -> list[Path]:
            return vg_plots(analysis, d)
    elif U is not None:
        bar = say.progress("sweep")
        with heartbeat(f"{method} sweep of {U.size} velocities", say.verbose) as beat:
            def progress(i: int, n: int) -> None:
                beat.status = f"{i} of {n} velocities solved"
                if bar is not None:
                    bar(i, n)

            analysis = fl.sweep(rotor, source, U, method, evaluate=evaluate, progress=progress)
        out = analysis.to_dict()
        for b in analysis.unconverged:
            if b["velocity"] is None:
                say(f"unconverged p-k point while {b['reason']}; {b['hint']}")
            else:
                say(f"unconverged p-k point, U = {b['velocity']:g} m/s: {b['reason']}\n  left out of the sweep; "
                    f"try {b['hint']}")
        if analysis.unconverged and analysis.flutter_bracket is not None:
            lo, hi = analysis.flutter_bracket
            say(f"the crossing is bracketed by the converged points U = {lo:g} and {hi:g} m/s")
        if analysis.flutter_velocity is not None:
            if getattr(analysis, "instability", None) == "divergence":
                say(f"static divergence: U = {analysis.flutter_velocity:.8g} m/s (a real root, 0 Hz)")
            else:
                say(f"flutter: U = {analysis.flutter_velocity:.8g} m/s, f = {analysis.flutter_frequency_hz:.6g} Hz")
            say(mode_table(analysis.flutter_result))
        elif analysis.unstable_at_start:
            say(f"unstable already at the start of the sweep, U = {U[0]:g} m/s (least damping ratio "
                f"{analysis.results[0].margin:.5g}): the flutter speed is below it; start the sweep lower")
            say(mode_table(analysis.results[0]))
        else:
            say(f"no flutter between {U[0]:g} and {U[-1]:g} m/s; least damping ratio "
                f"{analysis.damping_ratio.min():.5g}")
            say(mode_table(analysis.results[-1]))

        def plotter(d: Path) -> list[Path]:
            return sweep_plots(analysis, d, stem=stem, n_blades=rotor.n_blades)
    else:
        with heartbeat(f"{method} at U = {rotor.velocity:g} m/s", say.verbose):
            analysis = evaluate(rotor) if evaluate else fl.analyse(rotor, source, method, coordinates=coordinates)
        out = analysis.to_dict()
        out["flutter_velocity"] = None
        out["flutter_frequency_hz"] = None
        say(f"U = {rotor.velocity:g} m/s, k_R = {rotor.k_ref:.5g}")
        say(mode_table(analysis))

        def plotter(d: Path) -> list[Path]:
            return [s_plane(analysis, d / f"{stem}_s_plane.png")]
    out["method"] = method
    out["model"] = label
    return Result("flutter", out, say.lines, plotter, analysis=analysis, rotor=rotor, source=source)


# ---------------------------------------------------------------------------- fit
_STEADY_TEXT = {"source": "from the source", "table": "the table's k = 0 row",
                "keys": "the [aero] steady keys", "free": "left to the fit (A0 free)",
                "continued": "the fit's continuation of the data, zero steady plunge force",
                "extrapolated": "extrapolated (quadratic trend of the lowest 4 points of each L_r)"}


def fit(model, method: str = "auto", lags: int = 4, k_max: float | None = None, steady: str = "auto",
        noise: float | None = None, source=None, verbose: bool = False, tol: float | None = None,
        cutoff_poles: int | None = None) -> Result:
    """Rational function approximation of a model's aerodynamics (``cascade-sim fit``).

    Q(p) ≈ A0 + A1 p + A2 p² + Σ_r A_{2+r} p/(p + γ_r) in the Laplace variable p = sb/U
    (Roger's form; ``minimum-state``: Karpel's D(pI - R)⁻¹E p), fitted to the motion and
    gust coefficients of every interblade phase (:func:`cascade_sim.statespace.fit_rotor_aero`).

    Parameters
    ----------
    model : path-like or Model
    method : {"auto", "poles", "roger", "roger-opt", "seed", "minimum-state"}
        ``"auto"`` (default): ``"roger-opt"`` when its motion fit is within 5 ``tol`` (every
        incompressible model, as before), ``"poles"`` otherwise: complex poles per travelling
        wave (:mod:`cascade_sim.rfa.poles`, docs/compressible.md).
    lags : int
        Lag roots (lag states for minimum-state), 1-24.
    k_max : float, optional
        Upper end of the k grid; default max(2, 3·k_R·Ω_max), at most a table's highest k.
    steady : {"auto", "extrapolate", "free"}
        The k = 0 value of data without one.
    noise : float, optional
        Relative noise level of the data: weights and the residual check.
    source : AeroSource, optional
        Overrides the model's aerodynamic operator.
    verbose : bool
        Print the report as it is computed.
    tol : float, optional
        Accuracy per wave of the complex-pole fit (default 0.01).
    cutoff_poles : int, optional
        The complex-pole fit's cut-off floor (``--cutoff-poles``, a scenario's ``[fit]
        cutoff_poles``): the fewest poles of a wave pair one of whose blade modes sits on its
        acoustic cut-on at the model's flow (:mod:`cascade_sim.cutoff_order`); a whole number
        in [1, 64], default 30, 1 turns the floor off.  Ignored by the real-root families, as
        ``tol`` is.

    Returns
    -------
    Result
        The command's JSON fields: ``fits`` (``motion``, ``gust``: the k grid, the rms and max
        normalised error of every coefficient, the k = 0 treatment), ``valid_k_max``,
        ``valid_frequency_hz``, ``states_per_blade``, ``states_total``.
        ``.rotor_fit`` is the :class:`~cascade_sim.statespace.RotorFit` (for
        :func:`rotor_statespace`).
    """
    from ..statespace import fit_rotor_aero, rotor_aero_data

    say = Log(verbose)
    check_lags(lags)
    k_max = limits.check_number(k_max, "--k-max", 0.0, low_open=True, none=True)
    noise = limits.check_number(noise, "--noise", limits.MIN_NOISE, 1.0, "(relative noise level of the data)",
                                none=True)
    model, label = as_model(model)
    if k_max is not None:
        try:
            limits.check_fit_k_max(k_max, model, label, "fit.k_max")
        except CascadeSimError as exc:
            raise OptionError(f"--k-max: {str(exc).split('] ', 1)[-1]}") from None
    check_lags(lags)
    tol = limits.check_number(tol, "--tol", 0.0, 1.0, "(a relative accuracy: 0.01 for 1 %)", low_open=True,
                              high_open=True, none=True)
    cutoff_poles = limits.check_number(cutoff_poles, "--cutoff-poles", 1, limits.MAX_CUTOFF_POLES,
                                       "(poles of a wave pair on an acoustic cut-on; 1: the floor off)",
                                       integer=True, none=True)
    floor = {} if cutoff_poles is None else {"cutoff_poles": cutoff_poles}   # the default's entry either way (fitcache)
    rotor = Rotor.from_model(model)
    source = make_source(model) if source is None else source
    rf = fit_rotor_aero(rotor, source, method=method, lags=lags, k_max=k_max, steady=steady, noise=noise,
                        tol=tol, **floor)
    rep = rf.report()
    sym = {"bending": "h", "torsion": "α"}
    rows = ["h", "α"] if rotor.blade.kind == "section" else [f"{p + 1}," for p in range(rotor.n_dof)]
    cols = [sym.get(d, d[4:]) for d in rotor.dofs]
    say(f"{model.name}: {rotor.n_blades} blades, DOFs {list(rotor.dofs)}, method {method}, {lags} lags")
    for part in ("motion", "gust"):
        r = rep[part]
        say(f"{part:8s} data k ∈ [{r['k_data'][0]:.4g}, {r['k_data'][1]:.4g}]; k = 0: "
            f"{_STEADY_TEXT[r['steady']]}; model k = 0 vs trend of the lowest points: "
            f"{r['steady_vs_trend']:.2e} (of max |Q|)")
    f_valid = rf.valid_frequency(rotor.velocity, rotor.semi_chord) / (2 * np.pi)
    say(f"valid up to k = {rf.k_max:.4g}: {f_valid:.6g} Hz at U = {rotor.velocity:g} m/s "
        f"(highest blade frequency {rotor.max_frequency() * rotor.omega_ref / (2 * np.pi):.6g} Hz)")
    say(f"{'fit':8s} {'coefficient':12s} {'rms error':>11s} {'max error':>11s}   (normalised by max |k²A| over k)")
    out = {"model": label, "method": method, "lags": lags, "fits": {},
           "valid_k_max": rf.k_max, "valid_frequency_hz": f_valid, "noise": noise}
    for part, f, cnames in (("motion", rf.motion, cols), ("gust", rf.gust, ["w"])):
        entry = {"k": f.k.tolist(), "coefficients": {}, **rep[part]}
        for i, r in enumerate(rows):
            for j, c in enumerate(cnames):
                name = f"Q_{r}{c}"
                rms = float(np.sqrt(np.mean(f.norm_error[:, :, i, j] ** 2)))
                mx = float(f.norm_error[:, :, i, j].max())
                entry["coefficients"][name] = {"rms_norm": rms, "max_norm": mx}
                say(f"{part:8s} {name:12s} {rms:11.3e} {mx:11.3e}")
        out["fits"][part] = entry
        if noise:
            say(f"{part:8s} rms residual / noise level = {rep[part]['rms_over_noise']:.3g} "
                "(about 1 or below: the fit is at the noise floor)")
    out["states_per_blade"] = rf.n_lag_states
    out["states_total"] = rotor.n_blades * (2 * rotor.n_dof + rf.n_lag_states)
    say(f"lag states per blade: {rf.n_lag_states} (motion {out['fits']['motion']['states_per_blade']}, "
        f"gust {out['fits']['gust']['states_per_blade']}); rotor model states: {out['states_total']}")
    if "waves" in rep["motion"]:  # the complex-pole family: poles and worst error per wave
        out["method_used"] = "poles"
        out["tol"] = rf.tol
        aim = rep["motion"]["waves"].get("aim")
        say(f"complex poles per travelling wave (tol {rf.tol:g} of each coefficient's max |Q| over k"
            + (f"; the order aimed at {aim:.3g} at the fitted k, so that the model meets tol between them"
               if aim is not None and aim < rf.tol else "") + "):")
        for part in ("motion", "gust"):
            missed = rep[part]["waves"].get("missed_aim") or []
            if missed:
                say(f"{part} wave pairs {', '.join(f'{n}/{(-n) % rotor.n_blades}' for n in missed)}: the aim "
                    "is not reached (up to the cap, or by the sum of a strip blade's station terms); "
                    "the fit meets tol with less margin between the fitted k")
        say(f"{'wave':>5s} {'beta':>8s} {'motion poles':>12s} {'error':>9s} {'at k':>7s} "
            f"{'gust poles':>10s} {'error':>9s} {'at k':>7s}")
        wm, wg = rep["motion"]["waves"], rep["gust"]["waves"]
        for n in range(rotor.n_blades):
            say(f"{n:5d} {360.0 * n / rotor.n_blades:7.2f}° {wm['poles_per_wave'][n]:12d} "
                f"{wm['wave_error'][n]:9.2e} {wm['wave_error_k'][n]:7.4g} {wg['poles_per_wave'][n]:10d} "
                f"{wg['wave_error'][n]:9.2e} {wg['wave_error_k'][n]:7.4g}")
        cut = rep["motion"].get("cutoff") or {}
        out["cutoff"] = cut
        for n, root, kc, ratio in zip(cut.get("raised", []), cut.get("root", []), cut.get("cut_on", []),
                                      cut.get("ratio", [])):
            say(f"motion waves {n}/{(-n) % rotor.n_blades}: at least {cut['poles']} poles: a blade mode's "
                f"root sits on wave {n}'s acoustic cut-on at k = {kc:.4g} (first-order root p = "
                f"{root[0]:.3g}{root[1]:+.4g}j, |Re p|/distance {ratio:.2f} > {cut['ratio_limit']:g}; docs/compressible.md)")
        un = cut.get("unresolved", [])
        if un:
            r_ = [u["ratio"] for u in un]
            pts = [u["points"] for u in un]
            say(f"motion waves {', '.join(str(u['wave']) for u in un)}: a blade mode's root sits on the wave's "
                f"acoustic cut-on (|Re p|/distance {min(r_):.2f}-{max(r_):.2f} > {cut['ratio_limit']:g}), but the grid has "
                f"{min(pts)}-{max(pts)} points within that distance (fewer than {cut['min_points']}): not raised, "
                "their roots are "
                "the tolerance's (a finer grid at those cut-ons lets the fit follow them)")
    else:
        out["method_used"] = rf.motion.method

    def plotter(d: Path) -> list[Path]:
        lo, hi = source.k_range()
        files = []
        for part, f, cnames, g in (("motion", rf.motion, cols, rf.motion_grid), ("gust", rf.gust, ["w"], rf.gust_grid)):
            kmax = float(f.k.max())
            kd = np.linspace(max(lo, 0.0), min(hi, kmax), 300)
            data = rotor_aero_data(rotor, source, kd)
            data = data[..., :rotor.n_dof] if part == "motion" else data[..., rotor.n_dof:]
            labels = [f"Q_{r}{c}" for r in rows for c in cnames]
            if hasattr(f, "poles_per_wave"):   # complex poles per wave: a plot per wave, a pole map
                files += wave_fit_plots(f, kd, data, d, labels, stem=f"{model.name}_fit_{part}", k_data=g.k_data)
                files.append(pole_map(f, Path(d) / f"{model.name}_fit_{part}_poles.png",
                                      title=f"{model.name} {part} fit: poles per wave in the p-plane "
                                            f"({f.lag_roots.size} poles, {f.n_states} states/blade)"))
            else:
                files += fit_plots(f, kd, data, d, labels, stem=f"{model.name}_fit_{part}",
                                   k_model=np.linspace(0.0, kmax, 300), k_data=g.k_data)
        return files

    return Result("fit", out, say.lines, plotter, rotor_fit=rf, rotor=rotor, source=source)


def rotor_statespace(model, fit=None, velocity: float | None = None, density: float | None = None,
                     method: str = "auto", lags: int = 4, stations: Sequence[int] | None = None,
                     aero: bool = True):
    """The time-domain rotor model as a ``control.StateSpace`` (ready for ``control.interconnect``).

    M q̈ + C q̇ + K q = q_R [A0 q + A1 (b/U) q̇ + A2 (b/U)² q̈ + Σ lags] + forces: the structure of
    every blade and the rational fit of the aerodynamics (:func:`fit`), states [q, q̇, lags]
    (:func:`cascade_sim.statespace.rotor_statespace`).

    Parameters
    ----------
    model : path-like, Model or Rotor
    fit : RotorFit or Result, optional
        A fit (:func:`fit`'s result or its ``.rotor_fit``); default: fitted here with
        ``method`` and ``lags``.
    velocity, density : float, optional
        Flow velocity (m/s) and density (kg/m³); default the model's.
    method : str
        Fitting method when ``fit`` is not given.
    lags : int
        Lag roots when ``fit`` is not given.
    stations : sequence of int, optional
        Spanwise stations whose plunge and pitch are outputs (spanwise blades).
    aero : bool
        False: the structure in vacuum (no aerodynamic forces).

    Returns
    -------
    control.StateSpace
        Inputs [forces, gusts], outputs [q, q̇, lift, moment], named signals
        (``blade_h[0]``, ``force_h[0]``, ``lift[0]``, ...).
    """
    from ..statespace import RotorFit, fit_rotor_aero
    from ..statespace import rotor_statespace as _ss

    if not isinstance(model, Rotor):
        model, _ = as_model(model)
    if isinstance(fit, Result):
        fit = fit.rotor_fit
    if aero and fit is None:
        rotor = model if isinstance(model, Rotor) else Rotor.from_model(model)
        if isinstance(model, Rotor):
            raise AnalysisError("rotor_statespace of a Rotor needs its fit (cs.fit(model).rotor_fit); "
                                "give the model instead to fit here")
        fit = fit_rotor_aero(rotor, make_source(model), method=method, lags=lags)
    elif fit is not None and not isinstance(fit, RotorFit):
        raise AnalysisError(f"fit: expected a RotorFit or cs.fit's result, got {type(fit).__name__}")
    return _ss(model, fit if aero else None, velocity=velocity, density=density, stations=stations)
