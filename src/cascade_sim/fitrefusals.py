"""A source evaluated on a fit grid, leaving out the points it refuses.

An operator may refuse a reduced frequency (an :class:`~cascade_sim.errors.AeroError`): the
supersonic cascade at its unique-incidence point (β = 0, k = 0) or within ~2e-4 … 1.3e-3 of an
acoustic cut-on, where its image sum misses its tolerance.  The rules
(:func:`evaluate_on_grid`; the grid is a :class:`cascade_sim.fitdata.FitGrid`):

* **Never filled in.**  A refused point is left out of the grid and listed
  (:attr:`~cascade_sim.fitdata.FitGrid.dropped`, the fit's report).  The base grid is asked in
  one call and, when that call raises, point by point (:func:`evaluate_points`).  A table's
  grid is never thinned (its error propagates).
* **Refinement points one by one, from the outermost inwards.**  The points of the cut-on
  refinement (:mod:`cascade_sim.fitrefine`, ``grid.refinement``) are asked one at a time on
  each side of each branch point k_c, outermost first (:func:`refinement_sides`); once one is
  refused the points nearer k_c on that side are not asked (refusals grow towards the
  singularity, and a refused point costs a full evaluation: on fan14_supersonic 168 of 352
  refinement points were refused, 275 s of a 277 s CPU fit).  The refusal's edge is then
  sought by :data:`BISECT_STEPS` bisections, m = (k_good + k_bad)/2, towards the accepted
  point outside it, and so are both edges of a refused base point's (refining grids only).
  A refused refinement point is expected and does not count towards the limit below.
* **Per-wave data.**  An operator that solves its travelling waves independently (the
  supersonic cascade's ``k2l_masked``) refuses a whole k for one wave's image sum; with
  ``partial`` the other waves keep that k (:attr:`~cascade_sim.fitdata.FitGrid.wave_valid`, the
  refused (wave, k) in :attr:`~cascade_sim.fitdata.FitGrid.wave_dropped`, the report's
  ``k_refused_waves``), each wave pair is then fitted on the k its waves hold
  (:func:`cascade_sim.rfa.poles.fit_waves`' ``valid``).
* **The limit.**  At least 4 points, and at most a quarter of the base grid's points (those
  not in ``grid.refinement``) refused — per wave with per-wave data — else a
  :class:`~cascade_sim.errors.FitError` asks for k points away from the singularities.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .errors import AeroError, FitError

if TYPE_CHECKING:  # the type only: cascade_sim.fitdata re-exports this module's names
    from .fitdata import FitGrid

#: bisection steps towards the edge of an operator's refusal next to a branch point
#: (:func:`evaluate_on_grid`)
BISECT_STEPS = 2


def evaluate_points(evaluate, k: NDArray) -> tuple[NDArray, NDArray, list[tuple[float, str]]]:
    """``evaluate(k)`` in one call, or point by point where the call raises :class:`AeroError`.

    An operator refuses a whole batch when one point lies at its singularity (the
    unique-incidence point, an acoustic cut-on, an image sum short of its tolerance); each
    point is then evaluated on its own and the refused ones are left out.

    Parameters
    ----------
    evaluate : callable
        k (n_k,) → data (n_k, ...).
    k : ndarray (n_k,)

    Returns
    -------
    k_ok : ndarray
        The points evaluated.
    data : ndarray
        ``evaluate`` at ``k_ok``.
    refused : list of (float, str)
        Each refused k with the first part of its message (before the first ':').
    """
    k = np.asarray(k, dtype=float)
    try:
        return k, np.asarray(evaluate(k)), []
    except AeroError as exc:
        if k.size == 1:                                     # that point itself: not asked twice
            return k[:0], np.zeros(0), [(float(k[0]), str(exc).split(":")[0])]
    keep, rows, refused = [], [], []
    for kk in k:
        try:
            rows.append(evaluate(np.array([kk]))[0])
            keep.append(kk)
        except AeroError as exc:
            refused.append((float(kk), str(exc).split(":")[0]))
    return np.asarray(keep, dtype=float), np.asarray(rows), refused


def _outer_neighbour(keep: NDArray, k: float, branch_points) -> float | None:
    """The accepted point next to k on the side away from its nearest branch point, or None."""
    kc = np.asarray(branch_points, float)
    if kc.size == 0:
        return None
    up = k > kc[np.argmin(np.abs(kc - k))]
    out = keep[keep > k] if up else keep[keep < k]
    return (float(out.min()) if up else float(out.max())) if out.size else None


def refinement_sides(k: NDArray, branch_points) -> list[list[int]]:
    """The refinement points grouped by side of their nearest branch point, each group ordered
    from the outermost point inwards (the order :func:`evaluate_on_grid` asks them in).

    Parameters
    ----------
    k : ndarray (n,)
        The refinement points.
    branch_points : sequence of float
        The branch points they are graded towards (none: one group, in the order given).

    Returns
    -------
    list of list of int
        Indices into ``k``; every index once.
    """
    k = np.asarray(k, float)
    kc = np.asarray(branch_points, float)
    if kc.size == 0 or k.size == 0:
        return [list(range(k.size))] if k.size else []
    near = np.argmin(np.abs(k[:, None] - kc[None, :]), axis=1)
    dist = k - kc[near]
    groups: dict = {}
    for i in np.argsort(-np.abs(dist), kind="stable"):
        groups.setdefault((int(near[i]), bool(dist[i] > 0)), []).append(int(i))
    return [groups[key] for key in sorted(groups)]


def evaluate_on_grid(evaluate, grid: FitGrid, partial=None) -> tuple[FitGrid, NDArray]:
    """The data ``evaluate(k)`` at ``grid.k_source``, leaving out the points an operator refuses.

    The base grid in one call; when it raises :class:`AeroError` (a point near an operator's
    singularity: the unique-incidence point, an acoustic cut-on), every point is evaluated on
    its own (:func:`evaluate_points`).  The refinement points (``grid.refinement``, graded into
    the branch points) are evaluated one by one, so that a refused one costs itself only, not
    the call of a whole batch, side by side of each branch point from the outermost inwards
    (:func:`refinement_sides`); once one is refused, the points nearer that branch point on
    that side are not asked: an operator's refusals grow towards its singularity (the
    supersonic cascade's image sum converges more slowly as the upstream mode nears cut-off),
    and a refused point costs a full evaluation (measured on fan14_supersonic: 168 of 352
    refinement points refused, 275 s of a 277 s CPU fit in the operator); the edge of the
    refusal is sought by :data:`BISECT_STEPS` bisections towards the accepted point outside
    it, and so are both edges of a refused base point's (refining grids only).  The refused points
    and those not asked are left out of the grid and listed in ``dropped`` (module docstring).
    A table's grid is never thinned (its error propagates).

    **Per-wave data** (``partial``): an operator that solves its travelling waves independently
    (the supersonic cascade, ``k2l_masked``) refuses a whole k when the image sum of *one* wave
    misses its tolerance; ``partial(k)`` then gives the waves that passed, and the point is kept
    for those (``FitGrid.wave_valid``; the others listed in ``wave_dropped``).  A refinement
    point counts as accepted on its walk towards a branch point when one of the waves whose
    branch point it is (``grid.branch_waves``) passed there (the walk and the bisection stop
    where those waves refuse, not where another wave does).  The limits below then hold per wave.

    Parameters
    ----------
    evaluate : callable
        k (n_k,) → data (n_k, ...).
    grid : FitGrid
    partial : callable, optional
        k (float) → (row, valid) after ``evaluate`` refused that single k: the data row
        (zero where refused) and a bool per wave (N,), or None (nothing passed).

    Returns
    -------
    grid : FitGrid
        ``grid`` or a copy without the refused points.
    data : ndarray
        The data at the new grid's ``k_source``.

    Raises
    ------
    FitError
        When fewer than 4 points remain or more than a quarter of the base grid's points (those
        not in ``grid.refinement``) is refused (of any wave, with ``partial``).
    """
    ks = grid.k_source
    if grid.finite:                                         # a table: its error propagates
        return grid, evaluate(ks)
    kc_all = np.asarray(grid.branch_points, float)
    owners = grid.branch_waves if len(grid.branch_waves) == kc_all.size else ()
    masks: dict = {}                                        # k -> per-wave validity of a partial point

    def rescue(kk):
        """The partial row of a refused k (or None); with its mask remembered."""
        got = partial(kk) if partial is not None else None
        if got is None or not np.any(got[1]):
            return None
        masks[float(kk)] = np.asarray(got[1], bool)
        return np.asarray(got[0])[None]

    def walk_ok(kk):
        """Whether a partial point serves its nearest branch point's waves."""
        v = masks[float(kk)]
        if not owners or kc_all.size == 0:
            return True
        own = list(owners[int(np.argmin(np.abs(kc_all - kk)))])
        return bool(np.any(v[own])) if own else True

    seen: dict = {}                                         # k -> accepted for the walk, once asked

    def ask(kk):
        """(accepted for the walk, (k, rows) or None, refused list) of one point."""
        got = evaluate_points(evaluate, np.array([kk]))
        if got[0].size:
            seen[float(kk)] = True
            return True, got[:2], []
        row = rescue(kk)
        seen[float(kk)] = row is not None and walk_ok(kk)
        if row is None:
            return False, None, got[2]
        return seen[float(kk)], (np.array([kk]), row), []

    extra = np.isin(ks, np.asarray(grid.refinement, dtype=float))
    keep, rows, refused = evaluate_points(evaluate, ks[~extra])
    seen.update({float(x): True for x in keep})
    parts: list = []
    if partial is not None and refused:
        still = []
        for r, why in refused:
            row = rescue(r)
            if row is None:
                still.append((r, why))
            else:
                parts.append((np.array([r]), row))
        refused = still
    seen.update({float(r): False for r, _ in refused})
    seen.update({float(p[0][0]): walk_ok(float(p[0][0])) for p in parts})
    bisected: list = []

    def bisect(good, bad, out):
        for _ in range(BISECT_STEPS):
            m = 0.5 * (good + bad)
            if m in seen:                # a point already asked (a refused neighbour): not again
                ok, got_m, ref = seen[m], None, []
            else:
                ok, got_m, ref = ask(m)
            if got_m is not None:
                parts.append(got_m)
                bisected.append(m)
            out += ref
            if ok:
                good = m
            else:
                bad = m

    if extra.any():
        kx, refused_extra = ks[extra], []
        for side in refinement_sides(kx, grid.branch_points):      # outermost first
            for j, i in enumerate(side):
                ok, got_i, ref = ask(float(kx[i]))
                if got_i is not None:
                    parts.append(got_i)
                if ok:
                    continue
                refused_extra += ref + [(float(kx[m]), "inside a refused point") for m in side[j + 1:]]
                # the refusal's edge, by bisection towards the last accepted point outside it
                outer = float(kx[side[j - 1]]) if j else _outer_neighbour(keep, float(kx[i]), grid.branch_points)
                if outer is not None:
                    bisect(outer, float(kx[i]), refused_extra)
                break                                   # the points nearer the branch point: not asked
        # the edges of the refusals of base points (a refusal there takes a whole k away from every
        # wave: the supersonic cascade's image sum of one wave short of its tol over k 1.45-1.5),
        # sought as those next to a branch point, towards both accepted neighbours
        acc = np.sort(np.concatenate([keep] + [p[0] for p in parts]))
        for r, _ in refused:
            for nb in (acc[acc < r][-1:], acc[acc > r][:1]):
                if nb.size:
                    bisect(float(nb[0]), r, refused_extra)
    else:
        refused_extra = []
    if parts:
        k_all = np.concatenate([keep] + [p[0] for p in parts])
        order = np.argsort(k_all, kind="stable")
        rows = np.concatenate([rows.reshape((keep.size,) + parts[0][1].shape[1:])] + [p[1] for p in parts])[order]
        keep = k_all[order]
    if not refused and not refused_extra and not masks:
        return grid, rows
    base_refused = [kk for kk, _ in refused]
    refused = sorted(base_refused + [kk for kk, _ in refused_extra])
    n_base = int((~extra).sum())
    valid = None
    if masks:
        n_w = len(next(iter(masks.values())))
        valid = np.ones((keep.size, n_w), bool)
        for j, kk in enumerate(keep):
            if float(kk) in masks:
                valid[j] = masks[float(kk)]
        base_k = ks[~extra]
        in_base = np.isin(keep, base_k)
        # per wave: the base points it lacks (refused for every wave, or for it alone)
        lack = len(base_refused) + np.sum(~valid[in_base], axis=0)
        n_ok = np.sum(valid, axis=0)
    else:
        lack = np.full(1, len(base_refused))
        n_ok = np.full(1, len(keep))
    if np.any(n_ok < 4) or np.any(lack > 0.25 * n_base):
        w = int(np.argmax(lack)) if np.any(lack > 0.25 * n_base) else int(np.argmin(n_ok))
        wave = f" (wave n = {w})" if masks else ""
        raise FitError(f"the operator refuses {len(refused)} of the {ks.size} fit points (k = "
                       f"{', '.join(f'{x:.4g}' for x in refused[:8])}{' ...' if len(refused) > 8 else ''}; "
                       f"{int(lack[w])} of the {n_base} base points{wave}): "
                       "give the fit's k points (k) away from its singularities")
    head = grid.k[:grid.k.size - ks.size]                   # the k = 0 anchor, when there is one
    wave_dropped = ()
    if valid is not None:
        valid = np.concatenate([np.ones((head.size, valid.shape[1]), bool), valid])
        ij = np.argwhere(~valid)
        wave_dropped = tuple((int(n), float(np.concatenate([head, keep])[i])) for i, n in ij)
    new = replace(grid, k=np.concatenate([head, keep]), dropped=tuple(grid.dropped) + tuple(refused),
                  refinement=tuple(sorted(grid.refinement + tuple(bisected))), wave_valid=valid,
                  wave_dropped=tuple(grid.wave_dropped) + wave_dropped)     # the other fields as they were
    return new, rows
