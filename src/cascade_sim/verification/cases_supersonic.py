"""Verification case: the seed's fan on the supersonic operator itself, fitted on its own grid.

``models/supersonic/fan14_supersonic.toml`` (no table: the supersonic flat-plate cascade,
~0.1-0.6 s per reduced frequency) fitted by ``cs.fit(path, method="auto")`` on the
operator's default grid, refined at the acoustic cut-ons of its waves
(:func:`cascade_sim.fitrefine.refine_grid` with the operator's geometric offsets; complex poles
per wave, issue 22; the k = 0 value is the AAA
continuation across p = 0, :mod:`cascade_sim.rfa.continuation`, since the operator has no
steady solution at β = 0).  Every number is checked against the operator evaluated afresh,
never against the fit's own report:

* at the fit's own points (motion and gust grids): max over k and entries of
  |Q_fit − Q_op| / s_n,e, s the operator's max |Q| over the fit's points per wave and entry
  (:func:`cascade_sim.rfa.poles.wave_error_scale`), the tolerance measure of the fit;
* at k = 0 for β ≠ 0 (the operator's steady solution; β = 0, k = 0 is its unique-incidence
  point): the continuation the fit is anchored to;
* at held-out k the fit did not see: the midpoints of the motion grid (geometric means below
  k = 0.05), and k_c ± :data:`NEAR_CUT` of every acoustic cut-on k_c of every wave (closed
  form, :func:`cascade_sim.verification.compressible.cut_on_k`; distances not tied to the fit's
  refinement offsets), and the pairs farther than the uniform grid's spacing from every cut-on
  of their wave;
* the realised state space (``cs.rotor_statespace``): moment/torsion per travelling wave
  against πρU²b²·k²A_αα of the operator at some of the held-out k
  (:func:`cascade_sim.verification.cases_statespace.wave_response_errors`).
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from ..fitrefusals import evaluate_points
from .cases_statespace import compressible_available, wave_response_errors
from .registry import Outcome, Row, case

#: the fit's tolerance per wave (issue 22 item 5: ≤ 1 % of each wave's largest coefficient)
TOL = 0.01
#: held-out k closer than this to a fit point of either grid are not held out
SAME_K = 1e-6
#: about this many of the accepted held-out k (evenly strided) are also checked through the state space
N_STATE_SPACE = 30
#: held-out k at these distances on both sides of every acoustic cut-on of every wave (absolute,
#: not the fit's refinement offsets; the operator refuses ~2e-4 … 1.3e-3 from a cut-on, and those
#: refused are listed, not passed)
NEAR_CUT = (5e-4, 1.5e-3, 5e-3, 1.5e-2)


def operator_rows(rotor, source, k):
    """The operator's rows k²A(β_n, k) (gust at the leading edge), point by point where a whole
    call is refused, or per wave (:meth:`~cascade_sim.rotor.Rotor.aero_rows_masked`: the
    waves that passed at a k where another was refused).

    Parameters
    ----------
    rotor : Rotor
    source : AeroSource
        The operator.
    k : array_like (n_k,)

    Returns
    -------
    k_ok : ndarray (m,)
        The k the operator evaluated.
    rows : ndarray (m, N, R, d + 1)
        :meth:`~cascade_sim.rotor.Rotor.aero_rows` at ``k_ok``.
    refused : list of (float, str)
        The k it refused (:class:`~cascade_sim.errors.AeroError`: an image sum short of its
        tolerance near an acoustic cut-on) and the first line of its message (per wave: the k
        no wave passed at).
    valid : ndarray of bool (m, N)
        Per k and wave, whether the operator gave it (rows zero elsewhere).
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*acoustic resonance")
        got = rotor.aero_rows_masked(source, np.asarray(k, float), leading_edge_gust=True)
        if got is None:
            k_ok, rows, refused = evaluate_points(lambda kk: rotor.aero_rows(source, kk, leading_edge_gust=True), k)
            return k_ok, rows, refused, np.ones((k_ok.size, rotor.n_blades), bool)
    rows, valid = got
    k = np.asarray(k, float)
    any_ = valid.any(axis=1)
    return k[any_], rows[any_], [(float(x), "no wave passed") for x in k[~any_]], valid[any_]


