"""The project's controllers as policies on the dm-control tasks.

A controller (:mod:`onewheel_mj.controllers`: ``reset()``, ``step(SensorReading)
-> volts``, optional ``applied(volts)``) becomes a dm-env policy
``time_step -> action`` through :class:`ControllerPolicy`::

    env = tasks.load("random_5hz", task_kwargs={"seed": 0})
    policy = ControllerPolicy("B", env)          # or a Controller object
    time_step = env.reset()
    while not time_step.last():
        time_step = env.step(policy(time_step))

:func:`run_policy` runs one episode and records it with the runner's own loop
(:func:`onewheel_mj.runner.simulate`), driving the environment through
:class:`TaskBackend` (``env.reset()``/``env.step()``; readings from the
Physics' rig, the runner's own ``MujocoRig``): the same series, settling split,
saturation count, RMS values, J and divergence as :func:`onewheel_mj.run`,
bit-identical for the same controller, excitation seed and split
(tests/test_tasks.py, tests/test_divergence.py).
"""

from __future__ import annotations

import time as wallclock

import numpy as np
from dm_control.rl import control

from onewheel_mj.backends.base import SENSOR_FIELDS, SensorReading, SimulationDiverged
from onewheel_mj.controllers import make_controller
from onewheel_mj.controllers.base import Controller
from onewheel_mj.metrics import summarize
from onewheel_mj.model import CONTROL_DT
from onewheel_mj.runner import RunResult, run_meta, samples, simulate
from onewheel_mj.spec import CustomExcitation, RunSpec, rig_keywords, spec_from_kwargs


def reading_from_observation(observation, time: float) -> SensorReading:
    """A :class:`SensorReading` from a task observation (dict, or flat under
    ``"observations"`` in :data:`~onewheel_mj.tasks.physics.OBSERVATION_KEYS` order)."""
    if control.FLAT_OBSERVATION_KEY in observation:
        flat = np.asarray(observation[control.FLAT_OBSERVATION_KEY], dtype=float)
        values = {key: float(flat[i]) for i, key in enumerate(SENSOR_FIELDS)}
    else:
        values = {key: float(np.asarray(observation[key]).reshape(-1)[0])
                  for key in SENSOR_FIELDS}
    return SensorReading(float(time), **values)


def _controller(controller: Controller | str, env, method_options: dict) -> Controller:
    if isinstance(controller, str):
        return make_controller(controller, env.physics.params, **method_options)
    if method_options:
        raise TypeError("method options only apply when the controller is given by name")
    return controller


class ControllerPolicy:
    """A dm-env policy: observation -> SensorReading -> ``controller.step`` -> action.

    Args:
      controller: a :class:`~onewheel_mj.controllers.base.Controller`, or a method
        name for :func:`~onewheel_mj.controllers.make_controller` (built with the
        environment's rig parameters and ``**method_options``).
      env: the task's environment; its Physics gives the sample time the
        controller sees (``SensorReading.time``, the runner's step-counted time).

    On a FIRST time step the controller is reset. The action is the
    controller's voltage clipped to the action spec, and is reported to
    ``controller.applied`` (as the runner does). After each call ``reading``,
    ``command`` and ``voltage`` hold what was read, asked for and sent. A
    non-finite command raises ``ValueError``.
    """

    def __init__(self, controller: Controller | str, env: control.Environment,
                 **method_options) -> None:
        self.controller = _controller(controller, env, method_options)
        self.env = env
        spec = env.action_spec()
        self.minimum, self.maximum = float(spec.minimum[0]), float(spec.maximum[0])
        self._applied = getattr(self.controller, "applied", None)
        self.reading: SensorReading | None = None
        self.command = float("nan")
        self.voltage = float("nan")

    def __call__(self, time_step) -> np.ndarray:
        if time_step.first():
            self.controller.reset()
        self.reading = reading_from_observation(time_step.observation,
                                                self.env.physics.sample_time())
        self.command = float(self.controller.step(self.reading))
        if not np.isfinite(self.command):
            name = getattr(self.controller, "name", type(self.controller).__name__)
            raise ValueError(f"controller {name} returned a non-finite valve voltage "
                             f"{self.command!r} at t = {self.reading.time:.3f} s")
        self.voltage = min(max(self.command, self.minimum), self.maximum)
        if self._applied is not None:
            self._applied(self.voltage)
        return np.array([self.voltage], dtype=np.float64)


