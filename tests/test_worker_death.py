"""A worker process that dies (SIGKILL, as the out-of-memory killer sends it) does not lose
the study: its unfinished batches run again on fresh workers, at most twice, and the study's
numbers are those of an undisturbed run; a batch that keeps killing its worker stops the
study with one line naming the batch and its runs, exit 1."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from onewheel_mj.errors import WorkerLost
from onewheel_mj.experiments import executors

ONEWHEEL = [sys.executable, "-m", "onewheel_mj.cli"]


def _die_once(item):
    """``2 * value``; the first call for the marked item kills its own worker."""
    folder, index, value, doomed = item
    if index == doomed:
        marker = Path(folder) / f"died-{index}"
        if not marker.exists():
            marker.touch()
            os.kill(os.getpid(), signal.SIGKILL)
    return 2 * value


def _die_always(item):
    """Kills its own worker for the marked item, every time (counting the tries)."""
    folder, index, value, doomed = item
    if index == doomed:
        with open(Path(folder) / "tries", "a") as f:
            f.write("x")
        os.kill(os.getpid(), signal.SIGKILL)
    return 2 * value


def test_a_batch_whose_worker_dies_runs_again_and_the_results_come_in_order(tmp_path, capfd):
    items = [(str(tmp_path), i, 10 * i, 2) for i in range(6)]
    results = list(executors.LocalExecutor().map(_die_once, items, jobs=2))
    assert results == [20 * i for i in range(6)]
    assert (tmp_path / "died-2").exists()  # the worker did die
    assert "a worker process died" in capfd.readouterr().err


def test_a_batch_that_kills_every_worker_is_named_after_two_retries(tmp_path):
    items = [(str(tmp_path), i, i, 3) for i in range(4)]
    with pytest.raises(WorkerLost, match="batch 4 of 4") as caught:
        list(executors.LocalExecutor().map(_die_always, items, jobs=2))
    assert caught.value.batch == 3
    assert (tmp_path / "tries").read_text() == "x" * (executors.RETRIES + 1)
    # the pool was replaced: the next study runs
    assert list(executors.LocalExecutor().map(_die_once, items[:2], jobs=2)) == [0, 2]


def _children(pid: int) -> list[int]:
    """The live child processes of ``pid`` (Linux /proc)."""
    kids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            kids.append(int(stat.parent.name))
    return kids


def _without_wall_times(obj):
    if isinstance(obj, dict):
        return {k: _without_wall_times(v) for k, v in obj.items() if "wall" not in k}
    if isinstance(obj, list):
        return [_without_wall_times(v) for v in obj]
    return obj


STUDY = ["reproduce", "--bandwidths", "5", "--seeds", "6", "--methods", "A", "D",
         "--duration", "4", "--settle", "0.5", "--jobs", "2"]


def test_reproduce_survives_a_worker_killed_mid_study_with_the_same_numbers(tmp_path):
    """SIGKILL to one of the study's two workers at its first progress line: exit 0 and
    the JSON of an undisturbed run, bit for bit (wall times aside)."""
    subprocess.run([*ONEWHEEL, *STUDY, "--quiet", "--json", "calm.json"], cwd=tmp_path,
                   check=True, capture_output=True, timeout=600)
    proc = subprocess.Popen([*ONEWHEEL, *STUDY, "--json", "hit.json"], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = proc.stderr.readline()
    assert first, "the study ended before its first progress line"
    deadline = time.monotonic() + 60
    while not (workers := _children(proc.pid)):
        assert time.monotonic() < deadline and proc.poll() is None, "no worker to kill"
        time.sleep(0.05)
    os.kill(workers[0], signal.SIGKILL)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    assert "a worker process died" in err
    calm = json.loads((tmp_path / "calm.json").read_text())
    hit = json.loads((tmp_path / "hit.json").read_text())
    assert _without_wall_times(hit) == _without_wall_times(calm)


def _record_and_block(item):
    """Writes this worker's pid, then runs (sleeps) until it is stopped."""
    folder, index = item
    (Path(folder) / f"pid-{index}").write_text(str(os.getpid()))
    while True:
        time.sleep(0.05)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie (terminated, not yet reaped) is not running
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


def test_ctrl_c_stops_the_running_batches_instead_of_waiting_for_them(tmp_path):
    """Ctrl-C while both workers run a batch: the workers are stopped, not waited for (a
    fit's generation kept the command alive a minute after 'interrupted'), and the next
    study forks a working pool."""
    items = [(str(tmp_path), i) for i in range(2)]
    results = executors.LocalExecutor().map(_record_and_block, items, jobs=2)

    def interrupt(signum, frame):  # Ctrl-C, once both batches run
        if all((tmp_path / f"pid-{i}").exists() for i in range(2)):
            raise KeyboardInterrupt

    old = signal.signal(signal.SIGALRM, interrupt)
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.1, 0.1)
        with pytest.raises(KeyboardInterrupt):
            next(results)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    pids = [int((tmp_path / f"pid-{i}").read_text()) for i in range(2)]
    for _ in range(200):  # terminated at once; allow a loaded machine 10 s to reap them
        if not any(_alive(pid) for pid in pids):
            break
        time.sleep(0.05)
    assert not any(_alive(pid) for pid in pids)
    assert list(executors.LocalExecutor().map(_die_once, [(str(tmp_path), 0, 1, -1)] * 2,
                                              jobs=2)) == [2, 2]


@pytest.fixture
def ray_executor():
    """A local Ray instance (started here, stopped after) whose workers can unpickle this
    module's functions (it is not importable from their path: pickled by value)."""
    ray = pytest.importorskip("ray")
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        yield executors.make("ray")
    finally:
        ray.shutdown()
        ray.cloudpickle.unregister_pickle_by_value(sys.modules[__name__])


@pytest.mark.slow
def test_a_ray_task_whose_worker_dies_runs_again_and_the_results_come_in_order(
        tmp_path, ray_executor):
    """SIGKILL to the Ray worker running one batch, as the out-of-memory killer would: Ray's
    task retry runs it again, and the results come in order."""
    items = [(str(tmp_path), i, 10 * i, 2) for i in range(6)]
    assert list(ray_executor.map(_die_once, items, jobs=2)) == [20 * i for i in range(6)]
    assert (tmp_path / "died-2").exists()  # the worker did die


@pytest.mark.slow
def test_a_ray_task_that_kills_every_worker_is_named_after_two_retries(tmp_path,
                                                                      ray_executor):
    items = [(str(tmp_path), i, i, 3) for i in range(4)]
    with pytest.raises(WorkerLost, match="batch 4 of 4") as caught:
        list(ray_executor.map(_die_always, items, jobs=2))
    assert caught.value.batch == 3
    assert (tmp_path / "tries").read_text() == "x" * (executors.RETRIES + 1)
