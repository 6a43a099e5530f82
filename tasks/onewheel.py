"""One-wheel car (quarter car) with a pneumatic active suspension: dm-control tasks.

Description
-----------
The rig of ``docs/model.md``: a car body (sprung mass m1) on a wheel
(unsprung mass m2) on a vibrator table (m3), all moving vertically between
two guide poles. The electric vibrator shakes the table with a force fe(t)
(the "road"; equivalent road input ``w = fe / K``); a pneumatic cylinder
between body and wheel pushes with a force u that follows the valve voltage
through a 35 ms dead time and a 900/(s^2 + 30 s + 900) pressure filter. The
agent sets the valve voltage every 10 ms and should keep the body quiet: the
paper's performance index weighs body acceleration, suspension and tyre
deflection and valve effort.

Each task is the MuJoCo rig of :mod:`onewheel_mj.model`, simulated by the
runner's own :class:`onewheel_mj.backends.mujoco_rig.MujocoRig` (``physics.rig``,
bound to the Physics' model and data), so that a controller run through a task
gives bit-identical numbers to the same run through :func:`onewheel_mj.run`
(see :func:`onewheel_mj.tasks.run_policy`)::

    from onewheel_mj import tasks
    env = tasks.load("random_5hz", task_kwargs={"random": 0})
    time_step = env.reset()
    while not time_step.last():
        time_step = env.step([0.0])          # valve shut: Method A
    env.close()                              # releases the MuJoCo callbacks

Tasks
-----
============== ============================================== ========== ==========
name           excitation (vibrator force fe = K w)           time limit settle [1]_
============== ============================================== ========== ==========
random_5hz     Gaussian random road, ideal band limit 5 Hz,   12 s       2 s
               process RMS ``runner.DEFAULT_ROAD_RMS``
               (1.43 mm, calibrated so that Method A gives
               the paper's 0.8732 m/s^2 at 5 Hz)
random_2p5hz   the same at 2.5 Hz (the paper's robustness     12 s       2 s
               test: amplitude and controllers unchanged)
bump           one raised-cosine road bump, 5 mm high,        5 s        0 s
               0.1 s long, starting at a time drawn
               uniformly in [0.5, 1.5) s
sine_sweep     linear chirp of the road, 0.5 -> 25 Hz over    20 s       0 s
               the episode (through the body mode near
               1.9 Hz and the wheel-hop mode near 10 Hz),
               amplitude sqrt(2) x 1.43 mm (the random
               road's RMS)
iso8608        random ISO 8608 road, class A at 20 m/s        12 s       2 s
               (``road_class`` A-H, ``speed``, ``n_min``,
               ``n_max``, ``max_frequency``)
road           any run-spec road (``excitation=``: a          12 s       2 s
               measured road file, ISO 8608, bump, ...),
               as ``onewheel run --road`` builds it
============== ============================================== ========== ==========

.. [1] ``settle``: the start of an episode that :func:`onewheel_mj.tasks.run_policy`
   does not record, like the runner's unrecorded settling run (docs/model.md §11: 10 s of
   record after 2 s of settling). The reward is given at every step either way.

Action Space
------------
``BoundedArray(shape=(1,), dtype=float64, name="valve_voltage")``

=== ============= =============================== ====
idx name          range                           unit
=== ============= =============================== ====
0   valve_voltage [-max_voltage, max_voltage],    V
                  ``ActuatorParams.max_voltage``
                  (10 V by default)
=== ============= =============================== ====

The voltage is held (zero-order hold) for one control step of 10 ms, that is
``10 ms / timestep`` physics steps. Actions outside the range are clipped to
it (the valve saturates, as in the runner); a non-finite action raises
``ValueError``. The cylinder's force follows 35 ms later, filtered.

Observation Space
-----------------
An ``OrderedDict`` of float64 arrays of shape ``(1,)``, freshly allocated at
every step, always finite (a divergent simulation ends the episode first):

================ ====== ================================================ ======
key              sensor quantity                                         unit
================ ====== ================================================ ======
``body_acc``     S1     body (sprung mass) acceleration z1''             m/s^2
``wheel_acc``    S2     wheel (unsprung mass) acceleration z2''          m/s^2
``body_vel``     S3     body velocity z1'                                m/s
``wheel_vel``    S4     wheel velocity z2'                               m/s
``body_disp``    S5     body displacement z1 (from static equilibrium)   m
``wheel_disp``   S6     wheel displacement z2                            m
``table_disp``   S7     vibrator table displacement z3                   m
``road``         --     true road input w = fe / K (with                   m
                        ``observe_road=True``)
================ ====== ================================================ ======

Sensors describe the sample instant (``mj_forward`` after the last physics
step). ``environment_kwargs={"flat_observation": True}`` concatenates them in
this order under the key ``"observations"``.

Rewards
-------
From the paper's performance index (docs/model.md eq. (13), :mod:`onewheel_mj.metrics`). After
each control step, with the sensors at the new sample instant and the valve
voltage v held during the step just taken::

    j = 10 (lambda1 z1''^2 + lambda2 (z1 - z2)^2 + lambda3 (z2 - w)^2 + rho v^2)
    reward = 1 / (1 + j / J_ref)                 in (0, 1], 1 when at rest

with lambda1 = 1, lambda2 = lambda3 = 0.1, rho = 3e-4 (u in volts), the factor
10 of the paper's J column, and ``J_ref`` = 7.633, the paper's J for the
passive rig at 5 Hz (Table 2): a step as costly as the passive rig's average
scores 0.5. This is ``dm_control.utils.rewards.tolerance(j, bounds=(0, 0),
margin=J_ref, sigmoid="reciprocal", value_at_margin=0.5)``. The reward
decreases strictly with each term of the index, so a better suspension scores
higher at every instant; the episode's J itself, in the paper's form, is what
:func:`onewheel_mj.tasks.run_policy` reports (``result.rms["J"]``).

Starting State
--------------
The static equilibrium of the rig: every displacement and velocity zero,
pressure filter and dead-time history empty, time 0, valve voltage 0 (the
deviations-from-equilibrium convention of docs/model.md §2). It is the same every
episode: the randomness of an episode is its excitation.

Episode End
-----------
* Truncation at the time limit, after exactly ``round(time_limit / 10 ms)``
  steps (discount 1.0).
* Termination (discount 0.0) if the simulation diverges: a non-finite state or
  a displacement beyond +-1 m (``backends.base.DIVERGENCE_LIMIT``).
  ``physics.divergence`` holds the record (``backends.base.Divergence``: time,
  quantity, value, reason) and ``physics.diverged`` its message. A MuJoCo
  warning is recorded too and raises ``dm_control.rl.control.PhysicsError``, as
  in every dm-control environment; inside ``physics.suppress_physics_errors()``
  (as :func:`onewheel_mj.tasks.run_policy` steps) it terminates the episode.

Seeding
-------
Every episode draws an integer excitation seed from the task's ``random``
(``numpy.random.RandomState``; ``task_kwargs={"random": 0}`` makes the sequence
of episodes reproducible) and builds its excitation from that seed alone:
``env.task.episode_seed`` is the seed of the current episode, and
``onewheel_mj.run(seed=env.task.episode_seed, ...)`` reproduces the episode's
excitation. The ``seed`` option fixes the excitation seed of *every* episode
instead (``seed=3`` is the excitation of ``onewheel run --seed 3``); then
``random`` is not consumed. The bump's start time is drawn from the episode
seed; the sine sweep is deterministic (its seed is recorded but unused).

Arguments
---------
Keyword arguments of every task function (``task_kwargs`` of
:func:`onewheel_mj.tasks.load`):

================= =================== ===================================================
argument          default             meaning
================= =================== ===================================================
time_limit        task's (see above)  episode length [s], a finite multiple of 10 ms
random            None                seed or ``RandomState`` for the episodes' seeds
seed              None                fixed excitation seed for every episode
friction          "none"              guide friction mode: "none", "coulomb", "contact",
                                      or a ``FrictionConfig``
friction_level    0.0                 sliding friction force on body and wheel [N]
mu                0.3                 contact mode's friction coefficient
timestep          "auto"              physics step [s] (RK4): the coarsest 10 ms / n, n = 6..10,
                                      that the dead time is a whole number of (5/3 ms for
                                      the paper's rig), or a step dividing 10 ms and it
integrator        "RK4"               MuJoCo integrator: "RK4", "implicitfast" or "Euler"
                                      (1st order: pair it with timestep 5e-4 s or less)
callbacks_impl    "compiled"          rig callbacks: "compiled" (numba) or "python"
params            RigParams()         rig parameters (``max_voltage`` sets the action
                                      bounds)
observe_road      False               add the true road input ``road`` to observations
settle            task's (see above)  unrecorded start for ``run_policy`` [s]
reward_scale      7.633               ``J_ref`` of the reward
susp_travel       None                suspension bump stops at +-travel [m] (None: none)
solver            {}                  MuJoCo solver options, e.g. ``{"solver": "cg"}``
                                      (``onewheel_mj.spec.SOLVER_OPTIONS``)
spring            "callback"          extra spring stiffness: "callback" or "native"
actuator          "callback"          valve dynamics: "callback" or "bare" (no filter)
spec              None                a ``RunSpec`` whose ``rig`` and ``model`` the task
                                      simulates, instead of the keywords from
                                      ``friction`` to ``actuator``; its other fields
                                      must be the task's or ``RunSpec()``'s (see below)
environment_kwargs None               for ``control.Environment`` (``flat_observation``,
                                      ``legacy_step``); ``control_timestep`` may only be
                                      0.01
================= =================== ===================================================

The rig's keywords are those of :func:`onewheel_mj.run` (one builder,
:func:`onewheel_mj.spec.spec_from_kwargs`, makes both specs), so a task simulates the rig
that ``onewheel_mj.run`` would with the same keywords.

A task takes only the rig and the model of ``spec``: its road, settle, length
(``time_limit``), seed and controller (its agent; :func:`onewheel_mj.tasks.run_policy`'s
``controller``) are the task's own. Each of those fields of ``spec`` must therefore be
either ``RunSpec()``'s default (read as not given) or what the task runs (its road, its
``settle``, ``time_limit - settle``, its fixed ``seed``); any other value is refused
with a ``ParameterError`` naming the field and the task argument that sets it, rather
than ignored. A controller other than the default is always refused.

Random tasks also take ``road_rms`` [m], ``shape`` ("ideal" or "butterworth")
and ``order``; ``bump`` takes ``height`` [m], ``length`` [s], ``start`` [s]
(None: drawn); ``sine_sweep`` takes ``f_start``, ``f_end`` [Hz] and
``amplitude`` [m].

Callbacks
---------
The rig's MuJoCo callbacks (extra spring stiffness, valve dynamics) are
process-global. Creating an environment acquires them with
``onewheel_mj.callbacks.shared_installation.acquire(callbacks_impl)`` (one
stack shared with ``with callbacks.installed()`` blocks: many environments
share one installation, and holders may release in any order); they are released
by ``env.close()`` (which frees the Physics), by ``physics.free()``, or, if
neither is called, when the Physics is garbage-collected (a
``weakref.finalize``). ``Physics.copy()`` acquires its own reference. While
any environment is open, compile other MuJoCo models with
:func:`onewheel_mj.model.build_model` or inside
``onewheel_mj.callbacks.suspended()``: MuJoCo 4.0 fails to compile while
Python callbacks are installed. The two implementations give identical results;
an environment asking for another one than is installed pushes it on top.

Live streaming hook
-------------------
``physics.signals()`` returns every per-sample signal of the current instant
under the runner's series names (``t``, the sensors, ``susp_defl``,
``tyre_defl``, ``road``, ``force``, ``valve_voltage``, plus ``exciting_force``
and the instantaneous index ``cost``), for a logger to call after each
``env.step``; :func:`onewheel_mj.tasks.run_policy` also takes the runner's
``on_record(j, series)`` callback.

Physics stepping
----------------
``Physics.step(n)`` is ``physics.rig.step(n)``: n physics steps, setting the
vibrator's force to fe at each step's midpoint (the exact step average of the
piecewise-linear excitation; under RK4, the default, fe's slope, which the
vibrator integrates into its act = fe), then ``mj_forward`` so that the sensors describe
the new instant. It ignores dm-control's ``legacy_step`` flag: the rig always
steps as :class:`~onewheel_mj.backends.mujoco_rig.MujocoRig` does.
"""

