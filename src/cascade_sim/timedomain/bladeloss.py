"""Blade loss: the rotor without one blade's airfoil, and the march across the release.

At the release time t_r blade j's airfoil leaves the rotor:

* **Structure.** Blade j's coordinates leave the model (their rows and columns of M, C,
  K are removed), or, with a **root stub** (``stub_mass``), they stay and carry only the
  stub's properties: the blade's own blocks scaled, M_j → μ_m M_j, K_j → μ_k K_j,
  C_j → √(μ_m μ_k) C_j (the same damping ratios), with μ_m = ``stub_mass`` (the fraction of
  the blade's mass the stub keeps, in its coordinates) and μ_k = ``stub_stiffness`` (default
  1: the root's stiffness stays) or μ_k = μ_m (f_s/f_1)² from ``stub_frequency`` f_s (the
  stub's lowest natural frequency, f_1 the blade's).  The stub has no airfoil: it carries no
  aerodynamic force, its motion drives none, its lag states and gust input are dropped.
  At the switch its coordinates and velocities carry over (the airfoil leaves with its share
  of the energy, ½(1 − μ_m) q̇_jᵀM_j q̇_j + ½(1 − μ_k) q_jᵀK_j q_j).  Only structurally
  uncoupled blades are supported: with a disk or shroud coupling the remaining root would
  keep properties the models here do not describe (refused with an error).
* **Aerodynamics.** The remaining blades keep the cascade's influence coefficients
  (eq.20, the fitted L_r realised in blade coordinates, :mod:`cascade_sim.statespace`)
  with blade j's motion and gust columns and its force rows removed, and blade j's lag
  states dropped.  This **neglects** what the open passage does to the flow: the two
  passages beside the gap become one of twice the pitch (the neighbours' loading, the
  blockage and the wake pattern change, and the cascade is no longer periodic, so its
  influence coefficients are no longer those of the tuned cascade); the fragment's own
  aerodynamics; the unbalance load and the shaft's orbit; the change of the rotor speed.
* **March.** Exact on both sides (:mod:`cascade_sim.march`): the full model up to t_r,
  then the reduced one from the carried-over state (blade j's states dropped: its
  coordinates, velocities and lag states).  The outputs at t_r are the reduced model's.
* **Strike.** The released airfoil strikes the trailing blade (default j − 1: blade i
  sits at θ_i = 2πi/N + Ωt, so blade j − 1 follows blade j round the annulus and runs
  into what blade j leaves behind) at t_r + ``strike_delay``: a force pulse on the struck
  blade whose impulse is J = (1 + e)·m_f·v_f (``fragment_mass`` m_f, ``fragment_speed`` v_f
  — the speed of the strike relative to the struck blade, signed along the coordinate's
  positive direction — and ``restitution`` e, 0 for a fragment that does not rebound),
  spread over the contact ``duration`` with the pulse ``shape``; or a ``peak``/``duration``
  pulse as an ``impact``.  It acts at a point (``station``, ``chord_point``, through the
  mode shapes) or on one coordinate (``dof``; a typical section's forces are per unit span,
  so a fragment's force is spread over ``span``).

Outputs: the displacements and velocities, the aerodynamic forces (``lift``, ``moment``,
or the modal ``force_aero_q*``) and the elastic (root) loads ``elastic_<s>[i]`` = (K q)
of every remaining blade (N/m, N·m/m for a section: the root shear and torque per unit
span), under their original blade indices (the lost blade's signals end at t_r and are
not in the result); :func:`neighbour_peaks` gives the peak loads on each neighbour.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
from numpy.typing import NDArray

from ..errors import ModelError
from .march import LinearMarcher, Result, make_marcher, select_outputs
from ..rotor import Rotor
from .scenario import pulse
from ..statespace import AeroPieces, aero_pieces, check_modes_in_range, structural_matrices

#: pulse area per unit peak and duration (half-sine 2/π, rectangle 1, triangle 1/2)
PULSE_AREA = {"half_sine": 2.0 / math.pi, "rectangle": 1.0, "triangle": 0.5}


#: the rotor's aerodynamic force and lag dynamics (:class:`cascade_sim.statespace.AeroPieces`)
AeroParts = AeroPieces


def aero_parts(rotor: Rotor, fit) -> AeroParts:
    """The aerodynamic pieces of the rotor model (:func:`cascade_sim.statespace.aero_pieces`:
    F = Fq q + Fqd q̇ + Fqdd q̈ + Fx x + Fw w in blade-major force rows, SI, and the lag
    dynamics); zero pieces without a fit.

    Parameters
    ----------
    rotor : Rotor
    fit : RotorFit or None

    Returns
    -------
    AeroParts
    """
    n, d, R = rotor.n_blades, rotor.n_dof, rotor.n_force_rows
    nq = n * d
    if fit is None:
        z = lambda r, c: np.zeros((r, c))
        return AeroParts(z(R * n, nq), z(R * n, nq), z(R * n, nq), z(R * n, 0), z(R * n, n),
                         z(0, 0), z(0, nq), z(0, nq), z(0, n), 0)
    return aero_pieces(rotor, fit)


def stub_factors(params: dict, rotor: Rotor) -> tuple[float, float] | None:
    """The root stub's (μ_m, μ_k) of a ``blade_loss`` (module docstring), None without ``stub_mass``.

    μ_k = ``stub_stiffness`` (default 1), or μ_m (f_s/f_1)² from ``stub_frequency`` f_s (Hz),
    f_1 the lost blade's lowest in-vacuum natural frequency (eigenvalues of M_j⁻¹K_j scale by μ_k/μ_m).

    Parameters
    ----------
    params : dict
        The ``blade_loss`` parameters.
    rotor : Rotor

    Returns
    -------
    tuple of float or None
    """
    if "stub_mass" not in params:
        return None
    mu_m = float(params["stub_mass"])
    if "stub_frequency" in params:
        M, _, K = structural_matrices(rotor)
        d, j = rotor.n_dof, params["blade"]
        b = slice(j * d, (j + 1) * d)
        w1 = math.sqrt(float(np.min(np.linalg.eigvals(np.linalg.solve(M[b, b], K[b, b])).real)))
        return mu_m, mu_m * (2 * math.pi * float(params["stub_frequency"]) / w1) ** 2
    return mu_m, float(params.get("stub_stiffness", 1.0))


def reduced_statespace(rotor: Rotor, fit, lost: int | None, stations=None, name: str | None = None,
                       stub: tuple[float, float] | None = None) -> ct.StateSpace:
    """The rotor model without blade ``lost`` (module docstring), as a ``control.StateSpace``.

    The assembly is that of :func:`cascade_sim.statespace.rotor_statespace` (seed eq.71-81)
    on the remaining blades' rows and columns; ``lost=None`` gives the whole rotor (equal
    to ``rotor_statespace`` on its signals, tested).  Signals keep the original blade
    indices; the outputs also carry the elastic loads ``elastic_<s>[i]`` = (K q)_i.

    Parameters
    ----------
    rotor : Rotor
        Structurally uncoupled blades.
    fit : RotorFit or None
        The fitted aerodynamics (None: structure in vacuum).
    lost : int or None
        The blade removed.
    stations : sequence of int, optional
        Stations whose plunge and pitch are outputs (default: the tip of a spanwise blade).
    name : str, optional
        The system's name.
    stub : (float, float), optional
        (μ_m, μ_k): blade ``lost`` keeps its coordinates as a root stub of μ_m M_j, μ_k K_j,
        √(μ_m μ_k) C_j without aerodynamics (:func:`stub_factors`); None: its coordinates leave.

    Returns
    -------
    control.StateSpace
        States [q, q̇, lags], inputs [forces, gusts], outputs [q, q̇, aerodynamic forces,
        station motions, elastic loads] of the remaining blades.
    """
    if rotor.coupling is not None:
        raise ModelError("blade loss needs structurally uncoupled blades: with a disk or shroud coupling the "
                         "root stub left behind is not described by the model", key="disturbance.blade")
    n, d, R = rotor.n_blades, rotor.n_dof, rotor.n_force_rows
    if lost is not None and not 0 <= lost < n:
        raise ModelError(f"blade {lost!r} is not a blade index in 0..{n - 1}", key="disturbance.blade")
    if lost is not None and n < 2:
        raise ModelError("a rotor of one blade has nothing left after a blade loss", key="disturbance.blade")
    if fit is not None:
        check_modes_in_range(rotor, fit)
    if stub is not None and lost is None:
        raise ModelError("a root stub needs the lost blade", key="disturbance.stub_mass")
    if stub is not None and not (0 < stub[0] <= 1 and 0 < stub[1] and all(map(math.isfinite, stub))):
        raise ModelError(f"root stub factors (mass, stiffness) = {stub}: expected 0 < mass <= 1 and "
                         "stiffness > 0", key="disturbance.stub_mass")
    kept = np.array([i for i in range(n) if i != lost])               # blades with an airfoil
    skept = np.arange(n) if stub is not None else kept                # blades with coordinates
    nk = skept.size
    M, C, K = structural_matrices(rotor)
    ap = aero_parts(rotor, fit)
    if stub is not None:  # the stub: the blade's own blocks scaled, no airfoil (zero rows and columns)
        b = slice(lost * d, (lost + 1) * d)
        M, C, K = M.copy(), C.copy(), K.copy()
        M[b, b] *= stub[0]
        K[b, b] *= stub[1]
        C[b, b] *= math.sqrt(stub[0] * stub[1])
        rb, qb = slice(lost * R, (lost + 1) * R), b
        ap = AeroParts(*(x.copy() for x in (ap.Fq, ap.Fqd, ap.Fqdd, ap.Fx, ap.Fw, ap.Ax, ap.Aq, ap.Aqd, ap.Bw)),
                       ap.n_lag)
        for X in (ap.Fq, ap.Fqd, ap.Fqdd):
            X[rb] = 0.0
            X[:, qb] = 0.0
        ap.Fx[rb] = 0.0
        ap.Fw[rb] = 0.0
    nl = ap.n_lag
    qk = (skept[:, None] * d + np.arange(d)[None, :]).ravel()         # kept coordinates
    rk = (skept[:, None] * R + np.arange(R)[None, :]).ravel()         # kept force rows
    lk = (kept[:, None] * nl + np.arange(nl)[None, :]).ravel()        # kept lag states
    M, C, K = M[np.ix_(qk, qk)], C[np.ix_(qk, qk)], K[np.ix_(qk, qk)]
    Fq, Fqd, Fqdd = ap.Fq[np.ix_(rk, qk)], ap.Fqd[np.ix_(rk, qk)], ap.Fqdd[np.ix_(rk, qk)]
    Fx, Fw = ap.Fx[np.ix_(rk, lk)], ap.Fw[np.ix_(rk, kept)]
    Ax, Aq, Aqd, Bw = ap.Ax[np.ix_(lk, lk)], ap.Aq[np.ix_(lk, qk)], ap.Aqd[np.ix_(lk, qk)], ap.Bw[np.ix_(lk, kept)]
    nq = nk * d
    ng = kept.size
    nlag = Ax.shape[0]
    ns = 2 * nq + nlag
    sel = (np.arange(nk)[:, None] * R + rotor.dof_indices[None, :]).ravel()  # equations of the DOFs
    Mi = np.linalg.inv(M - Fqdd[sel])
    A = np.zeros((ns, ns))
    A[:nq, nq:2 * nq] = np.eye(nq)
    A[nq:2 * nq, :nq] = Mi @ (Fq[sel] - K)
    A[nq:2 * nq, nq:2 * nq] = Mi @ (Fqd[sel] - C)
    A[nq:2 * nq, 2 * nq:] = Mi @ Fx[sel]
    A[2 * nq:, :nq] = Aq
    A[2 * nq:, nq:2 * nq] = Aqd
    A[2 * nq:, 2 * nq:] = Ax
    B = np.zeros((ns, nq + ng))
    B[nq:2 * nq, :nq] = Mi
    B[nq:2 * nq, nq:] = Mi @ Fw[sel]
    B[2 * nq:, nq:] = Bw
    CF = np.hstack([Fq, Fqd, Fx]) + Fqdd @ A[nq:2 * nq]
    DF = np.hstack([np.zeros((R * nk, nq)), Fw]) + Fqdd @ B[nq:2 * nq]
    # aerodynamic force outputs of the blades with an airfoil (the stub has none), grouped by row
    arow = np.flatnonzero(np.isin(skept, kept))
    order = np.concatenate([arow * R + r for r in range(R)])
    sign = np.repeat([sg for _, sg in rotor.blade.row_outputs], ng)[:, None]
    Cout = np.vstack([np.eye(2 * nq, ns), sign * CF[order]])
    Dout = np.vstack([np.zeros((2 * nq, nq + ng)), sign * DF[order]])
    sym = list(rotor.dof_symbols)
    states = ([f"blade_{s}[{i}]" for i in skept for s in sym] + [f"blade_{s}_dot[{i}]" for i in skept for s in sym]
              + [f"lag{i}[{m}]" for i in kept for m in range(nl)])
    inputs = [f"force_{s}[{i}]" for i in skept for s in sym] + [f"gust_w[{i}]" for i in kept]
    outputs = states[:2 * nq] + [f"{nm}[{i}]" for nm, _ in rotor.blade.row_outputs for i in kept]
    # station motions (the tip of a spanwise blade by default)
    if stations is None:
        stations = () if rotor.blade.kind == "section" else (-1,)
    n_st = rotor.blade.stations.n_stations
    rows = []
    for s_ in stations:
        shp = rotor.station_displacements(int(s_))
        for c, comp in enumerate(("h", "alpha")):
            rows.append(np.kron(np.eye(nk), shp[c][None, :]))
            outputs += [f"station{int(s_) % n_st}_{comp}[{i}]" for i in skept]
    # elastic (root) loads K q, grouped by coordinate like the forces
    el_order = np.concatenate([np.arange(nk) * d + j for j in range(d)])
    rows.append(K[el_order])
    outputs += [f"elastic_{s}[{i}]" for s in sym for i in skept]
    extra = np.vstack(rows)
    Cout = np.vstack([Cout, np.hstack([extra, np.zeros((extra.shape[0], ns - nq))])])
    Dout = np.vstack([Dout, np.zeros((extra.shape[0], nq + ng))])
    return ct.ss(A, B, Cout, Dout, inputs=inputs, outputs=outputs, states=states,
                 name=name or ("rotor" if lost is None else f"rotor_without_blade{lost}"))


def strike_pulse(params: dict, T: NDArray) -> tuple[NDArray, float]:
    """The strike's force samples (N, or N/m spread over ``span`` on a coordinate) and its
    impulse J (N·s, N·s/m): J = (1 + e)·m_f·v_f for a fragment, whose samples are scaled so
    that, joined linearly as the march sees them, they carry J exactly (the peak then
    differs from the continuous pulse's by the sampling's quadrature error); for ``peak``
    the samples of the pulse as an ``impact``'s, J their area.

    Parameters
    ----------
    params : dict
        The ``blade_loss`` disturbance's parameters (SI).
    T : ndarray (n_t,)
        The time grid (s).

    Returns
    -------
    tuple
        (force samples (n_t,), J).
    """
    p = params
    t0 = p["time"] + p.get("strike_delay", 0.0)
    shape = p.get("shape", "half_sine")
    if "fragment_mass" in p:
        J = (1.0 + p.get("restitution", 0.0)) * p["fragment_mass"] * p["fragment_speed"]
        peak = J / (PULSE_AREA[shape] * p["duration"])
    else:
        peak = p["peak"]
        J = peak * PULSE_AREA[shape] * p["duration"]
    f = pulse(T, shape, peak, p["duration"], t0)
    # the march sees the samples joined linearly (FOH; a ZOH pulse that starts and ends at 0
    # has the same area): scale them so that they carry the impulse exactly
    area = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(T)))
    if "fragment_mass" in p and area != 0.0:
        f = f * (J / area)
    else:  # a peak/duration pulse as an impact's: its samples as they are, J their area
        J = area
    if "station" not in p:
        span = p.get("span", 1.0) if "fragment_mass" in p else 1.0
        f, J = f / span, J / span
    return f, float(J)


def struck_blade(params: dict, n_blades: int) -> int:
    """The blade the fragment strikes: ``struck_blade``, default the trailing blade j − 1.

    Parameters
    ----------
    params : dict
    n_blades : int

    Returns
    -------
    int
    """
    return int(params.get("struck_blade", (params["blade"] - 1) % n_blades))


def neighbour_peaks(time: NDArray, outputs: NDArray, labels: list[str], lost: int, n_blades: int,
                    after: float) -> dict:
    """Peak absolute load on each neighbour of the lost blade (j − 1, j + 1) from ``after`` on: every
    aerodynamic-force and elastic-load output of theirs, keyed by blade (JSON-ready).

    Parameters
    ----------
    time : ndarray (n_t,)
    outputs : ndarray (n_out, n_t)
    labels : list of str
        The outputs' names.
    lost : int
        The lost blade.
    n_blades : int
    after : float
        Peaks are taken from this time on (s).

    Returns
    -------
    dict
        ``{"<blade>": {"peak_<signal>": value}}``.
    """
    out = {}
    sel = time >= after
    for nb in sorted({(lost - 1) % n_blades, (lost + 1) % n_blades} - {lost}):
        row = {}
        for name, y in zip(labels, outputs):
            if name.endswith(f"[{nb}]") and not name.startswith("blade_") and not name.startswith("station"):
                row[f"peak_{name.split('[')[0]}"] = float(np.max(np.abs(y[sel]))) if sel.any() else 0.0
        out[str(nb)] = row
    return out


def run_blade_loss(scen, rotor: Rotor, fit, U: NDArray, x0: NDArray, progress=None, states: bool = False):
    """Run a scenario with a ``blade_loss`` (module docstring): the full model's exact march
    up to the release, the reduced model's from the carried-over state.

    Parameters
    ----------
    scen : Scenario
    rotor : Rotor
    fit : RotorFit or None
    U : ndarray (n_inputs, n_t)
        The scenario's input samples for the whole rotor (the signals of
        :func:`cascade_sim.statespace.rotor_statespace`); the strike is added here.
    x0 : ndarray (n_states,)
        The initial state of the whole rotor.
    progress : callable, optional
        ``progress(i, n)``.
    states : bool
        Keep the state history (the lost blade's states zero from the release on).

    Returns
    -------
    cascade_sim.march.Result
        The remaining blades' outputs over the whole run (``.info["blade_loss"]``: the blade,
        release and strike times, the struck blade, the impulse and the neighbours' peaks).
    """
    d = scen.of_kind("blade_loss")[0]
    p = d.params
    n = rotor.n_blades
    lost = p["blade"]
    full = reduced_statespace(rotor, fit, None)
    stub = stub_factors(p, rotor)
    red = reduced_statespace(rotor, fit, lost, stub=stub)
    T = scen.time
    dt = scen.time_step
    if U.shape != (full.ninputs, T.size) or x0.shape != (full.nstates,):
        raise ModelError(f"inputs {U.shape} and initial state {x0.shape} do not fit the rotor model "
                         f"({full.ninputs} inputs, {full.nstates} states, {T.size} instants)", file=scen.file)
    U = U.copy()
    hit = struck_blade(p, n)
    impulse = 0.0
    if "fragment_mass" in p or "peak" in p:
        f, impulse = strike_pulse(p, T)
        if "station" in p:
            coef = rotor.point_displacement(p["station"], p["chord_point"])
        else:
            coef = np.array([1.0 if x == p["dof"] else 0.0 for x in rotor.dofs])
        idx = {nm: i for i, nm in enumerate(full.input_labels)}
        for c, s in zip(coef, rotor.dof_symbols):
            if c:
                U[idx[f"force_{s}[{hit}]"]] += c * f
    cut = int(round(p["time"] / dt))
    out_red = list(red.output_labels)
    pats = list(scen.output.get("signals", ["*"])) + [f"blade_{s}[*]" for s in rotor.dof_symbols] + \
        [f"{nm}[*]" for nm, _ in rotor.blade.row_outputs] + [f"elastic_{s}[*]" for s in rotor.dof_symbols]
    want = select_outputs(out_red, pats)
    names = [out_red[i] for i in want]
    full_idx = [list(full.output_labels).index(nm) for nm in names]
    Y = np.empty((len(names), T.size))
    X = np.zeros((full.nstates, T.size)) if states else None
    # a sharp-edged gust is held constant over a step (as in cascade_sim.simulation.simulate)
    sharp = any(g.kind == "gust" and g.params["shape"] == "sharp" for g in scen.disturbances)
    hold_of = lambda labels: ([("zoh" if nm.startswith("gust_w") else scen.hold) for nm in labels] if sharp
                              else scen.hold)
    m1 = make_marcher(full, dt, hold_of(full.input_labels), n)
    y1, x1 = m1.run(U[:, :cut + 1], x0, return_states=True, outputs=full_idx)
    Y[:, :cut] = y1[:, :cut]
    if progress:
        progress(cut, T.size - 1)
    fpos = {nm: i for i, nm in enumerate(full.state_labels)}
    keep_states = np.array([fpos[nm] for nm in red.state_labels])
    keep_inputs = np.array([list(full.input_labels).index(nm) for nm in red.input_labels])
    xr0 = x1[keep_states, -1]
    m2 = LinearMarcher(red, dt, hold_of(red.input_labels))
    y2, x2 = m2.run(U[keep_inputs, cut:], xr0, return_states=states, outputs=want)
    Y[:, cut:] = y2
    if states:
        X[:, :cut] = x1[:, :cut]
        X[keep_states, cut:] = x2
    if progress:
        progress(1, 1)
    t_strike = p["time"] + p.get("strike_delay", 0.0)
    res = Result(T, Y, names, X, list(full.state_labels) if states else [], U, list(full.input_labels),
                 events=[{"time": float(T[cut]), "kind": "blade release", "blade": lost},
                         {"time": float(t_strike), "kind": "fragment strike", "blade": hit,
                          "impulse": impulse}] if impulse else
                 [{"time": float(T[cut]), "kind": "blade release", "blade": lost}])
    res.info.update(blade_loss={"blade": lost, "n_blades": n, "release_time": float(T[cut]), "struck_blade": hit,
                                "stub": None if stub is None else {"mass": stub[0], "stiffness": stub[1]},
                                "strike_time": float(t_strike) if impulse else None,
                                "impulse": impulse,
                                "impulse_unit": "N·s" if "station" in p else "N·s/m",
                                "neighbours": neighbour_peaks(T, Y, names, lost, n, float(T[cut]))},
                    n_states=full.nstates, n_states_after=red.nstates, path=getattr(m2, "path", ""))
    return res
