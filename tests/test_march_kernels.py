"""The fast paths of the march (issue 12): real block-diagonal forms, structural pruning,
requested outputs, the compiled kernels and their numpy/Python fallbacks.

References: python-control's ``forced_response`` (exact FOH march, a second method), the
full unpruned march (pruning is exact, so only rounding may differ), the similarity
identity A W = W diag(A_j), and the Python loops the kernels were ported from.

Tolerances (relative to the largest value; measured 2026-12 on x86-64, one BLAS thread):
compiled kernel vs its numpy/Python port — the same operations in another order, measured
<= 2e-14 (1e-12 asserted; 1e-11 where a second call or output selection adds a basis
change, measured <= 8.4e-14); pruned vs full march — measured 0 (same arithmetic on the
kept states), 1e-12 asserted; any path vs ``forced_response`` — two exact FOH marches that
differ by their expm/basis rounding, measured <= 2.8e-13, 1e-10 asserted as in test_march.py.
"""

import functools

import control as ct
import numpy as np
import pytest
from scipy import linalg

from cascade_sim import _kernels
from cascade_sim import blockdiag as bd
from cascade_sim import statespace as ss
from cascade_sim.aero import make_source
from cascade_sim.config import model_from_dict
from cascade_sim.contact import RubMarcher, RubParameters
from cascade_sim.march import LinearMarcher, march, structural_keep
from cascade_sim.rotor import Rotor

from conftest import compressor_dict

needs_cc = pytest.mark.skipif(_kernels.library() is None, reason=f"no compiled kernels: {_kernels.status()}")


@functools.lru_cache(maxsize=None)  # the fits are the slow part: one per model for the whole module
def _rotor_sys(n=6, dofs=("bending", "torsion"), mist=True, lags=3):
    m = model_from_dict(compressor_dict(n, dofs=dofs, mist=mist))
    r = Rotor.from_model(m)
    if mist:
        r = r.with_mistuning(stiffness=np.linspace(-0.02, 0.02, n))
    fit = ss.fit_rotor_aero(r, make_source(m), "roger", lags, gust_k_max=8.0)
    return ss.rotor_statespace(r, fit), r


def _rel(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def _nearly_defective(eps=1e-12, seed=1):
    # Two Jordan-like pairs (eigenvalues split by eps, coupled by 1) inside lightly damped
    # oscillators: the eigenvector basis has a condition number ~1/eps (beyond the modal
    # path's limit of 1e10).
    rng = np.random.default_rng(seed)
    n = 12
    A = np.zeros((n, n))
    for i in range(4):
        w = 1.0 + 0.3 * i
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0, 1], [-w * w, -0.02 * w]]
    A[8:10, 8:10] = [[-0.5, 1.0], [0.0, -0.5 - eps]]
    A[10:12, 10:12] = [[-1.5, 1.0], [0.0, -1.5 + eps]]
    A[:8, 8:] += 0.05 * rng.standard_normal((8, 4))
    return ct.ss(A, rng.standard_normal((n, 2)), rng.standard_normal((3, n)), np.zeros((3, 2)))


def test_block_forms_are_similarities():
    # A W = W diag(A_j) to rounding for both forms, and coords() inverts W.
    rng = np.random.default_rng(0)
    sys = _nearly_defective()
    A = np.asarray(sys.A)
    for form in (bd.modal_form(A), bd.schur_form(A)):
        Bd = linalg.block_diag(*form.blocks)
        assert np.max(np.abs(A @ form.W - form.W @ Bd)) < 1e-12 * np.max(np.abs(A)) * max(1, np.max(np.abs(form.W)))
        M = rng.standard_normal((12, 3))
        # a backward-stable LU solve: error ≲ cond(W)·ε·‖M‖ (ε = 2.2e-16, a factor ~5 margin)
        assert np.max(np.abs(form.W @ form.coords(M) - M)) < 1e-15 * max(1.0, form.condition) * np.max(np.abs(M))
    # the modal basis of the near-Jordan pairs is ill-conditioned (~1/eps); Bavely-Stewart's is not
    assert bd.modal_form(A).condition > 1e7 and bd.schur_form(A).condition < 1e4


