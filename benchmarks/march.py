"""Time-marching benchmark: our exact march against the obvious peers, measured in one run.

1. A 36-blade 2-DOF flat-plate-cascade rotor (mistuned) with 4 lags (motion fit) and an impact
   on one blade, 2·10⁴ steps: `cascade_sim.march` (set-up and run timed separately, all 216
   outputs and the 72 displacements, each total its own set-up from scratch plus its run; the
   set-up of both output sets on one marcher, which earlier sessions counted for both, is shown too) vs `control.forced_response` (both exact: FOH) and vs
   `scipy.integrate.solve_ivp` (DOP853, rtol 1e-8), errors against our march (exact), and the
   limit: one real GEMM forming the requested outputs from the states (C_req · X).
2. The casing rub on a 12-blade rotor: `RubMarcher` (compiled kernel, and its Python loop) vs
   python-control `input_output_response` on the same contact law (an `nlsys`), 0.01 s.
3. Cost per step for N = 12, 36, 72, 144 blades, tuned and mistuned, with the fitted exponent,
   the largest excess over the fitted trend, and the path (modal / schur / travelling-wave).
4. The shipped `scenarios/casing_rub.toml` end to end (`simulate`, fit included); with
   ``--baseline SRC`` (a checkout's ``src`` directory, e.g. main's before this change) the same
   is timed on that code in a subprocess, interleaved, for the speed-up.
5. The compressible fan14 case (issue 22's complex-pole fit of fan14's table, ``--compressible-method
   NAME``, default ``auto``): march vs its own GEMM limit, and the mistuned cost per step from 12
   to 144 blades on fan14-type rotors (fan14's poles per wave regridded to N waves).
6. If ``benchmarks/pk.py`` / ``benchmarks/fmu_step.py`` exist, their ``measure()`` results.

Every method is timed in at least three interleaved repeats (best kept) on this process's CPU
time (``CLOCK``; ``BENCH_CLOCK=wall`` for the wall clock), OPENBLAS_NUM_THREADS=1 recommended.  Prints Markdown tables and ends with one line of name=value pairs.
The march-vs-limit ratios are the median of paired run/limit rounds (``paired_ratio``).
Run: ``python benchmarks/march.py [--quick] [--baseline /path/to/src] [--compressible-method NAME]
[--only linear,rub,scaling,scenario,compressible,other] [--scenario-repeats N]``.
"""

from __future__ import annotations

import importlib.util
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import control as ct
import numpy as np
from scipy.integrate import solve_ivp

from cascade_sim import _kernels
from cascade_sim import march as march_mod
from cascade_sim import statespace as ss
from cascade_sim.aero import make_source
from cascade_sim.config import model_from_dict
from cascade_sim.contact import RubMarcher, RubParameters
from cascade_sim.march import LinearMarcher, make_marcher
from cascade_sim.rotor import Rotor

HERE = Path(__file__).resolve().parent
REPEATS = 3


def rotor_model(n: int, mistuned: bool):
    d = {"rotor": {"blades": n},
         "blade": {"dofs": ["bending", "torsion"], "semi_chord": 0.04, "mass_ratio": 120.0, "elastic_axis": -0.2,
                   "static_unbalance": 0.1, "radius_of_gyration": 0.5, "bending_frequency": 120.0,
                   "torsion_frequency": 310.0, "structural_damping": 0.004},
         "flow": {"density": 1.2, "velocity": 150.0},
         "aero": {"model": "flat_plate_cascade", "gap_chord": 0.9, "stagger": 45.0}}
    if mistuned:
        rng = np.random.default_rng(n)
        d["mistuning"] = {"stiffness": (0.02 * rng.standard_normal(n)).tolist()}
    m = model_from_dict(d)
    return m, Rotor.from_model(m), make_source(m)


