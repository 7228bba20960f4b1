"""A casing rub and its blade-by-blade map.

The 24-blade compressor at 6000 rpm passes a 30° casing incursion that grows to 0.25 mm
(scenarios/casing_rub.toml: penalty contact with Coulomb friction).  Which blades touch,
when, how hard, and how much each one vibrates afterwards: the contact force of every blade
against time (a map, blade × time), and the per-blade peaks of the run's summary.

    python examples/casing_rub_map.py [OUT]
"""

import numpy as np
from _common import SCENARIOS, SMALL, out_dir, pyplot

import cascade_sim as cs

OUT = out_dir("casing_rub_map")
# small: the first 12 ms (the incursion grows over 20 ms, the first contacts come early)
scen = cs.load_scenario(SCENARIOS / "casing_rub.toml", **({"duration": 0.012} if SMALL else {}))
run = cs.simulate(scen)
print(run.summary())
h = run.history                                          # time history, python-control's layout
N = scen.model.blades
normal = np.array([h.output(f"contact_normal[{i}]") for i in range(N)])     # N/m, blades x time
rows = run["summary"]                                    # per blade: peaks, growth rates (the JSON field)
touched = [i for i in range(N) if normal[i].max() > 0]
onsets = [e for e in run["events"] if e.get("kind") == "contact onset"]
print(f"{len(touched)} of {N} blades touch the casing; {len(onsets)} contact onsets; first at "
      f"t = {onsets[0]['time'] * 1e3:.2f} ms" if onsets else "no contact")

plt = pyplot()
fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 7), gridspec_kw={"height_ratios": [2, 1]})
im = a1.imshow(normal, aspect="auto", origin="lower", cmap="magma",
               extent=[h.time[0] * 1e3, h.time[-1] * 1e3, -0.5, N - 0.5])
fig.colorbar(im, ax=a1, label="contact normal force (N/m)")
a1.set_xlabel("time (ms)")
a1.set_ylabel("blade")
a1.set_title(f"{scen.name}: contact force, blade by blade")
peak_h = [r["peak_h"] * 1e6 for r in rows]
a2.bar(range(N), peak_h, color=["C3" if i in touched else "C0" for i in range(N)])
a2.set_xlabel("blade (red: touched the casing)")
a2.set_ylabel("peak plunge (µm)")
a2.grid(alpha=0.3, axis="y")
fig.tight_layout()
fig.savefig(OUT / "rub_map.png", dpi=110)
files = run.save(OUT / "run")                            # the `cascade-sim run` files
print("wrote", OUT / "rub_map.png", *files, sep="\n  ")
