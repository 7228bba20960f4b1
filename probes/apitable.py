"""Probe 5 (public API): the table with operator rows (all 36 phases) every STEP on k_c9 ± HALF, fitted by
fit_rotor_aero with tol / max_poles / band weights; wave 9 at 0.495 vs the 9-reference ensemble, the other
cut-off modes vs branch_reference, the 13 clear modes vs the g-method."""
import sys, os, time, pickle, copy, warnings, itertools
import numpy as np
sys.path.insert(0, os.path.dirname(__file__))
from cut9 import context, guesses, evaluate
from cascade_sim import statespace as ss
from cascade_sim.aero.table import AeroTable
from cascade_sim.errors import AeroError
from cascade_sim.verification.compressible import statespace_against_g

rotor, src, op, cuts = context()
g = guesses(rotor, src)
K9 = g[0.495][1]
STEP, HALF = 1e-3, 0.04

def op_rows():
    f = f"/tmp/cutfit_rows36_{STEP}_{HALF}.pkl"
    if os.path.exists(f):
        return pickle.load(open(f, "rb"))
    i = np.arange(-int(HALF / STEP), int(HALF / STEP)) + 0.5
    ks = K9 + STEP * i
    ks = ks[np.min(np.abs(ks[:, None] - src.k[None, :]), axis=1) > 1e-4]
    ops = [op]
    for tol in (5e-3, 2e-2):
        o = copy.copy(op); o.tol = tol; ops.append(o)
    keep, rows = [], []
    t0 = time.process_time()
    for kk in ks:
        for o in ops:
            try:
                rows.append(np.asarray(o.k2l(src.beta, np.array([kk])))[:, 0]); keep.append(kk); break
            except AeroError:
                continue
    print(f"operator rows: {len(keep)} of {ks.size} k, {time.process_time() - t0:.0f}s CPU", flush=True)
    out = (np.array(keep), np.stack(rows, axis=1))
    pickle.dump(out, open(f, "wb"))
    return out

def table_plus():
    kk, q = op_rows()
    k = np.concatenate([src.k, kk]); o = np.argsort(k)
    q0 = np.asarray(src.k2l(src.beta, src.k))
    data = np.concatenate([q0, q], axis=1)[:, o]
    return AeroTable(src.beta, k[o], data, elastic_axis=src.elastic_axis, gust_reference=src.gust_reference,
                     convention="k2l", source="fan14 + operator rows")

from splice2 import REFS, r, z

def run(tag, source, **opt):
    t0 = time.process_time()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fit = ss.fit_rotor_aero(rotor, source, cache=False, method="poles", **opt)
    except Exception as ex:
        print(tag, "failed:", str(ex)[:150], flush=True); return
    t = time.process_time() - t0
    ev = np.linalg.eigvals(np.asarray(ss.rotor_statespace(r, fit).A)) / r.omega_ref
    s = ev[np.argmin(np.abs(ev - REFS[4]))]
    dz = np.abs(z(s) - z(REFS)); df = np.abs(s.imag / REFS.imag - 1)
    res = evaluate(fit, rotor, op, g, cases=((0.3, 11), (0.7, 7), (1.2, 2)))
    out = f"{tag:34s} fit {t:4.1f}s st/bl {fit.motion.n_states}: w9@0.495 dz med {np.median(dz):.2e} max {dz.max():.2e} df {df.max():.2e} | cut-off " + \
        " ".join(f"{kr}:{v[0]:.1e}/{v[1]:.1e}" for kr, v in res.items())
    for name, s_ in (("clear(new tab)", source), ("clear(old tab)", src)):
        sg = statespace_against_g(rotor, s_, fit, (0.3, 0.5, 0.7, 1.2), cuts)
        out += f" | {name} dz {max(c['dzeta'][~c['near']].max() for c in sg):.2e} df {max(c['dfreq'][~c['near']].max() for c in sg):.2e}"
    print(out, flush=True)

def band(W, sig, c=K9):
    return lambda k: 1 + W * np.exp(-((np.asarray(k) - c) / sig) ** 2)

if __name__ == "__main__":
    tp = table_plus()
    run("table+op, defaults", tp)
    run("table+op, mp40", tp, max_poles=40)
    run("table+op, tol .005 mp40", tp, tol=0.005, max_poles=40)
    for W, sig in itertools.product((30, 100, 300), (0.02, 0.03, 0.04)):
        run(f"table+op tol .005 mp40 W{W} s{sig}", tp, tol=0.005, max_poles=40, weights=band(W, sig))
    run("table, tol .005 mp40 W100 s0.03", src, tol=0.005, max_poles=40, weights=band(100, 0.03))
