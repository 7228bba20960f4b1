"""Export the rotor as an FMU and run it in fmpy.

The rotor of the single-blade typical section models/hp1_section.toml (plunge and pitch,
flat-plate aerodynamics through a rational fit) is written as an FMI 2.0 co-simulation FMU,
run in fmpy with a constant pitching moment switched on at t = 0, and compared with the same
step response of ``cs.rotor_statespace`` in python-control (the FMU marches that model with
its fixed step, exactly: the same zero-order-hold solution, they agree to rounding).

    python examples/fmu_fmpy.py [OUT]
"""

import control as ct
import fmpy
import numpy as np
from _common import MODELS, SMALL, out_dir, pyplot

import cascade_sim as cs

OUT = out_dir("fmu_fmpy")
MODEL = MODELS / "hp1_section.toml"
fmu = cs.export_fmu(MODEL, OUT / "hp1_section.fmu", fmi="2.0")
print(fmu.summary())
step = fmu.step
stop = 200 * step if SMALL else 2000 * step
moment = 1.0                                             # N·m/m on the blade's pitch
res = fmpy.simulate_fmu(str(fmu.path), stop_time=stop, output_interval=step,
                        start_values={"force_alpha[0]": moment}, output=["blade_alpha[0]", "blade_h[0]"])

sys = cs.rotor_statespace(MODEL)
T = res["time"]
U = np.zeros((sys.ninputs, T.size))
U[sys.input_labels.index("force_alpha[0]")] = moment
ref = ct.forced_response(sys, T, U)
alpha_ref = ref.outputs[sys.output_labels.index("blade_alpha[0]")]
err = np.max(np.abs(res["blade_alpha[0]"] - alpha_ref)) / np.max(np.abs(alpha_ref))
print(f"FMU in fmpy vs python-control step response: max |Δα| / max |α| = {err:.2e}")

plt = pyplot()
fig, ax = plt.subplots(figsize=(7, 4))
ax.plot(T * 1e3, np.degrees(res["blade_alpha[0]"]), lw=2, label="FMU (fmpy)")
ax.plot(T * 1e3, np.degrees(alpha_ref), "--", label="cs.rotor_statespace (python-control)")
ax.set_xlabel("time (ms)")
ax.set_ylabel("pitch α (deg)")
ax.set_title(f"hp1_section: step moment {moment:g} N·m/m")
ax.legend()
ax.grid(alpha=0.3)
fig.savefig(OUT / "fmu_step_response.png", dpi=110)
print("wrote", fmu.path, OUT / "fmu_step_response.png", sep="\n  ")