def per_wave_error(fit_part, k, data, scale, valid=None):
    """|Q_fit(jk) − data| / scale, max over the entries: shape (n_k, N) (0 where not ``valid``).

    Parameters
    ----------
    fit_part : WaveFit
        The motion or gust fit (``evaluate(p)``, p = jk).
    k : ndarray (n_k,)
    data : ndarray (n_k, N, R, c)
        The operator's values.
    scale : ndarray (N, R, c)
        Per wave and entry, the operator's max |Q| over the fit's points.
    valid : ndarray of bool (n_k, N), optional
        The (k, wave) the operator gave (default all).

    Returns
    -------
    ndarray (n_k, N)
    """
    e = np.abs(fit_part.evaluate(1j * np.asarray(k)) - data) / scale[None]
    e = e.reshape(e.shape[0], e.shape[1], -1).max(axis=2)
    return e if valid is None else np.where(valid, e, 0.0)


def held_out_k(k_fit, others=()):
    """Midpoints of consecutive fit points (geometric means below k = 0.05, where the grid is
    logarithmic), less those within :data:`SAME_K` of any point of ``k_fit`` or ``others``.

    Parameters
    ----------
    k_fit : ndarray
        Increasing fit points.
    others : sequence of ndarray
        Further grids (the other part's points).

    Returns
    -------
    ndarray
    """
    k_fit = np.asarray(k_fit, float)
    a, b = k_fit[:-1], k_fit[1:]
    mid = np.where(b <= 0.05, np.sqrt(a * b), 0.5 * (a + b))
    allk = np.concatenate([k_fit, *[np.asarray(o, float) for o in others]])
    return mid[np.min(np.abs(mid[:, None] - allk[None, :]), axis=1) > SAME_K]


def near_cut_k(cuts, k_max, fit_k, distances=NEAR_CUT):
    """k_c ± d for every cut-on k_c of every wave and d in ``distances``, in (0, k_max], less
    those within :data:`SAME_K` of a fit point.

    Parameters
    ----------
    cuts : sequence of ndarray
        Per wave, its cut-on k.
    k_max : float
    fit_k : sequence of ndarray
        The fit's grids.
    distances : sequence of float

    Returns
    -------
    ndarray
        Sorted, unique.
    """
    kc = np.unique(np.concatenate([np.asarray(c, float) for c in cuts] + [np.zeros(0)]))
    d = np.asarray(distances, float)
    k = np.unique(np.concatenate([kc[:, None] - d[None, :], kc[:, None] + d[None, :]], axis=1).ravel())
    k = k[(k > 0) & (k <= k_max)]
    allk = np.concatenate([np.asarray(x, float) for x in fit_k])
    return k[np.min(np.abs(k[:, None] - allk[None, :]), axis=1) > SAME_K] if k.size else k


def _figure(ctx, k_fit, q_fit, k_held, q_held, fit_part, n, entry, cuts, dofs, rows=None):
    fig, ax, path = ctx.figure("fan14_supersonic_operator")
    kk = np.linspace(max(0.02, k_fit.min()), k_fit.max(), 1500)
    model = fit_part.evaluate(1j * kk)[:, n].reshape(kk.size, -1)[:, entry]
    ax.plot(kk, np.abs(model), "-", lw=1.2, label="the fit (complex poles)")
    ax.plot(k_fit, np.abs(q_fit[:, n].reshape(k_fit.size, -1)[:, entry]), "o", ms=4,
            label="operator at the fit's points")
    ax.plot(k_held, np.abs(q_held[:, n].reshape(k_held.size, -1)[:, entry]), "x", ms=6,
            label="operator at held-out k")
    for i, c in enumerate(cuts):
        ax.axvline(c, color="0.5", lw=0.8, ls=":", label="acoustic cut-on of the wave" if i == 0 else None)
    ax.set_xlabel("reduced frequency k = ωb/U")
    # row `entry` is the force named rows[entry] (a section blade's rows are lift and moment
    # whatever its DOFs, Blade.row_outputs; default: the force of DOF dofs[entry]); the column
    # drawn is the motion of the first DOF (q_held[..., 0:1])
    if rows is not None:
        force = rows[entry]
    else:
        force = {"bending": "lift", "torsion": "moment"}.get(dofs[entry], f"{dofs[entry]} force")
    ax.set_ylabel(f"|k²A|, {force} per {dofs[0]}, wave {n}")
    ax.set_title(f"fan14_supersonic (operator): wave {n}, the fit between its points")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return ctx.save(fig, path)


