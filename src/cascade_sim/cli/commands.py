"""The ``cascade-sim`` command.

Every error a user can cause (bad file, bad key, bad value, an output path that cannot
be written, a run too large for its limits) is printed as one line
``cascade-sim: error: FILE: [KEY] ...`` (or ``--OPTION: ...``) without a traceback, and
the command exits 2; Ctrl-C exits 130 (an interrupted rub run after writing its partial,
flagged results).  Output paths are checked before any work.  Every file is written to a
temporary file next to it and renamed; ``run`` publishes its files as one set, the
summary (which lists every file with its SHA-256) last (:class:`~cascade_sim.io_utils.ResultFolder`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

import numpy as np

from .. import __version__
from ..errors import CascadeSimError
from ..io_utils import TABLE_SUFFIXES, check_output_dir, check_output_file, check_suffix, printer
from ..options import argparse_list, parse_range
from .output import write_result
from ..verification.cli import register as _register_verify
from .assembly import register as _register_assembly
from .campbell import run_campbell
from .map import register as _register_map
from .mistuning import run_mistune, run_montecarlo

DESCRIPTION = """cascade-sim: time-domain aeroelastic simulation of tuned and mistuned rotors.

Errors in the input are printed as one line naming the file and the key (or the
option), and the command exits with status 2; an interrupted command exits 130; a run
stopped because its amplitude left the linear model exits 3 (its files kept, flagged)."""


# ---------------------------------------------------------------------------- commands
# Each command is one call of the Python API (cascade_sim.api*): the API prints the report
# as it computes (verbose = not quiet); here only the files are written and listed.
def run_flutter(model_path: str, method: str = "pk", velocity: float | None = None,
                sweep_velocity: str | None = None, coordinates: str = "blade",
                json_path: str | None = None, plot_dir: str | None = None, quiet: bool = False,
                fit_options: dict | None = None) -> dict:
    """``cascade-sim flutter``: :func:`cascade_sim.api.core.flutter`, its JSON and plots.

    Parameters
    ----------
    model_path : str
        The model TOML file.
    method, velocity, sweep_velocity, coordinates
        As :func:`cascade_sim.api.core.flutter`.
    json_path : str, optional
        Where to write the JSON (atomic, strict).
    plot_dir : str, optional
        Folder of the figures.
    quiet : bool
        Print nothing.
    fit_options : dict, optional
        As :func:`cascade_sim.api.core.flutter`.

    Returns
    -------
    dict
        The JSON fields.
    """
    from ..api.core import flutter

    res = flutter(model_path, method, velocity, sweep_velocity, coordinates, fit_options=fit_options,
                  verbose=not quiet)
    return write_result(res, json_path, plot_dir, quiet)


def run_fit(model_path: str, method: str = "auto", lags: int = 4, k_max: float | None = None,
            plot_dir: str | None = None, json_path: str | None = None, quiet: bool = False,
            steady: str = "auto", noise: float | None = None, tol: float | None = None,
            cutoff_poles: int | None = None) -> dict:
    """``cascade-sim fit``: :func:`cascade_sim.api.core.fit`, its plots and JSON.

    Parameters
    ----------
    model_path : str
        The model TOML file.
    method, lags, k_max
        As :func:`cascade_sim.api.core.fit`.
    plot_dir : str, optional
        Folder of the figures.
    json_path : str, optional
        Where to write the JSON (atomic, strict).
    quiet : bool
        Print nothing.
    steady, noise, tol, cutoff_poles
        As :func:`cascade_sim.api.core.fit`.

    Returns
    -------
    dict
        The JSON fields.
    """
    from ..api.core import fit

    res = fit(model_path, method, lags, k_max, steady=steady, noise=noise, tol=tol, cutoff_poles=cutoff_poles,
              verbose=not quiet)
    return write_result(res, json_path, plot_dir, quiet)


def run_aero(model_path: str, out: str, k_text: str | None = None, plot_dir: str | None = None,
             quiet: bool = False) -> Path:
    """``cascade-sim aero``: :func:`cascade_sim.api.run.aero_table` written to ``out`` (CSV or JSON), plots.

    Parameters
    ----------
    model_path : str
        The model TOML file.
    out : str
        The table file (``.csv`` or ``.json``).
    k_text : str, optional
        ``--k``: a list or ``START:STOP:N`` (:func:`cascade_sim.api.run.parse_k`).
    plot_dir : str, optional
        Folder of the figures.
    quiet : bool
        Print nothing.

    Returns
    -------
    pathlib.Path
        The table written.
    """
    from ..api.run import aero_table

    res = aero_table(model_path, k_text, verbose=not quiet)
    path = res.save(out)
    write_result(res, plot_dir=plot_dir, quiet=quiet)
    return path


def run_scenario(path: str, out_dir: str = "out", quiet: bool = False) -> dict:
    """``cascade-sim run``: :func:`cascade_sim.api.run.simulate` and its files.

    The files are published as one set (:class:`~cascade_sim.io_utils.ResultFolder`): the
    ``<stem>_summary.json`` is written last and names every file with its SHA-256.  A rub
    run interrupted by Ctrl-C publishes its partial results, flagged ``interrupted``.

    Parameters
    ----------
    path : str
        The scenario TOML file.
    out_dir : str
        The result folder.
    quiet : bool
        Print nothing.

    Returns
    -------
    dict
        The summary's JSON fields.
    """
    from ..api.run import simulate
    from ..timedomain.scenario import load_scenario

    scen = load_scenario(path)
    check_output_dir(out_dir, "--out")
    res = simulate(scen, verbose=not quiet)
    res.data["scenario"] = str(path)  # as given (Scenario.file is the normalised Path)
    files = res.save(out_dir)
    result = dict(res.data)
    result["files"] = [str(f) for f in files[:-1]]
    say = printer(quiet)
    for f in files:
        say(f"  wrote {f}")
    if res.data.get("stopped"):
        say("  stopped outside the linear range: the files hold the record up to there")
    elif res.data["interrupted"]:
        say("  interrupted: the files hold what was computed")
    return result


def run_demo(model_path: str, out_dir: str, quiet: bool = False, scenarios: Sequence[str] = ()) -> None:
    """The main job: the default model's eigenvalues (fixed-k) and p-k flutter sweep with plots,
    its aerodynamic table and rational fit, then every scenario given, all in ``out_dir``.

    Parameters
    ----------
    model_path : str
        The model TOML file.
    out_dir : str
        The output folder.
    quiet : bool
        Print nothing.
    scenarios : sequence of str
        Scenario TOML files to run after (each read and checked before any work).

    Returns
    -------
    None
    """
    from ..config import load_model
    from ..timedomain.scenario import load_scenario

    say = printer(quiet)
    out = Path(out_dir)
    model = load_model(model_path)
    for scen in scenarios:  # a bad scenario file is refused before the flutter analysis, not after it
        load_scenario(scen)
    u = model.flow.velocity
    sweep = f"{0.1 * u:.6g}:{1.6 * u:.6g}:{0.05 * u:.6g}"
    run_flutter(model_path, "fixed-k", json_path=str(out / "eigenvalues_fixed_k.json"), plot_dir=str(out),
                quiet=quiet)
    run_flutter(model_path, "pk", sweep_velocity=sweep, json_path=str(out / "flutter_pk.json"),
                plot_dir=str(out), quiet=quiet)
    run_aero(model_path, str(out / f"{model.name}_aero.csv"), plot_dir=str(out), quiet=quiet)
    run_fit(model_path, plot_dir=str(out), json_path=str(out / f"{model.name}_fit.json"), quiet=quiet)
    for scen in scenarios:
        say("")
        run_scenario(scen, str(out / Path(scen).stem), quiet)


# ---------------------------------------------------------------------------- main
def _whole_number(text: str) -> int:
    """argparse type: a whole number, also written as 1e6 (the range is checked by the command)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not np.isfinite(v) or v != int(v):
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}")
    return int(v)


