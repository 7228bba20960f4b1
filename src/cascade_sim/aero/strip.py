"""Strip theory (seed eq.54): section aerodynamics at every station, integrated over the span
into generalised travelling-wave coefficients of the blade's P modes.

At station s (semi-chord b_s, elastic axis a_s, relative velocity U_s, density ρ_s,
strip width Δr_s) the section force per span is (eq.B4, A = diag(-1, 1) ℓ)::

    f_s = [-L_s/b_s, M_s/b_s²] = πρ_s b_s² ω² A_s(β, k_s) [h_s/b_s, α_s, w_s/U_s]ᵀ,   k_s = ω b_s/U_s

with the mode shapes q_s = Ψ_s η, Ψ_s = [h_p,s/b_s ; α_p,s] (2×P), and the spanwise gust
w_s = g_s w.  The generalised force of mode p is F_p = Σ_s Δr_s (−L_s h_p,s + M_s α_p,s)
= Σ_s Δr_s b_s² Ψ_sᵀ f_s (eq.49, 54).  Referred to the reference station (b_R, U_R,
ρ_R) and the span L_R, F = πρ_R U_R² b_R² L_R Q(β, k) [η; w/U_R] with k = ω b_R/U_R and::

    Q(β, k) = Σ_s c_s Ψ_sᵀ [k_s² A_s(β, k_s)] [Ψ_s, g_s U_R/U_s],
    c_s = (Δr_s/L_R)(ρ_s/ρ_R)(b_s/b_R)²(U_s/U_R)²,   k_s = k (b_s/b_R)(U_R/U_s)

— the same k²A normalisation as the typical section (which is the one-station case
b_s = b_R, Δr = L_R = 1, Ψ = I).  Every station has the same interblade phase β (the
blades move in one travelling wave at every radius), so the travelling-wave
coefficients are integrated station by station: in blade-major / cascade-major terms
this is eq.54's T reordering, made explicit in :func:`cascade_sim.transforms.T_matrix`
and used by :func:`strip_blade_operator` (the direct, individual-blade form the tests
compare with).
"""

from __future__ import annotations

import copy
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import AeroError, ModelError
from .cascade import cascade_source
from .source import AeroSource, as_beta, as_k
from .theodorsen import TheodorsenAero
from ..structure import blade_from_model
from ..transforms import T_matrix, aero_matrix_blade, interblade_phases
from .modal_table import read_coefficient_table

FORCE_SIGN = np.array([-1.0, 1.0])


