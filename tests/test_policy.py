"""A trained policy as a method (``policy:FILE``): the file's round trip with NumPy weights,
the same bits alone and in a batch, in the studies and the tasks, and every refusal."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import onewheel_mj
from onewheel_mj.backends.base import SENSOR_FIELDS, SensorReading
from onewheel_mj.controllers import METHODS, make_controller, method_info
from onewheel_mj.controllers.policy import Policy, load_policy, save_policy
from onewheel_mj.params import ParameterError
from onewheel_mj.runner import run_batch
from onewheel_mj.spec import RunSpec

SHORT = {"settle": 0.2, "duration": 0.5}


def small_policy(keys=SENSOR_FIELDS, hidden=(8, 8), seed=0, **fields) -> Policy:
    """A random actor with the environment's bounds and a plausible normalisation."""
    rng = np.random.default_rng(seed)
    sizes = [len(keys) + fields.get("action_history", 0), *hidden, 1]
    weights = tuple(rng.normal(0, 0.5, (o, i)) for i, o in zip(sizes[:-1], sizes[1:],
                                                                strict=True))
    biases = tuple(rng.normal(0, 0.1, o) for o in sizes[1:])
    bound = {"body_acc": 1e3, "wheel_acc": 1e3, "body_vel": 10.0, "wheel_vel": 10.0,
             "body_disp": 1.0, "wheel_disp": 1.0, "table_disp": 1.0, "road": 1.0}
    high = np.array([bound[k] for k in keys])
    scale = np.array([{"body_acc": 1.0, "wheel_acc": 5.0}.get(k, 0.01) for k in keys])
    trained_on = {"task": "random_5hz", "algo": "test", "rig": RunSpec().to_dict()["rig"]}
    return Policy(weights, biases, tuple(keys), -high, high, np.zeros(len(keys)), scale,
                  trained_on=trained_on, **fields)


@pytest.fixture(autouse=True)
def _methods_as_found():
    """Each test leaves METHODS as it found it (a policy:FILE method stays registered, and
    the tests that run every registered method would meet this test's files)."""
    before = set(METHODS)
    yield
    for name in set(METHODS) - before:
        METHODS.pop(name)


@pytest.fixture
def policy_file(tmp_path):
    path = tmp_path / "policy.zip"
    save_policy(path, small_policy())
    return str(path)


def test_policy_file_round_trip_with_numpy_weights(tmp_path, policy_file):
    policy, loaded = small_policy(), load_policy(policy_file)
    assert loaded.header() == json.loads(json.dumps(policy.header()))
    for a, b in zip((*policy.weights, *policy.biases), (*loaded.weights, *loaded.biases),
                    strict=True):
        assert np.array_equal(a, b)
    obs = np.random.default_rng(1).normal(0, [1, 5, .05, .05, .003, .003, .003], (50, 7))
    assert np.array_equal(policy.act(obs), loaded.act(obs))
    assert np.all(np.abs(loaded.act(obs)) <= 1.0) and np.ptp(loaded.act(obs)) > 0.1
    # a rig's action does not depend on its batch
    alone = np.concatenate([loaded.act(obs[i:i + 1]) for i in range(len(obs))])
    assert np.array_equal(alone, loaded.act(obs))
    assert not list(tmp_path.glob(".*"))  # written atomically: no temporary left


def test_policy_runs_as_a_method_alone_and_in_a_batch(policy_file):
    method = f"policy:{policy_file}"
    assert method_info(method).batched
    specs = [RunSpec(**SHORT).replace(**{"controller.name": method, "seed": s})
             for s in range(3)]
    batch = run_batch(specs)
    for spec, result in zip(specs, batch, strict=True):
        alone = onewheel_mj.run(spec)
        assert alone.rms["J"] == result.rms["J"] and np.isfinite(alone.rms["J"])
        assert np.array_equal(alone.series["valve_voltage"], result.series["valve_voltage"])
    passive = onewheel_mj.run(RunSpec(**SHORT).replace(seed=0))
    assert batch[0].rms["J"] != passive.rms["J"]  # the valve moved


def test_policy_in_a_task_gives_the_run_s_numbers(policy_file):
    from onewheel_mj import tasks

    env = tasks.load("random_5hz", {"seed": 2, "time_limit": 0.7, "settle": 0.2})
    episode = tasks.run_policy(env, f"policy:{policy_file}")
    env.close()
    run = onewheel_mj.run(RunSpec(settle=0.2, duration=0.5, seed=2).replace(
        **{"controller.name": f"policy:{policy_file}"}))
    assert episode.rms["J"] == run.rms["J"]


def test_policy_refusals(tmp_path, policy_file):
    missing = tmp_path / "none.zip"
    with pytest.raises(ParameterError, match="no such file"):
        method_info(f"policy:{missing}")
    text = tmp_path / "text.zip"
    text.write_text("not a zip")
    with pytest.raises(ParameterError, match="not a policy archive"):
        method_info(f"policy:{text}")
    road = tmp_path / "road.zip"
    save_policy(road, small_policy(keys=(*SENSOR_FIELDS, "road")))
    with pytest.raises(ParameterError, match="observes 'road'"):
        make_controller(f"policy:{road}")
    slow = small_policy()
    slow.trained_on["rig"] = {**slow.trained_on["rig"], "control_period": 0.02}
    save_policy(tmp_path / "slow.zip", slow)
    with pytest.raises(ParameterError, match="control_period=0.02"):
        make_controller(f"policy:{tmp_path / 'slow.zip'}")
    old = tmp_path / "old.zip"
    with np.load(policy_file) as archive:
        arrays = {k: archive[k] for k in archive.files}
    arrays["header"] = np.array(json.dumps({**json.loads(str(arrays["header"])), "version": 0}))
    with open(old, "wb") as f:
        np.savez(f, **arrays)
    with pytest.raises(ParameterError, match="version 0"):
        load_policy(old)


