"""The training run: the vector environment, the learner, progress, checkpoints, the policy.

:func:`train` runs a :class:`~onewheel_mj.training.config.TrainConfig` on the vector
environment (:mod:`onewheel_mj.tasks.gym_vector`), prints a progress line every
``log_every`` steps (steps/s, episodes, mean episode return, mean episode J over the
recorded part, the learner's losses), writes the checkpoint atomically every
``checkpoint_every`` steps and at the end, and writes the policy file
(:func:`onewheel_mj.controllers.policy.save_policy`). ``resume`` continues from the
checkpoint: the learner, its optimiser, the replay buffer, the normalisation, the random
states and the curve as they were; the environments start new episodes (seeded from the
step count), so a resumed run is not the bits of an uninterrupted one.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable

import numpy as np

from onewheel_mj.training import checkpoint as ckpt
from onewheel_mj.training.config import TrainConfig
from onewheel_mj.training.signals import ActionHistory, ObsNorm, Reward


class EpisodeStats:
    """Per environment: the running episode's return and J; the last episodes' means."""

    def __init__(self, n: int, settle_steps: int, keep: int = 20) -> None:
        self.settle = settle_steps
        self.ret, self.j, self.length = np.zeros(n), np.zeros(n), np.zeros(n, np.int64)
        self.returns: deque = deque(maxlen=keep)
        self.js: deque = deque(maxlen=keep)
        self.episodes = 0

    def step(self, reward, j, valid, ended) -> None:
        self.ret += np.where(valid, reward, 0.0)
        recorded = valid & (self.length >= self.settle)
        self.j += np.where(recorded, j, 0.0)
        self.length += valid
        for i in np.flatnonzero(ended):
            self.returns.append(float(self.ret[i]))
            counted = self.length[i] - self.settle
            self.js.append(float(self.j[i] / counted) if counted > 0 else float("nan"))
            self.ret[i] = self.j[i] = self.length[i] = 0
            self.episodes += 1

    def summary(self) -> dict:
        def mean(values) -> float:
            return float(np.mean(values)) if values else float("nan")

        return {"episodes": self.episodes, "return": mean(self.returns), "J": mean(self.js)}


class Run:
    """One training run's environment, signals, learner and bookkeeping."""

    def __init__(self, config: TrainConfig, say: Callable[[str], None]) -> None:
        import gymnasium

        import onewheel_mj  # noqa: F401 (registers the ids)

        self.config, self.say = config, say
        self.env = gymnasium.make_vec(config.env_id, num_envs=config.num_envs,
                                      vectorization_mode="vector_entry_point")
        inner = self.env.unwrapped
        self.task = inner._task
        self.max_voltage = inner.max_voltage
        self.action_scale = config.action_scale or self.max_voltage
        self.action_ratio = self.action_scale / self.max_voltage
        self.obs_dim = self.env.single_observation_space.shape[0]
        self.reward = Reward(config.reward, config.num_envs, self.task.reward_scale)
        self.stats = EpisodeStats(config.num_envs, int(round(self.task.settle / 0.01)))
        self.rng = np.random.default_rng(config.seed)
        self.steps, self.base_wall, self.curve = 0, 0.0, []
        self.t0 = time.perf_counter()
        self.norm = ObsNorm(config.obs_norm, self.obs_dim)
        self.history = ActionHistory(config.num_envs, config.action_history)
        self.input_dim = self.obs_dim + config.action_history  # the networks' input
        self.since = (0, self.t0)  # (steps, time) at the last progress line

    def elapsed(self) -> float:
        """Training wall time [s], the checkpointed runs' included."""
        return self.base_wall + time.perf_counter() - self.t0

    def passive_episode(self) -> None:
        """``passive`` normalisation: the RMS of each observation over one passive episode."""
        obs, _ = self.env.reset(seed=self.config.seed + 10**6)
        seen = [obs]
        for _ in range(self.task.n_steps):
            obs, *_ = self.env.step(np.zeros((self.config.num_envs, 1), np.float32))
            seen.append(obs)
        self.norm.calibrate(np.concatenate(seen))

    def env_actions(self, actions: np.ndarray) -> np.ndarray:
        return np.clip(np.asarray(actions, np.float64) * self.action_ratio, -1.0, 1.0)

    def log(self, learner: dict) -> None:
        """A progress line, and the curve's point."""
        now = time.perf_counter()
        rate = (self.steps - self.since[0]) / max(now - self.since[1], 1e-9)
        self.since = (self.steps, now)
        summary = self.stats.summary()
        self.curve.append({"steps": self.steps, "wall_s": round(self.elapsed(), 2),
                           **summary, **learner})
        losses = "  ".join(f"{k} {v:.4g}" for k, v in learner.items())
        self.say(f"step {self.steps}/{self.config.steps}  {rate:.0f} steps/s  episodes "
                 f"{summary['episodes']}  return {summary['return']:.4g}  J "
                 f"{summary['J']:.4g}  {losses}")

    def trained_on(self) -> dict:
        physics = self.env.unwrapped._single.physics
        from onewheel_mj.spec import RunSpec

        spec = RunSpec().replace(rig=physics.params, model=physics.settings).to_dict()
        return {"task": self.config.env_id, "task_name": self.env.unwrapped.task_name,
                "rig": spec["rig"], "model": spec["model"], "algo": self.config.algo,
                "steps": self.steps, "reward": self.config.reward,
                "obs_norm": self.config.obs_norm, "action_history": self.config.action_history,
                "seed": self.config.seed,
                "num_envs": self.config.num_envs, "hidden": list(self.config.hidden),
                "wall_s": round(self.elapsed(), 1), "curve": self.curve}


def train(config: TrainConfig, say: Callable[[str], None] = print,
          resume: bool = False) -> dict:
    """Run ``config`` (from its checkpoint with ``resume``); the last progress summary."""
    from onewheel_mj.training import single_threaded_jax

    single_threaded_jax()
    from onewheel_mj.training import learners

    saved = ckpt.load_checked(config) if resume else None  # a bad checkpoint: before work
    run = Run(config, say)
    try:
        learner = learners.make(config, run.input_dim)
        if saved is not None:
            ckpt.restore(saved, run, learner)
            say(f"resumed from {config.checkpoint_path()} at step {run.steps}")
        elif config.obs_norm == "passive":
            run.passive_episode()
        learner.run(run)
        ckpt.save(config, run, learner)
        learners.write_policy(config, run, learner)
        return run.curve[-1] if run.curve else run.stats.summary()
    finally:
        run.env.close()