def _pole_count(text: str) -> int:
    """argparse type of ``--cutoff-poles``: an integer (its range, 1 to limits.MAX_CUTOFF_POLES, is checked by the command,
    as :func:`cascade_sim.api.core.fit` checks it from the API)."""
    from .. import limits

    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer in [1, {limits.MAX_CUTOFF_POLES}] (poles of a wave pair on an acoustic "
                                         f"cut-on; 1: the floor off), got {text!r}") from None


class _Parser(argparse.ArgumentParser):
    """argparse's parser with its errors as one line, like every other error of the command.

    argparse prints the whole usage block before ``prog: error: ...`` (up to 11 lines for
    ``montecarlo``); here a mistaken command line (a missing positional, an option's value of
    the wrong type, an unknown choice) is the one line ``cascade-sim: error: COMMAND: ...``
    naming where the options are listed, exit 2.  The sub-command parsers are of this class
    too (``add_subparsers`` makes them of the parent's class)."""

    def error(self, message: str):
        """Print ``message`` as one line on stderr and exit 2 (argparse's hook).

        Parameters
        ----------
        message : str
            argparse's description of the mistake.

        Returns
        -------
        NoReturn
            Raises SystemExit(2).
        """
        command = self.prog.removeprefix("cascade-sim").strip()
        where = f"{command}: " if command else ""
        self.exit(2, f"cascade-sim: error: {where}{message} ('{self.prog} --help' lists the options)\n")


