"""A raised pole count for the waves whose acoustic cut-on a blade mode can sit on (issue 22).

Why.  The complex-pole fit (:mod:`cascade_sim.rfa.poles`) chooses each wave's order to a
tolerance on the imaginary axis (1 % of max |Q_β|).  That bounds the state-space roots where
the fit's continuation off the axis is fixed by the axis data: a root p = g + jk at a distance
d from the nearest branch point with |g| ≤ CUT_ON_RATIO·d (the clear modes; the verify case
``compressible_time_domain`` checks them against the g-method).  A mode whose root lies
closer to a cut-on than that sits on the square-root branch point, and there the fit's
continuation converges only with the order: fan14 at its design point (k_R 0.495, wave 9's
cut-on at k 0.5066, the root at d 0.014 with |g| 0.0088) is off its fit-free reference by
4.2e-4 in ζ with the 18 poles the tolerance asks for; refitted at a fixed order on the shipped
table, M 18/20/22/24/26/28/30/32 give 4.2e-4/5.1e-4/2.2e-4/2.5e-4/2.7e-4/1.0e-4/3.5e-5/8.0e-5
(not monotone: the pole cluster graded toward the branch point, not the axis error, sets it;
the axis error saturates at 0.27-0.30 % from M 28, the table's own image-sum noise), and over
five tables of the same fan (rows added at the cut-ons) every fit with M ≥ 30 met 2e-4 (17
fits, ≤ 1.5e-4) while M 22-29 scattered 1.3e-4 ... 4.2e-4 (measured, docs/compressible.md).

Rule (:func:`cutoff_floors`).  Each in-vacuo mode j of the blade at the rotor's flow has
reduced frequency k_j = Ω_j k_R (Ω_j² the eigenvalues of K̂ q = Ω² M̂ q, the speed-stiffened
blade, :func:`mode_k`).  Its aeroelastic root in wave n is, to first order in 1/μ, the root of
Ω²(M̂ + A_n(k_j)/μ) q = K̂ q (eq.16 at k = k_j, A = Q/k²; :func:`first_order_roots`), p̂ = jΩ k_R
(measured against the g-method's roots on fan14: ≤ 2.1e-3 in p off the cut-off waves).  The
wave is on a cut-on k_c of its own when |Re p̂| > CUT_ON_RATIO·|Im p̂ − k_c| — the verify
case's criterion for a root without a reference from the axis, on the first-order root — and
the cut-on is resolved by the fit's grid: at least :data:`MIN_POINTS` points within
d = |Im p̂ − k_c| of k_c (fewer: listed as unresolved, not raised: more poles on points that
do not hold the branch point fit the points).  Such a wave's pair (n, N − n) is fitted with at
least :data:`CUTOFF_POLES` poles (more if the tolerance asks; its tolerance order is searched
first, so every other wave's fit is bit for bit the one without the rule,
:func:`cascade_sim.rfa.poles.fit_waves`).  On fan14 at its design point that is pair 5/9 (the
torsion root p̂ −0.0078 + 0.4955j, wave 9's cut-on 0.5066, ratio 0.70, 9 table points within
d); at k_R 0.3, 0.7, 1.2 the rule would pick waves 11, 7, 2, the verify case's cut-off modes.
compressor24_m07 has five waves with roots on cut-ons (3, 6, 7, 8, 22): on its former uniform
grid (every 0.05) none was resolved and nothing was raised; on its grid refined at the
resonances (this round) all five are, and their pairs are raised (tests/test_cutoff_order.py).

The rule needs the cut-ons: an operator's ``branch_points`` (supersonic cut-offs, subsonic
acoustic resonances, a strip blade's stations), or a table that states its cascade
(``mach``, ``gap_chord``, ``stagger`` metadata, :meth:`cascade_sim.aero.table.AeroTable.cut_ons`).
A source without them (incompressible, a table that does not say) is fitted as before.
It protects the rotor's own flow (the design point the model states, where ``run``,
scenarios and the FMU use it); at other velocities the modes move across other cut-ons
and the fit is the tolerance's (the verify case's k_R 0.3, 0.7, 1.2 cut-off modes meet 2e-4
with it).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import eigh

from .aero.source import AeroSource
from .rotor import Rotor
from .rotorfit import rotor_aero_data
from .transforms import interblade_phases

__all__ = ["CUT_ON_RATIO", "CUTOFF_POLES", "MIN_POINTS", "source_cut_ons", "mode_k", "first_order_roots", "cutoff_floors"]

#: |g|/d beyond which a root has no reference from the axis and the axis tolerance does not
#: bound it; the verify case's criterion for a root without a reference from the axis too
#: (:mod:`cascade_sim.verification.compressible` imports it): the g-method series' third-order
#: term is then ≳ 1 % of the aerodynamic correction (measured on fan14: the modes below 0.2
#: meet 2e-4 against the g-method, the ones above 0.25 miss it)
CUT_ON_RATIO = 0.2
#: the fewest poles of a wave pair whose cut-on is in a mode's band (module docstring: the
#: order from which every measured fit of fan14's design-point cut-off mode met 2e-4 in ζ)
CUTOFF_POLES = 30
#: the fewest grid points within the root's distance d of the cut-on for the raised order to
#: follow the branch point (issue 22: a grid with fewer than a few points across a cut-on does
#: not resolve it, and more poles there fit the points, not the branch point): the lowest-order
#: branch expansion Q = A(z) + √z·B(z) with A, B cubic in z = p − jk_c (the verify case's
#: fit-free reference, :func:`cascade_sim.verification.cutoff.branch_reference`, orders 3-7)
#: has 8 coefficients per entry, which fewer points do not determine.  fan14's table has
#: 8-9 points within d of the cut-on of its cut-off mode at each of k_R 0.3, 0.495, 0.7, 1.2
#: (9 at the design point: d 0.011 from wave 9's); compressor24_m07's former uniform operator
#: grid (every 0.05) had at most 4 within d of any of its five near-cut-on roots (its refined
#: grid has more than 8 at each)
MIN_POINTS = 8

def source_cut_ons(source: AeroSource, beta: NDArray, k_max: float) -> list[NDArray] | None:
    """The acoustic cut-ons 0 < k ≤ k_max of every β of the source: an operator's
    ``branch_points``, a table's ``cut_ons`` when it states its cascade; None without."""
    for name in ("branch_points", "cut_ons"):
        f = getattr(source, name, None)
        if f is not None:
            cuts = f(beta, k_max)
            if cuts is not None:
                return [np.asarray(c, float) for c in cuts]
    return None


