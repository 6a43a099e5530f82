"""The learners' loops on the vector environment: off-policy (SAC, TD3) and PPO; the policy
file at the end.

Under Gymnasium's ``NEXT_STEP`` autoreset the step after an episode's end only resets that
environment: its transition is not one (``valid`` is False) and is neither stored nor
counted. A truncated episode (the time limit) is bootstrapped: the off-policy targets keep
``1 - terminated``; PPO adds gamma V(final observation) to the last reward.
"""

from __future__ import annotations

import numpy as np

from onewheel_mj.training import checkpoint as ckpt
from onewheel_mj.training.config import TrainConfig

BUFFER_MAX = 1_000_000


def make(config: TrainConfig, obs_dim: int):
    """The learner of ``config.algo``."""
    return (PPO if config.algo == "ppo" else OffPolicy)(config, obs_dim)


class _Schedule:
    """Progress lines and checkpoints every so many steps."""

    def __init__(self, config: TrainConfig, steps: int) -> None:
        self.config = config
        self.next_log = (steps // config.log_every + 1) * config.log_every
        self.next_save = (steps // config.checkpoint_every + 1) * config.checkpoint_every

    def tick(self, run, learner) -> None:
        if run.steps >= self.next_log or run.steps >= self.config.steps:
            run.log(learner.last)
            self.next_log += self.config.log_every * max(
                1, (run.steps - self.next_log) // self.config.log_every + 1)
        if run.steps >= self.next_save and run.steps < self.config.steps:
            ckpt.save(self.config, run, learner)
            write_policy(self.config, run, learner)  # the policy so far, usable at once
            self.next_save += self.config.checkpoint_every * max(
                1, (run.steps - self.next_save) // self.config.checkpoint_every + 1)


class _Stepper:
    """One vector step with its reward, validity and statistics; the observations carry
    the action history (:class:`~onewheel_mj.training.signals.ActionHistory`)."""

    def __init__(self, run) -> None:
        self.run = run
        every = np.arange(run.config.num_envs)
        run.reward.restart(every)
        run.history.restart(every)
        obs, _ = run.env.reset(seed=run.config.seed + run.steps)
        self.obs = run.history.observe(obs)
        self.prev_end = np.zeros(run.config.num_envs, dtype=bool)

    def step(self, actions: np.ndarray) -> tuple:
        """(obs, next_obs, reward, terminated, truncated, valid) of one step."""
        run = self.run
        nxt, task_reward, term, trunc, info = run.env.step(run.env_actions(actions))
        valid = ~self.prev_end
        run.history.push(actions)
        if self.prev_end.any():
            reset = np.flatnonzero(self.prev_end)
            run.reward.restart(reset)
            run.history.restart(reset)
        reward = run.reward(nxt, task_reward, info)
        run.stats.step(reward, info["j"], valid, (term | trunc) & valid)
        run.norm.update(nxt[valid])
        nxt = run.history.observe(nxt)
        obs, self.obs, self.prev_end = self.obs, nxt, term | trunc
        run.steps += int(np.count_nonzero(valid))
        return obs, nxt, reward, term, trunc, valid


class OffPolicy:
    """SAC or TD3 (:mod:`.offpolicy`) with a replay buffer of raw observations (normalised
    when sampled)."""

    def __init__(self, config: TrainConfig, obs_dim: int) -> None:
        import jax

        from onewheel_mj.training import offpolicy

        self.config, self.algo = config, config.algo
        init = jax.random.PRNGKey(config.seed)
        self.state = offpolicy.init_state(config.algo, init, obs_dim, config.hidden,
                                          config.learning_rate)
        self.buffer = offpolicy.ReplayBuffer(min(config.steps, BUFFER_MAX), obs_dim)
        self.chunk = max(1, round(config.num_envs * config.updates_per_step))
        self.owed, self.last = 0.0, {}

    def _actions(self, run, obs: np.ndarray) -> np.ndarray:
        from onewheel_mj.training import offpolicy

        if run.steps < self.config.learning_starts:
            return run.rng.uniform(-1.0, 1.0, (len(obs), 1)).astype(np.float32)
        noise = run.rng.standard_normal((len(obs), 1), np.float32)
        return np.asarray(offpolicy.act(self.algo, self.state["actor"], run.norm(obs), noise))

    def _learn(self, run, new: int) -> None:
        from onewheel_mj.training import offpolicy

        c = self.config
        if run.steps < c.learning_starts or self.buffer.size < c.batch_size:
            return
        self.owed += new * c.updates_per_step
        while self.owed >= self.chunk:
            obs, act, rew, nxt, done = self.buffer.sample(run.rng, self.chunk, c.batch_size)
            noise = run.rng.standard_normal((self.chunk, 2, c.batch_size, 1), np.float32)
            self.state, stats = offpolicy.update(
                self.algo, self.state, (run.norm(obs), act, rew, run.norm(nxt), done), noise,
                c.learning_rate, c.gamma)
            self.owed -= self.chunk
            critic, actor, alpha = (float(x) for x in np.asarray(stats))
            self.last = {"critic": critic, "actor": actor}
            if self.algo == "sac":
                self.last["alpha"] = alpha

    def run(self, run) -> None:
        stepper, schedule = _Stepper(run), _Schedule(self.config, run.steps)
        while run.steps < self.config.steps:
            actions = self._actions(run, stepper.obs)
            obs, nxt, reward, term, _, valid = stepper.step(actions)
            if valid.any():
                self.buffer.add(obs[valid], actions[valid], reward[valid], nxt[valid],
                                term[valid].astype(np.float32))
            self._learn(run, int(np.count_nonzero(valid)))
            schedule.tick(run, self)

    def actor(self):
        return self.state["actor"]

    def state_dict(self) -> dict:
        from onewheel_mj.training.networks import to_host

        return {"state": to_host(self.state), "buffer": self.buffer.state(),
                "owed": self.owed, "last": self.last}

    def load_state_dict(self, data: dict) -> None:
        from onewheel_mj.training.networks import to_device
        from onewheel_mj.training.offpolicy import ReplayBuffer

        self.state = to_device(data["state"])
        self.buffer = ReplayBuffer.from_state(data["buffer"])
        self.owed, self.last = data["owed"], data["last"]


class PPO:
    """PPO (:mod:`.ppo`) on rollouts of ``config.rollout`` steps per environment."""

    def __init__(self, config: TrainConfig, obs_dim: int) -> None:
        import jax

        from onewheel_mj.training import ppo

        self.config = config
        self.state = ppo.init_state(jax.random.PRNGKey(config.seed), obs_dim, config.hidden,
                                    config.learning_rate)
        self.last: dict = {}

    def _rollout(self, run, stepper) -> dict:
        from onewheel_mj.training import ppo

        names = ("obs", "u", "logp", "value", "reward", "ends", "valid")
        out: dict = {name: [] for name in names}
        params = self.state["params"]
        for _ in range(self.config.rollout):
            obs_n = run.norm(stepper.obs)
            noise = run.rng.standard_normal((len(obs_n), 1), np.float32)
            action, u, logp, value = (np.asarray(x) for x in ppo.sample(params, obs_n, noise))
            _, nxt, reward, term, trunc, valid = stepper.step(action)
            cut = trunc & valid
            if cut.any():  # the time limit is not the task's end: bootstrap it
                tail = np.asarray(ppo.value(params, run.norm(nxt[cut])))
                reward = reward.copy()
                reward[cut] += self.config.gamma * tail
            for name, x in zip(names, (obs_n, u, logp, value, reward, term | trunc, valid),
                               strict=True):
                out[name].append(x)
        rollout = {name: np.stack(x) for name, x in out.items()}
        last = np.asarray(ppo.value(params, run.norm(stepper.obs)))
        rollout["adv"], rollout["ret"] = ppo.advantages(
            rollout["reward"], rollout["value"], last, rollout["ends"].astype(np.float64),
            rollout["valid"], self.config.gamma)
        return rollout

    def run(self, run) -> None:
        from onewheel_mj.training import ppo

        stepper, schedule = _Stepper(run), _Schedule(self.config, run.steps)
        while run.steps < self.config.steps:
            rollout = self._rollout(run, stepper)
            self.state, loss = ppo.update(self.state, rollout, run.rng,
                                          self.config.learning_rate)
            std = float(np.exp(np.asarray(self.state["params"]["log_std"])[0]))
            self.last = {"loss": loss, "std": std}
            schedule.tick(run, self)

    def actor(self):
        return self.state["params"]["actor"]

    def state_dict(self) -> dict:
        from onewheel_mj.training.networks import to_host

        return {"state": to_host(self.state), "last": self.last}

    def load_state_dict(self, data: dict) -> None:
        from onewheel_mj.training.networks import to_device

        self.state, self.last = to_device(data["state"]), data["last"]


def write_policy(config: TrainConfig, run, learner) -> None:
    """The deterministic actor, its normalisation and what it was trained on, to
    ``config.out`` (:func:`onewheel_mj.controllers.policy.save_policy`)."""
    from onewheel_mj.controllers.policy import Policy, save_policy
    from onewheel_mj.model import CONTROL_DT
    from onewheel_mj.training.networks import export_actor
    from onewheel_mj.training.signals import OBS_CLIP

    weights, biases = export_actor(learner.actor())
    space = run.env.single_observation_space
    policy = Policy(weights, biases, tuple(run.env.unwrapped._keys),
                    np.asarray(space.low, float), np.asarray(space.high, float),
                    np.asarray(run.norm.offset, float), np.asarray(run.norm.scale, float),
                    OBS_CLIP, float(run.action_scale), CONTROL_DT, run.trained_on(),
                    action_history=config.action_history)
    save_policy(config.out, policy)
