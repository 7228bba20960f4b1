"""Manufacturing scatter on a mistuning pattern (seed eq.92, Figs 15-16): the worst
arrangement of errors, the degradation curve, Monte Carlo (serial or on Dask) and
parameter sweeps of many patterns."""

from __future__ import annotations

import math
import os
import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Callable, Iterator, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import optimize

from ..aero.source import AeroSource
from ..errors import AnalysisError, ModelError
from ..rotor import Rotor
from .forced import ForcedKernel, whitehead_bound
from .kernel import StabilityKernel
from .patterns import apply_errors, check_count, check_kind, check_positive, check_rms


# ============================================================================ sensitivity (eq.92)
@dataclass
class WorstCase:
    """Worst arrangement of mistuning errors of a given RMS (eq.92, :func:`worst_case_errors`).

    Attributes
    ----------
    rms : float
        The RMS of the errors, sqrt((1/N) Σ e_i²) (over 2N errors for ``kind="both"``).
    errors : ndarray (N,) or (2N,)
        The worst errors e, of exactly that RMS (``"both"``: the mass errors, then the
        stiffness errors).
    margin : float
        The stability margin min_i ζ_i of base + errors.
    nominal_margin : float
        The margin of the base pattern alone.
    kind : {"mass", "stiffness", "both"}
        What the errors perturb.
    """

    rms: float
    errors: NDArray[np.float64]
    margin: float
    nominal_margin: float
    kind: str


def worst_case_errors(kernel: StabilityKernel, base_mass: ArrayLike | None, base_stiffness: ArrayLike | None,
                      rms: float, kind: str = "mass", starts: int = 8, seed: int = 0) -> WorstCase:
    """The arrangement of errors e (RMS ``rms``) that lowers the margin most (eq.92).

    ε̃ = ε_specified + e;  minimise min_i ζ_i(ε̃)  subject to (1/N) Σ e_i² = rms²  (SLSQP with
    analytic gradients of the least stable mode).  Starts: the first-order worst direction of
    each of the three least stable modes (the negative gradient projected on the sphere)
    and random directions.  For ``kind="both"`` the RMS is over the 2N errors.

    Parameters
    ----------
    kernel : StabilityKernel
        The rotor's stability kernel (ζ_i of any pattern).
    base_mass, base_stiffness : array_like (N,) or None
        The specified pattern ε, δ (None: tuned).
    rms : float
        The RMS of the errors (a relative deviation, e.g. 0.005).
    kind : {"mass", "stiffness", "both"}
        Which of ε, δ the errors add to.
    starts : int
        Number of optimisation starts (the gradient directions first, then random ones).
    seed : int
        Seed of the random starts.

    Returns
    -------
    WorstCase
        The errors of the lowest margin found and that margin.

    Raises
    ------
    ModelError
        Every arrangement tried makes a blade's mass or stiffness non-positive.
    """
    starts = check_count(starts, "starts", "optimisation starts")
    r = check_rms(rms)
    kind = check_kind(kind)
    N = kernel.n_blades
    eps0 = np.zeros(N) if base_mass is None else np.asarray(base_mass, dtype=float)
    dlt0 = np.zeros(N) if base_stiffness is None else np.asarray(base_stiffness, dtype=float)
    nominal = kernel.margin(eps0, dlt0)
    nv = N * (2 if kind == "both" else 1)
    if r == 0:
        return WorstCase(0.0, np.zeros(nv), nominal, nominal, kind)
    R = r * math.sqrt(nv)

    def compose(e):
        eps, dlt = apply_errors(eps0, dlt0, np.atleast_2d(e), kind)
        return eps[0], dlt[0]

    def zg(e):
        z, dm, dk, _ = kernel.sensitivities(*compose(e))
        g = {"mass": dm, "stiffness": dk}.get(kind)
        if g is None:
            g = np.hstack([dm, dk])
        return z, g

    z, g = zg(np.zeros(nv))
    order = np.argsort(z)
    rng = np.random.default_rng(seed)
    x_starts = []
    for i in order[:3]:
        v = -g[i]
        if np.linalg.norm(v) > 1e-12 * max(1.0, np.abs(g).max()):
            x_starts.append(R * v / np.linalg.norm(v))
    while len(x_starts) < starts:
        v = rng.standard_normal(nv)
        x_starts.append(R * v / np.linalg.norm(v))

    zs = 1.0 / max(abs(nominal), 1e-3)

    def f(e):
        z, _ = zg(e * R)
        return zs * z.min()

    def fj(e):
        z, g = zg(e * R)
        return zs * g[np.argmin(z)] * R

    con = {"type": "eq", "fun": lambda e: np.sum(e * e) - 1.0, "jac": lambda e: 2 * e}
    best = (np.inf, x_starts[0])
    for xs in x_starts:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = optimize.minimize(f, xs / R, jac=fj, constraints=[con], method="SLSQP",
                                    options={"maxiter": 200, "ftol": 1e-13})
        e = res.x / np.linalg.norm(res.x) * R
        for cand in (e, xs):  # the optimum, and the start itself (keep the lowest margin seen)
            try:
                m = kernel.margin(*compose(cand))
            except ModelError:
                continue
            if m < best[0]:
                best = (float(m), cand)
    if not np.isfinite(best[0]):
        raise ModelError(f"rms = {r:g}: every error arrangement tried makes a blade's mass or stiffness "
                         f"non-positive (expected errors well below 100 %)")
    return WorstCase(r, best[1], best[0], nominal, kind)


