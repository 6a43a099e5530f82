"""SAC and TD3 (JAX): the learner state, action selection and a jitted update over K
minibatches; the replay buffer (NumPy).

SAC: twin critics with target networks (Polyak 0.005), a squashed-Gaussian actor, the
temperature learnt against the target entropy -1 (Haarnoja et al. 2018, the automatic
temperature). TD3: twin critics, target policy smoothing (noise 0.2 clipped at 0.5),
the actor and the targets updated every second step, exploration noise 0.1 (Fujimoto et al.
2018). Both as in Stable-Baselines3's defaults, except the buffer size (the run's steps).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import optax

from onewheel_mj.training import networks as nn

TAU = 0.005
TD3_POLICY_NOISE, TD3_NOISE_CLIP, TD3_EXPLORATION, TD3_DELAY = 0.2, 0.5, 0.1, 2
TARGET_ENTROPY = -1.0


class ReplayBuffer:
    """Transitions (obs, action, reward, next_obs, terminated) in preallocated arrays."""

    def __init__(self, capacity: int, obs_dim: int) -> None:
        self.capacity, self.size, self.cursor = int(capacity), 0, 0
        self.obs = np.zeros((self.capacity, obs_dim), np.float32)
        self.next_obs = np.zeros((self.capacity, obs_dim), np.float32)
        self.action = np.zeros((self.capacity, 1), np.float32)
        self.reward = np.zeros(self.capacity, np.float32)
        self.done = np.zeros(self.capacity, np.float32)

    def add(self, obs, action, reward, next_obs, done) -> None:
        """Add a batch of transitions (a ring: the oldest are overwritten)."""
        for start in range(0, len(obs), self.capacity):
            part = slice(start, start + self.capacity)
            n = len(obs[part])
            idx = (self.cursor + np.arange(n)) % self.capacity
            self.obs[idx], self.next_obs[idx] = obs[part], next_obs[part]
            self.action[idx], self.reward[idx], self.done[idx] = (
                action[part], reward[part], done[part])
            self.cursor = int((self.cursor + n) % self.capacity)
            self.size = min(self.size + n, self.capacity)

    def sample(self, rng: np.random.Generator, k: int, batch: int) -> tuple:
        """K minibatches of ``batch`` transitions, stacked (K, batch, ...)."""
        idx = rng.integers(0, self.size, (k, batch))
        return (self.obs[idx], self.action[idx], self.reward[idx], self.next_obs[idx],
                self.done[idx])

    def state(self) -> dict:
        n = self.size
        return {"capacity": self.capacity, "size": n, "cursor": self.cursor,
                "obs": self.obs[:n], "next_obs": self.next_obs[:n], "action": self.action[:n],
                "reward": self.reward[:n], "done": self.done[:n]}

    @classmethod
    def from_state(cls, state: dict) -> ReplayBuffer:
        obs = state["obs"]
        buffer = cls(state["capacity"], obs.shape[1])
        n = state["size"]
        for name in ("obs", "next_obs", "action", "reward", "done"):
            getattr(buffer, name)[:n] = state[name]
        buffer.size, buffer.cursor = n, state["cursor"]
        return buffer


def init_state(algo: str, key, obs_dim: int, hidden: tuple, learning_rate: float) -> dict:
    """The learner's parameters and optimiser states."""
    k_actor, k_q1, k_q2 = jax.random.split(key, 3)
    sizes = list(hidden)
    actor = nn.mlp_init(k_actor, [obs_dim, *sizes, 2 if algo == "sac" else 1])
    critic = [nn.mlp_init(k, [obs_dim + 1, *sizes, 1]) for k in (k_q1, k_q2)]
    opt = optax.adam(learning_rate)
    state = {"actor": actor, "critic": critic, "critic_target": critic,
             "actor_opt": opt.init(actor), "critic_opt": opt.init(critic),
             "updates": jnp.zeros((), jnp.int32)}
    if algo == "sac":
        state["log_alpha"] = jnp.zeros(())
        state["alpha_opt"] = opt.init(state["log_alpha"])
    else:
        state["actor_target"] = actor
    return state


def _q(critic, obs, action):
    x = jnp.concatenate([obs, action], axis=-1)
    return nn.mlp_apply(critic[0], x)[..., 0], nn.mlp_apply(critic[1], x)[..., 0]


def _sac_policy(actor, obs, noise):
    out = nn.mlp_apply(actor, obs)
    action, log_prob, _ = nn.squashed_sample(out[..., :1], nn.clip_log_std(out[..., 1:]),
                                             noise)
    return action, log_prob


@functools.partial(jax.jit, static_argnames=("algo",))
def act(algo: str, actor, obs, noise):
    """Exploring actions in [-1, 1] (n, 1) for observations (n, obs_dim), ``noise`` (n, 1)
    standard normal."""
    if algo == "sac":
        return _sac_policy(actor, obs, noise)[0]
    action = jnp.tanh(nn.mlp_apply(actor, obs))
    return jnp.clip(action + TD3_EXPLORATION * noise, -1.0, 1.0)


