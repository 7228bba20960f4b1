"""``cascade-sim modes MODEL.toml`` and ``cascade-sim response MODEL.toml --engine-order E``:
the bladed-disk commands (:mod:`cascade_sim.assembly`).

:func:`register` adds both parsers; each sets ``args.run_assembly`` to the function
running it.  The functions parse nothing but their arguments: the analysis is
:func:`cascade_sim.assembly.analysis.modes_analysis` / ``response_analysis``; here we
print, write the JSON (atomic, strict: no NaN) and the plots.
"""

from __future__ import annotations

import argparse

import numpy as np

from .errors import OptionError
from .io_utils import check_output_dir, check_output_file, printer, write_json


def parse_sweep(text: str) -> np.ndarray:
    """``--sweep F0:F1:N``: N frequencies (Hz) from F0 to F1 (0 < F0 < F1, 2 <= N <= 100000)."""
    try:
        a, b, n = text.split(":")
        a, b, n = float(a), float(b), int(n)
    except ValueError:
        raise OptionError(f"--sweep: expected F0:F1:N (Hz, Hz, count), got {text!r}") from None
    if not (np.isfinite([a, b]).all() and 0 < a < b and 2 <= n <= 100000):
        raise OptionError(f"--sweep: expected 0 < F0 < F1 and 2 <= N <= 100000, got {text!r}")
    return np.linspace(a, b, n)


def _load(model_path: str, scatter: float | None, seed: int, kind: str = "stiffness"):
    from .aero import make_source
    from .assembly.analysis import scattered
    from .config import load_model
    from .rotor import Rotor

    model = load_model(model_path)
    rotor = scattered(Rotor.from_model(model), scatter, seed, kind)
    return model, rotor, make_source(model)


