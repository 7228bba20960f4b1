"""Per-wave fit data (issue 22 item 5, fan14_supersonic): an operator that solves its travelling
waves independently refuses a whole k when the image sum of *one* wave misses its tolerance
(the supersonic cascade: wave 6 over k 1.196-1.215, which took away the lower side of wave 2's
cut-on at 1.2159).  fitdata.evaluate_on_grid(partial=...) keeps the other waves there
(FitGrid.wave_valid) and rfa.poles.fit_waves(valid=...) fits each wave pair on the k its two
waves hold.

Reference: the closed form of tests/test_fit_refinement.py (square-root branch points at known
cut-ons), evaluated at k the fit did not see; the stand-in operator refuses one wave over a band
of k that holds another wave's cut-on.
"""

from __future__ import annotations

import numpy as np
import pytest

from cascade_sim import fitdata
from cascade_sim.errors import AeroError, FitError
from cascade_sim.rfa import poles as rp
from test_fit_refinement import CUT_ONS, K_MAX, N_WAVES, TOL, SqrtCascade, _held_out

#: wave 2 is refused over this band, which holds wave 0's cut-on at 0.7 (and none of wave 2's)
BAND = (0.6, 0.78)
REFUSED_WAVE = 2


def _refusing(src, band=BAND, wave=REFUSED_WAVE):
    """(evaluate, partial) of a stand-in that refuses ``wave`` for k in ``band``: the all-wave
    call raises (as the supersonic cascade's k2l), ``partial`` gives the waves that passed."""
    def evaluate(k):
        k = np.atleast_1d(k)
        hit = k[(k > band[0]) & (k < band[1])]
        if hit.size:
            raise AeroError(f"image sum of wave {wave} not converged at k = {hit[0]:g}")
        return src.data(k)

    def partial(kk):
        if not band[0] < kk < band[1]:
            return None
        v = np.ones(N_WAVES, bool)
        v[wave] = False
        row = src.data(np.array([kk]))[0]
        row[wave] = 0.0
        return row, v
    return evaluate, partial


def _grid():
    beta = 2 * np.pi * np.arange(N_WAVES) / N_WAVES
    return fitdata.fit_grid(SqrtCascade(), K_MAX, n=41, beta=beta)


def test_a_wave_refused_over_a_band_leaves_the_other_waves_their_points_and_tol_there():
    """With per-wave data every other wave keeps the band's points (its cut-on 0.7 among them)
    and its fit is within 1 % of the closed form at the 207 held-out k (measured per wave 0.62 %,
    0.86 %, 0.48 %, 0.84 %, 10-17 poles, the order aimed at rp.AIM × tol at the points: about
    the same as with no refusal at all in tests/test_fit_refinement.py); without them (the whole k refused) wave 0 loses its cut-on's 15
    points and misses by far (measured 20.9 % at k 0.70008: the proof the check can fail).  The
    refused wave's own fit meets tol at every held-out k outside the band (no data inside)."""
    src = SqrtCascade()
    g = _grid()
    evaluate, partial = _refusing(src)
    err = {}
    for name, part in (("per wave", partial), ("whole k", None)):
        g2, q = fitdata.evaluate_on_grid(evaluate, g, partial=part)
        fit = rp.fit_waves(g2.k, q, A0=q[0], tol=TOL, valid=g2.wave_valid)
        assert fit.wave_error.max() <= TOL                       # at its own points
        kh = _held_out(g.k, src, fitdata.geometric_offsets(), K_MAX / 40)
        scale = rp.wave_error_scale(src.data(g.k))
        e = (np.abs(fit.evaluate(1j * kh) - src.data(kh)) / scale[None]).reshape(kh.size, N_WAVES)
        in_band = (kh > BAND[0]) & (kh < BAND[1])
        e[in_band, REFUSED_WAVE] = 0.0                           # no data of that wave there
        err[name] = e.max(axis=0)
        if part is not None:
            in_k = (g.k_source > BAND[0]) & (g.k_source < BAND[1])
            # identity: the band's k kept, the refused wave's listed per wave, none dropped whole
            assert g2.k.size == g.k.size and not g2.dropped
            assert sorted(g2.wave_dropped) == sorted((REFUSED_WAVE, float(x)) for x in g.k_source[in_k])
            np.testing.assert_array_equal(g2.wave_valid[:, REFUSED_WAVE], ~np.isin(g2.k, g.k_source[in_k]))
            assert g2.wave_valid[:, [n for n in range(N_WAVES) if n != REFUSED_WAVE]].all()
            np.testing.assert_array_equal(q[~g2.wave_valid[:, REFUSED_WAVE], REFUSED_WAVE], 0.0)
    assert err["per wave"].max() <= TOL, err
    assert err["whole k"][0] > 5 * TOL, err
    assert 0.7 in CUT_ONS[0] and BAND[0] < 0.7 < BAND[1]


