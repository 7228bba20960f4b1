"""Cyclic-symmetry modal data (``[structure] model = "cyclic_modes"``): the assembly's modes per nodal diameter.

A cyclic-symmetry FE analysis of one sector (blade + its share of disk and shroud)
gives, for every nodal diameter n = 0 … ⌊N/2⌋, the sector's modes.  What the rotor
needs of each mode is its **blade part** in the blade's P coordinates (the section's
(h, α), a beam or FE blade's modal amplitudes η_p — project an FE mode onto the
blade-alone modes first) on the reference blade, blade 0.  In the travelling-wave
convention of docs/design.md (blade i moves as q̄ e^{j(ωt + iβ_n)}, β_n = 2πn/N) an
ND-n mode is q̄ = c + j s with the real **standing pair**::

    cosine mode: blade i moves as Re(q̄ e^{jiβ_n}) = c cos iβ_n − s sin iβ_n,
    sine mode:   blade i moves as Im(q̄ e^{jiβ_n}) = c sin iβ_n + s cos iβ_n,

so c and s are blade 0's displacement in the cosine and in the sine mode of the pair
(what an FE code exports as the base-sector results of the pair, or the real and
imaginary parts of the complex cyclic solution).  For n = 0 and n = N/2 (N even) the
mode is a single real standing mode and s = 0.  The mode of ND N − n is the
conjugate one (the backward wave), so it is not given.

File format (CSV, a header line, ``#`` comments; one row per mode and blade coordinate)::

    nodal_diameter,mode,frequency,coordinate,cos,sin,modal_mass
    0,1,81.2,1,0.0123,0.0,1.0
    0,1,81.2,2,0.0004,0.0,1.0
    ...

- ``nodal_diameter`` n = 0 … ⌊N/2⌋, every one present;
- ``mode`` 1 … P for each n — **exactly P modes per nodal diameter** (the blade's
  coordinate count), the completeness the reconstruction below needs;
- ``frequency`` Hz (> 0), ``modal_mass`` (optional column, default 1) q̄ᴴ M_sector q̄ of
  the shape as given, repeated on each row of the mode (they must agree).  A full-
  assembly standing mode of modal mass m_full has per-sector m_full/N for n = 0, N/2
  and 2 m_full/N for 0 < n < N/2;
- ``coordinate`` 1 … P, ``cos``, ``sin``: c_p and s_p in the blade's SI coordinates
  (m and rad for the section, per unit span; the blade's modal amplitudes otherwise,
  scaled as cascade_sim scales them: modal mass m_R b_R² L_R).

**At the stations** (a spanwise blade, instead of ``coordinate``, ``cos``, ``sin``): the
columns ``station`` (1 … S, the model's ``[stations]`` in order), ``h_cos``, ``h_sin`` (m,
down), ``alpha_cos``, ``alpha_sin`` (rad, nose up) — the blade part's plunge and pitch at
each station in the cosine and sine mode.  It is projected onto the blade's P modes by
least squares over the strips (h/b_s and α, weights Δr_s: q̂ = argmin Σ_s Δr_s(|Ψ_h q − u_h|²/b_s²
+ |Ψ_α q − u_α|²)); a blade part off their span by more than 1 % (relative residual) is
refused: the blade's P modes do not represent that assembly mode.

Example: ``models/tables/cyclic_modes_section12.csv`` made by
``models/tables/make_cyclic_modes.py`` from a lumped spring-coupled ring.

From the modes to the coupling (the general-mode Φ of eq.28-30, per nodal diameter):
with Φ̂_n the P×P blade part of the mass-normalised modes in nondimensional
coordinates and Ω_n their frequencies over ω_R, the blade coordinates q̄ = Φ̂_n η and
the modal equations (Ω_n² − Ω²) η = Φ̂_nᴴ f give, exactly for P modes::

    M_eff(n) = Φ̂_n^{-H} Φ̂_n^{-1},   K_eff(n) = Φ̂_n^{-H} Ω_n² Φ̂_n^{-1},
    ΔM̂(β_n) = M_eff(n) − M̂_b,        ΔK̂(β_n) = K_eff(n) − K̂_b                   (1)

(M̂_b, K̂_b the nominal blade's), and ΔX(β_{N−n}) = conj ΔX(β_n).  The rotor is then the
blades plus a :class:`~cascade_sim.structure.coupling.DiskCoupling`: the assembly's
modes are reproduced exactly, blade-alone mistuning acts on M̂_b, K̂_b, the blade's loss
factors on K̂_b and ``[structure] loss_factor`` on ΔK.  Checks: the NDs and modes are
complete, the blade parts of each ND span the P coordinates (Φ̂_n well conditioned:
they are then orthogonal in M_eff by construction, Φ̂ᴴ M_eff Φ̂ = I), s = 0 at n = 0
and N/2, every standing pair is real (finite c, s; one frequency and modal mass per
pair), frequencies positive.  Shapes given at the stations are projected ("At the
stations"); disk DOFs per sector are not supported (only the blade part enters).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import ModelError
from .coupling import DiskCoupling, nondimensional
from .modes import read_csv_table

COLUMNS = ("nodal_diameter", "mode", "frequency", "coordinate", "cos", "sin")
STATION_COLUMNS = ("nodal_diameter", "mode", "frequency", "station", "h_cos", "h_sin", "alpha_cos", "alpha_sin")
PROJECTION_TOL = 1e-2  # relative residual of a blade part at the stations off the span of the blade's modes
MASS_ROUNDING = 1e-12  # |ΔM̂| below this × |M̂_b|: the rounding of Φ̂^{-H}Φ̂^{-1} (~1e-15 for cond Φ̂ ~ 10), no mass
MAX_CONDITION = 1e10  # Φ̂_n more singular than this: its modes do not span the blade's coordinates


@dataclass(frozen=True)
class CyclicModes:
    """The assembly's modes per nodal diameter (module docstring), SI.

    Attributes
    ----------
    n_blades : int
        N.
    omega : ndarray (⌊N/2⌋+1, P)
        Natural frequencies, rad/s, of ND n = 0 … ⌊N/2⌋.
    shapes : ndarray (⌊N/2⌋+1, P, P), complex
        Column m of ``shapes[n]``: q̄ = c + j s of mode m, blade SI coordinates, mass-
        normalised per sector (q̄ᴴ M_sector q̄ = 1).
    """

    n_blades: int
    omega: NDArray[np.float64]
    shapes: NDArray[np.complex128] | None
    station_shapes: NDArray[np.complex128] | None = None  # (⌊N/2⌋+1, 2S, P): h (m) then α (rad) rows

    def __post_init__(self) -> None:
        n_nd = self.n_blades // 2 + 1
        om = np.asarray(self.omega)
        if self.shapes is None:
            st = np.asarray(self.station_shapes)
            if om.ndim != 2 or st.ndim != 3 or st.shape[0] != n_nd or om.shape[0] != n_nd or st.shape[2] != om.shape[1]:
                raise ModelError(f"cyclic modes at stations: expected {n_nd} nodal diameters, got frequencies "
                                 f"{om.shape} and station shapes {st.shape}")
            return
        ph = np.asarray(self.shapes)
        if om.ndim != 2 or om.shape[0] != n_nd or ph.shape != (n_nd, om.shape[1], om.shape[1]):
            raise ModelError(f"cyclic modes of {self.n_blades} blades need {n_nd} nodal diameters of P modes with "
                             f"P×P blade parts, got frequencies {om.shape} and shapes {ph.shape}")
        if not (np.all(np.isfinite(om)) and np.all(om > 0) and np.all(np.isfinite(ph))):
            raise ModelError("cyclic modes: frequencies must be finite and > 0, shapes finite")


def _fail(path, msg: str) -> ModelError:
    return ModelError(msg, file=None if path is None else str(path), key="structure.file")


def read_cyclic_modes(path: str | Path, n_blades: int, n_dof: int) -> CyclicModes:
    """Read and check a cyclic-symmetry modes file (CSV, module docstring) for N blades of P coordinates."""
    path = Path(path)
    try:
        tab = read_csv_table(path, "structure.file")
    except ModelError:
        raise
    except (ValueError, OSError) as exc:
        raise _fail(path, f"not a readable CSV table ({exc})") from None
    names = tab.dtype.names or ()
    part = "station" if "station" in names else "coordinate"
    need = STATION_COLUMNS if part == "station" else COLUMNS
    missing = [c for c in need if c not in names]
    if missing:
        raise _fail(path, f"missing column(s) {missing} (expected {', '.join(need)}[, modal_mass])")
    extra = [c for c in names if c not in need + ("modal_mass",)]
    if extra:
        raise _fail(path, f"unknown column(s) {extra} (expected {', '.join(need)}[, modal_mass])")
    cols = {c: np.atleast_1d(np.asarray(tab[c], dtype=float)) for c in names}
    mm = cols.get("modal_mass", np.ones_like(cols["frequency"]))
    for c, v in list(cols.items()) + [("modal_mass", mm)]:
        bad = ~np.isfinite(v)
        if np.any(bad):
            raise _fail(path, f"column {c!r}, row {int(np.argmax(bad)) + 1}: not a finite number")
    n_part = n_dof if part == "coordinate" else int(max(1.0, np.max(cols["station"])))
    for c, hi in (("nodal_diameter", n_blades // 2), ("mode", n_dof), (part, n_part)):
        v = cols[c]
        bad = (v != np.round(v)) | (v < (0 if c == "nodal_diameter" else 1)) | (v > hi)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise _fail(path, f"column {c!r}, row {i + 1}: value {float(v[i]):.15g} is not an integer in "
                              f"{0 if c == 'nodal_diameter' else 1}..{hi} ({n_blades} blades of {n_dof} coordinates)")
    if np.any(cols["frequency"] <= 0) or np.any(mm <= 0):
        raise _fail(path, "frequencies (Hz) and modal masses must be > 0")
    n_nd = n_blades // 2 + 1
    idx = (cols["nodal_diameter"].astype(int), cols["mode"].astype(int) - 1, cols[part].astype(int) - 1)
    count = np.zeros((n_nd, n_dof, n_part), int)
    np.add.at(count, idx, 1)
    if np.any(count != 1):
        n, m, p = np.argwhere(count != 1)[0]
        raise _fail(path, f"nodal diameter {n}, mode {m + 1}, {part} {p + 1} appears {count[n, m, p]} times; "
                          f"expected once: every nodal diameter 0..{n_nd - 1} needs exactly P = {n_dof} modes "
                          f"(the blade's coordinates) with all {n_part} {part}s (completeness)")
    if part == "coordinate":
        shapes = np.zeros((n_nd, n_dof, n_dof), complex)  # [n, coordinate, mode]
        shapes[idx[0], idx[2], idx[1]] = cols["cos"] + 1j * cols["sin"]
    else:
        shapes = np.zeros((n_nd, 2 * n_part, n_dof), complex)  # [n, h rows then α rows, mode]
        shapes[idx[0], idx[2], idx[1]] = cols["h_cos"] + 1j * cols["h_sin"]
        shapes[idx[0], n_part + idx[2], idx[1]] = cols["alpha_cos"] + 1j * cols["alpha_sin"]
    freq = np.full((n_nd, n_dof), np.nan)
    mass = np.full((n_nd, n_dof), np.nan)
    for name, store, v in (("frequency", freq, cols["frequency"]), ("modal_mass", mass, mm)):
        store[idx[0], idx[1]] = v
        back = store[idx[0], idx[1]]
        if not np.allclose(back, v, rtol=1e-12, atol=0):
            i = int(np.argmax(~np.isclose(back, v, rtol=1e-12, atol=0)))
            raise _fail(path, f"row {i + 1}: {name} {float(v[i])!r} differs from the other rows of nodal diameter "
                              f"{idx[0][i]}, mode {idx[1][i] + 1} ({float(back[i])!r}); give one value per mode")
    for n in {0, n_blades / 2} & set(range(n_nd)):
        n = int(n)
        scale = np.abs(shapes[n]).max(axis=0, keepdims=True)  # per mode
        if np.any(np.abs(shapes[n].imag) > 1e-9 * scale):
            raise _fail(path, f"nodal diameter {n}: a mode has a nonzero 'sin' part; at n = 0 and n = N/2 the "
                              "modes are single real standing modes (sin = 0)")
        shapes[n] = shapes[n].real
    shapes = shapes / np.sqrt(mass)[:, None, :]
    if part == "station":
        return CyclicModes(n_blades=int(n_blades), omega=2 * np.pi * freq, shapes=None, station_shapes=shapes)
    _check_span(path, shapes)
    return CyclicModes(n_blades=int(n_blades), omega=2 * np.pi * freq, shapes=shapes)


def _check_span(path, shapes: NDArray) -> None:
    n_dof = shapes.shape[1]
    cond = np.linalg.cond(shapes)  # (n_nd,), stacked: one SVD per nodal diameter
    bad = np.flatnonzero(cond > MAX_CONDITION)
    if bad.size:
        n = int(bad[0])
        raise _fail(path, f"nodal diameter {n}: the blade parts of its {n_dof} modes are linearly dependent "
                          f"(condition number {cond[n]:.3g} > {MAX_CONDITION:g}); they must "
                          "span the blade's coordinates (one mode per coordinate, none repeated)")


def blade_parts(modes: CyclicModes, blade, file: str | None = None) -> NDArray[np.complex128]:
    """The blade parts (⌊N/2⌋+1, P, P) in SI blade coordinates: as given, or projected from the
    stations (module docstring, "At the stations"), with the projection's checks."""
    if modes.shapes is not None:
        return np.asarray(modes.shapes)
    st = blade.stations
    U = np.asarray(modes.station_shapes)
    S = st.n_stations
    if U.shape[1] != 2 * S:
        raise _fail(file, f"the modes are given at {U.shape[1] // 2} stations, the blade has {S} ([stations])")
    w = np.sqrt(np.concatenate([st.width / st.semi_chord**2, st.width]))  # h/b_s and α, strip widths
    psi = np.vstack([st.h, st.alpha]) * w[:, None]  # (2S, P) per nondimensional coordinate
    Uw = U * w[None, :, None]
    q, *_ = np.linalg.lstsq(psi.astype(complex), np.moveaxis(Uw, 0, 1).reshape(2 * S, -1), rcond=None)
    q = np.moveaxis(q.reshape(blade.n_dof, U.shape[0], -1), 1, 0)  # (n_nd, P coordinate, P mode)
    res = np.linalg.norm(psi[None] @ q - Uw, axis=1) / np.linalg.norm(Uw, axis=1)  # (n_nd, P modes)
    if np.any(res > PROJECTION_TOL):
        n, m = np.unravel_index(int(np.argmax(res)), res.shape)
        raise _fail(file, f"nodal diameter {n}, mode {m + 1}: its blade part at the stations is not a "
                          f"combination of the blade's {blade.n_dof} modes (projection residual {res[n, m]:.3g} > "
                          f"{PROJECTION_TOL:g}); keep more blade modes or give the blade coordinates")
    shapes = np.asarray(blade.si_scale, float)[None, :, None] * q
    _check_span(file, shapes)
    return shapes


