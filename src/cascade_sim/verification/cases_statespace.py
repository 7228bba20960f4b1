"""Verification cases: the state-space rotor against the data it was fitted to, and against p-k.

Both checks go through the model the time domain runs (``cs.rotor_statespace``), never
through the fit's own error report:

* per travelling wave β_n, the transfer function of the state space from a travelling-wave
  moment to the aerodynamic moment and to the torsion, M(jω)/α(jω), against
  πρU²b²·Q_αα(β_n, k) of the aerodynamic source (operator or table), k = ωb/U;
* the eigenvalues of the state space (``cs.flutter(..., "statespace")``) against p-k
  (``cs.flutter(..., "pk")``), mode by mode, for the incompressible fan (lightly damped);
  for the compressible fan (issue 22's fits, :func:`compressible_time_domain`) against the
  second-order g-method (:mod:`cascade_sim.verification.compressible`).
"""

from __future__ import annotations

import numpy as np

from ..errors import AnalysisError
from .registry import Outcome, Row, case, compare


def wave_response_errors(model_path, fit=None, k=None, k_max: float = 1.5):
    """Per-wave error of the state space's moment/torsion transfer function against the source.

    Parameters
    ----------
    model_path : path-like
        A torsion-only rotor model.
    fit : RotorFit or Result, optional
        The fit to realise (default: :func:`cascade_sim.api.fit`'s default).
    k : array_like, optional
        Reduced frequencies; default: for a table its own k points in [0.02, k_max] (between
        them a table is a spline, not the data: near acoustic cut-offs the two differ), for an
        operator 30 points from 0.05 to ``k_max``.
    k_max : float

    Returns
    -------
    errors : ndarray (N,)
        max over k of |M/α − πρU²b²Q_αα(β_n, k)| / max over k of |πρU²b²Q_αα(β_n, k)|.
    k : ndarray
    ratio, ref : ndarray (n_k, N)
        The state space's M/α and the source's πρU²b²Q_αα.
    """
    import cascade_sim as cs
    from cascade_sim.aero import make_source
    from cascade_sim.config import load_model
    from cascade_sim.rotor import Rotor

    model = load_model(model_path)
    r, src = Rotor.from_model(model), make_source(model)
    if tuple(r.dofs) != ("torsion",):
        raise AnalysisError(f"{model_path}: the wave check is written for a torsion-only blade, got {r.dofs}")
    sys = cs.rotor_statespace(model, fit)
    n, U, b, rho = r.n_blades, r.velocity, r.semi_chord, r.density
    if k is None:
        from cascade_sim.aero.table import AeroTable

        if isinstance(src, AeroTable):
            knots = np.asarray(src.k, dtype=float)
            k = knots[(knots >= 0.02) & (knots <= k_max)]
        else:
            k = np.linspace(0.05, k_max, 30)
    k = np.asarray(k, dtype=float)
    ia = [sys.input_labels.index(f"force_alpha[{i}]") for i in range(n)]
    oa = sys.output_labels.index("blade_alpha[0]")
    om = sys.output_labels.index("moment[0]")
    G = np.array([np.asarray(sys(1j * kk * U / b))[:, ia] for kk in k])    # (n_k, n_y, N)
    waves = np.exp(2j * np.pi * np.outer(np.arange(n), np.arange(n)) / n)   # column n: e^{jβ_n i}
    Y = G @ waves                                                           # (n_k, n_y, N)
    ratio = Y[:, om, :] / Y[:, oa, :]
    motion, _ = r.aero_k2l(src, k)
    ref = np.pi * rho * U ** 2 * b ** 2 * motion[:, :, 0, 0]
    errors = np.abs(ratio - ref).max(axis=0) / np.abs(ref).max(axis=0)
    return errors, k, ratio, ref


