"""Interleaved CPU timing: the default fit on the table against tol 0.005 / max_poles 40 / band weights on
the table plus operator rows (probes/apitable.py)."""
import sys, os, time, warnings
sys.path.insert(0, os.path.dirname(__file__))
from apitable import table_plus, band, src, rotor
from cascade_sim import statespace as ss
tp = table_plus()
warnings.simplefilter("ignore")
ta, tb = [], []
for _ in range(3):
    t0 = time.process_time(); a = ss.fit_rotor_aero(rotor, src, cache=False); ta.append(time.process_time() - t0)
    t0 = time.process_time(); b = ss.fit_rotor_aero(rotor, tp, cache=False, method="poles", tol=0.005, max_poles=40,
                                                   weights=band(100, 0.03)); tb.append(time.process_time() - t0)
print("default", [f"{x:.2f}" for x in ta], a.motion.n_states, "| recipe", [f"{x:.2f}" for x in tb], b.motion.n_states,
      "| ratio of minima", min(tb) / min(ta))