def mode_k(rotor: Rotor) -> NDArray[np.float64]:
    """k_j = Ω_j k_R of the blade's in-vacuo modes at the rotor's flow (K̂ q = Ω² M̂ q, the
    speed-stiffened blade), ascending (d,)."""
    lam = eigh(np.asarray(rotor.speed_stiffness(), float), np.asarray(rotor.section_mass(), float),
               eigvals_only=True)
    return np.sqrt(np.maximum(lam, 0.0)) * rotor.k_ref


def first_order_roots(rotor: Rotor, source: AeroSource, kj: NDArray | None = None) -> tuple[NDArray, NDArray]:
    """The in-vacuo k_j of the blade's modes and every wave's first-order aeroelastic root
    p̂_{n,j} near each (module docstring): Ω²(M̂ + A_n(k_j)/μ) q = K̂ q at k = k_j, p̂ = jΩ k_R.

    Parameters
    ----------
    rotor : Rotor
    source : AeroSource
    kj : ndarray (d,), optional
        :func:`mode_k` of the rotor, if already computed.

    Returns
    -------
    (k_j, p) : ndarray (d,), ndarray (N, d) complex
    """
    Ms = np.asarray(rotor.section_mass(), float)
    Ks = np.asarray(rotor.speed_stiffness(), float)
    kj = mode_k(rotor) if kj is None else np.asarray(kj, float)
    d, N = kj.size, rotor.n_blades
    p = np.full((N, d), np.nan, complex)
    live = kj > 0
    if not np.any(live):
        return kj, p
    q = rotor_aero_data(rotor, source, kj[live])[..., rotor.dof_indices, :d]     # (n, N, d, d): k²ℓ
    for i, j in enumerate(np.flatnonzero(live)):
        A = q[i] / kj[j] ** 2                                                     # (N, d, d)
        om2 = np.linalg.eigvals(np.linalg.solve(Ms[None] + A / rotor.mass_ratio, Ks[None]))   # (N, d)
        om = np.sqrt(om2.astype(complex))                                          # Re ≥ 0: the principal root
        pick = np.argmin(np.abs(om.real * rotor.k_ref - kj[j]), axis=1)            # the branch of mode j
        p[:, j] = 1j * om[np.arange(N), pick] * rotor.k_ref
    return kj, p