from __future__ import annotations

import collections
import inspect
import math

import numpy as np
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import containers, rewards
from dm_env import specs
from onewheel_mj.tasks.physics import OBSERVATION_KEYS, Physics  # noqa: F401 (re-exported)

from onewheel_mj.errors import is_number
from onewheel_mj.excitation import ISO8608_BAND
from onewheel_mj.model import CONTROL_DT
from onewheel_mj.paper import TABLE2_5HZ
from onewheel_mj.params import ParameterError, RigParams
from onewheel_mj.roads.bump import START_RANGE, EpisodeBump
from onewheel_mj.roads.chirp import SWEEP_AMPLITUDE, SWEEP_BAND, EpisodeSweep
from onewheel_mj.roads.episode import SpecRoad
from onewheel_mj.runner import DEFAULT_DURATION, DEFAULT_ROAD_RMS, DEFAULT_SETTLE, samples
from onewheel_mj.spec import (
    CALLBACK_IMPLEMENTATIONS,
    RIG_KEYWORDS,
    CustomExcitation,
    Iso8608Excitation,
    ModelSettings,
    RandomExcitation,
    RunSpec,
    check_run_length,
    check_seed,
    spec_from_kwargs,
)

SUITE = containers.TaggedTasks()

# J of the passive rig at 5 Hz in the paper's table form. Reference: paper, Table 2, J of A.
REWARD_SCALE = TABLE2_5HZ["A"]["J"]
DEFAULT_RANDOM_TIME_LIMIT = DEFAULT_SETTLE + DEFAULT_DURATION  # 12 s: 2 s settle + 10 s record
DEFAULT_BUMP_TIME_LIMIT = 5.0
DEFAULT_SWEEP_TIME_LIMIT = 20.0
DEFAULT_BUMP_HEIGHT = 5e-3  # m (our choice: a few times the random road's RMS)
DEFAULT_BUMP_LENGTH = 0.1  # s
BUMP_START_RANGE = START_RANGE  # s, the drawn start time's range
SEED_BOUND = 2**31 - 1  # episode seeds are drawn in [0, SEED_BOUND)
ROAD_KEY = "road"


