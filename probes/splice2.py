"""Probe 2: waves 5/9 only (others constant, not used), spliced; Δζ against a spread of branch references."""
import sys, time, warnings, dataclasses, os, itertools
import numpy as np
sys.path.insert(0, os.path.dirname(__file__))
from cut9 import context, guesses, patch
from cascade_sim import statespace as ss
from cascade_sim.rfa import poles as rp
from cascade_sim.verification import cutoff as co
from cascade_sim.verification import fitfree as ff

rotor, src, op, cuts = context()
g = guesses(rotor, src)
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    base = ss.fit_rotor_aero(rotor, src, cache=False)
m = base.motion
s_g, K9 = g[0.495]
DI = rotor.dof_indices[0]
KP, QP = patch(op, rotor, 0.495, 9, K9, half=0.05)
r = rotor.with_flow(velocity=rotor.velocity * rotor.k_ref / 0.495)
V, c = r.reduced_velocity, r.reduced_velocity ** 2 / r.mass_ratio
M, K = r.mass_blocks()[0], r.stiffness_blocks(hysteretic=True)[0]
REFS = []
for half, order in itertools.product((0.03, 0.04, 0.05), (3, 5, 7)):
    sl = np.abs(KP - K9) <= half
    coef = ff.branch_expansion(KP[sl], QP[sl, 0, 0], K9, order, half)
    REFS.append(ff.branch_root(coef, K9, half, V, c, M, K, s_g))
REFS = np.array(REFS)
z = co.zeta
print("reference zeta spread", z(REFS).min(), z(REFS).max(), "f spread", REFS.imag.min(), REFS.imag.max(), flush=True)

def splice(k, data, tol=0.01, weights=None, max_poles=24, check=None):
    d = data.copy()
    for n in range(14):
        if n not in (5, 9):
            d[:, n] = m.A0[n][None]
    t0 = time.process_time()
    f = rp.fit_waves(k, d, A0=m.A0, tol=tol, max_poles=max_poles, weights=weights, check=check,
                     damping_floor=m.info["damping_floor"], scale=rp.wave_error_scale(data))
    t = time.process_time() - t0
    poles, res = list(m.poles), list(m.residues)
    A1, A2 = m.A1.copy(), m.A2.copy()
    for n in (5, 9):
        poles[n], res[n] = f.poles[n], f.residues[n]
        A1[n], A2[n] = f.A1[n], f.A2[n]
    mm = dataclasses.replace(m, poles=poles, residues=res, A1=A1, A2=A2)
    return dataclasses.replace(base, motion=mm), t

def report(tag, fit, t):
    ev = np.linalg.eigvals(np.asarray(ss.rotor_statespace(r, fit).A)) / r.omega_ref
    s_ss = ev[np.argmin(np.abs(ev - REFS[4]))]
    dz = np.abs(z(s_ss) - z(REFS)); df = np.abs(s_ss.imag / REFS.imag - 1)
    qf = fit.motion.evaluate(1j * KP)[:, 9, DI, 0]
    ax = np.max(np.abs(qf - QP[:, 0, 0])[np.abs(KP - K9) <= 0.04])
    p0 = REFS[4] / V
    dq = abs(fit.motion.evaluate(np.array([p0]))[0, 9, DI, 0] - ff.branch_series(
        ff.branch_expansion(KP[np.abs(KP - K9) <= 0.04], QP[np.abs(KP - K9) <= 0.04, 0, 0], K9, 5, 0.04), K9, 0.04, p0)[0])
    print(f"{tag:40s} t {t:4.1f}s poles w5/9 {fit.motion.poles[5].size:2d} st/bl {fit.motion.n_states}: "
          f"dz med {np.median(dz):.2e} max {dz.max():.2e} (w0.04,o5 {dz[4]:.2e}) df max {df.max():.2e} "
          f"|dQ| {dq:.2e} ax {ax:.2e}", flush=True)
    return dz

def merged(extra_k, extra_q9):
    from cascade_sim.rotorfit import rotor_aero_data
    k0, d0 = m.k, m.data
    keep = np.min(np.abs(extra_k[:, None] - k0[None, :]), axis=1) > 1e-4
    ek, eq = extra_k[keep], extra_q9[keep]
    rows = np.repeat(d0[:1], ek.size, axis=0).copy()
    rows[:, 9, DI, 0] = eq[:, 0, 0]
    # wave 5 at the new k: the table's spline (not used near its own cut-ons here)
    rows[:, 5] = np.asarray(rotor_aero_data(rotor, src, ek))[:, 5, :, :rotor.n_dof]
    rows[:, 9] = np.asarray(rotor_aero_data(rotor, src, ek))[:, 9, :, :rotor.n_dof]
    rows[:, 9, DI, 0] = eq[:, 0, 0]
    k = np.concatenate([k0, ek]); d = np.concatenate([d0, rows])
    o = np.argsort(k)
    isnew = np.concatenate([np.zeros(k0.size, bool), np.ones(ek.size, bool)])[o]
    return k[o], d[o], isnew

