"""Q(0) of travelling-wave data without a k = 0 point: the rational interpolant's value at p = 0.

A table rarely has k = 0 (fitdata, issue 10's steady handling: ``steady="auto"`` anchors the
fit at the data's rational continuation).  The complex-pole family (:mod:`.poles`) used to
get it from a whole order search with A0 free (the fewest poles meeting ``tol`` over the
fitted range, relocated), evaluated at p = 0: half of a table's fit cost (fan14: 16 of its
32 wave problems), and that least-squares fit, within tol at the points, is off by about
tol/2 at p = 0 (below).

Here, per wave n (β_n = 2πn/N), the AAA rational interpolant (Nakatsukasa, Sète &
Trefethen 2018; ``scipy.interpolate.AAA``) of each entry of the wave's matrix on the
two-sided grid of its lowest ``n_points`` positive k,

    p = jk (Q_n(jk))  and  p = −jk (conj Q_{N−n}(jk), the realness condition eq.20-21),

is evaluated at p = 0, which lies between the two sides: an interpolation across the gap
(−jk₁, jk₁), not an extrapolation.  The partner wave's value is its conjugate, a
self-conjugate wave's (β = 0, π) is real: the blade-coordinate influence coefficients
L_r(0) are real (a real operator).  The interpolant is made twice, on the lowest
``n_points`` (16) and on the lowest 12; where the two disagree by more than ``agree`` × tol of
the entry's error scale (a spurious pole, a branch point in the window), None is returned
and the caller keeps the order search's continuation.

Measured against the exact k = 0 value, relative to max |Q| (tests/test_fit_continuation.py):
fan14's table (k = 0.02 ...) against its supersonic operator at k = 0 (β ≠ 0; β = 0 is the
operator's unique-incidence point): motion 3.9e-4, gust 3.8e-4 (the table's own image-sum
accuracy), against the order search's 4.2e-3 and 5.2e-3; Theodorsen tabulated from k = 0.05
(the k² ln k wake terms of issue 10): 1.9e-3 / 3.0e-3 against 2.6e-2 / 2.4e-2; the
incompressible flat-plate cascade from k = 0.05 (6 blades, bending-torsion): 1.9e-15 against
1.3e-3.  Windows of 8 to 64 points give fan14 3.6e-4 to 4.6e-4; 16 and 12 cost 0.1 s for
fan14's two parts.  An interpolant follows noise: on Theodorsen's table with 0.1-1 % noise
(not declared) the accepted values were 0.2-4 % off (3 seeds; the windows reject about half),
the order search's 1.2-6 %; with ``noise`` declared the caller keeps the order search's
continuation.
"""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import NDArray

from .poles import wave_error_scale

__all__ = ["continuation_at_zero", "N_POINTS", "N_CHECK", "AGREE"]

#: positive k points of the interpolant (the lowest ones)
N_POINTS = 16
#: the smaller window the value is checked against
N_CHECK = 12
#: the interpolants on N_POINTS and on N_CHECK points agree within AGREE × tol: half the
#: tolerance, the accuracy of the order search's continuation this replaces (fan14: 0.42 and
#: 0.52 tol off the operator); a spurious pole or an unresolved branch point in the window
#: moves the value by far more.  Measured agreement: fan14's table 0.03 tol, Theodorsen 0.02-0.05,
#: fan14's supersonic operator 0.24 on β = 0 (the unique-incidence wave), 0.00 on the others
AGREE = 0.5


def _value_at_zero(p: NDArray, f: NDArray) -> complex:
    """The AAA interpolant of f(p) at p = 0 (scipy's, default tolerance, clean-up on)."""
    from scipy.interpolate import AAA

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = AAA(p, f)
        return complex(np.asarray(r(np.zeros(1, complex)))[0])


def continuation_at_zero(k: NDArray, data: NDArray, tol: float, n_points: int = N_POINTS,
                         n_check: int = N_CHECK, agree: float = AGREE) -> NDArray[np.complex128] | None:
    """Q(β_n, 0) from data without k = 0, by AAA interpolation across p = 0 (module docstring).

    Parameters
    ----------
    k : ndarray (n_k,)
        Increasing, k[0] > 0.
    data : ndarray (n_k, N, R, c)
        Q(β_n, k), β_n = 2πn/N on axis 1.
    tol : float
        The fit's tolerance: the two windows' values must agree within ``agree`` × tol of
        each entry's error scale (:func:`~cascade_sim.rfa.poles.wave_error_scale`).
    n_points, n_check : int
        Positive k points of the window and of the smaller one it is checked against (the
        data need at least n_points of them).
    agree : float
        Agreement asked of the two windows, in tol.

    Returns
    -------
    ndarray (N, R, c) or None
        Q_n(0) = r_n(0), r_n the interpolant of wave n (conjugate for the partner, real for
        a self-conjugate wave); None when the windows disagree or the data are too few.
    """
    k = np.asarray(k, float)
    data = np.asarray(data, complex)
    if k.size < n_points or not 4 <= n_check < n_points or k[0] <= 0:
        return None
    n_k, N, R, c = data.shape
    scale = wave_error_scale(data)
    out = np.zeros((N, R, c), complex)
    for n in range(N // 2 + 1):
        q = (-n) % N
        vals = np.zeros((2, R * c), complex)
        for i, w in enumerate((n_points, n_check)):
            p = np.concatenate([1j * k[:w], -1j * k[:w]])
            H = np.concatenate([data[:w, n].reshape(w, -1), np.conj(data[:w, q].reshape(w, -1))])
            vals[i] = [_value_at_zero(p, H[:, e]) for e in range(R * c)]
        if not np.all(np.isfinite(vals)):
            return None
        if q == n:                                   # a real operator's wave: real at p = 0
            vals = vals.real.astype(complex)
        s = scale[n].ravel()
        if np.any(np.abs(vals[0] - vals[1]) > agree * tol * s):
            return None
        v = vals[0].reshape(R, c)
        if q == n:
            out[n] = v
        else:
            out[n], out[q] = v, np.conj(v)
    return out