def test_policy_cli_errors_are_one_line_exit_2(tmp_path):
    out = subprocess.run([sys.executable, "-m", "onewheel_mj.cli", "run", "--method",
                          f"policy:{tmp_path / 'none.zip'}"], capture_output=True, text=True)
    assert out.returncode == 2 and "no such file" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def test_action_history_policy_keeps_its_own_actions_alone_and_in_a_batch(tmp_path):
    """A policy observing its last actions: the file keeps the length; the controller
    starts from zeros at each run and feeds back its own outputs, newest first, the same
    bits alone and in a batch; a file without the field (format 1 as first written) reads
    as no history."""
    policy = small_policy(action_history=3, seed=4)
    path = tmp_path / "history.zip"
    save_policy(path, policy)
    assert load_policy(path).action_history == 3
    assert policy.header()["version"] == 2 and small_policy().header()["version"] == 1
    controller = make_controller(f"policy:{path}")
    obs = np.random.default_rng(2).normal(0, [1, 5, .05, .05, .003, .003, .003], (6, 7))
    readings = [SensorReading(0.01 * k, *row) for k, row in enumerate(obs)]
    for _ in range(2):  # reset starts again from zeros
        controller.reset()
        got = [controller.step(r) for r in readings]
        history, want = np.zeros(3), []
        for row in obs:
            action = policy.act(np.concatenate([row, history])[None])[0, 0]
            history = np.concatenate([[action], history[:-1]])
            want.append(action * policy.action_scale)
        assert got == want
    assert np.ptp(got) > 0.1
    specs = [RunSpec(**SHORT).replace(**{"controller.name": f"policy:{path}", "seed": s})
             for s in range(3)]
    for spec, result in zip(specs, run_batch(specs), strict=True):
        alone = onewheel_mj.run(spec)
        assert np.array_equal(alone.series["valve_voltage"], result.series["valve_voltage"])
    with np.load(path) as archive:
        arrays = {k: archive[k] for k in archive.files}
    header = json.loads(str(arrays["header"]))
    del header["action_history"]
    arrays["header"] = np.array(json.dumps(header))
    with open(tmp_path / "first.zip", "wb") as f:
        np.savez(f, **arrays)
    with pytest.raises(ParameterError,
                       match=r"\(8, 10\) after 7 inputs \(7 observations, 0 past actions\)"):
        load_policy(tmp_path / "first.zip")  # its weights take 10 inputs
    save_policy(tmp_path / "none.zip", small_policy())
    assert load_policy(tmp_path / "none.zip").action_history == 0


def test_action_history_in_training_is_the_controller_s(tmp_path):
    """The observation the learner sees (the vector environment's sensors, then
    :class:`ActionHistory`) is the one the policy's controller builds in a task run of the
    same episode: the same valve voltages, bit for bit."""
    gymnasium = pytest.importorskip("gymnasium")
    from onewheel_mj import tasks
    from onewheel_mj.training.signals import ActionHistory

    policy = small_policy(action_history=4, seed=5)
    path = tmp_path / "history.zip"
    save_policy(path, policy)
    options = {"seed": 3, "time_limit": 0.7, "settle": 0.2}
    env = gymnasium.make_vec("onewheel/Random5Hz-v0", num_envs=1,
                             vectorization_mode="vector_entry_point", **options)
    history = ActionHistory(1, 4)
    obs, _ = env.reset(seed=0)
    volts = []
    for _ in range(70):
        action = policy.act(history.observe(obs))
        obs, _, _, _, info = env.step(action)
        history.push(action)
        volts.append(float(info["valve_voltage"][0]))
    env.close()
    task = tasks.load("random_5hz", options)
    episode = tasks.run_policy(task, f"policy:{path}")
    task.close()
    recorded = episode.series["valve_voltage"]
    assert np.array_equal(np.array(volts[20:20 + len(recorded)]), recorded)
    assert np.ptp(recorded) > 0.1


ROOT = Path(__file__).resolve().parents[1]
BASELINES = sorted((ROOT / "docs" / "results").glob("policy-baseline*.json"))


def test_the_learned_baselines_are_committed():
    assert len(BASELINES) >= 1


@pytest.mark.parametrize("baseline", BASELINES, ids=lambda p: p.stem)
def test_committed_learned_baseline_is_what_its_policy_gives(baseline):
    """The docs' learned baselines (docs/tasks.md): each committed comparison's policy and
    passive rows are what its committed policy file and the code give now, on the same
    seeds, and its training record is the file's own. rtol 1e-9: the runs are
    deterministic, so only a change of the physics, the controller or the file moves them
    (beyond a libm's last bits on another machine)."""
    spec = importlib.util.spec_from_file_location("compare_policy",
                                                  ROOT / "scripts" / "compare_policy.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    study = json.loads(baseline.read_text())
    path = ROOT / study["policy"]["file"]
    policy = load_policy(path)
    assert study["policy"]["trained_on"]["steps"] == policy.trained_on["steps"]
    assert study["policy"]["action_history"] == policy.action_history > 0
    assert len(study["policy"]["curve"]) == len(policy.trained_on["curve"]) > 10
    for bandwidth, rows in study["bandwidths"].items():
        for method in ("A", f"policy:{path}"):
            got = script.measures(method, float(bandwidth), study["seeds"])
            want = rows["policy" if method != "A" else "A"]
            for key in study["columns"]:
                assert got[key] == pytest.approx(want[key], rel=1e-9, abs=1e-12), (
                    bandwidth, method, key)