# --------------------------------------------------------------------------- excitations


# The roads of the tasks: any road kind of the run spec through SpecRoad, the bump at a drawn
# time (Bump) and the sweep over the whole episode (SineSweep), each from its road module.
Bump = EpisodeBump
SineSweep = EpisodeSweep


# ------------------------------------------------------------------------------------ task


class OneWheel(base.Task):
    """Keep the car body quiet on the one-wheel car rig (see the module's manual)."""

    def __init__(
        self,
        excitation,
        time_limit: float,
        *,
        seed: int | None = None,
        observe_road: bool = False,
        settle: float = 0.0,
        reward_scale: float = REWARD_SCALE,
        random=None,
    ) -> None:
        """
        Args:
          excitation: an object with ``make(duration, support_stiffness, seed) ->
            Excitation`` (:class:`SpecRoad`, :class:`Bump`, :class:`SineSweep`).
          time_limit: episode length [s], a multiple of 10 ms.
          seed: fixed excitation seed for every episode; None draws one per episode
            from ``random``.
          observe_road: add the true road input to the observations.
          settle: unrecorded start of an episode for ``run_policy`` [s] (which
            refuses a settle that leaves nothing to record).
          reward_scale: ``J_ref`` of the reward [-].
          random: seed or ``numpy.random.RandomState`` (suite semantics).
        """
        self.n_steps = samples(time_limit, "time_limit")
        if self.n_steps < 1:
            raise ParameterError("time_limit must be at least 10 ms")
        check_run_length(time_limit, "time_limit")
        samples(settle, "settle")  # a multiple of 10 ms; run_policy checks it against the length
        if seed is not None:
            seed = check_seed(seed, "seed (None or an integer)")
        if not (is_number(reward_scale) and reward_scale > 0):
            raise ParameterError(f"reward_scale must be a finite number > 0, got {reward_scale!r}")
        self.excitation = excitation
        self.time_limit = float(time_limit)
        self.settle = float(settle)
        self.seed = None if seed is None else int(seed)
        self.observe_road = bool(observe_road)
        self.reward_scale = float(reward_scale)
        self.episode_seed: int | None = None
        super().__init__(random=random)

    def initialize_episode(self, physics: Physics) -> None:
        """Draw the episode's excitation and put the rig at rest."""
        seed = self.seed if self.seed is not None else int(self.random.randint(0, SEED_BOUND))
        # Same length as the runner's excitation for settle + duration (one extra sample step).
        duration = self.time_limit + CONTROL_DT
        physics.set_excitation(self.excitation.make(duration, physics.params.support_stiffness,
                                                    seed))
        physics.reset()
        self.episode_seed = seed
        super().initialize_episode(physics)

    def action_spec(self, physics: Physics) -> specs.BoundedArray:
        vmax = physics.params.actuator.max_voltage
        return specs.BoundedArray(shape=(1,), dtype=np.float64, minimum=np.full(1, -vmax),
                                  maximum=np.full(1, vmax), name="valve_voltage")

    def before_step(self, action, physics: Physics) -> None:
        """The action becomes the valve voltage, saturated to the valve's range."""
        action = getattr(action, "continuous_actions", action)
        values = np.asarray(action, dtype=np.float64).reshape(-1)
        if values.shape != (1,):
            raise ValueError(f"the action is one valve voltage, got shape {np.shape(action)}")
        if not np.isfinite(values[0]):
            raise ValueError(f"the valve voltage must be finite, got {values[0]!r}")
        physics.set_valve_voltage(float(values[0]))

    def after_step(self, physics: Physics) -> None:
        """Nothing: the rig has no reward-coloured materials (``visualize_reward`` is ignored)."""

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        obs = collections.OrderedDict(
            (key, np.array([value], dtype=np.float64)) for key, value in physics.sensors().items()
        )
        if self.observe_road:
            obs[ROAD_KEY] = np.array([physics.road()], dtype=np.float64)
        return obs

    def get_reward(self, physics: Physics) -> float:
        """1 / (1 + j / J_ref), j the instantaneous performance index (see the manual)."""
        return float(rewards.tolerance(
            physics.instantaneous_cost(), bounds=(0.0, 0.0), margin=self.reward_scale,
            sigmoid="reciprocal", value_at_margin=0.5,
        ))

    def get_termination(self, physics: Physics) -> float | None:
        if physics.diverged is not None:
            return 0.0
        if physics.sample_index() >= self.n_steps:
            # Exact: control.Environment's own limit (time_limit / control_timestep as a
            # float) can land one step late, e.g. 0.07 / 0.01 = 7.000000000000001.
            return 1.0
        return None


