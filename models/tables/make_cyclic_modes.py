"""Write models/tables/cyclic_modes_section12.csv: the modes per nodal diameter of a lumped
12-blade bending-torsion ring, in the format of cascade_sim.structure.cyclic (what a
cyclic-symmetry FE analysis of one sector exports, reduced to the blade's coordinates).

The lumped model (``lumped_rotor()``): the blade section of models/cyclic12.toml (b = 0.04 m,
m = 0.7 kg/m, x_α = 0.1, r_α = 0.5, 120 / 310 Hz) with neighbour springs in bending
k_h = 2.0e5 N/m and torsion k_α = 40 N·m/rad (per unit span), plus a shroud link joining
blade i's pitch to blade i+1's plunge (k = 1.0e5 N/m on Δ = h_{i+1} − 0.3 b α_i), which makes
ΔK̂(β) complex: its modes are genuine travelling waves (cos and sin parts both nonzero).
Run:  PYTHONPATH=src python models/tables/make_cyclic_modes.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cascade_sim.rotor import Rotor
from cascade_sim.structure.coupling import DiskCoupling, nondimensional
from cascade_sim.structure.cyclic import assembly_modes, write_cyclic_modes

N = 12
B, MASS = 0.04, 0.7
K_SPRINGS = np.diag([2.0e5, 40.0])       # N/m, N·m/rad per unit span
K_LINK, LEVER = 1.0e5, 0.3               # N/m on h_{i+1} − LEVER·b·α_i


def lumped_rotor() -> Rotor:
    """The lumped spring-coupled ring whose modes the example file holds."""
    r = Rotor.section(N, ("bending", "torsion"), B, MASS, 0.1, 0.5, 2 * np.pi * np.array([120.0, 310.0]),
                      [0.002, 0.002], density=1.2, velocity=150.0, elastic_axis=-0.2)
    springs = DiskCoupling.springs(N, nondimensional(r.blade, K_SPRINGS, "stiffness"))
    # the link in SI coordinates (h in m, α in rad): Δ = [1, 0]·q_{i+1} − [0, LEVER·b]·q_i
    link_si = DiskCoupling.links(N, [[K_LINK]], [[1.0, 0.0]], [[0.0, LEVER * B]])
    s = r.blade.si_scale
    unit = r.blade.mass_per_span * r.blade.semi_chord**2 * r.blade.span * r.omega_ref**2
    link = link_si.stiffness * s[None, :, None] * s[None, None, :] / unit
    return r.with_coupling(DiskCoupling(stiffness=springs.stiffness + link, mass=springs.mass))


def main(path: Path | None = None) -> Path:
    path = path or Path(__file__).with_name("cyclic_modes_section12.csv")
    r = lumped_rotor()
    om, sh = assembly_modes(r.blade, r.coupling)
    write_cyclic_modes(path, om, sh, header=(
        f"format = cascade_sim.cyclic_modes ({N} blades, 2 coordinates: h (m), alpha (rad), per unit span)\n"
        "written by models/tables/make_cyclic_modes.py from a lumped spring-coupled ring;\n"
        "cos/sin: blade 0 in the cosine / sine standing mode; modal mass per sector (kg per m of span)"))
    return path


if __name__ == "__main__":
    print(main())