def test_schur_path_equals_forced_response():
    # An ill-conditioned eigenvector basis takes the Schur-based block-diagonal form, with the
    # same exactness as the modal path: forced_response to 1e-10 (both exact FOH, rounding only).
    sys = _nearly_defective()
    T = np.arange(801) * 0.05
    U = np.vstack([np.sin(0.7 * T), np.where(T > 3, 1.0, 0.0)])
    x0 = np.linspace(-1, 1, 12)
    res = march(sys, T, U, x0)
    assert res.info["path"] == "schur"
    ref = ct.forced_response(sys, T, U, X0=x0)
    assert _rel(res.outputs, ref.outputs) < 1e-10
    assert _rel(res.states, ref.states) < 1e-10
    # forcing the modal path on a well-conditioned system gives the same answer as Schur's
    good = ct.ss(np.asarray(sys.A)[:8, :8], np.asarray(sys.B)[:8], np.asarray(sys.C)[:, :8], np.zeros((3, 2)))
    ym, _ = LinearMarcher(good, 0.05).run(U, x0[:8])
    ys, _ = LinearMarcher(good, 0.05, max_condition=0.0).run(U, x0[:8])  # 0: always Schur
    assert _rel(ys, ym) < 1e-11


def test_structural_pruning_is_exact_reachability():
    # chain 0 → 1 → 2, state 3 feeds 2 but nothing reaches it, 4 is reached but observes nothing
    A = -np.eye(5)
    A[1, 0] = A[2, 1] = A[2, 3] = A[4, 0] = 1.0
    src = np.array([1, 0, 0, 0, 0], dtype=bool)
    assert structural_keep(A, src, None).tolist() == [True, True, True, False, True]
    obs = np.array([0, 0, 1, 0, 0], dtype=bool)
    assert structural_keep(A, src, obs).tolist() == [True, True, True, False, False]
    # and on a rotor: a force on blade 0 does not reach the gust lag states (driven by w only)
    sys, _ = _rotor_sys()
    B = np.asarray(sys.B)
    src = B[:, sys.input_labels.index("force_h[0]")] != 0
    keep = structural_keep(np.asarray(sys.A), src, None)
    assert 0 < keep.sum() < sys.nstates


@pytest.mark.parametrize("dofs,mist", [(("bending", "torsion"), True), (("torsion",), False)])
def test_pruned_requested_outputs_equal_the_full_march(dofs, mist):
    # Issue 12 item 7: dropping unreachable/unobservable states and forming only the requested
    # outputs changes nothing but rounding: 1e-12 relative against the full march (every state,
    # every output), and against forced_response to 1e-10 (a second exact method).
    sys, _ = _rotor_sys(dofs=dofs, mist=mist)
    dt = 2e-5
    T = np.arange(3001) * dt
    U = np.zeros((sys.ninputs, T.size))
    U[sys.input_labels.index(f"force_{'h' if 'bending' in dofs else 'alpha'}[1]")] = \
        np.where((T > 1e-3) & (T < 1.5e-3), 40.0 * np.sin(2000 * np.pi * (T - 1e-3)), 0.0)
    full = march(sys, T, U, return_states=True)
    want = ["blade_alpha[*]", "lift[2]"]
    part = march(sys, T, U, return_states=False, outputs=want)
    idx = [full.output_labels.index(n) for n in part.output_labels]
    assert part.states is None and len(idx) == 6 + 1  # six blades' α and one lift
    assert _rel(part.outputs, full.outputs[idx]) < 1e-12
    ref = ct.forced_response(sys, T, U)
    assert _rel(full.outputs, ref.outputs) < 1e-10