@case("fan14_supersonic_operator", "The seed's fan fitted on the supersonic operator itself",
      "compressible time domain",
      "models/supersonic/fan14_supersonic.toml (M = 1.317, the supersonic cascade operator, no table) "
      "with `fit --method auto` on the operator's own grid: the fit's motion and gust per travelling "
      "wave against the operator evaluated afresh at the fit's points, at k = 0 (β ≠ 0; the fit's "
      "k = 0 is the AAA continuation across p = 0) and at held-out k (the midpoints of the motion "
      "grid, refined at the cut-ons, and k_c ± " + ", ".join(f"{d:g}" for d in NEAR_CUT) + " of every "
      "cut-on k_c), and the realised state space's moment/torsion per wave against the operator at "
      f"about {N_STATE_SPACE} of the held-out k",
      "the supersonic flat-plate cascade operator (cascade_sim.aero.supersonic: Ackeret, Garrick & "
      "Rubinow limits, tests/test_supersonic.py; the shipped table of fan14.toml reproduces it to "
      "2.6e-13), its steady solution at k = 0; the acoustic cut-ons of the cascade in closed form "
      "(verification.compressible.cut_on_k)",
      "issue 22 item 5: ≤ 1 % of each wave's largest coefficient (per entry, the operator's max |Q| "
      "over the fit's points) over k ≤ k_max, at the fit's points and between them; a held-out "
      "point the operator refuses (image sum short of its tolerance, or a resonance, next to a cut-on) "
      "is listed, not passed", quick=False)
