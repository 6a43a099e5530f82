"""Many runs of one spec over seeds, with progress output: the one seed loop of every study
(``reproduce``, ``sweep``, ``compare``, the calibration). Statistics: :mod:`.stats`."""

from __future__ import annotations

import atexit
import multiprocessing
import signal
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from onewheel_mj.backends.base import Divergence
from onewheel_mj.experiments.stats import mean_sd
from onewheel_mj.metrics import RESULT_KEYS
from onewheel_mj.params import ParameterError
from onewheel_mj.progress import Progress, advance  # noqa: F401 (Progress: re-exported)
from onewheel_mj.runner import RunResult, run
from onewheel_mj.spec import ControllerSpec, RunSpec


class StudyFailed(RuntimeError):
    """A run of a study diverged, or a calibration did not converge; the message says which.

    For a diverged run, ``divergence`` is the run's record and ``seed`` its seed (both
    None when no single run is to blame, e.g. a calibration that did not converge).
    """

    def __init__(self, message: str, *, divergence: Divergence | None = None,
                 seed: int | None = None) -> None:
        super().__init__(message)
        self.divergence = divergence
        self.seed = seed

    def __reduce__(self):  # keyword-only fields survive pickling (e.g. from a worker)
        return _study_failed, (str(self), self.divergence, self.seed)


def _study_failed(message: str, divergence: Divergence | None, seed: int | None) -> StudyFailed:
    return StudyFailed(message, divergence=divergence, seed=seed)


def check_seeds(seeds: int | Iterable[int]) -> list[int]:
    """Seeds as a list: an int n means seeds 0..n-1."""
    if isinstance(seeds, int | np.integer):
        if seeds < 1:
            raise ParameterError(f"the number of seeds must be >= 1, got {seeds}")
        return list(range(int(seeds)))
    out = [int(s) for s in seeds]
    if not out or min(out) < 0:
        raise ParameterError(f"seeds must be a non-empty list of integers >= 0, got {out}")
    return out


_pools: dict[tuple, ProcessPoolExecutor] = {}


def _ignore_sigint() -> None:
    """In a worker: Ctrl-C is the parent's to handle (it cancels the runs not started);
    a worker would otherwise print its own KeyboardInterrupt traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def worker_pool(jobs: int) -> ProcessPoolExecutor:
    """A process pool kept for the rest of the process (one per size), forked after the
    compiled callbacks are loaded so that workers do not each load them again.

    Workers know the controllers registered when they were forked: after a registration a
    new pool is forked (and the old one shut down), so that a user's method runs there too.
    """
    from onewheel_mj.controllers import METHODS

    key = (jobs, tuple(METHODS))
    if key not in _pools:
        from onewheel_mj import callbacks

        for old in [k for k in _pools if k[0] == jobs]:
            _pools.pop(old).shutdown(cancel_futures=True)
        callbacks.get_callbacks(callbacks.DEFAULT_IMPLEMENTATION)
        pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("fork"),
                                   initializer=_ignore_sigint)
        atexit.register(pool.shutdown, cancel_futures=True)
        _pools[key] = pool
    return _pools[key]


def for_method(spec: RunSpec, method: str, options: dict | None = None) -> RunSpec:
    """``spec`` with controller ``method`` and those of the study-wide ``options`` that the
    method takes (``observer_sign`` reaches D and not A)."""
    from onewheel_mj.controllers import options_for

    return spec.replace(controller=ControllerSpec(method, options_for(method, options or {})))


def run_seeds(spec: RunSpec, seeds: list[int], progress: Progress | None = None,
              label: str = "", jobs: int = 1) -> list[RunResult]:
    """``run(spec.replace(seed=s))`` for each seed, in seed order (:func:`run_specs`)."""
    return run_specs([spec.replace(seed=seed) for seed in seeds], progress, label, jobs)


def run_specs(specs: list[RunSpec], progress: Progress | None = None,
              label: str | list[str] = "", jobs: int = 1) -> list[RunResult]:
    """``run(spec)`` for each spec, in order, with a progress line per finished run.

    ``label`` prefixes the progress lines and errors: one for all specs, or one per spec.
    With ``jobs > 1`` the runs go to that many forked worker processes; each run
    is deterministic, so the results are the same bit for bit as with one job.
    Raises :class:`StudyFailed` naming the label, method and seed if a run diverged.
    """
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ParameterError(f"jobs must be an integer >= 1, got {jobs!r}")
    labels = [label] * len(specs) if isinstance(label, str) else list(label)
    jobs = min(jobs, len(specs))  # never more workers than runs
    pool = worker_pool(jobs) if jobs > 1 else None
    futures = [] if pool is None else [pool.submit(run, spec) for spec in specs]
    outcomes = map(run, specs) if pool is None else (f.result() for f in futures)
    results = []
    try:
        for i, (spec, label, result) in enumerate(zip(specs, labels, outcomes, strict=True)):
            results.append(result)
            if progress:
                advance(progress, i + 1, len(specs),
                        f"{label}method {result.meta['method']}: seed {spec.seed} "
                        f"body_acc {result.rms['body_acc']:.4f} m/s^2, {result.wall_time:.2f} s")
            if result.diverged:
                raise StudyFailed(
                    f"{label}method {spec.method}, seed {spec.seed}: {result.diverged}",
                    divergence=result.divergence, seed=spec.seed)
    except BaseException:  # a failed run or Ctrl-C: the runs not yet started are not wanted
        for future in futures:
            future.cancel()
        raise
    return results


def per_seed(results: list[RunResult], keys=RESULT_KEYS) -> dict[str, np.ndarray]:
    """Each RMS key (and J) over the runs, in run order: the input of :mod:`.stats`."""
    return {key: np.array([r.rms[key] for r in results]) for key in keys}


def statistics(results: list[RunResult]) -> tuple[dict[str, float], dict[str, float]]:
    """Mean and sample standard deviation over runs of each RMS key and J
    (:func:`.stats.mean_sd`)."""
    return mean_sd(per_seed(results))
