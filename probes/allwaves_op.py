"""Operator rows (all 14 waves, the fit's data layout) at k_c9 ± 0.04 every 1e-3; cached."""
import sys, os, time, pickle, copy, warnings
import numpy as np
sys.path.insert(0, os.path.dirname(__file__))
from cut9 import context, guesses
from cascade_sim.rotorfit import rotor_aero_data
from cascade_sim.errors import AeroError
rotor, src, op, cuts = context()
g = guesses(rotor, src)
K9 = g[0.495][1]
step = float(sys.argv[1]) if len(sys.argv) > 1 else 1e-3
half = float(sys.argv[2]) if len(sys.argv) > 2 else 0.04
i = np.arange(-int(half / step), int(half / step)) + 0.5
ks = K9 + step * i
ops = [op]
for tol in (5e-3, 2e-2):
    o = copy.copy(op); o.tol = tol; ops.append(o)
keep, rows = [], []
t0 = time.time()
warnings.simplefilter("ignore")
for kk in ks:
    for o in ops:
        try:
            rows.append(np.asarray(rotor_aero_data(rotor, o, np.array([kk])))[0]); keep.append(kk); break
        except AeroError:
            continue
print("n", len(keep), "of", ks.size, "time", time.time() - t0)
pickle.dump((np.array(keep), np.array(rows)), open(f"/tmp/cutfit_allwaves_{step}_{half}.pkl", "wb"))
