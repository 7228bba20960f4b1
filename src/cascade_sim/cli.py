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
import math
import sys
from pathlib import Path
from typing import Sequence

import numpy as np

from . import __version__
from . import limits
from .errors import AeroError, AnalysisError, CascadeSimError, OptionError
from .io_utils import ResultFolder, check_output_dir, check_output_file, printer, progress_bar, write_json

DESCRIPTION = """cascade-sim: time-domain aeroelastic simulation of tuned and mistuned rotors.

Errors in the input are printed as one line naming the file and the key (or the
option), and the command exits with status 2; an interrupted command exits 130."""


# ---------------------------------------------------------------------------- helpers
def mode_table(result) -> str:
    """A readable table of modes sorted by frequency."""
    idx = np.argsort(result.frequency_hz)
    lines = [f"{'mode':>4}  {'freq (Hz)':>12}  {'damping ζ':>12}  {'Re s':>12}  {'Im s':>12}"]
    least = result.least_stable
    for j, i in enumerate(idx):
        s = result.s[i]
        mark = "  <- least stable" if i == least else ""
        lines.append(f"{j:4d}  {result.frequency_hz[i]:12.6g}  {result.damping_ratio[i]:12.5g}  "
                     f"{s.real:12.5g}  {s.imag:12.6g}{mark}")
    c = result.centroid
    lines.append(f"centroid ⟨s⟩ = {c.real:.6g} {c.imag:+.6g}j   margin min ζ = {result.margin:.6g}")
    return "\n".join(lines)


# ---------------------------------------------------------------------------- flutter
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