def degradation_curve(kernel: StabilityKernel, base_mass: ArrayLike | None, base_stiffness: ArrayLike | None,
                      rms_levels: ArrayLike, kind: str = "mass", samples: int = 400, seed: int = 0,
                      starts: int = 6) -> dict:
    """Margin versus the RMS of manufacturing errors on a pattern (the seed's Figs 15-16).

    For each RMS level: the worst case (:func:`worst_case_errors`) and the Monte Carlo
    distribution over ``samples`` normal error draws (mean, 5 % and 50 % quantiles,
    probability of a margin below zero).

    Parameters
    ----------
    kernel : StabilityKernel
        The rotor's stability kernel.
    base_mass, base_stiffness : array_like (N,) or None
        The specified pattern ε, δ (None: tuned).
    rms_levels : array_like
        The RMS levels of the errors.
    kind : {"mass", "stiffness", "both"}
        What the errors perturb.
    samples : int
        Monte Carlo draws per level (e_i independent normal, standard deviation the level).
    seed : int
        Seed of the draws (level i: child i of ``SeedSequence(seed)``) and of the worst-case starts.
    starts : int
        Optimisation starts of each worst case.

    Returns
    -------
    dict
        ``rms`` (the levels), per level ``worst`` (the worst-case margin), ``mean``, ``q05``,
        ``q50`` (of the sampled margins min_i ζ_i), ``p_flutter`` (fraction of samples with a
        margin < 0), and ``nominal`` (the base pattern's margin).
    """
    starts = check_count(starts, "starts", "optimisation starts")
    samples = check_count(samples, "samples", "Monte Carlo samples per level")
    kind = check_kind(kind)
    N = kernel.n_blades
    eps0 = np.zeros(N) if base_mass is None else np.asarray(base_mass, dtype=float)
    dlt0 = np.zeros(N) if base_stiffness is None else np.asarray(base_stiffness, dtype=float)
    nv = N * (2 if kind == "both" else 1)
    levels = [check_rms(r, "rms_levels") for r in np.atleast_1d(rms_levels)]
    out = {"rms": levels, "worst": [], "mean": [], "q05": [], "q50": [], "p_flutter": [],
           "nominal": kernel.margin(eps0, dlt0)}
    ss = np.random.SeedSequence(seed)
    for r, child in zip(levels, ss.spawn(len(levels))):
        wc = worst_case_errors(kernel, eps0, dlt0, r, kind, starts=starts, seed=seed)
        out["worst"].append(wc.margin)
        e = r * np.random.default_rng(child).standard_normal((samples, nv))
        m = kernel.margin(*apply_errors(eps0, dlt0, e, kind))
        out["mean"].append(float(m.mean()))
        out["q05"].append(float(np.quantile(m, 0.05)))
        out["q50"].append(float(np.quantile(m, 0.5)))
        out["p_flutter"].append(float(np.mean(m < 0)))
    return out


