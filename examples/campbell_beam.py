"""A Campbell diagram of a beam blade.

The 18-blade fan of models/fan_blade_beam.toml: each blade a tapered titanium cantilever,
its first four modes stiffened by rotation (Southwell coefficients of its [speed] table).
Modal frequencies against rotor speed, the engine-order lines 1-8 and their crossings
(the resonances to check in the operating range), and the p-k flutter margin along the
operating line.

    python examples/campbell_beam.py [OUT]
"""

from _common import MODELS, SMALL, out_dir

import cascade_sim as cs

OUT = out_dir("campbell_beam")
MODEL = MODELS / "fan_blade_beam.toml"
diagram = cs.campbell(MODEL, margin=not SMALL)
print(diagram.summary())
lo, hi = diagram.operating_range
inside = [c for c in diagram.crossings if lo <= c["rpm"] <= hi]
print(f"\n{len(inside)} engine-order crossings inside the operating range {lo:g}-{hi:g} rpm:")
for c in inside:
    print(f"  {c['mode']:>4} × {c['engine_order']}EO at {c['rpm']:.0f} rpm ({c['frequency_hz']:.1f} Hz)")
files = diagram.plot(OUT)
diagram.to_json(OUT / "campbell.json")
print("wrote", *files, OUT / "campbell.json", sep="\n  ")
