"""The imports allowed to stay inside functions, each with its reason (``test_layering``).

Every other import of the package is at module level, so the module graph that
``tests/test_layering.py`` checks for cycles is the graph Python executes.
"""

from __future__ import annotations

_CLI = ("the command line starts fast: `import cascade_sim.cli` and building the parser load no "
        "scipy, matplotlib or control (test_api), ~0.4 s against ~2 s for the API's analyses "
        "(measured, tools/import_graph.py's note); a command loads its own analysis when it runs")
_CONTROL = ("python-control, and matplotlib which it imports: +2.0-2.8 s and ~390 modules on top of "
            "`import cascade_sim.api` (measured); only the state-space, time-domain and FMU analyses "
            "need it (cs.fit, cs.rotor_statespace, cs.simulate, cs.export_fmu, flutter by state space), "
            "so cs.flutter's other methods, cs.modes, cs.mistune... do not pay it")
_OPERATORS = ("the aerodynamic operators (Possio, subsonic and supersonic cascades, flat plate, strip "
              "theory, modal tables) cost +0.5-1.0 s of scipy on top of `import cascade_sim.aero` "
              "(measured); a model loads the one it asks for")

#: (importer prefix, imported prefix, reason); a prefix matches a module or its sub-modules
#: (one ending in "." only its sub-modules)
LAZY: list[tuple[str, str, str]] = [
    ("cascade_sim.cli", "cascade_sim.api", _CLI),
    ("cascade_sim.cli", "cascade_sim.config", _CLI),
    ("cascade_sim.cli", "cascade_sim.limits", _CLI),
    ("cascade_sim.cli", "cascade_sim.operating_map", _CLI),
    ("cascade_sim.cli", "cascade_sim.timedomain", _CLI + "; " + _CONTROL),
    ("cascade_sim.api", "cascade_sim.statespace", _CONTROL),
    ("cascade_sim.api", "cascade_sim.stability.statespace_eigen", _CONTROL),
    ("cascade_sim.api", "cascade_sim.timedomain", _CONTROL),
    ("cascade_sim.api", "cascade_sim.runup", _CONTROL),
    ("cascade_sim.api", "cascade_sim.fmu.rotor", _CONTROL),
    ("cascade_sim.aero", "cascade_sim.aero.", _OPERATORS),
    ("cascade_sim.config", "cascade_sim.aero.",
     "model validation checks the flat-plate options against the operator's own limits "
     "(NEAR_TANDEM_DEG, the supersonic band) only for a cascade model: " + _OPERATORS),
    ("cascade_sim.verification", "cascade_sim",
     "the verification report sits on top (beside cli and api): each case imports the public "
     "modules it exercises when it runs, so registering `cascade-sim verify` loads none of them "
     "(test_verify: building the parser loads no case and no scipy)"),
]


#: the layers, top first: (name, module prefixes).  Issue 21 item 2's order, cli → api →
#: analyses → statespace/rfa → aero/structure → config/rotor/errors, refined to what the
#: build step does (model → blade → rotor, docs/design.md): the rotor is built from the
#: model (config) and the blade (structure), so rotor sits above config, and config (the
#: model, which builds the blade's modal data) above aero/structure; the helpers every
#: layer uses (errors, io_utils, transforms, ...) are the floor.  A module imports only
#: its own layer or lower ones (test_layering), at module or function level.
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    ("top", ("cascade_sim.cli", "cascade_sim.verification")),
    ("api", ("cascade_sim.api", "cascade_sim")),  # `cascade_sim` itself: the cs.* namespace
    ("analyses", ("cascade_sim.stability", "cascade_sim.timedomain", "cascade_sim.mistuning",
                  "cascade_sim.assembly", "cascade_sim.fmu", "cascade_sim.plots",
                  "cascade_sim.operating_map", "cascade_sim.runup")),
    ("statespace/rfa", ("cascade_sim.statespace", "cascade_sim.statespace_poles",
                        "cascade_sim.rotorfit", "cascade_sim.cutoff_order", "cascade_sim.speedfit", "cascade_sim.rfa",
                        "cascade_sim.fitcache",
                        "cascade_sim.fitdata", "cascade_sim.fitrefine", "cascade_sim.fitrefusals")),
    ("rotor", ("cascade_sim.rotor",)),
    ("config", ("cascade_sim.config", "cascade_sim.config_blade", "cascade_sim.config_values")),
    ("aero/structure", ("cascade_sim.aero", "cascade_sim.structure", "cascade_sim.limits")),
    ("floor", ("cascade_sim.errors", "cascade_sim.io_utils", "cascade_sim.transforms",
               "cascade_sim.options", "cascade_sim.validity", "cascade_sim.heartbeat",
               "cascade_sim.discrete", "cascade_sim._kernels", "cascade_sim._compat",
               "cascade_sim.cachelimit")),
]

#: imports from a lower layer to a higher one that are allowed: (importer prefix, imported
#: prefix, reason).  None today: statespace's eigen-analysis moved up to
#: stability.statespace_eigen, the modes/response Result builders up to
#: api.assembly_analysis, and config (the model) sits above the operators it checks.
UPWARD: list[tuple[str, str, str]] = []


def layer(module: str) -> int:
    """Index in :data:`LAYERS` (0 = top) of ``module``: its longest matching prefix."""
    best, depth = None, -1
    for k, (_, prefixes) in enumerate(LAYERS):
        for pre in prefixes:
            if _match(pre, module) and pre.count(".") > depth:
                best, depth = k, pre.count(".")
    if best is None:
        raise KeyError(f"{module} is in no layer of tests/layering_rules.py LAYERS")
    return best


def upward_reason(importer: str, target: str) -> str | None:
    """The reason ``importer`` may import ``target`` of a higher layer, or None."""
    for a, b, why in UPWARD:
        if _match(a, importer) and _match(b, target):
            return why
    return None


def _match(prefix: str, module: str) -> bool:
    if prefix.endswith("."):
        return module.startswith(prefix)
    return module == prefix or module.startswith(prefix + ".")


def lazy_rule(importer: str, target: str) -> int | None:
    """Index in :data:`LAZY` of the first rule letting ``importer`` import ``target`` lazily."""
    for k, (a, b, _) in enumerate(LAZY):
        if _match(a, importer) and _match(b, target):
            return k
    return None


def lazy_reason(importer: str, target: str) -> str | None:
    """The reason ``importer`` may import ``target`` inside a function, or None."""
    for a, b, why in LAZY:
        if _match(a, importer) and _match(b, target):
            return why
    return None
