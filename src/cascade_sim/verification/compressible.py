"""Fit-free references for the compressible state space: the g-method and the acoustic cut-ons.

The state space of a rational fit has exact roots of its own model, Q_fit(p) at complex p.
p-k (Q at p = jk) is not a reference for them once the roots are damped: it neglects the
aerodynamic term in the decay rate g = Re p, an O(g) error (on fan14 at k_R 0.3-0.7,
ζ up to 0.05: a few 1e-3 in ζ, larger than the fit's error).  The reference here is the
second-order g-method on the source itself (:func:`cascade_sim.stability.flutter.g_method`,
Q(g + jk) ≈ Q + g·dQ/dp + ½g²·d²Q/dp² from the source's derivatives along the axis, no fit),
with an error O(g³·d³Q/dp³).

That series converges only within the distance d from jk to the nearest singularity of Q.
A supersonic cascade's coefficients have square-root branch points at the acoustic cut-offs
of the upstream modes (:func:`cut_on_k`, in closed form), on the imaginary axis, one set per
interblade phase.  A root with |g| > ``CUT_ON_RATIO``·d has no fit-free reference from the
axis (neither p-k nor the g-method: the continuation past the branch point depends on the
sheet); those modes are reported apart, with their numbers, never folded into a pass.  The
same holds where d is below ``STEP_RATIO`` difference steps of the g-method (its A′, A″ then
carry a truncation (h/d)² ≥ 1 %).  A mistuned mode mixes travelling waves (alternate
mistuning: n and n + N/2): d is to the nearest singularity of every wave holding at least
``WAVE_SHARE`` of the mode's energy (a tuned mode is one wave).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..cutoff_order import CUT_ON_RATIO  # the one definition: the fit's cut-off floor uses it too

#: a mode within this many g-method difference steps h = REL_STEP·k of a singularity is near
STEP_RATIO = 10.0
#: waves holding at least this share of a mode's energy count for its distance d
WAVE_SHARE = 0.01


def cut_on_k(n_blades: int, gap_chord: float, stagger_deg: float, mach: float,
             modes: int = 8, k_max: float = 10.0) -> list[NDArray[np.float64]]:
    """Reduced frequencies of the acoustic cut-offs (branch points) of every travelling wave.

    The upstream mode e^{−jαx + jγy} (lengths in semi-chords, pitch s = 2·gap_chord) with
    −α s sin ξ + γ s cos ξ = σ = β + 2πm satisfies α² + γ² = M²(k − α)², a quadratic in α
    with the discriminant of :func:`cascade_sim.aero.supersonic.cutoff_discriminant`; it
    vanishes where

        (M⁴ + A M²) k² + 2σ (dx/h²) M² k + σ² (dx²/h⁴ − A/h²) = 0,
        dx = s sin ξ, h = s cos ξ, A = 1 + (dx/h)² − M².

    Parameters
    ----------
    n_blades : int
        N; the waves β_n = 2πn/N.
    gap_chord, stagger_deg, mach : float
        The cascade (s/c, ξ in degrees, relative Mach number).
    modes : int
        |m| ≤ modes.
    k_max : float

    Returns
    -------
    list of ndarray
        Per wave n, the sorted cut-off k in (0, k_max].
    """
    from ..aero.supersonic import cutoff_k

    return cutoff_k(2 * math.pi * np.arange(n_blades) / n_blades, gap_chord, stagger_deg, mach, k_max, modes)


def wave_shares(vectors: NDArray, n_blades: int) -> NDArray[np.float64]:
    """Share of each travelling wave n (β_n = 2πn/N) in the energy Σ|q̄|² of each
    blade-coordinate mode (columns): (n_modes, N), rows summing to 1 (eq.6, q̄(β_n) = (E⁻¹q)_n)."""
    n_modes = vectors.shape[1]
    xb = vectors.T.reshape(n_modes, n_blades, -1)
    e = np.sum(np.abs(np.fft.fft(xb, axis=1)) ** 2, axis=2)
    return e / np.sum(e, axis=1, keepdims=True)


def dominant_wave(vectors: NDArray, n_blades: int) -> NDArray[np.int64]:
    """The travelling wave n (β_n = 2πn/N) holding most of each blade-coordinate mode (columns)."""
    return np.argmax(wave_shares(vectors, n_blades), axis=1)


def singularity_distance(k: NDArray, shares: NDArray, cut_ons: list[NDArray],
                         share: float = WAVE_SHARE) -> NDArray[np.float64]:
    """Distance d_j = min |k_j − k_c| over the singularities k_c of every wave holding at least
    ``share`` of mode j's energy (inf where none has any).

    Parameters
    ----------
    k : ndarray (n_modes,)
        The modes' reduced frequencies Im p.
    shares : ndarray (n_modes, N)
        :func:`wave_shares`.
    cut_ons : list of ndarray
        Per wave, its singularities on the axis (:func:`cut_on_k`; a subsonic cascade's
        acoustic resonances, :meth:`cascade_sim.aero.subsonic.SubsonicCascade.branch_points`).
    share : float

    Returns
    -------
    ndarray (n_modes,)
    """
    gap = np.full(shares.shape, np.inf)
    for n, kc in enumerate(cut_ons):
        if kc.size:
            gap[:, n] = np.min(np.abs(np.asarray(kc)[None, :] - np.asarray(k)[:, None]), axis=1)
    return np.min(np.where(shares >= share, gap, np.inf), axis=1)


def near_singularity(p: NDArray, vectors: NDArray, n_blades: int, cut_ons: list[NDArray] | None,
                     ratio: float = CUT_ON_RATIO) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Each mode's distance d to the nearest singularity of its waves and whether it is near
    one: |Re p| > ratio·d (a first-order step from p = jk, p-k's or the g-method's series, does
    not reach across the branch point) or d < STEP_RATIO·h (h = REL_STEP·k, the g-method's
    difference step).

    Parameters
    ----------
    p : ndarray (n_modes,)
        The roots in reduced frequency p = s/V (Im p = k).
    vectors : ndarray (n_dof·N, n_modes)
        Their blade-coordinate eigenvectors (:func:`wave_shares`).
    n_blades : int
    cut_ons : list of ndarray or None
        Per wave, the singularities on the axis; None: none (d = inf, no mode near).
    ratio : float

    Returns
    -------
    distance : ndarray (n_modes,)
    near : ndarray of bool (n_modes,)
    """
    from ..stability.gmethod import MIN_K, REL_STEP

    if cut_ons is None:
        d = np.full(np.size(p), np.inf)
    else:
        d = singularity_distance(p.imag, wave_shares(vectors, n_blades), cut_ons)
    step = REL_STEP * np.maximum(p.imag, MIN_K)
    return d, (np.abs(p.real) > ratio * d) | (d < STEP_RATIO * step)