@needs_cc
@pytest.mark.parametrize("fused", [True, False])
def test_compiled_scan_equals_numpy_fallback(fused):
    # The C scan (sequential) and the chunk-parallel numpy scan are the same recurrence in a
    # different order of operations: rounding only (1e-12 relative; the lightly damped modes
    # grow rounding by at most the number of steps times ε).
    sys, _ = _rotor_sys(n=6, dofs=("bending", "torsion"))
    dt = 2e-5
    T = np.arange(2500) * dt
    U = np.zeros((sys.ninputs, T.size))
    n_in = 1 if fused else sys.ninputs  # > 8 active inputs: projection by GEMM, then the scan
    rng = np.random.default_rng(3)
    for i in range(n_in):
        U[i] = rng.standard_normal() * np.sin((1000 + 300 * i) * T)
    x0 = 1e-4 * rng.standard_normal(sys.nstates)
    m = LinearMarcher(sys, dt, block=97)  # blocks of time that do not divide the record
    yc, xc = m.run(U, x0)
    assert m.kernel == "compiled"
    with _kernels.disabled():
        yn, xn = m.run(U, x0)
        assert m.kernel == "numpy"
    assert _rel(yc, yn) < 1e-12 and _rel(xc, xn) < 1e-12
    # the Schur path through the same kernel
    ys, _ = LinearMarcher(sys, dt, max_condition=0.0).run(U, x0)
    assert _rel(ys, yc) < 1e-11  # both exact: rounding (amplified by the bases' conditions, ~1e5)