# ----------------------------------------------------------------------------- environment


class RigEnvironment(control.Environment):
    """``control.Environment`` whose :meth:`close` frees the Physics (and so releases the
    rig's callbacks). After ``close()``, ``reset`` and ``step`` raise a RuntimeError that
    says so."""

    _closed = False

    def close(self) -> None:
        self._closed = True
        physics = getattr(self, "_physics", None)
        if physics is not None:
            physics.free()

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("this onewheel environment is closed: load a new one")

    def reset(self):
        self._check_open()
        return super().reset()

    def step(self, action):
        self._check_open()
        return super().step(action)


def _random_road(bandwidth: float, road_rms, shape, order, settle) -> SpecRoad:
    """The random road of a task, its options checked as a run spec checks them."""
    checked = RandomExcitation(bandwidth, road_rms, shape, 4 if order is None else order)
    samples(settle, "settle")
    return SpecRoad(checked, settle)


def _environment(
    excitation,
    *,
    time_limit: float,
    settle: float,
    random=None,
    seed: int | None = None,
    spec: RunSpec | None = None,
    observe_road: bool = False,
    reward_scale: float = REWARD_SCALE,
    environment_kwargs: dict | None = None,
    **rig_options,
) -> RigEnvironment:
    """The environment of a task: ``excitation`` on the rig of ``spec`` (its rig and model),
    or of the run spec that :func:`onewheel_mj.spec.spec_from_kwargs` builds from
    ``rig_options`` (:data:`onewheel_mj.spec.RIG_KEYWORDS`), as ``onewheel_mj.run`` does."""
    task = OneWheel(excitation, time_limit, seed=seed, observe_road=observe_road, settle=settle,
                    reward_scale=reward_scale, random=random)
    if environment_kwargs is not None and not isinstance(environment_kwargs, dict):
        raise ParameterError(f"environment_kwargs must be a dict, got {environment_kwargs!r}")
    env_kwargs = dict(environment_kwargs or {})
    control_timestep = env_kwargs.pop("control_timestep", CONTROL_DT)
    if not math.isclose(control_timestep, CONTROL_DT, rel_tol=0.0, abs_tol=1e-12):
        raise ParameterError(
            f"the rig's control timestep is the paper's 10 ms; got control_timestep="
            f"{control_timestep!r}"
        )
    spec = _rig_spec(spec, rig_options)
    _refuse_loop_families(spec.rig)
    _refuse_run_fields(spec, excitation, task)
    probe = excitation.make(task.time_limit + CONTROL_DT, spec.rig.support_stiffness, 0)
    if not np.all(np.isfinite(probe.force_samples)):
        # e.g. an ideal band limit below the record's frequency resolution 1 / duration.
        raise ParameterError(
            f"the excitation ({probe.description}) is not finite over a {task.time_limit} s "
            f"episode; a longer time_limit is needed"
        )
    n_sub_steps = env_kwargs.pop("n_sub_steps", None)
    physics = Physics.from_spec(spec)
    try:
        if n_sub_steps is not None and n_sub_steps != physics.substeps:
            raise ParameterError(
                f"n_sub_steps must be {physics.substeps} (10 ms of {spec.physics_step:.6g} s "
                f"steps), got {n_sub_steps!r}"
            )
        return RigEnvironment(physics, task, time_limit=time_limit,
                              control_timestep=CONTROL_DT, **env_kwargs)
    except BaseException:
        physics.free()
        raise


