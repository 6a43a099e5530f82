"""What a training run is: :class:`TrainConfig`, checked in full before any work."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from onewheel_mj.params import ParameterError

ALGOS = ("sac", "td3", "ppo")
REWARDS = ("j", "a_w", "task")
OBS_NORMS = ("passive", "running", "none")
MAX_HISTORY = 64  # 0.64 s of actions, far beyond the valve's dead time and filter


@dataclass(frozen=True)
class TrainConfig:
    """One training run (``onewheel train``'s options).

    Attributes
    ----------
    algo : str
        ``sac``, ``td3`` or ``ppo``.
    task : str
        A Gymnasium id of the project (``Random5Hz-v0`` or ``onewheel/Random5Hz-v0``).
    steps : int
        Environment steps (transitions, summed over the vector environment's envs).
    out : str
        The policy file written at the end (:mod:`onewheel_mj.controllers.policy`).
    checkpoint : str
        The checkpoint file, written atomically every ``checkpoint_every`` steps.
    num_envs : int
        Environments of the vector environment (1: still the vector environment).
    seed : int
        Seeds the environments, the networks and the sampling.
    reward : str
        ``j``: -j / J_ref, the paper's instantaneous index (its episode mean is J);
        ``a_w``: -(a_wk / a_ref)^2, the Wk-weighted body acceleration squared (its episode
        mean is a_w^2); ``task``: the task's own reward 1 / (1 + j / J_ref).
    obs_norm : str
        ``passive``: each observation divided by its RMS over a passive episode (fixed);
        ``running``: running mean and standard deviation, frozen into the policy at the
        end; ``none``.
    action_scale : float or None
        Volts for an action of 1 (None: the rig's ``max_voltage``, the whole valve range).
        The default, 2 V (154 N at 77 N/V), spans what the rig's controllers use (force
        RMS of tens of newtons, docs/tasks.md): exploring over the whole 10 V range
        shakes the body far harder than the road does, and SAC's critic and temperature
        then grow without bound.
    action_history : int
        The last actions the networks observe beside the sensors (the valve's dead time
        and filter hold their force; 0: the sensors only).
    hidden : tuple of int
        Hidden layer sizes of the actor and the critics.
    learning_rate, gamma, batch_size : float, float, int
        The optimiser's step, the discount, the minibatch.
    updates_per_step : float
        Gradient steps per environment step (SAC, TD3).
    learning_starts : int
        Random-action steps before learning (SAC, TD3).
    rollout : int
        Steps per environment per update (PPO).
    checkpoint_every, log_every : int
        Steps between checkpoints and between progress lines.
    """

    algo: str = "sac"
    task: str = "Random5Hz-v0"
    steps: int = 100_000
    out: str = "policy.zip"
    checkpoint: str = ""
    num_envs: int = 16
    seed: int = 0
    reward: str = "j"
    obs_norm: str = "passive"
    action_scale: float | None = 2.0
    action_history: int = 8
    hidden: tuple = (64, 64)
    learning_rate: float = 3e-4
    gamma: float = 0.99
    batch_size: int = 256
    updates_per_step: float = 0.25
    learning_starts: int = 5_000
    rollout: int = 128
    checkpoint_every: int = 20_000
    log_every: int = 5_000

    def __post_init__(self) -> None:
        _choice("--algo", self.algo, ALGOS)
        _choice("--reward", self.reward, REWARDS)
        _choice("--obs-norm", self.obs_norm, OBS_NORMS)
        for name in ("steps", "num_envs", "batch_size", "rollout", "checkpoint_every",
                     "log_every"):
            _positive_int(name, getattr(self, name))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError(f"--seed must be an integer >= 0, got {self.seed!r}")
        if isinstance(self.action_history, bool) or not isinstance(self.action_history, int) \
                or not 0 <= self.action_history <= MAX_HISTORY:
            raise ParameterError(f"--action-history must be an integer in [0, {MAX_HISTORY}], "
                                 f"got {self.action_history!r}")
        if isinstance(self.learning_starts, bool) or not isinstance(self.learning_starts, int) \
                or self.learning_starts < 0:
            raise ParameterError(f"--learning-starts must be an integer >= 0, got "
                                 f"{self.learning_starts!r}")
        if not (self.hidden and all(isinstance(h, int) and h >= 1 for h in self.hidden)):
            raise ParameterError(f"--hidden must be layer sizes >= 1, got {self.hidden!r}")
        for name, low, high in (("learning_rate", 0.0, 1.0), ("gamma", 0.0, 1.0),
                                ("updates_per_step", 0.0, 64.0)):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value)
                    and low < value <= high):
                flag = "--" + name.replace("_", "-")
                raise ParameterError(f"{flag} must be in ({low:g}, {high:g}], got {value!r}")
        if self.action_scale is not None and not (
                isinstance(self.action_scale, int | float) and math.isfinite(self.action_scale)
                and self.action_scale > 0):
            raise ParameterError(f"--action-scale must be a voltage > 0, got "
                                 f"{self.action_scale!r}")

    @property
    def env_id(self) -> str:
        return self.task if self.task.startswith("onewheel/") else f"onewheel/{self.task}"

    def checkpoint_path(self) -> str:
        return self.checkpoint or f"{self.out}.ckpt"

    def to_dict(self) -> dict:
        return {**dataclasses.asdict(self), "hidden": list(self.hidden)}

    # what a resumed run must share with the checkpoint's (the rest may change: steps,
    # out, logging)
    LEARNER_FIELDS = ("algo", "task", "num_envs", "reward", "obs_norm", "action_scale",
                      "action_history", "hidden", "gamma", "batch_size", "rollout")


def _choice(flag: str, value, choices: tuple) -> None:
    if value not in choices:
        raise ParameterError(f"{flag} {value!r}; choose one of {', '.join(choices)}")


def _positive_int(name: str, value) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        flag = "--" + name.replace("_", "-")
        raise ParameterError(f"{flag} must be an integer >= 1, got {value!r}")


def check_task(config: TrainConfig) -> str:
    """The task name (dm-control) of ``config.task``; a ParameterError naming the ids."""
    from onewheel_mj.gym_registration import ENV_IDS

    if config.env_id not in ENV_IDS:
        names = ", ".join(i.removeprefix("onewheel/") for i in ENV_IDS)
        raise ParameterError(f"--task {config.task!r}; choose one of {names}")
    return ENV_IDS[config.env_id]