def run_flutter(model_path: str, method: str = "pk", velocity: float | None = None,
                sweep_velocity: str | None = None, coordinates: str = "blade",
                json_path: str | None = None, plot_dir: str | None = None, quiet: bool = False,
                fit_options: dict | None = None) -> dict:
    """Flutter analysis of a model file; prints a table and returns the JSON dict."""
    from . import flutter as fl
    from .aero import make_source
    from .config import load_model
    from .rotor import Rotor

    model = load_model(model_path)
    if velocity is not None:
        limits.check_velocity(velocity, model, "--velocity: ")
        model = model.with_flow(velocity=velocity)
    if sweep_velocity is not None:
        check_sweep(sweep_velocity, model)
    if method == "tuned" and not model.is_tuned:
        raise OptionError(f"--method: 'tuned' needs a tuned rotor, but {model_path} has [mistuning]; "
                          "use fixed-k, pk or fit")
    rotor = Rotor.from_model(model)
    source = make_source(model)
    say = printer(quiet)
    say(f"{model.name}: N = {rotor.n_blades}, DOFs {list(rotor.dofs)}, μ = {rotor.mass_ratio:.5g}, "
        f"ω_R = {rotor.omega_ref / (2 * np.pi):.5g} Hz, aero = {model.aero.model}, method = {method}")
    plots: list[Path] = []
    evaluate = None
    if method == "statespace":
        from .statespace import statespace_evaluator

        opts = dict(fit_options or {})
        if sweep_velocity is not None and "k_max" not in opts and math.isinf(source.k_range()[1]):
            # the fit must cover the reduced frequencies of the lowest velocity of the sweep
            u_min = fl.parse_range(sweep_velocity)[0]
            om = rotor.max_frequency()
            opts["k_max"] = max(2.0, 3.0 * om * rotor.omega_ref * rotor.semi_chord / u_min)
        evaluate = statespace_evaluator(model, source, method=opts.pop("method", "roger-opt"),
                                        lags=opts.pop("lags", 4), **opts)
        say(f"state-space model: {evaluate.fit.summary()}")
    if method == "vg":
        if sweep_velocity is not None:
            U = fl.parse_range(sweep_velocity)
            lo, hi = U[0], U[-1]
        else:
            lo, hi = 0.3 * rotor.velocity, 3.0 * rotor.velocity
        res = fl.vg(rotor, source, _vg_k_grid(rotor, lo, hi, source))
        out = res.to_dict()
        out["velocity"] = rotor.velocity if sweep_velocity is None else None
        if res.flutter_velocity is not None:
            say(f"k method neutral point: U = {res.flutter_velocity:.8g} m/s, f = {res.flutter_frequency_hz:.6g} Hz, "
                f"k = {res.flutter_k:.6g}")
        else:
            say("k method: no neutral point on the k grid")
        at = fl.vg_at_velocity(res, res.flutter_velocity or rotor.velocity)
        if at is not None:
            out["modes"] = at.to_dict()["modes"]
            out["centroid"] = at.to_dict()["centroid"]
        if plot_dir:
            from .plots import vg_plots

            plots += vg_plots(res, Path(plot_dir))
    elif sweep_velocity is not None:
        U = fl.parse_range(sweep_velocity)
        sw = fl.sweep(rotor, source, U, method, evaluate=evaluate,
                      progress=progress_bar("sweep", quiet))
        out = sw.to_dict()
        if sw.flutter_velocity is not None:
            if getattr(sw, "instability", None) == "divergence":
                say(f"static divergence: U = {sw.flutter_velocity:.8g} m/s (a real root, 0 Hz)")
            else:
                say(f"flutter: U = {sw.flutter_velocity:.8g} m/s, f = {sw.flutter_frequency_hz:.6g} Hz")
            say(mode_table(sw.flutter_result))
        elif sw.unstable_at_start:
            say(f"unstable already at the start of the sweep, U = {U[0]:g} m/s (least damping ratio "
                f"{sw.results[0].margin:.5g}): the flutter speed is below it; start the sweep lower")
            say(mode_table(sw.results[0]))
        else:
            say(f"no flutter between {U[0]:g} and {U[-1]:g} m/s; least damping ratio {sw.damping_ratio.min():.5g}")
            say(mode_table(sw.results[-1]))
        if plot_dir:
            from .plots import sweep_plots

            plots += sweep_plots(sw, Path(plot_dir), stem=f"{model.name}_{method}")
    else:
        res = evaluate(rotor) if evaluate else fl.analyse(rotor, source, method, coordinates=coordinates)
        out = res.to_dict()
        out["flutter_velocity"] = None
        out["flutter_frequency_hz"] = None
        say(f"U = {rotor.velocity:g} m/s, k_R = {rotor.k_ref:.5g}")
        say(mode_table(res))
        if plot_dir:
            from .plots import s_plane

            plots.append(s_plane(res, Path(plot_dir) / f"{model.name}_{method}_s_plane.png"))
    out["method"] = method
    out["model"] = str(model_path)
    if json_path:
        write_json(Path(json_path), out)
        say(f"wrote {json_path}")
    for p in plots:
        say(f"wrote {p}")
    return out


def check_sweep(text: str, model) -> None:
    """``--sweep-velocity START:STOP:STEP``: the number of velocities (at most
    :data:`~cascade_sim.limits.MAX_SWEEP_POINTS`) and the lowest one (the blades' reduced
    frequency must stay in range) are checked before anything is computed."""
    try:
        a, b, c = (float(x) for x in text.split(":"))
    except ValueError:
        raise OptionError(f"--sweep-velocity: expected START:STOP:STEP (m/s), got {text!r}") from None
    if not all(np.isfinite([a, b, c])) or not (c > 0 and b > a > 0):
        raise OptionError(f"--sweep-velocity: expected finite 0 < START < STOP and STEP > 0, got {text!r}")
    n = (b - a) / c + 1
    if n > limits.MAX_SWEEP_POINTS:
        raise OptionError(f"--sweep-velocity: {n:.4g} velocities, more than the limit of "
                          f"{limits.MAX_SWEEP_POINTS}; use a larger STEP (at least {(b - a) / (limits.MAX_SWEEP_POINTS - 1):.4g})")
    limits.check_velocity(a, model, "--sweep-velocity: START ")
    limits.check_velocity(b, model, "--sweep-velocity: STOP ")