#: the clock of every in-process timing: this process's CPU time.  On a shared machine the wall
#: clock also counts the time other processes hold the core (here it swung 3× between rounds);
#: every method timed here is single-threaded (OPENBLAS_NUM_THREADS=1), so its CPU time is its
#: cost.  ``BENCH_CLOCK=wall`` times the wall clock instead.
CLOCK = time.perf_counter if os.environ.get("BENCH_CLOCK") == "wall" else time.process_time


def timed(f):
    t0 = CLOCK()
    out = f()
    return CLOCK() - t0, out


def interleaved(methods: dict, repeats: int = REPEATS, times: dict | None = None) -> tuple[dict, dict]:
    """Best time of each method over ``repeats`` rounds, the methods interleaved in every round;
    also the last result of each (every round's times appended to ``times`` if given)."""
    best = {k: math.inf for k in methods}
    out = {}
    for _ in range(repeats):
        for k, f in methods.items():
            t, out[k] = timed(f)
            best[k] = min(best[k], t)
            if times is not None:
                times.setdefault(k, []).append(t)
    return best, out


LIMIT_REPEATS = 11


def paired_ratio(run, limit, repeats: int = LIMIT_REPEATS) -> tuple[float, float, float]:
    """Median over ``repeats`` rounds of run time / limit time, the two timed back to back in
    each round (alternating which goes first), so that a load change on the shared machine
    hits both; returns (median ratio, median run time, median limit time)."""
    tr, tl, ratio = [], [], []
    for i in range(repeats):
        if i % 2:
            b, _ = timed(limit)
            a, _ = timed(run)
        else:
            a, _ = timed(run)
            b, _ = timed(limit)
        tr.append(a)
        tl.append(b)
        ratio.append(a / b)
    return float(np.median(ratio)), float(np.median(tr)), float(np.median(tl))


def impact_input(sys, T, blade=0):
    U = np.zeros((sys.ninputs, T.size))
    tau = (T - 0.002) / 5e-4
    U[sys.input_labels.index(f"force_h[{blade}]")] = np.where((tau >= 0) & (tau <= 1), 2000 * np.sin(np.pi * tau), 0)
    return U


def fresh_setup(sys, dt):
    """A marcher from scratch (the decomposition cache emptied) and its first plan."""
    march_mod._FORMS.clear()
    return LinearMarcher(sys, dt, "foh")


