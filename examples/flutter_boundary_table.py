"""Flutter boundary of a blade row from its coefficient table.

A user brings the unsteady aerodynamic coefficients of a 24-blade compressor row from CFD
as a table (models/compressor24_table.toml reads models/tables/...), sweeps the flow
velocity with the p-k method and finds where the least damped travelling wave crosses
zero damping; the same sweep on the analytic flat-plate cascade the table was made from
(models/compressor24.toml) says how much the table's sampling moves the boundary.

    python examples/flutter_boundary_table.py [OUT]
"""

from _common import MODELS, SMALL, out_dir, pyplot

import cascade_sim as cs

OUT = out_dir("flutter_boundary_table")
SWEEP = "80:300:20" if SMALL else "80:300:5"     # m/s

table = cs.flutter(MODELS / "compressor24_table.toml", method="pk", sweep_velocity=SWEEP)
theory = cs.flutter(MODELS / "compressor24.toml", method="pk", sweep_velocity=SWEEP)
print(table.summary())
for name, r in (("table", table), ("flat-plate theory", theory)):
    print(f"{name:18s}: flutter at U = {r.flutter_velocity:.2f} m/s, f = {r.flutter_frequency_hz:.1f} Hz")

# the command's own figures (s-plane, V-g, V-f) and one figure of both boundaries
files = table.plot(OUT)
plt = pyplot()
fig, ax = plt.subplots(figsize=(7, 4.5))
for r, style, name in ((table, "-", "table"), (theory, "--", "flat-plate theory")):
    sw = r.analysis                                   # the SweepResult: velocities x modes
    ax.plot(sw.velocities, sw.damping_ratio.min(axis=1), style, lw=2, label=f"{name}: least damping ratio")
    ax.axvline(r.flutter_velocity, ls=style, color="C3", lw=0.8)
ax.axhline(0.0, color="k", lw=0.6)
ax.set_xlabel("flow velocity U (m/s)")
ax.set_ylabel("least damping ratio ζ")
ax.set_title("compressor24: flutter boundary, table vs theory (p-k)")
ax.legend()
ax.grid(alpha=0.3)
fig.savefig(OUT / "flutter_boundary.png", dpi=110)
table.to_json(OUT / "flutter_table.json")
print("wrote", *files, OUT / "flutter_boundary.png", OUT / "flutter_table.json", sep="\n  ")