class StripSource:
    """Generalised coefficients Q_pq(β, k) of a blade's P modes by strip theory (module docstring).

    Parameters
    ----------
    sections : sequence of AeroSource, one per station
        Each referred to its station's elastic axis (the same object may serve several stations).
    stations : :class:`~cascade_sim.structure.blade.Stations`
        Station geometry, flow ratios, gust shape and the mode shapes h, α (S, P).
    semi_chord : float
        b_R, the reference semi-chord the coefficients are referred to (k = ω b_R/U_R).
    span : float
        L_R, the reference span.
    """

    modal = True
    #: a complex-pole fit refines this source's grid at its branch points (every station's),
    #: k_c ± (0.03, 0.12, 0.4)·h (:func:`cascade_sim.fitrefine.refinement_offsets`)
    grid_refinement = "strip"

    def __init__(self, sections: Sequence[AeroSource], stations, semi_chord: float, span: float) -> None:
        if len(sections) != stations.n_stations:
            raise ModelError(f"strip theory needs one section operator per station: {len(sections)} for "
                             f"{stations.n_stations} stations")
        self.sections = list(sections)
        self.stations = stations
        self.semi_chord = float(semi_chord)
        self.span = float(span)
        st = stations
        self.n_modes = int(st.h.shape[1])
        self.psi = np.stack([st.h / st.semi_chord[:, None], st.alpha], axis=1)  # (S, 2, P)
        self.k_factor = (st.semi_chord / self.semi_chord) / st.velocity_ratio  # k_s = k·k_factor
        self.weight = (st.width / self.span) * st.density_ratio * (st.semi_chord / self.semi_chord) ** 2 \
            * st.velocity_ratio**2
        self.gust_factor = st.gust_shape / st.velocity_ratio
        self.phase_independent = all(getattr(s, "phase_independent", False) for s in self.sections)
        refs = {getattr(s, "gust_reference", "midchord") for s in self.sections}
        self.gust_reference = refs.pop() if len(refs) == 1 else "mixed"
        self.elastic_axis = float(st.elastic_axis[-1])
        # stations sharing one operator and one k_s/k are evaluated once
        groups: dict[tuple[int, float], list[int]] = {}
        for s, src in enumerate(self.sections):
            groups.setdefault((id(src), round(float(self.k_factor[s]), 12)), []).append(s)
        self._groups = [np.array(v) for v in groups.values()]

    def station_k2l(self, beta: ArrayLike, k: ArrayLike, leading_edge_gust: bool = False) -> NDArray[np.complex128]:
        """k_s² A_s(β, k_s) of every station, shape (S, n_β, n_k, 2, 3) (rows f_s, columns h/b, α, w/U_s)."""
        beta, k = as_beta(beta), as_k(k)
        out = np.empty((self.stations.n_stations, beta.size, k.size, 2, 3), dtype=complex)
        for g, q in self._group_k2l(beta, k, leading_edge_gust):
            out[g] = q[None]
        return out

    def _group_k2l(self, beta: NDArray, k: NDArray, leading_edge_gust: bool):
        """(stations, k_s² A_s(β, k_s) with the force sign, shape (n_β, n_k, 2, 3)) for each
        group of stations sharing one operator and one k_factor (evaluated once per group)."""
        for g in self._groups:
            s0 = int(g[0])
            ks = k * self.k_factor[s0]
            q = self.sections[s0].k2l(beta, ks) * FORCE_SIGN[None, None, :, None]
            if leading_edge_gust and getattr(self.sections[s0], "gust_reference", "midchord") == "midchord":
                q[..., 2] *= np.exp(-1j * ks)[None, :, None]
            yield g, q

    def k2q(self, beta: ArrayLike, k: ArrayLike, leading_edge_gust: bool = False) -> NDArray[np.complex128]:
        """Q(β, k) (module docstring), shape (n_β, n_k, P, P + 1): motion columns then the gust (per w/U_R).

        ``leading_edge_gust`` refers each station's gust to its leading edge (ℓ_LE = ℓ_mid e^{-jk_s}).
        """
        beta, k = as_beta(beta), as_k(k)
        P = self.n_modes
        out = np.zeros((beta.size, k.size, P, P + 1), dtype=complex)
        for g, q in self._group_k2l(beta, k, leading_edge_gust):  # q: (n_β, n_k, 2, 3)
            psi, c = self.psi[g], self.weight[g]
            out[..., :P] += np.einsum("s,sip,bkij,sjq->bkpq", c, psi, q[..., :2], psi)
            out[..., P] += np.einsum("s,sip,bki->bkp", c * self.gust_factor[g], psi, q[..., 2])
        if not np.all(np.isfinite(out)):
            raise AeroError("strip theory: the station coefficients contain NaN or inf")
        return out

    def branch_points(self, beta: ArrayLike, k_max: float) -> list[NDArray[np.float64]]:
        """The acoustic branch points 0 < k ≤ k_max (reference k) of every β: each station's
        section's (``branch_points`` at k_s = k·k_s/k), merged (none for sections without).

        Parameters
        ----------
        beta : array_like
            Interblade phases (radians).
        k_max : float

        Returns
        -------
        list of ndarray
            Per β, the sorted distinct k.
        """
        beta = as_beta(beta)
        out = [[] for _ in beta]
        for g in self._groups:
            sec, kf = self.sections[int(g[0])], float(self.k_factor[int(g[0])])
            if not hasattr(sec, "branch_points"):
                continue
            for i, kk in enumerate(sec.branch_points(beta, k_max * kf)):
                out[i].append(np.asarray(kk, float) / kf)
        return [np.unique(np.concatenate(o)) if o else np.zeros(0) for o in out]

    @property
    def steady_singular(self) -> bool:
        """Whether a station's operator refuses k = 0 at some β (``steady_singular``)."""
        return any(getattr(s, "steady_singular", False) for s in self.sections)

    def station_parts(self) -> list["StripSource"]:
        """The source split by station group: one view per group of stations sharing an operator
        and a k_s/k, whose :meth:`k2q` is that group's term of the strip sum, so that
        ``Σ_parts part.k2q(β, k) = self.k2q(β, k)`` (module docstring: Q is a sum over stations).

        Each part has only its own stations' acoustic cut-ons (the branch points of
        k_s² A_s(β, k_s)), which a rational fit per part follows with fewer poles than the sum,
        whose waves carry the cut-ons of every station (:mod:`cascade_sim.statespace_poles`).

        Returns
        -------
        list of StripSource
            One per group, in the order of the groups (a single group: ``[self]``).
        """
        if len(self._groups) == 1:
            return [self]
        parts = []
        for g in self._groups:
            part = copy.copy(self)
            part._groups = [g]
            part.sections = list(self.sections)
            parts.append(part)
        return parts

    def k_range(self) -> tuple[float, float]:
        lo, hi = 0.0, np.inf
        for s, src in enumerate(self.sections):
            a, b = src.k_range()
            lo, hi = max(lo, a / self.k_factor[s]), min(hi, b / self.k_factor[s])
        return lo, hi