def run_fit(model_path: str, method: str = "roger-opt", lags: int = 4, k_max: float | None = None,
            plot_dir: str | None = None, json_path: str | None = None, quiet: bool = False,
            steady: str = "auto", noise: float | None = None) -> dict:
    """Rational fit of a model's aerodynamics: what it was fitted on, the error table, the
    state count, plots of fit vs data."""
    from .aero import make_source
    from .config import load_model
    from .rotor import Rotor
    from .statespace import fit_rotor_aero, rotor_aero_data

    say = printer(quiet)
    model = load_model(model_path)
    if k_max is not None:
        try:
            limits.check_fit_k_max(k_max, model, str(model_path), "fit.k_max")
        except CascadeSimError as exc:
            raise OptionError(f"--k-max: {str(exc).split('] ', 1)[-1]}") from None
    rotor = Rotor.from_model(model)
    source = make_source(model)
    rf = fit_rotor_aero(rotor, source, method=method, lags=lags, k_max=k_max, steady=steady, noise=noise)
    rep = rf.report()
    sym = {"bending": "h", "torsion": "α"}
    if rotor.blade.kind == "section":
        rows = ["h", "α"]
    else:  # a spanwise blade: rows and columns are its modes
        rows = [f"{p + 1}," for p in range(rotor.n_dof)]
    cols = [sym.get(d, d[4:]) for d in rotor.dofs]
    say(f"{model.name}: {rotor.n_blades} blades, DOFs {list(rotor.dofs)}, method {method}, {lags} lags")
    steady_text = {"source": "from the source", "table": "the table's k = 0 row",
                   "keys": "the [aero] steady keys", "free": "left to the fit (A0 free)",
                   "continued": "the fit's continuation of the data, zero steady plunge force",
                   "extrapolated": "extrapolated (quadratic trend of the lowest 4 points of each L_r)"}
    for part in ("motion", "gust"):
        r = rep[part]
        say(f"{part:8s} data k ∈ [{r['k_data'][0]:.4g}, {r['k_data'][1]:.4g}]; k = 0: "
            f"{steady_text[r['steady']]}; model k = 0 vs trend of the lowest points: "
            f"{r['steady_vs_trend']:.2e} (of max |Q|)")
    f_valid = rf.valid_frequency(rotor.velocity, rotor.semi_chord) / (2 * np.pi)
    say(f"valid up to k = {rf.k_max:.4g}: {f_valid:.6g} Hz at U = {rotor.velocity:g} m/s "
        f"(highest blade frequency {rotor.max_frequency() * rotor.omega_ref / (2 * np.pi):.6g} Hz)")
    say(f"{'fit':8s} {'coefficient':12s} {'rms error':>11s} {'max error':>11s}   (normalised by max |k²A| over k)")
    out = {"model": str(model_path), "method": method, "lags": lags, "fits": {},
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
    if plot_dir:
        from .plots import fit_plots

        lo, hi = source.k_range()
        for part, f, cnames, g in (("motion", rf.motion, cols, rf.motion_grid), ("gust", rf.gust, ["w"], rf.gust_grid)):
            kmax = float(f.k.max())
            kd = np.linspace(max(lo, 0.0), min(hi, kmax), 300)
            data = rotor_aero_data(rotor, source, kd)
            data = data[..., :rotor.n_dof] if part == "motion" else data[..., rotor.n_dof:]
            labels = [f"Q_{r}{c}" for r in rows for c in cnames]
            for p in fit_plots(f, kd, data, Path(plot_dir), labels, stem=f"{model.name}_fit_{part}",
                               k_model=np.linspace(0.0, kmax, 300), k_data=g.k_data):
                say(f"wrote {p}")
    if json_path:
        write_json(Path(json_path), out)
        say(f"wrote {json_path}")
    return out


def parse_k(text: str | None) -> np.ndarray:
    """``--k``: a comma list (``0.1,0.2``) or ``START:STOP:N`` (N points, inclusive)."""
    if text is None:
        return np.linspace(0.02, 2.0, 40)
    try:
        if ":" in text:
            a, b, n = text.split(":")
            k = np.linspace(float(a), float(b), int(n))
        else:
            k = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise AeroError(f"--k: expected a list 0.1,0.2,... or START:STOP:N, got {text!r}") from None
    if k.size == 0 or np.any(~np.isfinite(k)) or np.any(k <= 0) or np.any(np.diff(k) <= 0):
        raise AeroError(f"--k: reduced frequencies must be finite, > 0 and increasing, got {text!r}")
    return k


def run_aero(model_path: str, out: str, k_text: str | None = None, plot_dir: str | None = None,
             quiet: bool = False) -> Path:
    """Tabulate a model's aerodynamic operator at the rotor's β_n and a k grid (CSV or JSON)."""
    from .aero import make_source
    from .aero.table import AeroTable
    from .config import load_model
    from .transforms import interblade_phases

    say = printer(quiet)
    model = load_model(model_path)
    source = make_source(model)
    beta = interblade_phases(model.blades)
    k = parse_k(k_text)
    if hasattr(source, "k2q"):  # a spanwise blade: its generalised coefficients as a 3-D modal table (eq.55)
        from .aero.modal_table import ModalTable
        from .rotor import Rotor

        rotor = Rotor.from_model(model)
        table = ModalTable.from_source(source, np.rad2deg(beta), k, rotor.semi_chord, rotor.blade.span)
        path = Path(out)
        if path.suffix == ".json":
            raise AeroError(f"{path}: a modal table is written as CSV (expected a .csv path)")
        path.parent.mkdir(parents=True, exist_ok=True)
        table.to_csv(path, description=f"{model.name}: {model.aero.model} by strip theory")
        say(f"wrote {path}: modal table, {rotor.n_dof} modes, {beta.size} interblade phases × {k.size} "
            f"reduced frequencies (k = ω b_R/U_R, b_R = {rotor.semi_chord:g} m, L_R = {rotor.blade.span:g} m)")
        return path
    table = AeroTable.from_source(source, beta, k, description=f"{model.name}: {model.aero.model}")
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    (table.to_json if path.suffix == ".json" else table.to_csv)(path)
    say(f"wrote {path}: {beta.size} interblade phases × {k.size} reduced frequencies, "
        f"elastic axis a = {model.blade.elastic_axis:g}, gust reference {source.gust_reference}")
    res_beta = None
    if hasattr(source, "near_resonance"):       # compressible cascade: mark the acoustic resonances
        near = source.near_resonance(beta, k)
        if np.any(near):
            pts = ", ".join(f"(β = {np.degrees(beta[i]):.4g}°, k = {k[j]:.4g})" for i, j in np.argwhere(near)[:10])
            say(f"{int(near.sum())} table points lie near an acoustic resonance (mode at cut-off): {pts}")
    if plot_dir:
        from .plots import aero_plots

        ell = source.ell(beta, k)
        ki = int(np.argmin(np.abs(k - _k_ref(model))))
        if hasattr(source, "resonance_beta"):
            res_beta = source.resonance_beta(float(k[ki]))
        for p in aero_plots(beta, k, ell, Path(plot_dir), stem=f"{model.name}_aero", k_index=ki,
                            resonance_beta=res_beta):
            say(f"wrote {p}")
    return path


def _k_ref(model) -> float:
    from .rotor import Rotor

    return Rotor.from_model(model).k_ref


def run_scenario(path: str, out_dir: str = "out", quiet: bool = False) -> dict:
    """Run a scenario file: results (CSV, optional NPZ/NetCDF), plots and a summary table.

    The files are published as one set (:class:`~cascade_sim.io_utils.ResultFolder`): the
    ``<stem>_summary.json`` is written last and names every file with its SHA-256.  A rub
    run interrupted by Ctrl-C publishes its partial results, flagged ``interrupted``.
    """
    from .rotor import Rotor
    from .scenario import load_scenario
    from .simulation import simulate, summary

    say = printer(quiet)
    scen = load_scenario(path)
    out = check_output_dir(out_dir, "--out")
    rotor = Rotor.from_model(scen.model)
    say(f"{scen.name}: model {scen.model.name} ({rotor.n_blades} blades, {list(rotor.dofs)}), "
        f"{scen.duration:g} s at Δt = {scen.time_step:g} s, disturbances: "
        f"{', '.join(d.kind for d in scen.disturbances) or 'none'}")
    res = simulate(scen, quiet=quiet)
    say(f"  {res.info.get('fit', '')}")
    clamped = res.info.get("mode") == "prescribed"
    keep = res.select(scen.output["signals"]) if not clamped else res
    stem = scen.output["file"]
    with ResultFolder(out, f"{stem}_summary.json") as folder:
        keep.to_csv(folder.path(f"{stem}.csv"))
        if "npz" in scen.output["format"]:
            keep.to_npz(folder.path(f"{stem}.npz"))
        if "netcdf" in scen.output["format"]:
            import importlib.util

            if importlib.util.find_spec("xarray") is None:
                say("  netcdf output needs xarray (pip install xarray); skipped")
            else:
                _to_netcdf(keep, folder.path(f"{stem}.nc"))
        result = {"scenario": str(path), "interrupted": res.interrupted, "events": res.events[:1000],
                  "n_events": len(res.events)}
        if clamped:
            rows = [{"signal": n, "peak": float(np.max(np.abs(y))), "final": float(y[-1])}
                    for n, y in zip(res.output_labels, res.outputs)]
            say(f"  {'signal':12s} {'peak':>12s} {'final':>12s}")
            for r in rows:
                say(f"  {r['signal']:12s} {r['peak']:12.5g} {r['final']:12.5g}")
        else:
            rows = summary(res, rotor)
            keys = [k for k in rows[0] if k != "blade"]
            say("  blade " + " ".join(f"{k:>16s}" for k in keys))
            for r in rows:
                say(f"  {r['blade']:5d} " + " ".join(f"{r[k]:16.5g}" for k in keys))
            onsets = sum(1 for e in res.events if e.get("kind") == "contact onset")
            if onsets:
                say(f"  contact events: {onsets} onsets, {len(res.events) - onsets} releases/other")
        result["summary"] = rows
        if scen.output.get("plots", True) and not clamped:
            from .plots import transient_plots

            transient_plots(res, list(rotor.dofs), rotor.n_blades, folder.stage, stem, scen.output.get("blades"))
        files = folder.publish(result)
    result["files"] = [str(f) for f in files]
    for f in files + [out / f"{stem}_summary.json"]:
        say(f"  wrote {f}")
    if res.interrupted:
        say("  interrupted: the files hold what was computed")
    return result


def _to_netcdf(res, path: Path) -> Path:
    import xarray as xr

    ds = xr.Dataset({n.replace("[", "_").replace("]", ""): ("time", y) for n, y in zip(res.output_labels, res.outputs)},
                    coords={"time": res.time}, attrs={"interrupted": int(res.interrupted)})
    tmp = path.with_name("." + path.name + ".tmp")
    ds.to_netcdf(tmp)
    tmp.replace(path)
    return path


def run_demo(model_path: str, out_dir: str, quiet: bool = False, scenarios: Sequence[str] = ()) -> None:
    """The main job: the default model's eigenvalues (fixed-k) and p-k flutter sweep with plots,
    its aerodynamic table and rational fit, then every scenario given, all in ``out_dir``."""
    from .config import load_model

    say = printer(quiet)
    out = Path(out_dir)
    model = load_model(model_path)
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
def _float_list(text: str) -> list[float]:
    """argparse type: a comma list of finite numbers (argparse exits 2 on a bad one)."""
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas, got {text!r}") from None
    if not vals or not all(np.isfinite(vals)):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    return vals


def _whole_number(text: str) -> int:
    """argparse type: a whole number, also written as 1e6 (the range is checked by the command)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not np.isfinite(v) or v != int(v):
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}")
    return int(v)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="cascade-sim", description=DESCRIPTION,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"cascade-sim {__version__}",
                   help="print the version and exit")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND",
                           help="one of the commands below; 'cascade-sim COMMAND --help' for its options")

    f = sub.add_parser("flutter", help="frequency-domain (or state-space) stability of a rotor model")
    f.add_argument("model", help="model file (TOML)")
    f.add_argument("--method", default="pk", choices=["tuned", "fixed-k", "vg", "pk", "fit", "statespace"],
                   help="stability method (default pk)")
    g = f.add_mutually_exclusive_group()
    g.add_argument("--velocity", type=float, help="flow velocity U (m/s); default the model's")
    g.add_argument("--sweep-velocity", metavar="START:STOP:STEP", help="velocity sweep (m/s) for the flutter point")
    f.add_argument("--coordinates", default="blade", choices=["blade", "travelling", "standing", "modal"],
                   help="formulation of the fixed-k problem (eq.18, 13, 26, 30)")
    f.add_argument("--fit-method", default="roger-opt", choices=["roger", "roger-opt", "seed", "minimum-state"],
                   help="rational fit for --method statespace (default roger-opt)")
    f.add_argument("--lags", type=int, default=4, help="lag states per fit for --method statespace")
    f.add_argument("--json", metavar="FILE", help="write the results as JSON (strict: null for no value)")
    f.add_argument("--plot", metavar="DIR", help="write PNG plots into this folder")
    f.add_argument("--quiet", action="store_true", help="print nothing but errors")

    ft = sub.add_parser("fit", help="rational function approximation of a model's aerodynamics")
    ft.add_argument("model", help="model file (TOML)")
    ft.add_argument("--method", default="roger-opt", choices=["roger", "roger-opt", "seed", "minimum-state"],
                    help="fitting method (default roger-opt)")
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
    mt.add_argument("--target-damping", type=float, required=True, help="ζ̄, the margin every mode must have")
    mt.add_argument("--pattern", default="optimal", choices=["optimal", "alternate"],
                    help="mistuning pattern to design (default optimal)")
    mt.add_argument("--kind", default="mass", choices=["mass", "stiffness", "both"],
                    help="what the pattern mistunes (default mass)")
    mt.add_argument("--sided", default="two", choices=["two", "one"],
                    help="± deviations (two) or added mass/stiffness only (one: the seed's Fig. 14 reading)")
    mt.add_argument("--starts", type=int, default=8, help="optimisation starts")
    mt.add_argument("--seed", type=int, default=0, help="random seed of the starts and the scatter")
    mt.add_argument("--cost-curve", metavar="Z,Z,...", type=_float_list,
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
    mc.add_argument("--target-damping", type=float, help="ζ̄ for an optimal pattern")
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
    fx.add_argument("--fit-method", default="roger-opt", choices=["roger", "roger-opt", "seed", "minimum-state"],
                    help="rational fit of the aerodynamics (default roger-opt)")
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
    cb.add_argument("--engine-orders", type=_float_list, metavar="E1,E2,...", help="engine orders (default 1..8)")
    cb.add_argument("--margin", action="store_true", help="also the p-k flutter margin along the operating line")
    cb.add_argument("--json", metavar="FILE", help="write the diagram, crossings (and margin) as JSON")
    cb.add_argument("--plot", metavar="DIR", help="write the Campbell diagram PNG here")
    cb.add_argument("--quiet", action="store_true", help="print nothing")

    from .assembly_cli import register as _register_assembly
    _register_assembly(sub)  # modes, response (bladed disks)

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
                 ("mistune", "json", "--json"), ("montecarlo", "json", "--json"), ("export-fmu", "out", "--out"))
_OUTPUT_DIRS = (("flutter", "plot", "--plot"), ("fit", "plot", "--plot"), ("aero", "plot", "--plot"),
                ("run", "out", "--out"), ("mistune", "plot", "--plot"), ("montecarlo", "plot", "--plot"),
                ("cosim", "out", "--out"), ("demo", "out", "--out"))


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse output paths that cannot be written (a folder where a file is needed, a file
    where a folder is needed, a missing permission) before any work is done."""
    for cmd, attr, opt in _OUTPUT_FILES:
        if args.command == cmd and getattr(args, attr, None):
            if cmd == "export-fmu" and Path(args.out).is_dir():
                continue  # export-fmu -o DIR writes DIR/<model name>.fmu
            check_output_file(getattr(args, attr), opt)
    for cmd, attr, opt in _OUTPUT_DIRS:
        if args.command == cmd and getattr(args, attr, None):
            check_output_dir(getattr(args, attr), opt)
    lags = getattr(args, "lags", None)
    if lags is not None and not 1 <= lags <= 24:
        raise OptionError(f"--lags: {lags} is not in [1, 24] (lag roots of the fit)")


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


def main(argv: Sequence[str] | None = None) -> int:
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
                    steady=args.steady, noise=args.noise)
        elif args.command == "aero":
            run_aero(args.model, args.out, args.k, args.plot, args.quiet)
        elif args.command == "run":
            if run_scenario(args.scenario, args.out, args.quiet)["interrupted"]:
                print("cascade-sim: interrupted (partial results written, flagged 'interrupted')",
                      file=sys.stderr)
                status = 130
        elif args.command == "mistune":
            from .mistuning_cli import run_mistune

            curve = args.cost_curve
            run_mistune(args.model, args.target_damping, args.pattern, args.kind, args.starts, args.seed,
                        plot_dir=args.plot, json_path=args.json, quiet=args.quiet, cost_curve_targets=curve,
                        scatter_rms=args.scatter_rms, pk_correct=args.pk_correct, sided=args.sided)
        elif args.command == "montecarlo":
            from .mistuning_cli import run_montecarlo

            run_montecarlo(args.model, args.rms, args.samples, args.pattern, args.kind,
                           target_damping=args.target_damping, amplitude=args.amplitude, seed=args.seed,
                           scheduler=args.scheduler, parallel=not args.serial, engine_order=args.engine_order,
                           plot_dir=args.plot, json_path=args.json, quiet=args.quiet,
                           measured_file=args.measured, force=args.force)
        elif args.command == "export-fmu":
            from .fmu.rotor import run_export_fmu

            run_export_fmu(args.model, args.out, fmi=args.fmi, step=args.step, method=args.fit_method,
                           lags=args.lags, crosscheck=args.crosscheck, quiet=args.quiet)
        elif args.command == "cosim":
            from .cosim import run_cosim

            run_cosim(args.scenario, args.fmu, comm_step=args.comm_step, out_dir=args.out, quiet=args.quiet)
        elif args.command == "campbell":
            from .campbell_cli import parse_speeds, run_campbell

            speeds = parse_speeds(args.speeds) if args.speeds else None
            eos = None
            if args.engine_orders:
                if not all(float(e).is_integer() and e >= 1 for e in args.engine_orders):
                    raise AnalysisError(f"--engine-orders must be positive integers, got {args.engine_orders}")
                eos = [int(e) for e in args.engine_orders]
            run_campbell(args.model, speeds, eos, args.json, args.plot, args.quiet, margin=args.margin)
        elif getattr(args, "run_assembly", None):
            args.run_assembly(args)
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
