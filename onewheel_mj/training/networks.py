"""The networks of the learners: MLPs as JAX pytrees, the squashed Gaussian, the export.

An MLP is a list of ``(W, b)`` layers (``x @ W + b``, ReLU between layers, none after the
last). The actor's first output is the mean of the pre-tanh action; the deployed policy is
``tanh(mean)`` (:func:`export_actor`, run with NumPy by
:mod:`onewheel_mj.controllers.policy`).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

LOG_STD_RANGE = (-5.0, 2.0)


def mlp_init(key, sizes: list[int]) -> list[tuple]:
    """Layers of ``sizes`` (inputs first), He-uniform weights, zero biases; the last layer
    scaled by 0.01 (small first actions and values)."""
    layers = []
    keys = jax.random.split(key, len(sizes) - 1)
    for i, (k, n_in, n_out) in enumerate(zip(keys, sizes[:-1], sizes[1:], strict=True)):
        bound = float(np.sqrt(6.0 / n_in)) * (0.01 if i == len(sizes) - 2 else 1.0)
        w = jax.random.uniform(k, (n_in, n_out), jnp.float32, -bound, bound)
        layers.append((w, jnp.zeros(n_out, jnp.float32)))
    return layers


def mlp_apply(layers: list[tuple], x):
    """The MLP's output for inputs ``x`` (..., n_in)."""
    for i, (w, b) in enumerate(layers):
        x = x @ w + b
        if i < len(layers) - 1:
            x = jax.nn.relu(x)
    return x


def squashed_sample(mean, log_std, noise):
    """(action = tanh(u), log-probability of the action, u) for u = mean + exp(log_std)
    noise, ``noise`` standard normal (drawn by NumPy: no JAX random state to keep)."""
    u = mean + jnp.exp(log_std) * noise
    return jnp.tanh(u), squashed_log_prob(u, mean, log_std), u


def gaussian_log_prob(u, mean, log_std):
    """log N(u; mean, exp(log_std)), summed over the last axis."""
    z = (u - mean) / jnp.exp(log_std)
    return jnp.sum(-0.5 * z * z - log_std - 0.5 * jnp.log(2 * jnp.pi), axis=-1)


def squashed_log_prob(u, mean, log_std):
    """log-probability of a = tanh(u): the Gaussian's, less log(1 - tanh(u)^2) (stable)."""
    correction = 2.0 * (jnp.log(2.0) - u - jax.nn.softplus(-2.0 * u))
    return gaussian_log_prob(u, mean, log_std) - jnp.sum(correction, axis=-1)


def clip_log_std(raw):
    """A network's raw log standard deviation squashed into :data:`LOG_STD_RANGE`."""
    low, high = LOG_STD_RANGE
    return low + 0.5 * (high - low) * (jnp.tanh(raw) + 1.0)


def export_actor(layers: list[tuple]) -> tuple[tuple, tuple]:
    """(weights (out, in), biases) as float64 NumPy arrays for the policy file: the actor's
    layers, the last one cut to its first output (the mean)."""
    host = [(np.asarray(w, np.float64), np.asarray(b, np.float64)) for w, b in layers]
    weights = [w.T.copy() for w, _ in host]
    biases = [b.copy() for _, b in host]
    weights[-1], biases[-1] = weights[-1][:1], biases[-1][:1]
    return tuple(weights), tuple(biases)


def to_host(tree):
    """A pytree's arrays as NumPy arrays (for checkpoints)."""
    return jax.tree_util.tree_map(np.asarray, tree)


def to_device(tree):
    """A pytree's NumPy arrays as JAX arrays (from checkpoints)."""
    return jax.tree_util.tree_map(jnp.asarray, tree)