class TaskBackend:
    """A task's environment as a runner :class:`~onewheel_mj.backends.base.Backend`.

    The environment moves (``reset()`` is ``env.reset()``, ``advance(v)`` is
    ``env.step([v])``, so the task's action, reward and termination run); the
    Physics' rig core (:class:`~onewheel_mj.backends.mujoco_rig.MujocoRig`) gives
    the time, the reading and the truth, as it does for the runner. ``advance``
    raises ``SimulationDiverged`` carrying the Physics' divergence record.
    """

    name = "mujoco"
    control_dt = CONTROL_DT

    def __init__(self, env: control.Environment) -> None:
        self.env = env
        self.time_step = None

    @property
    def time(self) -> float:
        return self.env.physics.rig.time

    def reset(self) -> None:
        self.time_step = self.env.reset()

    def read(self) -> SensorReading:
        return self.env.physics.rig.read()

    def truth(self) -> dict[str, float]:
        return self.env.physics.rig.truth()

    def advance(self, valve_voltage: float) -> None:
        if self.time_step is None or self.time_step.last():
            raise RuntimeError("the episode is over: reset() before advancing")
        self.time_step = self.env.step(np.array([valve_voltage], dtype=np.float64))
        divergence = self.env.physics.divergence
        if divergence is not None:
            raise SimulationDiverged(divergence)


def run_policy(
    env: control.Environment,
    controller: Controller | str,
    *,
    settle: float | None = None,
    on_record=None,
    progress=None,
    method_options: dict | None = None,
) -> RunResult:
    """Run one episode of ``env`` with ``controller`` and record it as the runner does.

    The samples are the observations the controller acts on, one per 10 ms
    from t = 0 (the episode's final observation has no action and is not
    recorded); those before ``settle`` are not recorded.

    Args:
      env: an environment of :mod:`onewheel_mj.tasks`.
      controller: a Controller, or a method name (``"A"``, ``"B"``, ...).
      settle: unrecorded start [s], a multiple of 10 ms (default: the task's
        ``settle``, 2 s for the random tasks, as the runner's default).
      on_record: ``on_record(j, series)`` after every recorded sample j, the
        runner's live-streaming hook (the series are filled up to index j).
      progress: ``progress(k, n)`` after every sample.
      method_options: options of a controller given by name.

    Returns:
      An :class:`onewheel_mj.RunResult` (series under the runner's names,
      their RMS values and J, saturated samples, divergence record, meta).
    """
    physics, task = env.physics, env.task
    ctrl = _controller(controller, env, method_options or {})
    settle = task.settle if settle is None else settle
    n_settle = samples(settle, "settle")
    if n_settle >= task.n_steps:
        raise ValueError(f"settle ({settle} s) leaves nothing to record in a "
                         f"{task.time_limit} s episode")
    start = wallclock.perf_counter()
    # A MuJoCo warning ends the episode as a divergence (as it ends the runner's run)
    # instead of raising dm-control's PhysicsError.
    with physics.suppress_physics_errors():
        series, saturated, divergence = simulate(
            TaskBackend(env), ctrl, physics.params.actuator.max_voltage, n_settle,
            task.n_steps - n_settle, progress, on_record,
        )
    wall = wallclock.perf_counter() - start
    spec = episode_spec(env, controller, settle, method_options or {})
    meta = run_meta(spec, getattr(ctrl, "name", str(controller)), physics.excitation.description,
                    physics.callbacks_impl)
    meta["task"] = type(task.excitation).__name__
    return RunResult(series, summarize(series), saturated, divergence, wall, meta, spec=spec)


def episode_spec(env: control.Environment, controller: Controller | str, settle: float,
                 method_options: dict | None = None) -> RunSpec:
    """The :class:`~onewheel_mj.spec.RunSpec` of the current episode recorded after
    ``settle``: ``onewheel_mj.run(spec)`` gives the same numbers as ``run_policy``. Built
    by the one builder, :func:`onewheel_mj.spec.spec_from_kwargs`, from the Physics' rig
    and model (:func:`onewheel_mj.spec.rig_keywords`).

    A random road is written as the runner's random excitation (the same force for the
    same seed); the bump and the sine sweep as the episode's excitation object, which runs
    but cannot be rebuilt from a file.
    """
    from onewheel_mj.tasks.onewheel import SpecRoad

    physics, task = env.physics, env.task
    road = task.excitation
    excitation = road.replayed_after(settle) if isinstance(road, SpecRoad) else None
    if excitation is None:
        excitation = CustomExcitation(physics.excitation)
    return spec_from_kwargs(controller, "mujoco", excitation=excitation, settle=settle,
                            duration=task.time_limit - settle, seed=task.episode_seed,
                            method_options=method_options,
                            **rig_keywords(physics.params, physics.settings))
