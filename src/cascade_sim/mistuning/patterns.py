"""Mistuning patterns and their cost (seed eq.90a): checks, alternate/random/measured
patterns, ψ, and the design-vector helpers shared by the design and sampling modules."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..io_utils import read_text
from ..limits import check_seed
from ..errors import AnalysisError, ModelError
from ..rotor import Rotor

KINDS = ("mass", "stiffness", "both")
PATTERNS = ("alternate", "optimal", "random", "measured", "tuned")


# ============================================================================ checks
def check_rms(rms: float, name: str = "rms") -> float:
    try:
        r = float(rms)
    except (TypeError, ValueError):
        raise AnalysisError(f"{name}: value {rms!r}: expected a finite number >= 0 (a fraction, 0.01 for 1 %)") from None
    if not math.isfinite(r) or r < 0:
        raise AnalysisError(f"{name}: value {rms!r}: expected a finite number >= 0 (a fraction, 0.01 for 1 %)")
    return r


def check_count(value, name: str, what: str) -> int:
    """An integer >= 1 (``what`` says what it counts, for the message), refused in the
    ``NAME: value V: expected ...`` form of every option error (``--samples: value -3: ...``)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        shown = value.item() if isinstance(value, np.generic) else value
        raise AnalysisError(f"{name}: value {shown!r}: expected an integer >= 1 ({what})")
    return int(value)


def check_kind(kind: str) -> str:
    if kind not in KINDS:
        raise AnalysisError(f"kind = {kind!r}: expected one of {list(KINDS)}")
    return kind


#: the range of a design's target margin ζ̄: a damping ratio strictly between -1 and 1 (critical
#: damping).  A negative ζ̄ is a design that only reduces an instability (the seed's Fig. 11 cost
#: curve, and models/supersonic/seed_figures.py's ζ̄ = -0.002 design); a ζ̄ the tuned rotor
#: already meets needs no mistuning (the design is the tuned rotor)
TARGET_RANGE = ("(-1, 1) (the least damping ratio ζ̄ the design buys: 0 is the flutter boundary, a negative "
                "target only reduces an instability, 1 is critical damping)")


def check_target(z: float, name: str = "target_damping") -> float:
    """A design's target margin ζ̄: a finite damping ratio -1 < ζ̄ < 1 (:data:`TARGET_RANGE`)."""
    shown = z.item() if isinstance(z, np.generic) else z
    try:
        zz = float(z)
    except (TypeError, ValueError):
        raise AnalysisError(f"{name}: value {shown!r}: expected a finite damping ratio in {TARGET_RANGE}") from None
    if not math.isfinite(zz) or not -1.0 < zz < 1.0:
        raise AnalysisError(f"{name}: value {shown!r} is outside the range {TARGET_RANGE}")
    return zz


def check_positive(values: NDArray, what: str) -> None:
    """Mistuning ε (or δ) ≤ -1 makes a mass (stiffness) non-positive."""
    bad = ~np.isfinite(values) | (values <= -1.0)
    if np.any(bad):
        idx = np.argwhere(bad)[0]
        v = values[tuple(idx)]
        where = f"blade {idx[-1]}" + (f" of sample {idx[0]}" if values.ndim > 1 else "")
        raise ModelError(f"{what} mistuning {v!r} at {where} makes the blade's {what} non-positive or not finite "
                         f"(expected a finite fraction > -1)", key=f"mistuning.{what}")


# ============================================================================ patterns
def alternate_pattern(n_blades: int, amplitude: float) -> NDArray[np.float64]:
    """Alternate mistuning +Δ, -Δ, +Δ, ... (blade 0 positive).

    For odd N the last blade is +Δ next to blade 0 (the alternation breaks once);
    ψ (eq.90a) of this pattern is |Δ| for every N.

    Parameters
    ----------
    n_blades : int
        N.
    amplitude : float
        Δ.

    Returns
    -------
    numpy.ndarray, shape (N,)
    """
    if not math.isfinite(amplitude) or abs(amplitude) >= 1:
        raise AnalysisError(f"amplitude = {amplitude!r}: expected a finite fraction in (-1, 1)")
    return float(amplitude) * alternating_signs(n_blades)


def alternating_signs(n_blades: int) -> NDArray[np.float64]:
    """+1, -1, +1, ... (N values)."""
    return np.where(np.arange(int(n_blades)) % 2 == 0, 1.0, -1.0)


def random_pattern(n_blades: int, rms: float, seed: int | np.random.SeedSequence | None = 0,
                   size: int | None = None, zero_mean: bool = False) -> NDArray[np.float64]:
    """Independent normal blade mistunings with standard deviation ``rms`` (seeded, reproducible).

    Parameters
    ----------
    n_blades : int
        N.
    rms : float
        Standard deviation of each ε_i (a fraction: 0.01 is 1 %).
    seed : int or SeedSequence
        The same seed gives the same pattern.
    size : int, optional
        Number of patterns; the result is (size, N) then, else (N,).
    zero_mean : bool
        Subtract each pattern's mean (then the centroid of eq.88 stays put).

    Returns
    -------
    ndarray (N,) or (size, N)
        ε_i = rms·z_i, z_i independent standard normal (``numpy.random.default_rng(seed)``).
    """
    r = check_rms(rms)
    if not (seed is None or isinstance(seed, np.random.SeedSequence)):
        seed = check_seed(seed)
    rng = np.random.default_rng(seed)
    x = r * rng.standard_normal((1 if size is None else int(size), int(n_blades)))
    if zero_mean:
        x -= x.mean(axis=1, keepdims=True)
    return x[0] if size is None else x


