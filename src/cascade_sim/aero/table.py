"""Tabulated aerodynamic coefficients ℓ(β, k) on a (β, k) grid, and their files.

:class:`AeroTable` is an :class:`~cascade_sim.aero.source.AeroSource` backed by
coefficients on a rectangular grid of interblade phase angles β and reduced
frequencies k — typically the output of another code (CFD, a linearised
solver) written in the ℓ-notation of the seed's eq.B4::

    L/b  = πρb²ω² (ℓ_hh h̄/b + ℓ_hα ᾱ + ℓ_hw w̄/U)
    M/b² = πρb²ω² (ℓ_αh h̄/b + ℓ_αα ᾱ + ℓ_αw w̄/U)

e^{jωt}; k = ωb/U; h positive down, α positive nose up about the elastic
axis a (semi-chords aft of mid-chord), L positive up, M positive nose up; w
the upwash (positive up) of the gust w = w̄ e^{j(ωt − kx/b)}, its phase w̄
taken at mid-chord or at the leading edge (``gust_reference``); blade i
moves as q̄ e^{j(ωt + iβ)}.  Use :mod:`cascade_sim.aero.conventions` to
convert coefficients given in the c_l notation (eq.B1-B3) first.

Interpolation
-------------
* In k: a not-a-knot cubic spline of Q = k²ℓ (complex) through the table's
  k points, per β and per coefficient.  k²ℓ is used rather than ℓ because it is
  finite and smooth down to k = 0; a table in the ``"k2l"`` convention may
  start at k = 0, and its k²ℓ values there are knots like any other (so
  requests down to k = 0 are served); an ``"ell"`` table cannot contain k = 0
  (ℓ ~ 1/k²) and requests below its lowest k raise.  The interpolation error
  of a cubic spline is O(h⁴ max|d⁴Q/dk⁴|), h the k spacing; note that for
  real aerodynamics Q has a k ln k term at small k (Theodorsen's C(k) =
  1 + O(k ln k)), so in an interval touching k = 0 the accuracy is only
  first order — space the k points finely there.  A k outside
  [k_min, k_max] (beyond a relative rounding tolerance of 1e-12) raises
  :class:`~cascade_sim.errors.AeroError`: nothing is extrapolated.
* In β: values at β on the grid (modulo 2π, to 1e-9 rad) are the table's.
  Other β are interpolated periodically (period 2π) with an
  :class:`AeroInterpolationWarning`: trigonometric (FFT) interpolation when
  the grid is uniform around the circle (β_n = β_0 + 2πn/N; the Nyquist term
  of an even N split as a cosine), a periodic cubic spline otherwise; a table
  with a single β is treated as independent of β (with the same warning).

Files
-----
CSV (one row per (β, k), β outer and k inner, both increasing) or JSON; see
``docs_table_format.md`` and :func:`read_table`.  Files hold ℓ (convention
``"ell"``, k > 0) or k²ℓ (convention ``"k2l"``, k ≥ 0) in the columns
``l_hh_re ... l_aw_im``.  Writes go to a temporary file in the target directory
that is then renamed over the target (:func:`os.replace`), so a reader never
sees a half-written table.
"""

from __future__ import annotations

import json
import os
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline

from ..errors import AeroError
from ..io_utils import read_csv, read_text, write_atomic
from .conventions import shift_elastic_axis, shift_gust_reference
from .source import COEFF_INDEX, COEFFS, AeroSource, as_beta, as_k

#: Value of the ``format`` key of table files.
FORMAT = "cascade_sim.aero_table"
#: Current file-format version.
VERSION = 1
#: Columns of a table CSV file, in the order written.
FILE_COLUMNS = ("beta_deg", "k") + tuple(f"{c}_{part}" for c in COEFFS for part in ("re", "im"))
#: Metadata keys of a CSV file (``# key = value`` lines at the top).
CSV_METADATA_KEYS = ("format", "version", "elastic_axis", "gust_reference", "convention",
                     "description", "mach", "gap_chord", "stagger")
#: Accepted ``convention`` values: ℓ (eq.B4) or k²ℓ in the coefficient columns.
CONVENTIONS = ("ell", "k2l")
#: Accepted ``gust_reference`` values.
GUST_REFERENCES = ("midchord", "leading_edge")
#: Minimum number of k points (a cubic spline needs 4).
MIN_K_POINTS = 4

_BETA_MATCH_TOL = 1e-9       # rad: a requested β this close to a grid β (mod 2π) is on the grid
_BETA_REPEAT_TOL_DEG = 1e-9  # deg: grid β closer than this modulo 360 are "repeated"
_K_RANGE_RTOL = 1e-12        # relative tolerance of the k-range check (rounding only)
_TWO_PI = 2.0 * np.pi


class AeroInterpolationWarning(UserWarning):
    """Coefficients were interpolated in β between the points of a table's β grid."""


# ---------------------------------------------------------------------------- helpers

def table_error(where: str, message: str, column: str | None = None) -> AeroError:
    col = f"[{column}] " if column not in (None, "") else ""  # an unnamed column: the message names its line
    return AeroError(f"{where}: {col}{message}")


def quote(x: Any) -> str:
    """repr of a value, with numpy scalars shown as plain Python numbers/strings."""
    return repr(x.item() if isinstance(x, np.generic) else x)


def _fmt(values: NDArray, n: int = 5) -> str:
    vals = [repr(float(v)) for v in np.asarray(values).ravel()[:n]]
    more = ", ..." if np.asarray(values).size > n else ""
    return "[" + ", ".join(vals) + more + "]"


#: the largest magnitude of a number in a table file (coefficients of real blades are
#: below ~1e8 even as ℓ ~ 1/k² at small k; beyond this the k²ℓ spline overflows)
MAX_TABLE_VALUE = 1e100
#: the largest reduced frequency in a table (far beyond any fit's range)
MAX_TABLE_K = 1e4


