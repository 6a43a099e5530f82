"""Where a study's batches run: this machine's processes (``local``, the default) or a Ray
cluster (``ray``, ``pip install "onewheel-mj[ray]"``).

An executor maps a function over work items (here: lists of run specs, each one batch of
the engine) and gives the results back in order; ``on_done(index, result)``, if given, is
called in this process once per item as soon as its result is seen, in any order (the
local pool reports a batch that finished before the ones ahead of it; Ray's results are
reported in order), so that a study's state file keeps every finished batch. The results
do not depend on the executor: a rig's numbers do not depend on the batch it shares
(:mod:`onewheel_mj.engine`).

The study commands choose one with ``--executor local|ray [--address ADDR]``; in Python::

    from onewheel_mj.experiments import executors
    with executors.using(executors.make("ray", address="auto")):
        reproduce(RunSpec(), [5.0], 16, jobs=32)      # 32 batches in parallel on the cluster

Inside every worker BLAS is held to one thread (``threadpoolctl``), so that ``--jobs``
equal to the core count does not oversubscribe them.

A worker that dies (SIGKILL, the out-of-memory killer) does not lose the study: the
batches it and its pool had not finished run again on a fresh pool, each at most
:data:`RETRIES` times (a batch's numbers do not depend on where it runs, so the study's
bits are those of an undisturbed run); on Ray, its task retries do the same. A batch that
still fails raises :class:`~onewheel_mj.errors.WorkerLost`.
"""

from __future__ import annotations

import atexit
import concurrent.futures
import contextlib
import multiprocessing
import sys
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

from onewheel_mj.errors import WorkerLost
from onewheel_mj.params import ParameterError

EXECUTORS = ("local", "ray")
RETRIES = 2  # runs of a batch again after its worker died, each on a fresh worker


def _pinned(fn: Callable, item):
    """``fn(item)`` with BLAS on one thread (a worker's share of the cores is one)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        return fn(item)


def _pin_worker() -> None:
    """A worker's start: BLAS on one thread, and Ctrl-C left to the parent (it cancels the
    batches not started; a worker would otherwise print its own KeyboardInterrupt traceback)."""
    import signal

    from threadpoolctl import threadpool_limits

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threadpool_limits(limits=1)


class LocalExecutor:
    """Batches in this process (one job) or in forked worker processes (``jobs > 1``)."""

    name = "local"

    def map(self, fn: Callable, items: Sequence, jobs: int,
            on_done: Callable | None = None) -> Iterator:
        if jobs <= 1 or len(items) <= 1:
            return _in_turn(fn, items, on_done)
        # never more workers than batches
        return _results(fn, items, min(jobs, len(items)), on_done)


def _in_turn(fn: Callable, items: Sequence, on_done: Callable | None) -> Iterator:
    """``fn(item)`` for each item in this process, ``on_done`` told of each."""
    for i, item in enumerate(items):
        result = fn(item)
        if on_done is not None:
            on_done(i, result)
        yield result


def _report(futures: list, reported: set, on_done: Callable | None, first: int) -> None:
    """Tell ``on_done`` of every future from ``first`` on that finished with a result and
    was not told of yet."""
    if on_done is None:
        return
    for j in range(first, len(futures)):
        future = futures[j]
        if j not in reported and future.done() and not future.cancelled() \
                and future.exception() is None:
            reported.add(j)
            on_done(j, future.result())


def _wait_for(futures: list, i: int, reported: set, on_done: Callable | None) -> None:
    """Until future ``i`` is done, each other one that finishes meanwhile reported."""
    while not futures[i].done():
        waiting = [futures[j] for j in range(i, len(futures)) if j not in reported]
        concurrent.futures.wait(waiting, return_when=concurrent.futures.FIRST_COMPLETED)
        _report(futures, reported, on_done, i + 1)


def _results(fn: Callable, items: Sequence, jobs: int,
             on_done: Callable | None = None) -> Iterator:
    """``fn(item)`` for each item, in order, on a pool of ``jobs`` workers; when a worker
    dies, the unfinished items go to a fresh pool, each at most :data:`RETRIES` times."""
    pool = worker_pool(jobs)
    futures = [pool.submit(fn, item) for item in items]
    owner = [pool] * len(items)  # the pool each future runs on
    tries = [1] * len(items)
    reported: set[int] = set()  # the items on_done was told of
    try:
        for i in range(len(items)):
            while True:
                try:
                    if on_done is not None:
                        _wait_for(futures, i, reported, on_done)
                    result = futures[i].result()
                    if i not in reported and on_done is not None:
                        reported.add(i)
                        on_done(i, result)
                    break
                except BrokenProcessPool:
                    if tries[i] > RETRIES:
                        _discard_pools(jobs)  # the next study forks a working pool
                        raise WorkerLost(f"batch {i + 1} of {len(items)}: its worker process "
                                         f"died on each of {tries[i]} tries", batch=i) from None
                    broken = owner[i]
                    if broken is pool:
                        pool = _fresh_pool(jobs)
                    lost = [j for j in range(i, len(items)) if owner[j] is broken]
                    concurrent.futures.wait([futures[j] for j in lost])  # a broken pool's end
                    lost = [j for j in lost if _lost(futures[j])]  # the batches it had not done
                    print(f"onewheel: a worker process died; {len(lost)} unfinished "
                          f"batch{'es' if len(lost) > 1 else ''} of {len(items)} run again "
                          f"on fresh workers", file=sys.stderr, flush=True)
                    for j in lost:
                        futures[j], owner[j] = pool.submit(fn, items[j]), pool
                        tries[j] += 1
            yield result
    except KeyboardInterrupt:  # Ctrl-C: nothing running is wanted either; stop it now
        for future in futures:
            future.cancel()
        _stop_workers(jobs)
        raise
    except BaseException:  # a failed batch: the batches not yet started are not wanted
        for future in futures:
            future.cancel()
        raise


def _stop_workers(jobs: int) -> None:
    """Terminate the kept pools' workers of ``jobs`` and forget the pools: after Ctrl-C a
    running batch's results would be thrown away, and waiting for it (a fit's generation:
    a minute) kept the command alive after 'interrupted'."""
    for key in [k for k in _pools if k[0] == jobs]:
        pool = _pools.pop(key)
        for process in list(getattr(pool, "_processes", {}).values()):
            process.terminate()
        pool.shutdown(wait=False, cancel_futures=True)


def _lost(future) -> bool:
    """Whether ``future`` ended with its pool broken (its result will never come)."""
    return future.done() and not future.cancelled() and \
        isinstance(future.exception(), BrokenProcessPool)


_pools: dict[tuple, ProcessPoolExecutor] = {}


def worker_pool(jobs: int) -> ProcessPoolExecutor:
    """A process pool kept for the rest of the process (one per size), forked after the
    compiled callbacks are loaded so that workers do not each load them again; BLAS on one
    thread in each worker.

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
        pool = ProcessPoolExecutor(max_workers=jobs, initializer=_pin_worker,
                                   mp_context=multiprocessing.get_context("fork"))
        atexit.register(pool.shutdown, cancel_futures=True)
        _pools[key] = pool
    return _pools[key]


