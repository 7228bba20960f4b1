"""The rotor: N structurally uncoupled blades of P generalised coordinates each, with mistuning.

Nondimensional form of the seed (eq.31-33, 45-53, 63).  Each blade is a
:class:`~cascade_sim.structure.blade.BladeStructure`: P coordinates q (the typical
section: ``q = [h/b, α]``, h down, α nose up about the elastic axis, only the DOFs
the model has; a beam or FE blade: its modal amplitudes η_p), the nominal matrices
M̂, K̂ divided by the reference mass (m per span for the section, m_R b_R² L_R for a
modal blade) and ω_R² (the section: the torsion frequency when the blade has
torsion, else the bending frequency; a modal blade: its reference mode's)::

    section:  M̂ = [[1, x_α], [x_α, r_α²]],   K̂ = diag(ω_h²/ω_R², r_α² ω_α²/ω_R²)
    blade i:  M̂_i = (1+ε_i) M̂,   K̂_i = (1+δ_i) D_i K̂ D_i (1 + j g),   D_i = diag(sqrt(1+δ_ip))

so that eq.63 reads Ω² (M̂ + A/μ) q̄ = K̂ q̄ with Ω = ω/ω_R and μ = m/(πρb²) (b, ρ
of the reference station).  Mass mistuning ε_i scales the whole inertia of blade
i, stiffness mistuning δ_i its whole stiffness (the blade's frequencies move by
sqrt((1+δ_i)/(1+ε_i))), and per-mode mistuning δ_ip the stiffness of mode p alone
(a frequency deviation Δf/f of mode p is δ_ip = (1+Δf/f)² − 1).

The aerodynamic generalized-force matrix A: for a section source (ℓ-coefficients
of eq.B4) ``A = diag(-1, +1) ℓ`` on the (h, α) rows, so that for every DOF
Im(A_ii) < 0 means aerodynamic damping (for bending A_hh = -ℓ_hh = 1 - 2jC(k)/k
for the isolated airfoil); for a modal source (strip theory, eq.54, or a 3-D modal
table, eq.55) the generalised coefficients Q = k²A it returns in the blade's modes.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .aero.source import AeroSource
from .config import Model
from .errors import ModelError
from .limits import check_coefficient_grid
from .structure.coupling import DiskCoupling
from .structure.blade import SECTION_DOF_INDEX, SECTION_SYMBOL, BladeStructure, section_blade
from .transforms import block_diag_stack, interblade_phases
from .structure import blade_from_model
from .structure.cyclic import coupling_from_spec
from .structure.modal_family import attach_family, blade_at_speed

DOF_INDEX = SECTION_DOF_INDEX
DOF_SYMBOL = SECTION_SYMBOL
FORCE_SIGN = np.array([-1.0, 1.0])  # f = [-L/b, M/b²]


@dataclass(frozen=True)
class Rotor:
    """A rotor of N blades, structurally uncoupled or coupled through ``coupling`` (see module docstring).

    Build it with :meth:`from_model`.  Nondimensional matrices are per unit
    reference mass and ω_R².

    Attributes
    ----------
    n_blades : int
    blade : BladeStructure
        The nominal blade (its P coordinates, shapes at the stations, scales).
    mass_mistuning, stiffness_mistuning : ndarray (N,)
        ε_i and δ_i.
    density, velocity : float
        ρ_R and U_R at the reference station.
    mode_mistuning : ndarray (N, P) or None
        Per-mode stiffness deviations δ_ip (None: none).
    """

    n_blades: int
    blade: BladeStructure
    mass_mistuning: NDArray[np.float64]
    stiffness_mistuning: NDArray[np.float64]
    density: float
    velocity: float
    mode_mistuning: NDArray[np.float64] | None = None
    southwell: NDArray[np.float64] | None = None  # S_p per coordinate (structure.speed)
    rotor_speed: float = 0.0  # rpm
    coupling: DiskCoupling | None = None  # tuned disk/shroud coupling (structure.coupling)
    speed_modes: object | None = None  # structure.modal_family.SpeedModel: modes at several speeds

    def __post_init__(self) -> None:
        c = self.coupling
        if c is not None and (c.n_blades, c.n_dof) != (self.n_blades, self.blade.n_dof):
            raise ModelError(f"the structural coupling is for {c.n_blades} blades of {c.n_dof} coordinates, the "
                             f"rotor has {self.n_blades} blades of {self.blade.n_dof} (a coupled rotor cannot "
                             "change its blade count; give a coupling of this rotor's size)", key="coupling")

    # ------------------------------------------------------------------ building
    @classmethod
    def from_model(cls, model: Model) -> "Rotor":
        """The rotor described by a validated :class:`~cascade_sim.config.Model`."""
        rotor = cls(n_blades=model.blades, blade=blade_from_model(model),
                    mass_mistuning=np.asarray(model.mass_mistuning, dtype=float),
                    stiffness_mistuning=np.asarray(model.stiffness_mistuning, dtype=float),
                    density=model.flow.density, velocity=model.flow.velocity)
        spd = getattr(model, "speed", None)
        if spd is not None:
            if np.size(spd["southwell"]) not in (1, rotor.n_dof):
                raise ModelError(f"has {np.size(spd['southwell'])} values, expected 1 or {rotor.n_dof} (one per "
                                 f"blade coordinate {list(rotor.dofs)})", file=model.file, key="speed.southwell")
            S = np.broadcast_to(np.asarray(spd["southwell"], dtype=float), (rotor.n_dof,)).copy()
            rotor = dataclasses.replace(rotor, southwell=S)
            if spd.get("file") is not None:
                rotor = attach_family(rotor, spd["file"], model.file)
        spec = getattr(model, "coupling", None)
        if spec is not None:
            table = "coupling" if spec["model"] == "springs" else "structure"
            try:
                rotor = rotor.with_coupling(coupling_from_spec(spec, rotor.blade, rotor.n_blades))
            except ModelError as exc:
                if exc.file is not None:
                    raise
                msg = str(exc).removeprefix(f"[{exc.key}] ") if exc.key else str(exc)
                raise ModelError(msg, file=str(spec.get("file", model.file)), key=exc.key or table) from None
        mm = getattr(model, "mode_mistuning", None)
        if mm is None:
            return rotor
        try:
            return rotor.with_mistuning(modes=mm)
        except ModelError as exc:
            raise ModelError(f"{exc} (one row per blade, one value per mode of the blade)", file=model.file,
                             key="mistuning.mode_stiffness") from None

    @classmethod
    def section(cls, n_blades: int, dofs: tuple[str, ...], semi_chord: float, mass: float,
                static_unbalance: float, radius_of_gyration: float, omega_dofs: ArrayLike,
                damping: ArrayLike, density: float, velocity: float, elastic_axis: float = 0.0,
                mass_mistuning: ArrayLike | None = None, stiffness_mistuning: ArrayLike | None = None) -> "Rotor":
        """A rotor of typical-section blades from its parameters (eq.32-33)."""
        z = np.zeros(n_blades)
        bl = section_blade(tuple(dofs), semi_chord, mass, elastic_axis, static_unbalance, radius_of_gyration,
                           np.asarray(omega_dofs, dtype=float), np.asarray(damping, dtype=float))
        return cls(n_blades=n_blades, blade=bl,
                   mass_mistuning=z if mass_mistuning is None else np.asarray(mass_mistuning, dtype=float),
                   stiffness_mistuning=z if stiffness_mistuning is None else np.asarray(stiffness_mistuning, dtype=float),
                   density=float(density), velocity=float(velocity))

    def with_mistuning(self, mass: ArrayLike | None = None, stiffness: ArrayLike | None = None,
                       modes: ArrayLike | None = None) -> "Rotor":
        """A copy with other fractional mistuning (each value > -1); ``modes`` (N, P) per mode."""
        eps = self.mass_mistuning if mass is None else np.asarray(mass, dtype=float)
        dlt = self.stiffness_mistuning if stiffness is None else np.asarray(stiffness, dtype=float)
        for name, arr in (("mass", eps), ("stiffness", dlt)):
            if arr.shape != (self.n_blades,) or not np.all(np.isfinite(arr)) or np.any(arr <= -1):
                raise ModelError(f"{name} mistuning must be {self.n_blades} finite values > -1, got {arr!r}",
                                 key=f"mistuning.{name}")
        mm = self.mode_mistuning if modes is None else np.asarray(modes, dtype=float)
        if mm is not None and (mm.shape != (self.n_blades, self.n_dof) or not np.all(np.isfinite(mm))
                               or np.any(mm <= -1)):
            raise ModelError(f"per-mode mistuning must be {self.n_blades}×{self.n_dof} finite values > -1, "
                             f"got shape {mm.shape}", key="mistuning.mode_stiffness")
        return dataclasses.replace(self, mass_mistuning=eps, stiffness_mistuning=dlt, mode_mistuning=mm)

    def with_speed(self, rpm: float) -> "Rotor":
        """A copy at another rotor speed (rpm): the Southwell-stiffened frequencies
        f_p² = f_p0² + S_p (rpm/60)² (:mod:`cascade_sim.structure.speed`); the flow is unchanged."""
        if not (np.isfinite(rpm) and rpm >= 0):
            raise ModelError(f"rotor speed must be a finite number >= 0 rpm, got {rpm!r}")
        if self.speed_modes is not None:  # modes at several speeds (structure.modal_family)
            return dataclasses.replace(self, blade=blade_at_speed(self.speed_modes, self.blade, rpm),
                                       rotor_speed=float(rpm))
        return dataclasses.replace(self, rotor_speed=float(rpm))

    def with_coupling(self, coupling: DiskCoupling | None) -> "Rotor":
        """A copy with another tuned structural coupling (None: uncoupled blades); a coupling of
        another blade or coordinate count: ModelError (``__post_init__``)."""
        return dataclasses.replace(self, coupling=coupling)

    def with_flow(self, velocity: float | None = None, density: float | None = None) -> "Rotor":
        """A copy at another flow velocity and/or density (blade mass kept)."""
        return dataclasses.replace(self, velocity=self.velocity if velocity is None else float(velocity),
                                   density=self.density if density is None else float(density))

    # ------------------------------------------------------------------ scalars
    @property
    def dofs(self) -> tuple[str, ...]:
        """Names of the blade's coordinates."""
        return self.blade.dofs

    @property
    def dof_symbols(self) -> tuple[str, ...]:
        """Their signal symbols (``h``, ``alpha``; ``q1``, ``q2``, ...)."""
        return self.blade.symbols

    @property
    def semi_chord(self) -> float:
        """b_R, m."""
        return self.blade.semi_chord

    @property
    def mass(self) -> float:
        """m_R, the reference mass per span, kg/m."""
        return self.blade.mass_per_span

    @property
    def elastic_axis(self) -> float:
        return self.blade.elastic_axis

    @property
    def static_unbalance(self) -> float:
        return self.blade.static_unbalance

    @property
    def radius_of_gyration(self) -> float:
        return self.blade.radius_of_gyration

    @property
    def omega_dofs(self) -> NDArray[np.float64]:
        """In-vacuum (uncoupled) natural frequency of each coordinate, rad/s."""
        return self.blade.omega

    @property
    def damping(self) -> NDArray[np.float64]:
        """Hysteretic g of each coordinate."""
        return self.blade.damping

    @property
    def n_dof(self) -> int:
        """Coordinates per blade, d (= P)."""
        return self.blade.n_dof

    @property
    def size(self) -> int:
        """N·d."""
        return self.n_blades * self.n_dof

    @property
    def is_tuned(self) -> bool:
        """True when no blade is mistuned."""
        mm = self.mode_mistuning
        return not (np.any(self.mass_mistuning) or np.any(self.stiffness_mistuning)
                    or (mm is not None and np.any(mm)))

    @property
    def omega_ref(self) -> float:
        """ω_R (rad/s)."""
        return self.blade.omega_ref

    @property
    def mass_ratio(self) -> float:
        """μ = m/(πρb²)."""
        return self.mass / (math.pi * self.density * self.semi_chord**2)

    @property
    def reduced_velocity(self) -> float:
        """V = U/(b ω_R) = 1/k_R."""
        return self.velocity / (self.semi_chord * self.omega_ref)

    @property
    def k_ref(self) -> float:
        """Reference reduced frequency k_R = ω_R b/U."""
        return 1.0 / self.reduced_velocity

    @property
    def dof_indices(self) -> NDArray[np.int64]:
        """The aerodynamic force rows that are this blade's equations (section: of (h, α))."""
        return self.blade.row_select

    @property
    def n_force_rows(self) -> int:
        """Aerodynamic force rows per blade, R (section: 2, (h, α); modal: P)."""
        return self.blade.n_rows

    def force_scale(self) -> NDArray[np.float64]:
        """Row factors of the SI generalised force: F_SI,r = πρU² force_scale_r f_r (R,)."""
        return self.blade.row_scale

    # ------------------------------------------------------------------ section matrices
    def section_mass(self) -> NDArray[np.float64]:
        """Nominal blade mass matrix M̂ (d×d), nondimensional (eq.32, 47)."""
        return self.blade.mass

    def section_stiffness(self) -> NDArray[np.float64]:
        """Nominal blade stiffness matrix K̂ (d×d, real), nondimensional by ω_R² (eq.33, 48)."""
        return self.blade.stiffness

    def speed_stiffness(self) -> NDArray[np.float64]:
        """K̂ at the rotor's speed: the section stiffness stiffened by Southwell's
        f_p² = f_p0² + S_p (rpm/60)² (K̂_pq scaled by sqrt(f_p² f_q²/(f_p0² f_q0²))), without
        mistuning or damping; K̂ itself at rest or without ``[speed]``."""
        k = self.section_stiffness()
        if self.southwell is not None and self.rotor_speed:
            f0 = self.omega_dofs / (2 * np.pi)
            ds = np.sqrt(1.0 + self.southwell * (self.rotor_speed / 60.0) ** 2 / f0**2)
            k = ds[:, None] * k * ds[None, :]
        return k

    def mass_blocks(self) -> NDArray[np.float64]:
        """Per-blade mass blocks (N, d, d), with mass mistuning."""
        return (1.0 + self.mass_mistuning)[:, None, None] * self.section_mass()[None]

    def stiffness_blocks(self, hysteretic: bool = True) -> NDArray:
        """Per-blade stiffness blocks (N, d, d), with stiffness and per-mode mistuning and
        (optionally) the hysteretic factor (1 + j g) of each DOF."""
        k = (1.0 + self.stiffness_mistuning)[:, None, None] * self.speed_stiffness()[None]
        if self.mode_mistuning is not None:
            dd = np.sqrt(1.0 + self.mode_mistuning)
            k = dd[:, :, None] * k * dd[:, None, :]
        if hysteretic:
            k = k * (1.0 + 1j * self.damping)[None, :, None]
        return k

    @property
    def is_coupled(self) -> bool:
        """True when the blades are coupled structurally (disk, shroud)."""
        return self.coupling is not None

    def coupling_blocks(self, hysteretic: bool = True) -> tuple[NDArray, NDArray]:
        """(ΔM̂(β_n), ΔK̂(β_n)) of the structural coupling, (N, d, d) each, zeros when uncoupled
        (travelling-wave coordinates, :mod:`cascade_sim.structure.coupling`)."""
        if self.coupling is None:
            z = np.zeros((self.n_blades, self.n_dof, self.n_dof), dtype=complex)
            return z, z.copy()
        return self.coupling.blocks(hysteretic)

    def mass_matrix(self) -> NDArray[np.float64]:
        """M̂ of the whole rotor (N·d × N·d), blade-major, eq.9/63: the blades' blocks plus
        the coupling's block-circulant ΔM."""
        m = block_diag_stack(self.mass_blocks())
        if self.coupling is not None:
            m = m + self.coupling.blade_matrices(hysteretic=False)[0]
        return m

    def stiffness_matrix(self, hysteretic: bool = True) -> NDArray:
        """K̂ of the whole rotor, with (1+jg) when ``hysteretic``: the blades' blocks plus the
        coupling's block-circulant ΔK (with its own loss factor)."""
        k = block_diag_stack(self.stiffness_blocks(hysteretic))
        if self.coupling is not None:
            k = k + self.coupling.blade_matrices(hysteretic)[1]
        return k

    def blade_frequencies(self) -> NDArray[np.float64]:
        """In-vacuum natural frequencies of every blade (N, d), nondimensional (Ω = ω/ω_R)."""
        m = self.mass_blocks()
        k = self.stiffness_blocks(hysteretic=False)
        lam = np.linalg.eigvals(np.linalg.solve(m, k)).real
        return np.sqrt(np.sort(lam, axis=1))

    @property
    def has_coupling_mass(self) -> bool:
        """True when the structural coupling carries mass (ΔM̂ ≠ 0): the rotor's mass matrix is
        then not block-diagonal per blade."""
        return self.coupling is not None and bool(np.any(self.coupling.mass))

    def assembly_frequencies(self) -> NDArray[np.float64]:
        """In-vacuum natural frequencies of the whole rotor (N·d,), ascending, nondimensional
        (Ω = ω/ω_R): the blades' own when uncoupled; with a structural coupling those of the
        assembly, K̂ φ = Ω² M̂ φ with the coupling (per nodal diameter when tuned, eq.13)."""
        if self.coupling is None:
            return np.sort(self.blade_frequencies().ravel())
        if self.is_tuned:
            dm, dk = self.coupling.blocks(hysteretic=False)
            m = self.mass_blocks()[0][None] + dm
            k = self.stiffness_blocks(hysteretic=False)[0][None] + dk
            # per nodal diameter, batched: L⁻¹ K L⁻ᴴ with M = L Lᴴ (Hermitian, the same eigenvalues)
            li = np.linalg.inv(np.linalg.cholesky(m))
            lam = np.linalg.eigvalsh(li @ k @ np.conj(np.swapaxes(li, 1, 2))).ravel()
        else:
            import scipy.linalg as sla

            lam = sla.eigvalsh(self.stiffness_matrix(hysteretic=False).real, self.mass_matrix())
        return np.sqrt(np.sort(np.maximum(lam.real, 0.0)))

    def max_frequency(self) -> float:
        """The highest in-vacuum natural frequency (nondimensional): of the assembly when the
        blades are coupled structurally, else of the blades."""
        return float(self.assembly_frequencies().max())

    # ------------------------------------------------------------------ SI matrices
    def si_scale(self) -> NDArray[np.float64]:
        """Factors turning nondimensional coordinates into SI ones (section: h = b·(h/b), α = α)."""
        return self.blade.si_scale

    def point_displacement(self, station: int, chord_point: float) -> NDArray[np.float64]:
        """Displacement (m, down) of a chord point of a station per unit SI coordinate, (d,).

        ``chord_point`` in semi-chords aft of mid-chord: h_p + (x − a_s) b_s α_p at the
        station (the section: its only station; the generalised force of a unit point force
        there is the same vector, by virtual work).
        """
        st = self.blade.stations
        s = station % st.n_stations
        lever = (chord_point - st.elastic_axis[s]) * st.semi_chord[s]
        return (st.h[s] + lever * st.alpha[s]) / self.si_scale()

    def station_displacements(self, station: int) -> NDArray[np.float64]:
        """(2, d): plunge h (m) and pitch α (rad) of a station per unit SI coordinate."""
        st = self.blade.stations
        s = station % st.n_stations
        return np.stack([st.h[s], st.alpha[s]]) / self.si_scale()[None, :]

    # ------------------------------------------------------------------ aerodynamics
    def aero_rows(self, source, k: ArrayLike, leading_edge_gust: bool = False) -> NDArray[np.complex128]:
        """All aerodynamic force rows, k²A(β_n, k), shape (n_k, N, R, d + 1): columns the
        blade's coordinates then the gust (per w/U).

        A section source (ℓ-form, :class:`~cascade_sim.aero.source.AeroSource`) gives the
        rows (h, α), ``A = diag(-1, 1)·ℓ``; a modal source (``k2q``) the P modal rows.
        ``leading_edge_gust`` refers the gust column to the leading edge (ℓ_LE = ℓ_mid e^{-jk}).
        """
        k = np.atleast_1d(np.asarray(k, dtype=float))
        st = getattr(self.blade, "stations", None)
        check_coefficient_grid(self.n_blades, k.size, self.n_dof, getattr(st, "n_stations", 1) if hasattr(source, "k2q") else 1)
        beta = interblade_phases(self.n_blades)
        if hasattr(source, "k2q"):
            if getattr(source, "n_modes", self.n_dof) != self.n_dof:
                raise ModelError(f"the aerodynamic source has {source.n_modes} modes, the blade {self.n_dof}")
            q = source.k2q(beta, k, leading_edge_gust=leading_edge_gust)  # (N, n_k, P, P+1)
            return q.transpose(1, 0, 2, 3)
        if self.blade.kind != "section":
            raise ModelError(f"a {self.blade.kind!r} blade needs a modal aerodynamic source (strip theory "
                             f"or a modal table), got a section operator {type(source).__name__}")
        q = source.k2l(beta, k) * FORCE_SIGN[None, None, :, None]  # (N, n_k, 2, 3)
        if leading_edge_gust and getattr(source, "gust_reference", "midchord") == "midchord":
            q[..., 2] *= np.exp(-1j * k)[None, :, None]
        cols = list(self.dof_indices) + [2]
        return q[:, :, :, cols].transpose(1, 0, 2, 3)

    def can_mask(self, source) -> bool:
        """Whether :meth:`aero_rows_masked` can give per-wave rows of ``source`` on this rotor:
        a section operator whose waves are solved independently (``k2l_masked``, the
        supersonic cascade) on a section blade.

        Parameters
        ----------
        source : AeroSource

        Returns
        -------
        bool
        """
        return hasattr(source, "k2l_masked") and not hasattr(source, "k2q") and self.blade.kind == "section"

    def aero_rows_masked(self, source, k: ArrayLike, leading_edge_gust: bool = False
                         ) -> tuple[NDArray[np.complex128], NDArray[np.bool_]] | None:
        """:meth:`aero_rows` with the (k, wave) the source refuses masked instead of raised, or
        None when the source cannot (``k2l_masked``, a section operator on a section blade:
        the supersonic cascade).

        Returns
        -------
        rows : ndarray (n_k, N, R, d + 1)
            Zero where refused.
        valid : ndarray of bool (n_k, N)
        """
        if not self.can_mask(source):
            return None
        k = np.atleast_1d(np.asarray(k, dtype=float))
        check_coefficient_grid(self.n_blades, k.size, self.n_dof, 1)
        q, valid = source.k2l_masked(interblade_phases(self.n_blades), k)   # (N, n_k, 2, 3), (N, n_k)
        q = q * FORCE_SIGN[None, None, :, None]
        if leading_edge_gust and getattr(source, "gust_reference", "midchord") == "midchord":
            q[..., 2] *= np.exp(-1j * k)[None, :, None]
        cols = list(self.dof_indices) + [2]
        return q[:, :, :, cols].transpose(1, 0, 2, 3), valid.T

    def aero_k2l_pairs(self, source: AeroSource, wave: ArrayLike, k: ArrayLike) -> NDArray | None:
        """k²A(β_n, k) of :meth:`aero_k2l` at the pairs (wave n_j, k_j) only, (n_pairs, d, d), or
        None when the source cannot evaluate single pairs (``k2l_pairs``, section blades only)."""
        if not hasattr(source, "k2l_pairs") or hasattr(source, "k2q") or self.blade.kind != "section":
            return None
        if np.size(k) == 0:
            return np.zeros((0, self.n_dof, self.n_dof), dtype=complex)
        beta = interblade_phases(self.n_blades)[np.asarray(wave, dtype=int)]
        q = source.k2l_pairs(beta, k) * FORCE_SIGN[None, :, None]  # (n_pairs, 2, 3)
        ix = list(self.dof_indices)
        return q[:, ix][:, :, ix]

    def aero_k2l(self, source: AeroSource, k: ArrayLike) -> tuple[NDArray, NDArray]:
        """Generalized-force coefficients k²A in travelling-wave coordinates.

        Returns
        -------
        motion : ndarray, shape (n_k, N, d, d)
            k²A(β_n, k) for the rotor's coordinates (see module docstring).
        gust : ndarray, shape (n_k, N, d)
            k² times the gust column (per w/U).
        """
        q = self.aero_rows(source, k)
        d = self.n_dof
        q = q[:, :, self.dof_indices]
        return q[..., :d], q[..., d]