def _polyak(target, online):
    return jax.tree_util.tree_map(lambda t, o: (1 - TAU) * t + TAU * o, target, online)


def _critic_update(state, obs, action, target, opt):
    """One gradient step of the twin critics towards ``target`` (SAC's and TD3's):
    (loss, critic, critic optimiser state)."""
    def critic_loss(critic):
        q1, q2 = _q(critic, obs, action)
        return jnp.mean((q1 - target) ** 2 + (q2 - target) ** 2)

    c_loss, grads = jax.value_and_grad(critic_loss)(state["critic"])
    updates, critic_opt = opt.update(grads, state["critic_opt"])
    return c_loss, optax.apply_updates(state["critic"], updates), critic_opt


def _sac_step(state, batch, noise, gamma, opt):
    obs, action, reward, next_obs, done = batch
    k_next, k_now = noise[0], noise[1]
    alpha = jnp.exp(state["log_alpha"])
    next_action, next_logp = _sac_policy(state["actor"], next_obs, k_next)
    q1t, q2t = _q(state["critic_target"], next_obs, next_action)
    target = jax.lax.stop_gradient(
        reward + gamma * (1 - done) * (jnp.minimum(q1t, q2t) - alpha * next_logp))

    c_loss, critic, critic_opt = _critic_update(state, obs, action, target, opt)

    def actor_loss(actor):
        new_action, logp = _sac_policy(actor, obs, k_now)
        q1, q2 = _q(critic, obs, new_action)
        return jnp.mean(alpha * logp - jnp.minimum(q1, q2)), logp

    (a_loss, logp), grads = jax.value_and_grad(actor_loss, has_aux=True)(state["actor"])
    updates, actor_opt = opt.update(grads, state["actor_opt"])
    actor = optax.apply_updates(state["actor"], updates)
    entropy_gap = jax.lax.stop_gradient(jnp.mean(logp) + TARGET_ENTROPY)
    alpha_grad = -entropy_gap  # d/d log_alpha of -log_alpha * (logp + target)
    updates, alpha_opt = opt.update(alpha_grad, state["alpha_opt"])
    log_alpha = optax.apply_updates(state["log_alpha"], updates)
    new = {**state, "actor": actor, "critic": critic, "actor_opt": actor_opt,
           "critic_opt": critic_opt, "log_alpha": log_alpha, "alpha_opt": alpha_opt,
           "critic_target": _polyak(state["critic_target"], critic),
           "updates": state["updates"] + 1}
    return new, jnp.array([c_loss, a_loss, alpha])


def _td3_step(state, batch, noise, gamma, opt):
    obs, action, reward, next_obs, done = batch
    noise = jnp.clip(TD3_POLICY_NOISE * noise[0], -TD3_NOISE_CLIP, TD3_NOISE_CLIP)
    next_action = jnp.clip(jnp.tanh(nn.mlp_apply(state["actor_target"], next_obs)) + noise,
                           -1.0, 1.0)
    q1t, q2t = _q(state["critic_target"], next_obs, next_action)
    target = jax.lax.stop_gradient(reward + gamma * (1 - done) * jnp.minimum(q1t, q2t))

    c_loss, critic, critic_opt = _critic_update(state, obs, action, target, opt)

    def actor_loss(actor):
        return -jnp.mean(_q(critic, obs, jnp.tanh(nn.mlp_apply(actor, obs)))[0])

    a_loss, grads = jax.value_and_grad(actor_loss)(state["actor"])
    updates, actor_opt = opt.update(grads, state["actor_opt"])
    delayed = (state["updates"] % TD3_DELAY) == 0
    pick = functools.partial(jax.tree_util.tree_map, lambda new, old: jnp.where(delayed, new,
                                                                                 old))
    actor = pick(optax.apply_updates(state["actor"], updates), state["actor"])
    new = {**state, "critic": critic, "critic_opt": critic_opt, "actor": actor,
           "actor_opt": pick(actor_opt, state["actor_opt"]),
           "actor_target": pick(_polyak(state["actor_target"], actor), state["actor_target"]),
           "critic_target": pick(_polyak(state["critic_target"], critic),
                                 state["critic_target"]),
           "updates": state["updates"] + 1}
    return new, jnp.array([c_loss, a_loss, 0.0])


@functools.partial(jax.jit, static_argnames=("algo", "learning_rate", "gamma"))
def update(algo: str, state, batches, noise, learning_rate: float, gamma: float):
    """K gradient steps (``batches`` stacked (K, batch, ...), ``noise`` (K, 2, batch, 1)
    standard normal); the new state and the mean of (critic loss, actor loss,
    temperature) over them."""
    opt = optax.adam(learning_rate)
    step = _sac_step if algo == "sac" else _td3_step

    def body(carry, xs):
        batch, eps = xs[:-1], xs[-1]
        return step(carry, batch, eps, gamma, opt)

    state, stats = jax.lax.scan(body, state, (*batches, noise))
    return state, jnp.mean(stats, axis=0)
