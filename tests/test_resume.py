"""Resumable studies (issue 22): reproduce, sweep, compare, montecarlo and freqresp save their
finished runs in a state file after every batch; a study interrupted after k batches and run
again with the same state gives the document of an uninterrupted run, bit for bit (wall
times aside), running only the runs that were missing; a state written for another study or
plan is refused before any run; a batch lost for good leaves a document of the finished
runs, marked incomplete."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from onewheel_mj.errors import StudyIncomplete, WorkerLost
from onewheel_mj.experiments import batch, executors, resume
from onewheel_mj.experiments.study import get, recognise
from onewheel_mj.jsonio import json_text
from onewheel_mj.params import ParameterError
from onewheel_mj.spec import RunSpec

ONEWHEEL = [sys.executable, "-m", "onewheel_mj.cli"]
SHORT = RunSpec(duration=0.5, settle=0.1)

# Per study: a small plan with several batches (calibrations, groups) to interrupt.
PLANS = {
    "reproduce": (SHORT, {"bandwidths": [5.0, 2.5], "seeds": [0, 1], "methods": ["A", "D"]}),
    "sweep": (SHORT, {"param": "actuator.dead_time", "values": [0.02, 0.03], "seeds": [0, 1],
                      "methods": ["A", "B"]}),
    "compare": (SHORT, {"methods": ["A", "B"], "levels": [5.0], "seeds": [0, 1]}),
    "montecarlo": (SHORT, {"method": "B", "vary": ["body_mass=+-10%"], "samples": 2,
                           "seeds": [0, 1]}),
    "freqresp": (RunSpec(duration=2.0, settle=0.1), {"methods": ["A", "B"], "seeds": [0, 1],
                                                      "sweep": False}),
}


def _without_wall_times(obj):
    if isinstance(obj, dict):
        return {k: _without_wall_times(v) for k, v in obj.items() if "wall" not in k}
    if isinstance(obj, list):
        return [_without_wall_times(v) for v in obj]
    return obj


def _document(result) -> dict:
    return _without_wall_times(json.loads(json_text(result.to_document())))


class _Interrupt(Exception):
    """Raised in place of the (k+1)-th batch: the study stops there."""


def _counting(monkeypatch, stop_after: int | None = None, error=_Interrupt) -> list[list]:
    """The batches the studies run in this process (each a list of its runs' keys); with
    ``stop_after``, the batch after that many raises ``error``."""
    ran: list[list] = []
    real = batch.run_batch_of

    def counted(specs):
        if stop_after is not None and len(ran) >= stop_after:
            raise error
        ran.append([resume.spec_key(s) for s in specs])
        return real(specs)

    monkeypatch.setattr(batch, "run_batch_of", counted)
    return ran


class _InTurn:
    """The local executor's batches (``jobs`` of them per call), run in this process."""

    name = "local"

    def map(self, fn, items, jobs, on_done=None):
        return executors._in_turn(fn, items, on_done)


@pytest.mark.parametrize("name", sorted(PLANS))
def test_a_study_interrupted_after_k_batches_resumes_to_the_same_bits(name, tmp_path,
                                                                      monkeypatch):
    """Two batches per call (``jobs=2``), run in this process so that they can be counted."""
    study = get(name)
    spec, inputs = PLANS[name]
    plan = study.plan(spec, **inputs)
    monkeypatch.setattr(executors, "current", _InTurn)
    with monkeypatch.context() as m:
        calm_batches = _counting(m)
        calm = _document(study.execute(plan, jobs=2))
    assert len(calm_batches) >= 2, "the plan must have batches to interrupt between"
    state = tmp_path / "study.state"
    k = len(calm_batches) // 2
    with monkeypatch.context() as m:
        first = _counting(m, stop_after=k)
        with pytest.raises(_Interrupt):
            study.execute(plan, jobs=2, state=state)
    assert len(first) == k and state.exists()
    with monkeypatch.context() as m:
        second = _counting(m)
        resumed = _document(study.execute(plan, jobs=2, state=state))
    assert resumed == calm
    saved = {key for b in first for key in b}
    again = [key for b in second for key in b]
    assert not saved & set(again)  # none of the saved runs ran again
    assert saved | set(again) == {key for b in calm_batches for key in b}


def test_every_resumable_study_is_covered_here():
    from onewheel_mj.experiments.study import studies

    assert {n for n, s in studies().items() if s.resumable} == set(PLANS)


def test_a_state_for_another_plan_or_study_is_refused_before_any_run(tmp_path, monkeypatch):
    study = get("reproduce")
    state = tmp_path / "s.state"
    study.execute(study.plan(SHORT, bandwidths=[5.0], seeds=[0], methods=["A"],
                             amplitude="given"), state=state)
    ran = _counting(monkeypatch)
    other = study.plan(SHORT, bandwidths=[5.0], seeds=[0, 1], methods=["A"], amplitude="given")
    with pytest.raises(ParameterError, match=r"written for another study \(differs in: seeds"):
        study.execute(other, state=state)
    sweep = get("sweep")
    with pytest.raises(ParameterError, match="the reproduce study, not sweep"):
        sweep.execute(sweep.plan(SHORT, param="actuator.dead_time", values=[0.02],
                                 seeds=[0], methods=["A"]), state=state)
    assert ran == []
    (tmp_path / "junk").write_text("{}")
    with pytest.raises(ParameterError, match="is not a onewheel-mj/study-state file"):
        study.execute(other, state=tmp_path / "junk")


def test_a_damaged_state_is_refused_in_one_line(tmp_path):
    study = get("reproduce")
    plan = study.plan(SHORT, bandwidths=[5.0], seeds=[0], methods=["A"], amplitude="given")
    state = tmp_path / "s.state"
    study.execute(plan, state=state)
    state.write_bytes(state.read_bytes()[:-10])
    with pytest.raises(ParameterError, match="is truncated"):
        study.execute(plan, state=state)


def test_a_state_file_loads_no_foreign_code(tmp_path):
    import pickle

    store = resume.RunStore(tmp_path / "s.state", {"study": "x"})
    store.add([("0" * 64, os.system)])  # a pickle naming a function outside the package
    with pytest.raises(ParameterError, match="a saved run cannot be read"):
        resume.RunStore(tmp_path / "s.state", {"study": "x"}).get("0" * 64)
    assert pickle.loads(pickle.dumps(os.system)) is os.system  # pickle itself would load it


class _LosesBatch:
    """An executor whose batch ``lost`` (0-based, over the whole study) dies for good: the
    batches before it run, in this process."""

    name = "local"

    def __init__(self, lost: int) -> None:
        self.lost, self.seen = lost, 0

    def map(self, fn, items, jobs, on_done=None):
        for i, item in enumerate(items):
            if self.seen == self.lost:
                raise WorkerLost(f"batch {i + 1} of {len(items)}: its worker process died on "
                                 f"each of 3 tries", batch=i)
            self.seen += 1
            result = fn(item)
            if on_done is not None:
                on_done(i, result)
            yield result


def test_a_batch_lost_for_good_leaves_a_document_of_the_finished_runs(tmp_path):
    study = get("reproduce")
    spec, inputs = PLANS["reproduce"]
    plan = study.plan(spec, **inputs)
    state = tmp_path / "s.state"
    with executors.using(_LosesBatch(lost=2)), pytest.raises(StudyIncomplete) as caught:
        study.execute(plan, state=state)
    doc = caught.value.document
    assert doc["schema"] == "onewheel-mj/reproduce"
    assert doc["incomplete"]["finished"] == len(doc["runs"]) == 4  # two calibration steps
    assert [(m["method"], m["seed"]) for m in doc["incomplete"]["missing"]] == \
        [("A", 0), ("A", 1)]
    assert "batch 1 of 1" in doc["incomplete"]["reason"]
    with pytest.raises(ParameterError, match="incomplete reproduce"):
        recognise(doc)  # onewheel plot refuses it
    resumed = study.execute(plan, state=state)  # the finished runs are kept for a resume
    assert len(resumed.data["calibration"]["5.0"]["history"]) >= 2


def test_the_command_writes_the_incomplete_document_and_exits_1(tmp_path, monkeypatch,
                                                                capsys):
    from onewheel_mj.cli import main

    monkeypatch.chdir(tmp_path)
    lossy = _LosesBatch(lost=1)
    monkeypatch.setattr(executors, "make", lambda name, address=None: lossy)
    code = main(["reproduce", "--bandwidths", "5", "--seeds", "2", "--methods", "A",
                 "--duration", "0.5", "--settle", "0.1", "--jobs", "1", "--quiet", "--json",
                 "out.json"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    assert len(err) == 1 and err[0].startswith("onewheel: study incomplete: batch 1 of 1")
    assert "2 finished run(s) written to out.json" in err[0]
    doc = json.loads(Path("out.json").read_text())
    assert doc["incomplete"]["missing"] and len(doc["runs"]) == 2
    assert Path("out.json.state").exists()


STUDY = ["reproduce", "--bandwidths", "5", "--seeds", "4", "--methods", "A", "D",
         "--duration", "2", "--settle", "0.2", "--jobs", "2"]


def test_a_study_killed_with_sigkill_resumes_from_its_state_to_the_same_json(tmp_path):
    """The parent killed (SIGKILL) after its first finished runs: the same command again
    reads them back ('saved' progress lines), ends with exit 0 and the JSON of an
    undisturbed run, and removes its state file."""
    subprocess.run([*ONEWHEEL, *STUDY, "--quiet", "--json", "calm.json"], cwd=tmp_path,
                   check=True, capture_output=True, timeout=600)
    assert not (tmp_path / "calm.json.state").exists()  # a finished study removes it
    proc = subprocess.Popen([*ONEWHEEL, *STUDY, "--json", "hit.json"], cwd=tmp_path,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 300
    while "calibration 2" not in proc.stderr.readline():  # the first calibration is saved
        assert time.monotonic() < deadline and proc.poll() is None, "no second calibration"
    os.killpg(proc.pid, signal.SIGKILL)  # the parent and its workers, as a crash would
    proc.wait(timeout=60)
    assert (tmp_path / "hit.json.state").exists() and not (tmp_path / "hit.json").exists()
    again = subprocess.run([*ONEWHEEL, *STUDY, "--json", "hit.json"], cwd=tmp_path,
                           capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert "saved" in again.stderr
    calm = json.loads((tmp_path / "calm.json").read_text())
    hit = json.loads((tmp_path / "hit.json").read_text())
    assert _without_wall_times(hit) == _without_wall_times(calm)
    assert not (tmp_path / "hit.json.state").exists()


def test_ctrl_c_keeps_the_finished_batches_and_another_command_line_is_refused(
        tmp_path, monkeypatch, capsys):
    """Ctrl-C in the third batch (exit 130) keeps the two finished ones; the same command
    resumes from them; another --seeds with that state is refused in one line, exit 2."""
    from onewheel_mj.cli import main

    monkeypatch.chdir(tmp_path)
    command = ["reproduce", "--bandwidths", "5", "--methods", "A", "--duration", "0.5",
               "--settle", "0.1", "--jobs", "1", "--quiet", "--json", "out.json"]
    with monkeypatch.context() as m:
        first = _counting(m, stop_after=2, error=KeyboardInterrupt)
        assert main([*command, "--seeds", "2"]) == 130
    assert [len(b) for b in first] == [2, 2] and Path("out.json.state").exists()
    capsys.readouterr()
    assert main([*command, "--seeds", "3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["onewheel: error: --state 'out.json.state' was written for another study "
                   "(differs in: seeds); use another file or delete it"]
    with monkeypatch.context() as m:
        second = _counting(m)
        assert main([*command, "--seeds", "2"]) == 0
    assert second and not {k for b in first for k in b} & {k for b in second for k in b}
    assert not Path("out.json.state").exists()
