"""The mistuning analyses of the Python API (``cs.mistune``, ``cs.montecarlo``).

Optimal and alternate mistuning for a stability margin (eq.88-91) and manufacturing scatter
by Monte Carlo (eq.92); the ``cascade-sim mistune`` and ``cascade-sim montecarlo`` commands
are thin layers over these two functions (:mod:`cascade_sim.cli.mistuning`).  The results
are :class:`cascade_sim.api.Result` objects, as in :mod:`cascade_sim.api`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from .. import mistuning as mt
from ..mistuning.patterns import check_count, check_rms
from ..aero.source import AeroSource
from .core import Log, Result, as_model
from ..errors import AnalysisError
from .. import limits
from ..aero import make_source
from ..heartbeat import heartbeat
from ..plots import mistuning as mp
from ..rotor import Rotor

__all__ = ["mistune", "montecarlo"]

#: printed after the range of a target margin ζ̄ (``--target-damping``, ``--cost-curve``): a
#: design buys margin, so ζ̄ < 0 (asking for flutter) is refused
_TARGET_UNIT = ("(the least damping ratio ζ̄ the design buys: 0 is the flutter boundary, a negative target only "
                "reduces an instability, 1 is critical damping)")


def _load(model, source: AeroSource | None):
    """(Model, JSON label, Rotor, source) of a path or loaded model."""
    model, label = as_model(model)
    rotor = Rotor.from_model(model)
    return model, label, rotor, (source if source is not None else make_source(model))


def _fmt(v, spec: str, width: int = 0) -> str:
    """A number formatted with ``spec``, or "n/a" for None (right-aligned in ``width``)."""
    return (format(v, spec) if v is not None else "n/a").rjust(width)


def _k_text(ker: "mt.StabilityKernel") -> str:
    """The reduced frequencies of the kernel's mode families, for the header line."""
    ks = ", ".join(f"{k:.5g}" for k in ker.k)
    what = "per mode family" if ker.k.size > 1 else "matched to the modes' mean frequency"
    return f"{ks} ({what}, {ker.form} form)"


def _mode_table(tuned: np.ndarray, mistuned: np.ndarray, target: float) -> str:
    st, sm = 1j * np.sort_complex(tuned), 1j * mistuned[np.argsort(mistuned.real)]
    zt = -st.real / np.abs(st)
    zm = -sm.real / np.abs(sm)
    lines = [f"{'mode':>4}  {'tuned Re s':>11} {'Im s':>9} {'ζ':>10}   {'mistuned Re s':>13} {'Im s':>9} {'ζ':>10}"]
    for i in range(st.size):
        mark = "  active" if zm[i] - target < 1e-5 else ""
        lines.append(f"{i:4d}  {st[i].real:11.4e} {st[i].imag:9.5f} {zt[i]:10.3e}   "
                     f"{sm[i].real:13.4e} {sm[i].imag:9.5f} {zm[i]:10.3e}{mark}")
    ct, cm = st.mean(), sm.mean()
    lines.append(f"centroid  tuned {ct.real:.4e}{ct.imag:+.5f}j   mistuned {cm.real:.4e}{cm.imag:+.5f}j")
    return "\n".join(lines)


def _report_design(say, design, tuned_om, target_damping: float) -> None:
    say(f"{'blade':>5}  {'mass ε (%)':>11}  {'stiffness δ (%)':>15}")
    for i, (e, d) in enumerate(zip(design.mass, design.stiffness)):
        say(f"{i:5d}  {100 * e:11.4f}  {100 * d:15.4f}")
    say(_mode_table(tuned_om, design.omega, target_damping))


def _better_from_curve(curve: dict, designs: dict, n_blades: int, target: float, design):
    """The cost curve's design values at (N, ζ̄) if cheaper than ``design`` (by 1e-6), else None."""
    if n_blades not in designs:
        return None
    for z, psi, x in zip(curve["targets"], curve["optimal"][n_blades], designs[n_blades]):
        if psi is not None and x is not None and math.isclose(z, target, rel_tol=1e-9, abs_tol=1e-12) \
                and psi < design.psi * (1 - 1e-6):
            return x
    return None