# ============================================================================ Monte Carlo
@dataclass
class MonteCarloResult:
    """Distribution of the margin (and optionally the forced-response amplification) of a
    pattern with random manufacturing errors of RMS ``rms`` (eq.92).

    ``margin`` (S,), ``amplification`` (S,) or None (NaN for samples that flutter,
    margin ≤ 0: they have no steady forced response); ``nominal_margin`` of the base
    pattern; ``parallel`` says how it ran.  The amplification is measured against the
    tuned rotor's peak; it is bounded by Whitehead's (1+√N)/2 only in his setting (uniform
    damping of all travelling waves, conservative coupling) — aerodynamic damping that
    varies with β can exceed it (Martel & Sánchez-Álvarez 2017).

    Attributes
    ----------
    rms, kind, samples, seed : float, str, int, int
        The run's errors (RMS, what they perturb), its size and seed.
    margin : ndarray (S,)
        The margin min_i ζ_i of each sample.
    amplification : ndarray (S,) or None
        Each sample's forced-response peak over the tuned rotor's (NaN where margin ≤ 0);
        None without an engine order.
    nominal_margin, tuned_margin : float
        The margins of the base pattern and of the tuned rotor.
    bound : float or None
        Whitehead's (1+√N)/2 (with an engine order).
    parallel : str
        How it ran ("serial", "dask", ...).
    seconds, n_batches, cpu_seconds : float, int, float
        Wall time, number of batches, process time summed over the tasks.
    k : tuple of float
        Reduced frequency of each mode family's aerodynamics.
    form : str
        The kernel's aerodynamic form ("pk": each family at its own k).
    nominal_margin_pk : float or None
        The nominal margin with each mode at its own k, to first order.
    """

    rms: float
    kind: str
    samples: int
    seed: int
    margin: NDArray[np.float64]
    amplification: NDArray[np.float64] | None
    nominal_margin: float
    tuned_margin: float
    bound: float | None
    parallel: str
    seconds: float
    n_batches: int
    cpu_seconds: float = 0.0  # summed over the tasks (workers' process time)
    k: tuple = ()  # reduced frequency of each mode family's aerodynamics
    form: str = "pk"
    nominal_margin_pk: float | None = None  # nominal margin with each mode at its own k, first order

    @property
    def p_flutter(self) -> float:
        """Exceedance probability of flutter: fraction of samples with margin < 0."""
        return float(np.mean(self.margin < 0))

    def exceedance(self, levels: ArrayLike) -> NDArray[np.float64]:
        """P(margin < z) for each z."""
        z = np.asarray(levels, dtype=float)
        return np.mean(self.margin[None, :] < z[:, None], axis=1)

    def to_dict(self) -> dict:
        m = self.margin
        out = {"rms": self.rms, "kind": self.kind, "samples": self.samples, "seed": self.seed,
               "nominal_margin": self.nominal_margin, "tuned_margin": self.tuned_margin,
               "margin": {"mean": float(m.mean()), "std": float(m.std()), "min": float(m.min()),
                          "q01": float(np.quantile(m, 0.01)), "q05": float(np.quantile(m, 0.05)),
                          "q50": float(np.quantile(m, 0.5)), "max": float(m.max())},
               "p_flutter": self.p_flutter, "parallel": self.parallel, "seconds": self.seconds,
               "cpu_seconds": self.cpu_seconds, "n_batches": self.n_batches}
        out["aerodynamics"] = {"k": [float(v) for v in self.k], "form": self.form,
                               "nominal_margin_pk_first_order": self.nominal_margin_pk}
        if self.amplification is not None:
            a = self.amplification[np.isfinite(self.amplification)]
            amp = {"stable_samples": int(a.size), "whitehead_bound": self.bound,
                   "exceeds_bound": int(np.sum(a > self.bound * (1 + 1e-9)))}
            if a.size:
                amp.update({"mean": float(a.mean()), "q95": float(np.quantile(a, 0.95)), "max": float(a.max())})
            else:  # strict JSON: null with the reason, never NaN
                amp.update({"mean": None, "q95": None, "max": None,
                            "reason": "no sample is stable (every margin <= 0): a fluttering rotor has no "
                                      "steady forced response, so there is no amplification to report"})
            out["amplification"] = amp
        return out


