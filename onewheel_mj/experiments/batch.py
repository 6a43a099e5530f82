"""Many runs of one spec over seeds, with progress output: the one seed loop of every study
(``reproduce``, ``sweep``, ``compare``, the calibration). Statistics: :mod:`.stats`."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from onewheel_mj.backends.base import Divergence
from onewheel_mj.errors import WorkerLost
from onewheel_mj.experiments import executors, resume
from onewheel_mj.experiments.stats import mean_sd
from onewheel_mj.metrics import RESULT_KEYS
from onewheel_mj.params import ParameterError
from onewheel_mj.progress import Progress, advance  # noqa: F401 (Progress: re-exported)
from onewheel_mj.runner import RunResult, run_batch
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


def worker_pool(jobs: int):
    """The local executor's process pool of ``jobs`` workers
    (:func:`.executors.worker_pool`)."""
    return executors.worker_pool(jobs)


# Rigs per batch at most: the batch's records and precomputed excitation (about 0.5 MB per
# rig of a default run) stay small; past a few dozen rigs a larger batch gains little
# (scripts/bench_studies.py, section rigs).
MAX_BATCH = 256


def plan_batches(specs: list[RunSpec], jobs: int) -> list[list[int]]:
    """The specs' indices split into contiguous batches of at most :data:`MAX_BATCH` and
    sizes that differ by at most one: at least ``jobs`` batches when there are that many
    specs (one per worker), and with ``jobs > 1`` a whole multiple of ``jobs``, so that no
    worker idles through the last round (768 runs, a fit's CMA-ES generation, on 2 workers
    were 3 batches of 256: one worker ran the third alone, 23 % of the pool idle)."""
    n = len(specs)
    if n == 0:
        return []
    count = max(min(jobs, n), -(-n // MAX_BATCH))
    if jobs > 1:
        count = min(n, -(-count // jobs) * jobs)
    size, extra = divmod(n, count)
    starts = [k * size + min(k, extra) for k in range(count + 1)]
    return [list(range(starts[k], starts[k + 1])) for k in range(count)]


def run_batch_of(specs: list[RunSpec]) -> list[RunResult]:
    """One batch of a study (what a worker runs): :func:`onewheel_mj.runner.run_batch`."""
    return run_batch(specs)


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
              label: str | list[str] = "", jobs: int = 1, keep=None) -> list:
    """``run(spec)`` for each spec, in order, with a progress line per finished run.

    The runs go to the batched engine (:func:`onewheel_mj.runner.run_batch`): contiguous
    batches (:func:`plan_batches`), with ``jobs > 1`` spread over that many workers of the
    current executor (:mod:`.executors`: forked processes here, or a Ray cluster). A run's
    numbers do not depend on its batch, so the results are the same bit for bit whatever
    ``jobs`` and the executor. ``label`` prefixes the progress lines and errors: one for all
    specs, or one per spec.

    ``keep(result)``, if given, is what is kept of each run as it arrives (a study that needs
    a run's numbers and not its series keeps :class:`RunSummary`: 1,000 runs' series would
    hold about 150 MB).

    Raises :class:`StudyFailed` naming the label, method and seed of the first run (in
    order) that diverged; the other runs of its batch ran to the end.
    """
    labels = [label] * len(specs) if isinstance(label, str) else list(label)
    results = []
    for spec, lab, result in _run_all(specs, progress, labels, jobs):
        if result.diverged:
            raise _failure(spec, lab, result)
        results.append(result if keep is None else keep(result))
    return results


@dataclass(frozen=True)
class RunSummary:
    """What a study that keeps means only needs of a run: its RMS values and its ride
    comfort and road holding (computed from the series once, then the series go)."""

    rms: dict
    comfort: dict

    @classmethod
    def of(cls, result: RunResult) -> RunSummary:
        return cls(dict(result.rms), result.comfort)


def run_groups(groups: dict, progress: Progress | None = None, label: str | dict = "",
               jobs: int = 1) -> dict:
    """:func:`run_specs` for several lists of specs at once (e.g. each method's seeds), so
    that they share batches; a group with a diverged run gets its :class:`StudyFailed`
    (not raised) instead of its results, and the other groups keep theirs. ``label``: one
    for all groups, or one per group key.

    Returns ``{key: list of RunResult, or StudyFailed}`` in the groups' order.
    """
    flat = [(key, spec) for key, specs in groups.items() for spec in specs]
    labels = [label if isinstance(label, str) else label[key] for key, _ in flat]
    out: dict = {key: [] for key in groups}
    outcomes = _run_all([spec for _, spec in flat], progress, labels, jobs)
    for (key, _), (spec, lab, result) in zip(flat, outcomes, strict=True):
        if isinstance(out[key], StudyFailed):
            continue
        out[key].append(result)
        if result.diverged:
            out[key] = _failure(spec, lab, result)
    return out


def _failure(spec: RunSpec, label: str, result: RunResult) -> StudyFailed:
    return StudyFailed(f"{label}method {spec.method}, seed {spec.seed}: {result.diverged}",
                       divergence=result.divergence, seed=spec.seed)


def _run_all(specs: list[RunSpec], progress: Progress | None, labels: list[str], jobs: int):
    """(spec, label, result) for every spec in order, the progress line printed for each.

    Inside a study's :func:`.resume.session`, the runs its state file holds are read back
    instead of run, and every batch that finishes is saved (and noted) as soon as it is
    seen; a batch lost for good has its runs noted as missing before WorkerLost is raised."""
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ParameterError(f"jobs must be an integer >= 1, got {jobs!r}")
    session = resume.current()
    saved = session.saved(specs) if session else [None] * len(specs)
    todo = [i for i, result in enumerate(saved) if result is None]
    batches = [[todo[k] for k in b] for b in plan_batches([specs[i] for i in todo], jobs)]
    if session is not None:
        replayed = [i for i in range(len(specs)) if saved[i] is not None]
        session.batch_done([specs[i] for i in replayed], [labels[i] for i in replayed],
                           [saved[i] for i in replayed], replayed=True)

    def done(b: int, results: list[RunResult]) -> None:
        session.batch_done([specs[i] for i in batches[b]], [labels[i] for i in batches[b]],
                           results)

    outcomes = executors.current().map(run_batch_of, [[specs[i] for i in b] for b in batches],
                                       jobs, on_done=done if session else None)
    try:
        yield from _advance(_merged(saved, outcomes), specs, labels, progress)
    except WorkerLost as exc:  # name the runs the dead batch held
        lost = batches[exc.batch] if exc.batch is not None else []
        if session is not None:
            session.lost([specs[i] for i in lost], [labels[i] for i in lost])
        seeds = ", ".join(f"{specs[i].method} seed {specs[i].seed}" for i in lost)
        raise WorkerLost(f"{exc}; its runs were lost ({seeds})" if lost else str(exc),
                         batch=exc.batch) from None
    finally:  # a failed run or Ctrl-C: the batches not yet started are not wanted
        close = getattr(outcomes, "close", None)
        if close is not None:
            close()


def _merged(saved: list, outcomes) -> Iterator[tuple[RunResult, bool]]:
    """(result, whether it was saved) for every run in order: a saved one from ``saved``,
    the others from the batches' results (``outcomes``, in order)."""
    batch: Iterator = iter(())
    for result in saved:
        if result is not None:
            yield result, True
            continue
        fresh = next(batch, None)
        while fresh is None:  # the next batch (a batch is never empty)
            batch = iter(next(outcomes))
            fresh = next(batch, None)
        yield fresh, False


def _advance(outcomes, specs: list[RunSpec], labels: list[str], progress: Progress | None):
    """(spec, label, result) for each run, the progress printed (``(saved)`` for a run read
    back from the state file)."""
    for i, (result, was_saved) in enumerate(outcomes, start=1):
        spec, label = specs[i - 1], labels[i - 1]
        if progress:
            advance(progress, i, len(specs),
                    f"{label}method {result.meta['method']}: seed {spec.seed} "
                    f"body_acc {result.rms['body_acc']:.4f} m/s^2, "
                    f"{'saved' if was_saved else f'{result.wall_time:.2f} s'}")
        yield spec, label, result


def per_seed(results: list[RunResult], keys=RESULT_KEYS) -> dict[str, np.ndarray]:
    """Each RMS key (and J) over the runs, in run order: the input of :mod:`.stats`."""
    return {key: np.array([r.rms[key] for r in results]) for key in keys}


def statistics(results: list[RunResult]) -> tuple[dict[str, float], dict[str, float]]:
    """Mean and sample standard deviation over runs of each RMS key and J
    (:func:`.stats.mean_sd`)."""
    return mean_sd(per_seed(results))