def mistune(model, target_damping: float, pattern: str = "optimal", kind: str = "mass",
            starts: int = 8, seed: int = 0, method: str = "SLSQP", verify_pk: bool = True,
            source: AeroSource | None = None, cost_curve_targets: Sequence[float] | None = None,
            cost_curve_blades: Sequence[int] = (12, 13, 14), scatter_rms: float | None = None,
            scatter_samples: int = 1000, pk_correct: bool = False, sided: str = "two",
            verbose: bool = False) -> Result:
    """Design mistuning that buys the margin ζ̄ (``cascade-sim mistune``).

    Parameters
    ----------
    model : path-like or Model
        The model; its own ``[mistuning]`` is ignored (the design starts tuned).
    target_damping : float
        ζ̄, the least damping ratio wanted (eq.91).
    pattern : {"optimal", "alternate"}
        Optimal (min ψ, eq.90a-91) or the smallest alternate ±Δ.
    kind : {"mass", "stiffness", "both"}
    starts, seed, method : int, int, str
        Optimiser settings (:func:`cascade_sim.mistuning.optimal_mistuning`).
    verify_pk : bool
        Also the design's margin by p-k (every mode at its own k).
    source : AeroSource, optional
        Overrides the model's aerodynamic operator (for studies and tests).
    cost_curve_targets : sequence of float, optional
        Also compute ψ(ζ̄) of optimal and alternate mistuning at these margins for the blade
        counts ``cost_curve_blades`` (the seed's Fig. 11; ``<name>_cost_curve.png``).
    cost_curve_blades : sequence of int
        Blade counts of the cost curve (default 12, 13, 14).
    scatter_rms : float, optional
        Also compute the degradation of the design and of the alternate design under
        manufacturing errors up to this RMS: worst case and Monte Carlo (``scatter_samples``)
        at 5 levels (Figs 15-16; ``<name>_degradation.png``).
    scatter_samples : int
        Monte Carlo samples per scatter level.
    pk_correct : bool
        Optimal pattern only: raise the kernel's target until the p-k margin meets ζ̄
        (:func:`cascade_sim.mistuning.optimal_mistuning_pk`); default: report the p-k margin.
    sided : {"two", "one"}
        ± deviations, or added mass (stiffness) only (:func:`cascade_sim.mistuning.optimal_mistuning`).
    verbose : bool
        Print the report as it is computed (and progress bars on a terminal).

    Returns
    -------
    Result
        The command's JSON fields: the design (:meth:`DesignResult.to_dict`: ``psi``,
        ``mass``, ``stiffness``, ``margin``, ...) plus the tuned eigenvalues, the alternate
        design's cost beside the optimal one, model and settings, and ``cost_curve`` /
        ``degradation`` when asked.  ``.design`` is the
        :class:`~cascade_sim.mistuning.DesignResult`; ``.plot(folder)`` writes
        ``<name>_mistune_s_plane.png`` (tuned vs mistuned eigenvalues, Figs 10/12/13),
        ``<name>_mistune_pattern.png`` (bars, Fig. 14) and the cost-curve and degradation
        figures when computed.
    """
    if pattern not in ("optimal", "alternate"):
        raise AnalysisError(f"pattern = {pattern!r}: expected 'optimal' or 'alternate'")
    target_damping = limits.check_number(target_damping, "--target-damping", -1.0, 1.0, _TARGET_UNIT, low_open=True, high_open=True)
    starts = limits.check_number(starts, "--starts", integer=True)
    seed = limits.check_seed(seed)
    if scatter_rms is not None:
        scatter_rms = limits.check_number(scatter_rms, "--scatter-rms", 0.0, 1.0, "(fraction)")
    if cost_curve_targets is not None:
        cost_curve_targets = limits.check_array(cost_curve_targets, "--cost-curve", -1.0, 1.0, _TARGET_UNIT,
                                                low_open=True, high_open=True).tolist()
    check_count(starts, "--starts", "the number of optimisation starts")
    if scatter_rms is not None:
        check_count(scatter_samples, "scatter_samples", "Monte Carlo samples per scatter level")
    say = Log(verbose)
    model, label, rotor, src = _load(model, source)
    ker = mt.StabilityKernel.from_rotor(rotor, src)
    tuned_om = ker.omegas()
    say(f"{model.name}: N = {rotor.n_blades}, DOFs {list(rotor.dofs)}, μ = {rotor.mass_ratio:.5g}, "
        f"k = {_k_text(ker)}, aero = {model.aero.model}")
    z_t, dz_t = ker.pk_deviation()
    tuned_pk = float(np.min(z_t + dz_t))
    say(f"tuned margin min ζ = {ker.margin():.6g} (every mode at its own k, first order: {tuned_pk:.6g}); "
        f"centroid ζ_c = {mt.centroid_damping(ker):.6g} "
        f"(no mistuning lifts the margin past it, eq.88); target ζ̄ = {target_damping:g}")
    alt = None
    try:
        alt = mt.alternate_mistuning(rotor, src, target_damping, kind, kernel=ker, verify_pk=verify_pk,
                                     sided=sided)
    except AnalysisError as exc:
        if pattern == "alternate":
            raise
        say(f"alternate mistuning: {exc}")
    if pattern == "alternate":
        design = alt
    elif pk_correct:
        design = mt.optimal_mistuning_pk(rotor, src, target_damping, kind, starts=starts, seed=seed, method=method,
                                         kernel=ker, sided=sided)
        say(f"p-k corrected: target of the per-family-k kernel raised to {design.info['fixed_k_target']:.6g} in "
            f"{design.info['pk_iterations']} iteration(s)")
    else:
        design = mt.optimal_mistuning(rotor, src, target_damping, kind, starts=starts, seed=seed, method=method,
                                      kernel=ker, verify_pk=verify_pk, sided=sided)
    say(f"\n{pattern} {kind} mistuning ({sided}-sided): ψ = {design.psi:.5g} ({100 * design.psi:.3g} %), "
        f"margin (per-family k) = {design.margin:.6g}, p-k = "
        f"{'n/a' if design.margin_pk is None else format(design.margin_pk, '.6g')}, "
        f"active constraints {int(design.active.sum())}/{design.active.size}")
    if alt is not None and pattern == "optimal" and design.psi > 0:
        say(f"alternate ±Δ for the same ζ̄: ψ = {alt.psi:.5g}  (ψ_alt/ψ_opt = {alt.psi / design.psi:.3g})")
    _report_design(say, design, tuned_om, target_damping)
    out = design.to_dict()
    out.update({"model": label, "tuned_modes": [[float(o.real), float(o.imag)] for o in tuned_om],
                "k": ker.k.tolist(), "form": ker.form, "sided": sided,
                "tuned_margin_pk_first_order": tuned_pk, "alternate_psi": None if alt is None else alt.psi,
                "alternate_amplitude": None if alt is None else alt.info.get("amplitude")})
    if cost_curve_targets is not None:
        say(f"\ncost curve ψ(ζ̄), N = {list(cost_curve_blades)} ...")

        bar = say.progress("cost curve")
        with heartbeat("cost curve", say.verbose) as beat:
            def progress(i: int, n: int) -> None:
                beat.status = f"{i} of {n} designs"
                if bar is not None:
                    bar(i, n)

            curve = mt.cost_curve(rotor, src, cost_curve_targets, cost_curve_blades, kind, starts=starts, seed=seed,
                                  progress=progress, sided=sided, keep_designs=True)
        designs_curve = curve.pop("designs", {})
        out["cost_curve"] = curve
        # the best design of all this command's searches: the cost curve's continuation along ζ̄ at
        # the rotor's own N and this target may end lower than the design's own starts
        better = _better_from_curve(curve, designs_curve, rotor.n_blades, target_damping, design)
        if better is not None and pattern == "optimal" and not pk_correct:
            found = mt.optimal_mistuning(rotor, src, target_damping, kind, starts=starts + 1, seed=seed,
                                         method=method, kernel=ker, verify_pk=verify_pk, x0=better, sided=sided)
            if found.psi < design.psi:
                say(f"\nthe cost curve's continuation found a cheaper design for ζ̄ = {target_damping:g} at "
                    f"N = {rotor.n_blades}: ψ = {found.psi:.5g} (the design's own starts: {design.psi:.5g}); "
                    "it is the one reported")
                design = found
                out.update(design.to_dict())
                out["best_from"] = "cost curve continuation"
        say(f"{'ζ̄':>8}" + "".join(f"  ψ_opt N={n:<3d}" for n in cost_curve_blades)
            + "".join(f"  ψ_alt N={n:<3d}" for n in curve["alternate"]))
        for i, z in enumerate(curve["targets"]):
            say(f"{z:8.4f}" + "".join(f"  {_fmt(curve['optimal'][n][i], '.5f', 11)}" for n in cost_curve_blades)
                + "".join(f"  {_fmt(curve['alternate'][n][i], '.5f', 11)}" for n in curve["alternate"]))
        for u in curve["unreachable"]:
            say(f"  n/a: N = {u['N']}, {u['pattern']}, ζ̄ = {u['target']:g}: {u['reason']}")
    if out.get("best_from"):
        _report_design(say, design, tuned_om, target_damping)
    starts_info = design.info
    if "reached_best" in starts_info:
        out["starts_reaching_best"] = starts_info["reached_best"]
        say(f"best ψ = {design.psi:.5g} reached by {starts_info['reached_best']} of {starts_info['starts']} starts "
            f"({starts_info['feasible_starts']} feasible)")
    if scatter_rms is not None:
        levels = np.linspace(0.0, check_rms(scatter_rms, "--scatter-rms"), 5)
        designs = {pattern: design}
        if alt is not None and pattern != "alternate":
            designs["alternate"] = alt
        out["degradation"] = {}
        say(f"\nmanufacturing scatter ({kind} errors): worst case / Monte Carlo mean / P(flutter)")
        for name, dsg in designs.items():
            dc = mt.degradation_curve(ker, dsg.mass, dsg.stiffness, levels, kind, samples=scatter_samples, seed=seed)
            out["degradation"][name] = dc
            for r, w, m, pf in zip(dc["rms"], dc["worst"], dc["mean"], dc["p_flutter"]):
                say(f"  {name:9s} RMS {100 * r:5.2f} %: worst {w:10.3e}  mean {m:10.3e}  P(flutter) {pf:.3f}")
    out["plots"] = []

    def plotter(d: Path) -> list[Path]:
        plots = []
        if "cost_curve" in out:
            plots.append(mp.cost_curve_plot(out["cost_curve"], d / f"{model.name}_cost_curve.png"))
        if "degradation" in out:
            plots.append(mp.degradation_plot(out["degradation"], d / f"{model.name}_degradation.png"))
        plots.append(mp.s_plane_mistuned(tuned_om, design.omega, d / f"{model.name}_mistune_s_plane.png",
                                         target_damping, f"{model.name}: {pattern} mistuning, ψ = {design.psi:.4g}"))
        plots.append(mp.pattern_bars(design.mass, design.stiffness, d / f"{model.name}_mistune_pattern.png",
                                     f"{pattern} pattern, ζ̄ = {target_damping:g}"))
        return plots

    return Result("mistune", out, say.lines, plotter, design=design, alternate=alt, kernel=ker, rotor=rotor,
                  source=src)