@dataclass
class _Batch:
    """One Monte Carlo task: everything a worker needs (numpy arrays only)."""

    stab: StabilityKernel
    forced: ForcedKernel | None
    window: tuple[float, float] | None
    tuned_peak: float | None
    eps0: NDArray
    dlt0: NDArray
    rms: float
    kind: str


def _run_batch(task: _Batch, seed: np.random.SeedSequence, n: int) -> tuple[NDArray, NDArray | None, float]:
    """Draw ``n`` error patterns from ``seed`` and evaluate them in one batched call.
    Returns (margins, amplifications or None, CPU seconds of this task)."""
    c0 = time.process_time()
    N = task.eps0.size
    nv = N * (2 if task.kind == "both" else 1)
    e = task.rms * np.random.default_rng(seed).standard_normal((n, nv))
    eps, dlt = apply_errors(task.eps0, task.dlt0, e, task.kind)
    margin = task.stab.margin(eps, dlt)
    amp = None
    if task.forced is not None:
        amp = task.forced.peak(eps, dlt, task.window)[0] / task.tuned_peak
        amp[margin <= 0] = np.nan  # no steady forced response of a fluttering rotor
    return margin, amp, time.process_time() - c0


def dask_available() -> bool:
    """True if ``dask.distributed`` can be imported.

    Parameters
    ----------
    (none)

    Returns
    -------
    bool
    """
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        return False
    return True


def run_tasks(fn: Callable, task, arg_list: Sequence[tuple], client=None, own_client: bool = False,
              progress: Callable | None = None) -> tuple[list, str]:
    """``[fn(task, *args) for args in arg_list]``, in order: on a Dask client (``task`` scattered
    once to every worker, results collected as they complete) or serially when ``client`` is None.

    The one task loop of the Monte Carlo and the flutter map, so that a run on the cluster is
    the serial run distributed (identical results: ``fn`` is deterministic in its arguments).

    Parameters
    ----------
    fn : callable
        ``fn(task, *args)``, importable by the workers.
    task : object
        Shared, read-only data (the rotor, the kernel...).
    arg_list : sequence of tuple
        The arguments of each call.
    client : dask.distributed.Client, optional
        None: serial.
    own_client : bool
        Close the client and its cluster at the end (it was made for this run).
    progress : callable, optional
        ``progress(done, total)`` after each result.

    Returns
    -------
    results : list
        One per argument tuple, in the order of ``arg_list``.
    mode : str
        ``"serial"`` or ``"dask (N workers)"``.
    """
    results: list = [None] * len(arg_list)
    mode = "serial"
    try:
        if client is not None:
            from dask.distributed import as_completed

            mode = f"dask ({len(client.scheduler_info().get('workers', {}))} workers)"
            [t] = client.scatter([task], broadcast=True, hash=False)   # a key of its own: with the content hash, a previous call's release of the same key races this call's tasks ("lost dependencies")
            futs = {client.submit(fn, t, *a, pure=False): i for i, a in enumerate(arg_list)}
            for done, fut in enumerate(as_completed(futs), 1):
                results[futs[fut]] = fut.result()
                if progress:
                    progress(done, len(arg_list))
        else:
            for i, a in enumerate(arg_list):
                results[i] = fn(task, *a)
                if progress:
                    progress(i + 1, len(arg_list))
    finally:
        if own_client:
            cl = client.cluster
            client.close()
            if cl is not None:
                cl.close()
    return results, mode


