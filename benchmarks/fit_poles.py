"""Benchmark: the cost of the complex-pole fit (issue 22) against p-k solves of the same rotor.

For fan14 (the seed's supersonic fan, shipped table) and compressor24_m07 (subsonic operator,
M 0.7, 2 DOF, mistuned): the time of ``fit_rotor_aero(method="poles")`` (motion and gust,
data evaluation included), of ``roger-opt`` (today's family, for scale), and of one p-k solve
at the model's velocity (``cascade_sim.flutter.pk``), in interleaved repeats on one core
(OPENBLAS_NUM_THREADS=1); the median of each, wall and process CPU time (on a shared, loaded
machine the wall time includes waiting for a core; the CPU ratio is the steadier one).  The
issue asks fan14 ≤ 5×, compressor24_m07 ≤ 10× "one p-k solve"; three readings of that are
measured for both, in the same interleaved run:

1. ``fit / p-k``: one p-k solve at the model's velocity, in process (the original reading);
2. ``fit / sweep``: an in-process p-k sweep over the flutter sweep ``make demo`` runs
   (``cascade-sim flutter --sweep-velocity 0.1U:1.6U:0.05U``, 31 velocities, the flutter
   point refined; ``cascade_sim.stability.flutter.sweep``);
3. ``command``: ``cascade-sim fit models/fan14.toml`` against ``cascade-sim flutter
   models/fan14.toml`` (one p-k at the model's velocity, what issue 26 timed as "p-k on
   models/fan14.toml"), each a fresh process with ``CASCADE_SIM_NO_FIT_CACHE=1``, the CPU
   time of the child (interpreter start and imports included).

Printed as a Markdown table with the state counts, ending with a line of name=value pairs.
The fit cache (:mod:`cascade_sim.fitcache`) is bypassed (``cache=False``): a repeat would
otherwise load the first repeat's fit.

Run: ``PYTHONPATH=src .venv/bin/python benchmarks/fit_poles.py [repeats]``
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import resource  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from cascade_sim import statespace as ss  # noqa: E402
from cascade_sim.aero import make_source  # noqa: E402
from cascade_sim.api.core import check_sweep  # noqa: E402
from cascade_sim.config import load_model  # noqa: E402
from cascade_sim.stability.flutter import pk, sweep  # noqa: E402
from cascade_sim.rotor import Rotor  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"


def _time(fn):
    t, c = time.perf_counter(), time.process_time()
    out = fn()
    return (time.perf_counter() - t, time.process_time() - c), out


def _command(*args: str) -> tuple[float, float]:
    """(wall, child CPU) of ``python -m cascade_sim.cli ARGS`` in a fresh process, no fit cache."""
    env = dict(os.environ, CASCADE_SIM_NO_FIT_CACHE="1", MPLBACKEND="Agg")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src")] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "cascade_sim.cli", *args, "--quiet"], env=env, check=True,
                   cwd=ROOT, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _med(x, i):
    return float(np.median([t[i] for t in x]))


def main(repeats: int = 3) -> None:
    rows, pairs, extra = [], [], []
    for name, limit in (("fan14", 5.0), ("compressor24_m07", 10.0)):
        path = MODELS / f"{name}.toml"
        m = load_model(path)
        rotor = Rotor.from_model(m)
        more = True                            # the sweep and command readings, both models
        if more:
            u = m.flow.velocity
            U = check_sweep(f"{0.1 * u:.6g}:{1.6 * u:.6g}:{0.05 * u:.6g}", m)
        t_fit, t_roger, t_pk, t_sweep, c_fit, c_pk = [], [], [], [], [], []
        fit = None
        for _ in range(repeats):            # interleaved: fit, roger-opt, p-k, sweep, commands, ...
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                src = make_source(m)         # a fresh source: no cached coefficients
                dt, fit = _time(lambda: ss.fit_rotor_aero(rotor, src, method="poles", cache=False))
                t_fit.append(dt)
                src = make_source(m)
                t_roger.append(_time(lambda: ss.fit_rotor_aero(rotor, src, method="roger-opt", cache=False))[0])
                src = make_source(m)
                t_pk.append(_time(lambda: pk(rotor, src))[0])
                if more:
                    src = make_source(m)
                    t_sweep.append(_time(lambda: sweep(rotor, src, U, "pk"))[0])
                    c_fit.append(_command("fit", str(path)))
                    c_pk.append(_command("flutter", str(path)))
        f, r, p = (_med(x, 0) for x in (t_fit, t_roger, t_pk))
        fc, pc = (_med(x, 1) for x in (t_fit, t_pk))
        states = rotor.n_blades * (2 * rotor.n_dof + fit.n_lag_states)
        rows.append((name, f, r, p, f / p, fc / pc, limit, fit.n_lag_states, states,
                     max(fit.motion.wave_error.max(), fit.gust.wave_error.max())))
        pairs += [f"{name}_fit_over_pk={f / p:.3g}", f"{name}_cpu_fit_over_pk={fc / pc:.3g}",
                  f"{name}_states={states}"]
        if more:
            sc, cf, cp = _med(t_sweep, 1), _med(c_fit, 1), _med(c_pk, 1)
            extra.append((name, fc, pc, sc, cf, cp, len(U)))
            pairs += [f"{name}_cpu_fit_over_sweep={fc / sc:.3g}", f"{name}_cmd_fit_over_flutter={cf / cp:.3g}"]
    print("# complex-pole fit cost against one p-k solve (median of %d interleaved repeats, 1 thread)\n" % repeats)
    print("| model | poles fit (s) | roger-opt fit (s) | p-k (s) | fit / p-k | fit / p-k (CPU) | asked | "
          "lag states/blade | rotor states | worst wave error |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for n, f, r, p, ratio, cratio, lim, spb, st, err in rows:
        print(f"| {n} | {f:.3g} | {r:.3g} | {p:.3g} | {ratio:.3g} | {cratio:.3g} | ≤ {lim:g} | {spb} | {st} | "
              f"{err:.3g} |")
    print("\n# the readings of \"one p-k solve\" (CPU s, same run)\n")
    print("| model | fit (in process) | one p-k | fit / one p-k | p-k sweep (velocities) | fit / sweep | "
          "`cascade-sim fit` | `cascade-sim flutter` | command / command |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for n, fc, pc, sc, cf, cp, nu in extra:
        print(f"| {n} | {fc:.3g} | {pc:.3g} | {fc / pc:.3g} | {sc:.3g} ({nu}) | {fc / sc:.3g} | {cf:.3g} | {cp:.3g} | "
              f"{cf / cp:.3g} |")
    print()
    print(" ".join(pairs))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
