"""Exact time marching of linear state-space systems (and, in :mod:`cascade_sim.timedomain.contact`,
of the rub contact closed around them).

For ẋ = Ax + Bu, y = Cx + Du on a uniform grid t_k = kΔ, the exact solution with
an input held constant over each step (ZOH) or varying linearly between samples
(FOH, "triangle hold") is::

    x_{k+1} = Φ x_k + Γ₀ u_k + Γ₁ (u_{k+1} - u_k)          (Γ₁ = 0 for ZOH inputs)
    Φ = e^{AΔ},  Γ₀ = ∫₀^Δ e^{Aτ} dτ B,  Γ₁ = (1/Δ) ∫₀^Δ e^{A(Δ-τ)} τ dτ B

all read off one matrix exponential of the block matrix
[[AΔ, BΔ, 0], [0, 0, I], [0, 0, 0]] (Van Loan 1978).  FOH on every input is what
``control.forced_response`` does, so the two agree to rounding error.

The recurrence is solved in a real block-diagonal basis of A (:class:`LinearMarcher`,
:mod:`cascade_sim.timedomain.blockdiag`): the real eigenvector form (1×1 blocks for real modes,
2×2 for complex pairs) or, when the eigenvector basis is ill-conditioned (a nearly
defective A), a Schur-based block diagonalisation (Bavely-Stewart) with small dense
blocks for the clusters — the same scan either way (a semisimple eigenvalue repeated
exactly, as the complex-pole realisation's padding pole is, keeps the modal form: its
eigenspace is found directly).  Before that, states no active input reaches and no
requested output observes are dropped (exact, on the sparsity of A), and for outputs only
the lag combinations nothing reads (:mod:`cascade_sim.timedomain.observability`); after
it, from a zero start, the modal blocks no input reaches (to rounding, after rotating each
repeated eigenvalue's blocks onto the inputs) are dropped too.  The scan runs in a
compiled kernel fused with the input projection (:mod:`cascade_sim._kernels`, numpy fallback;
a modal form in the split layout ``cs_scan_modal`` vectorises over the modes: the first
coordinates of the 2×2 blocks, their second ones, then the 1×1 blocks), and the requested
outputs, with the feedthrough (the inputs kept beside the modes), are formed per block of time
by one real GEMM, y = [CW D]·[r; u].  Python loops over blocks of time only.  A tuned rotor
is marched in travelling-wave coordinates instead (:mod:`cascade_sim.timedomain.circulant`,
:class:`CirculantMarcher`, served from here too); :func:`make_marcher` picks it when it applies.

Set-up cost (issue 26): one eigen-decomposition (LAPACK ``dgeev``) of what remains after the
pruning is the floor; around it the pruning works on a sparsity graph kept per marcher, the
observability projection in pieces (T never formed), the step factors in closed form for all
blocks at once.
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import control as ct
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _kernels
# HOLDS, discretize, phi_factors: also served as march.* (lpv, tests)
from ..discrete import HOLDS, discretize, holds, phi_factors  # noqa: F401
from ..errors import MarchError
from ..io_utils import atomic_path, write_atomic
from . import blockdiag as bd
from .observability import lag_groups, observed_blocks, project_blocks, times_basis
# the tuned rotor's travelling-wave march; its names are served from here too (march.CirculantMarcher)
from .circulant import CirculantMarcher, circulant_blocks  # noqa: F401




# ============================================================================ result
@dataclass
class Result:
    """A time history, in python-control's layout.

    Attributes
    ----------
    time : ndarray (n_times,)
    outputs : ndarray (n_outputs, n_times)
    output_labels : list of str
    states : ndarray (n_states, n_times) or None
    state_labels : list of str
    inputs : ndarray (n_inputs, n_times) or None
    input_labels : list of str
    events : list of dict
        Contact onsets and releases, interruptions, ... (``{"time", "kind", ...}``).
    interrupted : bool
        True if the run was stopped early (Ctrl-C); the arrays hold what was computed.
    """

    time: NDArray[np.float64]
    outputs: NDArray[np.float64]
    output_labels: list[str]
    states: NDArray[np.float64] | None = None
    state_labels: list[str] = field(default_factory=list)
    inputs: NDArray[np.float64] | None = None
    input_labels: list[str] = field(default_factory=list)
    events: list[dict] = field(default_factory=list)
    interrupted: bool = False
    info: dict = field(default_factory=dict)

    def output(self, name: str) -> NDArray[np.float64]:
        """One output signal by name."""
        try:
            return self.outputs[self.output_labels.index(name)]
        except ValueError:
            raise MarchError(f"no output named {name!r}; outputs are {self.output_labels[:8]}...") from None

    def select(self, patterns: Sequence[str]) -> "Result":
        """Keep the outputs whose names match any of the glob ``patterns`` (e.g. ``blade[*].h``)."""
        keep = select_outputs(self.output_labels, patterns)
        return Result(self.time, self.outputs[keep], [self.output_labels[i] for i in keep], self.states,
                      self.state_labels, self.inputs, self.input_labels, self.events, self.interrupted,
                      dict(self.info))

    def to_csv(self, path: str | Path) -> Path:
        """CSV with a ``time`` column then one column per output, named as the signal.

        Written to a temporary file and renamed; an interrupted run is marked in a
        leading ``# interrupted`` comment line.
        """
        header = ",".join(["time"] + self.output_labels)
        data = np.column_stack([self.time, self.outputs.T])
        lines = []
        if self.interrupted:
            lines.append(f"# interrupted at t = {self.time[-1]:.9g} s")
        lines.append(header)
        # one %-format per row over Python floats: the same text as f"{v:.17g}" per value
        # (tests/test_march.py), cheaper than formatting numpy scalars one by one
        fmt = ",".join(["%.17g"] * data.shape[1])
        body = "\n".join([fmt % tuple(row) for row in data.tolist()])
        return write_atomic(Path(path), "\n".join(lines) + "\n" + body + "\n")

    def to_npz(self, path: str | Path) -> Path:
        """NumPy archive with time, outputs, labels and the interrupted flag (temp file + rename)."""
        path = Path(path)
        with atomic_path(path, suffix=".npz") as tmp:
            np.savez(tmp, time=self.time, outputs=self.outputs, output_labels=np.array(self.output_labels),
                     interrupted=self.interrupted)
        return path


def _glob(pattern: str) -> str:
    """Glob over signal names where ``[*]`` means any index (brackets are literal otherwise)."""
    out = []
    i = 0
    while i < len(pattern):
        c = pattern[i]
        if c == "[":
            j = pattern.find("]", i)
            inner = pattern[i + 1:j] if j > 0 else ""
            out.append("[[]" + (inner if inner else "") + "[]]")
            i = j + 1 if j > 0 else i + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


# ============================================================================ discretisation
# ============================================================================ linear march
def _check_grid(T: ArrayLike) -> tuple[NDArray, float]:
    T = np.asarray(T, dtype=float)
    if T.ndim != 1 or T.size < 2 or not np.all(np.isfinite(T)):
        raise MarchError("the time grid must be a finite 1-D array of at least two points")
    dt = T[1] - T[0]
    if dt <= 0 or np.max(np.abs(np.diff(T) - dt)) > 1e-9 * max(dt, abs(T[-1])):
        raise MarchError(f"the time grid must be uniform and increasing (step {dt:g})")
    return T, float(dt)


#: systems up to this many states keep their sparsity graph dense (float32: exact counts below
#: 2²⁴; a 648-state rotor's graph, 1.7 MB, is built ~10× faster than a CSR matrix), larger sparse
DENSE_GRAPH_MAX = 2048


def sparsity_graph(A: NDArray) -> tuple:
    """The graph of :func:`structural_keep` (j → i when A_ij ≠ 0) and its transpose.

    Parameters
    ----------
    A : ndarray (n, n)

    Returns
    -------
    (G, Gᵀ)
        Matrices with (G @ f) > 0 exactly where a state with f > 0 reaches, G_ij = [A_ij ≠ 0]
        (dense float32 up to :data:`DENSE_GRAPH_MAX` states, else CSR).
    """
    if A.shape[0] <= DENSE_GRAPH_MAX:
        G = (A != 0).astype(np.float32)
        return G, G.T
    from scipy import sparse

    G = sparse.csr_matrix((A != 0).astype(np.float32))
    return G, G.T.tocsr()


def structural_keep(A: NDArray, sources: NDArray, observed: NDArray | None, graph: tuple | None = None) -> NDArray:
    """States that matter exactly: reachable from ``sources`` (boolean, states driven by an
    active input or a nonzero initial value) through the sparsity graph of A (j → i when
    A_ij ≠ 0), and, if ``observed`` is given, from which an observed state is reachable.

    States outside stay identically zero (unreachable) or never reach an output
    (unobservable): dropping them is exact, not a truncation.  ``graph``: A's
    :func:`sparsity_graph`, if already built.
    """
    G, GT = sparsity_graph(A) if graph is None else graph
    keep = _closure(G, sources)
    if observed is not None:
        keep &= _closure(GT, observed)
    return keep


def _sub(M: NDArray, rows: NDArray, cols: NDArray) -> NDArray:
    """M[np.ix_(rows, cols)], by two takes (~5× cheaper for a 432 × 432 block of 648 × 648)."""
    return M.take(rows, axis=0).take(cols, axis=1)


def _closure(G, start: NDArray) -> NDArray:
    reach = start.copy()
    frontier = start.copy()
    while frontier.any():
        new = (G @ frontier.astype(np.float32)) > 0
        frontier = new & ~reach
        reach |= new
    return reach


_FORMS: "dict[tuple, object]" = {}

#: the largest condition number of the eigenvector basis the modal path accepts (above it: Schur)
MODAL_MAX_CONDITION = 1e10


def block_form(A: NDArray, max_condition: float = MODAL_MAX_CONDITION) -> "bd.BlockForm | None":
    """The real block-diagonal form of A the march uses (:mod:`cascade_sim.timedomain.blockdiag`),
    cached by the bytes of A: modal when the eigenvector basis is well conditioned, else the
    Schur-based form (its ``reason`` says why).

    Parameters
    ----------
    A : ndarray (n, n)
    max_condition : float
        Largest accepted estimate of cond₁(V) for the modal form.

    Returns
    -------
    BlockForm or None
        ``kind`` "modal" (A = W diag(1×1, 2×2 blocks) W⁻¹) or "schur"; None for n = 0.
    """
    import hashlib

    key = (hashlib.sha1(np.ascontiguousarray(A).tobytes()).hexdigest(), A.shape, float(max_condition))
    form = _FORMS.get(key)
    if form is None:
        form = bd.modal_form(A) if A.shape[0] else None
        if form is not None and not form.condition <= max_condition:
            why = form.reason or f"the eigenvector basis has condition {form.condition:.3g} > {max_condition:.3g}"
            form = bd.schur_form(A)
            form.reason = why
        _FORMS[key] = form
        while len(_FORMS) > 8:
            _FORMS.pop(next(iter(_FORMS)))
    return form


class LinearMarcher:
    """Exact marcher of one continuous-time system on one step size.

    The state equation is put in a real block-diagonal form A = W diag(A_j) W⁻¹
    (:mod:`cascade_sim.timedomain.blockdiag`: the real eigenvector form, 1×1 and 2×2 blocks, or —
    for an ill-conditioned eigenvector basis — a Schur-based block diagonalisation), so
    that the exact step (module docstring) is r_{k+1} = Φ r_k + G₀u_k + G₁(u_{k+1}-u_k)
    with Φ = diag(e^{A_jΔ}) and G = diag(F_j) W⁻¹B.  Per call of :meth:`run`, states
    that no active input (or initial value) reaches and that no requested output
    observes are dropped first (exact, on the sparsity of A); the decomposition of what
    remains is cached (per system matrix) and the step factors per (Δt, hold, inputs).
    The scan, fused with the input projection, runs in a compiled kernel
    (:mod:`cascade_sim._kernels`; a numpy fallback gives the same result), and the
    requested outputs are formed per time block by one real GEMM, y = (CW) r + Du.

    Attributes
    ----------
    path : str
        "modal" or "schur" — the form used by the last :meth:`run` (also in ``info``).
    reason : str
        Why the last run took the Schur form (a defective repeated eigenvalue, the basis's
        condition), empty on the modal path.
    marched : int
        Coordinates the last run marched: after the structural pruning and (outputs only)
        the unobserved lag combinations (:mod:`~cascade_sim.timedomain.observability`), the
        modal blocks no input reaches from a zero start (to rounding:
        :func:`~cascade_sim.timedomain.blockdiag.reached_blocks`, e.g. the complex-pole
        realisation's padding poles) are dropped too.
    """

    def __init__(self, sys: ct.StateSpace, dt: float, hold: str | Sequence[str] = "foh",
                 max_condition: float = MODAL_MAX_CONDITION, block: int | None = None):
        if not sys.isctime():
            raise MarchError("only continuous-time systems are marched here")
        if not dt > 0:
            raise MarchError(f"time step must be > 0, got {dt!r}")
        self.sys = sys
        self.dt = float(dt)
        self.block = block
        self.max_condition = float(max_condition)
        self.A, self.B = np.asarray(sys.A, dtype=float), np.asarray(sys.B, dtype=float)
        self.C, self.D = np.asarray(sys.C, dtype=float), np.asarray(sys.D, dtype=float)
        self.holds = holds(hold, self.B.shape[1])
        self._plans: dict = {}
        self._groups: dict = {}  # observability.lag_groups per structurally kept set
        self._graph = None  # sparsity_graph(A), built at the first prepare
        self._keeps: dict = {}  # structural_keep per (sources, observed)
        self.path = "modal"
        self.reason = ""
        self.marched = 0
        self.kernel = "none"

    @property
    def modal(self) -> bool:
        """True if the last run used the eigenvector (modal) form."""
        return self.path == "modal"

    # ------------------------------------------------------------------ set-up
    def _plan(self, keep: NDArray, active: NDArray, x0_zero: bool = True, outputs: NDArray | None = None):
        key = (keep.tobytes(), active.tobytes(), x0_zero, None if outputs is None else outputs.tobytes())
        plan = self._plans.get(key)
        if plan is not None:
            return plan

        idx = np.flatnonzero(keep)
        Ak, Bk = _sub(self.A, idx, idx), _sub(self.B, idx, active)
        # outputs only: the unobserved combinations of lag groups are removed exactly (x = T x_r,
        # T kept in pieces: observability.observed_blocks)
        tb = None
        if outputs is not None and idx.size:
            groups = self._groups.get(keep.tobytes())
            if groups is None:
                groups = self._groups[keep.tobytes()] = lag_groups(Ak)
                while len(self._groups) > 8:
                    self._groups.pop(next(iter(self._groups)))
            tb = observed_blocks(Ak, _sub(self.C, outputs, idx), groups) if groups else None
        if tb is not None:
            Ak, Bk = project_blocks(Ak, Bk, tb)
            Ak = np.ascontiguousarray(Ak)
        form = block_form(Ak, self.max_condition) if idx.size else None
        if form is None:
            plan = {"idx": idx, "form": None}
        else:
            Bt = form.coords(Bk)  # W⁻¹B: an LU solve, no inverse
            # from a zero start, modes no input reaches (to rounding) stay zero: not marched; the
            # blocks of one repeated eigenvalue are first rotated so that the inputs reach few of them
            full = form
            if x0_zero:
                full, Bt = bd.rotate_groups(form, Bt)
                blocks = bd.reached_blocks(full, Bt, self.dt)
            else:
                blocks = np.arange(form.sizes.size)
            sub = bd.sub_form(full, blocks)
            cols = bd.block_columns(full.off, blocks)
            Bt = Bt[cols]
            zoh = self.holds[active] == "zoh"
            phi, poff, G0, G1, Phi = bd.step_inputs(sub, self.dt, Bt, zoh)
            G = np.hstack([G0, G1])
            split = None
            if form.kind == "modal":
                # the split layout of the modal kernel (cs_scan_modal): the first coordinates of the
                # 2×2 blocks, their second ones, then the 1×1 blocks; cols, W and G in that order
                two = sub.sizes == 2
                s0, p2 = sub.off[:-1], poff[two]
                order = np.concatenate([s0[two], s0[two] + 1, s0[~two]])
                phis = np.concatenate([phi[p2], phi[p2 + 1], phi[p2 + 2], phi[p2 + 3], phi[poff[~two]]])
                cols, G = cols[order], G[order]
                split = {"n2": int(np.sum(two)), "n1": int(np.sum(~two)), "phi": np.ascontiguousarray(phis),
                         "order": order, "inv": np.argsort(order), "Gc": np.ascontiguousarray(G.T)}
            # W in the reduced coordinates; C·T·W per output set in run (T never formed)
            plan = {"idx": idx, "form": form, "cols": cols, "W": full.W.take(cols, axis=1),
                    "T": tb, "x0_zero": x0_zero, "split": split,
                    "Phi": Phi, "phi": phi, "poff": poff, "off": sub.off,
                    "G": np.ascontiguousarray(G), "off32": sub.off.astype(np.int32)}
        self._plans[key] = plan
        if len(self._plans) > 16:
            self._plans.pop(next(iter(self._plans)))
        return plan

    def prepare(self, active: NDArray, x0: NDArray | None = None, return_states: bool = False,
                outputs: Sequence[int] | None = None) -> dict:
        """The set-up of a run (pruning, decomposition, step factors) for the inputs ``active``
        (indices of the nonzero ones), without marching; :meth:`run` calls it and reuses it."""
        n = self.A.shape[0]
        active = np.asarray(active, dtype=int)
        out_idx = np.arange(self.C.shape[0]) if outputs is None else np.asarray(outputs, dtype=int)
        x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
        sources = np.any(self.B[:, active] != 0, axis=1) | (x0 != 0)
        observed = None if return_states else np.any(self.C[out_idx] != 0, axis=0)
        kkey = (sources.tobytes(), None if observed is None else observed.tobytes())
        keep = self._keeps.get(kkey)
        if keep is None:
            if n and self._graph is None:
                self._graph = sparsity_graph(self.A)
            keep = structural_keep(self.A, sources, observed, self._graph) if n else np.zeros(0, dtype=bool)
            self._keeps[kkey] = keep
            while len(self._keeps) > 16:
                self._keeps.pop(next(iter(self._keeps)))
        return self._plan(keep, active, not np.any(x0[keep] != 0), None if return_states else out_idx)

    # ------------------------------------------------------------------ run
    def run(self, U: NDArray, x0: NDArray | None = None, return_states: bool = True,
            outputs: Sequence[int] | None = None) -> tuple[NDArray, NDArray | None]:
        """Outputs (n_req, n_t) and, if asked, states (n_states, n_t) for samples U (n_in, n_t).

        Parameters
        ----------
        U : ndarray (n_inputs, n_t)
        x0 : ndarray (n_states,), optional
        return_states : bool
            Form every state (x = W r, an n × n GEMM per block of time).
        outputs : sequence of int, optional
            Indices of the outputs wanted (default all), returned in that order.
        """

        n = self.A.shape[0]
        U = np.asarray(U, dtype=float)
        nt = U.shape[1]
        out_idx = np.arange(self.C.shape[0]) if outputs is None else np.asarray(outputs, dtype=int)
        x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
        active = np.flatnonzero(np.any(U != 0, axis=1))
        plan = self.prepare(active, x0, return_states, out_idx)
        idx, form = plan["idx"], plan["form"]
        # time-major: each block of time is one contiguous GEMM output (every row is written below)
        Yt = np.empty((nt, out_idx.size)) if form is not None else np.zeros((nt, out_idx.size))
        X = np.zeros((n, nt)) if return_states else None
        if form is not None:
            self.path = form.kind
            self.reason = form.reason
            Wk, cols = plan["W"], plan["cols"]
            nk = cols.size
            self.marched = nk
            cws = plan.setdefault("CW", {})  # C W per requested output set (an n_req × n × n GEMM)
            CW = cws.get(out_idx.tobytes())
            if CW is None:
                Ck = _sub(self.C, out_idx, idx)
                CW = cws[out_idx.tobytes()] = (Ck if plan["T"] is None else times_basis(Ck, plan["T"])) @ Wk
                while len(cws) > 4:
                    cws.pop(next(iter(cws)))
            if plan["x0_zero"]:
                r = np.zeros(nk)
            else:
                xk = x0[idx] if plan["T"] is None else times_basis(x0[idx][None, :], plan["T"])[0]
                r = np.ascontiguousarray(form.coords(xk[:, None])[cols, 0])
            Ua = U[active]
            Vt = np.empty((nt - 1, 2 * active.size))  # time-major [u_k, u_{k+1} - u_k]
            Vt[:, :active.size] = Ua[:, :-1].T
            Vt[:, active.size:] = np.diff(Ua, axis=1).T
            G = plan["G"]
            lib = _kernels.library()
            self.kernel = "compiled" if lib is not None else "numpy"
            fused = G.shape[1] <= 16
            block = self.block or (max(32, min(2048, (1 << 17) // max(nk, 1))) if lib is not None else 1024)
            Yt[0] = CW @ r
            CWt = np.ascontiguousarray(CW.T)
            # the feedthrough D u, added block by block while the block is in cache (time-major)
            Dt = _sub(self.D, out_idx, active).T if active.size else None
            Ut = np.ascontiguousarray(Ua.T) if Dt is not None and np.any(Dt) else None
            if Ut is not None:
                Yt[0] += Ut[0] @ Dt
            if return_states:
                X[idx, 0] = Wk @ r
            split = plan["split"] if lib is not None else None
            # the modal kernel keeps the inputs of the feedthrough beside the states in its buffer,
            # so that one GEMM forms y = CW r + D u per block of time
            aug = split is not None and Ut is not None
            Rbuf = np.empty((min(block, nt - 1), nk + (active.size if aug else 0))) if lib is not None else None
            if aug:
                CWt = np.ascontiguousarray(np.vstack([CWt, Dt]))
            if lib is not None:  # the pointers of the fixed arrays, once (ctypes' .data costs ~10 µs)
                P = _kernels.ptr
                p_r, p_R, p_G, p_V = P(r), P(Rbuf), P(G), P(Vt)
                row_v = Vt.strides[0]
                if split is not None:  # the modal kernel, vectorised over the modes (split layout)
                    work = np.empty(nk)
                    fixed = (split["n2"], split["n1"], P(split["phi"]))
                    tail = (p_r, p_R, Rbuf.shape[1], P(work))
                    p_G = P(split["Gc"])
                else:
                    fixed = (nk, len(plan["Phi"]), P(plan["off32"]), P(plan["phi"]), P(plan["poff"]))
            for k0 in range(0, nt - 1, block):
                k1 = min(k0 + block, nt - 1)
                s = k1 - k0
                if lib is not None:
                    R = Rbuf[:s]
                    if split is not None and fused:  # Vt is C-contiguous: block k0's rows start k0 rows in
                        lib.cs_scan_modal(*fixed, G.shape[1], p_G, p_V + k0 * row_v, s, *tail)
                    elif split is not None:
                        Wb = np.ascontiguousarray(Vt[k0:k1] @ G.T)
                        lib.cs_scan_modal(*fixed, 0, None, P(Wb), s, *tail)
                    elif fused:
                        lib.cs_scan(*fixed, G.shape[1], p_G, p_V + k0 * row_v, s, p_r, p_R)
                    else:
                        Wb = np.ascontiguousarray(Vt[k0:k1] @ G.T)
                        lib.cs_scan(*fixed, 0, None, P(Wb), s, p_r, p_R)
                elif plan["split"] is not None:  # the block scan in block order, back to the split layout
                    sp = plan["split"]
                    R = bd.scan_numpy(plan["off"], plan["Phi"], (Vt[k0:k1] @ G.T)[:, sp["inv"]], r[sp["inv"]])
                    R = R[:, sp["order"]]
                    r = R[-1].copy()
                else:
                    R = bd.scan_numpy(plan["off"], plan["Phi"], Vt[k0:k1] @ G.T, r)
                    r = R[-1].copy()
                Yb = Yt[k0 + 1:k1 + 1]
                if aug:
                    R[:, nk:] = Ut[k0 + 1:k1 + 1]
                np.matmul(R, CWt, out=Yb)  # one real GEMM per block of time
                if Ut is not None and not aug:
                    Yb += Ut[k0 + 1:k1 + 1] @ Dt
                if return_states:
                    X[idx, k0 + 1:k1 + 1] = Wk @ R[:, :nk].T
            return Yt.T, X
        if active.size:
            Dt = _sub(self.D, out_idx, active).T
            if np.any(Dt):
                Yt += U[active].T @ Dt  # time-major, contiguous
        return Yt.T, X


def march(sys: ct.StateSpace, T: ArrayLike, U: ArrayLike | None = None, x0: ArrayLike | None = None,
          hold: str | Sequence[str] = "foh", return_states: bool = True,
          outputs: Sequence[str] | None = None) -> Result:
    """Exact linear response of ``sys`` on a uniform grid (see module docstring).

    Parameters
    ----------
    sys : control.StateSpace (continuous time)
    T : array_like (n_t,), uniform
    U : array_like (n_inputs, n_t), optional (zero input by default)
    x0 : array_like (n_states,), optional
    hold : "foh" (default, as ``control.forced_response``), "zoh", or one per input.
    return_states : bool
        Form the states (else ``.states`` is None and only the outputs are computed).
    outputs : sequence of str, optional
        Glob patterns of the outputs wanted (``blade_h[*]``); default every output.  Only
        these are formed, and states that reach none of them are not marched (exact).

    Returns
    -------
    Result
        ``.time``, ``.outputs`` (n_req, n_t), ``.states`` (n_states, n_t) or None.
    """
    T, dt = _check_grid(T)
    ninp = sys.ninputs
    if U is None:
        U = np.zeros((ninp, T.size))
    U = np.atleast_2d(np.asarray(U, dtype=float))
    if U.shape != (ninp, T.size):
        raise MarchError(f"inputs must have shape (n_inputs, n_times) = ({ninp}, {T.size}), got {U.shape}")
    if not np.all(np.isfinite(U)):
        raise MarchError("inputs contain NaN or inf")
    marcher = LinearMarcher(sys, dt, hold)
    labels = list(sys.output_labels)
    idx = select_outputs(labels, outputs)
    Y, X = marcher.run(U, x0, return_states, idx)
    return Result(T, Y, [labels[i] for i in idx], X, list(sys.state_labels), U, list(sys.input_labels),
                  info={"dt": dt, "modal": marcher.modal, "path": marcher.path, "kernel": marcher.kernel,
                        "path_reason": marcher.reason, "states_marched": marcher.marched})


def select_outputs(labels: Sequence[str], patterns: Sequence[str] | None) -> list[int]:
    """Indices of the output ``labels`` matching any of the glob ``patterns`` (all if None)."""
    if patterns is None:
        return list(range(len(labels)))
    keep = [i for i, n in enumerate(labels) if any(fnmatch.fnmatchcase(n, _glob(p)) for p in patterns)]
    if not keep:
        raise MarchError(f"no output matches {list(patterns)}; outputs are {list(labels)[:8]}...")
    return keep


def make_marcher(sys: ct.StateSpace, dt: float, hold: str | Sequence[str] = "foh", n_blades: int | None = None):
    """The fastest exact marcher for ``sys``: :class:`CirculantMarcher` for a tuned rotor (one
    hold for every input), else :class:`LinearMarcher`."""
    if n_blades and n_blades > 1 and isinstance(hold, str):
        structure = circulant_blocks(sys, n_blades)
        if structure is not None:
            try:
                return CirculantMarcher(sys, n_blades, dt, hold, structure)
            except MarchError:
                pass
    return LinearMarcher(sys, dt, hold)