def connect(scheduler: str | None = None, workers: int | None = None, timeout: float = 10.0):
    """A ``dask.distributed.Client``: to ``scheduler`` (an address) or to a new LocalCluster.

    Parameters
    ----------
    scheduler : str, optional
        The scheduler's address (``"tcp://host:8786"``); None: start a LocalCluster.
    workers : int, optional
        The LocalCluster's worker processes (one thread each); default one per core.
    timeout : float
        Seconds to wait for the scheduler.

    Returns
    -------
    dask.distributed.Client
        On a new LocalCluster: one thread per worker process, glibc's default allocator in the
        workers (:func:`worker_malloc_defaults`), the workers' statistical profiler off.

    Raises
    ------
    AnalysisError
        If dask is not installed, or the scheduler cannot be reached within ``timeout`` s.
    """
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise AnalysisError("dask.distributed is not installed: pip install 'cascade-sim[dask]' "
                            "(or run without a scheduler, serially)") from None
    if scheduler:
        try:
            return Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError) as exc:
            raise AnalysisError(f"could not reach the Dask scheduler at {scheduler!r} within {timeout:g} s "
                                f"({type(exc).__name__}: {exc}); check the address and that the scheduler "
                                f"is running") from None
    import dask

    # the workers' statistical profiler (every 10 ms, for the dashboard) off: measured ~1 % of a
    # core per worker besides the task (benchmarks/flutter_map.py's worker-process CPU)
    with worker_malloc_defaults(), dask.config.set({"distributed.worker.profile.enabled": False}):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
    return Client(cluster)


#: glibc's malloc variable that Dask's nanny sets before it spawns a worker
#: (``distributed.nanny.pre-spawn-environ``: 65536) and leaves in the parent's environment
MALLOC_TRIM_VARIABLE = "MALLOC_TRIM_THRESHOLD_"


@contextmanager
def worker_malloc_defaults() -> Iterator[None]:
    """Start Dask worker processes (a LocalCluster made inside the block) with glibc's default
    allocator, as a plain Python process (the serial run) has it.

    Dask's nanny spawns every worker with ``MALLOC_TRIM_THRESHOLD_=65536``.  Setting any of
    glibc's thresholds switches off its dynamic mmap threshold (mallopt(3), M_MMAP_THRESHOLD:
    "setting M_TRIM_THRESHOLD ... disables dynamic adjustment"), so the threshold stays at
    128 KiB and every numpy temporary above it is a fresh mmap, zero-filled page by page on
    first touch and unmapped when freed; by default, glibc raises the threshold to the size
    of the first such block freed and reuses the heap.  Measured on the flutter map of the
    spanwise fan (benchmarks/flutter_map.py): about 4400 minor page faults per map point in a
    worker against none serially, and 28-38 % more CPU per point; without the variable the
    workers' task CPU equals the serial CPU (docs/operating_line.md).

    Inside the block the nanny is told not to set the variable (the config key set to None)
    and a value in this process's environment (a previous LocalCluster's nanny leaves its
    65536 there) is taken out, so the workers do not inherit it; it is put back on exit.
    Workers started elsewhere (a scheduler address) keep their own settings: start them
    with the same config key null, or ``dask worker --no-nanny``.

    Parameters
    ----------
    (none)

    Returns
    -------
    context manager
    """
    import dask
    import distributed  # noqa: F401  (its config defaults, so that the key set below exists to restore)

    saved = os.environ.pop(MALLOC_TRIM_VARIABLE, None)
    try:
        with dask.config.set({"distributed.nanny.pre-spawn-environ." + MALLOC_TRIM_VARIABLE: None}):
            yield
    finally:
        os.environ.pop(MALLOC_TRIM_VARIABLE, None)
        if saved is not None:
            os.environ[MALLOC_TRIM_VARIABLE] = saved


