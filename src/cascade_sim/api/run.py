"""The Python API, continued (:mod:`cascade_sim.api`): the aerodynamic table, the time
simulation of a scenario, the FMU export and the Campbell diagram.

``cs.aero_table``, ``cs.simulate``, ``cs.export_fmu`` and ``cs.campbell``; the ``aero``,
``run``, ``export-fmu`` and ``campbell`` commands are thin layers over them.
"""

from __future__ import annotations

import math

from pathlib import Path
from typing import Sequence

import numpy as np

from .. import limits
from .core import Log, PathLike, Result, as_model, check_lags, load_scenario
from ..errors import AeroError, AnalysisError, ModelError, OptionError
from ..options import parse_list, parse_range
from ..aero import make_source
from ..aero.modal_table import ModalTable
from ..aero.table import AeroTable
from ..assembly.campbell import assembly_campbell, rotor_frequencies, sector_frequencies, zzenf_at
from ..fmu.crosscheck import write_crosscheck_files
from ..fmu.export import read_model_data
from ..io_utils import TABLE_SUFFIXES, ResultFolder, check_output_dir, check_suffix
from ..plots.assembly import campbell_figure, zzenf_diagram
from ..plots.disturbances import extra_plots
from ..plots.figures import aero_plots, campbell_plot, transient_plots
from ..rotor import Rotor
from ..stability import flutter as fl
from ..structure.modal_family import track
from ..structure.speed import OperatingLine, campbell as _campbell
from ..transforms import interblade_phases
from ..plots.indicial import indicial_figure

__all__ = ["aero_table", "simulate", "export_fmu", "campbell"]


# ---------------------------------------------------------------------------- aero table
def parse_k(text: str | None) -> np.ndarray:
    """Reduced frequencies from a comma list (``0.1,0.2``) or ``START:STOP:N`` (N points,
    inclusive); default 40 points from 0.02 to 2.

    Parameters
    ----------
    text : str or None

    Returns
    -------
    ndarray

    Raises
    ------
    OptionError
    """
    if text is None:
        return np.linspace(0.02, 2.0, 40)
    if ":" in text:   # refused before np.linspace allocates N values
        k = parse_range(text, "--k", what="reduced frequencies", count=True, max_points=limits.MAX_K_POINTS)
    else:
        k = np.array(parse_list(text, "--k", increasing=True))
    if np.any(k <= 0):
        raise OptionError(f"--k: reduced frequencies must be finite, > 0 and increasing, got {text!r}")
    return k