def _check_missing_beta(where: str, beta_deg: NDArray[np.float64], gaps: NDArray[np.float64]) -> None:
    """Refuse a β grid that is a uniform grid 360°/n with a few angles missing (rows lost
    from a file, which periodic interpolation would otherwise paper over): every gap a
    whole multiple of the smallest one, which divides 360°, and at least 3/4 of the n
    angles present.  Deliberately non-uniform grids are not of that form and are kept."""
    step = float(gaps.min())
    n = 360.0 / step
    mult = gaps / step
    if (abs(n - round(n)) > 1e-6 * n or np.any(np.abs(mult - np.round(mult)) > 1e-6 * mult)
            or beta_deg.size == round(n) or beta_deg.size < 0.75 * round(n) or beta_deg.size < 3):
        return
    grid = beta_deg[0] + step * np.arange(round(n))
    have = np.round((beta_deg - beta_deg[0]) / step).astype(int)
    missing = np.setdiff1d(np.arange(round(n)), have)
    raise table_error(where, f"beta_deg = {_fmt(np.mod(grid[missing], 360.0))} missing: the other angles are a "
               f"uniform grid of step {step:.10g}° ({round(n)} angles); expected one block of rows per "
               "interblade phase angle (rows lost from the file?)", "beta_deg")


def check_grid(where: str, beta_deg: NDArray[np.float64], k: NDArray[np.float64],
                convention: str) -> None:
    """Validate the β (degrees) and k axes of a table; messages name ``where`` and the axis."""
    for name, ax in (("beta_deg", beta_deg), ("k", k)):
        if ax.ndim != 1 or ax.size == 0:
            raise table_error(where, f"must be a non-empty 1-D array, got shape {ax.shape}", name)
        bad = ~np.isfinite(ax)
        if bad.any():
            raise table_error(where, f"value {quote(ax[bad][0])} at index {np.flatnonzero(bad)[0]} "
                       "is not finite; expected a finite number", name)
    bad = (beta_deg < 0.0) | (beta_deg >= 360.0)
    if bad.any():
        raise table_error(where, f"value {quote(beta_deg[bad][0])} is outside [0, 360); expected an "
                   "interblade phase angle in degrees with 0 <= beta_deg < 360 "
                   "(360 is the same as 0)", "beta_deg")
    kbad = ((k < 0) if convention == "k2l" else (k <= 0)) | (k > MAX_TABLE_K)
    if kbad.any():
        need = ">= 0" if convention == "k2l" else ("> 0 (ℓ ~ 1/k²; only a convention = k2l "
                                                    "table may contain k = 0)")
        need += f" and <= {MAX_TABLE_K:g}"
        raise table_error(where, f"value {quote(k[kbad][0])} is not allowed; expected k {need}", "k")
    for name, ax in (("beta_deg", beta_deg), ("k", k)):
        step = np.diff(ax)
        if np.any(step == 0):
            i = np.flatnonzero(step == 0)[0]
            raise table_error(where, f"value {quote(ax[i])} appears twice; expected distinct values", name)
        if np.any(step < 0):
            i = np.flatnonzero(step < 0)[0]
            raise table_error(where, f"not sorted: {quote(ax[i])} is followed by {quote(ax[i + 1])}; "
                       "expected strictly increasing values", name)
    if beta_deg.size > 1:
        gaps = np.diff(np.append(beta_deg, beta_deg[0] + 360.0))
        if np.any(gaps < _BETA_REPEAT_TOL_DEG):
            i = np.flatnonzero(gaps < _BETA_REPEAT_TOL_DEG)[0]
            j = (i + 1) % beta_deg.size
            raise table_error(where, f"values {quote(beta_deg[i])} and {quote(beta_deg[j])} are the same "
                       "angle modulo 360; expected distinct interblade phase angles", "beta_deg")
        _check_missing_beta(where, beta_deg, gaps)
    if k.size < MIN_K_POINTS:
        raise table_error(where, f"only {k.size} reduced frequencies {_fmt(k)}; expected at least "
                   f"{MIN_K_POINTS} (cubic spline in k)", "k")