def fan14_supersonic_operator(ctx) -> Outcome:
    why = compressible_available()
    if why:
        return Outcome([], remarks=[f"not available in this build: {why}"], available=False)
    import cascade_sim as cs
    from cascade_sim.aero import make_source
    from cascade_sim.config import load_model
    from cascade_sim.rfa.poles import wave_error_scale
    from cascade_sim.rotor import FORCE_SIGN, Rotor
    from cascade_sim.transforms import interblade_phases

    from .compressible import cut_on_k
    from .paths import MODELS

    path = MODELS / "supersonic" / "fan14_supersonic.toml"
    c0 = time.process_time()
    fit = cs.fit(path, method="auto")
    fit_cpu = time.process_time() - c0
    rf = fit.rotor_fit
    model = load_model(path)
    rotor, op = Rotor.from_model(model), make_source(model)
    N, a = rotor.n_blades, model.aero
    parts = (("motion", rf.motion, rf.motion_grid.k_source, slice(0, 1)),
             ("gust", rf.gust, rf.gust_grid.k_source, slice(1, 2)))
    k_all = np.unique(np.concatenate([p[2] for p in parts]))
    k_ok, q_all, refused, v_all = operator_rows(rotor, op, k_all)
    rows, rem = [], []
    if refused:  # the fit evaluated these very points: a refusal now is a change of the operator
        rem.append(f"the operator now refuses {len(refused)} of the fit's own points: {refused[:4]}")
    scales, data = {}, {}
    for name, f, kf, cols in parts:
        sel = np.isin(k_ok, kf)
        data[name] = (k_ok[sel], q_all[sel][..., cols])
        scales[name] = wave_error_scale(data[name][1])
        e = per_wave_error(f, *data[name], scales[name], v_all[sel]).max(axis=0)
        n = int(np.argmax(e))
        n_pw = int((~v_all[sel]).sum())
        rows.append(Row(f"{name}: worst wave (n = {n}) at the fit's {sel.sum()} points"
                        + (f" (less {n_pw} (k, wave) the operator refuses)" if n_pw else "")
                        + ", max |Q_fit − Q_op| / "
                        f"max_k |Q_op|", float(e.max()), "the operator", float(e.max()), TOL,
                        "rel to the wave's max |Q| per entry",
                        note=f"the fit's own report: {f.wave_error.max():.4g}; {f.n_states} states/blade, "
                             f"poles per wave {int(f.poles_per_wave.min())}-{int(f.poles_per_wave.max())}"))
    # k = 0: the operator's steady solution for β ≠ 0 against the fit's anchored value
    beta = interblade_phases(N)[1:]
    steady = (op.k2l(beta, np.zeros(1)) * FORCE_SIGN[None, None, :, None])[:, 0][:, :, list(rotor.dof_indices) + [2]]
    for name, f, kf, cols in parts:
        e0 = np.abs(f.evaluate(np.zeros(1))[0][1:] - steady[..., cols]) / scales[name][1:]
        rows.append(Row(f"{name}: k = 0 (the continuation, not a fit point), worst of waves 1-{N - 1}",
                        float(e0.max()), "the operator's steady solution", float(e0.max()), TOL,
                        "rel to the wave's max |Q| per entry",
                        note="β = 0 has no steady solution (the unique-incidence point): not checked"))
    # held-out k: the midpoints of the motion grid and points at fixed distances from every cut-on
    cuts = cut_on_k(N, a.gap_chord, a.stagger, a.options["mach"], k_max=float(k_all.max()) + 0.5)
    km, kg = rf.motion_grid.k_source, rf.gust_grid.k_source
    h = float(rf.motion_grid.refine_step)      # the uniform grid's spacing (the refinement's h)
    k_mid = held_out_k(km, [kg])
    k_mid = k_mid[k_mid <= rf.k_max]
    k_near = near_cut_k([c[c <= rf.k_max] for c in cuts], rf.k_max, [km, kg, k_mid])
    k_held, q_held, refused, v_held = operator_rows(rotor, op, np.union1d(k_mid, k_near))
    is_near = np.isin(k_held, k_near)
    dist = np.stack([np.min(np.abs(np.asarray(cuts[n])[None, :] - k_held[:, None]), axis=1, initial=np.inf)
                     for n in range(N)], axis=1)            # (n_held, N): each wave's nearest cut-on
    near = dist < h                                 # a cut-on of the wave within one uniform spacing
    fig_args = None
    for name, f, kf, cols in parts:
        e = per_wave_error(f, k_held, q_held[..., cols], scales[name], v_held)  # (n_k, N)
        for label, sel in (("the motion grid's midpoints", ~is_near),
                           (f"k_c ± {', '.join(f'{d:g}' for d in NEAR_CUT)} of every cut-on k_c", is_near)):
            es = np.where(sel[:, None], e, -np.inf)
            i, n = np.unravel_index(int(np.argmax(es)), es.shape)
            rows.append(Row(f"{name}: worst wave (n = {n}) at {int(sel.sum())} held-out k ({label}) in "
                            f"[{k_held[sel].min():.3g}, {k_held[sel].max():.3g}]", float(es.max()), "the operator",
                            float(es.max()), TOL, "rel to the wave's max |Q| per entry",
                            note=f"at k = {k_held[i]:.5g}, {dist[i, n]:.3g} from the wave's cut-on; "
                                 f"{int((es > TOL).sum())} of {int(sel.sum()) * N} (k, wave) pairs over tol"))
        away = float(e[~near].max())
        ia = np.unravel_index(int(np.argmax(np.where(near, -np.inf, e))), e.shape)
        rows.append(Row(f"{name}: held-out (k, wave) pairs farther than the uniform grid's spacing ({h:.4g}) "
                        f"from every cut-on of the wave ({int((~near).sum())} of {e.size})", away, "the operator",
                        away, TOL, "rel to the wave's max |Q| per entry",
                        note=f"worst at k = {k_held[ia[0]]:.4g}, wave {ia[1]}"))
        miss = np.argwhere(e > TOL)
        if len(miss):
            d = dist[miss[:, 0], miss[:, 1]]
            rem.append(f"{name}: the fit misses tol between its points at {len(miss)} (k, wave) pairs, "
                       f"{int(near[miss[:, 0], miss[:, 1]].sum())} of them within {h:.4g} of an acoustic cut-on "
                       f"of the wave ({d.min():.3g}-{d.max():.3g} from it): "
                       + ", ".join(f"k {k_held[p]:.5g} wave {w} {e[p, w]:.3g}" for p, w in miss[:12])
                       + (" ..." if len(miss) > 12 else ""))
        if name == "motion":
            i, n = np.unravel_index(int(np.argmax(e)), e.shape)
            fig_args = (n, int(np.argmax(np.abs(f.evaluate(1j * k_held[i:i + 1])[0, n] - q_held[i, n][..., cols])
                                 / scales[name][n])))
    grid_note = (f"the fit's grids: {km.size} motion and {kg.size} gust points, {rf.motion_grid.refined} and "
                 f"{rf.gust_grid.refined} of them at the cut-ons (fitdata.refine_grid), "
                 f"{len(rf.motion_grid.dropped)} and {len(rf.gust_grid.dropped)} refused by the operator, and "
                 f"{len(rf.motion_grid.wave_dropped)} and {len(rf.gust_grid.wave_dropped)} (wave, k) refused at "
                 "points kept for the other waves (per-wave data)")
    rem.append(grid_note)
    if refused:
        rem.append(f"held-out k the operator refuses ({len(refused)}, not counted): "
                   + ", ".join(f"{kk:.5g}" for kk, _ in refused[:20]) + (" ..." if len(refused) > 20 else "")
                   + " (the image sum short of its tolerance or an acoustic resonance; each within "
                   f"{max(np.min(np.abs(np.concatenate(cuts) - kk)) for kk, _ in refused):.3g} of a cut-on)")
    # the state space (what the time domain runs) at about N_STATE_SPACE of the held-out k
    k_whole = k_held[v_held.all(axis=1)]            # the reference (aero_k2l) needs every wave
    stride = max(1, k_whole.size // N_STATE_SPACE)
    ks = k_whole[::stride]
    err_ss, _, ratio, ref = wave_response_errors(path, fit, k=ks)
    U, b, rho = rotor.velocity, rotor.semi_chord, rotor.density
    ia = list(rotor.dof_indices)[0]
    s_mom = np.pi * rho * U ** 2 * b ** 2 * np.abs(data["motion"][1][:, :, ia, 0]).max(axis=0)   # (N,)
    e_ss = np.abs(ratio - ref) / s_mom[None]                                   # (n_k, N)
    fit_mom = np.pi * rho * U ** 2 * b ** 2 * rf.motion.evaluate(1j * ks)[:, :, ia, 0]
    realised = float(np.max(np.abs(ratio - fit_mom) / s_mom[None]))
    near_ss = near[v_held.all(axis=1)][::stride]
    for label, mask in (("all", np.ones_like(near_ss)), ("away from the cut-ons (as above)", ~near_ss)):
        e = np.where(mask, e_ss, -np.inf)
        i, n = np.unravel_index(int(np.argmax(e)), e.shape)
        rows.append(Row(f"state space, moment/torsion |M/α − πρU²b²k²A_αα| / max_k |πρU²b²k²A_αα| at k = "
                        f"{ks.size} of the held-out k ({ks.min():.3g} … {ks.max():.3g}), {label} ({int(mask.sum())} (k, wave) pairs): "
                        f"worst wave n = {n}", float(e.max()), "the operator", float(e.max()), TOL,
                        "rel to the wave's max |Q_αα|",
                        note=f"at k = {ks[i]:.3g}; the state space against the fit it realises: {realised:.1e}; "
                             f"{rf.n_lag_states} lag states/blade"))
    rem.append(f"cost: the fit {fit_cpu:.1f} s CPU (~0.1 s from the fit cache); the rest is the operator at "
               f"{k_all.size} fit points, {k_mid.size + k_near.size} held-out k and {ks.size} state-space k")
    figs = [_figure(ctx, *data["motion"], k_held, q_held[..., 0:1], rf.motion, fig_args[0], fig_args[1],
                    cuts[fig_args[0]][cuts[fig_args[0]] <= k_held.max()], tuple(rotor.dofs),
                    tuple(name for name, _ in rotor.blade.row_outputs))]
    return Outcome(rows, figs, rem)