LOOP_FAMILIES = ("control_period", "vibrator_freq", "sensor_cutoff", "sensor_delay")


def _refuse_loop_families(params: RigParams) -> None:
    """The loop's families (docs/model.md §9.7, §6.1, §7.1) live in the runner's loop, which
    the task's agent replaces: one ParameterError naming the first one that is on."""
    default = RigParams()
    for name in LOOP_FAMILIES:
        if getattr(params, name) != getattr(default, name):
            raise ParameterError(f"RigParams.{name}={getattr(params, name)!r}: the dm-control "
                                 f"task runs the rig's physics only, not the runner's loop "
                                 f"families (control period, vibrator lag, sensor chain)")


def _rig_spec(spec: RunSpec | None, rig_options: dict) -> RunSpec:
    """The run spec whose rig and model a task simulates: ``spec`` itself, or the one the
    run's keywords build (the rest of it, road and durations, is the task's own)."""
    unknown = sorted(set(rig_options) - set(RIG_KEYWORDS))
    if unknown:
        raise TypeError(f"a task got an unexpected keyword argument {unknown[0]!r}")
    if spec is None:
        impl = rig_options.get("callbacks_impl", ModelSettings.callbacks)
        if impl not in CALLBACK_IMPLEMENTATIONS:
            raise ParameterError(f"unknown callbacks implementation (callbacks_impl) "
                                 f"{impl!r}; choose one of "
                                 f"{', '.join(CALLBACK_IMPLEMENTATIONS)}")
        return spec_from_kwargs(**rig_options)
    if not isinstance(spec, RunSpec):
        raise ParameterError(f"spec must be a RunSpec, got {type(spec).__name__}")
    if rig_options:
        raise ParameterError(f"give the rig either as spec or as keywords, not both "
                             f"(got spec and {sorted(rig_options)[0]!r})")
    if spec.backend != "mujoco":
        raise ParameterError(f"a task simulates the MuJoCo rig; spec.backend is "
                             f"{spec.backend!r}")
    return spec