def montecarlo(model, rms: float, samples: int, pattern: str = "model", kind: str = "mass",
               target_damping: float | None = None, amplitude: float | None = None, seed: int = 0,
               batch_size: int = 256, scheduler: str | None = None, parallel: bool = True,
               engine_order: int | None = 1, timeout: float = 10.0, source: AeroSource | None = None,
               measured_file: str | None = None, measured_quantity: str = "frequency",
               force: bool = False, verbose: bool = False) -> Result:
    """Manufacturing scatter on a mistuning pattern, by Monte Carlo (``cascade-sim montecarlo``).

    Parameters
    ----------
    model : path-like or Model
    rms : float
        RMS of the random errors of every blade (fraction; eq.92).
    samples : int
    pattern : {"model", "tuned", "alternate", "optimal", "random", "measured"}
        The nominal pattern: the model's ``[mistuning]``, none, alternate ±``amplitude``
        (or the smallest reaching ``target_damping``), optimal for ``target_damping``,
        random with RMS ``amplitude`` (seeded by ``seed``), or read from ``measured_file``
        (blade frequencies or masses, :func:`cascade_sim.mistuning.measured_pattern`).
    kind : {"mass", "stiffness", "both"}
        What the errors (and a designed pattern) act on.
    target_damping : float, optional
        ζ̄ of an optimal (or alternate without ``amplitude``) nominal pattern.
    amplitude : float, optional
        Amplitude of an alternate pattern, or the RMS of a random one.
    seed : int
        Random seed of the errors (and of a random pattern): the same numbers serial or on Dask.
    batch_size : int
        Samples per batch (one vectorised eigen-solve each).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); unreachable within
        ``timeout`` s → AnalysisError.
    parallel : bool
        Without ``scheduler``: True (default) starts a Dask LocalCluster when dask is
        installed, else runs serially and says so; False runs serially.
    engine_order : int or None
        Also compute the forced-response amplification under this engine-order gust
        (aerodynamics at the forcing frequency, :class:`cascade_sim.mistuning.ForcedKernel`);
        None skips it.
    timeout : float
        Seconds to wait for the scheduler.
    source : AeroSource, optional
        Overrides the model's aerodynamic operator.
    measured_file, measured_quantity : str
        For ``pattern="measured"``: the file and ``"frequency"`` or ``"mass"``.
    force : bool
        Run even when the estimated time or memory is over the limits of
        :func:`cascade_sim.mistuning.montecarlo` (``--force``).
    verbose : bool
        Print the report as it is computed (and progress bars on a terminal).

    Returns
    -------
    Result
        The command's JSON fields (:meth:`MonteCarloResult.to_dict` plus model and pattern:
        ``margin`` statistics, ``p_flutter``, ``amplification``, ...); ``.analysis`` is the
        :class:`~cascade_sim.mistuning.MonteCarloResult`; ``.plot(folder)`` writes
        ``<name>_mc_margin.png`` (histogram, exceedance) and ``<name>_mc_amplification.png``
        (histogram with Whitehead's bound).
    """

    say = Log(verbose)
    limits.check_number(rms, "--rms")
    rms = check_rms(rms, "--rms")
    samples = limits.check_number(samples, "--samples", integer=True)
    check_count(samples, "--samples", "the number of Monte Carlo samples")
    seed = limits.check_seed(seed)
    engine_order = limits.check_number(engine_order, "--engine-order", 0, limits.MAX_ENGINE_ORDER, integer=True,
                                       none=True)
    limits.check_number(target_damping, "--target-damping", -1.0, 1.0, _TARGET_UNIT, low_open=True, high_open=True, none=True)
    limits.check_number(amplitude, "--amplitude", -1.0, 1.0, none=True)
    model, label, rotor, src = _load(model, source)
    N = rotor.n_blades
    eps0, dlt0 = np.asarray(model.mass_mistuning, float), np.asarray(model.stiffness_mistuning, float)
    if pattern == "tuned":
        eps0, dlt0 = np.zeros(N), np.zeros(N)
    elif pattern in ("alternate", "optimal"):
        if pattern == "alternate" and amplitude is not None:
            a = mt.alternate_pattern(N, amplitude)
            eps0, dlt0 = (a, np.zeros(N)) if kind == "mass" else (np.zeros(N), a) if kind == "stiffness" else (a, -a)
        else:
            if target_damping is None:
                raise AnalysisError(f"pattern = {pattern!r} needs target_damping (or amplitude for 'alternate')")
            fn = mt.optimal_mistuning if pattern == "optimal" else mt.alternate_mistuning
            d = fn(rotor, src, target_damping, kind, verify_pk=False)
            eps0, dlt0 = d.mass, d.stiffness
    elif pattern == "random":
        if amplitude is None:
            raise AnalysisError("pattern = 'random' needs amplitude (the RMS of the nominal pattern)")
        a = mt.random_pattern(N, amplitude, seed)
        eps0, dlt0 = (a, np.zeros(N)) if kind != "stiffness" else (np.zeros(N), a)
    elif pattern == "measured":
        if measured_file is None:
            raise AnalysisError("--measured: --pattern measured needs the file of measured blade values "
                                "(API: measured_file=; one blade frequency or mass a line)")
        eps0, dlt0 = mt.measured_pattern(measured_file, measured_quantity,
                                         applies_to="mass" if kind == "mass" else "stiffness")
        if eps0.size != N:
            raise AnalysisError(f"measured_file {measured_file!r} has {eps0.size} values, expected {N} "
                                f"(one per blade)")
    elif pattern != "model":
        raise AnalysisError(f"pattern = {pattern!r}: expected 'model', 'tuned', 'alternate', 'optimal', "
                            f"'random' or 'measured'")
    client = None
    if scheduler:
        client = mt.connect(scheduler, timeout=timeout)
    try:
        res = mt.montecarlo(rotor, src, rms, samples, eps0, dlt0, kind, seed, batch_size, client=client,
                            parallel=parallel and client is None, engine_order=engine_order,
                            progress=say.progress("montecarlo"), say=say, force=force)
    finally:
        if client is not None:
            client.close()
    out = res.to_dict()
    out.update({"model": label, "pattern": pattern, "mass_mistuning": eps0.tolist(),
                "stiffness_mistuning": dlt0.tolist(), "engine_order": engine_order})
    say(f"{model.name}: N = {N}, pattern {pattern}, {kind} errors RMS {100 * rms:g} %, {samples} samples "
        f"in {res.n_batches} batches, {res.parallel}, {res.seconds:.2f} s")
    mg = out["margin"]
    say(f"margin: nominal {res.nominal_margin:.6g} (tuned {res.tuned_margin:.6g}); mean {mg['mean']:.6g}, "
        f"std {mg['std']:.3g}, 1 % {mg['q01']:.6g}, 5 % {mg['q05']:.6g}, min {mg['min']:.6g}")
    say(f"aerodynamics: k = {', '.join(f'{k:.5g}' for k in res.k)} per mode family ({res.form} form); nominal "
        f"margin with every mode at its own k (first order, p-k) {res.nominal_margin_pk:.6g}")
    say(f"P(flutter) = P(margin < 0) = {res.p_flutter:.4g}")
    if res.amplification is not None:
        am = out["amplification"]
        say(f"forced response (engine order {engine_order}, {am['stable_samples']} stable samples): "
            f"amplification mean {_fmt(am['mean'], '.4g')}, 95 % {_fmt(am['q95'], '.4g')}, "
            f"max {_fmt(am['max'], '.4g')}; "
            f"Whitehead (1+√N)/2 = {am['whitehead_bound']:.4g} (a theorem only for uniform damping of all "
            f"travelling waves; {am['exceeds_bound']} samples above it)")
        if "reason" in am:
            say(f"  amplification n/a: {am['reason']}")
        if res.tuned_margin <= 0:
            say("note: the tuned rotor flutters, so the tuned reference response is not a steady state")
    out["plots"] = []

    def plotter(d: Path) -> list[Path]:
        plots = [mp.margin_histogram(res.margin, d / f"{model.name}_mc_margin.png", res.nominal_margin,
                                     res.tuned_margin, f"{model.name}: RMS {100 * rms:g} % {kind} errors")]
        if res.amplification is not None and np.isfinite(res.amplification).any():
            plots.append(mp.amplification_histogram(res.amplification, res.bound,
                                                    d / f"{model.name}_mc_amplification.png",
                                                    f"{model.name}: engine order {engine_order}"))
        return plots

    return Result("montecarlo", out, say.lines, plotter, analysis=res, rotor=rotor, source=src)