def cutoff_floors(rotor: Rotor, source: AeroSource, n_waves: int, k_grid: ArrayLike | None = None,
                  poles: int = CUTOFF_POLES, min_poles: int = 1) -> tuple[NDArray, dict]:
    """The fewest poles of every wave: ``poles`` for a pair (n, N − n) either of whose waves
    has a first-order root p̂ near one of its own cut-ons, |Re p̂| > CUT_ON_RATIO·|Im p̂ − k_c|
    (module docstring), ``min_poles`` for the others.

    Parameters
    ----------
    rotor : Rotor
        The rotor at its flow.
    source : AeroSource
        Its aerodynamics; the cut-ons from :func:`source_cut_ons` (none: no wave is raised).
    n_waves : int
        N, the waves of the fit.
    k_grid : array_like, optional
        The fit's k points: a pair is raised only where they resolve the cut-on, at least
        :data:`MIN_POINTS` of them within d of k_c (d = |Im p̂ − k_c|); an unresolved one is
        listed in ``info["unresolved"]`` and keeps the tolerance's order.  None: every one
        counts as resolved.
    poles : int
        The raised floor (``poles`` ≤ ``min_poles``: the rule is off).
    min_poles : int
        Everyone else's.

    Returns
    -------
    (floors, info) : ndarray (N,) of int, dict
        info (JSON-ready): ``poles``, ``ratio_limit`` (:data:`CUT_ON_RATIO`), ``min_points``
        (:data:`MIN_POINTS`), ``k_modes`` (k_j), and per wave raised for its own roots
        ``raised`` (n), ``root`` ([Re p̂, Im p̂]), ``cut_on`` (k_c) and ``ratio`` (|g|/d);
        ``unresolved``: the same for the waves near a cut-on the grid does not resolve
        (``points``: the grid's points within d of k_c).
    """
    N = int(n_waves)
    floors = np.full(N, int(min_poles))
    info: dict = {"poles": int(poles), "ratio_limit": CUT_ON_RATIO, "min_points": MIN_POINTS, "k_modes": [],
                  "raised": [], "root": [], "cut_on": [], "ratio": [], "unresolved": []}
    kg = None if k_grid is None else np.asarray(k_grid, float)
    if poles <= min_poles or N != rotor.n_blades:
        return floors, info
    kj = mode_k(rotor)
    info["k_modes"] = kj.tolist()
    cuts = source_cut_ons(source, interblade_phases(N), 2.0 * float(kj.max(initial=0.0)) + 1.0)
    if cuts is None or not np.any(kj > 0):
        return floors, info
    kj, p = first_order_roots(rotor, source, kj)
    width = max((np.asarray(c).size for c in cuts[:N]), default=0)
    if width == 0:
        return floors, info
    C = np.full((N, width), np.inf)                       # the ragged cut-ons, padded with inf
    for n in range(N):
        c = np.asarray(cuts[n], float)
        C[n, :c.size] = c
    dist = np.abs(np.where(np.isfinite(p), p.imag, np.nan)[:, :, None] - C[:, None, :])   # (N, d, width)
    i = np.argmin(np.nan_to_num(dist, nan=np.inf), axis=2)
    d = np.take_along_axis(dist, i[..., None], axis=2)[..., 0]                           # (N, d)
    kc = np.take_along_axis(np.broadcast_to(C[:, None, :], dist.shape), i[..., None], axis=2)[..., 0]
    with np.errstate(invalid="ignore"):
        near = np.isfinite(p) & np.isfinite(d) & (np.abs(p.real) > CUT_ON_RATIO * np.maximum(d, 1e-300))
    ratio = np.abs(p.real) / np.maximum(np.nan_to_num(d, nan=1.0), 1e-300)
    pts = None if kg is None else np.sum(np.abs(kg[None, None, :] - kc[..., None]) <= d[..., None], axis=2)
    for n, j in zip(*np.nonzero(near)):                   # the few roots on a cut-on, n then j
        root = [float(p[n, j].real), float(p[n, j].imag)]
        if pts is not None and pts[n, j] < MIN_POINTS:
            info["unresolved"].append({"wave": int(n), "root": root, "cut_on": float(kc[n, j]),
                                       "ratio": float(ratio[n, j]), "points": int(pts[n, j])})
            continue
        floors[[n, (-n) % N]] = np.maximum(floors[[n, (-n) % N]], int(poles))
        if int(n) in info["raised"]:                      # another mode of the same wave: listed once
            continue
        info["raised"].append(int(n))
        info["root"].append(root)
        info["cut_on"].append(float(kc[n, j]))
        info["ratio"].append(float(ratio[n, j]))
    return floors, info
