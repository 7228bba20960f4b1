"""Where a time-domain model is valid: disturbance frequency content against the fit's range.

A rational fit made on data up to k_max represents the aerodynamics for circular
frequencies ω ≤ k_max·U/b (:meth:`cascade_sim.statespace.RotorFit.valid_frequency`);
above, the model extrapolates.  :func:`check_scenario` estimates the highest frequency each
disturbance excites and warns (:class:`~cascade_sim.errors.RangeWarning`) when it lies
above that range, naming the disturbance, the frequency and the limit.

"Highest frequency" is where the amplitude spectrum of the excitation has fallen to 1 %
of its peak (estimates from the spectra's envelopes, T the pulse duration):

* half-sine pulse 5/T (envelope ∝ 1/(4f²T²)), triangle 6.4/T (sinc²), rectangle 32/T
  (sinc, 1/(πfT)); a 1−cos gust of length λ at speed U: 3U/λ;
* a discontinuous signal (velocity jump, sharp-edged gust, prescribed step, ramp or
  impulse) excites everything the march resolves: the Nyquist frequency 1/(2Δt);
* circumferential patterns at rotor speed Ω (rev/s): wakes of angular width w,
  3.03/w·Ω (a Gaussian's harmonics fall to 1 % at n·w = √(2 ln 100)) or the highest
  given harmonic; distortion the highest order times Ω; rotating stall
  cells·(1 − speed fraction)·Ω (Gaussian cells as the wakes);
* a casing rub: the blade passes the incursion zone Δθ in Δθ/(2πΩ) s, a smooth sin² bump,
  so 3/T_pass (the contact itself is broadband; that part is not estimated);
* a prescribed sine: its frequency.

The structural modes themselves are checked too: a blade frequency above the range means
the model's own dynamics are extrapolated.

Disturbances are checked only for sources with a finite k range (tables: data from outside,
nothing known beyond k_hi).  A built-in operator (Theodorsen, the flat-plate cascade) is
defined at every k; its fit's range is a choice (``[fit] k_max``), and the rational form
carries the operator's high-k asymptotics (apparent mass in A2 p², the circulatory limit in
A0 + Σ lags): the shipped Wagner and Küssner scenarios, whose steps excite up to the
Nyquist frequency, match the exact indicial functions within 0.02 % for s ≥ 0.5 with fits
to k ≈ 3–8 (tests/test_scenarios.py).
"""

from __future__ import annotations

import math
import warnings

from .errors import RangeWarning

_PULSE = {"half_sine": 5.0, "triangle": 6.4, "rectangle": 32.0}
_GAUSS = math.sqrt(2.0 * math.log(100.0))


def disturbance_frequency(kind: str, p: dict, dt: float, velocity: float) -> tuple[float, str]:
    """Highest frequency (Hz) a disturbance excites (module docstring) and why."""
    nyq = 0.5 / dt
    if kind == "impact":
        if "velocity" in p:
            return nyq, "a velocity jump (discontinuous: up to the Nyquist frequency 1/(2Δt))"
        c = _PULSE[p["shape"]]
        return c / p["duration"], f"a {p['shape']} pulse of {p['duration']:g} s ({c:g}/T)"
    if kind == "gust":
        if p["shape"] == "sharp":
            return nyq, "a sharp-edged gust (discontinuous: up to the Nyquist frequency 1/(2Δt))"
        u = p.get("velocity", velocity)
        return 3.0 * u / p["length"], f"a 1-cos gust of length {p['length']:g} m (3U/λ)"
    if kind == "prescribed":
        if p["signal"] == "sine":
            return p["frequency"], "the prescribed sine"
        return nyq, f"a prescribed {p['signal']} (up to the Nyquist frequency 1/(2Δt))"
    rev = p.get("rotor_speed", 0.0) / 60.0
    if kind == "wakes":
        if "harmonics" in p:
            return p["count"] * len(p["harmonics"]) * rev, "the highest wake harmonic"
        return _GAUSS / p["width"] * rev, f"Gaussian wakes {p['width']:g} rad wide"
    if kind == "distortion":
        return max(p["orders"]) * rev, "the highest distortion order"
    if kind == "rotating_stall":
        base = p["cells"] * (1.0 - p["speed_fraction"]) * rev
        if "width" in p:
            return max(base, _GAUSS / p["width"] * (1.0 - p["speed_fraction"]) * rev), "Gaussian stall cells"
        return base, "the stall cells' passing frequency"
    if kind == "rub":
        t_pass = math.radians(p["zone_extent"]) / (2 * math.pi * rev)
        return 3.0 / t_pass, f"the passage of the {p['zone_extent']:g}° incursion zone (3/T_pass)"
    return 0.0, ""


def check_scenario(scen, rotor, fit) -> list[str]:
    """Warn for every disturbance (and blade mode) above the fit's valid frequency range.

    Returns the warning messages (also issued as :class:`RangeWarning`).
    """
    if fit is None:
        return []
    U, b = rotor.velocity, rotor.semi_chord
    msgs = []
    limits = {"motion": fit.valid_frequency(U, b) / (2 * math.pi),
              "gust": fit.valid_frequency(U, b, part="gust") / (2 * math.pi)}
    f_blade = rotor.max_frequency() * rotor.omega_ref / (2 * math.pi)  # the assembly's when coupled
    if f_blade > limits["motion"]:
        msgs.append(f"{scen.file}: the highest blade frequency {f_blade:.6g} Hz lies above the aerodynamic "
                    f"fit's valid range ({limits['motion']:.6g} Hz = k_max·U/(2πb), k_max = {fit.k_max:.4g}): "
                    "the model's own dynamics are extrapolated; extend the table to higher k")
    finite = getattr(fit, "finite_data", True)
    for d in (scen.disturbances if finite else ()):
        part = "gust" if d.kind in ("gust", "wakes", "distortion", "rotating_stall") else "motion"
        f, why = disturbance_frequency(d.kind, d.params, scen.time_step, U)
        lim = limits[part]
        if f > lim:
            kmax = fit.k_max if part == "motion" else fit.gust_k_max
            msgs.append(f"{scen.file}: [disturbance[{d.index}]] {d.kind} excites frequencies up to "
                        f"{f:.6g} Hz ({why}), above the {part} fit's valid range {lim:.6g} Hz "
                        f"(k_max = {kmax:.4g} at U = {U:g} m/s, b = {b:g} m); the response there is "
                        "extrapolated — extend the data to k = "
                        f"{2 * math.pi * f * b / U:.4g} or smooth the disturbance")
    for m in msgs:
        warnings.warn(m, RangeWarning, stacklevel=2)
    return msgs