def aero_table(model, k: str | Sequence[float] | None = None, verbose: bool = False) -> Result:
    """Tabulate a model's aerodynamic operator at the rotor's interblade phases β_n and a k grid
    (``cascade-sim aero``): the table format of the README (a modal table, eq.55, for a
    spanwise blade).

    Parameters
    ----------
    model : path-like or Model
    k : str or sequence of float, optional
        Reduced frequencies: ``"START:STOP:N"``, ``"0.1,0.2"`` or values; default 0.02:2:40.
    verbose : bool

    Returns
    -------
    Result
        ``data``: ``kind`` (``"table"`` or ``"modal_table"``), ``beta_deg``, ``k``; ``.table``
        is the :class:`~cascade_sim.aero.table.AeroTable` (or ``ModalTable``); ``.save(path)``
        writes it (``.csv``, or ``.json`` for an AeroTable; another extension is an
        :class:`~cascade_sim.errors.OptionError` naming ``--out``) and returns the path.
    """
    say = Log(verbose)
    model, label = as_model(model)
    source = make_source(model)
    beta = interblade_phases(model.blades)
    if k is None or isinstance(k, str):
        k = parse_k(k)
    else:
        k = limits.check_array(k, "--k", 0.0, limits.MAX_FIT_K, max_size=limits.MAX_K_POINTS)
        if np.any(k <= 0) or np.any(np.diff(k) <= 0):
            raise OptionError(f"--k: reduced frequencies must be > 0 and increasing, got {k.tolist()[:10]}")
    rotor = Rotor.from_model(model)
    st = rotor.blade.stations
    try:
        limits.check_coefficient_grid(model.blades, k.size, rotor.n_dof, st.n_stations if hasattr(source, "k2q") else 1,
                                      "the table")
    except limits.SizeError as exc:
        raise OptionError(f"--k: {exc}") from None
    data = {"model": label, "beta_deg": np.rad2deg(beta), "k": k}
    if hasattr(source, "k2q"):  # a spanwise blade: its generalised coefficients as a 3-D modal table (eq.55)

        table = ModalTable.from_source(source, np.rad2deg(beta), k, rotor.semi_chord, rotor.blade.span)

        def save(path: PathLike) -> Path:
            path = Path(path)
            if check_suffix(path, "--out", TABLE_SUFFIXES, "the table's format") == ".json":
                raise AeroError(f"{path}: a modal table is written as CSV (expected a .csv path)")
            path.parent.mkdir(parents=True, exist_ok=True)
            table.to_csv(path, description=f"{model.name}: {model.aero.model} by strip theory")
            say(f"wrote {path}: modal table, {rotor.n_dof} modes, {beta.size} interblade phases × {k.size} "
                f"reduced frequencies (k = ω b_R/U_R, b_R = {rotor.semi_chord:g} m, L_R = {rotor.blade.span:g} m)")
            return path

        data["kind"] = "modal_table"
        return Result("aero", data, say.lines, None, table=table, save=save, source=source)
    table = AeroTable.from_source(source, beta, k, description=f"{model.name}: {model.aero.model}")
    data["kind"] = "table"
    notes = []
    if hasattr(source, "near_resonance"):       # compressible cascade: mark the acoustic resonances
        near = source.near_resonance(beta, k)
        if np.any(near):
            pts = ", ".join(f"(β = {np.degrees(beta[i]):.4g}°, k = {k[j]:.4g})" for i, j in np.argwhere(near)[:10])
            notes.append(f"{int(near.sum())} table points lie near an acoustic resonance (mode at cut-off): {pts}")

    def save(path: PathLike) -> Path:
        path = Path(path)
        suffix = check_suffix(path, "--out", TABLE_SUFFIXES, "the table's format")
        path.parent.mkdir(parents=True, exist_ok=True)
        (table.to_json if suffix == ".json" else table.to_csv)(path)
        say(f"wrote {path}: {beta.size} interblade phases × {k.size} reduced frequencies, "
            f"elastic axis a = {model.blade.elastic_axis:g}, gust reference {source.gust_reference}")
        for n in notes:
            say(n)
        return path

    def plotter(d: Path) -> list[Path]:
        ell = source.ell(beta, k)
        ki = int(np.argmin(np.abs(k - rotor.k_ref)))
        res_beta = source.resonance_beta(float(k[ki])) if hasattr(source, "resonance_beta") else None
        return aero_plots(beta, k, ell, d, stem=f"{model.name}_aero", k_index=ki, resonance_beta=res_beta)

    return Result("aero", data, say.lines, plotter, table=table, save=save, source=source)