def _refuse_run_fields(spec: RunSpec, excitation, task: OneWheel) -> None:
    """A task takes the rig and model of ``spec`` only (see the manual's Arguments): each
    of ``spec``'s road, settle, duration, seed and controller must be ``RunSpec()``'s
    (not given) or the task's own, else one ParameterError naming the field."""
    default = RunSpec()
    road = excitation.excitation if isinstance(excitation, SpecRoad) else None
    n_settle = samples(task.settle, "settle")
    own = {  # field: (the spec's value is the task's, the task argument that sets it)
        "excitation": (spec.excitation == road, f"the task's road is {_road_text(excitation)}; "
                                                f"give the road to the task (the road task: "
                                                f"excitation=...)"),
        "settle": (spec.n_settle == n_settle, f"the task's settle is {task.settle:g} s; give "
                                              f"settle={spec.settle:g} to the task"),
        "duration": (spec.n_record == task.n_steps - n_settle,
                     f"the task records {task.time_limit - task.settle:g} s; give "
                     f"time_limit={spec.settle + spec.duration:g} (and its settle) to the "
                     f"task"),
        "seed": (spec.seed == task.seed, "the task's seed is "
                 + ("drawn per episode" if task.seed is None else str(task.seed))
                 + f"; give seed={spec.seed} to the task"),
        "controller": (False, "a task has no controller: its agent acts (give the "
                              "controller to run_policy)"),
    }
    for name, (same, how) in own.items():
        value = getattr(spec, name)
        if not same and value != getattr(default, name):
            raise ParameterError(f"spec.{name} = {_field_text(value)}: a task takes only "
                                 f"the rig and model of spec; {how}, or leave spec.{name} "
                                 f"at RunSpec()'s")