def linear_section(quick: bool, results: dict) -> None:
    n_blades, steps, dt = 36, (4000 if quick else 20000), 2e-5
    m, rotor, src = rotor_model(n_blades, True)
    fit = ss.fit_rotor_aero(rotor, src, "roger-opt", 4)
    sys = ss.rotor_statespace(rotor, fit)
    T = dt * np.arange(steps + 1)
    U = impact_input(sys, T)
    labels = list(sys.output_labels)
    disp = [i for i, s in enumerate(labels) if s.startswith(("blade_h[", "blade_alpha["))]
    C = np.asarray(sys.C)
    rng = np.random.default_rng(0)
    Xr = rng.standard_normal((sys.nstates, T.size))  # any states: the limit is the GEMM's cost
    holder = {}

    act = np.flatnonzero(np.any(U != 0, axis=1))

    def ours_setup(outputs, key):  # pruning, decomposition and step factors from scratch
        def f():
            mar = fresh_setup(sys, dt)
            mar.prepare(act, None, False, outputs)
            holder[key] = mar
        return f

    def ours_setup_both():  # one marcher serving both output sets (one eigen-decomposition)
        mar = fresh_setup(sys, dt)
        mar.prepare(act, None, False, None)
        mar.prepare(act, None, False, disp)

    def ours(idx, key):
        return lambda: holder[key].run(U, None, return_states=False, outputs=idx)

    A, B, D = (np.asarray(x) for x in (sys.A, sys.B, sys.D))

    def rhs(t, x):
        u = np.array([np.interp(t, T, U[i]) for i in act])
        return A @ x + B[:, act] @ u

    n_ivp = steps if quick else steps // 4  # solve_ivp is slow: time a quarter and scale
    methods = {
        "setup": ours_setup(None, "m"),
        "setup72": ours_setup(disp, "m72"),
        "setup_both": ours_setup_both,
        "run216": ours(None, "m"),
        "run72": ours(disp, "m72"),
        "limit216": lambda: C @ Xr,
        "limit72": lambda: C[disp] @ Xr,
        "forced_response": lambda: ct.forced_response(sys, T, U),
        "solve_ivp": lambda: solve_ivp(rhs, (0, T[n_ivp]), np.zeros(A.shape[0]), method="DOP853", rtol=1e-8,
                                       atol=1e-14, t_eval=T[:n_ivp + 1], max_step=dt * 4),
    }
    best, out = interleaved(methods)
    Y = out["run216"][0]
    mar = holder["m"]
    err_fr = np.max(np.abs(out["forced_response"].outputs - Y)) / np.max(np.abs(Y))
    sol = out["solve_ivp"]
    Yivp = C @ sol.y + D[:, act] @ U[act, :n_ivp + 1]
    err_ivp = np.max(np.abs(Yivp - Y[:, :n_ivp + 1])) / np.max(np.abs(Y[:, :n_ivp + 1]))
    err72 = np.max(np.abs(out["run72"][0] - Y[disp])) / np.max(np.abs(Y[disp]))
    t_ivp = best["solve_ivp"] * steps / n_ivp
    t216, t72 = best["setup"] + best["run216"], best["setup72"] + best["run72"]
    kept = next(iter(mar._plans.values()))["idx"].size
    mar.run(U, None, return_states=False)  # the 216-output plan's marched count
    marched = getattr(mar, "marched", kept)
    results["vs_forced_response"] = best["forced_response"] / t216
    results["vs_forced_response_72"] = best["forced_response"] / t72
    # sessions up to 8 counted one set-up of both output sets (one marcher) for both totals
    results["vs_forced_response_72_shared_setup"] = best["forced_response"] / (best["setup_both"] + best["run72"])
    results["vs_solve_ivp"] = t_ivp / t216
    # the limit, robustly: the median of paired run/limit ratios over many interleaved rounds
    vs_limit, med_run216, med_lim216 = paired_ratio(methods["run216"], methods["limit216"])
    vs_limit_72, med_run72, med_lim72 = paired_ratio(methods["run72"], methods["limit72"])
    results["vs_limit"] = vs_limit
    results["vs_limit_72"] = vs_limit_72
    print(f"## Linear march: {n_blades} blades, 2 DOF, mistuned, {sys.nstates} states, {steps} steps of {dt:g} s\n")
    print(f"path: {mar.path}, kernel: {mar.kernel} ({_kernels.status()}); states kept by the structural pruning: "
          f"{kept} of {sys.nstates} (the rest no input reaches), marched after the unobserved lag combinations "
          f"and unreached modes are removed: {marched}; best of {REPEATS} interleaved repeats\n")
    print("| method | setup [s] | run [s] | total [s] | ratio to ours (216 outputs) | max rel. error vs ours |")
    print("|---|---:|---:|---:|---:|---:|")
    print(f"| cascade_sim.march, 216 outputs | {best['setup']:.3f} | {best['run216']:.3f} | {t216:.3f} | 1 | — |")
    print(f"| cascade_sim.march, 72 displacements | {best['setup72']:.3f} | {best['run72']:.3f} | {t72:.3f} | "
          f"{t72 / t216:.2f} | {err72:.1e} |")
    print(f"| cascade_sim.march, set-up of both output sets on one marcher | {best['setup_both']:.3f} | — | — | — | — |")
    print(f"| limit: one GEMM C·X, 216 outputs × {sys.nstates} states | — | {best['limit216']:.3f} | — | "
          f"{best['limit216'] / t216:.2f} | — |")
    print(f"| limit: one GEMM C·X, 72 outputs | — | {best['limit72']:.3f} | — | {best['limit72'] / t216:.2f} | — |")
    print(f"| control.forced_response (exact, FOH) | — | — | {best['forced_response']:.3f} | "
          f"{results['vs_forced_response']:.1f} | {err_fr:.1e} |")
    print(f"| solve_ivp DOP853 rtol 1e-8 (scaled from {n_ivp} steps) | — | — | {t_ivp:.2f} | "
          f"{results['vs_solve_ivp']:.0f} | {err_ivp:.1e} |")
    print(f"\nforced_response / ours: {results['vs_forced_response']:.1f}× (216 outputs), "
          f"{results['vs_forced_response_72']:.1f}× (72; "
          f"{results['vs_forced_response_72_shared_setup']:.1f}× with the set-up of both output sets); run / limit, median of {LIMIT_REPEATS} paired "
          f"rounds: {results['vs_limit']:.2f} (216; medians {med_run216:.3f} s / {med_lim216:.3f} s), "
          f"{results['vs_limit_72']:.2f} (72; {med_run72:.3f} s / {med_lim72:.3f} s)")