def check_choice(where: str, key: str, value: Any, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise table_error(where, f"value {quote(value)} is not allowed; expected one of {allowed}", key)
    return value


# ------------------------------------------------------------------------------ table

class AeroTable(AeroSource):
    """Aerodynamic coefficients ℓ(β, k) tabulated on a rectangular (β, k) grid.

    See the module docstring for the conventions and the interpolation.

    Parameters
    ----------
    beta : array_like, shape (n_beta,)
        Interblade phase angles, radians (degrees if ``degrees=True``), strictly
        increasing in [0, 2π) (resp. [0, 360)).
    k : array_like, shape (n_k,)
        Reduced frequencies ωb/U, strictly increasing, at least 4; > 0 for
        ``convention="ell"``, ≥ 0 for ``"k2l"``.
    data : array_like, shape (n_beta, n_k, 2, 3)
        ℓ (``convention="ell"``) or k²ℓ (``"k2l"``): rows (lift, moment),
        columns (h, α, w), as :meth:`AeroSource.k2l`.  Stored as given.
    elastic_axis : float
        a, semi-chords aft of mid-chord, about which the coefficients are given.
    gust_reference : {"midchord", "leading_edge"}
        Where the gust column's phase is referenced.
    convention : {"ell", "k2l"}
        What ``data`` holds.
    source : str, optional
        Where the table came from (a file path, a source's repr); prefixes
        error and warning messages.
    description : str
        One line of free text, written to files.
    mach : float, optional
        The relative Mach number of the flow the coefficients are for, when the table says
        it (metadata ``mach``); None: not stated.  A table with mach > 0 is compressible:
        ``fit --method auto`` goes straight to the complex-pole family, as for a
        compressible operator (:func:`cascade_sim.statespace_poles.fit_rotor_auto`).
    gap_chord, stagger : float, optional
        The cascade's s/c and stagger (degrees from axial) when the table states them
        (metadata ``gap_chord``, ``stagger``); with ``mach`` they give the acoustic cut-ons
        (:meth:`cut_ons`), which the complex-pole fit raises the order at where a blade
        mode sits on one (:mod:`cascade_sim.cutoff_order`).  None: not stated.
    degrees : bool
        ``beta`` is in degrees (kept exactly, so files round-trip bit for bit).

    Attributes
    ----------
    beta, beta_deg : ndarray
        The β grid in radians and in degrees.
    k : ndarray
        The k grid.
    data : ndarray of complex, shape (n_beta, n_k, 2, 3)
        The coefficients as given (ℓ or k²ℓ, see ``convention``).
    """

    phase_independent = False

    def __init__(self, beta: ArrayLike, k: ArrayLike, data: ArrayLike, *, elastic_axis: float,
                 gust_reference: str = "midchord", convention: str = "ell",
                 source: str | None = None, description: str = "", degrees: bool = False,
                 mach: float | None = None, gap_chord: float | None = None, stagger: float | None = None):
        self.source = str(source) if source is not None else "AeroTable"
        where = self.source
        self.mach = _check_mach(where, mach)
        self.gap_chord, self.stagger = _check_cascade(where, gap_chord, stagger)
        self.convention = check_choice(where, "convention", convention, CONVENTIONS)
        self.gust_reference = check_choice(where, "gust_reference", gust_reference,
                                            GUST_REFERENCES)
        try:
            a = float(elastic_axis)
        except (TypeError, ValueError):
            raise table_error(where, f"value {quote(elastic_axis)} is not a number; expected the elastic "
                       "axis in semi-chords aft of mid-chord", "elastic_axis") from None
        if not np.isfinite(a):
            raise table_error(where, f"value {quote(a)} is not finite; expected a finite number",
                       "elastic_axis")
        self.elastic_axis = a
        if not isinstance(description, str) or "\n" in description or "\r" in description:
            raise table_error(where, f"value {quote(description)}: expected a single line of text",
                       "description")
        self.description = description

        b = np.atleast_1d(np.asarray(beta, dtype=float))
        if degrees:
            self.beta_deg, self.beta = b, np.deg2rad(b)
        else:
            if b.ndim == 1 and np.all(np.isfinite(b)) and np.any((b < 0) | (b >= _TWO_PI)):
                bad = b[(b < 0) | (b >= _TWO_PI)][0]
                raise table_error(where, f"value {quote(bad)} rad is outside [0, 2π); expected "
                           "0 <= beta < 2π", "beta")
            self.beta_deg, self.beta = np.rad2deg(b), b
        self.k = np.atleast_1d(np.asarray(k, dtype=float))
        check_grid(where, self.beta_deg, self.k, self.convention)

        d = np.asarray(data, dtype=complex)
        expected = (self.beta.size, self.k.size, 2, 3)
        if d.shape != expected:
            raise table_error(where, f"coefficient array has shape {d.shape}; expected "
                       f"(n_beta, n_k, 2, 3) = {expected}", "data")
        bad = ~(np.isfinite(d.real) & np.isfinite(d.imag))
        if bad.any():
            ib, ik, r, c = np.argwhere(bad)[0]
            name = next(n for n, idx in COEFF_INDEX.items() if idx == (r, c))
            part = "re" if not np.isfinite(d.real[ib, ik, r, c]) else "im"
            raise table_error(where, f"value {quote(d[ib, ik, r, c])} at beta_deg = "
                       f"{quote(self.beta_deg[ib])}, k = {quote(self.k[ik])} is not finite; "
                       "expected finite coefficients", f"{name}_{part}")
        huge = np.abs(d) > MAX_TABLE_VALUE
        if huge.any():
            ib, ik, r, c = np.argwhere(huge)[0]
            name = next(n for n, idx in COEFF_INDEX.items() if idx == (r, c))
            raise table_error(where, f"value {quote(d[ib, ik, r, c])} at beta_deg = {quote(self.beta_deg[ib])}, "
                       f"k = {quote(self.k[ik])} is too large; expected a magnitude of at most "
                       f"{MAX_TABLE_VALUE:g} (the spline of k²ℓ would overflow)", name)
        self.data = d
        self._q = d * (self.k**2)[None, :, None, None] if self.convention == "ell" else d
        self._spline = CubicSpline(self.k, self._q, axis=1)  # not-a-knot, complex

    # ----------------------------------------------------------------- construction

    @classmethod
    def from_source(cls, source: AeroSource, beta: ArrayLike, k: ArrayLike, *,
                    convention: str | None = None, description: str | None = None) -> AeroTable:
        """Tabulate any :class:`AeroSource` on a (β, k) grid.

        Parameters
        ----------
        source : AeroSource
            The operator to tabulate (its ``elastic_axis`` and ``gust_reference``
            are carried over).
        beta : array_like
            Interblade phase angles, radians; reduced modulo 2π and sorted.
        k : array_like
            Reduced frequencies ≥ 0 (sorted); at least 4.
        convention : {"ell", "k2l"}, optional
            Stored convention; default ``"ell"`` unless k contains 0 (then ``"k2l"``).
        description : str, optional
            Default: "tabulated from <repr(source)>".

        The source's ``mach``, when > 0 (a compressible operator's), is carried over.
        """
        b = np.mod(as_beta(beta), _TWO_PI)
        b[b >= _TWO_PI] = 0.0  # mod can round up to 2π for tiny negative inputs
        b = np.sort(b)
        kk = np.sort(as_k(k))
        if convention is None:
            convention = "k2l" if kk[0] == 0 else "ell"
        name = repr(source)
        where = f"AeroTable.from_source({name})"
        check_choice(where, "convention", convention, CONVENTIONS)
        check_grid(where, np.rad2deg(b), kk, convention)
        q = np.asarray(source.k2l(b, kk), dtype=complex)
        data = q / (kk**2)[None, :, None, None] if convention == "ell" else q
        m = getattr(source, "mach", None)
        sc, xi = getattr(source, "gap_chord", None), getattr(source, "stagger_deg", None)
        cascade = {} if sc is None or xi is None else {"gap_chord": float(sc), "stagger": float(xi)}
        return cls(b, kk, data, elastic_axis=source.elastic_axis, **cascade,
                   gust_reference=source.gust_reference, convention=convention, source=where,
                   description=f"tabulated from {name}" if description is None else description,
                   mach=float(m) if isinstance(m, (int, float)) and not isinstance(m, bool) and m > 0 else None)

    def cut_ons(self, beta: ArrayLike, k_max: float) -> list[NDArray[np.float64]] | None:
        """The acoustic cut-ons 0 < k ≤ k_max of every β of the cascade the table states
        (``mach``, ``gap_chord``, ``stagger``): the supersonic cut-offs
        (:func:`cascade_sim.aero.supersonic.cutoff_k`, mach > 1) or the subsonic acoustic
        resonances (:func:`cascade_sim.aero.subsonic.resonance_k`, 0 < mach < 1), the
        square-root branch points of the coefficients; None when the table does not state
        its cascade (or mach is 0 or 1).

        Parameters
        ----------
        beta : array_like
            Interblade phases (radians).
        k_max : float

        Returns
        -------
        list of ndarray or None
            Per β, the sorted k.
        """
        m = self.mach
        if m is None or self.gap_chord is None or m == 0.0 or m == 1.0:
            return None
        b = as_beta(beta)
        if m > 1.0:
            from .supersonic import cutoff_k

            return cutoff_k(b, self.gap_chord, self.stagger, m, float(k_max))
        from .subsonic import resonance_k

        return [resonance_k(float(x), m, self.gap_chord, self.stagger, float(k_max)) for x in b]

    def at_elastic_axis(self, elastic_axis: float, gust_reference: str | None = None) -> AeroTable:
        """The same table referred to another elastic axis (and optionally gust reference).

        Exact on the grid (:func:`~cascade_sim.aero.conventions.shift_elastic_axis`
        and :func:`~cascade_sim.aero.conventions.shift_gust_reference`); the
        convention and grid are kept.
        """
        g = self.gust_reference if gust_reference is None else gust_reference
        check_choice(self.source, "gust_reference", g, GUST_REFERENCES)
        d = shift_elastic_axis(self.data, self.elastic_axis, elastic_axis)
        d = shift_gust_reference(d, self.k, self.gust_reference, g)
        return AeroTable(self.beta_deg, self.k, d, elastic_axis=elastic_axis, gust_reference=g,
                         convention=self.convention, source=self.source,
                         description=self.description, degrees=True, mach=self.mach,
                         gap_chord=self.gap_chord, stagger=self.stagger)

    def with_steady(self, lift_slope: ArrayLike, moment_slope: ArrayLike, *,
                    where: str | None = None) -> AeroTable:
        """The table completed by its steady (k = 0) limit, given as lift and moment slopes.

        At k = 0 a uniform upwash w/U is an incidence like α, and a plunge displacement
        produces no force, so (eq.B4 with L = ρU²b·C_Lα·α, M = 2ρU²b²·C_Mα·α)::

            k²ℓ_hα(0) = k²ℓ_hw(0) = C_Lα/π,   k²ℓ_αα(0) = k²ℓ_αw(0) = 2C_Mα/π,
            k²ℓ_hh(0) = k²ℓ_αh(0) = 0

        (Theodorsen: C_Lα = 2π, C_Mα = π(a + ½) → 2 and 1 + 2a).  C_L is on the chord 2b,
        C_M = M/(½ρU²(2b)²) nose up about this table's elastic axis.

        Parameters
        ----------
        lift_slope, moment_slope : float or array_like (n_beta,)
            dC_L/dα and dC_M/dα per radian: one value for every β (an isolated airfoil),
            or one per β of the table (a cascade's steady lift depends on β).

        Returns
        -------
        AeroTable
            A ``"k2l"`` table with a k = 0 row in front; ``steady_origin`` is ``"keys"``.
        """
        where = where or self.source
        if self.k[0] == 0.0:
            raise table_error(where, "the table already has a k = 0 row; give either that row or the "
                       "steady keys, not both", "steady_lift_slope")
        vals = []
        for name, v in (("steady_lift_slope", lift_slope), ("steady_moment_slope", moment_slope)):
            a = np.atleast_1d(np.asarray(v, dtype=float))
            if a.size == 1:
                a = np.full(self.beta.size, float(a[0]))
            if a.shape != (self.beta.size,):
                raise table_error(where, f"{a.size} value(s) given; expected one number or one per β of the "
                           f"table ({self.beta.size}: {_fmt(self.beta_deg, 6)} deg)", name)
            if not np.all(np.isfinite(a)):
                raise table_error(where, f"value {_fmt(a)} is not finite; expected finite slopes", name)
            vals.append(a)
        q0 = np.zeros((self.beta.size, 1, 2, 3), dtype=complex)
        q0[:, 0, 0, 1] = q0[:, 0, 0, 2] = vals[0] / np.pi
        q0[:, 0, 1, 1] = q0[:, 0, 1, 2] = 2.0 * vals[1] / np.pi
        out = AeroTable(self.beta_deg, np.concatenate([[0.0], self.k]),
                        np.concatenate([q0, self._q], axis=1), elastic_axis=self.elastic_axis,
                        gust_reference=self.gust_reference, convention="k2l", source=self.source,
                        description=self.description, degrees=True, mach=self.mach,
                        gap_chord=self.gap_chord, stagger=self.stagger)
        out.steady_origin = "keys"
        return out

    #: Where the table's k = 0 values come from: ``"table"`` (a k = 0 row), ``"keys"``
    #: (:meth:`with_steady`) or None (the table starts above k = 0).
    @property
    def steady_origin(self) -> str | None:
        return getattr(self, "_steady_origin", "table" if self.k[0] == 0.0 else None)

    @steady_origin.setter
    def steady_origin(self, value: str | None) -> None:
        self._steady_origin = value

    # -------------------------------------------------------------------- interface

    def k_range(self) -> tuple[float, float]:
        """The table's reduced-frequency range (k_min, k_max), closed."""
        return float(self.k[0]), float(self.k[-1])

    @property
    def grid_k2l(self) -> NDArray[np.complex128]:
        """k²ℓ at the grid points, shape (n_beta, n_k, 2, 3)."""
        return self._q.copy()

    def k2l(self, beta: ArrayLike, k: ArrayLike) -> NDArray[np.complex128]:
        """Return Q = k²ℓ(β, k), shape ``(n_beta, n_k, 2, 3)``, interpolated from the table.

        Parameters
        ----------
        beta : array_like
            Interblade phase angles, radians (any value; taken modulo 2π).
        k : array_like
            Reduced frequencies within :meth:`k_range`.

        Raises
        ------
        AeroError
            If a k lies outside the table's range (no extrapolation).

        Warns
        -----
        AeroInterpolationWarning
            If a β is not on the table's grid (it is interpolated periodically).
        """
        return self._lookup(beta, k)

    def _lookup(self, beta: ArrayLike, k: ArrayLike) -> NDArray[np.complex128]:
        """Spline in k (``self._spline``, table β first), exact-β match or periodic β interpolation.

        Shared with :meth:`cascade_sim.aero.modal_table.ModalTable.k2q` (same attributes:
        ``source``, ``k_range``, ``beta``, ``beta_deg``, ``_spline``).
        """
        beta = np.mod(as_beta(beta), _TWO_PI)
        k = as_k(k)
        kmin, kmax = self.k_range()
        tol = _K_RANGE_RTOL * max(kmax, 1.0)
        out = (k < kmin - tol) | (k > kmax + tol)
        if out.any():
            raise AeroError(f"{self.source}: reduced frequency k = {_fmt(k[out])} outside the "
                            f"table's range [{quote(kmin)}, {quote(kmax)}]; the table is not "
                            "extrapolated (extend the table or use another source)")
        qk = self._spline(np.clip(k, kmin, kmax))  # (n_beta_table, n_k, ...)

        dist = np.abs(np.angle(np.exp(1j * (beta[:, None] - self.beta[None, :]))))
        match = dist < _BETA_MATCH_TOL
        on = match.any(axis=1)
        res = np.empty((beta.size,) + qk.shape[1:], dtype=complex)
        res[on] = qk[match.argmax(axis=1)[on]]
        if not on.all():
            off = ~on
            res[off], method = AeroTable._interp_beta(self, beta[off], qk)
            warnings.warn(AeroInterpolationWarning(
                f"{self.source}: beta_deg = {_fmt(np.rad2deg(beta[off]), 8)} not on the "
                f"table's grid {_fmt(self.beta_deg, 8)}; interpolated periodically ({method})"),
                stacklevel=3)
        return res

    def _interp_beta(self, b: NDArray[np.float64],
                     qk: NDArray[np.complex128]) -> tuple[NDArray[np.complex128], str]:
        """Periodic interpolation in β of ``qk`` (table β first) at ``b`` (radians)."""
        n = self.beta.size
        if n == 1:
            return np.broadcast_to(qk[0], (b.size,) + qk.shape[1:]).copy(), \
                "single-beta table: taken as independent of beta"
        b0 = self.beta[0]
        gaps = np.diff(np.append(self.beta, b0 + _TWO_PI))
        if np.allclose(gaps, _TWO_PI / n, rtol=0.0, atol=1e-9):
            # trigonometric interpolation: Q(β) = Σ_m c_m e^{jm(β − β₀)}, c = FFT/N
            c = np.fft.fft(qk, axis=0) / n
            m = np.fft.fftfreq(n, 1.0 / n)
            db = b - b0
            e = np.exp(1j * np.outer(db, m))
            if n % 2 == 0:  # Nyquist term shared between ±N/2: c cos(N/2 (β − β₀))
                e[:, n // 2] = np.cos(0.5 * n * db)
            return np.einsum("rm,m...->r...", e, c), "trigonometric, uniform grid"
        x = np.append(self.beta, b0 + _TWO_PI)
        y = np.concatenate([qk, qk[:1]], axis=0)
        spline = CubicSpline(x, y, axis=0, bc_type="periodic")
        return spline(b0 + np.mod(b - b0, _TWO_PI)), "periodic cubic spline, non-uniform grid"

    # ------------------------------------------------------------------------ files

    def _file_columns(self) -> NDArray[np.float64]:
        """The table as an (n_beta·n_k, 14) float array in :data:`FILE_COLUMNS` order."""
        nb, nk = self.beta.size, self.k.size
        cols = [np.repeat(self.beta_deg, nk), np.tile(self.k, nb)]
        for name in COEFFS:
            v = self.data[(...,) + COEFF_INDEX[name]].ravel()
            cols += [v.real, v.imag]
        return np.column_stack(cols)

    def to_csv(self, path: str | os.PathLike) -> None:
        """Write the table as CSV (format in ``docs_table_format.md``), atomically.

        Values are written with ``repr`` (shortest round-trip form), so
        :func:`read_table` gives back identical numbers.
        """
        meta = [f"# format = {FORMAT}", f"# version = {VERSION}",
                f"# elastic_axis = {quote(self.elastic_axis)}",
                f"# gust_reference = {self.gust_reference}",
                f"# convention = {self.convention}"]
        if self.description:
            meta.append(f"# description = {self.description}")
        if self.mach is not None:
            meta.append(f"# mach = {self.mach!r}")
        if self.gap_chord is not None:
            meta += [f"# gap_chord = {self.gap_chord!r}", f"# stagger = {self.stagger!r}"]
        rows = [",".join(map(repr, row)) for row in self._file_columns().tolist()]
        write_atomic(path, "\n".join(meta + [",".join(FILE_COLUMNS)] + rows) + "\n")

    def to_json(self, path: str | os.PathLike) -> None:
        """Write the table as JSON (format in ``docs_table_format.md``), atomically."""
        obj: dict[str, Any] = {
            "format": FORMAT, "version": VERSION, "elastic_axis": self.elastic_axis,
            "gust_reference": self.gust_reference, "convention": self.convention,
            "description": self.description,
            **({} if self.mach is None else {"mach": self.mach}),
            **({} if self.gap_chord is None else {"gap_chord": self.gap_chord, "stagger": self.stagger}),
            "beta_deg": self.beta_deg.tolist(), "k": self.k.tolist(),
            "coefficients": {name: {"re": self.data[(...,) + COEFF_INDEX[name]].real.tolist(),
                                    "im": self.data[(...,) + COEFF_INDEX[name]].imag.tolist()}
                             for name in COEFFS},
        }
        text = json.dumps(obj, indent=2)
        # one line per innermost numeric list (one β row), for legibility
        text = re.sub(r"\[([^\[\]{}\"]*)\]", lambda m: "[" + " ".join(m.group(1).split()) + "]",
                      text)
        write_atomic(path, text + "\n")

    def __repr__(self) -> str:
        kmin, kmax = self.k_range()
        return (f"AeroTable({quote(self.source)}, n_beta={self.beta.size}, k=[{quote(kmin)}, "
                f"{quote(kmax)}] ({self.k.size} points), elastic_axis={quote(self.elastic_axis)}, "
                f"gust_reference={quote(self.gust_reference)}, convention={quote(self.convention)})")


# ---------------------------------------------------------------------------- reading

def read_table(path: str | os.PathLike) -> AeroTable:
    """Read an :class:`AeroTable` from a ``.csv`` or ``.json`` file.

    The format is described in ``docs_table_format.md``.  A CSV with the metadata line
    ``# format = cascade_sim.modal_table`` is a 3-D modal table: read it with
    :func:`cascade_sim.aero.modal_table.read_coefficient_table` (either kind) or
    :func:`~cascade_sim.aero.modal_table.read_modal_table`.  Every problem raises
    :class:`~cascade_sim.errors.AeroError` naming the file, the column (or key),
    the offending value and what was expected.

    Parameters
    ----------
    path : path-like
        The ``.csv`` or ``.json`` file.

    Returns
    -------
    AeroTable
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".csv", ".json"):
        raise table_error(str(p), f"unknown table file type {quote(p.suffix)}; expected .csv or .json")
    text = read_text(p, "the table file", AeroError)
    if suffix == ".csv" and is_modal_text(text):
        raise table_error(str(p), "a modal table ('# format = cascade_sim.modal_table'); read it with "
                          "cascade_sim.aero.modal_table.read_coefficient_table", "format")
    return _parse_csv(str(p), text) if suffix == ".csv" else _parse_json(str(p), text)


def is_modal_text(text: str) -> bool:
    """True if a CSV text is a 3-D modal table (what ``cascade-sim aero`` writes for a spanwise
    blade): its metadata line ``# format = cascade_sim.modal_table``.

    Parameters
    ----------
    text : str
        The file's text.

    Returns
    -------
    bool
    """
    return re.search(r"^#\s*format\s*=\s*cascade_sim\.modal_table\s*$", text, re.M) is not None


def _parse_csv(where: str, text: str) -> AeroTable:
    tab = read_csv(where, "table", AeroError, text=text, metadata_keys=CSV_METADATA_KEYS,
                   rows_expected="one row per (beta_deg, k) grid point")
    meta, header, header_line = tab.meta, tab.header, tab.header_line
    if header is None:
        raise table_error(where, f"no column header; expected the columns {', '.join(FILE_COLUMNS)}")

    # -- metadata
    if "format" in meta and meta["format"] != FORMAT:
        raise table_error(where, f"value {quote(meta['format'])}; expected {quote(FORMAT)}", "format")
    if "version" in meta and meta["version"] != str(VERSION):
        raise table_error(where, f"value {quote(meta['version'])} is not supported; expected {VERSION}",
                   "version")
    if "elastic_axis" not in meta:
        raise table_error(where, "missing metadata line '# elastic_axis = <a>' (semi-chords aft of "
                   "mid-chord about which the coefficients are given)", "elastic_axis")
    try:
        elastic_axis = float(meta["elastic_axis"])
    except ValueError:
        raise table_error(where, f"value {quote(meta['elastic_axis'])} is not a number; expected the elastic "
                   "axis in semi-chords aft of mid-chord", "elastic_axis") from None
    gust_reference = check_choice(where, "gust_reference",
                                   meta.get("gust_reference", "midchord"), GUST_REFERENCES)
    convention = check_choice(where, "convention", meta.get("convention", "ell"), CONVENTIONS)
    mach = meta.get("mach")

    # -- columns
    seen: set[str] = set()
    for name in header:
        if name in seen:
            raise table_error(where, f"line {header_line}: column given twice", name)
        seen.add(name)
    unknown = [c for c in header if c not in FILE_COLUMNS]
    if unknown:
        raise table_error(where, f"line {header_line}: unknown column {quote(unknown[0])}; expected exactly "
                   f"the columns {', '.join(FILE_COLUMNS)}", unknown[0])
    missing = [c for c in FILE_COLUMNS if c not in seen]
    if missing:
        raise table_error(where, f"line {header_line}: missing column(s) {', '.join(missing)}; expected "
                   f"exactly the columns {', '.join(FILE_COLUMNS)}", missing[0])
    # -- values (the reader: every cell a finite decimal number, naming line and column)
    nums = np.array(tab.lines)
    vals = tab.values(finite=True)
    strs = np.array(tab.rows, dtype=str)
    huge = np.abs(vals) > MAX_TABLE_VALUE
    if huge.any():
        i, j = np.argwhere(huge)[0]
        raise table_error(where, f"line {nums[i]}: value {quote(strs[i, j])} is too large; expected a magnitude "
                   f"of at most {MAX_TABLE_VALUE:g} (the spline of k²ℓ would overflow)", header[j])
    col = {name: vals[:, header.index(name)] for name in FILE_COLUMNS}
    beta, k = col["beta_deg"], col["k"]

    # -- grid points
    bbad = (beta < 0.0) | (beta >= 360.0)
    if bbad.any():
        i = np.flatnonzero(bbad)[0]
        raise table_error(where, f"line {nums[i]}: value {quote(strs[i, header.index('beta_deg')])} is "
                   "outside [0, 360); expected 0 <= beta_deg < 360 (360 is the same as 0)",
                   "beta_deg")
    kbad = ((k < 0) if convention == "k2l" else (k <= 0)) | (k > MAX_TABLE_K)
    if kbad.any():
        i = np.flatnonzero(kbad)[0]
        need = ">= 0" if convention == "k2l" else ("> 0 (ℓ ~ 1/k²; only a '# convention = k2l' "
                                                    "file may contain k = 0)")
        raise table_error(where, f"line {nums[i]}: value {quote(strs[i, header.index('k')])}; expected "
                   f"k {need}", "k")
    order = np.lexsort((k, beta))
    same = (beta[order][1:] == beta[order][:-1]) & (k[order][1:] == k[order][:-1])
    if same.any():
        i = np.flatnonzero(same)[0]
        la, lb = sorted((nums[order[i]], nums[order[i + 1]]))
        raise table_error(where, f"lines {la} and {lb}: duplicate grid point beta_deg = "
                   f"{quote(beta[order[i]])}, k = {quote(k[order[i]])}; expected each (beta_deg, k) once",
                   "beta_deg, k")
    step_ok = (beta[1:] > beta[:-1]) | ((beta[1:] == beta[:-1]) & (k[1:] > k[:-1]))
    if not step_ok.all():
        i = np.flatnonzero(~step_ok)[0]
        column = "beta_deg" if beta[i + 1] < beta[i] else "k"
        raise table_error(where, f"line {nums[i + 1]}: grid point (beta_deg = {quote(beta[i + 1])}, "
                   f"k = {quote(k[i + 1])}) follows (beta_deg = {quote(beta[i])}, k = {quote(k[i])}); "
                   "expected rows sorted by beta_deg, then by k within each beta_deg, "
                   "both increasing", column)
    betas, start, counts = np.unique(beta, return_index=True, return_counts=True)
    if np.any(counts != counts[0]):
        i = np.flatnonzero(counts != counts[0])[0]
        raise table_error(where, f"non-rectangular grid: beta_deg = {quote(betas[i])} has {counts[i]} k "
                   f"points but beta_deg = {quote(betas[0])} has {counts[0]}; expected the same k "
                   "values for every beta_deg", "k")
    kgrid = k.reshape(betas.size, counts[0])
    diff = kgrid != kgrid[0]
    if diff.any():
        ib, ik = np.argwhere(diff)[0]
        raise table_error(where, f"non-rectangular grid: beta_deg = {quote(betas[ib])} has k = "
                   f"{quote(kgrid[ib, ik])} where beta_deg = {quote(betas[0])} has k = {quote(kgrid[0, ik])}; "
                   "expected the same k values for every beta_deg", "k")

    data = np.empty((betas.size, counts[0], 2, 3), dtype=complex)
    for name in COEFFS:
        data[(...,) + COEFF_INDEX[name]] = (col[f"{name}_re"] + 1j * col[f"{name}_im"]).reshape(
            betas.size, counts[0])
    return AeroTable(betas, kgrid[0], data, elastic_axis=elastic_axis,
                     gust_reference=gust_reference, convention=convention, source=where,
                     description=meta.get("description", ""), degrees=True, mach=mach,
                     gap_chord=meta.get("gap_chord"), stagger=meta.get("stagger"))


_JSON_REQUIRED = ("format", "version", "elastic_axis", "beta_deg", "k", "coefficients")
_JSON_OPTIONAL = ("gust_reference", "convention", "description", "mach", "gap_chord", "stagger")


def _check_cascade(where: str, gap_chord: Any, stagger: Any) -> tuple[float | None, float | None]:
    """The ``gap_chord`` and ``stagger`` metadata: both stated (s/c > 0, |stagger| < 90 degrees,
    finite) or neither (None, None)."""
    if (gap_chord is None) != (stagger is None):
        key = "stagger" if stagger is None else "gap_chord"
        raise table_error(where, f"missing; 'gap_chord' and 'stagger' describe the cascade together: "
                          "give both or neither", key)
    if gap_chord is None:
        return None, None
    out = []
    for key, v, ok, expected in (("gap_chord", gap_chord, lambda x: x > 0, "the gap-to-chord ratio s/c (a finite number > 0)"),
                                 ("stagger", stagger, lambda x: abs(x) < 90, "the stagger in degrees from axial "
                                  "(a finite number, |stagger| < 90)")):
        try:
            if isinstance(v, bool):
                raise TypeError
            x = float(v)
        except (TypeError, ValueError):
            raise table_error(where, f"value {quote(v)} is not a number; expected {expected}", key) from None
        if not (np.isfinite(x) and ok(x)):
            raise table_error(where, f"value {quote(v)}; expected {expected}", key)
        out.append(x)
    return out[0], out[1]


def _check_mach(where: str, mach: Any) -> float | None:
    """The ``mach`` metadata: None (not stated) or a finite number ≥ 0 (a file's text parsed)."""
    if mach is None:
        return None
    try:
        if isinstance(mach, bool):
            raise TypeError
        m = float(mach)
    except (TypeError, ValueError):
        raise table_error(where, f"value {quote(mach)} is not a number; expected the relative Mach number "
                          "(a number >= 0)", "mach") from None
    if not (np.isfinite(m) and m >= 0):
        raise table_error(where, f"value {quote(mach)}; expected the relative Mach number (a finite "
                          "number >= 0)", "mach")
    return m


def _json_array(where: str, key: str, value: Any, ndim: int) -> NDArray[np.float64]:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise table_error(where, f"not a {'list' if ndim == 1 else 'rectangular list of lists'} of "
                   "numbers", key) from None
    if arr.ndim != ndim or isinstance(value, (str, bytes)) or np.asarray(value).dtype == bool:
        raise table_error(where, f"has shape {arr.shape}; expected a "
                   f"{'list' if ndim == 1 else 'list of lists (n_beta × n_k)'} of numbers", key)
    return arr


def _parse_json(where: str, text: str) -> AeroTable:
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as exc:
        raise table_error(where, f"invalid JSON at line {exc.lineno}, column {exc.colno}: "
                   f"{exc.msg}") from None
    if not isinstance(obj, dict):
        raise table_error(where, f"top level is {type(obj).__name__}; expected an object")
    for key in _JSON_REQUIRED:
        if key not in obj:
            raise table_error(where, "missing key", key)
    unknown = [key for key in obj if key not in _JSON_REQUIRED + _JSON_OPTIONAL]
    if unknown:
        raise table_error(where, f"unknown key; expected the keys {_JSON_REQUIRED + _JSON_OPTIONAL}",
                   unknown[0])
    if obj["format"] != FORMAT:
        raise table_error(where, f"value {quote(obj['format'])}; expected {quote(FORMAT)}", "format")
    if obj["version"] != VERSION or isinstance(obj["version"], bool):
        raise table_error(where, f"value {quote(obj['version'])} is not supported; expected {VERSION}",
                   "version")
    ea = obj["elastic_axis"]
    if isinstance(ea, bool) or not isinstance(ea, (int, float)):
        raise table_error(where, f"value {quote(ea)}; expected a number (semi-chords aft of mid-chord)",
                   "elastic_axis")
    for key in ("gust_reference", "convention", "description"):
        if key in obj and not isinstance(obj[key], str):
            raise table_error(where, f"value {quote(obj[key])}; expected a string", key)
    convention = check_choice(where, "convention", obj.get("convention", "ell"), CONVENTIONS)
    beta = _json_array(where, "beta_deg", obj["beta_deg"], 1)
    k = _json_array(where, "k", obj["k"], 1)
    check_grid(where, beta, k, convention)
    coeffs = obj["coefficients"]
    if not isinstance(coeffs, dict):
        raise table_error(where, f"is {type(coeffs).__name__}; expected an object with the keys "
                   f"{COEFFS}", "coefficients")
    unknown = [c for c in coeffs if c not in COEFFS]
    if unknown:
        raise table_error(where, f"unknown coefficient; expected the keys {COEFFS}",
                   f"coefficients.{unknown[0]}")
    data = np.empty((beta.size, k.size, 2, 3), dtype=complex)
    for name in COEFFS:
        entry = coeffs.get(name)
        if not isinstance(entry, dict):
            raise table_error(where, "missing" if entry is None else
                       f"is {type(entry).__name__}; expected {{\"re\": [[...]], \"im\": [[...]]}}",
                       f"coefficients.{name}")
        if sorted(entry) != ["im", "re"]:
            raise table_error(where, f"has keys {sorted(entry)}; expected exactly 're' and 'im'",
                       f"coefficients.{name}")
        parts = []
        for part in ("re", "im"):
            key = f"coefficients.{name}.{part}"
            arr = _json_array(where, key, entry[part], 2)
            if arr.shape != (beta.size, k.size):
                raise table_error(where, f"has shape {arr.shape}; expected (len(beta_deg), len(k)) = "
                           f"{(beta.size, k.size)}", key)
            bad = ~np.isfinite(arr)
            if bad.any():
                ib, ik = np.argwhere(bad)[0]
                raise table_error(where, f"value {quote(arr[ib, ik])} at beta_deg = {quote(beta[ib])}, "
                           f"k = {quote(k[ik])} is not finite; expected a finite number", key)
            parts.append(arr)
        data[(...,) + COEFF_INDEX[name]] = parts[0] + 1j * parts[1]
    return AeroTable(beta, k, data, elastic_axis=float(ea),
                     gust_reference=obj.get("gust_reference", "midchord"), convention=convention,
                     source=where, description=obj.get("description", ""), degrees=True,
                     mach=obj.get("mach"), gap_chord=obj.get("gap_chord"), stagger=obj.get("stagger"))


__all__ = ["AeroTable", "AeroInterpolationWarning", "read_table", "FILE_COLUMNS", "FORMAT",
           "VERSION", "CONVENTIONS"]