# ---------------------------------------------------------------------------- simulate
def simulate(scenario, verbose: bool = False, states: bool = False) -> Result:
    """Run a scenario (``cascade-sim run``): the time march of the rotor under its disturbances.

    The augmented rotor model (structure + rational-fit aerodynamics, :func:`rotor_statespace`)
    marched exactly for linear runs and with the contact law of a rub
    (:func:`cascade_sim.timedomain.simulation.simulate`).

    Parameters
    ----------
    scenario : path-like or Scenario
    verbose : bool
        Print the report (and a progress bar on a terminal).
    states : bool
        Also keep the states (``.history.states``).

    Returns
    -------
    Result
        The command's summary JSON fields: ``scenario``, ``interrupted``, ``events`` (the
        first 1000), ``n_events`` and ``summary`` (per blade: peaks and growth rates; for a
        clamped run, per signal: peak and final value).  ``.history`` is the
        :class:`~cascade_sim.timedomain.march.Result` time history; ``.save(folder)`` writes the
        command's files (CSV, NPZ/NetCDF as asked, plots, the summary JSON last) and returns
        their paths; ``.plot(folder)`` writes the transient plots only.
    """
    from ..timedomain.scenario import Scenario
    from ..timedomain.simulation import simulate as _simulate
    from ..timedomain.simulation import summary

    say = Log(verbose)
    if isinstance(scenario, Scenario):
        scen, label = scenario, str(scenario.file)
    else:
        scen, label = load_scenario(scenario), str(scenario)
    if getattr(scen, "speed_profile", None) is not None:  # a run-up/run-down (cascade_sim.runup)
        from ..runup import run_up_scenario

        data, plotter, save, run, rotor = run_up_scenario(scen, label, say)
        return Result("run_up", data, say.lines, plotter, save=save, history=run, rotor=rotor, scenario=scen)
    rotor = Rotor.from_model(scen.model)
    say(f"{scen.name}: model {scen.model.name} ({rotor.n_blades} blades, {list(rotor.dofs)}), "
        f"{scen.duration:g} s at Δt = {scen.time_step:g} s, disturbances: "
        f"{', '.join(d.kind for d in scen.disturbances) or 'none'}")
    res = _simulate(scen, quiet=not verbose, **({"states": True} if states else {}))
    say(f"  {res.info.get('fit', '')}")
    clamped = res.info.get("mode") == "prescribed"
    data = {"scenario": label, "interrupted": res.interrupted, "events": res.events[:1000],
            "n_events": len(res.events)}
    st = res.info.get("stability")
    if st is not None:  # the operating point's eigenvalue check made before marching (cascade_sim.timedomain.watch)
        data["stability"] = {k: v for k, v in st.items() if k != "message"}
    if res.info.get("stopped"):
        data["stopped"] = res.info["stopped"]
        say(f"  incomplete: {res.info['stopped']}")
    if clamped:
        rows = [{"signal": n, "peak": float(np.max(np.abs(y))), "final": float(y[-1])}
                for n, y in zip(res.output_labels, res.outputs)]
        say(f"  {'signal':12s} {'peak':>12s} {'final':>12s}")
        for r in rows:
            say(f"  {r['signal']:12s} {r['peak']:12.5g} {r['final']:12.5g}")
    else:
        rows = [r for r in summary(res, rotor) if len(r) > 1]  # (a lost blade has no signals)
        keys = [k for k in rows[0] if k != "blade"]
        say("  blade " + " ".join(f"{k:>16s}" for k in keys))
        for r in rows:
            # a growth rate needs 3 peaks in the record's second half: "—" where there are fewer
            say(f"  {r['blade']:5d} " + " ".join(f"{r[k]:16.5g}" if math.isfinite(r[k]) else f"{'—':>16s}"
                                                 for k in keys))
        onsets = sum(1 for e in res.events if e.get("kind") == "contact onset")
        if onsets:
            say(f"  contact events: {onsets} onsets, {len(res.events) - onsets} releases/other")
    data["summary"] = rows
    _transient_report(res, data, say)
    keep = res.select(scen.output["signals"]) if not clamped else res
    stem = scen.output["file"]

    f_band = rotor.max_frequency() * rotor.omega_ref / (2 * math.pi)  # the spectra's structural band

    def plotter(d: Path) -> list[Path]:
        if clamped:
            return indicial_figure(res, scen, rotor, d, stem)

        return (transient_plots(res, list(rotor.dofs), rotor.n_blades, d, stem, scen.output.get("blades"),
                                f_band=f_band) or []) + extra_plots(res, d, stem, scen.output.get("blades"))

    def save(folder: PathLike) -> list[Path]:
        """The command's files, published as one set (summary JSON last, with SHA-256s)."""
        out = check_output_dir(folder, "--out")
        with ResultFolder(out, f"{stem}_summary.json") as rf:
            keep.to_csv(rf.path(f"{stem}.csv"))
            if "npz" in scen.output["format"]:
                keep.to_npz(rf.path(f"{stem}.npz"))
            if "netcdf" in scen.output["format"]:
                import importlib.util

                if importlib.util.find_spec("xarray") is None:
                    say("  netcdf output needs xarray (pip install xarray); skipped")
                else:
                    _to_netcdf(keep, rf.path(f"{stem}.nc"))
            if scen.output.get("plots", True) and clamped:
                indicial_figure(res, scen, rotor, rf.stage, stem)
            elif scen.output.get("plots", True):
                transient_plots(res, list(rotor.dofs), rotor.n_blades, rf.stage, stem, scen.output.get("blades"),
                                f_band=f_band)

                extra_plots(res, rf.stage, stem, scen.output.get("blades"))
            files = rf.publish(data)
        return list(files) + [out / f"{stem}_summary.json"]

    return Result("simulate", data, say.lines, plotter, history=res, scenario=scen, rotor=rotor, save=save)