def rub_section(quick: bool, results: dict) -> None:
    m, rotor, src = rotor_model(12, True)
    fit = ss.fit_rotor_aero(rotor, src, "roger-opt", 4)
    sys = ss.rotor_statespace(rotor, fit)
    rub = RubParameters.from_params({"rotor_speed": 6000.0, "blade_radius": 0.3, "zone_start": 10.0,
                                     "zone_extent": 40.0, "depth": 2.5e-4, "tip_clearance": 5e-5,
                                     "stiffness": 4e6, "damping": 0.05, "friction": 0.3,
                                     "slip_velocity": 0.1, "lean": 10.0}, 45.0)
    dt_r, dur = 1e-5, 0.01
    Tr = dt_r * np.arange(int(round(dur / dt_r)) + 1)
    Ur = np.zeros((sys.ninputs, Tr.size))
    marcher = RubMarcher(sys, rotor, rub, dt_r)
    L = marcher.L
    A_r, B_r = np.asarray(sys.A), np.asarray(sys.B)

    def upd(t, x, u, params):
        g = marcher.forces(x, t)[0]
        return A_r @ x + B_r @ (L @ g)

    nl = ct.nlsys(upd, None, inputs=0, states=sys.nstates, outputs=sys.nstates, name="rub")
    x0 = np.zeros(sys.nstates)
    lib = _kernels.library()
    # ours: every output and the contact forces, no state history (input_output_response's
    # outputs are its 216 states; we form the 216 outputs)
    methods = {"python": lambda: marcher.run(Tr, Ur, x0, compiled=False, states=False),
               "io": lambda: ct.input_output_response(nl, Tr, 0, X0=x0, solve_ivp_kwargs={
                   "rtol": 1e-8, "atol": 1e-14, "max_step": dt_r})}
    if lib is not None:
        methods = {"compiled": lambda: marcher.run(Tr, Ur, x0, compiled=True, states=False), **methods}
    best, out = interleaved(methods)
    ours = "compiled" if lib is not None else "python"
    res = out[ours]
    iq = sys.state_labels.index("blade_alpha[0]")
    ya = res.output("blade_alpha[0]")
    err_io = np.max(np.abs(out["io"].states[iq] - ya)) / np.max(np.abs(ya))
    err_py = np.max(np.abs(out["python"].outputs - res.outputs)) / np.max(np.abs(res.outputs))
    results["vs_input_output_response"] = best["io"] / best[ours]
    results["rub_compiled_vs_python"] = best["python"] / best[ours]
    print(f"\n## Casing rub: 12 blades, {sys.nstates} states, {Tr.size - 1} steps of {dt_r:g} s "
          f"({sum(e['kind'] == 'contact onset' for e in res.events)} contact onsets)\n")
    print("| method | time [s] | ratio to ours | max rel. difference |")
    print("|---|---:|---:|---:|")
    print(f"| cascade_sim RubMarcher ({ours}) | {best[ours]:.3f} | 1 | — |")
    if lib is not None:
        print(f"| cascade_sim RubMarcher (Python loop) | {best['python']:.3f} | {best['python'] / best[ours]:.1f} | "
              f"{err_py:.1e} |")
    print(f"| control.input_output_response (RK45, rtol 1e-8) | {best['io']:.2f} | "
          f"{best['io'] / best[ours]:.0f} | {err_io:.1e} |")


