"""Blade modes given at several rotor speeds (an FE code's family of modal analyses),
interpolated in speed, with the modes' identity tracked by MAC through veerings and crossings.

File format (``docs/operating_line.md``): the CSV modes format of :mod:`.modes` with a
leading ``rpm`` column — one row per speed, mode and station::

    rpm,mode,frequency,modal_mass,damping,radius,h,alpha
    0,1,38.45,1.0,0.002,0.25,0.0,0.0
    ...

at each speed the modes numbered 1..P in ascending frequency (as FE codes list them: the
numbering says nothing about identity), the same stations at every speed; or NPZ with
``rpm`` (n,), ``frequency`` (n, P), ``h``, ``alpha`` (n, S, P), optional ``radius`` (S,),
``modal_mass`` (n, P), ``damping`` (P,).

Interpolation (a reduced model in the blade's own coordinates, so it needs no tracking and
veers by itself).  The blade's coordinates are its P reference modes Φ_R (M̂ = I); each
speed's mass-normalised modes are written in them, Φ_i ≈ Φ_R C_i, by weighted least
squares over the stations (h/b_s and α, weights Δr_s; the residual is reported).  Then the
P×P matrices that have exactly those modes and frequencies::

    M̂_i = C_i^{-T} C_i^{-1},     K̂_i = C_i^{-T} diag(ω_i/ω_R)² C_i^{-1}

are interpolated entry by entry in Ω² (cubic spline, not-a-knot; linear with two speeds):
for a blade stiffened by centrifugal tension K(Ω) = K + Ω² K_G exactly, so the reduced
K̂(Ω) is linear in Ω² where Φ_R spans the modes, and the eigenvalues of (M̂(Ω), K̂(Ω)) veer
where the physical ones do.  At the given speeds the given frequencies are reproduced
exactly.  One speed only: Southwell coefficients (:mod:`.speed`) remain the fallback.

Tracking: between consecutive speeds the modes are matched by the assignment that
maximises the sum of MAC values (Hungarian, scipy ``linear_sum_assignment``); on the
interpolated model along a fine speed grid the same matching follows each mode; a pair
whose frequency gap has an interior minimum while their shapes exchange (cross-MAC ≥ 0.5
between the two sides) is reported as a veering, an exchange of frequency order with the
shapes kept (MAC ≥ 0.9 on each side) as a crossing.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import AnalysisError, ModelError
from .modes import read_csv_table


@dataclass(frozen=True)
class ModalFamily:
    """Modes at several rotor speeds as read (module docstring).

    Attributes
    ----------
    rpm : ndarray (n,)
        Speeds, rev/min, strictly increasing.
    frequency : ndarray (n, P)
        Hz, ascending at each speed (file order).
    h, alpha : ndarray (n, S, P)
        Shapes at the stations (m, rad per unit amplitude), scaled to ``modal_mass``.
    modal_mass : ndarray (n, P)
    damping : ndarray (P,)
    radius : ndarray (S,) or None
    file : str or None
    """

    rpm: NDArray[np.float64]
    frequency: NDArray[np.float64]
    h: NDArray[np.float64]
    alpha: NDArray[np.float64]
    modal_mass: NDArray[np.float64]
    damping: NDArray[np.float64]
    radius: NDArray[np.float64] | None = None
    file: str | None = None

    def __post_init__(self) -> None:
        n, P = self.frequency.shape
        S = self.h.shape[1]
        where = dict(file=self.file, key="speed.file")
        if self.rpm.shape != (n,) or np.any(np.diff(self.rpm) <= 0) or np.any(self.rpm < 0):
            raise ModelError(f"speeds must be >= 0 and strictly increasing, got {self.rpm.tolist()} rpm", **where)
        if self.h.shape != (n, S, P) or self.alpha.shape != (n, S, P):
            raise ModelError(f"h and alpha must be (speeds, stations, modes) = ({n}, {S}, {P}), got "
                             f"{self.h.shape}, {self.alpha.shape}", **where)
        for name in ("frequency", "h", "alpha", "modal_mass", "damping"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ModelError(f"{name} holds NaN or infinite values", **where)
        if np.any(self.frequency <= 0) or np.any(self.modal_mass <= 0) or np.any(self.damping < 0):
            raise ModelError("frequencies and modal masses must be > 0 and damping >= 0", **where)
        if np.any(np.diff(self.frequency, axis=1) < 0):
            i = int(np.flatnonzero(np.any(np.diff(self.frequency, axis=1) < 0, axis=1))[0])
            raise ModelError(f"modes at {self.rpm[i]:g} rpm must be in ascending frequency, got "
                             f"{self.frequency[i].tolist()} Hz", **where)

    @property
    def n_speeds(self) -> int:
        return int(self.rpm.size)

    @property
    def n_modes(self) -> int:
        return int(self.frequency.shape[1])


def read_modal_family(path: str | Path, radius: ArrayLike | None = None) -> ModalFamily:
    """Read a modes-at-several-speeds file (CSV or NPZ, module docstring).

    Parameters
    ----------
    path : str or Path
    radius : array_like (S,), optional
        The model's station radii; the file's must match (rtol 1e-9).

    Returns
    -------
    ModalFamily
    """
    path = Path(path)

    def fail(msg: str) -> ModelError:
        return ModelError(msg, file=str(path), key="speed.file")

    if not path.is_file():
        raise fail("no such modes-at-speeds file")
    r = None
    if path.suffix.lower() == ".npz":
        with np.load(path, allow_pickle=False) as z:
            d = {k: np.asarray(z[k], dtype=float) for k in z.files}
        for key in ("rpm", "frequency", "h", "alpha"):
            if key not in d:
                raise fail(f"missing array {key!r} (expected rpm, frequency, h, alpha[, radius, modal_mass, damping])")
        rpm, f, h, al = np.atleast_1d(d["rpm"]), np.atleast_2d(d["frequency"]), d["h"], d["alpha"]
        if h.ndim != 3 or al.ndim != 3:
            raise fail(f"h and alpha must be 3-D (speeds, stations, modes), got {h.shape}, {al.shape}")
        mm = d.get("modal_mass", np.ones_like(f))
        g = np.atleast_1d(d.get("damping", np.zeros(f.shape[1])))
        r = d.get("radius")
    elif path.suffix.lower() == ".csv":
        try:
            tab = read_csv_table(path)
        except ValueError as exc:
            raise fail(f"not a valid CSV table: {exc}") from None
        names = tab.dtype.names or ()
        need = ("rpm", "mode", "frequency", "radius", "h", "alpha")
        for key in need:
            if key not in names:
                raise fail(f"missing column {key!r} (expected columns {', '.join(need)}[, modal_mass, damping])")
        rpm = np.unique(tab["rpm"])
        blocks = []
        for sp in rpm:
            t = tab[tab["rpm"] == sp]
            ids = np.unique(t["mode"])
            if not np.array_equal(ids, np.arange(1, ids.size + 1)):
                raise fail(f"at {sp:g} rpm the modes must be numbered 1..P, got {ids.tolist()}")
            blocks.append([t[t["mode"] == p] for p in ids])
        P = len(blocks[0])
        S = blocks[0][0].size
        for sp, bl in zip(rpm, blocks):
            if len(bl) != P or any(b.size != S for b in bl):
                raise fail(f"at {sp:g} rpm: expected {P} modes of {S} station rows each (as at {rpm[0]:g} rpm)")
        r = blocks[0][0]["radius"]
        for sp, bl in zip(rpm, blocks):
            for p, b in enumerate(bl):
                if not np.allclose(b["radius"], r, rtol=1e-9, atol=1e-12):
                    raise fail(f"mode {p + 1} at {sp:g} rpm lists other station radii than mode 1 at {rpm[0]:g} rpm")
                for key in ("frequency", "modal_mass", "damping"):
                    if key in names and np.ptp(b[key]) > 1e-12 * max(1.0, abs(b[key][0])):
                        raise fail(f"column {key!r} differs between the rows of mode {p + 1} at {sp:g} rpm")
        f = np.array([[b["frequency"][0] for b in bl] for bl in blocks])
        mm = (np.array([[b["modal_mass"][0] for b in bl] for bl in blocks]) if "modal_mass" in names
              else np.ones_like(f))
        g = np.array([b["damping"][0] for b in blocks[0]]) if "damping" in names else np.zeros(P)
        h = np.array([np.column_stack([b["h"] for b in bl]) for bl in blocks])
        al = np.array([np.column_stack([b["alpha"] for b in bl]) for bl in blocks])
    else:
        raise fail(f"unknown file type {path.suffix!r} (expected .csv or .npz)")
    if radius is not None:
        radius = np.asarray(radius, dtype=float)
        if r is not None and (r.shape != radius.shape or not np.allclose(r, radius, rtol=1e-9, atol=1e-12)):
            raise fail(f"station radii {np.round(r, 6).tolist()} differ from [stations] radius "
                       f"{np.round(radius, 6).tolist()}")
        if h.shape[1] != radius.size:
            raise fail(f"has {h.shape[1]} stations, [stations] has {radius.size}")
    return ModalFamily(rpm=np.asarray(rpm, float), frequency=np.asarray(f, float), h=np.asarray(h, float),
                       alpha=np.asarray(al, float), modal_mass=np.broadcast_to(np.asarray(mm, float), f.shape).copy(),
                       damping=np.broadcast_to(np.asarray(g, float), (f.shape[1],)).copy(),
                       radius=None if r is None else np.asarray(r, float), file=str(path))


def write_modal_family_csv(path: str | Path, rpm, frequency_hz, h, alpha, radius, damping=None,
                           header: str = "") -> Path:
    """Write a family in the CSV format (module docstring): frequency (n, P), h, alpha (n, S, P),
    mass-normalised (modal_mass 1).  Written to a temporary file and renamed."""
    path = Path(path)
    f = np.asarray(frequency_hz, float)
    n, P = f.shape
    g = np.zeros(P) if damping is None else np.broadcast_to(np.asarray(damping, float), (P,))
    rows = [f"# {ln}" for ln in header.splitlines()] + ["rpm,mode,frequency,modal_mass,damping,radius,h,alpha"]
    for i in range(n):
        for p in range(P):
            for s in range(len(radius)):
                rows.append(f"{rpm[i]:.12g},{p + 1},{f[i, p]:.12g},1.0,{g[p]:.12g},{radius[s]:.12g},"
                            f"{h[i, s, p]:.12g},{alpha[i, s, p]:.12g}")
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(rows) + "\n")
    tmp.replace(path)
    return path


# ---------------------------------------------------------------------------- MAC and tracking
def station_vectors(h: NDArray, alpha: NDArray, semi_chord: NDArray, width: NDArray) -> NDArray:
    """The vectors the MAC and the projections use: [h/b_s; α]·sqrt(Δr_s), shape (2S, P)."""
    w = np.sqrt(np.asarray(width, float))[:, None]
    b = np.asarray(semi_chord, float)[:, None]
    return np.vstack([h / b * w, alpha * w])


def mac(a: NDArray, b: NDArray) -> NDArray[np.float64]:
    """MAC_pq = |a_pᵀ b_q|² / (|a_p|² |b_q|²) between the columns of a (m, P) and b (m, Q)."""
    num = np.abs(a.T @ b) ** 2
    return num / np.outer(np.sum(a * a, axis=0), np.sum(b * b, axis=0))


def match_modes(a: NDArray, b: NDArray) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """The permutation π with b[:, π[p]] the same mode as a[:, p] (maximum total MAC), and those MACs."""
    from scipy.optimize import linear_sum_assignment

    m = mac(a, b)
    row, col = linear_sum_assignment(-m)
    perm = np.empty(a.shape[1], dtype=np.int64)
    perm[row] = col
    return perm, m[np.arange(a.shape[1]), perm]


# ---------------------------------------------------------------------------- the interpolated model
@dataclass(frozen=True)
class SpeedModel:
    """The family written in a blade's coordinates and interpolated in Ω² (module docstring).

    Attributes
    ----------
    rpm : ndarray (n,)
    mass, stiffness : ndarray (n, P, P)
        M̂_i, K̂_i at the given speeds (nondimensional like the blade's: M̂ by m_R b_R² L_R, K̂ by ω_R²).
    residual : ndarray (n, P)
        Relative least-squares residual of each given mode written in the blade's coordinates.
    family : ModalFamily
    """

    rpm: NDArray[np.float64]
    mass: NDArray[np.float64]
    stiffness: NDArray[np.float64]
    residual: NDArray[np.float64]
    family: ModalFamily
    omega_ref: float = 1.0
    _splines: tuple = dataclasses.field(default=(), repr=False, compare=False)

    def matrices(self, rpm: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(M̂(Ω), K̂(Ω)) at a speed inside the family's range (AnalysisError outside)."""
        lo, hi = self.rpm[0], self.rpm[-1]
        if not (np.isfinite(rpm) and lo - 1e-9 * max(1.0, hi) <= rpm <= hi + 1e-9 * max(1.0, hi)):
            raise AnalysisError(f"rotor speed {float(rpm):g} rpm lies outside the modes' speeds [{lo:g}, {hi:g}] rpm "
                                "(the family is not extrapolated)")
        if self.rpm.size == 1:
            return self.mass[0], self.stiffness[0]
        x = (rpm / 60.0) ** 2
        m, k = self._splines[0](x), self._splines[1](x)
        return 0.5 * (m + m.T), 0.5 * (k + k.T)


def speed_model(family: ModalFamily, blade) -> SpeedModel:
    """Write a family's modes in a modal blade's coordinates (its reference modes) and set up
    the Ω² interpolation (module docstring).

    Parameters
    ----------
    family : ModalFamily
    blade : BladeStructure
        A ``beam`` or ``modes`` blade whose P coordinates are the family's reference modes
        (M̂ = I); the family must have P modes per speed.

    Returns
    -------
    SpeedModel
    """
    from scipy.interpolate import CubicSpline, make_interp_spline

    where = dict(file=family.file, key="speed.file")
    P = blade.n_dof
    if blade.kind not in ("beam", "modes"):
        raise ModelError(f"modes at several speeds need a beam or modes blade, this one is a {blade.kind!r}", **where)
    if family.n_modes != P:
        raise ModelError(f"the family has {family.n_modes} modes per speed, the blade {P} coordinates", **where)
    st = blade.stations
    if family.h.shape[1] != st.n_stations:
        raise ModelError(f"the family has {family.h.shape[1]} stations, the blade {st.n_stations}", **where)
    V0 = station_vectors(st.h, st.alpha, st.semi_chord, st.width)
    unit = blade.modal_mass_unit
    n = family.n_speeds
    Ms, Ks, res = np.zeros((n, P, P)), np.zeros((n, P, P)), np.zeros((n, P))
    for i in range(n):
        scale = np.sqrt(unit / family.modal_mass[i])[None, :]
        Vi = station_vectors(family.h[i] * scale, family.alpha[i] * scale, st.semi_chord, st.width)
        C, *_ = np.linalg.lstsq(V0, Vi, rcond=None)
        res[i] = np.linalg.norm(Vi - V0 @ C, axis=0) / np.linalg.norm(Vi, axis=0)
        if np.linalg.cond(C) > 1e8:
            raise ModelError(f"the modes at {family.rpm[i]:g} rpm do not span the blade's coordinates "
                             f"(condition number {np.linalg.cond(C):.3g})", **where)
        Ci = np.linalg.inv(C)
        lam = (2 * np.pi * family.frequency[i] / blade.omega_ref) ** 2
        Ms[i] = Ci.T @ Ci
        Ks[i] = Ci.T @ (lam[:, None] * Ci)
    bad = res > 0.2
    if np.any(bad):
        i, p = np.argwhere(bad)[0]
        raise ModelError(f"mode {p + 1} at {family.rpm[i]:g} rpm lies {100 * res[i, p]:.0f} % outside the span of "
                         f"the blade's {P} coordinates (limit 20 %: give more modes per speed, or the blade's "
                         "coordinates as the modes at the lowest speed)", **where)
    x = (family.rpm / 60.0) ** 2
    if n == 1:
        spl = ()
    elif n == 2:
        spl = (make_interp_spline(x, Ms, k=1, axis=0), make_interp_spline(x, Ks, k=1, axis=0))
    else:
        spl = (CubicSpline(x, Ms, axis=0), CubicSpline(x, Ks, axis=0))
    return SpeedModel(rpm=family.rpm.copy(), mass=Ms, stiffness=Ks, residual=res, family=family,
                      omega_ref=float(blade.omega_ref), _splines=spl)


def blade_at_speed(model: SpeedModel, blade, rpm: float):
    """The blade at ``rpm``: M̂(Ω), K̂(Ω) of the family in the blade's coordinates (shapes,
    damping and scales unchanged; ``omega`` the coordinates' uncoupled frequencies)."""
    M, K = model.matrices(rpm)
    om = np.sqrt(np.diag(K) / np.diag(M)) * blade.omega_ref
    return dataclasses.replace(blade, mass=M, stiffness=K, omega=om)


def attach_family(rotor, path, model_file: str | None = None):
    """The rotor with modes at several speeds (``[speed] file``): :meth:`Rotor.with_speed` then
    uses the interpolated M̂(Ω), K̂(Ω).  A file with one speed only leaves Southwell (the
    ``[speed] southwell`` coefficients) as the speed model; with several speeds, Southwell
    coefficients besides are refused (two models of one effect)."""
    fam = read_modal_family(path, rotor.blade.stations.radius)
    if fam.n_speeds == 1:
        return rotor
    if rotor.southwell is not None and np.any(rotor.southwell != 0):
        raise ModelError("Southwell coefficients and modes at several speeds given together (expected one: the "
                         "file's speeds replace the coefficients)", file=model_file, key="speed.southwell")
    sm = speed_model(fam, rotor.blade)
    return dataclasses.replace(rotor, southwell=None, speed_modes=sm)


def modes_at_speed(model: SpeedModel, blade, rpm: float) -> tuple[NDArray, NDArray, NDArray]:
    """The interpolated modes at ``rpm``: frequencies (P,) Hz ascending, and h, α (S, P) at the
    stations (mass-normalised to the blade's modal mass unit, signed like the blade's)."""
    from scipy.linalg import eigh

    M, K = model.matrices(rpm)
    lam, X = eigh(K, M)
    st = blade.stations
    return np.sqrt(np.maximum(lam, 0)) * blade.omega_ref / (2 * np.pi), st.h @ X, st.alpha @ X


# ---------------------------------------------------------------------------- tracking and veerings
def track(model: SpeedModel, rpm: ArrayLike) -> dict:
    """Follow the interpolated modes along a speed grid by MAC (in M̂-weighted coordinates) and
    find veerings and crossings (module docstring).

    Parameters
    ----------
    model : SpeedModel
    rpm : array_like (m,)
        Increasing speeds inside the family's range (a fine grid: the matching is between
        neighbours).

    Returns
    -------
    dict
        ``rpm`` (m,), ``frequency_hz`` (m, P) per *tracked* mode (identity of the lowest
        speed's modes, numbered by their order there), ``branches_hz`` (m, P) sorted,
        ``mac_step`` (m-1, P) the MAC of each tracked mode between neighbours, ``veerings``
        and ``crossings`` (lists of dicts with the modes, rpm, gap and exchange MAC).
    """
    from scipy.linalg import eigh

    rpm = np.asarray(rpm, dtype=float)
    if rpm.ndim != 1 or rpm.size < 3 or np.any(np.diff(rpm) <= 0):
        raise AnalysisError(f"tracking needs at least three increasing speeds, got {rpm.tolist()}")
    wr = model.omega_ref / (2 * np.pi)
    sorted_f, vecs = [], []
    for r in rpm:
        M, K = model.matrices(r)
        lam, X = eigh(K, M)
        L = np.linalg.cholesky(M)  # M̂-weighted vectors: MAC with respect to the mass
        sorted_f.append(np.sqrt(np.maximum(lam, 0)) * wr)
        vecs.append(L.T @ X)
    F = np.array(sorted_f)
    P = F.shape[1]
    order = np.zeros((rpm.size, P), dtype=np.int64)
    order[0] = np.arange(P)
    macs = np.zeros((rpm.size - 1, P))
    for i in range(1, rpm.size):
        prev = vecs[i - 1][:, order[i - 1]]
        perm, mv = match_modes(prev, vecs[i])
        order[i] = perm
        macs[i - 1] = mv
    tracked = np.take_along_axis(F, order, axis=1)
    veer, cross = [], []
    for p in range(P - 1):
        gap = (F[:, p + 1] - F[:, p]) / (0.5 * (F[:, p + 1] + F[:, p]))
        for i in range(1, rpm.size - 1):
            if gap[i] < gap[i - 1] and gap[i] <= gap[i + 1]:
                lo = i
                while lo > 0 and gap[lo] < 3 * gap[i]:
                    lo -= 1
                hi = i
                while hi < rpm.size - 1 and gap[hi] < 3 * gap[i]:
                    hi += 1
                ex = float(mac(vecs[lo][:, [p]], vecs[hi][:, [p + 1]])[0, 0])
                # the tracked mode on branch p stays there (a crossing moves it to branch p + 1)
                stays = int(np.flatnonzero(order[lo] == p)[0]) == int(np.flatnonzero(order[hi] == p)[0])
                if ex >= 0.5 and stays:
                    veer.append({"branches": [p + 1, p + 2], "rpm": float(rpm[i]), "gap_relative": float(gap[i]),
                                 "exchange_mac": ex, "window_rpm": [float(rpm[lo]), float(rpm[hi])]})
    for i in range(1, rpm.size):
        for p in range(P):
            for q in range(p + 1, P):
                a0, a1 = tracked[i - 1, p] - tracked[i - 1, q], tracked[i, p] - tracked[i, q]
                if a0 * a1 < 0 and macs[i - 1, p] >= 0.9 and macs[i - 1, q] >= 0.9:
                    t = a0 / (a0 - a1)
                    cross.append({"modes": [p + 1, q + 1], "rpm": float(rpm[i - 1] + t * (rpm[i] - rpm[i - 1])),
                                  "mac": [float(macs[i - 1, p]), float(macs[i - 1, q])]})
    return {"rpm": rpm, "frequency_hz": tracked, "branches_hz": F, "order": order, "mac_step": macs,
            "veerings": veer, "crossings": cross}