def build_parser() -> argparse.ArgumentParser:
    """The ``cascade-sim`` argument parser, one sub-command per analysis.

    Parameters
    ----------
    (none)

    Returns
    -------
    argparse.ArgumentParser
    """
    p = _Parser(prog="cascade-sim", description=DESCRIPTION,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"cascade-sim {__version__}",
                   help="print the version and exit")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND",
                           help="one of the commands below; 'cascade-sim COMMAND --help' for its options")

    f = sub.add_parser("flutter", help="frequency-domain (or state-space) stability of a rotor model")
    f.add_argument("model", help="model file (TOML)")
    f.add_argument("--method", default="pk", choices=["tuned", "fixed-k", "vg", "pk", "g", "g2", "fit", "statespace"],
                   help="stability method (default pk)")
    g = f.add_mutually_exclusive_group()
    g.add_argument("--velocity", type=float, help="flow velocity U (m/s); default the model's")
    g.add_argument("--sweep-velocity", metavar="START:STOP:STEP", help="velocity sweep (m/s) for the flutter point")
    f.add_argument("--coordinates", default="blade", choices=["blade", "travelling", "standing", "modal"],
                   help="formulation of the fixed-k problem (eq.18, 13, 26, 30)")
    f.add_argument("--fit-method", default="auto", choices=["auto", "poles", "roger", "roger-opt", "seed", "minimum-state"],
                   help="rational fit for --method statespace (default auto: roger-opt when its motion "
                        "fit is within 5× the tolerance, 5 %% at the default 1 %%; complex poles per "
                        "travelling wave otherwise)")
    f.add_argument("--lags", type=int, default=4, help="lag states per fit for --method statespace")
    f.add_argument("--json", metavar="FILE", help="write the results as JSON (strict: null for no value)")
    f.add_argument("--plot", metavar="DIR", help="write PNG plots into this folder")
    f.add_argument("--quiet", action="store_true", help="print nothing but errors")

    ft = sub.add_parser("fit", help="rational function approximation of a model's aerodynamics")
    ft.add_argument("model", help="model file (TOML)")
    ft.add_argument("--method", default="auto", choices=["auto", "poles", "roger", "roger-opt", "seed", "minimum-state"],
                    help="fitting method (default auto: roger-opt when its motion fit is within 5×--tol, "
                         "otherwise poles: complex poles per travelling wave, docs/compressible.md)")
    ft.add_argument("--tol", type=float, default=None,
                    help="relative accuracy per wave of auto/poles fits (default 0.01: 1 %% of each "
                         "coefficient's max |Q| over k); the fewest poles meeting 0.9 of it at the fitted "
                         "k are used, so that the model meets it between them too")
    ft.add_argument("--cutoff-poles", type=_pole_count, default=None, metavar="N",
                    help="the auto/poles fit's cut-off floor: at least N poles (1-64, default 30; 1: off) "
                         "for a wave pair one of whose blade modes sits on its acoustic cut-on at the "
                         "model's flow (docs/compressible.md)")
    ft.add_argument("--lags", type=int, default=4, help="lag roots (lag states for minimum-state), 1-24; default 4")
    ft.add_argument("--k-max", type=float, default=None,
                    help="upper end of the k grid, at least 1.25·k_R·Ω_max (default max(2, 3·k_R·Ω_max); at most a table's highest k)")
    ft.add_argument("--steady", default="auto", choices=["auto", "extrapolate", "free"],
                    help="k = 0 value of data without one: the fit's continuation with zero steady "
                         "plunge force (auto), a quadratic trend of the lowest points (extrapolate), "
                         "or A0 free (free)")
    ft.add_argument("--noise", type=float, default=None, metavar="SIGMA",
                    help="relative noise level of the data (e.g. 0.01): weights and residual check")
    ft.add_argument("--plot", metavar="DIR", help="write plots of fit against data into this folder")
    ft.add_argument("--json", metavar="FILE", help="write the fit errors and roots as JSON")
    ft.add_argument("--quiet", action="store_true", help="print nothing but errors")

    a = sub.add_parser("aero", help="tabulate a model's unsteady aerodynamic coefficients")
    a.add_argument("model", help="model file (TOML)")
    a.add_argument("--out", required=True, help="table file to write (.csv or .json)")
    a.add_argument("--k", metavar="LIST|START:STOP:N", help="reduced frequencies (default 0.02:2:40)")
    a.add_argument("--plot", metavar="DIR", help="write plots of the coefficients into this folder")
    a.add_argument("--quiet", action="store_true", help="print nothing but errors")

    r = sub.add_parser("run", help="run a scenario (transient): results, plots, summary")
    r.add_argument("scenario", help="scenario file (TOML)")
    r.add_argument("--out", default="out", help="output folder (default out/); the summary JSON, written "
                   "last, lists the run's files")
    r.add_argument("--quiet", action="store_true", help="print nothing but errors")

    mt = sub.add_parser("mistune", help="mistuning that buys a stability margin (optimal or alternate)")
    mt.add_argument("model", help="model file (TOML)")
    mt.add_argument("--target-damping", type=float, required=True,
                    help="ζ̄, the margin every mode must have (a damping ratio, -1 < ζ̄ < 1; negative: only reduce an instability)")
    mt.add_argument("--pattern", default="optimal", choices=["optimal", "alternate"],
                    help="mistuning pattern to design (default optimal)")
    mt.add_argument("--kind", default="mass", choices=["mass", "stiffness", "both"],
                    help="what the pattern mistunes (default mass)")
    mt.add_argument("--sided", default="two", choices=["two", "one"],
                    help="± deviations (two) or added mass/stiffness only (one: the seed's Fig. 14 reading)")
    mt.add_argument("--starts", type=int, default=8, help="optimisation starts")
    mt.add_argument("--seed", type=int, default=0, help="random seed of the starts and the scatter")
    mt.add_argument("--cost-curve", metavar="Z,Z,...", type=argparse_list("--cost-curve"),
                    help="also the cost curve ψ(ζ̄) for N = 12, 13, 14 (Fig. 11)")
    mt.add_argument("--scatter-rms", type=float, help="also the degradation under this RMS scatter (eq.92)")
    mt.add_argument("--pk-correct", action="store_true", help="raise the fixed-k target until p-k confirms ζ̄")
    mt.add_argument("--plot", metavar="DIR", help="write PNG plots into this folder")
    mt.add_argument("--json", metavar="FILE", help="write the results as JSON")
    mt.add_argument("--quiet", action="store_true", help="print nothing but errors")

    mc = sub.add_parser("montecarlo", help="manufacturing scatter: margin and forced-response statistics")
    mc.add_argument("model", help="model file (TOML)")
    mc.add_argument("--rms", type=float, required=True, help="RMS of the scatter (fraction)")
    mc.add_argument("--samples", type=_whole_number, required=True, help="number of samples (1e5 allowed)")
    mc.add_argument("--pattern", default="model",
                    choices=["model", "tuned", "alternate", "optimal", "random", "measured"],
                    help="nominal pattern the scatter is added to (default: the model's)")
    mc.add_argument("--kind", default="mass", choices=["mass", "stiffness"], help="what the scatter acts on")
    mc.add_argument("--amplitude", type=float, help="amplitude of an alternate pattern")
    mc.add_argument("--target-damping", type=float, help="ζ̄ for an optimal pattern (-1 < ζ̄ < 1)")
    mc.add_argument("--measured", metavar="FILE", help="file of measured blade frequencies (pattern measured)")
    mc.add_argument("--scheduler", metavar="ADDRESS", help="a dask scheduler; default a LocalCluster")
    mc.add_argument("--serial", action="store_true", help="do not use dask")
    mc.add_argument("--engine-order", type=int, default=1, help="engine order of the forced response")
    mc.add_argument("--seed", type=int, default=0, help="random seed (same numbers serial or on Dask)")
    mc.add_argument("--force", action="store_true",
                    help="run even when the estimated time (> 1 h) or memory (> 2 GiB) is over the limit")
    mc.add_argument("--plot", metavar="DIR", help="write PNG plots into this folder")
    mc.add_argument("--json", metavar="FILE", help="write the statistics as JSON")
    mc.add_argument("--quiet", action="store_true", help="print nothing but errors")

    fx = sub.add_parser("export-fmu", help="export a rotor model as an FMU (FMI 2.0 or 3.0, CS and ME)")
    fx.add_argument("model", help="model file (TOML)")
    fx.add_argument("-o", "--out", required=True, metavar="ROTOR.fmu",
                    help="the FMU to write (a folder: FOLDER/<model name>.fmu)")
    fx.add_argument("--fmi", default="2.0", choices=["2.0", "3.0"], help="FMI version (default 2.0)")
    fx.add_argument("--step", type=float, help="the FMU's fixed internal step (s); default from the fastest mode")
    fx.add_argument("--fit-method", default="auto", choices=["auto", "poles", "roger", "roger-opt", "seed", "minimum-state"],
                    help="rational fit of the aerodynamics (default auto, see cascade-sim fit)")
    fx.add_argument("--lags", type=int, default=4, help="lag roots of the fit, 1-24 (default 4)")
    fx.add_argument("--crosscheck", action="store_true", help="also write the FMI cross-check files")
    fx.add_argument("--quiet", action="store_true", help="print nothing but errors")

    cs = sub.add_parser("cosim", help="run a rub scenario with the rotor as an FMU (fmpy) and the contact in the master")
    cs.add_argument("scenario", help="scenario file (TOML) with a rub")
    cs.add_argument("--fmu", required=True, help="the rotor FMU (from export-fmu)")
    cs.add_argument("--comm-step", type=float, help="communication step (s); default the scenario's time step")
    cs.add_argument("--out", default="out", help="output folder (default out/)")
    cs.add_argument("--quiet", action="store_true", help="print nothing but errors")

    cb = sub.add_parser("campbell", help="Campbell diagram: blade frequencies against speed, engine-order crossings")
    cb.add_argument("model", help="model file (TOML) with its [speed] table (Southwell coefficients, operating line)")
    cb.add_argument("--speeds", metavar="START:STOP:STEP", help="rotor speeds (rpm); default 0..1.2× the operating line")
    cb.add_argument("--engine-orders", type=argparse_list("--engine-orders"), metavar="E1,E2,...", help="engine orders (default 1..8)")
    cb.add_argument("--margin", action="store_true", help="also the p-k flutter margin along the operating line")
    cb.add_argument("--assembly", action="store_true",
                    help="the coupled assembly's diagram: frequencies per nodal diameter, crossings with their ND "
                         "(and the ZZENF diagram at the top speed)")
    cb.add_argument("--json", metavar="FILE", help="write the diagram, crossings (and margin) as JSON")
    cb.add_argument("--plot", metavar="DIR", help="write the Campbell diagram PNG here")
    cb.add_argument("--quiet", action="store_true", help="print nothing")

    _register_assembly(sub)  # modes, response (bladed disks)
    _register_map(sub)  # map (flutter map over the operating range, issue 25)
    _register_verify(sub)  # verify (the verification report)

    d = sub.add_parser("demo", help="the main job on the default model, results and plots in --out")
    d.add_argument("model", nargs="?", default=str(Path("models") / "fan14.toml"),
                   help="model file (TOML); default models/fan14.toml")
    d.add_argument("--out", default="out", help="output folder (default out/)")
    d.add_argument("--scenarios", nargs="*", default=(), metavar="SCENARIO.toml",
                   help="scenario files to run after the flutter analysis")
    d.add_argument("--quiet", action="store_true", help="print nothing but errors")
    return p