def test_the_quarter_limit_holds_per_wave_and_names_the_wave():
    """More than a quarter of the base grid refused for one wave alone is a FitError naming that
    wave (a wave with so few points is not fitted), though every k keeps the other waves."""
    src = SqrtCascade()
    g = _grid()
    evaluate, partial = _refusing(src, band=(0.05, 1.0), wave=1)
    with pytest.raises(FitError, match=r"base points \(wave n = 1\)"):
        fitdata.evaluate_on_grid(evaluate, g, partial=partial)


def test_without_refusals_the_per_wave_route_is_the_whole_k_route_bit_for_bit():
    """A source that refuses nothing: ``partial`` is never asked, the grid is the same object
    (no mask), and a mask of all True fits exactly as no mask."""
    src = SqrtCascade()
    g = _grid()
    asked = []
    g2, q = fitdata.evaluate_on_grid(src.data, g, partial=lambda kk: asked.append(kk))
    assert g2 is g and g2.wave_valid is None and not asked
    f0 = rp.fit_waves(g.k, q, A0=q[0], tol=TOL)
    f1 = rp.fit_waves(g.k, q, A0=q[0], tol=TOL, valid=np.ones((g.k.size, N_WAVES), bool))
    for n in range(N_WAVES):
        np.testing.assert_array_equal(f0.poles[n], f1.poles[n])
        np.testing.assert_array_equal(f0.residues[n], f1.residues[n])
    np.testing.assert_array_equal(f0.wave_error, f1.wave_error)


def test_a_wave_pair_is_fitted_on_the_k_each_of_its_waves_holds():
    """The pair (1, 3) is fitted at p = jk on wave 1's k and at p = −jk on wave 3's: with wave 3
    refused over the band, the pair's fit still meets tol at wave 1's points there and the
    error reported for wave 3 excludes the band (identity on WaveFit.wave_error: the masked
    entries do not count)."""
    src = SqrtCascade()
    g = _grid()
    evaluate, partial = _refusing(src, wave=3)
    g2, q = fitdata.evaluate_on_grid(evaluate, g, partial=partial)
    fit = rp.fit_waves(g2.k, q, A0=q[0], tol=TOL, valid=g2.wave_valid)
    e = (np.abs(fit.evaluate(1j * g2.k) - q) / rp.wave_error_scale(q)[None]).reshape(g2.k.size, N_WAVES)
    np.testing.assert_allclose(fit.wave_error, np.where(g2.wave_valid, e, 0.0).max(axis=0), rtol=1e-12)
    assert fit.wave_error.max() <= TOL
    with pytest.raises(FitError, match="validity mask"):
        rp.fit_waves(g2.k, q, A0=q[0], tol=TOL, valid=g2.wave_valid[1:])


def test_the_supersonic_cascade_masks_the_wave_it_refuses_and_gives_the_others_as_alone():
    """fan14_supersonic's operator at k = 1.2, where k2l of all 14 waves is refused (wave 6's image
    sum short of its tol, next to wave 2's cut-on 1.2159): k2l_masked refuses wave 6 only, and
    every other wave's value is k2l's of that wave alone to round-off (the waves' systems are
    solved independently; measured ≤ 4.5e-16 absolute, values O(1)), while k2l of wave 6 alone
    is refused (the second method confirming the mask).  At a k without refusal (0.7) the mask
    is all True and the values are k2l's bit for bit."""
    from cascade_sim.aero import make_source
    from cascade_sim.config import load_model
    from cascade_sim.verification.paths import MODELS

    op = make_source(load_model(MODELS / "supersonic" / "fan14_supersonic.toml"))
    beta = 2 * np.pi * np.arange(14) / 14
    with pytest.raises(AeroError):
        op.k2l(beta, np.array([1.2]))
    q, v = op.k2l_masked(beta, np.array([1.2]))
    assert np.flatnonzero(~v[:, 0]).tolist() == [6]
    with pytest.raises(AeroError):
        op.k2l(beta[6:7], np.array([1.2]))
    for n in (2, 5, 7):
        np.testing.assert_allclose(q[n, 0], op.k2l(beta[n:n + 1], np.array([1.2]))[0, 0], rtol=0, atol=1e-14)
    np.testing.assert_array_equal(q[6, 0], 0.0)
    q7, v7 = op.k2l_masked(beta, np.array([0.7]))
    assert v7.all()
    np.testing.assert_array_equal(q7, op.k2l(beta, np.array([0.7])))
