"""PPO (JAX): a squashed-Gaussian actor with a state-independent log standard deviation, a
value network, GAE, the clipped surrogate (Schulman et al. 2017), as Stable-Baselines3's
defaults: 10 epochs of 4 minibatches per rollout, clip 0.2, GAE lambda 0.95, value
coefficient 0.5, no entropy bonus, gradients clipped at norm 0.5, advantages normalised.

The Gaussian is over the pre-tanh action u (stored with the rollout): the ratio of the new
and old probabilities of the same u needs no tanh correction.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import optax

from onewheel_mj.training import networks as nn

EPOCHS, MINIBATCHES, CLIP, GAE_LAMBDA, VALUE_COEF, MAX_GRAD_NORM = 10, 4, 0.2, 0.95, 0.5, 0.5


def init_state(key, obs_dim: int, hidden: tuple, learning_rate: float) -> dict:
    k_actor, k_value = jax.random.split(key)
    params = {"actor": nn.mlp_init(k_actor, [obs_dim, *hidden, 1]),
              "value": nn.mlp_init(k_value, [obs_dim, *hidden, 1]),
              "log_std": jnp.full((1,), -0.5, jnp.float32)}
    return {"params": params, "opt": _optimizer(learning_rate).init(params)}


def _optimizer(learning_rate: float):
    return optax.chain(optax.clip_by_global_norm(MAX_GRAD_NORM), optax.adam(learning_rate))


@jax.jit
def sample(params, obs, noise):
    """(action in [-1, 1], pre-tanh u, log-probability of u, value) for observations,
    ``noise`` (n, 1) standard normal."""
    mean = nn.mlp_apply(params["actor"], obs)
    log_std = jnp.broadcast_to(params["log_std"], mean.shape)
    u = mean + jnp.exp(log_std) * noise
    return (jnp.tanh(u), u, nn.gaussian_log_prob(u, mean, log_std),
            nn.mlp_apply(params["value"], obs)[..., 0])


@jax.jit
def value(params, obs):
    return nn.mlp_apply(params["value"], obs)[..., 0]


@jax.jit
def deterministic(params, obs):
    return jnp.tanh(nn.mlp_apply(params["actor"], obs))


def advantages(rewards, values, last_values, ends, valid, gamma: float) -> tuple:
    """GAE over a rollout (T, n): ``ends`` cut the recursion (the episode's last step, whose
    reward already holds a truncation's bootstrap), ``valid`` marks real transitions (the
    autoreset step is not one). Returns (advantages, returns) as NumPy (T, n)."""
    steps = rewards.shape[0]
    adv = np.zeros_like(rewards)
    running = np.zeros(rewards.shape[1], rewards.dtype)
    next_values = last_values
    for t in range(steps - 1, -1, -1):
        cont = 1.0 - ends[t]
        delta = rewards[t] + gamma * next_values * cont - values[t]
        running = np.where(valid[t], delta + gamma * GAE_LAMBDA * cont * running, 0.0)
        adv[t] = running
        next_values = values[t]
    return adv, adv + values


@functools.partial(jax.jit, static_argnames=("learning_rate",))
def _minibatch(state, batch, learning_rate: float):
    obs, u, old_logp, adv, ret, weight = batch

    def loss(params):
        mean = nn.mlp_apply(params["actor"], obs)
        log_std = jnp.broadcast_to(params["log_std"], mean.shape)
        ratio = jnp.exp(nn.gaussian_log_prob(u, mean, log_std) - old_logp)
        surrogate = jnp.minimum(ratio * adv, jnp.clip(ratio, 1 - CLIP, 1 + CLIP) * adv)
        v = nn.mlp_apply(params["value"], obs)[..., 0]
        total = jnp.sum(weight * (-surrogate + VALUE_COEF * (ret - v) ** 2))
        return total / jnp.maximum(jnp.sum(weight), 1.0)

    value_, grads = jax.value_and_grad(loss)(state["params"])
    updates, opt = _optimizer(learning_rate).update(grads, state["opt"], state["params"])
    return {"params": optax.apply_updates(state["params"], updates), "opt": opt}, value_


def update(state: dict, rollout: dict, rng: np.random.Generator, learning_rate: float):
    """EPOCHS passes of MINIBATCHES over the rollout's valid transitions; the new state and
    the mean loss."""
    valid = rollout["valid"].reshape(-1)
    adv = rollout["adv"].reshape(-1)
    adv = (adv - adv[valid].mean()) / (adv[valid].std() + 1e-8)
    flat = [rollout["obs"].reshape(valid.size, -1), rollout["u"].reshape(valid.size, -1),
            rollout["logp"].reshape(-1), adv, rollout["ret"].reshape(-1),
            valid.astype(np.float32)]
    losses = []
    size = valid.size // MINIBATCHES
    for _ in range(EPOCHS):
        order = rng.permutation(valid.size)
        for m in range(MINIBATCHES):
            idx = order[m * size:(m + 1) * size]
            state, loss = _minibatch(state, [np.asarray(a[idx], np.float32) for a in flat],
                                     learning_rate)
            losses.append(float(loss))
    return state, float(np.mean(losses))