def _transient_report(res, data: dict, say) -> None:
    """A blade loss's and a surge's own summary fields (JSON-ready) and report lines."""
    bl = res.info.get("blade_loss")
    if bl is not None:
        data["blade_loss"] = {k: v for k, v in bl.items()}
        say(f"  blade {bl['blade']} released at t = {bl['release_time']:.6g} s"
            + (f"; strike on blade {bl['struck_blade']} at t = {bl['strike_time']:.6g} s, impulse "
               f"{bl['impulse']:.4g} {bl['impulse_unit']}" if bl.get("strike_time") is not None else ""))
        for nb, peaks in bl["neighbours"].items():
            say(f"  neighbour {nb}: " + ", ".join(f"{k} {v:.5g}" for k, v in peaks.items()))
    sg = res.info.get("surge")
    if sg is not None:
        keep = ("blade_speed", "design_flow", "valid_velocity", "max_incidence_deg", "stopped", "velocity_nodes",
                "factorisations", "B", "hopf_B", "equilibrium_flow")
        data["surge"] = {k: sg[k] for k in keep if k in sg}
        data["surge"].update(flow_min=float(min(sg["flow"])), flow_max=float(max(sg["flow"])),
                             velocity_min=float(min(sg["velocity"])), velocity_max=float(max(sg["velocity"])))
        if "B" in sg:
            say(f"  Greitzer B = {sg['B']:g} (Hopf threshold {sg['hopf_B']:.4g}), flow coefficient "
                f"{data['surge']['flow_min']:.4g} .. {data['surge']['flow_max']:.4g}")
        if sg["stopped"]:
            say(f"  STOPPED at t = {sg['stopped']['time']:.6g} s: {sg['stopped']['reason']} "
                "(outside the linear model; the rest is not marched)")


def _to_netcdf(res, path: Path) -> Path:
    import xarray as xr

    ds = xr.Dataset({n.replace("[", "_").replace("]", ""): ("time", y) for n, y in zip(res.output_labels, res.outputs)},
                    coords={"time": res.time}, attrs={"interrupted": int(res.interrupted)})
    tmp = path.with_name("." + path.name + ".tmp")
    ds.to_netcdf(tmp)
    tmp.replace(path)
    return path