def run_modes(model_path: str, json_path: str | None = None, plot_dir: str | None = None, aero: str = "fixed-k",
              rpm: float | None = None, engine_orders=None, scatter: float | None = None, seed: int = 0,
              quiet: bool = False):
    """The ``modes`` command; returns the :class:`~cascade_sim.assembly.analysis.ModesResult`."""
    from .assembly.analysis import modes_analysis

    say = printer(quiet)
    json_path and check_output_file(json_path, "--json")
    plot_dir and check_output_dir(plot_dir, "--plot")
    model, rotor, source = _load(model_path, scatter, seed)
    if rpm is None and model.speed and "rpm" in model.speed:
        rpm = float(np.max(model.speed["rpm"]))
    if rpm is not None and not (np.isfinite(rpm) and rpm > 0):
        raise OptionError(f"--rpm: expected a positive speed, got {rpm!r}")
    res = modes_analysis(rotor, source, model.name, aero=None if aero == "none" else aero, rpm=rpm,
                         engine_orders=engine_orders)
    d = res.to_json()
    say(f"{model.name}: {d['n_blades']} blades × {d['n_coordinates']} coordinates {d['coordinates']}, "
        f"{'coupled' if d['coupled'] else 'uncoupled'}")
    F = np.asarray(d["tuned"]["frequency_hz"])
    zeta = np.asarray(d["aero_damping"]["damping_ratio"]) if "aero_damping" in d else None
    say(f"{'ND':>4} " + " ".join(f"{'f' + str(p) + ' (Hz)':>12}" + (f"{'ζ_aero':>10}" if zeta is not None else "")
                                 for p in range(F.shape[1])))
    for n in range(F.shape[0] // 2 + 1):
        say(f"{n:>4} " + " ".join(f"{F[n, p]:>12.3f}" + (f"{zeta[n, p]:>10.5f}" if zeta is not None else "")
                                  for p in range(F.shape[1])))
    if "mistuned" in d:
        loc = np.asarray(d["mistuned"]["localisation"])
        j = int(np.argmax(loc))
        say(f"mistuned: most localised mode {j} at {d['mistuned']['frequency_hz'][j]:.3f} Hz holds "
            f"{loc[j]:.3f} of its energy on one blade (tuned: 1/N = {1 / d['n_blades']:.3f})")
    for c in d.get("interference", {}).get("crossings", []):
        say(f"ZZENF: EO {c['engine_order']} meets ND {c['nodal_diameter']} family {c['family']} "
            f"({c['frequency_hz']:.2f} Hz, excitation {c['excitation_hz']:.2f} Hz)")
    if json_path:
        write_json(json_path, d)
        say(f"wrote {json_path}")
    if plot_dir:
        for p in res.plot(plot_dir):
            say(f"wrote {p}")
    return res


def run_response(model_path: str, engine_order: int, sweep_hz: np.ndarray | None = None, json_path: str | None = None,
                 plot_dir: str | None = None, dof: str | None = None, scatter: float | None = None, seed: int = 0,
                 samples: int = 0, rms: float = 0.01, kind: str = "stiffness", quiet: bool = False,
                 worst_case: float | None = None):
    """The ``response`` command; returns the :class:`~cascade_sim.assembly.analysis.ResponseResult`."""
    from .assembly.analysis import response_analysis

    say = printer(quiet)
    json_path and check_output_file(json_path, "--json")
    plot_dir and check_output_dir(plot_dir, "--plot")
    if samples < 0 or samples > 100000:
        raise OptionError(f"--samples: expected 0..100000, got {samples}")
    if not (np.isfinite(rms) and 0 < rms < 0.3):
        raise OptionError(f"--rms: expected 0 < RMS < 0.3, got {rms!r}")
    if worst_case is not None and not (np.isfinite(worst_case) and 0 < worst_case < 0.3):
        raise OptionError(f"--worst-case: expected an RMS 0 < R < 0.3, got {worst_case!r}")
    model, rotor, source = _load(model_path, scatter, seed)
    if worst_case is not None and rotor.n_dof != 1:
        raise OptionError(f"--worst-case: {model_path}: the worst-case search is for one coordinate per blade "
                          f"(Whitehead's setting), the blade has {rotor.n_dof} {list(rotor.dofs)}")
    om = None if sweep_hz is None else sweep_hz * 2 * np.pi / rotor.omega_ref
    res = response_analysis(rotor, source, engine_order, om, model.name, dof=dof, samples=samples, rms=rms,
                            kind=kind, seed=seed, worst_case=worst_case)
    d = res.to_json()
    say(f"{model.name}: engine order {engine_order}, {len(d['omega'])} frequencies "
        f"{d['frequency_hz'][0]:.3f}..{d['frequency_hz'][-1]:.3f} Hz, response of {d['dof']}")
    say(f"tuned peak {d['tuned_peak']:.6g} at {d['tuned_peak_frequency_hz']:.4f} Hz; mistuned peak "
        f"{d['peak']:.6g} at {d['peak_frequency_hz']:.4f} Hz: amplification {d['amplification']:.4f} "
        f"(Whitehead (1+√N)/2 = {d['whitehead_bound']:.4f}, "
        f"{'a theorem here' if d['whitehead_theorem_applies'] else 'not guaranteed: ' + d['whitehead_note']})")
    if "montecarlo" in d:
        mc = d["montecarlo"]
        say(f"Monte Carlo ({mc['samples']} samples, {mc['kind']} RMS {mc['rms']:g}): amplification mean "
            f"{mc['mean']:.4f}, 95 % {mc['p95']:.4f}, max {mc['max']:.4f}")
    if "worst_case" in d:
        wc = d["worst_case"]
        say(f"worst case ({wc['kind']} RMS {wc['rms']:g}): amplification {wc['amplification']:.4f} = "
            f"{100 * wc['fraction_of_bound']:.1f} % of Whitehead's bound")
    if json_path:
        write_json(json_path, d)
        say(f"wrote {json_path}")
    if plot_dir:
        for p in res.plot(plot_dir):
            say(f"wrote {p}")
    return res


def _int_list(text: str) -> list[int]:
    try:
        v = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected integers E1,E2,..., got {text!r}") from None
    if not v or min(v) < 0:
        raise argparse.ArgumentTypeError(f"expected non-negative integers, got {text!r}")
    return v


def _modes(args):
    return run_modes(args.model, args.json, args.plot, args.aero, args.rpm, args.engine_orders, args.scatter,
                     args.seed, args.quiet)


def _response(args):
    sweep = parse_sweep(args.sweep) if args.sweep else None
    return run_response(args.model, args.engine_order, sweep, args.json, args.plot, args.dof, args.scatter,
                        args.seed, args.samples, args.rms, args.kind, args.quiet, args.worst_case)


def register(sub) -> None:
    """Add the ``modes`` and ``response`` parsers to the CLI's subparsers."""
    m = sub.add_parser("modes", help="bladed disk: frequencies vs nodal diameter, mistuned modes, localisation")
    m.add_argument("model", help="model file (TOML), [coupling] or [structure] for a coupled disk")
    m.add_argument("--json", metavar="FILE", help="write the results as JSON")
    m.add_argument("--plot", metavar="DIR", help="write the ND, ZZENF and localisation diagrams here")
    m.add_argument("--aero", choices=("fixed-k", "pk", "none"), default="fixed-k",
                   help="aerodynamic damping per nodal diameter (default fixed-k)")
    m.add_argument("--rpm", type=float, help="rotor speed of the ZZENF diagram (default the operating line's top)")
    m.add_argument("--engine-orders", type=_int_list, metavar="E1,E2,...", help="engine orders (default 0..2N)")
    m.add_argument("--scatter", type=float, metavar="RMS", help="add random blade stiffness mistuning of this RMS")
    m.add_argument("--seed", type=int, default=0, help="seed of --scatter / --samples (default 0)")
    m.add_argument("--quiet", action="store_true", help="print nothing but errors")
    m.set_defaults(run_assembly=_modes)

    r = sub.add_parser("response", help="bladed disk: engine-order forced response, amplification, Whitehead")
    r.add_argument("model", help="model file (TOML)")
    r.add_argument("--engine-order", type=int, required=True, metavar="E", help="engine order of the excitation")
    r.add_argument("--sweep", metavar="F0:F1:N", help="frequencies (Hz); default a band about the resonances")
    r.add_argument("--dof", help="blade coordinate whose amplitude is reported (default the reference one)")
    r.add_argument("--scatter", type=float, metavar="RMS", help="add random blade stiffness mistuning of this RMS")
    r.add_argument("--samples", type=int, default=0, help="Monte Carlo samples of extra scatter (default 0)")
    r.add_argument("--rms", type=float, default=0.01, help="Monte Carlo scatter RMS (default 0.01)")
    r.add_argument("--kind", choices=("mass", "stiffness"), default="stiffness", help="Monte Carlo scatter kind")
    r.add_argument("--worst-case", type=float, metavar="RMS",
                   help="also the worst --kind pattern of this RMS (one coordinate per blade)")
    r.add_argument("--seed", type=int, default=0, help="seed of --scatter / --samples (default 0)")
    r.add_argument("--json", metavar="FILE", help="write the results as JSON")
    r.add_argument("--plot", metavar="DIR", help="write the response plot here")
    r.add_argument("--quiet", action="store_true", help="print nothing but errors")
    r.set_defaults(run_assembly=_response)