def scaling_section(quick: bool, results: dict) -> None:
    sizes = (12, 36, 72) if quick else (12, 36, 72, 144)
    steps_s, dt = 2000, 2e-5
    print(f"\n## Cost per step ({steps_s} steps, impact on one blade, every output kept; tuned rotors march in "
          f"travelling-wave coordinates; best of {REPEATS} runs)\n")
    print("| N | states | tuned setup [s] | tuned per step [µs] | mistuned setup [s] | mistuned per step [µs] | "
          "mistuned path (states marched) |")
    print("|---:|---:|---:|---:|---:|---:|---|")
    per = {"tuned": [], "mistuned": []}
    for n in sizes:
        row = [str(n)]
        for kind in ("tuned", "mistuned"):
            m, rotor, src = rotor_model(n, kind == "mistuned")
            fit = ss.fit_rotor_aero(rotor, src, "roger", 4)
            sys = ss.rotor_statespace(rotor, fit)
            T = dt * np.arange(steps_s + 1)
            U = impact_input(sys, T)
            march_mod._FORMS.clear()

            def setup():
                mar = make_marcher(sys, dt, "foh", n)  # travelling waves when tuned
                if hasattr(mar, "prepare"):
                    mar.prepare(np.flatnonzero(np.any(U != 0, axis=1)))
                return mar

            t_set, mar = timed(setup)
            t_run, _ = interleaved({"run": lambda: mar.run(U, None, return_states=False)})
            per[kind].append(t_run["run"] / steps_s)
            if kind == "tuned":
                row.append(str(sys.nstates))
            row += [f"{t_set:.2f}", f"{1e6 * t_run['run'] / steps_s:.1f}"]
            if kind == "mistuned":
                kept = mar.marched if hasattr(mar, "marched") else sys.nstates
                row.append(f"{mar.path} ({kept})")
        print("| " + " | ".join(row) + " |")
        sys_flush()
    for kind in per:
        p, c = np.polyfit(np.log(sizes), np.log(per[kind]), 1)
        results[f"exponent_{kind}"] = p
        results[f"trend_excess_{kind}"] = float(np.max(np.exp(np.log(per[kind]) - (p * np.log(sizes) + c))))
    print(f"\nfitted exponent of the per-step cost: tuned N^{results['exponent_tuned']:.2f}, "
          f"mistuned N^{results['exponent_mistuned']:.2f}; largest excess over the fitted trend: tuned "
          f"{results['trend_excess_tuned']:.2f}×, mistuned {results['trend_excess_mistuned']:.2f}× "
          "(set-up, an eigen-decomposition, is O(n³) and not included)")


_SCEN_CODE = """
import sys, time
import cascade_sim.simulation as S
from cascade_sim.scenario import load_scenario
fit_time = [0.0]
_fit = S._fit


def timed_fit(*a, **k):  # the aerodynamic fit, timed inside the same run
    t = time.process_time()
    out = _fit(*a, **k)
    fit_time[0] += time.process_time() - t
    return out


S._fit = timed_fit
scen = load_scenario(sys.argv[1])
t = time.process_time()
S.simulate(scen)
print(time.process_time() - t, fit_time[0])
"""


