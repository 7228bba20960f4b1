"""A time-domain rotor model coupled with a controller through ``control.interconnect``.

The 14-blade fan of models/fan14_incompressible.toml flutters at its operating velocity (a torsion travelling
wave with negative damping).  ``cs.rotor_statespace`` gives the rotor with its rational-fit
aerodynamics as a ``control.StateSpace`` with named signals (``force_alpha[i]`` in,
``blade_alpha_dot[i]`` out, ...); a blade-by-blade torsional damper (moment = -c·α̇, an
idealised active or friction damper) is a second system, and ``control.interconnect`` closes
the loop by signal names.  The study: the least damping ratio against the damper gain, and
the response of both loops to a gust pulse on blade 0.

    python examples/controller_interconnect.py [OUT]
"""

import control as ct
import numpy as np
from _common import MODELS, SMALL, out_dir, pyplot

import cascade_sim as cs

OUT = out_dir("controller_interconnect")
model = cs.load_model(MODELS / "fan14_incompressible.toml")
N = model.blades
rotor = cs.rotor_statespace(model)                  # states [q, q̇, lags] of all blades
print(f"rotor model: {rotor.nstates} states, {rotor.ninputs} inputs, {rotor.noutputs} outputs")


def damper(c: float) -> ct.StateSpace:
    """moment per span on blade i = -c · α̇_i  (N·m/m per rad/s)."""
    return ct.ss([], [], [], -c * np.eye(N), inputs=[f"blade_alpha_dot[{i}]" for i in range(N)],
                 outputs=[f"force_alpha[{i}]" for i in range(N)], name="damper")


def closed_loop(c: float) -> ct.StateSpace:
    return ct.interconnect([rotor, damper(c)], inputs=[f"gust_w[{i}]" for i in range(N)],
                           outputs=[f"blade_alpha[{i}]" for i in range(N)], check_unused=False)


def least_damping(sys) -> float:
    p = sys.poles()
    p = p[np.abs(p.imag) > 1.0]                     # the oscillatory modes (not the lag roots)
    return float(np.min(-p.real / np.abs(p)))


gains = np.linspace(0.0, 1.2, 4 if SMALL else 13)
zeta = [least_damping(closed_loop(c)) for c in gains]
c_stable = next((c for c, z in zip(gains, zeta) if z > 0), None)
print(f"open loop least damping ratio {zeta[0]:.4g}; first gain of the grid that stabilises: {c_stable}")
for c, z in zip(gains, zeta):
    print(f"  c = {c:6.3f} N·m·s/m: least ζ = {z: .4g}")

plt = pyplot()
fig, ax = plt.subplots(figsize=(6.5, 4))
ax.plot(gains, zeta, "o-")
ax.axhline(0.0, color="k", lw=0.6)
ax.set_xlabel("damper gain c (N·m·s/m per blade)")
ax.set_ylabel("least damping ratio ζ")
ax.set_title(f"{model.name}: flutter suppression by a torsional damper")
ax.grid(alpha=0.3)
fig.savefig(OUT / "damping_vs_gain.png", dpi=110)

# gust pulse on blade 0: open loop grows, the damped loop decays
dt = 1e-4
T = np.arange(0.0, 0.02 if SMALL else 0.08, dt)
w = np.zeros((N, T.size))
w[0, T < 2e-3] = 1.0                                 # 1 m/s for 2 ms
fig, ax = plt.subplots(figsize=(7, 4))
for c, name in ((0.0, "open loop"), (gains[-1], f"c = {gains[-1]:g}")):
    sys = closed_loop(c)
    res = ct.forced_response(ct.sample_system(sys, dt, method="zoh"), T, w)
    ax.plot(T * 1e3, np.degrees(res.outputs[0]), label=f"{name}: blade 0")
ax.set_xlabel("time (ms)")
ax.set_ylabel("twist α (deg)")
ax.set_title("response to a gust pulse on blade 0")
ax.legend()
ax.grid(alpha=0.3)
fig.savefig(OUT / "gust_pulse_response.png", dpi=110)
print("wrote", OUT / "damping_vs_gain.png", OUT / "gust_pulse_response.png", sep="\n  ")