if __name__ == "__main__":
    which = sys.argv[1:]
    report("baseline (full fit)", base, 0.0)
    f, t = splice(m.k, m.data)
    report("splice, same data", f, t)
    if "b" in which:
        for tol, mp in ((0.005, 24), (0.005, 40), (0.0025, 40)):
            try:
                f, t = splice(m.k, m.data, tol=tol, max_poles=mp)
                report(f"(b) tol {tol} max_poles {mp}", f, t)
            except Exception as ex:
                print("(b)", tol, mp, "failed:", str(ex)[:160], flush=True)
    if "c" in which:
        for W, sig in itertools.product((3, 10, 30, 100), (0.01, 0.02, 0.03, 0.05)):
            w = 1 + W * np.exp(-((m.k - K9) / sig) ** 2)
            f, t = splice(m.k, m.data, weights=w)
            report(f"(c) w 1+{W}exp(-(dk/{sig})^2)", f, t)
    if "d" in which:
        for R in (0.1, 0.05, 0.0):
            rp.RESOLVE = R
            try:
                f, t = splice(m.k, m.data)
                report(f"(d) RESOLVE {R}", f, t)
            except Exception as ex:
                print("(d)", R, "failed:", str(ex)[:160], flush=True)
        rp.RESOLVE = 0.25
    if "e" in which:
        for half, step in ((0.01, 1e-3), (0.02, 1e-3), (0.04, 1e-3), (0.04, 2e-3)):
            sl = (np.abs(KP - K9) <= half)
            st = int(round(step / 1e-3))
            k, d, isnew = merged(KP[sl][::st], QP[sl][::st])
            try:
                f, t = splice(k, d)
                report(f"(e) +op half {half} step {step} (+{isnew.sum()})", f, t)
            except Exception as ex:
                print("(e) failed", str(ex)[:160], flush=True)
    if "ec" in which:
        # (e)+(c): operator points across the cut-on, heavy weights there, tighter tol
        for half, step, W, sig, tol in ((0.02, 1e-3, 100, 0.02, 0.01), (0.02, 1e-3, 1000, 0.02, 0.01),
                                        (0.04, 1e-3, 100, 0.03, 0.01), (0.04, 1e-3, 1000, 0.03, 0.01),
                                        (0.04, 1e-3, 100, 0.03, 0.005), (0.04, 1e-3, 1000, 0.03, 0.0025),
                                        (0.04, 2e-3, 100, 0.03, 0.01), (0.04, 2e-3, 100, 0.03, 0.005)):
            sl = (np.abs(KP - K9) <= half)
            st = int(round(step / 1e-3))
            k, d, isnew = merged(KP[sl][::st], QP[sl][::st])
            w = 1 + W * np.exp(-((k - K9) / sig) ** 2)
            try:
                f, t = splice(k, d, weights=w, tol=tol, max_poles=40)
                report(f"(ec) +op {half}/{step} w{W}/{sig} tol {tol}", f, t)
            except Exception as ex:
                print("(ec) failed", str(ex)[:160], flush=True)
    if "scan" in which:
        sl = (np.abs(KP - K9) <= 0.04)
        k, d, isnew = merged(KP[sl], QP[sl])
        for tol in (0.005, 0.0035):
            for W, sig in [(0, 0.03)] + list(itertools.product((30, 100, 300), (0.02, 0.03, 0.04))):
                w = 1 + W * np.exp(-((k - K9) / sig) ** 2)
                try:
                    f, t = splice(k, d, weights=w, tol=tol, max_poles=40)
                    report(f"(scan) +op 0.04 w{W}/{sig} tol {tol}", f, t)
                except Exception as ex:
                    print("(scan) failed", W, sig, tol, str(ex)[:100], flush=True)
    if "scan01" in which:
        sl = (np.abs(KP - K9) <= 0.04)
        k, d, isnew = merged(KP[sl], QP[sl])
        for W, sig in [(0, 0.03)] + list(itertools.product((30, 100, 300), (0.02, 0.03, 0.04))):
            w = 1 + W * np.exp(-((k - K9) / sig) ** 2)
            try:
                f, t = splice(k, d, weights=w, tol=0.01, max_poles=24)
                report(f"(scan01) +op 0.04 w{W}/{sig} tol 0.01", f, t)
            except Exception as ex:
                print("(scan01) failed", W, sig, str(ex)[:100], flush=True)