def statespace_against_g(rotor, source, fit, k_refs, cut_ons: list[NDArray] | None,
                         ratio: float = CUT_ON_RATIO, next_term: bool = False) -> list[dict]:
    """The state space's modes against the second-order g-method (and p-k) at several k_R.

    Parameters
    ----------
    rotor : Rotor
    source : AeroSource
        The data the fit was made from (the reference's aerodynamics).
    fit : RotorFit
    k_refs : sequence of float
        Reference reduced frequencies; the velocity is rotor.velocity·k_R(rotor)/k_R.
    cut_ons : list of ndarray or None
        Per wave, the singularities on the axis (:func:`cut_on_k` of the rotor's cascade; a
        subsonic cascade's acoustic resonances); None: none, every mode counts.
    ratio : float
        A mode with |g| > ratio·d, or d < STEP_RATIO·h (h = REL_STEP·k, the g-method's
        difference step), is ``near`` (d: :func:`singularity_distance`).
    next_term : bool
        Also run the first-order g-method and estimate the g2 reference's own next term,
        |ζ_g2 − ζ_g1|²/|ζ_g1 − ζ_pk| (the ratio of successive terms of the series in g).

    Returns
    -------
    list of dict
        Per k_R: ``k_ref``, per mode (the reference's order) ``wave`` (the dominant one),
        ``s`` (the g-method's root, nondimensional s = jΩ), ``s_ss`` (the state space's
        structural root paired with it), ``zeta`` (g-method), ``g`` (Re p), ``distance`` (to
        the nearest singularity, inf without), ``near``, and the state space's ``dzeta``,
        ``dfreq`` against the g-method and ``dzeta_pk``, ``dfreq_pk`` against p-k; with
        ``next_term``, ``dzeta_next``.
    """
    from scipy.optimize import linear_sum_assignment

    from ..statespace import rotor_statespace
    from ..stability.statespace_eigen import statespace_eigen
    from ..stability import flutter as fl

    def paired(s, to):
        i, j = linear_sum_assignment(np.abs(to[:, None] - s[None, :]))
        return s[j[np.argsort(i)]]

    def zeta(s):
        return -s.real / np.abs(s)

    out = []
    for kr in k_refs:
        r = rotor.with_flow(velocity=rotor.velocity * rotor.k_ref / kr)
        pk = fl.pk(r, source)
        ref = fl.g_method(r, source, order=2, start=pk)   # its p-k from the converged roots
        e = statespace_eigen(rotor_statespace(r, fit), r, source).s
        s_ref, s_ss, s_pk = ref.s, paired(e, ref.s), paired(pk.s, ref.s)
        z = zeta(s_ref)
        p = s_ref / r.reduced_velocity
        d, near = near_singularity(p, ref.vectors, r.n_blades, cut_ons, ratio)
        row = {"k_ref": float(kr), "s": s_ref, "s_ss": s_ss, "wave": dominant_wave(ref.vectors, r.n_blades),
               "zeta": z, "g": p.real, "distance": d, "near": near,
               "dzeta": np.abs(zeta(s_ss) - z),
               "dfreq": np.abs(s_ss.imag / s_ref.imag - 1.0),
               "dzeta_pk": np.abs(zeta(s_ss) - zeta(s_pk)),
               "dfreq_pk": np.abs(s_ss.imag / s_pk.imag - 1.0)}
        if next_term:
            z1 = zeta(paired(fl.g_method(r, source, order=1, start=pk).s, s_ref))
            row["dzeta_next"] = (z - z1) ** 2 / np.maximum(np.abs(z1 - zeta(s_pk)), 1e-300)
        out.append(row)
    return out