MAX_SECONDS = 3600.0  # default refusal limits of :func:`montecarlo` (override with force=True)
MAX_BYTES = 2 * 2**30


def _human_seconds(t: float) -> str:
    return f"{t:.3g} s" if t < 120 else f"{t / 60:.3g} min" if t < 3600 else f"{t / 3600:.3g} h"


def _human_bytes(b: float) -> str:
    return f"{b / 2**20:.3g} MiB" if b < 2**30 else f"{b / 2**30:.3g} GiB"


@dataclass
class MonteCarloEstimate:
    """Run time and memory of a Monte Carlo run, estimated before it starts
    (:func:`estimate_montecarlo`).

    Attributes
    ----------
    samples : int
        The run's samples.
    calibration_samples : int
        The samples timed in this process.
    seconds_per_sample : float
        Their measured time per sample.
    workers : int
        Worker processes the run will use.
    seconds : float
        samples × seconds_per_sample / workers.
    bytes : float
        The result arrays (8 bytes per sample and quantity) plus one batch's work arrays
        (complex n×n matrices).
    """

    samples: int
    calibration_samples: int
    seconds_per_sample: float
    workers: int
    seconds: float
    bytes: float

    def describe(self) -> str:
        return (f"about {_human_seconds(self.seconds)} ({self.seconds_per_sample * 1e3:.3g} ms a sample, measured "
                f"on {self.calibration_samples}, {self.workers} worker(s)) and {_human_bytes(self.bytes)} of memory")


def estimate_montecarlo(task: "_Batch", samples: int, batch_size: int, workers: int = 1,
                        calibration: int = 8) -> MonteCarloEstimate:
    """Time a few samples of ``task`` (their results are discarded) and scale to ``samples``.

    Parameters
    ----------
    task : _Batch
        The run's batch task (kernels, base pattern, errors), as :func:`montecarlo` builds it.
    samples : int
        The run's samples.
    batch_size : int
        Samples per batch (the work arrays of one batch are held at once).
    workers : int
        Worker processes sharing the samples.
    calibration : int
        Samples timed (at most ``samples``).

    Returns
    -------
    MonteCarloEstimate
    """
    n_cal = int(min(samples, calibration))
    t0 = time.perf_counter()
    _run_batch(task, np.random.SeedSequence(0), n_cal)
    per = (time.perf_counter() - t0) / n_cal
    n = task.stab.size
    n_arrays = 2 if task.forced is not None else 1
    work = 6 * min(batch_size, samples) * n * n * 16 + (3 * 4096 * n * n * 16 if task.forced is not None else 0)
    return MonteCarloEstimate(int(samples), n_cal, per, int(workers), samples * per / max(workers, 1),
                              8.0 * n_arrays * samples + work)


