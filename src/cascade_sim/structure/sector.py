"""The disk as a cyclic sector model: several DOFs per sector (the blade's P coordinates and
D disk DOFs), per nodal diameter, from a cyclic-symmetry FE analysis's modes.

A tuned bladed disk of N sectors, each with the blade's P coordinates q_b (the blade's SI
coordinates: modal amplitudes scaled to the modal mass m_R b_R² L_R for a beam or modes
blade; h (m), α (rad) per unit span for the section) and D disk DOFs q_d (the disk's
generalised coordinates, any units consistent with the modal mass), is block-circulant;
in travelling-wave coordinates (DESIGN.md: sector i moves as q̄ e^{j(ωt + iβ_n)},
β_n = 2πn/N) every nodal diameter is a (P+D)×(P+D) Hermitian problem::

    K_n q̄ = ω² M_n q̄,    K_n = Σ_j K_{0j} e^{jβ_n j},  M_n likewise                  (1)

(K_{0j} the block coupling sector 0 with sector j of the full stiffness matrix).

File format (CSV, ``#`` comments, a header line; one row per mode and sector DOF), the
cyclic modes format of :mod:`.cyclic` with ``dof`` numbering the sector's DOFs, the
blade's P coordinates first, then the D disk DOFs::

    nodal_diameter,mode,frequency,dof,cos,sin,modal_mass
    0,1,81.2,1,0.0123,0.0,1.0          # dof 1..P: blade coordinates
    0,1,81.2,3,0.0004,0.0,1.0          # dof P+1..P+D: disk DOFs
    ...

with exactly P + D modes for every nodal diameter n = 0 … ⌊N/2⌋ (complete), ``cos`` and
``sin`` sector 0's displacement in the cosine and sine standing modes (``sin`` = 0 at n = 0
and N/2), ``modal_mass`` q̄ᴴ M_n q̄ per sector (default 1).  From the mass-normalised
shapes Φ_n and frequencies ω_n, exactly (the general-mode reconstruction of eq.28-30)::

    M_n = Φ_n^{-H} Φ_n^{-1},    K_n = Φ_n^{-H} diag(ω_n²) Φ_n^{-1}                     (2)

Rotor speed stiffens the blade: with the blade's own matrices at speed, M_b(Ω), K_b(Ω)
(modes at several speeds, :mod:`.modal_family`, or Southwell), the blade block of every
nodal diameter changes by M_b(Ω) − M_b(0), K_b(Ω) − K_b(0) (SI, the blade's coordinates);
the disk is taken as speed-independent (its own stiffening, if any, belongs in the file of
each speed).

The aerodynamic paths of the rotor work in blade coordinates: :meth:`SectorModel.coupling`
gives the :class:`~.coupling.DiskCoupling` that reproduces, per nodal diameter, the P
lowest assembly modes exactly (their blade parts, :func:`.cyclic.cyclic_coupling`); the
disk-dominated modes above are then left out (reported by their blade energy fraction).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy import linalg

from ..errors import AnalysisError, ModelError
from .cyclic import CyclicModes, cyclic_coupling
from .modes import read_csv_table

COLUMNS = ("nodal_diameter", "mode", "frequency", "dof", "cos", "sin")


@dataclass(frozen=True)
class SectorModel:
    """A cyclic sector (blade P + disk D DOFs) per nodal diameter n = 0 … ⌊N/2⌋, eq.(1)-(2).

    Attributes
    ----------
    n_blades : int
    n_blade_dofs : int
        P (the first P sector DOFs are the blade's coordinates).
    mass, stiffness : ndarray (⌊N/2⌋+1, P+D, P+D) complex
        M_n, K_n (SI, Hermitian; real at n = 0, N/2).
    file : str or None
    """

    n_blades: int
    n_blade_dofs: int
    mass: NDArray[np.complex128]
    stiffness: NDArray[np.complex128]
    file: str | None = None

    def __post_init__(self) -> None:
        nd = self.n_blades // 2 + 1
        m, k = np.asarray(self.mass), np.asarray(self.stiffness)
        if m.shape != k.shape or m.ndim != 3 or m.shape[0] != nd or m.shape[1] != m.shape[2]:
            raise ModelError(f"sector matrices must be ({nd}, n, n) for {self.n_blades} blades, got {m.shape}, "
                             f"{k.shape}", file=self.file, key="structure.file")
        if not 1 <= self.n_blade_dofs <= m.shape[1]:
            raise ModelError(f"{self.n_blade_dofs} blade DOFs in a sector of {m.shape[1]}", file=self.file,
                             key="structure.file")

    @property
    def n_dofs(self) -> int:
        """P + D."""
        return int(np.shape(self.mass)[1])

    @property
    def nodal_diameters(self) -> NDArray[np.int64]:
        return np.arange(self.n_blades // 2 + 1)

    def modes(self, delta_mass: NDArray | None = None, delta_stiffness: NDArray | None = None
              ) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
        """Frequencies (⌊N/2⌋+1, P+D) Hz ascending and mass-normalised shapes per nodal diameter,
        with the blade block changed by ``delta_mass``, ``delta_stiffness`` (P×P SI, e.g. the
        blade's stiffening at a rotor speed: :func:`blade_change`)."""
        P = self.n_blade_dofs
        nd = self.mass.shape[0]
        f = np.empty((nd, self.n_dofs))
        sh = np.empty((nd, self.n_dofs, self.n_dofs), complex)
        for n in range(nd):
            m, k = np.array(self.mass[n]), np.array(self.stiffness[n])
            if delta_mass is not None:
                m[:P, :P] += delta_mass
            if delta_stiffness is not None:
                k[:P, :P] += delta_stiffness
            lam, v = linalg.eigh(k, m)
            if lam[0] < -1e-9 * abs(lam).max():
                raise AnalysisError(f"nodal diameter {n}: the sector model has a negative eigenvalue {lam[0]:.3g}")
            f[n] = np.sqrt(np.maximum(lam, 0)) / (2 * np.pi)
            sh[n] = v
        return f, sh

    def blade_energy(self, shapes: NDArray) -> NDArray[np.float64]:
        """Fraction of each mode's kinetic energy in the blade DOFs (⌊N/2⌋+1, P+D): q̄_bᴴ M_bb q̄_b."""
        P = self.n_blade_dofs
        mb = np.asarray(self.mass)[:, :P, :P]
        eb = np.einsum("nim,nij,njm->nm", np.conj(shapes[:, :P]), mb, shapes[:, :P]).real
        tot = np.einsum("nim,nij,njm->nm", np.conj(shapes), np.asarray(self.mass), shapes).real
        return eb / tot

    def coupling(self, blade, loss_factor: float = 0.0, delta_mass=None, delta_stiffness=None):
        """The blade-coordinate :class:`~.coupling.DiskCoupling` reproducing the P lowest modes
        of every nodal diameter exactly (module docstring), for ``blade`` (its M̂, K̂ and scales)."""
        f, sh = self.modes(delta_mass, delta_stiffness)
        P = self.n_blade_dofs
        parts = sh[:, :P, :P]
        cond = np.linalg.cond(parts)
        if np.any(cond > 1e10):
            n = int(np.argmax(cond))
            raise ModelError(f"nodal diameter {n}: the blade parts of the {P} lowest sector modes do not span the "
                             f"blade's coordinates (condition number {cond[n]:.3g}); a disk mode is among them",
                             file=self.file, key="structure.file")
        return cyclic_coupling(CyclicModes(n_blades=self.n_blades, omega=2 * np.pi * f[:, :P], shapes=parts),
                               blade, loss_factor=loss_factor)


def sector_from_matrices(n_blades: int, n_blade_dofs: int, mass_blocks: NDArray, stiffness_blocks: NDArray
                         ) -> SectorModel:
    """Eq.(1) from the block row of the full matrices: ``*_blocks[j]`` = X_{0j} (N, P+D, P+D),
    the coupling of sector 0 with sector j (real); the full matrices are block-circulant."""
    N = int(n_blades)
    nd = np.arange(N // 2 + 1)
    e = np.exp(1j * 2 * np.pi * np.outer(nd, np.arange(N)) / N)  # (nd, N)
    M = np.einsum("nj,jab->nab", e, np.asarray(mass_blocks, float))
    K = np.einsum("nj,jab->nab", e, np.asarray(stiffness_blocks, float))
    M = 0.5 * (M + np.conj(np.swapaxes(M, 1, 2)))
    K = 0.5 * (K + np.conj(np.swapaxes(K, 1, 2)))
    return SectorModel(N, int(n_blade_dofs), M, K)


def write_sector_modes(path: str | Path, sector: SectorModel, header: str = "") -> Path:
    """Write a sector model's modes per nodal diameter in the CSV format (module docstring), as a
    cyclic FE analysis exports them (the cos/sin of each mode with its largest DOF real)."""
    f, sh = sector.modes()
    rows = [f"# {ln}" for ln in header.splitlines()] + [",".join(COLUMNS) + ",modal_mass"]
    N = sector.n_blades
    for n in range(f.shape[0]):
        v = sh[n]
        piv = v[np.argmax(np.abs(v), axis=0), np.arange(v.shape[1])]
        v = v * (np.abs(piv) / piv)[None, :]
        if n == 0 or 2 * n == N:
            v = v.real + 0j
        for m in range(v.shape[1]):
            for d in range(v.shape[0]):
                rows.append(f"{n},{m + 1},{f[n, m]:.17g},{d + 1},{v[d, m].real:.17g},{v[d, m].imag:.17g},1")
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(rows) + "\n")
    tmp.replace(path)
    return path


def read_sector_modes(path: str | Path, n_blades: int, n_blade_dofs: int) -> SectorModel:
    """Read sector modes per nodal diameter (module docstring) and rebuild M_n, K_n by eq.(2).

    Parameters
    ----------
    path : str or Path
    n_blades : int
        N.
    n_blade_dofs : int
        P, the blade's coordinate count (the first P sector DOFs).

    Returns
    -------
    SectorModel
    """
    path = Path(path)

    def fail(msg: str) -> ModelError:
        return ModelError(msg, file=str(path), key="structure.file")

    try:
        tab = read_csv_table(path)
    except (ValueError, OSError) as exc:
        raise fail(f"not a readable CSV table ({exc})") from None
    names = tab.dtype.names or ()
    missing = [c for c in COLUMNS if c not in names]
    if missing:
        raise fail(f"missing column(s) {missing} (expected {', '.join(COLUMNS)}[, modal_mass])")
    cols = {c: np.atleast_1d(np.asarray(tab[c], dtype=float)) for c in names}
    mm = cols.get("modal_mass", np.ones_like(cols["frequency"]))
    for c, v in list(cols.items()) + [("modal_mass", mm)]:
        if not np.all(np.isfinite(v)):
            raise fail(f"column {c!r}, row {int(np.argmax(~np.isfinite(v))) + 1}: not a finite number")
    nd_n = n_blades // 2 + 1
    nd = int(np.max(cols["dof"])) if cols["dof"].size else 0
    if nd < n_blade_dofs:
        raise fail(f"the sector has {nd} DOFs, fewer than the blade's {n_blade_dofs} coordinates")
    for c, lo, hi in (("nodal_diameter", 0, nd_n - 1), ("mode", 1, nd), ("dof", 1, nd)):
        v = cols[c]
        bad = (v != np.round(v)) | (v < lo) | (v > hi)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise fail(f"column {c!r}, row {i + 1}: value {float(v[i]):.15g} is not an integer in {lo}..{hi}")
    if np.any(cols["frequency"] <= 0) or np.any(mm <= 0):
        raise fail("frequencies (Hz) and modal masses must be > 0")
    idx = (cols["nodal_diameter"].astype(int), cols["mode"].astype(int) - 1, cols["dof"].astype(int) - 1)
    count = np.zeros((nd_n, nd, nd), int)
    np.add.at(count, idx, 1)
    if np.any(count != 1):
        n, m, d = np.argwhere(count != 1)[0]
        raise fail(f"nodal diameter {n}, mode {m + 1}, dof {d + 1} appears {count[n, m, d]} times; expected once: "
                   f"every nodal diameter 0..{nd_n - 1} needs exactly {nd} modes (the sector's DOFs: {n_blade_dofs} "
                   f"blade + {nd - n_blade_dofs} disk) with all {nd} DOFs (completeness)")
    phi = np.zeros((nd_n, nd, nd), complex)
    phi[idx[0], idx[2], idx[1]] = cols["cos"] + 1j * cols["sin"]
    freq = np.zeros((nd_n, nd))
    mass = np.zeros((nd_n, nd))
    freq[idx[0], idx[1]] = cols["frequency"]
    mass[idx[0], idx[1]] = mm
    if not (np.allclose(freq[idx[0], idx[1]], cols["frequency"], rtol=1e-12)
            and np.allclose(mass[idx[0], idx[1]], mm, rtol=1e-12)):
        raise fail("frequency or modal_mass differs between the rows of one mode (give one value per mode)")
    for n in {0, n_blades / 2} & set(range(nd_n)):
        n = int(n)
        if np.any(np.abs(phi[n].imag) > 1e-9 * np.abs(phi[n]).max()):
            raise fail(f"nodal diameter {n}: a mode has a nonzero 'sin' part (standing modes at n = 0, N/2)")
        phi[n] = phi[n].real
    phi = phi / np.sqrt(mass)[:, None, :]
    cond = np.linalg.cond(phi)
    if np.any(cond > 1e10):
        n = int(np.argmax(cond))
        raise fail(f"nodal diameter {n}: the modes are linearly dependent (condition number {cond[n]:.3g})")
    inv = np.linalg.inv(phi)
    invH = np.conj(np.swapaxes(inv, 1, 2))
    om2 = (2 * np.pi * freq) ** 2
    M = invH @ inv
    K = invH @ (om2[:, :, None] * inv)
    M = 0.5 * (M + np.conj(np.swapaxes(M, 1, 2)))
    K = 0.5 * (K + np.conj(np.swapaxes(K, 1, 2)))
    return SectorModel(int(n_blades), int(n_blade_dofs), M, K, file=str(path))


def blade_change(rotor, rpm: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(M_b(Ω) − M_b(0), K_b(Ω) − K_b(0)) of the rotor's blade in its SI coordinates (P×P):
    the speed model of :meth:`Rotor.with_speed` (modes at several speeds, or Southwell)."""
    b0 = rotor.with_speed(0.0) if rotor.speed_modes is not None else rotor
    r = rotor.with_speed(rpm)
    s = np.asarray(rotor.blade.si_scale, float)
    unit = rotor.blade.modal_mass_unit
    w2 = rotor.blade.omega_ref**2

    def si(x, u):
        return np.asarray(x, float) / s[:, None] / s[None, :] * u

    m0, k0 = b0.mass_blocks()[0], b0.stiffness_blocks(hysteretic=False)[0].real
    m1, k1 = r.mass_blocks()[0], r.stiffness_blocks(hysteretic=False)[0].real
    return si(m1 - m0, unit), si(k1 - k0, unit * w2)