def read_measured(path: str | Path) -> NDArray[np.float64]:
    """Read one value per blade from a text/CSV file (first numeric column; ``#`` comments,
    blank lines and a non-numeric header line are skipped).

    Parameters
    ----------
    path : path-like
        The file.

    Returns
    -------
    numpy.ndarray
        One value per blade, in file order.
    """
    path = Path(path)
    lines = read_text(path, "file of measured blade values").splitlines()
    vals = []
    for no, line in enumerate(lines, 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        tok = line.replace(",", " ").replace(";", " ").split()[0]
        try:
            vals.append(float(tok))
        except ValueError:
            if vals:
                raise ModelError(f"line {no}: {tok!r} is not a number (expected one value per blade)",
                                 file=str(path)) from None
    if not vals:
        raise ModelError("no numeric values found (expected one value per blade)", file=str(path))
    return np.asarray(vals)


def measured_pattern(values: ArrayLike | str | Path, quantity: str = "frequency", nominal: float | None = None,
                     applies_to: str = "stiffness") -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mistuning (ε, δ) from measured blade frequencies or masses.

    A blade's frequency is ω_i = ω₀ sqrt((1+δ_i)/(1+ε_i)) (see :mod:`cascade_sim.rotor`), so
    a measured frequency f_i is attributed either to stiffness, δ_i = (f_i/f₀)² - 1, or to
    mass, ε_i = (f₀/f_i)² - 1 (``applies_to``); a measured mass gives ε_i = m_i/m₀ - 1.

    Parameters
    ----------
    values : array_like or path
        One value per blade (a file is read with :func:`read_measured`).
    quantity : {"frequency", "mass"}
    nominal : float, optional
        f₀ or m₀; default the mean of the values (then the pattern is centred).
    applies_to : {"stiffness", "mass"}
        Only for frequencies.

    Returns
    -------
    (eps, delta) : ndarrays (N,)
    """
    v = read_measured(values) if isinstance(values, (str, Path)) else np.asarray(values, dtype=float)
    if v.ndim != 1 or v.size < 1 or not np.all(np.isfinite(v)) or np.any(v <= 0):
        raise ModelError(f"measured {quantity}s must be finite values > 0, one per blade, got {v!r}")
    if quantity not in ("frequency", "mass"):
        raise AnalysisError(f"quantity = {quantity!r}: expected 'frequency' or 'mass'")
    ref = float(np.mean(v)) if nominal is None else float(nominal)
    if not math.isfinite(ref) or ref <= 0:
        raise AnalysisError(f"nominal = {nominal!r}: expected a finite value > 0")
    zero = np.zeros_like(v)
    if quantity == "mass":
        return v / ref - 1.0, zero
    if applies_to == "stiffness":
        return zero, (v / ref) ** 2 - 1.0
    if applies_to == "mass":
        return (ref / v) ** 2 - 1.0, zero
    raise AnalysisError(f"applies_to = {applies_to!r}: expected 'stiffness' or 'mass'")


def mistuning_cost(x: ArrayLike, n: int = 4) -> float:
    """ψ = [(1/N) Σ x_i^n]^{1/n} (eq.90a), x the blade mistunings (all of them if mass and
    stiffness are both designed).  n = 4 penalises a single large ("rogue") blade.

    Parameters
    ----------
    x : array_like
        The blade mistunings.
    n : int
        The norm's order.

    Returns
    -------
    float
        ψ.
    """
    x = np.asarray(x, dtype=float).ravel()
    if x.size == 0:
        return 0.0
    return float(np.mean(np.abs(x) ** n) ** (1.0 / n))


def split_design(x: NDArray, kind: str, n_blades: int) -> tuple[NDArray, NDArray]:
    """Design vector → (ε, δ) for ``kind`` (x has N or 2N entries, batch dims allowed)."""
    z = np.zeros(x.shape[:-1] + (n_blades,))
    if kind == "mass":
        return x, z
    if kind == "stiffness":
        return z, x
    return x[..., :n_blades], x[..., n_blades:]


def rotor_with_blades(rotor: Rotor, n_blades: int) -> Rotor:
    """The same blade and flow on a tuned rotor of ``n_blades`` blades (for the Fig. 11 N study).

    Parameters
    ----------
    rotor : Rotor
    n_blades : int
        The new N.

    Returns
    -------
    Rotor
    """
    z = np.zeros(int(n_blades))
    return dataclasses.replace(rotor, n_blades=int(n_blades), mass_mistuning=z, stiffness_mistuning=z,
                               mode_mistuning=None)



def apply_errors(eps0: NDArray, dlt0: NDArray, errors: NDArray, kind: str) -> tuple[NDArray, NDArray]:
    """Base pattern plus errors (S, N) or (S, 2N) → batched (ε, δ)."""
    N = eps0.size
    if kind == "mass":
        return eps0[None] + errors, np.broadcast_to(dlt0, errors.shape)
    if kind == "stiffness":
        return np.broadcast_to(eps0, errors.shape), dlt0[None] + errors
    return eps0[None] + errors[:, :N], dlt0[None] + errors[:, N:]