# ---------------------------------------------------------------------------- FMU
def export_fmu(model, path: PathLike, fmi: str = "2.0", step: float | None = None, method: str = "auto",
               lags: int = 4, crosscheck: bool = False, verbose: bool = False) -> Result:
    """Export the rotor model as an FMU (``cascade-sim export-fmu``; FMI 2.0 or 3.0, CS and ME).

    The FMU holds :func:`rotor_statespace` (a linear model, parametric in ``flow.velocity``
    and ``flow.density``), marched with its fixed internal step
    (:func:`cascade_sim.fmu.rotor.export_rotor_fmu`).

    Parameters
    ----------
    model : path-like or Model
    path : path-like
        The FMU to write; a folder: ``FOLDER/<model name>.fmu``.
    fmi : {"2.0", "3.0"}
    step : float, optional
        The FMU's internal step (s); default from the fastest mode.
    method : str
        Rational fit of the aerodynamics (:func:`fit`).
    lags : int
        Lag roots of the fit, 1-24.
    crosscheck : bool
        Also write the FMI cross-check files next to the FMU.
    verbose : bool

    Returns
    -------
    Result
        ``data``: ``fmu`` (the path), ``fmi``, ``states``, ``inputs``, ``outputs``, ``step``,
        ``size_bytes``; ``.path`` is the FMU's path.
    """
    from ..fmu.rotor import CROSSCHECK_STEPS, VELOCITY, export_rotor_fmu

    check_lags(lags)
    if fmi not in ("2.0", "3.0"):  # checked here, before the fit, as the step
        raise OptionError(f"--fmi: expected '2.0' or '3.0', got {fmi!r}")
    step = limits.check_number(step, "--step", 0.0, low_open=True, unit="s", none=True)
    model, label = as_model(model)
    say = Log(verbose)
    written = export_rotor_fmu(model, path, fmi, step=step, method=method, lags=lags)
    info = read_model_data(written)
    size = written.stat().st_size
    say(f"{written}: FMI {fmi} rotor '{model.name}' ({model.blades} blades), {info['nx']} states, "
        f"{info['nu']} inputs, {info['ny']} outputs, parameters flow.velocity = {model.flow.velocity:g} m/s, "
        f"flow.density = {model.flow.density:g} kg/m3, step {info['step']:g} s, {size / 1024:.1f} KiB")
    data = {"model": label, "fmu": str(written), "fmi": fmi, "states": info["nx"], "inputs": info["nu"],
            "outputs": info["ny"], "step": info["step"], "size_bytes": size, "valid_velocity_min": None}
    rng = info.get("ranges", {}).get(VELOCITY)
    if rng is not None and np.isfinite(getattr(rng, "min", np.nan)) and rng.min > 0:
        # U_min = ω_max b / k_max (flow_ranges), so the fit's k_max = ω_max b / U_min
        b, u, rotor = model.blade.semi_chord, model.flow.velocity, Rotor.from_model(model)
        k_max = rotor.max_frequency() * rotor.omega_ref * b / rng.min
        data["valid_velocity_min"] = float(rng.min)
        say(f"  valid range: flow.velocity >= {rng.min:.6g} m/s (the fit covers k <= {k_max:.4g}); at "
            f"U = {u:g} m/s inputs up to {k_max * u / (2 * np.pi * b):.6g} Hz are inside the fit, "
            "higher frequencies are extrapolated")
    if crosscheck:
        # at most CROSSCHECK_STEPS steps: the full DefaultExperiment of a large rotor is tens of MB of CSV
        import fmpy

        de = fmpy.read_model_description(str(written)).defaultExperiment
        dt = float(de.stepSize)
        paths = write_crosscheck_files(written, stop_time=min(float(de.stopTime), CROSSCHECK_STEPS * dt))
        data["crosscheck"] = {key: str(paths[key]) for key in ("in", "ref", "opt")}
        for key in ("in", "ref", "opt"):
            say(f"  cross-check {key}: {paths[key]}")
    return Result("export_fmu", data, say.lines, None, path=written)


# ---------------------------------------------------------------------------- Campbell
def _speeds(model, speeds: Sequence[float] | None) -> np.ndarray:
    if speeds is not None:
        return np.asarray(speeds, dtype=float)
    spd = model.speed or {}
    if "rpm" in spd:
        return np.linspace(0.0, 1.2 * float(spd["rpm"][-1]), 121)
    raise ModelError("no speeds: give --speeds START:STOP:STEP (rpm) or an operating line ([speed] rpm, velocity)",
                     file=model.file, key="speed.rpm")


def flutter_margin(model, rotor, points: Sequence[float]) -> list[dict]:
    """p-k least damping ratio at speeds of the operating line (speed-stiffened blade, U_R and
    ρ_R interpolated on the line); null frequency when p-k does not converge there.

    Parameters
    ----------
    model : Model
        With its ``[speed]`` operating line.
    rotor : Rotor
    points : sequence of float
        Rotor speeds (rpm).

    Returns
    -------
    list of dict
        ``rpm``, ``velocity``, ``density``, ``min_damping_ratio``, ``frequency_hz`` (and
        ``note`` where p-k failed).
    """

    spd = model.speed
    rho = spd["density"] if spd.get("density") is not None else np.full(spd["rpm"].size, model.flow.density)
    line = OperatingLine(spd["rpm"], spd["velocity"], rho)
    source = make_source(model)
    out = []
    for rpm in points:
        u, r = line.at(float(rpm))
        rot = rotor.with_speed(float(rpm)).with_flow(velocity=u, density=r)
        try:
            res = fl.pk(rot, source)
        except AnalysisError as exc:
            out.append({"rpm": float(rpm), "velocity": u, "density": r, "min_damping_ratio": None,
                        "frequency_hz": None, "note": str(exc)})
            continue
        z = -res.s.real / np.abs(res.s)
        i = int(np.argmin(z))
        out.append({"rpm": float(rpm), "velocity": u, "density": r, "min_damping_ratio": float(z[i]),
                    "frequency_hz": float(res.s[i].imag * rot.omega_ref / (2 * np.pi))})
    return out


