"""The cheaper set-up and run of the linear march (issue 26 item 1, round 4): each shortcut against
the direct form it replaces, and the march through them against ``control.forced_response``.

- the modal kernel in split layout (``cs_scan_modal``) against the block kernel (``cs_scan``) it
  replaces, on the same data: the same operations in the same order, so equal to rounding (GCC
  forms no FMA under -std=c99: measured 0; 1e-15 relative asserted for a compiler that contracts);
- the feedthrough folded into the output GEMM (the inputs kept beside the modes) against
  ``forced_response`` (a second exact FOH march: 1e-10, as in test_march.py; measured ~1e-14);
- the observability projection kept in pieces (``observed_blocks``, ``project_blocks``,
  ``times_basis``) against the explicit T of ``observed_basis`` (an identity: TᵀAT, TᵀB, CT,
  1e-13 relative, measured ~1e-16);
- the real LU of the real modal basis W instead of the complex one of V: W = V·S with
  S = [[1, j], [1, -j]] per pair, ‖S‖₁ = 2, ‖S⁻¹‖₁ = 1, so cond₁(W)/cond₁(V) ∈ [1/2, 2] (exact
  condition numbers by numpy, a closed-form bound);
- the vectorised step factors against the per-block 2×2 products (``step_factors`` and
  ``block_apply``: the same products, 1e-15);
- the vectorised cluster sweep against the brute-force pairwise definition of a cluster.
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from cascade_sim import _kernels
from cascade_sim import statespace as ss
from cascade_sim.aero import make_source
from cascade_sim.config import model_from_dict
from cascade_sim.march import LinearMarcher
from cascade_sim.rotor import Rotor
from cascade_sim.timedomain import blockdiag as bd
from cascade_sim.timedomain import observability as ob

from conftest import compressor_dict

needs_cc = pytest.mark.skipif(_kernels.library() is None, reason=f"no compiled kernels: {_kernels.status()}")


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.fixture(scope="module")
def rotor_sys():
    """A 6-blade mistuned 2-DOF rotor with 3 Roger lags (lag groups, complex pairs, feedthrough)."""
    m = model_from_dict(compressor_dict(6))
    r = Rotor.from_model(m).with_mistuning(stiffness=np.linspace(-0.02, 0.02, 6))
    fit = ss.fit_rotor_aero(r, make_source(m), "roger", 3)
    return ss.rotor_statespace(r, fit)


def _random_modal_system(seed=2, n_pairs=7, n_real=4, m=3, p=5):
    """A stable real system with known complex pairs and real modes in hidden coordinates, and a
    nonzero feedthrough D."""
    rng = np.random.default_rng(seed)
    blocks = [np.array([[-0.3 - 0.1 * i, 5.0 + i], [-(5.0 + i), -0.3 - 0.1 * i]]) for i in range(n_pairs)]
    blocks += [np.array([[-1.0 - i]]) for i in range(n_real)]
    n = 2 * n_pairs + n_real
    Ad = np.zeros((n, n))
    o = 0
    for b in blocks:
        Ad[o:o + b.shape[0], o:o + b.shape[0]] = b
        o += b.shape[0]
    Q = rng.standard_normal((n, n))
    A = Q @ Ad @ np.linalg.inv(Q)
    return ct.ss(A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m)))


@needs_cc
@pytest.mark.parametrize("n_inputs", [1, 2])  # one FOH input: the kernel's fused m = 2 branch
def test_split_modal_kernel_equals_the_block_kernel(rotor_sys, n_inputs):
    sys = rotor_sys
    dt, steps = 2e-5, 700
    U = np.zeros((sys.ninputs, steps + 1))
    U[sys.input_labels.index("force_h[0]"), 5:40] = 300.0
    if n_inputs == 2:
        U[sys.input_labels.index("force_alpha[3]")] = np.sin(2000 * np.arange(steps + 1) * dt)
    mk = LinearMarcher(sys, dt)
    active = np.flatnonzero(np.any(U != 0, axis=1))
    plan = mk.prepare(active)
    sp = plan["split"]
    assert sp is not None and sp["n2"] > 0 and plan["form"].kind == "modal"
    inv, nk = sp["inv"], plan["cols"].size
    Ua = U[active]
    Vt = np.ascontiguousarray(np.hstack([Ua[:, :-1].T, np.diff(Ua, axis=1).T]))
    lib, P = _kernels.library(), _kernels.ptr
    # the block kernel on the block layout (the plan's G rows back in block order)
    Gb = np.ascontiguousarray(plan["G"][inv])
    rb, Rb = np.zeros(nk), np.empty((steps, nk))
    lib.cs_scan(nk, len(plan["Phi"]), P(plan["off32"]), P(plan["phi"]), P(plan["poff"]), Gb.shape[1], P(Gb),
                P(Vt), steps, P(rb), P(Rb))
    # the split kernel, its rows ldr = nk + 3 apart (room beside the modes, as for the feedthrough)
    rs, Rs, work = np.zeros(nk), np.full((steps, nk + 3), np.nan), np.empty(nk)
    lib.cs_scan_modal(sp["n2"], sp["n1"], P(sp["phi"]), Gb.shape[1], P(sp["Gc"]), P(Vt), steps, P(rs), P(Rs),
                      nk + 3, P(work))
    assert np.all(np.isnan(Rs[:, nk:]))  # the columns beside the modes are not touched
    assert _rel(Rs[:, :nk][:, inv], Rb) <= 1e-15
    assert _rel(rs[inv], rb) <= 1e-15


@pytest.mark.parametrize("block", [None, 97])
def test_feedthrough_in_the_output_gemm_equals_forced_response(block):
    sys = _random_modal_system()
    T = np.arange(1501) * 0.01
    U = np.vstack([np.sin(1.3 * T), np.where(T > 2.0, 1.0, 0.0), 0.3 * np.cos(7.0 * T)])
    mk = LinearMarcher(sys, 0.01, block=block)
    y, _ = mk.run(U, None, return_states=False)
    assert mk.path == "modal"
    ref = ct.forced_response(sys, T, U)
    assert _rel(y, ref.outputs) < 1e-10
    # with the states asked for as well (the states read the modes only, not the inputs beside them)
    y2, x2 = mk.run(U, None, return_states=True)
    assert _rel(y2, ref.outputs) < 1e-10 and _rel(x2, ref.states) < 1e-10


def test_observability_pieces_equal_the_explicit_basis(rotor_sys):
    A, B, C = (np.asarray(x) for x in (rotor_sys.A, rotor_sys.B, rotor_sys.C))
    out = [i for i, s in enumerate(rotor_sys.output_labels) if s.startswith("blade_")]
    blocks = ob.observed_blocks(A, C[out])
    T = ob.observed_basis(A, C[out])
    assert blocks is not None and T.shape[1] < A.shape[0]
    Ar, Br = ob.project_blocks(A, B, blocks)
    assert _rel(Ar, T.T @ A @ T) < 1e-13
    assert _rel(Br, T.T @ B) < 1e-13
    assert _rel(ob.times_basis(C, blocks), C @ T) < 1e-13


def test_modal_basis_condition_is_that_of_the_complex_eigenvectors():
    A = np.asarray(_random_modal_system(seed=5).A)
    form = bd.modal_form(A)
    a, V = np.linalg.eig(A)  # unit columns, as LAPACK's dgeev gives the march's
    # W's pair columns are 2·Re v, -2·Im v: halved, W' = [Re v, -Im v] = [v, v̄]·S' per pair with
    # S' = [[1/2, j/2], [1/2, -j/2]], ‖S'‖₁ = 1, ‖S'⁻¹‖₁ = 2 (and a permutation of the columns)
    two = form.sizes == 2
    s0 = form.off[:-1]
    scale = np.ones(A.shape[0])
    scale[s0[two]] = scale[s0[two] + 1] = 0.5
    ratio = np.linalg.cond(form.W * scale, 1) / np.linalg.cond(V, 1)
    assert 0.5 - 1e-9 <= ratio <= 2.0 + 1e-9
    # and the coordinates are a real solve with W: W·coords(M) = M
    M = np.random.default_rng(0).standard_normal((A.shape[0], 2))
    assert _rel(form.W @ form.coords(M), M) < 1e-13


def test_vectorised_step_factors_equal_the_block_products():
    A = np.asarray(_random_modal_system(seed=7).A)
    form = bd.modal_form(A)
    Bt = np.random.default_rng(1).standard_normal((A.shape[0], 3))
    zoh = np.array([False, True, False])
    dt = 0.013
    phi, poff, G0, G1, Phi = bd.step_inputs(form, dt, Bt, zoh)
    P_ref, F0, F1 = bd.step_factors(form, dt)
    phi_ref, poff_ref = bd.pack_blocks(form.off, P_ref)
    G0_ref, G1_ref = bd.block_apply(form.off, F0, Bt), bd.block_apply(form.off, F1, Bt)
    G1_ref[:, zoh] = 0.0
    assert np.array_equal(poff, poff_ref) and np.array_equal(phi, phi_ref)
    assert _rel(G0, G0_ref) <= 1e-15 and _rel(G1, G1_ref) <= 1e-15
    assert all(np.array_equal(p, q) for p, q in zip(Phi, P_ref))


def _brute_clusters(a, tol_of):
    """Clusters by the sweep's definition, pairwise: members within tol of the first (in
    real-part order) not yet taken."""
    order = np.argsort(a.real, kind="stable")
    done = np.zeros(a.size, dtype=bool)
    out = []
    for i in order:
        if done[i]:
            continue
        t = tol_of(a[i])
        c = [j for j in order if not done[j] and abs(a[j] - a[i]) <= t and a[j].real >= a[i].real]
        for j in c:
            done[j] = True
        out.append(sorted(c))
    return out


@pytest.mark.parametrize("near", [False, True])
def test_cluster_sweep_equals_the_pairwise_definition(near):
    rng = np.random.default_rng(11)
    a = rng.standard_normal(60) + 1j * rng.standard_normal(60)
    a = np.concatenate([a, np.conj(a[:20])])  # conjugates: equal real parts, far apart
    if near:
        a = np.concatenate([a, a[3:6] * (1 + 1e-12), [a[7]]])  # near and exact repeats
    tol_of = lambda mu: 1e-10 * abs(mu) + 1e-14  # noqa: E731
    got = [sorted(c) for c in bd._clusters(a, tol_of)]
    assert got == _brute_clusters(a, tol_of)
    assert any(len(c) > 1 for c in got) == near


def test_row_space_basis_is_the_svd_row_space():
    """The lag groups' row-space basis (pivoted QR, the rank from the singular values) spans
    the SVD's row space: the orthogonal projector onto it is unique, P Pᵀ = V_r V_rᵀ (1e-12:
    the gap σ_r/σ_{r+1} ≥ 1e8 here bounds the angle between the two by ~1e-16·cond)."""
    rng = np.random.default_rng(8)
    for k, s, r in [(360, 72, 36), (40, 12, 5), (30, 6, 6), (9, 4, 0)]:
        M = np.zeros((k, s))
        live = rng.choice(k, size=max(r, 1) * 2, replace=False)  # most rows zero, as a group's readers
        if r:
            M[live] = (rng.standard_normal((live.size, r)) * 10.0 ** rng.uniform(-2, 2, r)) @ rng.standard_normal((r, s))
        P = ob._row_space(M)
        assert P.shape == (s, r)
        assert np.allclose(P.T @ P, np.eye(r), atol=1e-13)
        if 0 < r < s:
            V = np.linalg.svd(M)[2][:r].T
            assert np.max(np.abs(P @ P.T - V @ V.T)) < 1e-12
