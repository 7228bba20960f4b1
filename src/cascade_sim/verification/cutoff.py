"""The state space's cut-off modes against a fit-free time-domain reference (issue 22, item 5).

At each k_R one mode of fan14 sits at an acoustic cut-off of its travelling wave, where the
g-method's series about jk does not converge (:mod:`.compressible`).  This compares, for that
wave n, the impulse response of the state-space model (:func:`~.fitfree.statespace_wave_impulse`,
the rotor from ``rotor_statespace``, input e^{jβ_n i}δ(t), output projected on the wave) with
the fit-free one of the table (:func:`~.fitfree.bromwich_impulse`), and their damping and
frequency read by the same estimator (:func:`~.fitfree.matrix_pencil`).  Where the mode is
unstable (Re s > 0) its exact root from the table is also found (:func:`~.fitfree.rhp_root`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from . import fitfree as ff

#: the estimator's settings: window τ ∈ [WINDOW], samples every DECIMATE (in τ), ORDER exponentials
WINDOW = (20.0, 150.0)
DECIMATE = 0.6
ORDER = 6
#: e^{−σT} at the period T = 2π/(VΔk) of the Bromwich sum: σ = growth + WRAP/T
WRAP = 20.0


def zeta(s: complex | NDArray) -> NDArray:
    """ζ = −Re s/|s|.

    Parameters
    ----------
    s : complex or ndarray

    Returns
    -------
    ndarray
    """
    return -np.real(s) / np.abs(s)


def pencil_root(y: NDArray, tau: NDArray, near: complex, window=WINDOW, step: float = DECIMATE,
                order: int = ORDER) -> complex:
    """The matrix-pencil exponent of y on ``window`` nearest ``near``.

    Parameters
    ----------
    y, tau : ndarray
        A response and its uniform times.
    near : complex
        The root looked for.
    window : (float, float)
    step : float
        Sampling of the estimator (decimation of tau).
    order : int

    Returns
    -------
    complex
    """
    dt = float(tau[1] - tau[0])
    dec = max(1, int(round(step / dt)))
    w = (tau >= window[0]) & (tau <= window[1])
    s, _ = ff.matrix_pencil(y[w][::dec], dt * dec, order)
    return complex(s[np.argmin(np.abs(s - near))])


def cutoff_reference(rotor, source, fit, k_ref: float, wave: int, s_guess: complex, growth: float,
                     dk: float = 2.5e-4, k_max: float | None = None, tau_end: float = WINDOW[1],
                     sys=None, others: tuple = (), patch=None) -> dict:
    """Wave ``wave``'s response at k_R, state space against the table, and its root both ways.

    Parameters
    ----------
    rotor : Rotor
        Tuned, one coordinate per blade.
    source : AeroSource
        The table the fit was made from.
    fit : RotorFit
    k_ref : float
        k_R; the velocity is rotor.velocity·k_R(rotor)/k_R.
    wave : int
        n, the wave (p-k's label, :func:`.compressible.dominant_wave`).
    s_guess : complex
        The mode's root from a frequency-domain method (g-method), nondimensional s = jΩ.
    growth : float
        The largest Re s of the wave's roots (and of its partner's), ≥ 0 or not.
    dk : float
        Grid spacing in k of the Bromwich/Poisson steps.
    k_max : float, optional
        Grid end; default the source's.
    tau_end : float
    sys : control.StateSpace, optional
        ``rotor_statespace`` at k_R (built if not given).
    others : tuple of complex
        Guesses of the response's other unstable roots (e.g. the conjugate of the partner
        wave's root, at negative frequency): with the mode's exact root they are subtracted
        from h_table to leave the part that is no unstable exponential (``branch``).
    patch : (ndarray, ndarray), optional
        Samples (k_j, Q_n(jk_j)) replacing the table on [k_0, k_last]
        (:func:`~.fitfree.wave_axis_data`; :func:`operator_patch`).

    Returns
    -------
    dict
        ``tau``, ``h_table``, ``h_fit`` (Bromwich of the fit's own Q at complex p, the
        machinery check), ``y_ss``; ``wave_error`` max|y_ss − h_table|/max|y_ss| over
        τ ≥ 2π (``wave_error_all`` over all τ), ``machinery_error`` the same for h_fit;
        ``s_ss`` (the state space's eigenvalue nearest s_guess), ``s_pencil_table``,
        ``s_pencil_ss``, ``estimator_error`` |ζ(pencil on y_ss) − ζ(s_ss)| and its frequency
        error; ``s_exact`` (the table's own root by (P), Re s > 0 only, else None) and
        ``s_exact_fit`` (the same on the fit's axis values: equals s_ss up to the Poisson
        step), ``roots``/``residues`` of the unstable exponentials and ``branch`` = h_table
        minus them; ``sigma``.
    """
    from ..statespace import rotor_statespace
    from ..statespace_poles import FitSource

    r = rotor.with_flow(velocity=rotor.velocity * rotor.k_ref / k_ref)
    V, c = r.reduced_velocity, r.reduced_velocity ** 2 / r.mass_ratio
    M, K = r.mass_blocks()[0], r.stiffness_blocks(hysteretic=True)[0]
    t = ff.axis_grid(float(source.k_range()[1]) if k_max is None else k_max, dk)
    sigma = max(growth, 0.0) + WRAP * V * dk / (2 * np.pi)
    Q = ff.wave_axis_data(r, source, wave, t, patch=patch)
    tau, h = ff.bromwich_impulse(ff.continue_rhp(Q, t, sigma / V), t, V, c, M, K, sigma, tau_end)
    qf = fit.motion.evaluate(sigma / V + 1j * t)[:, wave][:, r.dof_indices][:, :, : r.n_dof]
    h_fit = ff.bromwich_impulse(qf, t, V, c, M, K, sigma, tau_end)[1]
    sys = rotor_statespace(r, fit) if sys is None else sys
    y = ff.statespace_wave_impulse(sys, r, wave, tau)
    ev = np.linalg.eigvals(np.asarray(sys.A)) / r.omega_ref
    s_ss = complex(ev[np.argmin(np.abs(ev - s_guess))])
    after = tau >= 2 * np.pi
    scale = np.max(np.abs(y))
    p_tab, p_ss = pencil_root(h, tau, s_ss), pencil_root(y, tau, s_ss)
    out = {"k_ref": float(k_ref), "wave": int(wave), "sigma": sigma, "dk": dk, "tau": tau,
           "h_table": h, "h_fit": h_fit, "y_ss": y,
           "wave_error": float(np.max(np.abs(y - h)[after]) / scale),
           "wave_error_all": float(np.max(np.abs(y - h)) / scale),
           "machinery_error": float(np.max(np.abs(y - h_fit)[after]) / scale),
           "s_ss": s_ss, "s_guess": complex(s_guess), "s_pencil_table": p_tab, "s_pencil_ss": p_ss,
           "estimator_error": (float(abs(zeta(p_ss) - zeta(s_ss))), float(abs(p_ss.imag / s_ss.imag - 1))),
           "s_exact": None}
    if s_guess.real > 0:
        out["s_exact"] = ff.rhp_root(Q, t, V, c, M, K, s_guess)
        out["s_exact_fit"] = ff.rhp_root(ff.wave_axis_data(r, FitSource(fit), wave, t, k_min=0.0),
                                         t, V, c, M, K, s_ss)
        roots = [out["s_exact"]] + [ff.rhp_root(Q, t, V, c, M, K, g) for g in others if g.real > 0]
        res = [ff.rhp_residue(Q, t, V, c, M, K, x) for x in roots]
        out["roots"], out["residues"] = np.array(roots), np.array(res)
        out["branch"] = h - np.exp(np.outer(tau, roots)) @ np.array(res)
    return out


def operator_patch(operator, rotor, wave: int, k_c: float, half: float = 0.02, step: float = 5e-4,
                   gap: float = 2.5e-4, loose: tuple[float, ...] = (5e-3, 2e-2)) -> tuple[NDArray, NDArray]:
    """The operator a table was made from, sampled across one cut-on: (k_j, Q_n(jk_j)).

    k_j = k_c ± (i + ½)·step within ``half`` of k_c, less those within ``gap`` of k_c (where
    the operator refuses: linear theory is singular at the cut-off itself).  A point whose
    image sum misses the operator's tol is retried at the ``loose`` tols (as the table's
    generator does, models/tables/make_fan14_supersonic.py) and dropped if none passes.

    Parameters
    ----------
    operator : AeroSource
        With ``k2l_pairs`` and ``tol`` (the supersonic cascade).
    rotor : Rotor
        One coordinate per blade (its row/column of the section's coefficients).
    wave : int
    k_c : float
        The cut-off (:func:`.compressible.cut_on_k`).
    half, step, gap : float
    loose : tuple of float

    Returns
    -------
    k : ndarray
    Q : ndarray (n_k, 1, 1)
    """
    import copy

    from ..errors import AeroError

    i = np.arange(-int(half / step), int(half / step)) + 0.5
    k = k_c + step * i
    k = k[np.abs(k - k_c) > gap]
    ops = [operator]
    for tol in loose:
        o = copy.copy(operator)
        o.tol = tol
        ops.append(o)
    try:
        return k, rotor.aero_k2l_pairs(operator, np.full(k.size, wave), k)
    except AeroError:
        pass
    keep, vals = [], []
    for kk in k:
        for o in ops:
            try:
                vals.append(rotor.aero_k2l_pairs(o, [wave], [kk])[0])
                keep.append(kk)
                break
            except AeroError:
                continue
    return np.array(keep), np.array(vals)


def branch_reference(rotor, operator, fit, k_ref: float, wave: int, k_c: float, s_guess: complex,
                     half: float = 0.04, step: float = 1e-3, order: int = 5, patch=None,
                     eigs=None) -> dict:
    """The cut-off mode's root from the operator's branch-point expansion, stable or not.

    The operator is sampled on k_c ± ``half`` (:func:`operator_patch`), expanded about its
    branch point p_c = jk_c (:func:`~.fitfree.branch_expansion`: Q = A(z) + √z·B(z), the
    cut to the left of p_c), and M s² + K − cQ(s/V) = 0 solved with it
    (:func:`~.fitfree.branch_root`).  A stable root (behind the axis) is reached by crossing
    the axis on the root's side of k_c, where the expansion is Q's analytic continuation.

    Parameters
    ----------
    rotor : Rotor
    operator : AeroSource
        The operator the table was made from.
    fit : RotorFit
    k_ref : float
    wave : int
    k_c : float
        The wave's cut-off nearest the mode.
    s_guess : complex
        The state space's (or the g-method's) root.
    half, step : float
        The samples.
    order : int
        Of A and B.
    patch : (ndarray, ndarray), optional
        Samples already taken (:func:`operator_patch` with this ``half``).
    eigs : ndarray, optional
        The state space's roots at k_R, nondimensional (s/ω_R), to pick ``s_ss`` from;
        default every eigenvalue of ``rotor_statespace`` at k_R.

    Returns
    -------
    dict
        ``s_ref`` (the root), ``s_ss`` (the state space's eigenvalue nearest it),
        ``dQ`` = Q_fit − Q at p = s_ref/V, ``s_predicted`` = s_ref + c·dQ/D′(s_ref) (the
        state-space root that the fit's departure there explains, to first order),
        ``axis_error`` max |Q_fit − Q| at the samples, ``n_samples``.
    """
    from ..statespace import rotor_statespace

    r = rotor.with_flow(velocity=rotor.velocity * rotor.k_ref / k_ref)
    V, c = r.reduced_velocity, r.reduced_velocity ** 2 / r.mass_ratio
    M, K = r.mass_blocks()[0], r.stiffness_blocks(hysteretic=True)[0]
    kp, qp = operator_patch(operator, r, wave, k_c, half=half, step=step) if patch is None else patch
    coef = ff.branch_expansion(kp, qp[:, 0, 0], k_c, order, half)
    s_ref = ff.branch_root(coef, k_c, half, V, c, M, K, s_guess)
    ev = (np.linalg.eigvals(np.asarray(rotor_statespace(r, fit).A)) / r.omega_ref if eigs is None
          else np.asarray(eigs))
    s_ss = complex(ev[np.argmin(np.abs(ev - s_ref))])

    def q_loc(p):
        return ff.branch_series(coef, k_c, half, p)

    def q_fit(p):
        return fit.motion.evaluate(np.atleast_1d(p))[:, wave][:, r.dof_indices[0], 0]

    dQ = complex(q_fit(s_ref / V)[0] - q_loc(s_ref / V)[0])
    h = 1e-6 * abs(s_ref)
    dD = (2 * M[0, 0] * s_ref - c * (q_loc((s_ref + h) / V)[0] - q_loc((s_ref - h) / V)[0]) / (2 * h))
    return {"s_ref": s_ref, "s_ss": s_ss, "dQ": dQ, "s_predicted": s_ref + c * dQ / dD,
            "axis_error": float(np.max(np.abs(q_fit(1j * kp) - qp[:, 0, 0]))), "n_samples": int(kp.size)}


#: the branch references of a cut-off mode (verify's ``compressible_time_domain``,
#: docs/compressible.md): half-widths w of the operator's samples and orders of A, B
WIDTHS = (0.03, 0.04, 0.05)
ORDERS = (3, 5, 7)


def cutoff_mode_references(rotor, operator, source, fit, k_ref: float, wave: int, k_c: float,
                           s_guess: complex, eigs=None, widths: tuple[float, ...] = WIDTHS,
                           orders: tuple[int, ...] = ORDERS, step: float = 2e-3, rhp_half: float = 0.02,
                           rhp_step: float = 1e-3, dk: float = 2.5e-4) -> dict:
    """Every fit-free root of one cut-off mode: the branch expansions and, if unstable, (P).

    The operator is sampled once on k_c ± max(widths) every ``step`` (:func:`operator_patch`);
    for each w in ``widths`` and order in ``orders`` the samples within w of k_c give one
    root of M s² + K − cQ(s/V) = 0 by :func:`branch_reference`.  The spread of these roots is
    the reference's resolution.  Where their median root is unstable (Re s > 0) the root of
    the same equation in the right half plane, where the Poisson integral of the axis data
    is Q itself (:func:`~.fitfree.rhp_root`, the table with the operator sampled every
    ``rhp_step`` on k_c ± ``rhp_half`` spliced in, as :func:`cutoff_reference`'s
    ``s_exact``), is the exact one.  The operator's cost is its samples (on fan14 ~0.06-0.13 s
    CPU each); on fan14's four cut-off modes step 2e-3 instead of 1e-3 moves the median
    branch root by ≤ 1e-5 in ζ, but the right-half-plane root, whose axis data are linear
    between samples, by 3e-5: hence its own finer samples.

    Parameters
    ----------
    rotor : Rotor
    operator : AeroSource
        The operator the table was made from.
    source : AeroSource
        The table (the right-half-plane root's axis data away from k_c).
    fit : RotorFit
    k_ref : float
    wave : int
    k_c : float
        The wave's cut-off nearest the mode.
    s_guess : complex
        A frequency-domain root of the mode (the g-method's), nondimensional.
    eigs : ndarray, optional
        The state space's roots at k_R (nondimensional); see :func:`branch_reference`.
    widths : tuple of float
    orders : tuple of int
    step : float
        The operator's sampling for the branch expansions.
    rhp_half, rhp_step : float
        Its sampling for the right-half-plane root.
    dk : float
        The Poisson grid's spacing.

    Returns
    -------
    dict
        ``s_branch`` (n_w·n_o,) the roots (widths outer), ``s_median`` (the median of their
        Re and Im), ``s_rhp`` (None when the median is stable), ``s_ss`` (the state space's
        root nearest the median), ``s_predicted`` and ``dQ`` (branch_reference's, per root),
        ``axis_error`` (the fit against the samples, max over k_c ± max(widths)), ``n_samples``.
    """
    from ..statespace import rotor_statespace

    r = rotor.with_flow(velocity=rotor.velocity * rotor.k_ref / k_ref)
    kp, qp = operator_patch(operator, r, wave, k_c, half=max(widths), step=step)
    out = []
    for w in widths:
        sel = np.abs(kp - k_c) <= w + 1e-12
        for order in orders:
            out.append(branch_reference(rotor, operator, fit, k_ref, wave, k_c, s_guess, half=w, order=order,
                                        patch=(kp[sel], qp[sel]), eigs=eigs))
    s = np.array([o["s_ref"] for o in out])
    med = complex(np.median(s.real), np.median(s.imag))
    ev = (np.linalg.eigvals(np.asarray(rotor_statespace(r, fit).A)) / r.omega_ref if eigs is None
          else np.asarray(eigs))
    res = {"s_branch": s, "s_median": med, "s_rhp": None, "s_ss": complex(ev[np.argmin(np.abs(ev - med))]),
           "s_predicted": np.array([o["s_predicted"] for o in out]), "dQ": np.array([o["dQ"] for o in out]),
           "axis_error": max(o["axis_error"] for o in out), "n_samples": int(kp.size)}
    if med.real > 0:
        V, c = r.reduced_velocity, r.reduced_velocity ** 2 / r.mass_ratio
        M, K = r.mass_blocks()[0], r.stiffness_blocks(hysteretic=True)[0]
        t = ff.axis_grid(float(source.k_range()[1]), dk)
        patch = operator_patch(operator, r, wave, k_c, half=rhp_half, step=rhp_step)
        res["s_rhp"] = ff.rhp_root(ff.wave_axis_data(r, source, wave, t, patch=patch), t, V, c, M, K, med)
    return res
