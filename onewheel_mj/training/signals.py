"""What the learner sees and is paid: the observation normalisation and the reward.

:class:`ObsNorm` maps the environment's observations to the network's inputs,
``clip((obs - mean) / scale, -10, 10)``: ``passive`` (the default) divides each entry by its
RMS over a passive episode (fixed for the whole run, so the replay buffer's transitions keep
their meaning), ``running`` keeps a running mean and standard deviation (frozen into the
policy at the end), ``none`` leaves them. :class:`Reward` is ``j`` (-j / J_ref: its episode
mean is -J / J_ref), ``a_w`` (-(a_wk / 1 m/s^2)^2, a_wk the Wk-weighted body acceleration
through a causal filter per environment: its episode mean is -a_w^2) or ``task`` (the task's
own 1 / (1 + j / J_ref)).
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from onewheel_mj import comfort
from onewheel_mj.controllers.policy import shifted_in, with_history
from onewheel_mj.model import CONTROL_DT

OBS_CLIP = 10.0
# The Wk weighting run at the 100 Hz control rate: its 100 Hz band limit cannot be realised
# below a 200 Hz rate and is moved to 45 Hz, under the 50 Hz Nyquist frequency (its gain at
# 20 Hz, the top of the rig's content, is then 0.99 instead of 1.00).
REWARD_WEIGHTING = comfort.Weighting(f2=45.0)
A_REF = 1.0  # m/s^2


class ObsNorm:
    """The observation normalisation (see the module) of the environment's ``dim`` entries;
    entries after them (the :class:`ActionHistory`, already in [-1, 1]) pass unchanged."""

    def __init__(self, kind: str, dim: int) -> None:
        self.kind = kind
        self.mean, self.var, self.count = np.zeros(dim), np.ones(dim), 1e-4

    def calibrate(self, passive_obs: np.ndarray) -> None:
        """``passive``: the RMS of each entry over ``passive_obs`` (samples, dim)."""
        rms = np.sqrt(np.mean(np.square(passive_obs), axis=0))
        self.var = np.square(np.where(rms > 0, rms, 1.0))

    def update(self, obs: np.ndarray) -> None:
        """``running``: fold a batch of observations in (Chan's parallel update)."""
        if self.kind != "running" or not len(obs):
            return
        obs = obs[:, :len(self.mean)]
        mean, var, n = obs.mean(axis=0), obs.var(axis=0), len(obs)
        delta, total = mean - self.mean, self.count + n
        self.mean = self.mean + delta * n / total
        self.var = (self.var * self.count + var * n
                    + np.square(delta) * self.count * n / total) / total
        self.count = total

    @property
    def scale(self) -> np.ndarray:
        return np.sqrt(self.var) + 1e-8 if self.kind != "none" else np.ones_like(self.var)

    @property
    def offset(self) -> np.ndarray:
        return self.mean if self.kind == "running" else np.zeros_like(self.mean)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        dim = len(self.mean)
        head = np.clip((obs[..., :dim] - self.offset) / self.scale, -OBS_CLIP, OBS_CLIP)
        return np.concatenate([head, obs[..., dim:]], axis=-1).astype(np.float32)

    def state(self) -> dict:
        return {"kind": self.kind, "mean": self.mean, "var": self.var, "count": self.count}

    @classmethod
    def from_state(cls, state: dict) -> ObsNorm:
        norm = cls(state["kind"], len(state["mean"]))
        norm.mean, norm.var, norm.count = state["mean"], state["var"], state["count"]
        return norm


class ActionHistory:
    """Each environment's last ``length`` actions (in [-1, 1], the newest first), appended
    to its observation: the valve's dead time and pressure filter hold the force of the
    actions already taken, which no sensor shows, and with them the learner's state is
    (nearly) Markov. An environment starting an episode starts with zeros (the rig at
    rest, valve shut), as :class:`~onewheel_mj.controllers.policy.PolicyController` does."""

    def __init__(self, n: int, length: int) -> None:
        self.actions = np.zeros((n, length))

    def restart(self, ids: np.ndarray) -> None:
        """Environments ``ids`` start a new episode: no actions yet."""
        self.actions[ids] = 0.0

    def push(self, actions: np.ndarray) -> None:
        """The actions just taken, (n, 1)."""
        if self.actions.shape[1]:
            self.actions = shifted_in(self.actions, np.asarray(actions, float).reshape(-1))

    def observe(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` (n, dim) with the history appended, (n, dim + length)."""
        return with_history(obs, self.actions) if self.actions.shape[1] else obs


class Reward:
    """The reward of each environment's step (see the module)."""

    def __init__(self, kind: str, n: int, reward_scale: float) -> None:
        self.kind, self.scale = kind, float(reward_scale)
        self.sos = comfort.weighting_sos(1.0 / CONTROL_DT, REWARD_WEIGHTING)
        self.zi = np.zeros((self.sos.shape[0], n, 2))

    def restart(self, ids: np.ndarray) -> None:
        """Environments ``ids`` start a new episode: their filter back to rest."""
        self.zi[:, ids] = 0.0

    def __call__(self, obs: np.ndarray, task_reward: np.ndarray, info: dict) -> np.ndarray:
        """The rewards of one vector step; ``obs`` the raw observations after it."""
        if self.kind == "task":
            return np.asarray(task_reward, np.float64)
        if self.kind == "j":
            return -np.asarray(info["j"], np.float64) / self.scale
        weighted, self.zi = signal.sosfilt(self.sos, obs[:, :1], axis=1, zi=self.zi)
        return -np.square(weighted[:, 0] / A_REF)