#: (command, attribute, option) of the output files and folders checked before any work
_OUTPUT_FILES = (("flutter", "json", "--json"), ("fit", "json", "--json"), ("aero", "out", "--out"),
                 ("mistune", "json", "--json"), ("montecarlo", "json", "--json"), ("export-fmu", "out", "--out"),
                 ("modes", "json", "--json"), ("response", "json", "--json"), ("campbell", "json", "--json"))
_OUTPUT_DIRS = (("flutter", "plot", "--plot"), ("fit", "plot", "--plot"), ("aero", "plot", "--plot"),
                ("run", "out", "--out"), ("mistune", "plot", "--plot"), ("montecarlo", "plot", "--plot"),
                ("cosim", "out", "--out"), ("demo", "out", "--out"), ("modes", "plot", "--plot"),
                ("response", "plot", "--plot"), ("verify", "out", "--out"), ("campbell", "plot", "--plot"))


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse output paths that cannot be written (a folder where a file is needed, a file
    where a folder is needed, a missing permission) before any work is done.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    None

    Raises
    ------
    OptionError
    """
    for cmd, attr, opt in _OUTPUT_FILES:
        if args.command == cmd and getattr(args, attr, None):
            if cmd == "export-fmu" and Path(args.out).is_dir():
                continue  # export-fmu -o DIR writes DIR/<model name>.fmu
            check_output_file(getattr(args, attr), opt)
    if args.command == "aero":   # the extension picks the format: refuse one that is neither
        check_suffix(args.out, "--out", TABLE_SUFFIXES, "the table's format")
    for cmd, attr, opt in _OUTPUT_DIRS:
        if args.command == cmd and getattr(args, attr, None):
            check_output_dir(getattr(args, attr), opt)
    if getattr(args, "lags", None) is not None:
        from ..api.core import check_lags

        check_lags(args.lags)


def _remove_partials(args: argparse.Namespace, since: float) -> None:
    """After an interrupted or failed command: remove the temporaries its writers leave when
    stopped mid-write (``*.tmp.png`` of the plots, ``*.fmu.part`` of an FMU), those created
    since the command started only.  (``run`` stages its files and removes the stage itself.)"""
    candidates = []
    if getattr(args, "plot", None):
        candidates += Path(args.plot).glob("*.tmp.png")
    if args.command == "export-fmu":
        out = Path(args.out)
        candidates += out.glob("*.fmu.part") if out.is_dir() else [out.with_name(out.name + ".part")]
    for p in candidates:
        try:
            if p.is_file() and p.stat().st_mtime >= since - 1.0:
                p.unlink()
        except OSError:
            pass


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings as one line of the command, ``cascade-sim: warning: ...`` (no source location)."""
    print(f"cascade-sim: warning: {message}", file=sys.stderr if file is None else file)