def test_fallback_when_the_compiler_fails(tmp_path, monkeypatch):
    # No usable compiler (CC points nowhere, empty cache): the kernels are unavailable, the status
    # says why, and the march runs on its numpy path with the exact result (forced_response, 1e-10
    # as in test_march.py) — what CI sees on a machine where the build fails.
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    monkeypatch.setenv("CASCADE_SIM_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(_kernels, "_state", {"lib": None, "tried": False, "reason": "", "disabled": False})
    assert _kernels.library() is None
    assert _kernels.status().startswith("build failed"), _kernels.status()
    s = ct.ss([[0, 1], [-4, -0.1]], [[0], [1]], [[1, 0]], [[0]])
    T = np.arange(400) * 0.01
    U = np.sin(T)[None]
    r = march(s, T, U)
    ref = ct.forced_response(s, T, U)
    assert r.info["kernel"] == "numpy"
    assert _rel(r.outputs, ref.outputs) < 1e-10


@needs_cc
def test_build_retries_without_clones_where_the_toolchain_refuses_them(tmp_path, monkeypatch):
    # A toolchain without target_clones/ifunc (an old GCC, musl), stood in for by a compiler
    # wrapper that fails unless -DCS_NO_CLONES is given: the library is built on the retry, says
    # so, and its modal kernel gives the numpy path's numbers (the same reference and bound as
    # test_compiled_scan_equals_numpy_fallback's: rounding).
    real = _kernels.c_compiler()
    cc = tmp_path / "cc-no-clones"
    cc.write_text("#!/bin/sh\ncase \" $* \" in *' -DCS_NO_CLONES '*) exec %s \"$@\";; esac\n"
                  "echo 'target_clones: not supported' >&2; exit 1\n" % real)
    cc.chmod(0o755)
    monkeypatch.setenv("CC", str(cc))
    monkeypatch.setenv("CASCADE_SIM_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(_kernels, "_state", {"lib": None, "tried": False, "reason": "", "disabled": False})
    assert _kernels.library() is not None and _kernels.status() == "compiled (no clones)"
    assert len(list((tmp_path / "cache").glob("cascade_kernels-*"))) == 1
    sys, _ = _rotor_sys(n=6, dofs=("bending", "torsion"), mist=True)
    dt, T = 1e-4, np.arange(300) * 1e-4
    U = np.random.default_rng(3).standard_normal((sys.ninputs, T.size))
    yc = march(sys, T, U).outputs
    with _kernels.disabled():
        yn = march(sys, T, U).outputs
    assert _rel(yc, yn) < 1e-11


@needs_cc
def test_kernel_library_is_cached_by_source_hash():
    # One build per source version: the library file name carries the hash, and loading again
    # reuses it (no rebuild).
    files = list(_kernels.cache_dir().glob("cascade_kernels-*"))
    assert files and all(len(f.stem.split("-")[1]) == 20 for f in files)


def _rub_setup(dofs, n=6, depth=(0.0, 2.5e-4, 2.5e-4)):
    sys, rotor = _rotor_sys(n=n, dofs=tuple(dofs), mist=len(dofs) == 2)
    rub = RubParameters.from_params({"rotor_speed": 6000.0, "blade_radius": 0.3, "zone_start": 10.0,
                                     "zone_extent": 40.0, "depth": list(depth), "depth_times": [0.0, 0.004, 0.01],
                                     "tip_clearance": 5e-5, "stiffness": 4e6, "damping": 0.05, "friction": 0.3,
                                     "slip_velocity": 0.1, "lean": 10.0, "contact_point": 0.5}, 45.0)
    return sys, rotor, rub


@needs_cc
@pytest.mark.parametrize("dofs", [("bending", "torsion"), ("torsion",)])
def test_compiled_rub_equals_python_loop(dofs):
    # Same algorithm (exact modal step, FOH contact force, Newton, onset split): the compiled loop
    # keeps one mode per conjugate pair and solves Newton over the blades in contact only, which
    # changes the order of operations — rounding only, 1e-11 relative over 600 steps with
    # dozens of contact onsets (each a split step) — and the same events at the same times.
    sys, rotor, rub = _rub_setup(dofs)
    dt = 1e-5
    T = np.arange(601) * dt
    U = np.zeros((sys.ninputs, T.size))
    U[sys.input_labels.index(f"force_{'h' if 'bending' in dofs else 'alpha'}[2]")] = 30 * np.sin(2500 * T)
    x0 = np.zeros(sys.nstates)
    x0[sys.state_labels.index(f"blade_{'h' if 'bending' in dofs else 'alpha'}[1]")] = 2e-5
    m = RubMarcher(sys, rotor, rub, dt)
    rp = m.run(T, U, x0, compiled=False)
    rc = m.run(T, U, x0, compiled=True)
    fn = rp.outputs[rp.output_labels.index("contact_normal[0]")]
    assert np.any(fn > 0) and len(rp.events) > 4
    assert _rel(rc.outputs, rp.outputs) < 1e-11 and _rel(rc.states, rp.states) < 1e-11
    assert [(e["kind"], e["blade"]) for e in rc.events] == [(e["kind"], e["blade"]) for e in rp.events]
    assert np.allclose([e["time"] for e in rc.events], [e["time"] for e in rp.events], rtol=0, atol=1e-15)
    # requested outputs, no states
    want = [sys.output_labels.index(f"lift[{i}]") for i in range(3)]
    rq = m.run(T, U, x0, outputs=want, states=False)
    assert rq.states is None and rq.output_labels[:3] == ["lift[0]", "lift[1]", "lift[2]"]
    assert _rel(rq.outputs[:3], rp.outputs[want]) < 1e-11


@needs_cc
def test_travelling_wave_march_compiled_equals_numpy():
    # A tuned rotor marches its complex wave modes through the same compiled scan (2×2 rotation
    # blocks on Re z, Im z) or the numpy chunk scan: rounding only (1e-12), and both equal the
    # physical-coordinate march (1e-10, as test_march.py's travelling-wave test).
    from cascade_sim.march import CirculantMarcher

    sys, _ = _rotor_sys(n=6, dofs=("bending", "torsion"), mist=False)
    dt = 2e-5
    T = np.arange(1500) * dt
    U = np.zeros((sys.ninputs, T.size))
    U[sys.input_labels.index("force_alpha[2]")] = 20 * np.sin(3000 * T)
    x0 = 1e-4 * np.random.default_rng(5).standard_normal(sys.nstates)
    m = CirculantMarcher(sys, 6, dt)
    yc, xc = m.run(U, x0)
    assert m.kernel == "compiled"
    with _kernels.disabled():
        yn, xn = m.run(U, x0)
    assert _rel(yc, yn) < 1e-12 and _rel(xc, xn) < 1e-12
    yl, _ = LinearMarcher(sys, dt).run(U, x0)
    assert _rel(yc, yl) < 1e-10


@needs_cc
def test_compiled_rub_can_be_interrupted():
    # Ctrl-C between compiled chunks (here raised by the progress callback after the first one)
    # stops the run with what was computed, flagged, as the Python loop does.
    sys, rotor, rub = _rub_setup(("bending", "torsion"))
    dt = 1e-5
    T = np.arange(1201) * dt
    U = np.zeros((sys.ninputs, T.size))

    def progress(k, n):
        raise KeyboardInterrupt

    res = RubMarcher(sys, rotor, rub, dt).run(T, U, np.zeros(sys.nstates), progress=progress, compiled=True)
    assert res.interrupted and res.events[-1]["kind"] == "interrupted"
    assert res.time.size == 513 and res.outputs.shape[1] == 513  # the first chunk of 512 steps
