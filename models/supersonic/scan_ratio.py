"""Sensitivity of the seed's Fig. 11 ratio ψ_alt/ψ_opt (ζ̄ = 0.002, N = 14, mass) to the two
choices the seed does not give: stagger and pitch axis (issue 16 item 4).

For each (stagger, a): the supersonic cascade (48 cells) of the fan of
models/supersonic/fan14_supersonic.toml, the mistuning kernel (every family at its own
k), the tuned count of unstable modes, and ψ_opt, ψ_alt and their ratio for the two-sided
(±) and one-sided (added mass only) readings.  Points the operator refuses are reported.
Usage (repository root): PYTHONPATH=src python models/supersonic/scan_ratio.py
[staggers] [axes]   (comma lists; default 55,60,65 and 0,0.2,0.4).
"""

from __future__ import annotations

import dataclasses
import sys

import numpy as np

from cascade_sim import mistuning as mt
from cascade_sim.aero.supersonic import SupersonicCascade
from cascade_sim.config import load_model
from cascade_sim.errors import AeroError, AnalysisError
from cascade_sim.rotor import Rotor

model = load_model("models/supersonic/fan14_supersonic.toml")
staggers = [float(v) for v in (sys.argv[1] if len(sys.argv) > 1 else "55,60,65").split(",")]
axes = [float(v) for v in (sys.argv[2] if len(sys.argv) > 2 else "0,0.2,0.4").split(",")]
print("stagger  a     unstable  margin    psi_opt2  psi_alt2  ratio2  psi_opt1  psi_alt1  ratio1")
for stagger in staggers:
    for a in axes:
        m = dataclasses.replace(model, blade=dataclasses.replace(model.blade, elastic_axis=a))
        rotor = Rotor.from_model(m)
        src = SupersonicCascade(1 / 1.404, stagger, 1.317, elastic_axis=a, n_panels=48)
        try:
            ker = mt.StabilityKernel.from_rotor(rotor, src)
            lam = 1j * ker.omegas()
            row = [f"{stagger:7g} {a:+.1f} {int(np.sum(lam.real > 0)):5d}/14  {ker.margin():+.5f}"]
            for sided in ("two", "one"):
                opt = mt.optimal_mistuning(rotor, src, 0.002, "mass", starts=4, kernel=ker,
                                           verify_pk=False, sided=sided)
                alt = mt.alternate_mistuning(rotor, src, 0.002, "mass", kernel=ker, verify_pk=False,
                                             sided=sided)
                row.append(f"{100 * opt.psi:7.2f}%  {100 * alt.psi:7.2f}%  {alt.psi / opt.psi:6.2f}")
            print("  ".join(row), flush=True)
        except (AeroError, AnalysisError) as e:
            print(f"{stagger:7g} {a:+.1f}  refused: {str(e)[:160]}", flush=True)
