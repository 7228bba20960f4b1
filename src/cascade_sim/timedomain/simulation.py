"""Run a scenario: the rotor model, its disturbances, the march, the summary.

``simulate(scenario)`` builds the state-space rotor (aerodynamics fitted once, see
:mod:`cascade_sim.statespace`), turns every disturbance into input samples, initial
conditions or a contact law (:mod:`cascade_sim.timedomain.scenario`), and marches exactly
(:mod:`cascade_sim.timedomain.march`; with a rub, :mod:`cascade_sim.timedomain.contact`).  A scenario
with ``prescribed`` motion clamps the structure and drives the aerodynamic operator
alone (:func:`cascade_sim.statespace.aero_statespace`) — the indicial tests.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from numpy.typing import NDArray

from .. import limits
from . import scenario as sc
from . import watch
from ..aero import make_source
from ..errors import ModelError, RangeWarning
from ..io_utils import progress_bar
from .bladeloss import run_blade_loss
from .march import LinearMarcher, MarchError, Result, make_marcher, select_outputs
from ..rotor import Rotor
from ..statespace import DOF_NAME, aero_statespace, fit_rotor_aero, rotor_statespace
from ..statespace_poles import is_compressible
from ..validity import check_scenario
from .contact import RubMarcher, RubParameters
from .surge import run_surge


def _fit(scen: sc.Scenario, rotor: Rotor, source, k_max_gust: float | None = None):
    """The scenario's rational fit; ``[fit] k_points`` sets the size of the motion fit's grid
    (of a built-in operator: a table is fitted on its own points); ``[fit] cutoff_poles`` the
    complex-pole fit's cut-off floor (unset: its default, and the default's cache key)."""
    f = scen.fit
    floor = {"cutoff_poles": f["cutoff_poles"]} if "cutoff_poles" in f else {}
    return fit_rotor_aero(rotor, source, method=f.get("method", "auto"), lags=f.get("lags", 4),
                          k_max=f.get("k_max"), gust_k_max=k_max_gust, steady=f.get("steady", "auto"),
                          noise=f.get("noise"), k_points=f.get("k_points", 41), tol=f.get("tol"), **floor)


def _check_size(scen: sc.Scenario, rotor: Rotor, fit, rub: bool) -> None:
    """Refuse, before the state-space model is assembled, a march whose memory estimate
    (:func:`cascade_sim.limits.march_bytes`) exceeds ``[scenario] max_memory``."""
    n, d = rotor.n_blades, rotor.n_dof
    nx = n * (2 * d + (fit.n_lag_states if fit is not None else 0))
    ny = n * (2 * d + 2 + (2 if rub else 0))
    nu = n * (d + 1)
    nt = int(round(scen.duration / scen.time_step)) + 1
    est = limits.march_bytes(nx, nu, ny, nt, dense=rub or not rotor.is_tuned)
    method = scen.fit.get("method", "auto")
    limits.check_memory(est, scen.limits["max_memory"], scen.file, "scenario.max_memory",
                        f"the march ({nx} states with the {method!r} fit, {nt} time instants)")


def _gust_k_max(scen: sc.Scenario, rotor: Rotor, source=None) -> float | None:
    """Reduced frequency the gust fit must reach: the scenario's gust content.

    Circumferential disturbances (wakes, distortion, stall): 1.5 × the highest reduced
    frequency k_c = ω_max b/U they excite (:func:`cascade_sim.scenario.excitation_hz`);
    sharp or 1-cos gusts: k = 8 (their fronts).  An incompressible
    operator keeps today's floor of k = 8 for every gust scenario (its real-root fits are
    cheap there; results bit for bit).  A compressible operator or a table (the complex poles
    per wave of :mod:`cascade_sim.statespace_poles` need a pole pair per cut-on in the range,
    and a table is coarse above the blade's frequencies) is fitted over the content only,
    bounded by the source's range: a source ending below k_c gets a
    :class:`~cascade_sim.errors.RangeWarning` naming the disturbance (the fit is then used
    beyond its data)."""
    ks, content = [], []
    for d in scen.disturbances:
        if d.kind in ("wakes", "distortion", "rotating_stall"):
            kc = 2 * math.pi * sc.excitation_hz(d) * rotor.semi_chord / rotor.velocity
            content.append((kc, d))
            ks.append(1.5 * kc)
        if d.kind == "gust":
            ks.append(8.0)
            content.append((8.0, d))
    if not ks:
        return None
    hi = math.inf if source is None else float(source.k_range()[1])
    if source is None or (math.isinf(hi) and not is_compressible(source)):
        return max([8.0] + ks)
    for kc, d in content:
        if kc > hi * (1 + 1e-12):
            warnings.warn(f"{scen.file}: [disturbance[{d.index}]] {d.kind} excites reduced frequencies up to "
                          f"k = {kc:.4g}, beyond the aerodynamic data (k <= {hi:.4g}): the gust fit is used "
                          "outside its range there", RangeWarning, stacklevel=3)
    return min(max(ks), hi) if math.isfinite(hi) else max(ks)


def scenario_signals(scen: sc.Scenario, rotor: Rotor, labels: list[str], T: NDArray) -> NDArray:
    """External input samples (n_inputs, n_t) for forces and gusts."""
    n = rotor.n_blades
    U = np.zeros((len(labels), T.size))
    index = {name: i for i, name in enumerate(labels)}
    for d in scen.disturbances:
        p = d.params
        if d.kind == "impact" and "peak" in p:
            f = sc.pulse(T, p["shape"], p["peak"], p["duration"], p["start"])
            if "station" in p:  # a point force (down) at a chord point: generalised force c_p·f on each coordinate
                coef = rotor.point_displacement(p["station"], p["chord_point"])
            else:
                coef = np.array([1.0 if x == p["dof"] else 0.0 for x in rotor.dofs])
            for b in p["blades"]:
                for c, sym in zip(coef, rotor.dof_symbols):
                    if c:
                        U[index[f"force_{sym}[{b}]"]] += c * f
        elif d.kind in ("wakes", "distortion", "rotating_stall", "gust"):
            w = sc.gust_signal(d, n, T, rotor.velocity) if d.kind == "gust" else sc.circumferential_gust(d, n, T)
            U[[index[f"gust_w[{i}]"] for i in range(n)]] += w     # (n, n_t): one row per blade
    return U


def initial_state(scen: sc.Scenario, rotor: Rotor, labels: list[str]) -> NDArray:
    x0 = np.zeros(len(labels))
    index = {name: i for i, name in enumerate(labels)}
    n = rotor.n_blades
    for d in scen.of_kind("initial"):
        p = d.params
        s = DOF_NAME[p["dof"]]
        if p["pattern"] in ("travelling_wave", "standing_wave"):
            # standing: q_i = A cos(iβ); travelling: q_i = Re[A e^{j(ωt + iβ)}] at t = 0, i.e. also
            # q̇_i = -Aω sin(iβ), ω the blade's in-vacuum frequency of that DOF (eq.4)
            nd = p["nodal_diameter"]
            w = rotor.omega_dofs[list(rotor.dofs).index(p["dof"])]
            for i in range(n):
                ph = 2 * math.pi * nd * i / n
                x0[index[f"blade_{s}[{i}]"]] += p["amplitude"] * math.cos(ph)
                if p["pattern"] == "travelling_wave":
                    x0[index[f"blade_{s}_dot[{i}]"]] -= p["amplitude"] * w * math.sin(ph)
        else:
            x0[index[f"blade_{s}[{p['blade']}]"]] += p["amplitude"]
    for d in scen.of_kind("impact"):
        p = d.params
        if "velocity" in p and p["start"] == 0.0:
            for b in p["blades"]:
                x0[index[f"blade_{DOF_NAME[p['dof']]}_dot[{b}]"]] += p["velocity"]
    return x0


def _prescribed(scen: sc.Scenario, rotor: Rotor, fit) -> Result:
    """Clamped structure, prescribed motion: the aerodynamic operator alone."""
    sys = aero_statespace(rotor, fit)
    T = scen.time
    U = np.zeros((sys.ninputs, T.size))
    index = {name: i for i, name in enumerate(sys.input_labels)}
    for d in scen.disturbances:
        p = d.params
        if d.kind == "prescribed":
            s = DOF_NAME[p["dof"]]
            tau = T - p["start"]
            on = tau >= 0
            a = p["amplitude"]
            if p["signal"] == "step":
                q, qd = np.where(on, a, 0.0), np.zeros_like(T)
            elif p["signal"] == "ramp":
                q, qd = np.where(on, a * tau, 0.0), np.where(on, a, 0.0)
            elif p["signal"] == "sine":
                w = 2 * math.pi * p["frequency"]
                q, qd = np.where(on, a * np.sin(w * tau), 0.0), np.where(on, a * w * np.cos(w * tau), 0.0)
            else:  # impulse: a unit-area displacement pulse of one step
                q = np.where(np.abs(tau) < 0.5 * scen.time_step, a / scen.time_step, 0.0)
                qd = np.gradient(q, T)
            qdd = np.gradient(qd, T) if p["signal"] == "sine" else np.zeros_like(T)
            b = p["blade"]
            U[index[f"motion_{s}[{b}]"]] += q
            U[index[f"motion_{s}_dot[{b}]"]] += qd
            U[index[f"motion_{s}_ddot[{b}]"]] += qdd
        elif d.kind in ("gust", "wakes", "distortion", "rotating_stall"):
            w = (sc.gust_signal(d, rotor.n_blades, T, rotor.velocity) if d.kind == "gust"
                 else sc.circumferential_gust(d, rotor.n_blades, T))
            for i in range(rotor.n_blades):
                U[index[f"gust_w[{i}]"]] += w[i]
        else:
            raise ModelError(f"a scenario with prescribed motion clamps the structure; {d.kind!r} cannot be used with it",
                             file=scen.file, key=f"disturbance[{d.index}].kind")
    hold = "zoh" if any(d.kind == "gust" and d.params["shape"] == "sharp" for d in scen.disturbances) else scen.hold
    marcher = LinearMarcher(sys, scen.time_step, hold)
    Y, X = marcher.run(U, None, return_states=False)
    return _finite(Result(T, Y, list(sys.output_labels), None, list(sys.state_labels), U, list(sys.input_labels),
                          info={"dt": scen.time_step, "mode": "prescribed", "fit": fit.summary()}), scen)


def requested_outputs(scen: sc.Scenario, rotor: Rotor, labels: list[str]) -> list[int]:
    """Indices of the outputs a scenario needs: its ``[output] signals`` plus what the summary
    and the plots read (every blade's displacements, lift and moment), in the system's order."""
    pats = list(scen.output.get("signals", ["*"])) + [f"blade_{DOF_NAME[d]}[*]" for d in rotor.dofs] + \
        ["lift[*]", "moment[*]"]
    return select_outputs(labels, pats)


def simulate(scen: sc.Scenario, quiet: bool = True, states: bool = False) -> Result:
    """Run a scenario (module docstring) and return its :class:`~cascade_sim.timedomain.march.Result`.

    Only the outputs the scenario asks for (``[output] signals``, plus the displacements,
    lift and moment the summary reads) are formed, and the states only if ``states``
    (``Result.states`` is None otherwise): the march then skips every state that reaches
    none of them (exact, see :class:`~cascade_sim.timedomain.march.LinearMarcher`).
    """
    model = scen.model
    rotor = Rotor.from_model(model)
    source = make_source(model) if scen.aero else None
    fit = _fit(scen, rotor, source, _gust_k_max(scen, rotor, source)) if scen.aero else None
    check_scenario(scen, rotor, fit)
    if scen.of_kind("prescribed") or scen.clamped:
        if fit is None:
            raise ModelError("prescribed motion needs the aerodynamics (aero = true)", file=scen.file,
                             key="scenario.aero")
        return _prescribed(scen, rotor, fit)
    rubs = scen.of_kind("rub")
    _check_size(scen, rotor, fit, bool(rubs))
    sys = rotor_statespace(rotor, fit)
    stability = watch.warn_if_unstable(str(scen.file), sys.A, scen.duration)  # before marching
    T = scen.time
    U = scenario_signals(scen, rotor, list(sys.input_labels), T)
    x0 = initial_state(scen, rotor, list(sys.state_labels))
    progress = progress_bar(scen.name, quiet)
    if scen.of_kind("blade_loss") or scen.of_kind("surge"):
        return _structure_or_flow_change(scen, rotor, fit, sys, U, x0, progress, states)
    jumps = [d for d in scen.of_kind("impact") if "velocity" in d.params and d.params["start"] > 0]
    info = {"dt": scen.time_step, "n_states": sys.nstates, "fit": fit.summary() if fit else "no aerodynamics"}
    if rubs:
        if len(rubs) > 1:
            raise ModelError("only one rub per scenario", file=scen.file, key=f"disturbance[{rubs[1].index}]")
        if jumps:
            raise ModelError("velocity jumps after t = 0 cannot be combined with a rub yet", file=scen.file,
                             key=f"disturbance[{jumps[0].index}].start")
        stagger = model.aero.stagger if model.aero.stagger is not None else 0.0
        try:
            marcher = RubMarcher(sys, rotor, RubParameters.from_params(rubs[0].params, stagger), scen.time_step)
            res = marcher.run(T, U, x0, progress, outputs=requested_outputs(scen, rotor, list(sys.output_labels)),
                              states=states)
        except MarchError as exc:
            raise ModelError(str(exc), file=scen.file, key=f"disturbance[{rubs[0].index}].stiffness") from None
        res.info.update(info, stability=stability)
        return _finite(_linear(res, scen, rotor), scen)
    # a sharp-edged gust is a step: hold the gust inputs constant over a step (ZOH) so that the
    # step is not smeared into a one-step ramp; the other inputs keep the scenario's hold
    sharp = any(d.kind == "gust" and d.params["shape"] == "sharp" for d in scen.disturbances)
    hold = [("zoh" if (sharp and name.startswith("gust_w")) else scen.hold) for name in sys.input_labels]
    # a tuned rotor marches in travelling-wave coordinates (same result, O(N) a step)
    marcher = make_marcher(sys, scen.time_step, scen.hold if not sharp else hold, rotor.n_blades)
    # velocity jumps after t = 0: march in segments, adding the jump to the state
    cuts = sorted({int(round(d.params["start"] / scen.time_step)) for d in jumps})
    labels = list(sys.output_labels)
    want = requested_outputs(scen, rotor, labels)
    keep_states = states or bool(cuts)  # a jump needs the state at its instant
    Y = np.empty((len(want), T.size))
    X = np.empty((sys.nstates, T.size)) if keep_states else None
    start, x = 0, x0
    index = {name: i for i, name in enumerate(sys.state_labels)}
    for c in cuts + [T.size - 1]:
        if c > start:
            y, xs = marcher.run(U[:, start:c + 1], x, return_states=keep_states, outputs=want)
            Y[:, start:c + 1] = y
            if keep_states:
                X[:, start:c + 1] = xs
                x = xs[:, -1].copy()
        for d in jumps:
            if int(round(d.params["start"] / scen.time_step)) == c and c < T.size - 1:
                for b in d.params["blades"]:
                    x[index[f"blade_{DOF_NAME[d.params['dof']]}_dot[{b}]"]] += d.params["velocity"]
        start = c
    if progress:
        progress(1, 1)
    info.update(path=getattr(marcher, "path", ""), kernel=getattr(marcher, "kernel", ""), stability=stability)
    return _finite(_linear(Result(T, Y, [labels[i] for i in want], X if states else None, list(sys.state_labels),
                                  U, list(sys.input_labels), info=info), scen, rotor), scen)


def pre_march_checks(scen: sc.Scenario, rotor: Rotor) -> dict:
    """The checks made before marching, for ``cosim`` (which marches an FMU): the scenario's fit,
    its range warnings (:func:`~cascade_sim.validity.check_scenario`) and the operating point's
    stability (:func:`~cascade_sim.timedomain.watch.warn_if_unstable`), as ``simulate`` makes them.

    Returns
    -------
    dict
        :func:`~cascade_sim.timedomain.watch.operating_point_stability`.
    """
    fit = _fit(scen, rotor, make_source(scen.model), _gust_k_max(scen, rotor))
    check_scenario(scen, rotor, fit)
    return watch.warn_if_unstable(str(scen.file), rotor_statespace(rotor, fit).A, scen.duration)


def _linear(res: Result, scen: sc.Scenario, rotor: Rotor) -> Result:
    """The record cut where a blade leaves the linear range (:func:`cascade_sim.timedomain.watch.linear_range_stop`)."""
    bounds = watch.linear_bounds(rotor, scen.limits.get("linear_range"))
    with np.errstate(invalid="ignore"):
        return watch.linear_range_stop(res, rotor, bounds, str(scen.file))


def _structure_or_flow_change(scen: sc.Scenario, rotor: Rotor, fit, sys, U: NDArray, x0: NDArray, progress,
                              states: bool) -> Result:
    """A blade loss (:mod:`cascade_sim.timedomain.bladeloss`: the structure switches) or a surge
    (:mod:`cascade_sim.timedomain.surge`: the flow velocity varies, the LPV march)."""
    if scen.of_kind("blade_loss"):
        res = run_blade_loss(scen, rotor, fit, U, x0, progress, states)
    else:
        res = run_surge(scen, rotor, fit, sys, U, x0, progress, states)
    res.info.update(dt=scen.time_step, fit=fit.summary() if fit else "no aerodynamics")
    return _finite(res, scen)


def _finite(res: Result, scen: sc.Scenario) -> Result:
    """A result with NaN or inf (an overflow the input ranges did not prevent) is an error,
    never a CSV with NaN columns."""
    bad = ~np.all(np.isfinite(res.outputs), axis=1)
    if np.any(bad):
        name = res.output_labels[int(np.flatnonzero(bad)[0])]
        t = res.time[int(np.flatnonzero(~np.isfinite(res.outputs[np.flatnonzero(bad)[0]]))[0])]
        raise ModelError(f"the response overflowed: output {name} is not finite from t = {t:.6g} s "
                         "(disturbance amplitudes or an unstable model far beyond its validity; "
                         "reduce them or the duration)", file=scen.file, key="scenario.duration")
    return res


# ---------------------------------------------------------------------------- summary
def growth_rate(t: NDArray, y: NDArray) -> float:
    """Exponential growth (> 0) or decay (< 0) rate (1/s) of an oscillation: a least-squares
    line through the log of its successive peak magnitudes in the second half of the record."""
    half = t.size // 2
    yy = np.abs(y[half:])
    tt = t[half:]
    pk = np.flatnonzero((yy[1:-1] > yy[:-2]) & (yy[1:-1] >= yy[2:])) + 1
    if pk.size < 3 or np.any(yy[pk] <= 0):
        return float("nan")
    return float(np.polyfit(tt[pk], np.log(yy[pk]), 1)[0])


def summary(res: Result, rotor: Rotor) -> list[dict]:
    """Per blade: peak displacement per DOF, peak lift and moment, growth rate of the largest DOF."""
    rows = []
    for i in range(rotor.n_blades):
        row = {"blade": i}
        for d in rotor.dofs:
            s = DOF_NAME[d]
            name = f"blade_{s}[{i}]"
            if name in res.output_labels:
                y = res.output(name)
                row[f"peak_{s}"] = float(np.max(np.abs(y)))
                row[f"growth_rate_{s}"] = growth_rate(res.time, y)
        for f in ("lift", "moment", "contact_normal"):
            name = f"{f}[{i}]"
            if name in res.output_labels:
                row[f"peak_{f}"] = float(np.max(np.abs(res.output(name))))
        rows.append(row)
    return rows
