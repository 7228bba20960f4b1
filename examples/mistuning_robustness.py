"""Optimal vs alternate mistuning, and their robustness to manufacturing scatter.

The tuned 14-blade fan (models/fan14_incompressible.toml) flutters (least damping ratio -0.016).
Intentional mistuning can buy a margin ζ̄ = 0.002: the optimal pattern (least mistuning ψ,
eq.90a-91) against the alternate ±Δ pattern.  Both are then scattered by random blade-mass
errors (eq.92): worst case and Monte Carlo mean of the margin and the probability of flutter
at five RMS levels, and a Monte Carlo run of the alternate design with the forced-response
amplification under an engine-order-1 gust.

    python examples/mistuning_robustness.py [OUT]
"""

from _common import MODELS, SMALL, out_dir, pyplot

import cascade_sim as cs

OUT = out_dir("mistuning_robustness")
MODEL = MODELS / "fan14_incompressible.toml"
target = 0.002
design = cs.mistune(MODEL, target, pattern="optimal", starts=2 if SMALL else 8, scatter_rms=0.01,
                    scatter_samples=20 if SMALL else 1000)
print(design.summary())
print(f"\noptimal ψ = {design.psi:.4g}, alternate ψ = {design.alternate_psi:.4g} "
      f"(ratio {design.alternate_psi / design.psi:.2f}) for the margin ζ̄ = {target}")
files = design.plot(OUT)                         # s-plane, pattern bars, degradation

mc = cs.montecarlo(MODEL, 0.01, 100 if SMALL else 5000, pattern="alternate", target_damping=target,
                   parallel=False, engine_order=1)
print(mc.summary())
files += mc.plot(OUT)

plt = pyplot()
fig, ax = plt.subplots(figsize=(7, 4.5))
for name, dc in design.degradation.items():
    rms = [100 * r for r in dc["rms"]]
    ax.plot(rms, dc["worst"], "o-", label=f"{name}: worst case")
    ax.plot(rms, dc["mean"], "s--", label=f"{name}: Monte Carlo mean")
ax.axhline(0.0, color="k", lw=0.6)
ax.set_xlabel("RMS of the mass errors (%)")
ax.set_ylabel("least damping ratio")
ax.set_title("fan14: robustness of the mistuned designs")
ax.legend(fontsize=8)
ax.grid(alpha=0.3)
fig.savefig(OUT / "robustness.png", dpi=110)
design.to_json(OUT / "mistune.json")
print("wrote", *files, OUT / "robustness.png", OUT / "mistune.json", sep="\n  ")