def cyclic_coupling(modes: CyclicModes, blade, loss_factor: float = 0.0):
    """The :class:`~cascade_sim.structure.coupling.DiskCoupling` reproducing the assembly modes, eq.(1).

    Parameters
    ----------
    modes : CyclicModes
    blade : BladeStructure
        The nominal blade: M̂_b, K̂_b and the scales of blade.py (Φ̂ = S⁻¹ Φ_SI sqrt(m_R b_R² L_R)).
    loss_factor : float
        g_c of the coupling stiffness ΔK.
    """
    N, P = modes.n_blades, blade.n_dof
    if modes.shapes is not None and modes.shapes.shape[1] != P:
        raise ModelError(f"the cyclic modes have {modes.shapes.shape[1]} blade coordinates, the blade {P}",
                         key="structure.file")
    unit = blade.modal_mass_unit
    phi = blade_parts(modes, blade) / np.asarray(blade.si_scale, float)[None, :, None] * np.sqrt(unit)
    inv = np.linalg.inv(phi)  # (n_nd, P, P)
    om2 = (modes.omega / blade.omega_ref) ** 2
    m_eff = np.conj(np.swapaxes(inv, 1, 2)) @ inv
    k_eff = np.conj(np.swapaxes(inv, 1, 2)) @ (om2[:, :, None] * inv)
    # every nodal diameter n = 0..N-1 from ND min(n, N-n); the backward half conjugated
    n = np.arange(N)
    src = np.minimum(n, N - n)
    standing = (2 * src == 0) | (2 * src == N)  # n = 0, N/2: real blocks
    backward = n > N // 2

    def _blocks(eff: NDArray, nominal: NDArray) -> NDArray:
        d = eff[src] - nominal[None]
        d = 0.5 * (d + np.conj(np.swapaxes(d, 1, 2)))
        d = np.where(standing[:, None, None], d.real, d)
        return np.where(backward[:, None, None], np.conj(d), d).astype(complex)

    full_m, full_k = _blocks(m_eff, blade.mass), _blocks(k_eff, blade.stiffness)
    if np.abs(full_m).max() <= MASS_ROUNDING * np.abs(blade.mass).max():
        # the modes' blade parts are M̂_b-orthonormal to rounding: the coupling has no mass, and
        # an exact zero keeps the block-diagonal mass of the fast paths (pk, mistuning kernel)
        full_m = np.zeros_like(full_m)
    return DiskCoupling(stiffness=full_k, mass=full_m, loss_factor=float(loss_factor))