def _road_text(excitation) -> str:
    road = excitation.excitation if isinstance(excitation, SpecRoad) else excitation
    describe = getattr(road, "describe", None)
    return repr(describe()) if callable(describe) else type(road).__name__


def _field_text(value) -> str:
    describe = getattr(value, "describe", None)
    return repr(describe()) if callable(describe) else repr(value)


# ---------------------------------------------------------------------------------- tasks


@SUITE.add("random", "paper")
def random_5hz(time_limit=DEFAULT_RANDOM_TIME_LIMIT, random=None, *, road_rms=DEFAULT_ROAD_RMS,
               shape="ideal", order=None, settle=DEFAULT_SETTLE, environment_kwargs=None,
               **options) -> RigEnvironment:
    """Band-limited (5 Hz) random road, the paper's main experiment."""
    return _environment(_random_road(5.0, road_rms, shape, order, settle),
                        time_limit=time_limit,
                        settle=settle, random=random, environment_kwargs=environment_kwargs,
                        **options)


@SUITE.add("random", "paper")
def random_2p5hz(time_limit=DEFAULT_RANDOM_TIME_LIMIT, random=None, *, road_rms=DEFAULT_ROAD_RMS,
                 shape="ideal", order=None, settle=DEFAULT_SETTLE, environment_kwargs=None,
                 **options) -> RigEnvironment:
    """Band-limited (2.5 Hz) random road, the paper's robustness test."""
    return _environment(_random_road(2.5, road_rms, shape, order, settle),
                        time_limit=time_limit,
                        settle=settle, random=random, environment_kwargs=environment_kwargs,
                        **options)


@SUITE.add("transient")
def bump(time_limit=DEFAULT_BUMP_TIME_LIMIT, random=None, *, height=DEFAULT_BUMP_HEIGHT,
         length=DEFAULT_BUMP_LENGTH, start=None, settle=0.0, environment_kwargs=None,
         **options) -> RigEnvironment:
    """A single raised-cosine road bump."""
    if not is_number(height):
        raise ParameterError(f"bump height must be a finite number [m], got {height!r}")
    if not (is_number(length) and length > 0):
        raise ParameterError(f"bump length must be a finite number > 0 s, got {length!r}")
    if start is not None and not (is_number(start) and start >= 0):
        raise ParameterError(f"bump start must be None or a time >= 0 s, got {start!r}")
    latest = BUMP_START_RANGE[1] if start is None else start
    if not is_number(time_limit):
        raise ParameterError(f"time_limit must be a finite number of seconds, got "
                             f"{time_limit!r}")
    if latest + length > time_limit:
        raise ParameterError(
            f"the bump (starting up to {latest} s, {length} s long) must end within "
            f"time_limit = {time_limit} s"
        )
    return _environment(Bump(height, length, start), time_limit=time_limit, settle=settle,
                        random=random, environment_kwargs=environment_kwargs, **options)


