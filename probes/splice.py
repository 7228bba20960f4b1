"""Probe: refit waves 5/9 (partners) only, spliced into the baseline fit; wave 9 at k_R 0.495 vs branch_reference."""
import sys, time, warnings, dataclasses, os
import numpy as np
sys.path.insert(0, os.path.dirname(__file__))
from cut9 import context, guesses, patch, evaluate, CASES
from cascade_sim import statespace as ss
from cascade_sim.rfa import poles as rp
from cascade_sim.verification import cutoff as co

rotor, src, op, cuts = context()
g = guesses(rotor, src)
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    base = ss.fit_rotor_aero(rotor, src, cache=False)
m = base.motion
K9 = g[0.495][1]
N = 14
DI = rotor.dof_indices[0]

def splice(k, data, tol=0.01, weights=None, max_poles=24, check=None):
    t0 = time.process_time()
    f = rp.fit_waves(k, data, A0=m.A0, tol=tol, max_poles=max_poles, weights=weights, check=check,
                     damping_floor=m.info["damping_floor"], scale=rp.wave_error_scale(m.data))
    t = time.process_time() - t0
    poles, res = list(m.poles), list(m.residues)
    A0, A1, A2 = m.A0.copy(), m.A1.copy(), m.A2.copy()
    for n in (5, 9):
        poles[n], res[n] = f.poles[n], f.residues[n]
        A1[n], A2[n] = f.A1[n], f.A2[n]
    mm = dataclasses.replace(m, poles=poles, residues=res, A1=A1, A2=A2)
    return dataclasses.replace(base, motion=mm), t, f

def report(tag, fit, t, cases=((0.495, 9),)):
    r = evaluate(fit, rotor, op, g, cases=cases)
    w = fit.motion
    s = " | ".join(f"kR {kr}: dz {a:.2e} df {b:.2e} |dQ| {c:.2e} ax {d:.2e}" for kr, (a, b, c, d) in r.items())
    print(f"{tag:34s} t {t:5.1f}s poles w5/9 {w.poles[5].size:2d} states/blade {w.n_states}: {s}", flush=True)

def merged(extra_k, extra_q9):
    """table points plus operator points for wave 9 (other waves: the table's spline)."""
    k0, d0 = m.k, m.data
    keep = np.min(np.abs(extra_k[:, None] - k0[None, :]), axis=1) > 1e-4
    ek, eq = extra_k[keep], extra_q9[keep]
    from cascade_sim.rotorfit import rotor_aero_data
    rows = np.asarray(rotor_aero_data(rotor, src, ek))[..., :rotor.n_dof].astype(complex)
    rows[:, 9, DI, 0] = eq[:, 0, 0]
    k = np.concatenate([k0, ek]); d = np.concatenate([d0, rows])
    o = np.argsort(k)
    isnew = np.concatenate([np.zeros(k0.size, bool), np.ones(ek.size, bool)])[o]
    return k[o], d[o], isnew

if __name__ == "__main__":
    which = sys.argv[1:]
    report("baseline", base, 0.0)
    kp, qp = patch(op, rotor, 0.495, 9, K9, half=0.04)
    # (a): fit vs table points and vs operator near k_c
    q9 = m.evaluate(1j * m.k)[:, 9, DI, 0]
    sel = np.abs(m.k - K9) < 0.04
    sc = rp.wave_error_scale(m.data)[9, DI, 0]
    print("scale max|Q9|", sc)
    print("(a) fit vs table points |k-kc|<0.04: max", np.max(np.abs(q9 - m.data[:, 9, DI, 0])[sel]) / sc,
          "n pts", sel.sum(), "table k there:", np.round(m.k[sel], 4))
    qf = m.evaluate(1j * kp)[:, 9, DI, 0]
    e = np.abs(qf - qp[:, 0, 0]) / sc
    print("(a) fit vs operator patch: max", e.max(), "at k", kp[np.argmax(e)])
    spl = np.asarray(rotor.aero_k2l(src, kp)[0])[:, 9, 0, 0]
    print("(a) table spline vs operator patch: max", np.max(np.abs(spl - qp[:, 0, 0])) / sc)
    # check the table at its points = operator?: nearest patch point
    for kk in m.k[sel][:6]:
        j = np.argmin(np.abs(kp - kk))
        print(f"    k {kk:.5f} nearest op {kp[j]:.5f}")
    if "b" in which:
        for tol, mp in ((0.005, 24), (0.005, 40), (0.0025, 40)):
            try:
                fit, t, f = splice(m.k, m.data, tol=tol, max_poles=mp)
                report(f"(b) w5/9 tol {tol} max_poles {mp}", fit, t)
            except Exception as ex:
                print("(b)", tol, mp, "failed:", str(ex)[:200], flush=True)
    if "c" in which:
        for W, sig in ((10, 0.01), (100, 0.01), (10, 0.03), (100, 0.03), (1000, 0.01)):
            w = 1 + W * np.exp(-((m.k - K9) / sig) ** 2)
            fit, t, f = splice(m.k, m.data, weights=w)
            report(f"(c) weight 1+{W}exp(-(dk/{sig})^2)", fit, t)
    if "e" in which:
        for half, step in ((0.02, 1e-3), (0.04, 1e-3), (0.04, 2e-3)):
            sl = (np.abs(kp - K9) <= half)
            ek, eq = kp[sl][::int(round(step / 1e-3))], qp[sl][::int(round(step / 1e-3))]
            k, d, isnew = merged(ek, eq)
            try:
                fit, t, f = splice(k, d)
                report(f"(e) +op pts half {half} step {step} (+{isnew.sum()})", fit, t)
            except Exception as ex:
                print("(e) failed", str(ex)[:200], flush=True)
            try:
                fit, t, f = splice(k, d, check=~isnew)
                report(f"(e') same, tol checked at table pts", fit, t)
            except Exception as ex:
                print("(e') failed", str(ex)[:200], flush=True)