def wave_modes(mass: NDArray, stiffness: NDArray, coupling_mass: NDArray,
               coupling_stiffness: NDArray) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """The tuned assembly's undamped modes of each travelling wave given, nondimensional.

    The generalised Hermitian eigenproblem of each wave n::

        (K̂_b + ΔK̂(β_n)) ψ = Ω² (M̂_b + ΔM̂(β_n)) ψ

    Parameters
    ----------
    mass, stiffness : ndarray (P, P)
        The nominal blade's M̂_b, K̂_b.
    coupling_mass, coupling_stiffness : ndarray (n_waves, P, P)
        ΔM̂(β_n), ΔK̂(β_n) without loss factor (Hermitian; real at β = 0, π).

    Returns
    -------
    lam : ndarray (n_waves, P)
        Ω² ascending per wave (the caller checks their sign).
    shapes : ndarray (n_waves, P, P) complex
        ψ in column p, ψᴴ(M̂_b + ΔM̂)ψ = 1, each with its largest coordinate real > 0.
    """
    import scipy.linalg as sla

    dM, dK = np.asarray(coupling_mass), np.asarray(coupling_stiffness)
    n, P = dM.shape[0], mass.shape[0]
    lam = np.empty((n, P))
    sh = np.empty((n, P, P), complex)
    for w in range(n):  # Hermitian P×P problems (tiny); eigh takes one at a time
        lam[w], v = sla.eigh(stiffness + dK[w], mass + dM[w])
        big = v[np.argmax(np.abs(v), axis=0), np.arange(P)]
        sh[w] = v * (np.abs(big) / big)[None, :]
    return lam, sh


