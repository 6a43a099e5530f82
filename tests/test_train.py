"""onewheel train: its refusals (default run), the exported actor against the trained one
(needs JAX, default run when installed), and short training runs of SAC, TD3 and PPO with a
checkpoint, a resume and the policy run as a method (slow tier)."""

import pickle
import subprocess
import sys

import numpy as np
import pytest

from onewheel_mj.controllers import METHODS
from onewheel_mj.params import ParameterError
from onewheel_mj.training.config import TrainConfig


@pytest.fixture(autouse=True)
def _methods_as_found():
    """A policy:FILE method run here does not stay registered for the other tests."""
    before = set(METHODS)
    yield
    for name in set(METHODS) - before:
        METHODS.pop(name)


def _train(*args):
    return subprocess.run([sys.executable, "-m", "onewheel_mj.cli", "train", *args],
                          capture_output=True, text=True)


@pytest.mark.parametrize(("args", "message"), [
    (["--algo", "dqn"], "--algo 'dqn'; choose one of sac, td3, ppo"),
    (["--task", "Nope-v0"], "--task 'Nope-v0'; choose one of Random5Hz-v0"),
    (["--steps", "0"], "--steps must be an integer >= 1, got 0"),
    (["--reward", "comfort"], "--reward 'comfort'; choose one of j, a_w, task"),
    (["--gamma", "1.5"], "--gamma must be in (0, 1], got 1.5"),
    (["--hidden", "0"], "--hidden must be layer sizes >= 1"),
    (["--action-scale", "-1"], "--action-scale must be a voltage > 0"),
    (["--out", "/nonexistent/dir/p.zip"], "directory '/nonexistent/dir' does not exist"),
])
def test_train_refuses_bad_arguments_with_one_line_and_exit_2(tmp_path, args, message):
    out = _train("--out", str(tmp_path / "p.zip"), *args)
    assert out.returncode == 2, out.stderr
    assert message in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())


def test_resume_refuses_a_missing_or_foreign_checkpoint(tmp_path):
    from onewheel_mj.training import checkpoint

    config = TrainConfig(algo="td3", steps=100, out=str(tmp_path / "p.zip"))
    with pytest.raises(ParameterError, match="no checkpoint"):
        checkpoint.load_checked(config)
    saved = {"format": checkpoint.FORMAT, "version": checkpoint.VERSION, "steps": 50,
             "config": TrainConfig(algo="sac", steps=100).to_dict()}
    with open(config.checkpoint_path(), "wb") as f:
        pickle.dump(saved, f)
    with pytest.raises(ParameterError, match="trained with --algo 'sac'; this run asks 'td3'"):
        checkpoint.load_checked(config)
    with open(config.checkpoint_path(), "wb") as f:
        f.write(b"not a pickle")
    with pytest.raises(ParameterError, match="is not a checkpoint"):
        checkpoint.load_checked(config)


def test_resume_reads_a_checkpoint_from_before_the_action_history(tmp_path):
    """A checkpoint written before --action-history existed (no such field; action scale
    None, the valve's whole range) resumes a run asking for no history at 10 V, and is
    refused, naming the field, by a run asking for a history."""
    from onewheel_mj.training import checkpoint

    old = TrainConfig(algo="td3", steps=100, action_scale=None).to_dict()
    del old["action_history"]
    saved = {"format": checkpoint.FORMAT, "version": checkpoint.VERSION, "steps": 50,
             "config": old}
    same = TrainConfig(algo="td3", steps=100, out=str(tmp_path / "p.zip"),
                       action_history=0, action_scale=10.0)
    with open(same.checkpoint_path(), "wb") as f:
        pickle.dump(saved, f)
    assert checkpoint.load_checked(same)["steps"] == 50
    with pytest.raises(ParameterError, match="--action-history 0; this run asks 8"):
        checkpoint.load_checked(TrainConfig(algo="td3", steps=100, out=same.out,
                                            action_scale=10.0))


def test_exported_actor_is_the_trained_actor():
    jax = pytest.importorskip("jax")
    from onewheel_mj.controllers.policy import Policy
    from onewheel_mj.training import networks

    layers = networks.mlp_init(jax.random.PRNGKey(3), [7, 16, 16, 2])
    layers = [(w * 50.0, b + 0.1) for w, b in layers]  # not the near-zero initial outputs
    weights, biases = networks.export_actor(layers)
    high = np.full(7, 1e3)
    policy = Policy(weights, biases, tuple("abcdefg"), -high, high, np.zeros(7), np.ones(7))
    obs = np.random.default_rng(0).normal(0, 1, (32, 7)).astype(np.float32)
    trained = np.tanh(np.asarray(networks.mlp_apply(layers, obs))[:, :1])
    assert np.ptp(trained) > 0.5
    np.testing.assert_allclose(policy.act(obs.astype(float)), trained, atol=1e-5)


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["sac", "td3", "ppo"])
def test_short_training_checkpoints_resumes_and_runs_as_a_method(tmp_path, algo):
    pytest.importorskip("jax")
    import onewheel_mj
    from onewheel_mj.controllers.policy import load_policy
    from onewheel_mj.spec import RunSpec

    out = tmp_path / "policy.zip"
    common = ["--algo", algo, "--num-envs", "2", "--out", str(out), "--learning-starts",
              "200", "--batch-size", "32", "--rollout", "50", "--log-every", "200",
              "--hidden", "16", "16", "--reward", "a_w" if algo == "td3" else "j"]
    first = _train(*common, "--steps", "600", "--checkpoint-every", "300")
    assert first.returncode == 0, first.stderr
    assert "step 600/600" in first.stderr and out.exists()
    again = _train(*common, "--steps", "1000", "--resume")
    assert again.returncode == 0, again.stderr
    assert "resumed from" in again.stderr and "step 1000/1000" in again.stderr
    policy = load_policy(out)
    assert policy.trained_on["algo"] == algo and policy.trained_on["steps"] >= 1000
    result = onewheel_mj.run(RunSpec(settle=0.2, duration=0.5).replace(
        **{"controller.name": f"policy:{out}"}))
    assert np.isfinite(result.rms["J"])