def main(argv: Sequence[str] | None = None) -> int:
    """The ``cascade-sim`` command.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0, 2 (bad input), 130 (interrupted).
    """
    import warnings

    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        return _main(argv)


def _main(argv: Sequence[str] | None = None) -> int:
    import time

    args = build_parser().parse_args(argv)
    status = 0
    started = time.time()
    try:
        check_outputs(args)
        if args.command == "flutter":
            run_flutter(args.model, args.method, args.velocity, args.sweep_velocity, args.coordinates,
                        args.json, args.plot, args.quiet,
                        fit_options={"method": args.fit_method, "lags": args.lags})
        elif args.command == "fit":
            run_fit(args.model, args.method, args.lags, args.k_max, args.plot, args.json, args.quiet,
                    steady=args.steady, noise=args.noise, tol=args.tol, cutoff_poles=args.cutoff_poles)
        elif args.command == "aero":
            run_aero(args.model, args.out, args.k, args.plot, args.quiet)
        elif args.command == "run":
            ran = run_scenario(args.scenario, args.out, args.quiet)
            if ran.get("stopped"):  # left the linear range (cascade_sim.timedomain.watch): not a Ctrl-C
                print("cascade-sim: stopped outside the linear model (partial results written, flagged "
                      "'interrupted')", file=sys.stderr)
                status = 3
            elif ran["interrupted"]:
                print("cascade-sim: interrupted (partial results written, flagged 'interrupted')",
                      file=sys.stderr)
                status = 130
        elif args.command == "mistune":
            curve = args.cost_curve
            run_mistune(args.model, args.target_damping, args.pattern, args.kind, args.starts, args.seed,
                        plot_dir=args.plot, json_path=args.json, quiet=args.quiet, cost_curve_targets=curve,
                        scatter_rms=args.scatter_rms, pk_correct=args.pk_correct, sided=args.sided)
        elif args.command == "montecarlo":
            run_montecarlo(args.model, args.rms, args.samples, args.pattern, args.kind,
                           target_damping=args.target_damping, amplitude=args.amplitude, seed=args.seed,
                           scheduler=args.scheduler, parallel=not args.serial, engine_order=args.engine_order,
                           plot_dir=args.plot, json_path=args.json, quiet=args.quiet,
                           measured_file=args.measured, force=args.force)
        elif args.command == "export-fmu":
            from ..api.run import export_fmu

            export_fmu(args.model, args.out, fmi=args.fmi, step=args.step, method=args.fit_method,
                       lags=args.lags, crosscheck=args.crosscheck, verbose=not args.quiet)
        elif args.command == "cosim":
            from ..timedomain.cosim import run_cosim

            run_cosim(args.scenario, args.fmu, comm_step=args.comm_step, out_dir=args.out, quiet=args.quiet)
        elif args.command == "campbell":
            from .. import limits

            speeds = (parse_range(args.speeds, "--speeds", unit="rpm", what="rotor speeds", allow_zero=True,
                                  max_points=limits.MAX_SPEEDS)
                      if args.speeds else None)
            run_campbell(args.model, speeds, args.engine_orders, args.json, args.plot, args.quiet, margin=args.margin,
                         assembly=args.assembly)
        elif getattr(args, "run_assembly", None):
            args.run_assembly(args)
        elif getattr(args, "run_verify", None):
            status = args.run_verify(args)
        elif args.command == "demo":
            run_demo(args.model, args.out, args.quiet, args.scenarios)
    except CascadeSimError as exc:
        _remove_partials(args, started)
        print(f"cascade-sim: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        _remove_partials(args, started)
        print("cascade-sim: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of our output went away (`cascade-sim ... | head`): not an error of ours;
        # point stdout at devnull so that the interpreter's final flush does not raise again
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