def montecarlo(rotor: Rotor, source: AeroSource, rms: float, samples: int, base_mass: ArrayLike | None = None,
               base_stiffness: ArrayLike | None = None, kind: str = "mass", seed: int = 0,
               batch_size: int = 256, client=None, parallel: bool | None = None,
               engine_order: int | None = None, progress: Callable[[int, int], None] | None = None,
               say: Callable[[str], None] | None = None, max_seconds: float | None = MAX_SECONDS,
               max_bytes: float | None = MAX_BYTES, force: bool = False) -> MonteCarloResult:
    """Monte Carlo of manufacturing scatter on a mistuning pattern (eq.92).

    Each sample is ε̃ = ε_specified + e with e_i independent normal of standard deviation
    ``rms``; its margin is min ζ_i (:class:`StabilityKernel`) and, if ``engine_order`` is given, its
    forced-response amplification (:class:`ForcedKernel`) over the tuned peak.

    Samples are split in batches of ``batch_size``; batch b draws from child b of
    ``SeedSequence(seed)``, so the numbers do not depend on how batches are scheduled:
    serial and parallel runs with the same seed (and the same ``batch_size``) agree
    exactly.  A different ``batch_size`` gives a different (equally valid) draw.

    Parameters
    ----------
    rotor, source : Rotor, AeroSource
        The rotor (its structure; the pattern is ``base_mass``, ``base_stiffness``) and its
        aerodynamics.
    rms : float
        Standard deviation of the errors e_i (a relative deviation).
    samples : int
        Number of samples S (>= 1).
    base_mass, base_stiffness : array_like (N,), optional
        The specified pattern ε, δ (default tuned).
    kind : {"mass", "stiffness", "both"}
        What the errors perturb.
    seed : int
        Seed of the draws (``SeedSequence(seed)``, one child per batch).
    batch_size : int
        Samples per batch (>= 1).
    client : dask.distributed.Client, optional
        Run the batches on it (one task per batch).
    parallel : bool, optional
        Without a client: True starts a LocalCluster (needs dask), False runs serially;
        default serial.
    engine_order : int, optional
        Also the forced-response amplification of each sample under this engine order.
    progress : callable(done, total), optional
        Called as batches finish.
    say : callable(str), optional
        Receives a note when dask is missing and the run is serial, and the run's estimated
        time and memory when it is longer than a minute.
    max_seconds, max_bytes : float or None
        Refuse (AnalysisError, before any work) a run estimated (:func:`estimate_montecarlo`)
        to take longer or hold more memory than this; None: no limit.
    force : bool
        Run whatever the estimate (it is still reported through ``say``).

    Returns
    -------
    MonteCarloResult
        The margins (and amplifications) of the S samples, with the nominal and tuned margins.

    Raises
    ------
    AnalysisError
        A bad ``samples`` or ``batch_size``; a run over the time or memory limit (without
        ``force``); dask asked for and not installed.

    Notes
    -----
    The aerodynamics are those of :meth:`StabilityKernel.from_rotor`: each mode family at its
    own reduced frequency, p-k's equation; ``nominal_margin_pk`` adds the first-order effect
    of every mode's own k (:meth:`StabilityKernel.pk_deviation`) to the nominal margin.
    """
    r = check_rms(rms)
    kind = check_kind(kind)
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise AnalysisError(f"samples = {samples!r}: expected an integer >= 1")
    if isinstance(batch_size, bool) or not isinstance(batch_size, (int, np.integer)) or batch_size < 1:
        raise AnalysisError(f"batch_size = {batch_size!r}: expected an integer >= 1")
    t0 = time.perf_counter()
    N = rotor.n_blades
    eps0 = np.zeros(N) if base_mass is None else np.asarray(base_mass, dtype=float)
    dlt0 = np.zeros(N) if base_stiffness is None else np.asarray(base_stiffness, dtype=float)
    stab = StabilityKernel.from_rotor(rotor, source)
    forced = win = tp = None
    bound = None
    if engine_order is not None:
        spread = 3 * r + float(max(np.abs(eps0).max(), np.abs(dlt0).max()))
        forced = ForcedKernel.from_rotor(rotor, source, engine_order, max_spread=max(0.4, spread))
        win = forced.window(spread)
        tp = forced.tuned_peak(win)
        bound = whitehead_bound(N)
    task = _Batch(stab, forced, win, tp, eps0, dlt0, r, kind)
    if client is not None:
        workers = max(1, len(client.scheduler_info().get("workers", {})))
    else:
        workers = (os.cpu_count() or 1) if parallel and dask_available() else 1
    est = estimate_montecarlo(task, int(samples), int(batch_size), workers)
    over = [f"{what} limit of {lim}" for what, lim, bad in (
        ("time", _human_seconds(max_seconds or 0), max_seconds is not None and est.seconds > max_seconds),
        ("memory", _human_bytes(max_bytes or 0), max_bytes is not None and est.bytes > max_bytes)) if bad]
    if over and not force:
        raise AnalysisError(f"samples = {samples}: the Monte Carlo run would take {est.describe()}, over the "
                            f"{' and the '.join(over)}; use fewer samples, or force it (--force) to run anyway")
    if say and (est.seconds > 60 or over):
        say(f"montecarlo: {samples} samples, estimated {est.describe()}")
    sizes = [batch_size] * (samples // batch_size) + ([samples % batch_size] if samples % batch_size else [])
    seeds = np.random.SeedSequence(seed).spawn(len(sizes))
    own_client = False
    if client is None and parallel:
        if not dask_available():
            if say:
                say("dask.distributed is not installed: running serially (pip install 'cascade-sim[dask]')")
        else:
            client = connect()
            own_client = True
    results, mode = run_tasks(_run_batch, task, list(zip(seeds, sizes)), client, own_client, progress)
    margin = np.concatenate([m for m, _, _ in results])
    amp = np.concatenate([a for _, a, _ in results]) if forced is not None else None
    z, dz = stab.pk_deviation(eps0, dlt0)
    return MonteCarloResult(r, kind, int(samples), int(seed), margin, amp, stab.margin(eps0, dlt0), stab.margin(),
                            bound, mode, time.perf_counter() - t0, len(sizes),
                            float(sum(c for _, _, c in results)), tuple(float(v) for v in stab.k), stab.form,
                            float(np.min(z + dz)))


# ============================================================================ parameter sweeps
def _sweep_task(rotor: Rotor, source: AeroSource, velocity: float, eps: NDArray, dlt: NDArray) -> NDArray:
    ker = StabilityKernel.from_rotor(rotor.with_flow(velocity=velocity), source)
    return np.atleast_1d(ker.margin(eps, dlt))


def sweep_margin(rotor: Rotor, source: AeroSource, velocities: ArrayLike, mass: ArrayLike | None = None,
                 stiffness: ArrayLike | None = None, client=None,
                 progress: Callable[[int, int], None] | None = None) -> NDArray[np.float64]:
    """Margin of one or many patterns over flow velocities, one task per velocity.

    Each velocity has its own aerodynamics (k_R = ω_R b/U) and kernel; the patterns
    (S, N) are evaluated batched in that task.  With ``client`` (dask.distributed) the
    velocities run in parallel, else serially; the numbers are the same.

    Parameters
    ----------
    rotor, source : Rotor, AeroSource
        The rotor (its flow is replaced by each velocity) and its aerodynamics.
    velocities : array_like
        Flow velocities U (m/s, finite, > 0).
    mass, stiffness : array_like (N,) or (S, N), optional
        The pattern(s) ε, δ (default tuned); broadcast against each other.
    client : dask.distributed.Client, optional
        Run one task per velocity on it.
    progress : callable(done, total), optional
        Called as velocities finish.

    Returns
    -------
    ndarray (n_velocities, S)
        The margin min_i ζ_i of each pattern at each velocity.

    Raises
    ------
    AnalysisError
        A velocity not finite or not > 0.
    """
    U = np.atleast_1d(np.asarray(velocities, dtype=float))
    if U.ndim != 1 or U.size == 0 or not np.all(np.isfinite(U)) or np.any(U <= 0):
        raise AnalysisError(f"velocities = {velocities!r}: expected finite flow velocities > 0 (m/s)")
    N = rotor.n_blades
    eps = np.atleast_2d(np.zeros(N) if mass is None else np.asarray(mass, dtype=float))
    dlt = np.atleast_2d(np.zeros(N) if stiffness is None else np.asarray(stiffness, dtype=float))
    eps, dlt = np.broadcast_arrays(eps, dlt)
    check_positive(eps, "mass")
    check_positive(dlt, "stiffness")
    out: list = [None] * U.size
    if client is not None:
        from dask.distributed import as_completed

        futs = {client.submit(_sweep_task, rotor, source, float(u), eps, dlt, pure=False): i
                for i, u in enumerate(U)}
        for done, fut in enumerate(as_completed(futs), 1):
            out[futs[fut]] = fut.result()
            if progress:
                progress(done, U.size)
    else:
        for i, u in enumerate(U):
            out[i] = _sweep_task(rotor, source, float(u), eps, dlt)
            if progress:
                progress(i + 1, U.size)
    return np.vstack(out)