def assembly_modes(blade, coupling) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """The tuned assembly's modes per nodal diameter n = 0 … ⌊N/2⌋ (no damping): frequencies
    (rad/s, ascending) and blade parts in SI blade coordinates, mass-normalised per sector.

    :func:`wave_modes` of waves 0 … ⌊N/2⌋ (the same problem as
    :func:`cascade_sim.assembly.nodal_diameter_modes`) in SI; the inverse of
    :func:`cyclic_coupling` (a lumped model's own modes).
    """
    N = coupling.n_blades
    nd = N // 2 + 1
    dM, dK = np.array(coupling.mass[:nd]), np.array(coupling.stiffness[:nd])
    for n in {0, N // 2} if N % 2 == 0 else {0}:
        dM[n], dK[n] = dM[n].real, dK[n].real  # standing modes: real blocks
    lam, v = wave_modes(blade.mass, blade.stiffness, dM, dK)
    sh = np.asarray(blade.si_scale, float)[None, :, None] * v / np.sqrt(blade.modal_mass_unit)
    return np.sqrt(lam) * blade.omega_ref, sh


def write_cyclic_modes(path: str | Path, omega: NDArray, shapes: NDArray, header: str = "") -> None:
    """Write modes (rad/s; SI blade parts, mass-normalised) in the CSV format of the module docstring."""
    lines = [f"# {ln}" for ln in header.splitlines()] + [",".join(COLUMNS) + ",modal_mass"]
    n_nd, P, _ = shapes.shape
    for n in range(n_nd):
        for m in range(P):
            for p in range(P):
                z = shapes[n, p, m]
                lines.append(f"{n},{m + 1},{omega[n, m] / (2 * np.pi):.17g},{p + 1},{z.real:.17g},{z.imag:.17g},1")
    Path(path).write_text("\n".join(lines) + "\n")


def coupling_from_spec(spec: dict, blade, n_blades: int) -> DiskCoupling:
    """The :class:`DiskCoupling` of a parsed ``[coupling]``/``[structure]`` table
    (:func:`cascade_sim.config_blade.parse_coupling`) for ``blade``: SI springs made
    nondimensional by eq.(2), or cyclic-symmetry modes (:func:`cyclic_coupling`).

    Parameters
    ----------
    spec : dict
        The parsed table: ``model`` ("springs" or "cyclic_modes"), ``loss_factor`` and the
        springs' ``stiffness``/``mass`` (SI) or the cyclic ``modes``.
    blade : BladeStructure
        The nominal blade (its scales make the springs nondimensional).
    n_blades : int
        N.

    Returns
    -------
    DiskCoupling
    """
    if spec["model"] == "springs":
        kc = nondimensional(blade, spec["stiffness"], "stiffness")
        mc = None if spec.get("mass") is None else nondimensional(blade, spec["mass"], "mass")
        return DiskCoupling.springs(n_blades, kc, mc, loss_factor=spec["loss_factor"])
    if spec["model"] == "cyclic_modes":
        return cyclic_coupling(spec["modes"], blade, loss_factor=spec["loss_factor"])
    if spec["model"] == "cyclic_sector":  # disk DOFs per sector: the P lowest modes per ND (structure.sector)
        return spec["sector"].coupling(blade, loss_factor=spec["loss_factor"])
    raise ModelError(f"unknown coupling model {spec['model']!r}", key="coupling.model")
