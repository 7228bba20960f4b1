"""The cut-on refinement of an operator's fit grid (fitdata.refine_grid / refinement_offsets),
on a closed form with known square-root branch points (issue 22 item 5: the fit within 1 % per
wave over k ≤ k_max, between its points too).

The closed form models a cascade's response at an acoustic cut-on: the upstream mode's
wavenumber γ ∝ √(k_c² − k²) (real below k_c, imaginary above: the mode cut off, then
propagating), and the blade's force resonates through it,

    Q_n(p) = 1 + 0.2 p + c / (ε + s_n(p)),   s_n(p) = √(p/k_c + j) √(p/k_c − j)   (p = jk),

s = √(1 − (k/k_c)²) on the axis below k_c, j√((k/k_c)² − 1) above, each factor's principal
branch cut in Re p < 0, so Re s > 0 for Re p > 0 and Q_n is analytic there (causal, stable)
with real coefficients (the realness condition of the wave pair n, N − n holds with
Q_{N−n} = Q_n).  With ε = 0.3, c = 0.3 the coefficient turns by ~20 % of its largest value
within 1e-3 of k_c, as the supersonic cascade of models/supersonic/fan14_supersonic.toml does
(models/tables/make_fan14_supersonic.py: "a third of their largest value within 1e-3").
Reference: the closed form itself, evaluated at k the fit did not see.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cascade_sim import fitdata
from cascade_sim.errors import AeroError, FitError
from cascade_sim.rfa import poles as rp

EPS, AMP = 0.3, 0.3
K_MAX = 2.0
N_WAVES = 4
#: the cut-ons per wave (wave 3 is wave 1's partner: the same function)
CUT_ONS = {0: (0.7,), 1: (0.3, 1.3), 2: (0.95, 1.6), 3: (0.3, 1.3)}
#: issue 22 item 5: 1 % of each wave's largest |Q| (the tolerance the order is chosen to)
TOL = 0.01


class SqrtCascade:
    """A source with the closed form above (an operator: every k ≥ 0, ``branch_points``)."""

    grid_refinement = "geometric"

    def k_range(self):
        return 0.0, math.inf

    def branch_points(self, beta, k_max):
        n = np.rint(np.asarray(beta) * N_WAVES / (2 * np.pi)).astype(int) % N_WAVES
        return [np.array([c for c in CUT_ONS[i] if c <= k_max]) for i in n]

    @staticmethod
    def wave(n, p):
        p = np.asarray(p, complex)
        q = 1.0 + 0.2 * p
        for kc in CUT_ONS[n]:
            s = np.sqrt(p / kc + 1j) * np.sqrt(p / kc - 1j)
            q = q + AMP / (EPS + s)
        return q

    def data(self, k):
        """(n_k, N, 1, 1) at p = jk."""
        return np.stack([self.wave(n, 1j * np.asarray(k)) for n in range(N_WAVES)], axis=1)[:, :, None, None]


def _held_out(grid_k, src, offsets, h):
    """k the fit did not see: the midpoints of its grid, and at every cut-on k_c ± the geometric
    mean of consecutive offsets and ± half the smallest (inside the innermost pair)."""
    k = np.asarray(grid_k)
    mid = 0.5 * (k[1:] + k[:-1])
    d = np.asarray(offsets) * h
    dn = np.concatenate([np.sqrt(d[:-1] * d[1:]), [0.5 * d[-1]]])
    kc = np.unique(np.concatenate([np.asarray(c) for c in CUT_ONS.values()]))
    near = np.concatenate([c + sg * dn for c in kc for sg in (-1.0, 1.0)])
    held = np.concatenate([mid, near])
    held = held[(held > 0) & (held < K_MAX)]
    return held[np.min(np.abs(held[:, None] - k[None, :]), axis=1) > 1e-9]


def _fit_and_error(grid):
    src = SqrtCascade()
    q = src.data(grid.k)
    fit = rp.fit_waves(grid.k, q, A0=q[0], tol=TOL)
    return fit, src


def test_the_refinement_offsets_are_halving_and_read_from_the_source():
    # the geometric offsets: d_j = 0.4 h / 2^j (the halving is what grades the points towards a
    # square root: each interval is a fixed fraction of its distance from k_c)
    off = fitdata.geometric_offsets()
    assert off[0] == fitdata.GEOMETRIC_TOP and len(off) == fitdata.GEOMETRIC_COUNT
    np.testing.assert_allclose(np.array(off[1:]) / np.array(off[:-1]), fitdata.GEOMETRIC_RATIO, rtol=1e-15)
    assert fitdata.refinement_offsets(SqrtCascade()) == off

    class Strip(SqrtCascade):
        grid_refinement = "strip"

    class Plain:                     # no branch points: nothing to refine
        grid_refinement = "geometric"

    class Odd(SqrtCascade):
        grid_refinement = "everywhere"

    assert fitdata.refinement_offsets(Strip()) == fitdata.REFINE_OFFSETS
    assert fitdata.refinement_offsets(Plain()) is None
    with pytest.raises(FitError, match="grid_refinement"):
        fitdata.refinement_offsets(Odd())
    with pytest.raises(FitError):
        fitdata.geometric_offsets(ratio=1.0)


def test_refined_grid_has_the_offsets_at_every_cut_on_of_every_wave():
    # identity: every k_c ± d·h (d the offsets, h = k_max/40) is a grid point, for each wave's
    # cut-ons; the base grid is kept
    src = SqrtCascade()
    beta = 2 * np.pi * np.arange(N_WAVES) / N_WAVES
    g = fitdata.fit_grid(src, K_MAX, n=41, beta=beta)
    base = fitdata.fit_grid(src, K_MAX, n=41)
    h = K_MAX / 40
    assert np.all(np.isin(base.k, g.k)) and g.refined == g.k.size - base.k.size > 0
    for kcs in CUT_ONS.values():
        for kc in kcs:
            for d in fitdata.geometric_offsets():
                for sg in (-1, 1):
                    assert np.min(np.abs(g.k - (kc + sg * d * h))) < 1e-12 or \
                        np.min(np.abs(base.k - (kc + sg * d * h))) < fitdata.REFINE_MIN_GAP * h


def test_fit_on_the_refined_grid_meets_tol_between_its_points_and_the_uniform_grid_does_not():
    """The fit on the refined grid within 1 % per wave of the closed form at k it did not see,
    the midpoints and next to the cut-ons (207 k; measured 0.62 % / 0.86 % / 0.56 % / 0.84 %
    per wave, 128 points, 10-17 poles, the order aimed at rp.AIM × tol = 0.9 % at its points);
    on the uniform grid (48 points) the same fit meets its tolerance at its points and misses
    it between them by far (measured 7.3-13.5 % per wave, worst at k 0.307 next to the cut-on
    0.3: what the refinement is for, and the proof that this test can fail)."""
    src = SqrtCascade()
    beta = 2 * np.pi * np.arange(N_WAVES) / N_WAVES
    h = K_MAX / 40
    offsets = fitdata.geometric_offsets()
    out = {}
    for name, b in (("uniform", None), ("refined", beta)):
        g = fitdata.fit_grid(src, K_MAX, n=41, beta=b)
        fit, _ = _fit_and_error(g)
        assert fit.wave_error.max() <= TOL                       # at its own points, both
        kh = _held_out(g.k, src, offsets, h)
        scale = rp.wave_error_scale(fit.data)
        err = np.abs(fit.evaluate(1j * kh) - src.data(kh)) / scale[None]
        out[name] = err.reshape(kh.size, N_WAVES).max(axis=0)
    assert out["refined"].max() <= TOL, out
    assert out["uniform"].max() > 5 * TOL, out


def test_refused_refinement_points_are_dropped_one_by_one_and_do_not_count_against_the_base():
    """An operator refuses points graded into its singularities (the supersonic cascade within
    ~3e-4 ... 1.3e-3 of a cut-on: image sum short of its tol).  Identity checks on a source that
    refuses the refinement points nearest each cut-on: the kept data are the source's own at
    the kept k, the refused k are listed in ``dropped``, each refinement point is asked alone
    (a refusal costs that point), side by side from the outermost inwards, and the points
    inside the first refused one are not asked (listed too); the edge of the refusal is then
    sought by BISECT_STEPS bisections between the refused point and the accepted one outside it
    (here both accepted: at 1.5 d and 1.25 d, d the refused point's distance from k_c, the next
    offset out being 2 d); refused refinement points do not count against the
    quarter-of-the-base limit (here they are 40 % of the refinement) while refused base points do."""
    src = SqrtCascade()
    beta = 2 * np.pi * np.arange(N_WAVES) / N_WAVES
    g = fitdata.fit_grid(src, K_MAX, n=41, beta=beta)
    h = K_MAX / 40
    kc = np.unique(np.concatenate([np.asarray(c) for c in CUT_ONS.values()]))
    d_in = fitdata.geometric_offsets()[-3] * h * 1.01          # the 3 innermost offsets per side
    bad = {float(x) for x in g.refinement if np.min(np.abs(x - kc)) < d_in}
    assert 0.3 * len(g.refinement) < len(bad) < 0.5 * len(g.refinement)
    calls, asked = [], []

    def evaluate(k):
        calls.append(np.size(k))
        asked.extend(np.atleast_1d(k).tolist())
        hit = [x for x in np.atleast_1d(k) if float(x) in bad]
        if hit:
            raise AeroError(f"refused at k = {hit[0]}: near a cut-on")
        return src.data(k)

    g2, q = fitdata.evaluate_on_grid(evaluate, g)
    sides = len(bad) // 3
    assert fitdata.BISECT_STEPS == 2
    added = np.setdiff1d(g2.k, g.k)                             # the bisection points
    assert set(g2.dropped) == bad and g2.k.size == g.k.size - len(bad) + 2 * sides == g.k.size - len(bad) + added.size
    assert set(added.tolist()) <= set(g2.refinement)
    d3 = fitdata.geometric_offsets()[-3] * h
    dist = np.sort(np.min(np.abs(added[:, None] - kc[None, :]), axis=1))
    np.testing.assert_allclose(dist, np.repeat([1.25 * d3, 1.5 * d3], sides), rtol=1e-9)
    np.testing.assert_array_equal(q, src.data(g2.k_source))
    # one by one, outermost first: of the 3 refused per side only the outermost is asked
    inner = {x for x in bad if np.min(np.abs(x - kc)) < fitdata.geometric_offsets()[-2] * h * 1.01}
    assert len(inner) == 2 * len(bad) // 3
    assert sum(c == 1 for c in calls) == len(g.refinement) - len(inner) + 2 * sides
    assert not inner & set(asked) and set(g.refinement) - inner <= set(asked)
    assert max(calls) == g.k.size - len(g.refinement)           # the base grid in one call
    # base points refused beyond a quarter of the base grid: FitError
    base = [float(x) for x in g.k if float(x) not in set(g.refinement)]
    bad |= set(base[: len(base) // 3])
    with pytest.raises(FitError, match="base points"):
        fitdata.evaluate_on_grid(evaluate, g)


def test_a_refused_base_point_is_bracketed_by_bisection_towards_its_accepted_neighbours():
    """A base point the operator refuses takes a whole k away from every wave (the supersonic
    cascade over k 1.45-1.5: one wave's image sum short of its tol).  On a refining grid, both
    edges of the refusal are sought by BISECT_STEPS = 2 bisections from the refused point
    towards its accepted neighbours (identity: the added points are the midpoints, then the
    midpoints of the accepted midpoint and the refused point)."""
    src = SqrtCascade()
    beta = 2 * np.pi * np.arange(N_WAVES) / N_WAVES
    g = fitdata.fit_grid(src, K_MAX, n=41, beta=beta)
    r = 1.1                                            # a base point, 0.2 from the cut-on 1.3
    assert r in set(g.k.tolist()) and r not in set(g.refinement)
    lo, hi = g.k[g.k < r].max(), g.k[g.k > r].min()

    def evaluate(k):
        if np.any(np.isclose(np.atleast_1d(k), r, rtol=0, atol=1e-12)):
            raise AeroError("refused: image sum short of its tol")
        return src.data(k)

    g2, q = fitdata.evaluate_on_grid(evaluate, g)
    added = np.setdiff1d(g2.k, g.k)
    want = [lo + 0.5 * (r - lo), lo + 0.75 * (r - lo), r + 0.25 * (hi - r), r + 0.5 * (hi - r)]
    np.testing.assert_allclose(added, want, rtol=0, atol=1e-15)
    assert g2.dropped == (r,) and set(added.tolist()) <= set(g2.refinement)
    np.testing.assert_array_equal(q, src.data(g2.k_source))


def test_two_neighbouring_refused_base_points_are_asked_and_listed_once():
    """Two neighbouring base points refused (1.05 and 1.1, one grid step apart): the bisection
    from one towards its accepted neighbour does not land on the other and ask it again, and
    each refused k is listed once in ``dropped`` (identity: before the mend the report held
    [1.05, 1.05, 1.1, 1.1] and the operator was asked 1.1 twice)."""
    src = SqrtCascade()
    beta = 2 * np.pi * np.arange(N_WAVES) / N_WAVES
    g = fitdata.fit_grid(src, K_MAX, n=41, beta=beta)
    bad = (1.05, 1.1)
    assert all(r in set(g.k.tolist()) for r in bad)
    asked: list = []

    def evaluate(k):
        k = np.atleast_1d(k)
        if k.size == 1:
            asked.append(float(k[0]))                  # the one-point asks (not the first batch)
        if np.any(np.isclose(k[:, None], bad, rtol=0, atol=1e-12)):
            raise AeroError("refused: image sum short of its tol")
        return src.data(k)

    g2, q = fitdata.evaluate_on_grid(evaluate, g)
    assert sorted(g2.dropped) == sorted(set(g2.dropped)) and set(bad) <= set(g2.dropped)
    singles = [x for x in asked if any(abs(x - r) < 1e-12 for r in bad)]
    assert len(singles) == len(set(singles))           # each refused point asked alone once
    np.testing.assert_array_equal(q, src.data(g2.k_source))


def _refined_fit(**kw):
    src = SqrtCascade()
    g = fitdata.fit_grid(src, K_MAX, n=41, beta=2 * np.pi * np.arange(N_WAVES) / N_WAVES)
    q = src.data(g.k)
    fit = rp.fit_waves(g.k, q, A0=q[0], tol=TOL, **kw)
    kh = _held_out(g.k, src, fitdata.geometric_offsets(), K_MAX / 40)
    err = np.abs(fit.evaluate(1j * kh) - src.data(kh)) / rp.wave_error_scale(fit.data)[None]
    return fit, err.reshape(kh.size, N_WAVES).max(axis=0)


def test_the_order_aims_below_tol_so_that_the_fit_meets_tol_between_its_points():
    """The order search aims at rp.AIM × tol at the fitted k (the margin that keeps the model
    within tol between them).  Aimed at tol itself, wave 0 stops at 8 poles with 0.99 % at its
    points and 0.99 % at held-out k (measured): at the edge, where the supersonic operator's fit
    went over (1.05 % at a held-out midpoint, rp.AIM's comment).  With the aim (default), wave 0
    takes 10 poles, 0.41 % at its points and 0.62 % between them, and every wave stays within
    the aim at its points and within tol at the held-out k (0.86 % worst, measured).  Reference:
    the closed form at the 207 held-out k."""
    assert 0.8 <= rp.AIM < 1.0
    aimed, held = _refined_fit()
    plain, held_plain = _refined_fit(aim=TOL)
    assert aimed.info["aim"] == pytest.approx(rp.AIM * TOL) and aimed.info["missed_aim"] == []
    assert aimed.wave_error.max() <= rp.AIM * TOL
    assert held.max() <= TOL
    # aimed at tol the order stops as soon as tol is met: no margin left at the held-out k
    assert plain.wave_error.max() > rp.AIM * TOL and held_plain.max() > rp.AIM * TOL
    assert held[0] < held_plain[0] and aimed.poles_per_wave[0] > plain.poles_per_wave[0]


def test_a_wave_that_cannot_reach_the_aim_keeps_the_fewest_poles_meeting_tol():
    """An aim no order up to the cap reaches (1 % of tol within 17 poles): every wave is listed
    in ``info["missed_aim"]`` and gets exactly the fit aimed at tol (the same poles; no FitError,
    which stays for a miss of tol itself); an aim above tol or not positive is refused."""
    far, _ = _refined_fit(aim=0.01 * TOL, max_poles=17)
    plain, _ = _refined_fit(aim=TOL, max_poles=17)
    assert far.info["missed_aim"] == [0, 1, 2]                 # the fitted waves (3 is 1's partner)
    assert far.poles_per_wave.tolist() == plain.poles_per_wave.tolist()
    np.testing.assert_allclose(far.wave_error, plain.wave_error, rtol=1e-12)
    assert far.wave_error.max() <= TOL
    for bad in (1.5 * TOL, 0.0, -TOL):
        with pytest.raises(FitError, match="aim"):
            _refined_fit(aim=bad)


def test_a_raised_pair_that_reaches_the_aim_is_not_listed_as_missing_it():
    """The cut-off floor's path searches the tolerance's order first (for the next wave's
    start) and keeps the floor's fit: ``missed_aim`` is the kept fit's, not that probe's.  An
    aim of 0.1 tol with the cap at 17: wave 0 raised to 30 poles reaches it (measured 0.073 %
    against 0.1 %), waves 1 and 2 at 17 do not (the review's reproduction, where wave 0 was
    listed)."""
    aim = 0.1 * TOL
    fit, _ = _refined_fit(aim=aim, max_poles=17, min_poles=np.array([30, 1, 1, 1]))
    assert fit.poles_per_wave[0] >= 30 and fit.wave_error[0] <= aim
    assert np.all(fit.wave_error[[1, 2]] > aim)
    assert fit.info["missed_aim"] == [1, 2]
