"""The vector environment on the batched engine: the same bits as N single environments
(observations, rewards, terminations, truncations, the cost terms), through autoresets and
partial resets, on the random road and the bump; its errors. Skipped without gymnasium."""

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from onewheel_mj.tasks.gym_vector import OneWheelVectorEnv  # noqa: E402

import onewheel_mj  # noqa: E402, F401  (registers the ids)
from onewheel_mj.params import ParameterError  # noqa: E402


def _pair(env_id, n, **kwargs):
    vector = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                                **kwargs)
    sync = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="sync", **kwargs)
    return vector, sync


def _same(a, b) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)


@pytest.mark.parametrize(("env_id", "kwargs"), [
    ("onewheel/Random5Hz-v0", {"time_limit": 0.2}),
    ("onewheel/Bump-v0", {"time_limit": 0.3, "start": 0.05, "observe_road": True,
                          "normalize_action": False}),
])
def test_vector_env_is_n_single_envs_bit_for_bit(env_id, kwargs):
    n = 3
    vector, sync = _pair(env_id, n, **kwargs)
    assert isinstance(vector.unwrapped, OneWheelVectorEnv)
    assert vector.observation_space == sync.observation_space
    assert vector.action_space == sync.action_space
    first_v, first_s = vector.reset(seed=11), sync.reset(seed=11)
    assert _same(first_v[0], first_s[0])
    rng = np.random.default_rng(5)
    high = float(vector.single_action_space.high[0])
    ends, resets = 0, 0
    for t in range(70):
        if t == 7:  # a partial reset: sub-environment 1 runs 7 steps behind the others
            mask = np.array([False, True, False])
            obs_v, _ = vector.reset(options={"reset_mask": mask})
            obs_s, _ = sync.reset(options={"reset_mask": mask.copy()})
            assert _same(obs_v, obs_s)
        actions = (high * rng.uniform(-1, 1, (n, 1))).astype(vector.single_action_space.dtype)
        got, want = vector.step(actions), sync.step(actions)
        for a, b in zip(got[:4], want[:4], strict=True):
            assert _same(np.asarray(a), np.asarray(b)), t
        for key in ("body_acc", "susp_defl", "tyre_defl", "j", "valve_voltage", "seed"):
            assert np.array_equal(got[4][key], want[4][key]), (t, key)
        ends += int(np.count_nonzero(got[2] | got[3]))
        resets += int(np.count_nonzero(got[1] == 0.0))
    assert ends >= 2 * n and resets >= ends - n  # several episodes each, autoreset at each end
    vector.close()
    sync.close()


def test_vector_env_seeds_repeat_and_differ_between_sub_envs():
    def first_steps(seed):
        env = OneWheelVectorEnv(num_envs=2, task="random_5hz", time_limit=0.5, settle=0.0)
        obs, info = env.reset(seed=seed)
        for _ in range(5):
            obs, *_ = env.step(np.zeros((2, 1), dtype=np.float32))
        seeds = info["seed"].copy()
        env.close()
        return obs, seeds

    (obs, seeds), (again, seeds_again) = first_steps(4), first_steps(4)
    assert np.array_equal(obs, again) and np.array_equal(seeds, seeds_again)
    assert seeds[0] != seeds[1] and not np.array_equal(obs[0], obs[1])


def test_vector_env_errors():
    with pytest.raises(ParameterError, match="num_envs"):
        OneWheelVectorEnv(num_envs=0)
    with pytest.raises(ParameterError, match="compiled callbacks"):
        OneWheelVectorEnv(num_envs=2, callbacks_impl="python", time_limit=0.5, settle=0.0)
    env = OneWheelVectorEnv(num_envs=2, time_limit=0.5, settle=0.0)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((2, 1)))
    with pytest.raises(ParameterError, match="first reset"):
        env.reset(options={"reset_mask": np.array([True, False])})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([[np.nan], [0.0]]))
    env.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.reset()
