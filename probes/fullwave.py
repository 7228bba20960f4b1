"""Probe 3: every wave refitted on table points + operator rows (all waves) across k_c9 ± 0.04; side effects."""
import sys, os, time, pickle, warnings, dataclasses
import numpy as np
sys.path.insert(0, os.path.dirname(__file__))
from cut9 import context, guesses, evaluate, CASES
from cascade_sim import statespace as ss
from cascade_sim.rfa import poles as rp
from cascade_sim.verification.compressible import statespace_against_g

rotor, src, op, cuts = context()
g = guesses(rotor, src)
K9 = g[0.495][1]
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    base = ss.fit_rotor_aero(rotor, src, cache=False)
m = base.motion
ek, er = pickle.load(open("/tmp/cutfit_allwaves_0.001_0.04.pkl", "rb"))
er = er[..., :rotor.n_dof]
keep = np.min(np.abs(ek[:, None] - m.k[None, :]), axis=1) > 1e-4
k = np.concatenate([m.k, ek[keep]]); d = np.concatenate([m.data, er[keep]])
o = np.argsort(k); k, d = k[o], d[o]

def run(tag, tol, W, sig, mp, kk=k, dd=d):
    w = None if W == 0 else 1 + W * np.exp(-((kk - K9) / sig) ** 2)
    t0 = time.process_time()
    try:
        f = rp.fit_waves(kk, dd, A0=m.A0, tol=tol, max_poles=mp, weights=w, damping_floor=m.info["damping_floor"])
    except Exception as ex:
        print(tag, "failed", str(ex)[:150], flush=True); return
    t = time.process_time() - t0
    fit = dataclasses.replace(base, motion=f)
    res = evaluate(fit, rotor, op, g)
    sg = statespace_against_g(rotor, src, fit, (0.3, 0.5, 0.7, 1.2), cuts)
    clear = [(c["k_ref"], c["dzeta"][~c["near"]].max(), c["dfreq"][~c["near"]].max(), int((~c["near"]).sum())) for c in sg]
    print(f"{tag}: motion fit {t:.1f}s CPU, states/blade {f.n_states}, poles {f.poles_per_wave.tolist()}", flush=True)
    print("   cut-off modes vs branch_reference (w0.04,o5): " + " | ".join(
        f"kR {kr}: dz {a:.2e} df {b:.2e}" for kr, (a, b, c_, d_) in res.items()), flush=True)
    print("   clear modes vs g-method (max dz, df, n): " + " | ".join(f"{a}: {b:.2e} {c_:.2e} ({n})" for a, b, c_, n in clear), flush=True)

if __name__ == "__main__":
    t0 = time.process_time()
    run("table only, fit_waves refit tol 0.01", 0.01, 0, 0.03, 24, m.k, m.data)
    for tol, W, mp in ((0.01, 0, 24), (0.01, 100, 24), (0.005, 0, 40), (0.005, 100, 40), (0.0035, 0, 40)):
        run(f"+op tol {tol} W {W}", tol, W, 0.03, mp)