def scenario_section(baseline: str | None, results: dict) -> None:
    path = str(HERE.parent / "scenarios" / "casing_rub.toml")
    src = str(HERE.parent / "src")
    import tempfile

    # "ours": the fit cache off (every run fits); "ours_cached": a second run, the fit loaded from
    # the cache (cascade_sim.fitcache) that a first, untimed run filled in a fresh folder
    cache = tempfile.mkdtemp(prefix="bench_fit_cache_")
    codes = {"ours": src, "ours_cached": src}
    if baseline:
        codes["baseline"] = baseline

    def run(code_src, key="ours"):  # a fresh process each time, timed inside (no start-up, no import)
        env = dict(os.environ, PYTHONPATH=code_src, CASCADE_SIM_FIT_CACHE_DIR=cache)
        if key != "ours_cached":
            env["CASCADE_SIM_NO_FIT_CACHE"] = "1"
        else:
            env.pop("CASCADE_SIM_NO_FIT_CACHE", None)
        out = subprocess.run([sys.executable, "-c", _SCEN_CODE, path], env=env, capture_output=True, text=True)
        if out.returncode:
            raise RuntimeError(out.stderr)
        total, fit = map(float, out.stdout.strip().splitlines()[-1].split())
        return total, fit

    best = {k: (math.inf, math.inf) for k in codes}
    fits = {k: [] for k in codes}
    repeats = int(sys.argv[sys.argv.index("--scenario-repeats") + 1]) if "--scenario-repeats" in sys.argv else REPEATS
    run(src, "ours_cached")  # fills the cache (untimed)
    for _ in range(repeats):
        for k, c in codes.items():
            total, fit = run(c, k)
            fits[k].append((fit, total - fit))
            if total < best[k][0]:
                best[k] = (total, fit)
    import shutil

    shutil.rmtree(cache, ignore_errors=True)
    print(f"\n## Shipped scenario casing_rub.toml end to end (`simulate`, fit included; best of {repeats}, "
          "interleaved, each in a fresh process)\n")
    print("| code | total [s] | aerodynamic fit [s] | the rest: model, march, outputs [s] |")
    print("|---|---:|---:|---:|")
    for k, (total, fit) in best.items():
        name = {"ours": "this branch, fit cache off", "ours_cached": "this branch, second run (fit from the cache)"}
        print(f"| {name.get(k, 'baseline ' + str(baseline))} | {total:.2f} | {fit:.2f} | {total - fit:.3f} |")
    if baseline:
        (to, fo), (tb, fb), (tc, _) = best["ours"], best["baseline"], best["ours_cached"]
        results["casing_rub_speedup"] = tb / to
        results["casing_rub_speedup_cached"] = tb / tc
        results["casing_rub_speedup_no_fit"] = (tb - fb) / (to - fo)
        print(f"\nspeed-up end to end: {tb / to:.2f}× (fitting), {tb / tc:.2f}× (second run, fit cached); "
              f"of everything but the fit: {(tb - fb) / (to - fo):.1f}×")
        results["casing_rub_fit_speedup"] = fb / fo
        results["casing_rub_fit_over_rest"] = fo / (to - fo)
        results["casing_rub_fit_over_rest_baseline"] = fb / (tb - fb)
        print(f"the fit: {fb / fo:.2f}× cheaper ({100 * (1 - fo / fb):.0f} %); fit ÷ the rest of the run "
              f"{fo / (to - fo):.2f} (baseline {fb / (tb - fb):.2f})")
        med = {k: (float(np.median([f for f, _ in v])), float(np.median([r for _, r in v]))) for k, v in fits.items()}
        pair = [b[0] / o[0] for b, o in zip(fits["baseline"], fits["ours"])]
        results["casing_rub_fit_speedup_median"] = med["baseline"][0] / med["ours"][0]
        results["casing_rub_fit_over_rest_median"] = med["ours"][0] / med["ours"][1]
        print(f"medians of {repeats}: fit {med['baseline'][0]:.3f} → {med['ours'][0]:.3f} s "
              f"({100 * (1 - med['ours'][0] / med['baseline'][0]):.0f} % cheaper; paired ratio median "
              f"{np.median(pair):.2f}×, {min(pair):.2f}–{max(pair):.2f}×), fit ÷ the rest "
              f"{med['baseline'][0] / med['baseline'][1]:.2f} → {med['ours'][0] / med['ours'][1]:.2f}")