def campbell(model, speeds: Sequence[float] | None = None, engine_orders: Sequence[int] | None = None,
             margin: bool = False, verbose: bool = False, assembly: bool = False) -> Result:
    """Campbell diagram (``cascade-sim campbell``): blade frequencies against rotor speed and
    their engine-order crossings, optionally the p-k flutter margin along the operating line;
    with ``assembly`` the coupled bladed disk's (every nodal diameter, :mod:`cascade_sim.assembly.campbell`).

    Centrifugal stiffening ω_p² = ω_p0² + S_p Ω² (Southwell coefficients S_p of ``[speed]``;
    :func:`cascade_sim.structure.speed.campbell`), or, with modes at several speeds
    (``[speed] file``, :mod:`cascade_sim.structure.modal_family`), the eigenvalues of the
    interpolated M̂(Ω), K̂(Ω) (no Southwell coefficients); a crossing where f_p(Ω) = E·Ω/60.

    Parameters
    ----------
    model : path-like or Model
    speeds : sequence of float, optional
        Rotor speeds (rpm); default 0 to 1.2× the top of the operating line, 121 points.
    engine_orders : sequence of int, optional
        Default 1..8.
    margin : bool
        Also the p-k least damping ratio at the operating line's points (needs ``[speed]``
        rpm and velocity).
    verbose : bool
    assembly : bool
        Also the coupled assembly's diagram (``assembly``: frequencies per ND against speed,
        crossings with ND and family; a ``[structure] model = "cyclic_sector"`` rotor with all
        the sector's modes, disk DOFs included) and the ZZENF diagram at the top speed.

    Returns
    -------
    Result
        The command's JSON fields: ``rpm``, ``modes``, ``frequency_hz`` (speeds × modes),
        ``engine_orders``, ``crossings``, ``southwell`` (None with modes at several speeds),
        ``operating_range``, ``margin`` and ``assembly``.
    """
    say = Log(verbose)
    if engine_orders is not None:
        engine_orders = limits.check_engine_orders(engine_orders, "--engine-orders")
        if np.any(engine_orders < 1):
            raise OptionError(f"--engine-orders: expected whole numbers >= 1, got {engine_orders.tolist()}")
    if speeds is not None:
        speeds = limits.check_array(speeds, "--speeds", 0.0, limits.RANGES["speed.rpm"][1], "rpm",
                                    max_size=limits.MAX_SPEEDS)
    model, _ = as_model(model)
    rotor = Rotor.from_model(model)
    rpm = _speeds(model, speeds)
    if speeds is None and rotor.speed_modes is not None:  # the default range stays inside the family's speeds
        rpm = np.linspace(max(0.0, float(rotor.speed_modes.rpm[0])),
                          min(float(rpm[-1]), float(rotor.speed_modes.rpm[-1])), rpm.size)
    eos = [int(e) for e in engine_orders] if engine_orders is not None and len(engine_orders) else list(range(1, 9))
    data = _campbell(rotor, rpm, eos)
    data["model"] = model.name
    # the speed model: Southwell coefficients, or the modes of a file at several speeds (then
    # there are no coefficients: the frequencies are the eigenvalues of the interpolated M̂(Ω), K̂(Ω))
    data["southwell"] = (None if rotor.speed_modes is not None else
                         rotor.southwell.tolist() if rotor.southwell is not None else [0.0] * rotor.n_dof)
    if model.speed and "rpm" in model.speed:
        data["operating_range"] = [float(model.speed["rpm"][0]), float(model.speed["rpm"][-1])]
    speed_model = (f"Southwell S = {data['southwell']}" if data["southwell"] is not None else
                   f"frequencies from the modes at {rotor.speed_modes.rpm.size} speeds of the file (no Southwell "
                   "coefficients)")
    say(f"{model.name}: {rotor.n_dof} blade coordinates {list(rotor.dofs)}, {speed_model}, "
        f"speeds {rpm[0]:g}..{rpm[-1]:g} rpm, engine orders {eos}")
    say(f"{'mode':>8} {'EO':>4} {'rpm':>12} {'f (Hz)':>12}")
    for c in data["crossings"]:
        say(f"{c['mode']:>8} {c['engine_order']:>4} {c['rpm']:>12.6g} {c['frequency_hz']:>12.6g}")
    if not data["crossings"]:
        say("no crossings in the speed range")
    if rotor.speed_modes is not None:  # modes at several speeds: veerings and crossings by MAC tracking

        sm = rotor.speed_modes
        grid = np.linspace(max(rpm[0], sm.rpm[0]), min(rpm[-1], sm.rpm[-1]), 301)
        tr = track(sm, grid)
        data["veerings"], data["mode_crossings"] = tr["veerings"], tr["crossings"]
        data["family_residual"] = float(np.max(sm.residual))
        say(f"modes at {sm.rpm.size} speeds ({sm.rpm[0]:g}..{sm.rpm[-1]:g} rpm), largest projection residual "
            f"{data['family_residual']:.3g}")
        for v in tr["veerings"]:
            say(f"  veering of branches {v['branches']} at {v['rpm']:.6g} rpm: gap {100 * v['gap_relative']:.3g} %, "
                f"shape exchange MAC {v['exchange_mac']:.3f}")
        for c in tr["crossings"]:
            say(f"  crossing of modes {c['modes']} at {c['rpm']:.6g} rpm")
    if margin:
        if not (model.speed and "rpm" in model.speed):
            raise ModelError("--margin needs an operating line ([speed] rpm, velocity)", file=model.file,
                             key="speed.rpm")
        data["margin"] = flutter_margin(model, rotor, model.speed["rpm"])
        say(f"{'rpm':>10} {'U (m/s)':>10} {'min ζ':>12} {'f (Hz)':>10}")
        for m in data["margin"]:
            zeta = "n/a" if m["min_damping_ratio"] is None else f"{m['min_damping_ratio']:.5g}"
            f = "n/a" if m["frequency_hz"] is None else f"{m['frequency_hz']:.5g}"
            say(f"{m['rpm']:>10.6g} {m['velocity']:>10.5g} {zeta:>12} {f:>10}")

    if assembly:
        spec = getattr(model, "coupling", None) or {}
        fq = (sector_frequencies(spec["sector"], rotor) if spec.get("model") == "cyclic_sector"
              else rotor_frequencies(rotor))
        data["assembly"] = assembly_campbell(fq, rotor.n_blades, rpm, eos)
        say(f"assembly: {rotor.n_blades} blades, {len(data['assembly']['nodal_diameters'])} nodal diameters, "
            f"{np.shape(data['assembly']['frequency_hz'])[2]} families per ND")
        say(f"{'EO':>4} {'ND':>4} {'family':>7} {'rpm':>12} {'f (Hz)':>12} {'blade energy':>13}")
        for c in data["assembly"]["crossings"]:
            say(f"{c['engine_order']:>4} {c['nodal_diameter']:>4} {c['family']:>7} {c['rpm']:>12.6g} "
                f"{c['frequency_hz']:>12.6g} {c['blade_energy']:>13.3f}")

    def plotter(d: Path) -> list[Path]:
        out = [campbell_plot(data, d / f"{model.name}_campbell.png", f"{model.name}: Campbell diagram")]
        if assembly:
            a = data["assembly"]
            out.append(campbell_figure(a, d / f"{model.name}_campbell_assembly.png",
                                       f"{model.name}: coupled Campbell diagram (every nodal diameter)"))
            out.append(zzenf_diagram(zzenf_at(a, rpm[-1]), d / f"{model.name}_zzenf_speed.png",
                                     f"{model.name}: ZZENF at {rpm[-1]:g} rpm"))
        return out

    return Result("campbell", data, say.lines, plotter, rotor=rotor)
