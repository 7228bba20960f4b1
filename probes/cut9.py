"""Probe: wave 9 at k_R 0.495 (and the other cut-off modes) vs branch_reference for fit variants."""
import sys, time, warnings, pickle, os
import numpy as np
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
from cascade_sim.aero import make_source
from cascade_sim.config import load_model
from cascade_sim.rotor import Rotor
from cascade_sim import statespace as ss
from cascade_sim.verification import cutoff as co
from cascade_sim.verification.compressible import cut_on_k
from conftest import MODELS

CASES = [(0.3, 11), (0.495, 9), (0.7, 7), (1.2, 2)]
CACHE = "/tmp/cutfit_ctx.pkl"

def context():
    m = load_model(MODELS / "fan14.toml")
    rotor, src = Rotor.from_model(m), make_source(m)
    ma = load_model(MODELS / "supersonic" / "fan14_supersonic.toml")
    op = make_source(ma)
    cuts = cut_on_k(14, ma.aero.gap_chord, ma.aero.stagger, ma.aero.options["mach"])
    return rotor, src, op, cuts

def guesses(rotor, src):
    """g-method roots and k_c per case, cached to file."""
    if os.path.exists(CACHE):
        return pickle.load(open(CACHE, "rb"))
    from cascade_sim.stability import flutter as fl
    from cascade_sim.verification.compressible import dominant_wave
    _, _, _, cuts = context()
    out = {}
    for kr, wave in CASES:
        r = rotor.with_flow(velocity=rotor.velocity * rotor.k_ref / kr)
        g = fl.g_method(r, src, order=2)
        w = dominant_wave(g.vectors, r.n_blades)
        s = g.s[w == wave][0]
        kc = cuts[wave][np.argmin(np.abs(cuts[wave] - s.imag / r.reduced_velocity))]
        out[kr] = (s, kc)
    pickle.dump(out, open(CACHE, "wb"))
    return out

PATCHES = {}
def patch(op, rotor, kr, wave, kc, half=0.04, step=1e-3):
    key = (kr, half, step)
    f = f"/tmp/cutfit_patch_{kr}_{half}_{step}.pkl"
    if key not in PATCHES:
        if os.path.exists(f):
            PATCHES[key] = pickle.load(open(f, "rb"))
        else:
            r = rotor.with_flow(velocity=rotor.velocity * rotor.k_ref / kr)
            PATCHES[key] = co.operator_patch(op, r, wave, kc, half=half, step=step)
            pickle.dump(PATCHES[key], open(f, "wb"))
    return PATCHES[key]

def evaluate(fit, rotor, op, g, cases=CASES, half=0.04):
    z = co.zeta
    res = {}
    for kr, wave in cases:
        s, kc = g[kr]
        p = patch(op, rotor, kr, wave, kc, half=half)
        b = co.branch_reference(rotor, op, fit, kr, wave, kc, s, half=half, patch=p)
        res[kr] = (abs(z(b["s_ss"]) - z(b["s_ref"])), abs(b["s_ss"].imag / b["s_ref"].imag - 1), abs(b["dQ"]), b["axis_error"])
    return res

def show(tag, fit, t, res):
    w = fit.motion
    print(f"{tag}: fit {t:.1f}s states/blade {w.n_states} poles w9 {w.poles_per_wave[9]} worst {w.wave_error.max():.2e}", flush=True)
    for kr, (dz, df, dq, ax) in res.items():
        print(f"   kR {kr}: dzeta {dz:.2e} df/f {df:.2e} |dQ| {dq:.2e} axis_err {ax:.2e}", flush=True)

if __name__ == "__main__":
    rotor, src, op, cuts = context()
    g = guesses(rotor, src)
    print(g)
    for tol in [float(x) for x in sys.argv[1:]] or [0.01]:
        t0 = time.process_time()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fit = ss.fit_rotor_aero(rotor, src, tol=tol, cache=False)
        t = time.process_time() - t0
        show(f"tol {tol}", fit, t, evaluate(fit, rotor, op, g))