def _discard_pools(jobs: int) -> None:
    """Shut the kept pools of ``jobs`` workers down (a broken one cannot run anything)."""
    for key in [k for k in _pools if k[0] == jobs]:
        _pools.pop(key).shutdown(wait=False, cancel_futures=True)


def _fresh_pool(jobs: int) -> ProcessPoolExecutor:
    """A new pool of ``jobs`` workers in place of a broken one."""
    _discard_pools(jobs)
    return worker_pool(jobs)


class RayExecutor:
    """Batches as Ray tasks on a cluster (``address``: ``"auto"``, ``"ray://host:10001"``, or
    None to start a local Ray instance); the study splits its runs into ``jobs`` batches.

    The workers import onewheel_mj themselves: they know the built-in methods and those
    registered by modules they import, not a controller registered in the driver only.
    """

    name = "ray"

    def __init__(self, address: str | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise ParameterError('--executor ray needs Ray: pip install "onewheel-mj[ray]"') \
                from None
        self.address = address
        if not ray.is_initialized():
            try:
                ray.init(address=address, include_dashboard=False, log_to_driver=False,
                         configure_logging=False)
            except (ConnectionError, ValueError, RuntimeError) as exc:
                raise ParameterError(f"--address {address!r}: cannot connect to a Ray cluster "
                                     f"({str(exc).splitlines()[0] if str(exc) else exc})") \
                    from None
        # a task whose worker dies is run again (max_retries), as a local batch is
        self._task = ray.remote(max_retries=RETRIES)(_pinned)
        self._ray = ray

    def map(self, fn: Callable, items: Sequence, jobs: int,
            on_done: Callable | None = None) -> Iterator:
        ray = self._ray
        # every batch a task (Ray schedules them on the cluster's CPUs), results in order
        refs = [self._task.remote(fn, item) for item in items]
        try:
            for i, ref in enumerate(refs):
                try:
                    result = ray.get(ref)
                except ray.exceptions.WorkerCrashedError:
                    raise WorkerLost(f"batch {i + 1} of {len(items)}: its Ray worker died on "
                                     f"each of {RETRIES + 1} tries", batch=i) from None
                if on_done is not None:
                    on_done(i, result)
                yield result
        except BaseException:
            for ref in refs:
                with contextlib.suppress(Exception):
                    ray.cancel(ref)
            raise


_current: list = []


def make(name: str = "local", address: str | None = None):
    """The executor ``name`` (``local`` or ``ray``); ``address`` is Ray's only."""
    if name not in EXECUTORS:
        raise ParameterError(f"unknown executor {name!r}; choose one of {', '.join(EXECUTORS)}")
    if name == "local":
        if address is not None:
            raise ParameterError("--address is for --executor ray; the local executor runs here")
        return LocalExecutor()
    return RayExecutor(address)


def current():
    """The executor of the innermost :func:`using` block, else the local one."""
    return _current[-1] if _current else LocalExecutor()


@contextlib.contextmanager
def using(executor) -> Iterator:
    """Run the studies inside the block on ``executor``."""
    _current.append(executor)
    try:
        yield executor
    finally:
        _current.pop()