def regrid_wave_fit(f, n_blades: int):
    """A fit of fan14's kind for ``n_blades`` blades, from fan14's complex-pole fit ``f``
    (:class:`cascade_sim.rfa.poles.WaveFit`, 14 waves): wave n takes the poles, residues and
    polynomial terms of fan14's wave nearest in interblade phase, j = round(14 n/N), for
    n ≤ N/2, and wave N - n their complex conjugates (the realness condition), so the
    realisation is real, per blade as large as fan14's (same poles per wave, same padding),
    and in blade coordinates block circulant.  A stand-in for a refit at N blades (whose
    operator costs ~1 s per k): the cost of a step depends on the sizes and structure, not
    on the values."""
    import dataclasses

    N0 = f.n_waves
    src = [None] * n_blades
    for n in range(n_blades // 2 + 1):
        j = int(round(N0 * n / n_blades)) % N0
        src[n] = (j, False)
        if (-n) % n_blades != n:
            src[n_blades - n] = (j, True)
    cj = lambda x, c: np.conj(x) if c else np.array(x)  # noqa: E731
    take = lambda X: np.stack([cj(X[j], c) for j, c in src])  # noqa: E731
    return dataclasses.replace(
        f, data=np.stack([cj(f.data[:, j], c) for j, c in src], axis=1), A0=take(f.A0), A1=take(f.A1),
        A2=take(f.A2), poles=[cj(f.poles[j], c) for j, c in src], residues=[cj(f.residues[j], c) for j, c in src],
        check=None)


def compressible_fan14_section(method: str | None, quick: bool, results: dict) -> None:
    """Issue 26 item 1, second sentence: the march on the compressible fan14 state space
    (issue 22's complex-pole fit family: fan14's table fitted with ``method``, default
    ``auto``, 546 states), run / its own GEMM limit (goal ≤ 2×), and the mistuned
    per-step cost from 12 to 144 blades (goal: exponent ≤ 2.0, no cliff) on fan14-type
    rotors (:func:`regrid_wave_fit`: fan14's poles per wave on N blades, ±2 % stiffness
    mistuning), every output, an impact on one blade."""
    import dataclasses
    import warnings

    from cascade_sim.config import load_model
    from cascade_sim.statespace_poles import WaveRotorFit

    method = method or "auto"
    m14 = load_model(HERE.parent / "models" / "fan14.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the table's between-points notes
        fit14 = ss.fit_rotor_aero(Rotor.from_model(m14), make_source(m14), method)
    print(f"\n## Compressible fan14 (fit {method}: {type(fit14).__name__}): march vs its GEMM limit, cost per "
          "step\n")
    if not isinstance(fit14, WaveRotorFit):
        print(f"skipped: the fit is {type(fit14).__name__}, not the complex-pole family")
        return
    steps, dt = (1000 if quick else 2000), 2e-5
    sizes = (12, 36) if quick else (12, 14, 36, 72, 144)
    print("| N | states | setup [s] | path (states marched) | per step [µs] | run / GEMM limit (median of paired "
          "rounds) |")
    print("|---:|---:|---:|---|---:|---:|")
    per, ns = [], []
    for n in sizes:
        m = dataclasses.replace(m14, blades=n, mass_mistuning=np.zeros(n),
                                stiffness_mistuning=0.02 * np.random.default_rng(n).standard_normal(n))
        rotor = Rotor.from_model(m)
        fit = fit14 if n == 14 else dataclasses.replace(
            fit14, n_blades=n, motion=regrid_wave_fit(fit14.motion, n), gust=regrid_wave_fit(fit14.gust, n))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sys_c = ss.rotor_statespace(rotor, fit)
        T = dt * np.arange(steps + 1)
        U = impact_input_alpha(sys_c, T)
        march_mod._FORMS.clear()
        mar = LinearMarcher(sys_c, dt, "foh")
        t_set, _ = timed(lambda: mar.prepare(np.flatnonzero(np.any(U != 0, axis=1)), None, False, None))
        mar.run(U, None, return_states=False)
        C = np.asarray(sys_c.C)
        Xr = np.random.default_rng(0).standard_normal((sys_c.nstates, T.size))
        ratio, t_run, _ = paired_ratio(lambda: mar.run(U, None, return_states=False), lambda: C @ Xr, 5)
        if n != 14:
            per.append(t_run / steps)
            ns.append(n)
        print(f"| {n}{' (fan14 itself)' if n == 14 else ''} | {sys_c.nstates} | {t_set:.1f} | {mar.path} "
              f"({mar.marched}) | {1e6 * t_run / steps:.1f} | {ratio:.2f} |")
        sys_flush()
        if n == 14:
            results["compressible_vs_limit"] = ratio
    if len(per) > 1:
        p, c = np.polyfit(np.log(ns), np.log(per), 1)
        results["compressible_exponent_mistuned"] = float(p)
        results["compressible_trend_excess"] = float(np.max(np.exp(np.log(per) - (p * np.log(ns) + c))))
        print(f"\nfitted exponent of the mistuned per-step cost over N = {ns}: N^{p:.2f}; largest excess over "
              f"the trend {results['compressible_trend_excess']:.2f}× (set-up, an eigen-decomposition, is O(n³) "
              "and not included)")


def impact_input_alpha(sys, T, blade=0):
    """A half-sine moment pulse on one blade (the torsion-only fan)."""
    U = np.zeros((sys.ninputs, T.size))
    tau = (T - 0.002) / 5e-4
    U[sys.input_labels.index(f"force_alpha[{blade}]")] = np.where((tau >= 0) & (tau <= 1), 200 * np.sin(np.pi * tau), 0)
    return U


def other_measures(results: dict) -> None:
    for fname, key in (("pk.py", "pk_vs_fixed_k"), ("fmu_step.py", "fmu_vs_march")):
        p = HERE / fname
        if not p.exists():
            continue
        spec = importlib.util.spec_from_file_location(f"_bench_{p.stem}", p)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        vals = mod.measure()
        v = vals.get(key)
        if v is not None and math.isfinite(v):
            results[key] = float(v)
        print(f"\n{fname}: " + ", ".join(f"{k} = {v:.3g}" for k, v in vals.items()))


SECTIONS = ("linear", "rub", "scaling", "scenario", "compressible", "other")


def main(quick: bool = False, baseline: str | None = None, compressible: str | None = None,
         only: tuple = SECTIONS) -> dict:
    results: dict = {}
    if "linear" in only:
        linear_section(quick, results)
        sys_flush()
    if "rub" in only:
        rub_section(quick, results)
        sys_flush()
    if "scaling" in only:
        scaling_section(quick, results)
        sys_flush()
    if not quick and "scenario" in only:
        scenario_section(baseline, results)
    if "compressible" in only:
        compressible_fan14_section(compressible, quick, results)
        sys_flush()
    if "other" in only:
        other_measures(results)
    print(" ".join(f"{k}={v:.3g}" for k, v in results.items() if math.isfinite(v)))
    return results


def sys_flush():
    sys.stdout.flush()


if __name__ == "__main__":
    base = sys.argv[sys.argv.index("--baseline") + 1] if "--baseline" in sys.argv else None
    comp = sys.argv[sys.argv.index("--compressible-method") + 1] if "--compressible-method" in sys.argv else None
    only = tuple(sys.argv[sys.argv.index("--only") + 1].split(",")) if "--only" in sys.argv else SECTIONS
    main(quick="--quick" in sys.argv, baseline=base, compressible=comp, only=only)