def modes_against_pk(model_path, fit_options=None):
    """The state space's modes against p-k's at the model's velocity, paired by nearest s.

    Returns
    -------
    dzeta, dfreq : ndarray
        |ζ_ss − ζ_pk| and |f_ss/f_pk − 1| per mode; ``zeta_pk`` the p-k damping ratios.
    """
    import cascade_sim as cs
    from scipy.optimize import linear_sum_assignment

    pk = cs.flutter(model_path, "pk").data["modes"]
    ss = cs.flutter(model_path, "statespace", fit_options=fit_options).data["modes"]
    a = np.array([complex(*m["s"]) for m in pk])
    c = np.array([complex(*m["s"]) for m in ss])
    i, j = linear_sum_assignment(np.abs(a[:, None] - c[None, :]))
    z_pk = np.array([m["damping_ratio"] for m in pk])[i]
    z_ss = np.array([m["damping_ratio"] for m in ss])[j]
    f_pk = np.array([m["frequency_hz"] for m in pk])[i]
    f_ss = np.array([m["frequency_hz"] for m in ss])[j]
    return np.abs(z_ss - z_pk), np.abs(f_ss / f_pk - 1), z_pk


def _wave_figure(ctx, name, title, k, ratio, ref, errors):
    fig, ax, path = ctx.figure(name)
    worst = int(np.argmax(errors))
    for n in sorted({0, worst, ratio.shape[1] // 2}):
        line, = ax.plot(k, ref[:, n].imag / np.abs(ref).max(), "-", lw=2.5, alpha=0.35)
        ax.plot(k, ratio[:, n].imag / np.abs(ref).max(), "--", color=line.get_color(),
                label=f"wave n = {n}: state space (dashed), source (solid)")
    ax.set_xlabel("reduced frequency k = ωb/U")
    ax.set_ylabel("Im of moment/torsion, scaled")
    ax.set_title(title)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return ctx.save(fig, path)


@case("statespace_vs_data", "The state-space rotor against its aerodynamic data", "time domain and FMU",
      "models/fan14_incompressible.toml (14 blades, torsion, flat-plate cascade), its 4-lag roger-opt "
      "fit realised by cs.rotor_statespace: the moment/torsion transfer function of every travelling "
      "wave against πρU²b²Q_αα(β, k) of the cascade operator for k = 0.05 … 1.5; and its 14 "
      "eigenvalues against p-k at the model's velocity",
      "the flat-plate cascade operator (cascade_sim.aero.flatplate, itself checked against "
      "Theodorsen/Sears and Weinig) and the p-k solution (`cs.flutter`, method pk) of the same rotor",
      "wave response: 1 % of each wave's largest coefficient (issue 22's fit accuracy; measured "
      "4e-5 on this fan); modes: |Δζ| ≤ 5e-4 + 0.2|ζ| and |Δf|/f ≤ 1e-3 (issue 4's state-space "
      "against p-k tolerance: the fit's error moves the roots off the exact-k ones)")
def statespace_vs_data(ctx) -> Outcome:
    import cascade_sim as cs

    from .paths import MODELS

    path = MODELS / "fan14_incompressible.toml"
    errors, k, ratio, ref = wave_response_errors(path, cs.fit(path))
    dz, df, z = modes_against_pk(path)
    rows = [Row("worst wave: max |M/α − πρU²b²Q_αα| / max |πρU²b²Q_αα|", float(errors.max()),
                "the cascade operator", float(errors.max()), 0.01, "rel to the wave's max |Q|"),
            Row("modes: max |Δζ| / (5e-4 + 0.2|ζ_pk|) (14 modes)", float(np.max(dz / (5e-4 + 0.2 * np.abs(z)))),
                "p-k", float(np.max(dz / (5e-4 + 0.2 * np.abs(z)))), 1.0, "|ζ_ss − ζ_pk| / (5e-4 + 0.2|ζ_pk|)",
                note=f"max |Δζ| = {dz.max():.2e}, |ζ_pk| up to {np.abs(z).max():.3f}"),
            compare("modes: max |f_ss/f_pk − 1| (14 modes)", float(df.max()), 0.0, 1e-3, "abs")]
    fig = _wave_figure(ctx, "statespace_vs_data", "fan14_incompressible: state space against the cascade",
                       k, ratio, ref, errors)
    return Outcome(rows, [fig])


def compressible_available() -> str | None:
    """None when this build has the compressible time-domain fits (issue 22: the complex-pole
    family, ``fit --method auto``), else the reason it has not."""
    try:
        from ..statespace_poles import AUTO_METHODS
    except ImportError as exc:  # an older build without the complex-pole family
        return f"`cascade-sim fit --method auto` (the complex-pole fits of issue 22) is not in this build ({exc})"
    if "auto" not in AUTO_METHODS:
        return "`cascade-sim fit --method auto` is not in this build"
    return None


@case("compressible_time_domain", "Compressible rotors in the time domain (the seed's fan)",
      "compressible time domain",
      "models/fan14.toml (M = 1.317, the supersonic cascade's table) with `fit --method auto`: the "
      "moment/torsion transfer function of every travelling wave of cs.rotor_statespace against the "
      "table at its own k points (the fit error per wave, through the state space; between the "
      "points the table is a spline), and the state space's 14 modes at k_R 0.3, the model's 0.495, "
      "0.7 and 1.2: the 13 clear of an acoustic cut-off against the second-order g-method on the "
      "table (p-k neglects the aerodynamic damping term, an O(ζ) error larger than the fit's on "
      "these damped roots), the one at a cut-off (|g| > 0.2 d) against its fit-free root from the "
      "operator the table was made from",
      "the shipped table models/tables/fan14_supersonic.csv (checked against the operator it was "
      "generated from, tests/test_supersonic_fan.py); the g-method (Chen, AIAA J. 38(9), 2000, to "
      "second order; stability/gmethod.py, checked against Theodorsen's exact roots at complex "
      "reduced frequency, tests/test_gmethod.py) on that table; the acoustic cut-offs of "
      "models/supersonic/fan14_supersonic.toml's cascade in closed form; for the cut-off mode, the "
      "root of M s² + K − cQ(s/V) with that OPERATOR expanded about its branch point p_c = jk_c, "
      "Q = A(z) + √z·B(z) (verification/cutoff.py branch_reference: operator samples every 2e-3 "
      "on k_c ± w, w 0.03/0.04/0.05 × orders 3/5/7 of A, B: 9 roots, their median the reference, "
      "their spread its resolution) and, where that root is unstable, the exact right-half-plane "
      "root (fitfree.rhp_root: the Poisson integral of the table with the operator spliced in "
      "every 1e-3 on k_c ± 0.02, cutoff_reference's s_exact); the machinery checked in "
      "tests/test_cutoff_reference.py against Theodorsen's C at complex p (Hankel functions) and a "
      "rational wave model's exact roots and impulse response",
      "issue 22's acceptance numbers: ≤ 1 % of each wave's largest coefficient; |Δζ| ≤ 2e-4 and "
      "|Δf|/f ≤ 1e-3 for every mode: against the g-method for the modes whose decay rate "
      "|g| = |Re p| is at most 0.2 × their distance to the wave's nearest cut-off (the g-method's "
      "series converges only within that distance), against the operator's fit-free root for the "
      "mode nearer (k_R 0.495's wave 9 meets it since the fit's cut-off floor, docs/compressible.md; "
      "4.2e-4 before)",
      quick=False)  # fitting fan14 ~10 s, the operator's samples ~20 s: full report only
def compressible_time_domain(ctx) -> Outcome:
    why = compressible_available()
    if why:
        return Outcome([], remarks=[f"not available in this build: {why}"], available=False)
    import cascade_sim as cs
    from cascade_sim.aero import make_source
    from cascade_sim.config import load_model
    from cascade_sim.rotor import Rotor

    from .compressible import CUT_ON_RATIO, cut_on_k, statespace_against_g
    from .paths import MODELS

    path = MODELS / "fan14.toml"
    fit = cs.fit(path, method="auto")
    kmax = min(1.5, float(fit.data.get("valid_k_max") or 1.5))
    errors, k, ratio, ref = wave_response_errors(path, fit, k_max=kmax)
    rows = [Row(f"worst wave (n = {int(np.argmax(errors))}): max |M/α − πρU²b²Q_αα| / max |πρU²b²Q_αα|, "
                f"k ≤ {kmax:g}", float(errors.max()), "the table", float(errors.max()), 0.01,
                "rel to the wave's max |Q|")]
    model = load_model(path)
    rotor, src = Rotor.from_model(model), make_source(model)
    sup = load_model(MODELS / "supersonic" / "fan14_supersonic.toml")   # the operator the table was made from
    a, op = sup.aero, make_source(sup)
    cuts = cut_on_k(rotor.n_blades, a.gap_chord, a.stagger, a.options["mach"])
    rem = []
    for c in statespace_against_g(rotor, src, fit.rotor_fit, (0.3, rotor.k_ref, 0.7, 1.2), cuts):
        ok = ~c["near"]
        kr = f"k_R {c['k_ref']:.3g}"
        rows += [compare(f"{kr}: max |ζ_ss − ζ_g| ({ok.sum()} modes with |g| ≤ {CUT_ON_RATIO:g}·d)",
                         float(c["dzeta"][ok].max()), 0.0, 2e-4, "abs",
                         note=f"the same modes against p-k: {c['dzeta_pk'][ok].max():.2e} (all {ok.size}: ζ "
                              f"{c['zeta'].min():.3f} … {c['zeta'].max():.3f})"),
                 compare(f"{kr}: max |f_ss/f_g − 1| ({ok.sum()} modes)", float(c["dfreq"][ok].max()), 0.0, 1e-3, "abs",
                         note=f"the same modes against p-k: {c['dfreq_pk'][ok].max():.2e}")]
        for j in np.flatnonzero(~ok):
            rows += _cutoff_rows(rotor, op, src, fit.rotor_fit, c, j, cuts)
            rem.append(f"{kr}, wave {int(c['wave'][j])}: at the acoustic cut-off (a branch point on the axis), the "
                       f"root's decay rate |g| = {abs(c['g'][j]):.2e} is {abs(c['g'][j]) / c['distance'][j]:.2g} × "
                       f"its distance {c['distance'][j]:.2e}: the g-method does not converge there and is no "
                       f"reference; state space against the g-method |Δζ| {c['dzeta'][j]:.2e}, |Δf|/f "
                       f"{c['dfreq'][j]:.2e}, against p-k {c['dzeta_pk'][j]:.2e}, {c['dfreq_pk'][j]:.2e}")
    rem.append("the wake steady state against `response` and the FMU are in issue 22's tests, not in this report")
    fig = _wave_figure(ctx, "compressible_time_domain", "fan14 (M = 1.317): state space against the table",
                       k, ratio, ref, errors)
    return Outcome(rows, [fig], rem)


def _cutoff_rows(rotor, operator, source, fit, c: dict, j: int, cuts) -> list[Row]:
    """Rows of the cut-off mode j of :func:`~.compressible.statespace_against_g`'s entry ``c``:
    the state space's ζ and f against the fit-free root (:func:`.cutoff.cutoff_mode_references`:
    the right-half-plane root where the mode is unstable, else the median branch root)."""
    from .cutoff import ORDERS, WIDTHS, cutoff_mode_references, zeta

    kr, n, s_g = c["k_ref"], int(c["wave"][j]), complex(c["s"][j])
    V = rotor.with_flow(velocity=rotor.velocity * rotor.k_ref / kr).reduced_velocity
    k_c = float(cuts[n][np.argmin(np.abs(cuts[n] - s_g.imag / V))])
    ref = cutoff_mode_references(rotor, operator, source, fit, kr, n, k_c, s_g, eigs=c["s_ss"])
    s_ss, s_b = ref["s_ss"], ref["s_branch"]
    exact = ref["s_rhp"] is not None
    s_ref = ref["s_rhp"] if exact else ref["s_median"]
    what = ("its exact right-half-plane root (the table, the operator every 1e-3 on k_c ± 0.02)" if exact else
            f"the median of {s_b.size} branch-point roots of the operator")
    dz_b = np.abs(zeta(s_ss) - zeta(s_b))
    spread = (f"the {s_b.size} branch roots (w {'/'.join(f'{w:g}' for w in WIDTHS)} × orders "
              f"{'/'.join(map(str, ORDERS))}, {ref['n_samples']} operator samples): ζ {zeta(s_b).min():.5f} … "
              f"{zeta(s_b).max():.5f}, |Δζ| median {np.median(dz_b):.2e}, max {dz_b.max():.2e}")
    if exact:
        spread += f"; branch median − exact root {abs(ref['s_median'] - s_ref):.1e} in s"
    head = f"k_R {kr:.3g}, cut-off mode (wave {n}, k_c {k_c:.4f})"
    return [compare(f"{head}: |ζ_ss − ζ_ref|, ref = {what}", float(zeta(s_ss)), float(zeta(s_ref)), 2e-4, "abs",
                    note=spread),
            compare(f"{head}: |f_ss/f_ref − 1|", float(s_ss.imag), float(s_ref.imag), 1e-3, "rel",
                    note=f"|Δf|/f over the branch roots ≤ {np.max(np.abs(s_ss.imag / s_b.imag - 1)):.2e}")]