def section_sources(aero, stations) -> list[AeroSource]:
    """One section operator per station for the model's ``[aero]`` choice, each at its station's
    elastic axis (flat-plate cascade: the station's gap/chord, stagger and relative Mach number
    when given — ``[stations] mach``, else ``[aero] mach``)."""
    cache: dict[tuple, AeroSource] = {}
    out = []
    for s in range(stations.n_stations):
        a = float(stations.elastic_axis[s])
        if aero.model == "theodorsen":
            key = ("t", a)
            make = lambda: TheodorsenAero(elastic_axis=a, gust_reference=aero.gust_reference, **aero.options)  # noqa: E731
        elif aero.model == "flat_plate_cascade":
            sc = aero.gap_chord if stations.gap_chord is None else float(stations.gap_chord[s])
            xi = aero.stagger if stations.stagger is None else float(stations.stagger[s])
            if sc is None or xi is None:
                raise ModelError("the flat-plate cascade needs gap_chord and stagger ([aero] or per station)",
                                 key="aero.gap_chord")
            opts = dict(aero.options)
            mach = opts.pop("mach", 0.0)
            if getattr(stations, "mach", None) is not None:
                mach = float(stations.mach[s])
            key = ("f", a, sc, xi, mach)
            make = lambda: cascade_source(sc, xi, mach, a, aero.gust_reference, **opts)  # noqa: E731
        elif aero.model == "table":
            base = cache.setdefault(("table",), read_coefficient_table(aero.file))
            key = ("tab", a)

            def make(base=base, a=a):
                t = base.at_elastic_axis(a) if hasattr(base, "at_elastic_axis") else base
                if "steady" in aero.options:
                    t = t.with_steady(*aero.options["steady"], where=f"{aero.file}: [aero] steady keys")
                return t
        else:
            raise ModelError(f"[aero] model {aero.model!r} cannot be used per station (strip theory)",
                             key="aero.model")
        if key not in cache:
            cache[key] = make()
        out.append(cache[key])
    return out


def strip_source(model) -> StripSource:
    """The strip-theory source of a model with a spanwise blade (``[blade] model = "beam"|"modes"``)."""
    blade = blade_from_model(model)
    return StripSource(section_sources(model.aero, blade.stations), blade.stations, blade.semi_chord, blade.span)


def strip_blade_operator(source: StripSource, n_blades: int, k: float) -> NDArray[np.complex128]:
    """The strip-theory aerodynamic operator in individual-blade coordinates, eq.54 literally.

    Builds, for one reduced frequency, the station operators in cascade-major order (for
    each station, the N×N circulant of its section, eq.17), maps the blade-major modal
    coordinates to the station DOFs (Ψ per blade), reorders with T (eq.54) and projects
    back with Ψᵀ and the strip weights.  Returns the (N·P × N·(P+1)) matrix [Q] acting on
    blade-major [η_0, ..., η_{N-1}, w_0/U, ..., w_{N-1}/U] (motion block then gust block):
    an independent, dense check of :meth:`StripSource.k2q` (the tests compare the two).
    """
    st = source.stations
    S, P, N = st.n_stations, source.n_modes, n_blades
    q = source.station_k2l(interblade_phases(N), [k])[:, :, 0]  # (S, N, 2, 3)
    # station DOFs per blade, blade-major: [q_s=0 (h/b, α), q_s=1, ...] for blade 0, then blade 1...
    Psi = source.psi.reshape(2 * S, P)  # rows [h/b, α] of station 0, then station 1, ...
    Gs = np.kron(np.eye(N), Psi)  # (N·2S, N·P): blade-major modal → blade-major station DOFs
    W = np.kron(np.eye(N), np.kron(np.diag(source.weight), np.eye(2)))  # strip weights
    T = T_matrix(N, S, 2)  # blade-major → cascade-major station DOFs
    # cascade-major aerodynamic operator: block diagonal over stations, each the circulant (eq.17)
    A_motion = np.zeros((2 * S * N, 2 * S * N), dtype=complex)
    A_gust = np.zeros((2 * S * N, N), dtype=complex)
    for s in range(S):
        blk = aero_matrix_blade(q[s][..., :2])  # (2N, 2N), blade-major within the station
        A_motion[2 * N * s:2 * N * (s + 1), 2 * N * s:2 * N * (s + 1)] = blk
        A_gust[2 * N * s:2 * N * (s + 1)] = aero_matrix_blade(q[s][..., 2:3]) * source.gust_factor[s]
    motion = Gs.T @ W @ T.T @ A_motion @ T @ Gs
    gust = Gs.T @ W @ T.T @ A_gust
    return np.hstack([motion, gust])