@SUITE.add("sweep")
def sine_sweep(time_limit=DEFAULT_SWEEP_TIME_LIMIT, random=None, *, f_start=SWEEP_BAND[0],
               f_end=SWEEP_BAND[1], amplitude=SWEEP_AMPLITUDE, settle=0.0,
               environment_kwargs=None, **options) -> RigEnvironment:
    """A linear sine sweep of the road through the rig's resonances."""
    return _environment(SineSweep(f_start, f_end, amplitude), time_limit=time_limit,
                        settle=settle, random=random, environment_kwargs=environment_kwargs,
                        **options)


@SUITE.add("random", "road")
def iso8608(time_limit=DEFAULT_RANDOM_TIME_LIMIT, random=None, *, road_class="A", speed=20.0,
            n_min=ISO8608_BAND[0], n_max=ISO8608_BAND[1], max_frequency=25.0,
            settle=DEFAULT_SETTLE, environment_kwargs=None, **options) -> RigEnvironment:
    """A random ISO 8608 road of class A-H at a vehicle speed [m/s] (``--road iso8608``)."""
    road = Iso8608Excitation(road_class, speed, n_min, n_max, max_frequency)
    return _environment(SpecRoad(road, settle), time_limit=time_limit, settle=settle,
                        random=random, environment_kwargs=environment_kwargs, **options)


@SUITE.add("road")
def road(time_limit=DEFAULT_RANDOM_TIME_LIMIT, random=None, *, excitation=None,
         settle=DEFAULT_SETTLE, environment_kwargs=None, **options) -> RigEnvironment:
    """Any road of the run spec (``onewheel_mj.spec.EXCITATIONS``: a measured road file
    ``FileExcitation("road.csv")``, ISO 8608, bump, step, sine, chirp, random), built as the
    runner builds it; default: ISO 8608 class A at 20 m/s."""
    excitation = Iso8608Excitation() if excitation is None else excitation
    if not hasattr(excitation, "build") or isinstance(excitation, CustomExcitation):
        raise ParameterError(f"excitation must be a run-spec excitation (onewheel_mj.spec."
                             f"EXCITATIONS), got {type(excitation).__name__}")
    return _environment(SpecRoad(excitation, settle), time_limit=time_limit, settle=settle,
                        random=random, environment_kwargs=environment_kwargs, **options)


ALL_TASKS = tuple(SUITE)


def _task_arguments(task) -> set[str]:
    """The keyword arguments a task function takes: its own and the environment's."""
    def named(fn) -> set[str]:
        return {n for n, p in inspect.signature(fn).parameters.items()
                if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    return named(task) | (named(_environment) - {"excitation"}) | set(RIG_KEYWORDS)


def load(task_name: str, task_kwargs: dict | None = None,
         environment_kwargs: dict | None = None) -> RigEnvironment:
    """The environment of task ``task_name`` (one of :data:`ALL_TASKS`), dm-control suite style.

    ``task_kwargs`` go to the task function (``random``, ``time_limit`` and the options of
    the manual); ``environment_kwargs`` to ``control.Environment``.
    """
    if task_name not in SUITE:
        raise ParameterError(
            f"unknown onewheel task {task_name!r}; choose one of {', '.join(ALL_TASKS)}"
        )
    if task_kwargs is not None and not isinstance(task_kwargs, dict):
        raise ParameterError(f"task_kwargs must be a dict, got {task_kwargs!r}")
    task_kwargs = dict(task_kwargs or {})
    known = _task_arguments(SUITE[task_name])
    unknown = sorted(str(k) for k in task_kwargs if k not in known)
    if unknown:
        raise ParameterError(f"task {task_name!r} has no argument {unknown[0]!r}; known: "
                             f"{', '.join(sorted(known))}")
    if environment_kwargs is not None:
        task_kwargs["environment_kwargs"] = environment_kwargs
    return SUITE[task_name](**task_kwargs)
