"""Probe 4: robustness of the full-wave variants; Δζ at k_R 0.495 against the 9-reference ensemble."""
import sys, os, time, itertools, dataclasses
import numpy as np
sys.path.insert(0, os.path.dirname(__file__))
import fullwave as fw
from splice2 import REFS, r, z
from cascade_sim import statespace as ss
from cascade_sim.rfa import poles as rp
from cascade_sim.verification.compressible import statespace_against_g

def run(tag, tol, W, sig, mp, kk, dd):
    w = None if W == 0 else 1 + W * np.exp(-((kk - fw.K9) / sig) ** 2)
    t0 = time.process_time()
    try:
        f = rp.fit_waves(kk, dd, A0=fw.m.A0, tol=tol, max_poles=mp, weights=w, damping_floor=fw.m.info["damping_floor"])
    except Exception as ex:
        print(tag, "failed", str(ex)[:120], flush=True); return
    t = time.process_time() - t0
    fit = dataclasses.replace(fw.base, motion=f)
    ev = np.linalg.eigvals(np.asarray(ss.rotor_statespace(r, fit).A)) / r.omega_ref
    s = ev[np.argmin(np.abs(ev - REFS[4]))]
    dz = np.abs(z(s) - z(REFS)); df = np.abs(s.imag / REFS.imag - 1)
    res = fw.evaluate(fit, fw.rotor, fw.op, fw.g, cases=((0.3, 11), (0.7, 7), (1.2, 2)))
    sg = statespace_against_g(fw.rotor, fw.src, fit, (0.3, 0.5, 0.7, 1.2), fw.cuts)
    clear = max(c["dzeta"][~c["near"]].max() for c in sg), max(c["dfreq"][~c["near"]].max() for c in sg)
    print(f"{tag:28s} {t:4.1f}s st/bl {f.n_states}: w9@0.495 dz med {np.median(dz):.2e} max {dz.max():.2e} df max {df.max():.2e}"
          f" | cut-off " + " ".join(f"{kr}:{v[0]:.1e}/{v[1]:.1e}" for kr, v in res.items()) +
          f" | clear dz {clear[0]:.2e} df {clear[1]:.2e}", flush=True)

if __name__ == "__main__" and "tab" not in sys.argv[1:]:
    run("table only tol .005 W100", 0.005, 100, 0.03, 40, fw.m.k, fw.m.data)
    run("table only tol .005 W0", 0.005, 0, 0.03, 40, fw.m.k, fw.m.data)
    run("table only tol .01 W100", 0.01, 100, 0.03, 24, fw.m.k, fw.m.data)
    for W, sig in itertools.product((30, 100, 300), (0.02, 0.03, 0.04)):
        run(f"+op tol .005 W{W} s{sig}", 0.005, W, sig, 40, fw.k, fw.d)
if __name__ == "__main__" and "tab" in sys.argv[1:]:
    if True:
        K9 = fw.K9
        for cen in (0.495, K9):
            fw.K9 = cen
            for W, sig in itertools.product((30, 100, 300), (0.02, 0.03, 0.04)):
                run(f"tab .005 c{cen:.4f} W{W} s{sig}", 0.005, W, sig, 40, fw.m.k, fw.m.data)
