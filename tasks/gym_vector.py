"""The one-wheel car tasks as a native Gymnasium ``VectorEnv`` on the batched engine.

``gymnasium.make_vec("onewheel/Random5Hz-v0", num_envs=N)`` (``vectorization_mode=
"vector_entry_point"``, the default for these ids) gives :class:`OneWheelVectorEnv`: N
episodes of the task advanced together in one ``mujoco.batch`` rollout per 10 ms step
(:class:`onewheel_mj.backends.episodes.EpisodeRigs`), instead of N Python environments.

It is N :class:`~onewheel_mj.tasks.gym_env.OneWheelEnv` bit for bit: the same
observations, rewards, terminations and truncations as ``SyncVectorEnv`` over N single
environments given the same seeds and actions (tests/test_gym_vector.py), because each rig
is stepped as the single environment's rig is, its episode seed is drawn as the single
environment draws it (sub-environment i is seeded ``seed + i`` by ``reset(seed=seed)``),
and the observation, reward and action scaling are the same arithmetic on arrays.

Autoreset is Gymnasium's default ``NEXT_STEP``: the step after an episode ends resets that
sub-environment (its action is ignored; reward 0, neither terminated nor truncated).
``reset(options={"reset_mask": mask})`` resets only the sub-environments of ``mask``.

``info`` holds, as (N,) arrays (each with its ``_key`` mask), the cost terms ``body_acc``,
``susp_defl``, ``tyre_defl``, the instantaneous index ``j``, the commanded ``valve_voltage``
[V], ``time`` [s] and the episode's excitation ``seed``; the single environment's
``comfort`` section is not computed here. A MuJoCo state warning, which raises
``PhysicsError`` in the single environment, terminates the sub-environment here (reward 0),
as a divergence does in both. The rig's callbacks must be the compiled ones
(``mujoco.batch`` takes C callbacks only). No rendering.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from onewheel_mj.tasks.gym_env import OneWheelEnv
from onewheel_mj.tasks.onewheel import ROAD_KEY, SEED_BOUND

from onewheel_mj import metrics
from onewheel_mj.backends.episodes import EpisodeRigs
from onewheel_mj.model import CONTROL_DT
from onewheel_mj.params import ParameterError

INFO_KEYS = ("body_acc", "susp_defl", "tyre_defl", "j", "valve_voltage", "time", "seed")


class OneWheelVectorEnv(VectorEnv):
    """N episodes of a one-wheel task on one batch of rigs (see the module)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, task: str = "random_5hz",
                 normalize_action: bool = True, **task_kwargs) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) \
                or num_envs < 1:
            raise ParameterError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        task_kwargs.pop("max_episode_steps", None)  # the task ends its own episodes
        self.num_envs = int(num_envs)
        self._single = OneWheelEnv(task, normalize_action=normalize_action, **task_kwargs)
        physics = self._single.physics
        if physics.callbacks_impl != "compiled":
            self._single.close()
            raise ParameterError(f"the vector environment needs the compiled callbacks "
                                 f"(mujoco.batch takes C callbacks only), got "
                                 f"{physics.callbacks_impl!r}")
        self._task = self._single._env.task
        self.task_name, self.normalize_action = task, self._single.normalize_action
        self.max_voltage = self._single.max_voltage
        self.single_observation_space = self._single.observation_space
        self.single_action_space = self._single.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._keys = list(self._single._keys)
        self._low = self.single_observation_space.low
        self._high = self.single_observation_space.high
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._seeds = np.zeros(self.num_envs, dtype=np.int64)
        self._rigs: EpisodeRigs | None = None
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._volts = np.zeros(self.num_envs)
        self.closed = False

    # -- Gymnasium API ----------------------------------------------------------------------

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict | None = None):
        """Reset every sub-environment (or those of ``options["reset_mask"]``)."""
        self._check_open()
        seeds = _seeds(seed, self.num_envs)
        mask = _reset_mask(options, self.num_envs)
        ids = np.flatnonzero(mask)
        for i in ids.tolist():
            if seeds[i] is not None:
                self._rngs[i] = seeding.np_random(seeds[i])[0]
        if self._rigs is None and len(ids) < self.num_envs:
            raise ParameterError("the first reset resets every sub-environment (no reset_mask)")
        excitations = [self._episode(i) for i in ids.tolist()]
        if self._rigs is None:
            self._rigs = self._make_rigs(excitations)  # made at rest on these episodes
        else:
            self._rigs.restart(ids, excitations)
        self._autoreset[ids] = False
        self._volts[ids] = 0.0
        return self._observation(), self._info()

    def step(self, actions):
        """One 10 ms step of every sub-environment (autoreset: see the module)."""
        self._check_open()
        rigs = self._rigs
        if rigs is None:
            raise RuntimeError("call reset() before step()")
        values = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1)[:, 0]
        resetting = np.flatnonzero(self._autoreset)
        stepping = ~self._autoreset
        if not np.all(np.isfinite(values[stepping])):
            raise ValueError(f"the actions must be finite, got {values[stepping]!r}")
        volts = values * self.max_voltage if self.normalize_action else values
        volts = np.clip(volts, -self.max_voltage, self.max_voltage)
        self._volts = np.where(stepping, volts, 0.0)
        failed = rigs.advance(volts, saturated=False)
        terminated = np.zeros(self.num_envs, dtype=bool)
        for i, _ in failed:
            terminated[i] = True
        truncated = stepping & ~terminated & (rigs.samples >= self._task.n_steps)
        if len(resetting):
            rigs.restart(resetting, [self._episode(i) for i in resetting.tolist()])
        for i in np.flatnonzero(terminated | truncated).tolist():
            rigs.stop(i)  # until its autoreset (its sensors still read: sensors_all)
        self._autoreset = terminated | truncated
        info = self._info()
        reward = np.where(stepping & ~terminated, self._reward(info["j"]), 0.0)
        return self._observation(), reward, terminated, truncated, info

    def close_extras(self, **kwargs) -> None:
        self._rigs = None
        self._single.close()

    # -- helpers ----------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self.closed:
            raise RuntimeError("this onewheel vector environment is closed: make a new one")

    def _episode(self, i: int):
        """Sub-environment ``i``'s next episode excitation, its seed drawn as
        :meth:`OneWheelEnv.reset` and the task's ``initialize_episode`` draw it."""
        if self._rngs[i] is None:
            self._rngs[i] = seeding.np_random()[0]
        state = np.random.RandomState(int(self._rngs[i].integers(0, SEED_BOUND)))
        task = self._task
        seed = task.seed if task.seed is not None else int(state.randint(0, SEED_BOUND))
        self._seeds[i] = seed
        physics = self._single.physics
        return task.excitation.make(task.time_limit + CONTROL_DT,
                                    physics.params.support_stiffness, seed)

    def _make_rigs(self, excitations: list) -> EpisodeRigs:
        physics = self._single.physics
        params = physics.params
        return EpisodeRigs([physics.model.ptr] * self.num_envs, excitations,
                           [params.actuator.max_voltage] * self.num_envs,
                           self._task.n_steps, needs_callbacks=True,
                           backlashes=[params.actuator.backlash] * self.num_envs)

    def _observation(self) -> np.ndarray:
        rigs = self._rigs
        sensors = rigs.sensors_all().T  # (n, 7), SENSOR_FIELDS order: OBSERVATION_KEYS'
        if ROAD_KEY in self._keys:
            sensors = np.column_stack([sensors, rigs.road()])
        return np.clip(sensors, self._low, self._high)

    def _terms(self) -> dict[str, np.ndarray]:
        """The weighted terms of the paper's index now, per rig, as Physics.cost_terms
        computes them (Python's ``x ** 2``, C's pow: it can differ from ``x * x`` by an ulp)."""
        s = self._rigs.sensors_all()
        z1dd, z1, z2 = s[0], s[4], s[5]
        return {"body_acc": metrics.LAMBDA_BODY_ACC * _squares(z1dd),
                "susp_defl": metrics.LAMBDA_SUSP * _squares(z1 - z2),
                "tyre_defl": metrics.LAMBDA_TYRE * _squares(z2 - self._rigs.road()),
                "valve_voltage": metrics.RHO_VOLTAGE * _squares(self._rigs.valve_voltage())}

    def _cost(self, terms: dict[str, np.ndarray]) -> np.ndarray:
        """j per rig: 10 x the exact sum of the terms, as Physics.instantaneous_cost."""
        rows = np.column_stack(list(terms.values())).tolist()
        return metrics.J_SCALE * np.array([math.fsum(row) for row in rows])

    def _reward(self, j: np.ndarray) -> np.ndarray:
        """The task's reward 1 / (1 + j / J_ref) (its ``rewards.tolerance``, elementwise)."""
        from dm_control.utils import rewards

        return np.asarray(rewards.tolerance(j, bounds=(0.0, 0.0),
                                            margin=self._task.reward_scale,
                                            sigmoid="reciprocal", value_at_margin=0.5),
                          dtype=np.float64)

    def _info(self) -> dict:
        terms = self._terms()
        values = {"body_acc": terms["body_acc"], "susp_defl": terms["susp_defl"],
                  "tyre_defl": terms["tyre_defl"], "j": self._cost(terms),
                  "valve_voltage": self._volts.copy(),
                  "time": (self._rigs.samples * self._rigs.substeps) * self._rigs.timestep,
                  "seed": self._seeds.copy()}
        everyone = np.ones(self.num_envs, dtype=bool)
        info = {}
        for key in INFO_KEYS:
            info[key], info[f"_{key}"] = values[key], everyone
        return info


def _squares(values: np.ndarray) -> np.ndarray:
    """``x ** 2`` of each value as Python computes it for a float."""
    return np.array([x**2 for x in values.tolist()])


def _seeds(seed, n: int) -> list[int | None]:
    """Per sub-environment seeds, as ``SyncVectorEnv.reset`` makes them."""
    if seed is None:
        return [None] * n
    if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
        return [int(seed) + i for i in range(n)]
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"seeds as a list must have num_envs={n} entries, got {len(seeds)}")
    return seeds


def _reset_mask(options: dict | None, n: int) -> np.ndarray:
    """``options["reset_mask"]`` checked as ``SyncVectorEnv`` checks it (all by default)."""
    mask = (options or {}).get("reset_mask")
    if mask is None:
        return np.ones(n, dtype=bool)
    if not (isinstance(mask, np.ndarray) and mask.shape == (n,) and mask.dtype == np.bool_
            and mask.any()):
        raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},) with "
                         f"a True value, got {mask!r}")
    return mask


def make_vector(num_envs: int = 1, **kwargs) -> OneWheelVectorEnv:
    """The vector entry point of the registered ids (``gymnasium.make_vec``)."""
    return OneWheelVectorEnv(num_envs=num_envs, **kwargs)

