"""The dm-control tasks: dm_env contract, dm_control suite checks, the runner's numbers, callbacks.

Most checks use short episodes (0.1-0.5 s) to stay fast; the runner comparison
runs the default 2 s settle + 10 s record for the passive rig and a feedback
controller, and shorter splits for the paper's controllers.
"""

import dataclasses
import gc
import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")  # no display: never let dm_control pick GLFW

import dm_env  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from absl.testing import absltest  # noqa: E402
from dm_control.rl import control  # noqa: E402
from dm_env import test_utils  # noqa: E402

import onewheel_mj  # noqa: E402
from onewheel_mj import callbacks, metrics, tasks  # noqa: E402
from onewheel_mj.controllers import METHODS  # noqa: E402
from onewheel_mj.excitation import Excitation  # noqa: E402
from onewheel_mj.model import RIG_MAGIC, is_rig  # noqa: E402
from onewheel_mj.params import ParameterError, RigParams  # noqa: E402
from onewheel_mj.runner import EXTRA_SERIES, SERIES  # noqa: E402

SHORT = 0.5  # s, episode length for the contract checks (50 steps; 2.5 Hz needs > 0.4 s)
SENSOR_KEYS = ("body_acc", "wheel_acc", "body_vel", "wheel_vel", "body_disp", "wheel_disp",
               "table_disp")


def short_env(name, **task_kwargs):
    task_kwargs.setdefault("time_limit", SHORT)
    if name == "bump":
        task_kwargs.setdefault("start", 0.02)
        task_kwargs.setdefault("length", 0.1)
    return tasks.load(name, task_kwargs=task_kwargs)


@pytest.fixture
def closing():
    """Environments made through ``closing(...)`` are closed after the test."""
    made = []

    def make(name, **task_kwargs):
        env = short_env(name, **task_kwargs)
        made.append(env)
        return env

    yield make
    for env in made:
        env.close()


def uniform_random_policy(action_spec, random=None):
    """dm_control suite_test's policy: uniform actions within the bounds."""
    rng = np.random.RandomState(random)
    return lambda time_step: rng.uniform(action_spec.minimum, action_spec.maximum)


def trajectory(env, policy, num_episodes=2, max_steps=1000):
    for _ in range(num_episodes):
        time_step = env.reset()
        yield time_step
        for _ in range(max_steps):
            if time_step.last():
                break
            time_step = env.step(policy(time_step))
            yield time_step


# ---------------------------------------------------------------------------- dm_env contract


def _mixin_case(task_name):
    class Case(test_utils.EnvironmentTestMixin, absltest.TestCase):
        def make_object_under_test(self):
            return short_env(task_name, random=0)

        def make_action_sequence(self):
            # 110 actions over 50-step episodes: two ends of episode and a restart.
            spec = self.environment.action_spec()
            rng = np.random.RandomState(1)
            for _ in range(110):
                yield rng.uniform(spec.minimum, spec.maximum)

    Case.__name__ = Case.__qualname__ = f"TestEnvironmentContract_{task_name}"
    return Case


for _name in tasks.ALL_TASKS:
    globals()[f"TestEnvironmentContract_{_name}"] = _mixin_case(_name)
del _name


# ------------------------------------------------------------------- dm_control suite checks


def test_registry_names_the_paper_tasks_and_suite_tags():
    assert set(tasks.ALL_TASKS) >= {"random_5hz", "random_2p5hz", "bump", "sine_sweep"}
    assert tuple(tasks.SUITE) == tasks.ALL_TASKS
    assert set(tasks.SUITE.tagged("paper")) == {"random_5hz", "random_2p5hz"}


def test_unknown_task_name_is_one_error_naming_it_and_the_valid_ones():
    with pytest.raises(ValueError) as info:
        tasks.load("random_10hz")
    message = str(info.value)
    assert "'random_10hz'" in message
    assert all(name in message for name in tasks.ALL_TASKS)


@pytest.mark.parametrize("name", tasks.ALL_TASKS)
def test_task_conforms_to_spec(name, closing):
    """suite_test: finite observations matching the spec, rewards and discounts in [0, 1]."""
    env = closing(name)
    spec = env.observation_spec()
    assert list(spec) == list(SENSOR_KEYS)
    policy = uniform_random_policy(env.action_spec(), random=0)
    for time_step in trajectory(env, policy):
        obs = dict(time_step.observation)
        for key, array_spec in spec.items():
            array = obs.pop(key)
            assert array.shape == array_spec.shape == (1,) and array.dtype == np.float64
            assert np.all(np.isfinite(array)), key
        assert not obs, f"observations not in the spec: {list(obs)}"
        if time_step.first():
            assert time_step.reward is None and time_step.discount is None
        else:
            assert isinstance(time_step.reward, float) and 0.0 <= time_step.reward <= 1.0
            assert isinstance(time_step.discount, float) and 0.0 <= time_step.discount <= 1.0


@pytest.mark.parametrize("name", tasks.ALL_TASKS)
def test_same_random_seed_gives_identical_trajectories(name):
    """suite_test: same task ``random`` and same actions -> bit-identical time steps."""
    runs = []
    for _ in range(2):
        env = short_env(name, random=0)
        policy = uniform_random_policy(env.action_spec(), random=0)
        runs.append([(ts.step_type, ts.reward, ts.discount, dict(ts.observation))
                     for ts in trajectory(env, policy, num_episodes=3)])
        env.close()
    assert len(runs[0]) == len(runs[1]) == 3 * 51
    for a, b in zip(*runs, strict=True):
        assert a[:3] == b[:3]
        for key in a[3]:
            np.testing.assert_array_equal(a[3][key], b[3][key], err_msg=key)


@pytest.mark.parametrize("name", ["random_5hz", "random_2p5hz", "bump"])
def test_episodes_draw_their_excitation_from_random(name, closing):
    extra = {"start": None, "time_limit": 2.0} if name == "bump" else {}  # a drawn start
    env_a, env_b = closing(name, random=0, **extra), closing(name, random=1, **extra)
    seeds = []
    for env in (env_a, env_b):
        env.reset()
        first = env.task.episode_seed
        env.reset()
        seeds.append((first, env.task.episode_seed))
    assert seeds[0][0] != seeds[0][1]  # successive episodes differ
    assert seeds[0] != seeds[1]  # another `random`, other episodes
    assert not np.array_equal(env_a.physics.excitation.force_samples,
                              env_b.physics.excitation.force_samples)


def test_fixed_seed_gives_every_episode_the_same_excitation(closing):
    a, b = closing("random_5hz", seed=4, random=0), closing("random_5hz", seed=4, random=9)
    forces = []
    for env in (a, b, a):
        env.reset()
        assert env.task.episode_seed == 4
        forces.append(env.physics.excitation.force_samples.copy())
    np.testing.assert_array_equal(forces[0], forces[1])
    np.testing.assert_array_equal(forces[0], forces[2])


@pytest.mark.parametrize("name", tasks.ALL_TASKS)
def test_observation_arrays_dont_share_memory(name, closing):
    env = closing(name, observe_road=True)
    first = env.reset()
    second = env.step(np.zeros(1))
    for key, array in first.observation.items():
        assert not np.may_share_memory(array, second.observation[key]), key


def test_observe_road_adds_the_true_road_input(closing):
    env = closing("random_5hz", observe_road=True, seed=0)
    env.reset()
    time_step = env.step(np.zeros(1))
    assert list(time_step.observation) == [*SENSOR_KEYS, "road"]
    expected = env.physics.excitation.road(0.01)
    assert time_step.observation["road"][0] == pytest.approx(expected, rel=1e-12)


def test_flat_observation_environment_kwarg_reaches_the_environment():
    env = tasks.load("random_5hz", task_kwargs={"time_limit": SHORT},
                     environment_kwargs={"flat_observation": True})
    try:
        assert set(env.observation_spec()) == {control.FLAT_OBSERVATION_KEY}
        result = tasks.run_policy(env, "A", settle=0.0)  # the policy reads flat observations
        assert len(result.series["t"]) == 50
    finally:
        env.close()


# -------------------------------------------------------------------------------- actions


def test_action_spec_is_the_valve_voltage_within_the_valve_range(closing):
    spec = closing("random_5hz").action_spec()
    assert spec.shape == (1,) and spec.dtype == np.float64 and spec.name == "valve_voltage"
    assert spec.minimum.tolist() == [-10.0] and spec.maximum.tolist() == [10.0]
    params = RigParams().replace(**{"actuator.max_voltage": 4.0})
    spec = closing("random_5hz", params=params).action_spec()
    assert spec.minimum.tolist() == [-4.0] and spec.maximum.tolist() == [4.0]


def test_actions_beyond_the_bounds_are_clipped_and_bad_actions_rejected(closing):
    env = closing("random_5hz", seed=0)
    env.reset()
    env.step(np.array([50.0]))
    assert env.physics.valve_voltage() == 10.0
    env.step([-3.0])  # any array-like of one value
    assert env.physics.valve_voltage() == -3.0
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan]))
    with pytest.raises(ValueError, match="one valve voltage"):
        env.step(np.zeros(2))


def test_control_step_is_10ms_of_whole_physics_steps(closing):
    env = closing("random_5hz", timestep=1e-3)
    assert env.control_timestep() == pytest.approx(0.01, abs=1e-15)
    assert env.physics.substeps == 10
    env.reset()
    env.step(np.zeros(1))
    assert env.physics.step_index() == 10 and env.physics.sample_time() == 0.01
    with pytest.raises(ParameterError, match="divide"):
        tasks.load("random_5hz", {"timestep": 3e-4})
    with pytest.raises(ParameterError, match="10 ms"):
        tasks.load("random_5hz", {"time_limit": SHORT},
                   environment_kwargs={"control_timestep": 0.02})


@pytest.mark.parametrize("time_limit, steps", [(0.07, 7), (0.3, 30), (SHORT, 50)])
def test_episode_ends_after_exactly_time_limit_over_10ms_steps(time_limit, steps, closing):
    """0.07 / 0.01 = 7.000000000000001: dm_control's own limit alone would take 8 steps."""
    env = closing("sine_sweep", time_limit=time_limit)
    time_step, n = env.reset(), 0
    while not time_step.last():
        time_step, n = env.step(np.zeros(1)), n + 1
    assert n == steps and time_step.discount == 1.0


def test_bad_task_options_raise_parameter_errors():
    for kwargs, needle in [
        ({"time_limit": math.inf}, "time_limit"),
        ({"time_limit": 0.125}, "multiple of 10 ms"),
        ({"settle": 0.005}, "settle"),
        ({"seed": -1}, "seed"),
        ({"friction": "grease"}, "friction mode"),
        ({"callbacks_impl": "fortran"}, "callbacks implementation"),
        ({"time_limit": 0.1}, "longer"),  # no frequency bin below 5 Hz in 0.11 s
    ]:
        with pytest.raises(ParameterError, match=needle):
            tasks.load("random_5hz", kwargs)
    with pytest.raises(ParameterError, match="within"):
        tasks.load("bump", {"time_limit": 1.0})  # a drawn start up to 1.5 s


# --------------------------------------------------------------------------------- reward


def test_reward_is_the_reciprocal_tolerance_of_the_instantaneous_index(closing):
    """Tolerance 1e-12 relative: the same formula evaluated twice in float64."""
    bump = closing("bump", seed=0)
    bump.reset()
    assert bump.task.get_reward(bump.physics) == 1.0  # at rest on a flat road, valve shut
    env = closing("random_5hz", seed=0, observe_road=True)
    env.reset()
    for volts in (0.0, 2.0, -7.0, 10.0):
        time_step = env.step(np.array([volts]))
        o = time_step.observation
        z1dd, d = o["body_acc"][0], o["body_disp"][0] - o["wheel_disp"][0]
        tyre = o["wheel_disp"][0] - o["road"][0]
        j = metrics.J_SCALE * (metrics.LAMBDA_BODY_ACC * z1dd**2 + metrics.LAMBDA_SUSP * d**2
                               + metrics.LAMBDA_TYRE * tyre**2 + metrics.RHO_VOLTAGE * volts**2)
        assert time_step.reward == pytest.approx(1.0 / (1.0 + j / tasks.REWARD_SCALE), rel=1e-12)


def test_a_quieter_suspension_earns_more_reward(closing):
    """Passive beats random valve jerking on the same road; both rewards stay in (0, 1)."""
    returns = {}
    for label in ("passive", "random"):
        env = closing("random_5hz", seed=1, time_limit=3.0)
        policy = (lambda ts: np.zeros(1)) if label == "passive" else \
            uniform_random_policy(env.action_spec(), random=0)
        rewards = [ts.reward for ts in trajectory(env, policy, num_episodes=1) if not ts.first()]
        returns[label] = float(np.mean(rewards))
    assert 0.0 < returns["random"] < returns["passive"] < 1.0


# ---------------------------------------------------------------------------- episode end


def test_divergence_terminates_the_episode_with_discount_zero(closing):
    env = closing("random_5hz", seed=0)
    env.reset()
    k = env.physics.params.support_stiffness
    env.physics.set_excitation(Excitation(np.full(10, 5e6), 1e-3, k, "absurd push"))
    time_step = env.step(np.zeros(1))
    assert time_step.last() and time_step.discount == 0.0
    assert "t = 0.010 s" in env.physics.diverged and "beyond" in env.physics.diverged
    record = env.physics.divergence  # the record behind the message, fields intact
    assert record.message == env.physics.diverged and record.reason == "beyond +-1.0 m"
    assert record.quantity.endswith("_disp") and abs(record.value) > 1.0
    assert env.step(np.zeros(1)).first()  # and the next step starts a fresh episode
    assert env.physics.diverged is None


# ------------------------------------------------------------------------------ callbacks


def _installation_state():
    return callbacks.shared_installation._count, mujoco.get_mjcb_passive(), \
        mujoco.get_mjcb_act_dyn()


def test_callbacks_are_installed_while_open_and_released_by_close():
    before = _installation_state()
    env = short_env("random_5hz", callbacks_impl="python")
    other = short_env("bump", callbacks_impl="python")
    assert callbacks.shared_installation._count == before[0] + 2
    assert mujoco.get_mjcb_passive() is not None and env.physics.callbacks_held
    physics = env.physics
    env.close()
    assert callbacks.shared_installation._count == before[0] + 1 and not physics.callbacks_held
    env.close()  # idempotent: no second release
    assert callbacks.shared_installation._count == before[0] + 1
    other.step(np.zeros(1))  # still simulating: the shared installation is held
    with other:  # dm_env's context manager closes
        pass
    assert _installation_state() == before


def test_callbacks_are_released_when_an_unclosed_environment_is_collected():
    before = _installation_state()
    env = short_env("random_5hz", callbacks_impl="python")
    copy = env.physics.copy()
    assert callbacks.shared_installation._count == before[0] + 2
    del env
    gc.collect()
    assert callbacks.shared_installation._count == before[0] + 1  # the copy still holds
    copy.free()
    assert _installation_state() == before


def test_physics_wraps_the_compiled_rig_model_so_its_tag_survives(closing):
    physics = closing("random_5hz").physics
    assert is_rig(physics.model.ptr)  # the very MjModel that build_model tagged, not a recompile
    assert physics.named.model.numeric_data["onewheel_rig"][0] == RIG_MAGIC


def test_physics_copy_continues_identically(closing):
    env = closing("random_5hz", seed=2)
    env.reset()
    for _ in range(5):
        env.step(np.array([3.0]))
    twin = env.physics.copy()
    try:
        assert twin.sensors() == env.physics.sensors()
        env.physics.step(20)
        twin.step(20)
        assert twin.sensors() == env.physics.sensors()
        assert twin.signals() == env.physics.signals()
    finally:
        twin.free()


def test_the_task_physics_steps_through_one_rig_core_and_the_runner_through_the_batch(
        closing, monkeypatch):
    """The Physics' rig is a MujocoRig on the Physics' own model and data and env.step steps
    through MujocoRig.step; the runner's run of a registered method is the batched engine's
    batch of one (mujoco.batch, bit-identical to the mj_step loop: the tests below compare
    the numbers), a controller object still goes through MujocoRig.step."""
    from onewheel_mj.backends.batched import BatchedRig
    from onewheel_mj.backends.mujoco_rig import MujocoRig

    env = closing("bump", seed=0, time_limit=0.2)
    rig = env.physics.rig
    assert type(rig) is MujocoRig
    assert rig.model is env.physics.model.ptr and rig.data is env.physics.data.ptr
    stepped, step = [], MujocoRig.step
    monkeypatch.setattr(MujocoRig, "step", lambda self, n=None: (stepped.append(self),
                                                                 step(self, n))[1])
    batched, advance = [], BatchedRig.advance
    monkeypatch.setattr(BatchedRig, "advance", lambda self, *v, **kw: (
        batched.append(self), advance(self, *v, **kw))[1])
    env.reset()
    env.step(np.zeros(1))
    assert stepped == [rig]
    onewheel_mj.run(excitation=env.physics.excitation, duration=0.03, settle=0.0)
    assert len(stepped) == 1 and len(batched) == 3 and batched[0].n == 1
    onewheel_mj.run(VelocityFeedback(), excitation=env.physics.excitation, duration=0.03,
                    settle=0.0)
    assert len(stepped) == 4 and all(type(r) is MujocoRig and r is not rig for r in stepped[1:])


# ------------------------------------------------------------------ the runner's numbers


class VelocityFeedback:
    """A test controller: body-velocity feedback that saturates, reads the time and
    records what was applied (exercises every path of the controller interface)."""

    name = "velocity_feedback"
    road_estimate = float("nan")
    fuzzy_variable = float("nan")

    def reset(self):
        self.applied_volts = []

    def step(self, reading):
        return -300.0 * reading.body_vel + (0.5 if reading.time >= 1.0 else 0.0)

    def applied(self, volts):
        self.applied_volts.append(volts)


def _assert_same_run(task_result, runner_result):
    """Bit-identical: the same MuJoCo calls on the same model with the same inputs."""
    assert set(task_result.series) == set(SERIES) | set(EXTRA_SERIES)
    for key in runner_result.series:
        np.testing.assert_array_equal(task_result.series[key], runner_result.series[key],
                                      err_msg=key)
    assert task_result.rms == runner_result.rms
    assert task_result.saturated == runner_result.saturated
    assert task_result.diverged == runner_result.diverged


@pytest.mark.parametrize("controller", ["A", VelocityFeedback])
def test_task_run_matches_the_runner_bit_for_bit_at_the_default_split(controller):
    """2 s settle + 10 s record at 5 Hz; the episode's seed is drawn from `random`."""
    env = tasks.load("random_5hz", task_kwargs={"random": 11})
    try:
        ctrl = controller() if isinstance(controller, type) else controller
        result = tasks.run_policy(env, ctrl)
        seed = env.task.episode_seed
    finally:
        env.close()
    ref = onewheel_mj.run(controller() if isinstance(controller, type) else controller,
                          seed=seed)
    assert len(result.series["t"]) == 1000 and result.series["t"][0] == 2.0
    _assert_same_run(result, ref)
    if controller is VelocityFeedback:
        assert ref.saturated > 0  # the clipping path was exercised


@pytest.mark.parametrize("method", ["B", "C", "D", "skyhook", "lqr"])
def test_paper_and_baseline_controllers_give_the_runner_numbers(method):
    """2.5 Hz, 0.5 s settle + 2 s record, fixed seed: bit-identical RMS and series."""
    assert method in METHODS, f"method {method} is not registered"  # fail, never skip
    env = tasks.load("random_2p5hz", task_kwargs={"seed": 5, "time_limit": 2.5,
                                                   "settle": 0.5})
    try:
        result = tasks.run_policy(env, method)
    finally:
        env.close()
    ref = onewheel_mj.run(method, bandwidth=2.5, seed=5, duration=2.0, settle=0.5)
    _assert_same_run(result, ref)


def test_the_former_default_physics_gives_the_batched_runner_numbers():
    """implicitfast at 0.5 ms (the vibrator at fe's midpoint value, not RK4's slope): Method
    D through the task and through the batched engine (onewheel_mj.run), bit-identical."""
    former = {"integrator": "implicitfast", "timestep": 5e-4}
    env = tasks.load("random_2p5hz", task_kwargs={"seed": 5, "time_limit": 1.5,
                                                   "settle": 0.5, **former})
    try:
        assert env.physics.settings.integrator == "implicitfast"
        result = tasks.run_policy(env, "D")
    finally:
        env.close()
    ref = onewheel_mj.run("D", bandwidth=2.5, seed=5, duration=1.0, settle=0.5, **former)
    _assert_same_run(result, ref)


@pytest.mark.parametrize("options", [
    {"friction": "coulomb", "friction_level": 3.0},
    {"friction": "contact", "friction_level": 3.0},
    {"timestep": 1e-3, "callbacks_impl": "python"},
    {"timestep": 5e-4},
    {"integrator": "implicitfast", "timestep": 5e-4},  # the former default
])
def test_friction_timestep_and_callbacks_options_reach_the_rig(options):
    env = tasks.load("random_5hz", task_kwargs={"seed": 2, "time_limit": 1.5, **options})
    try:
        result = tasks.run_policy(env, VelocityFeedback(), settle=0.5)
    finally:
        env.close()
    ref = onewheel_mj.run(VelocityFeedback(), seed=2, duration=1.0, settle=0.5, **options)
    _assert_same_run(result, ref)


@pytest.mark.parametrize("options", [
    {"solver": {"solver": "cg", "iterations": 30}},
    {"spring": "native"},
    {"spring": "native", "actuator": "bare"},
    {"integrator": "Euler", "timestep": 5e-4, "susp_travel": 0.02},
])
def test_every_model_option_reaches_the_task_and_gives_the_runner_numbers(options):
    """A task takes the model options of onewheel_mj.run (one builder makes both specs); its
    compiled model carries them and its run is the runner's, bit for bit."""
    env = tasks.load("random_5hz", task_kwargs={"seed": 2, "time_limit": 1.0, **options})
    try:
        model = env.physics.model
        result = tasks.run_policy(env, VelocityFeedback(), settle=0.5)
    finally:
        env.close()
    if "solver" in options:
        assert model.opt.solver == mujoco.mjtSolver.mjSOL_CG and model.opt.iterations == 30
    if options.get("spring") == "native":
        assert model.tendon("suspension_extra").id >= 0
    if options.get("actuator") == "bare":
        assert model.actuator_dyntype[model.actuator("cylinder").id] == mujoco.mjtDyn.mjDYN_NONE
    if "integrator" in options:
        assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
        assert model.opt.timestep == 5e-4
        assert model.tendon_limited[model.tendon("suspension").id]
    ref = onewheel_mj.run(VelocityFeedback(), seed=2, duration=0.5, settle=0.5, **options)
    _assert_same_run(result, ref)
    assert result.spec.model == ref.spec.model and result.spec.rig == ref.spec.rig


def test_a_task_simulates_the_rig_and_model_of_a_run_spec_it_is_given(closing):
    """``spec=RunSpec(...)``: the task's Physics is compiled from the spec's rig and model."""
    spec = onewheel_mj.RunSpec(rig=RigParams(body_mass=50.0), model=onewheel_mj.ModelSettings(
        solver={"solver": "pgs"}, actuator="bare", spring="native", callbacks="python"))
    env = closing("bump", spec=spec)
    assert env.physics.model.opt.solver == mujoco.mjtSolver.mjSOL_PGS
    assert env.physics.model.body("body").mass[0] == 50.0
    assert (env.physics.params, env.physics.settings) == (spec.rig, spec.model)
    assert env.physics.callbacks_impl == "python"
    for bad, needle in [({"spec": spec, "timestep": 5e-4}, "not both"),
                        ({"spec": onewheel_mj.RunSpec(backend="ode")}, "MuJoCo"),
                        ({"spec": "x"}, "RunSpec")]:
        with pytest.raises(ParameterError, match=needle):
            tasks.load("random_5hz", {"time_limit": SHORT, **bad})


# A spec's fields that a task takes from its own arguments: a value other than RunSpec()'s
# and the task's, the name the error must give, and the task argument it must point to.
RUN_FIELD_CASES = {
    "excitation": ({"bandwidth": 2.5}, "spec.excitation", "road"),
    "settle": ({"settle": 0.2}, "spec.settle", "settle=0.2"),
    "duration": ({"duration": 0.3}, "spec.duration", "time_limit="),
    "seed": ({"seed": 7}, "spec.seed", "seed=7"),
    "controller": ({"method": "D"}, "spec.controller", "run_policy"),
}


@pytest.mark.parametrize("case", list(RUN_FIELD_CASES))
def test_a_spec_whose_run_fields_are_not_the_task_s_is_refused_naming_the_field(case):
    """A task takes only the rig and model of spec=: a road, settle, duration, seed or
    controller that is neither RunSpec()'s nor the task's is refused, not ignored."""
    changes, field, hint = RUN_FIELD_CASES[case]
    spec = onewheel_mj.RunSpec().replace(**changes)
    with pytest.raises(ParameterError) as refused:
        tasks.load("random_5hz", {"time_limit": SHORT, "settle": 0.0, "spec": spec})
    message = str(refused.value)
    assert message.startswith(field) and hint in message and "\n" not in message


def test_a_spec_whose_run_fields_are_the_task_s_or_the_defaults_is_taken(closing):
    """The same fields equal to the task's (its road, settle, length, fixed seed), or left
    at RunSpec()'s on a task with other ones (the bump), are accepted."""
    from onewheel_mj.spec import RandomExcitation

    own = onewheel_mj.RunSpec(rig=RigParams(body_mass=50.0),
                              excitation=RandomExcitation(2.5), settle=0.2, duration=0.3,
                              seed=7)
    env = closing("random_2p5hz", time_limit=0.5, settle=0.2, seed=7, spec=own)
    assert env.physics.params == own.rig
    env = closing("bump", spec=onewheel_mj.RunSpec(rig=RigParams(body_mass=50.0)))
    assert env.physics.params.body_mass == 50.0


def test_episode_spec_is_built_by_the_one_builder(monkeypatch, closing):
    """run_policy's spec comes from spec_from_kwargs (with the rig keywords of the
    Physics), like every other spec: the builder sees the call, and the spec it builds is
    the episode's."""
    from onewheel_mj.tasks import policies

    from onewheel_mj.spec import builder

    calls = []
    real = builder.spec_from_kwargs

    def spy(*args, **kwargs):
        calls.append(kwargs)
        return real(*args, **kwargs)

    monkeypatch.setattr(policies, "spec_from_kwargs", spy)
    env = closing("random_5hz", time_limit=SHORT, seed=3, settle=0.0)
    result = tasks.run_policy(env, "B", settle=0.0)
    assert len(calls) == 1 and calls[0]["seed"] == 3
    assert result.spec == real("B", excitation=result.spec.excitation, settle=0.0,
                               duration=SHORT, seed=3)


def _tendon(model, name):
    """The id of tendon ``name``, or -1 if the model has none (``model``: a Physics')."""
    return mujoco.mj_name2id(model.ptr, mujoco.mjtObj.mjOBJ_TENDON, name)


def _dof(model, joint):
    return model.joint(joint).dofadr[0]


# Each model option set through a RunSpec, and what the compiled mjModel must then hold
# (read from the model's own arrays, so a dropped option fails it).
SPEC_MODEL_CASES = {
    "solver": (dict(solver={"solver": "cg", "iterations": 30, "impratio": 5.0}),
               lambda m: (m.opt.solver == mujoco.mjtSolver.mjSOL_CG and m.opt.iterations == 30
                          and m.opt.impratio == 5.0)),
    "integrator": (dict(integrator="Euler", timestep=5e-4),
                   lambda m: (m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
                              and m.opt.timestep == 5e-4)),
    "implicitfast": (dict(integrator="implicitfast"),
                     lambda m: m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST),
    "spring": (dict(spring="native"),
               lambda m: (_tendon(m, "suspension_extra") >= 0
                          and m.tendon_stiffness[_tendon(m, "suspension_extra")]
                          == RigParams().susp_extra_stiffness)),
    "actuator": (dict(spring="native", actuator="bare"),
                 lambda m: (m.actuator_dyntype[m.actuator("cylinder").id]
                            == mujoco.mjtDyn.mjDYN_NONE
                            and m.actuator_actnum[m.actuator("cylinder").id] == 0)),
    "coulomb": (dict(friction=onewheel_mj.friction.CoulombFriction(body_force=2.0,
                                                                  wheel_force=4.5)),
                lambda m: (m.dof_frictionloss[_dof(m, "body_z")] == 2.0
                           and m.dof_frictionloss[_dof(m, "wheel_z")] == 4.5 and m.npair == 0)),
    "contact": (dict(friction=onewheel_mj.params.FrictionConfig.from_level("contact", 3.0)),
                lambda m: (m.npair == 4 and m.body("body_bushing_left").mass[0]
                           == onewheel_mj.friction.BUSHING_MASS)),
    "travel": (dict(susp_travel=0.02),
               lambda m: (m.tendon_limited[_tendon(m, "suspension")] == 1
                          and list(m.tendon_range[_tendon(m, "suspension")]) == [-0.02, 0.02])),
}


@pytest.mark.parametrize("case", list(SPEC_MODEL_CASES))
def test_every_model_option_of_a_run_spec_is_compiled_into_the_task_s_physics(case, closing):
    """A task given ``spec=RunSpec(...)`` compiles its Physics from the spec's model: each
    option shows in the mjModel's own fields, and the default model does not show it."""
    fields, compiled = SPEC_MODEL_CASES[case]
    spec = onewheel_mj.RunSpec(model=onewheel_mj.ModelSettings(**fields))
    env = closing("random_5hz", time_limit=SHORT, spec=spec)
    assert compiled(env.physics.model)
    assert not compiled(closing("random_5hz", time_limit=SHORT).physics.model)
    assert env.physics.substeps == round(0.01 / env.physics.model.opt.timestep)


def test_the_cli_run_and_a_task_given_one_spec_give_the_same_bits(tmp_path, capsys):
    """One RunSpec with every model option off its default, run three ways: onewheel_mj.run,
    ``onewheel run --spec FILE --save`` and a task given it (``spec=``) with run_policy.
    The three series are equal bit for bit, and the task's episode is that spec again."""
    from onewheel_mj.cli import main
    from onewheel_mj.outputs import write_json
    from onewheel_mj.spec import ControllerSpec, RandomExcitation

    model = onewheel_mj.ModelSettings(
        friction=onewheel_mj.params.FrictionConfig.from_level("coulomb", 2.0),
        timestep=5e-4, integrator="implicitfast", solver={"solver": "cg", "iterations": 40},
        spring="native", susp_travel=0.03, callbacks="compiled")
    spec = onewheel_mj.RunSpec(rig=RigParams(body_mass=50.0), model=model,
                               excitation=RandomExcitation(5.0), controller=ControllerSpec("D"),
                               settle=0.5, duration=0.5, seed=4)
    ref = onewheel_mj.run(spec)
    path, saved = tmp_path / "spec.json", tmp_path / "run.npz"
    write_json(path, spec.to_dict())
    assert main(["run", "--spec", str(path), "--save", str(saved), "--quiet"]) == 0
    with np.load(saved) as cli:
        cli_series = {key: cli[key] for key in ref.series}
    # The task takes the spec's rig and model; its road, settle, length and seed are the
    # task's own (equal to the spec's here) and the controller is run_policy's.
    rig_and_model = dataclasses.replace(spec, controller=ControllerSpec())
    env = tasks.load("random_5hz", {"spec": rig_and_model, "seed": 4, "time_limit": 1.0,
                                    "settle": 0.5})
    try:
        task = tasks.run_policy(env, "D", settle=0.5)
    finally:
        env.close()
    assert task.spec == spec
    _assert_same_run(task, ref)
    for key, values in ref.series.items():
        np.testing.assert_array_equal(cli_series[key], values, err_msg=key)
    assert ref.saturated > 0 or np.ptp(ref.series["force"]) > 0  # a run that did something


def test_the_dead_time_must_be_whole_timesteps_of_the_task_s_rig():
    """0.4 ms divides the 10 ms control step (25 steps) but not the paper's 35 ms dead time
    (87.5 steps): refused, naming the dead time; with a 35.2 ms dead time (88 steps) it runs."""
    with pytest.raises(ParameterError, match=r"actuator.dead_time 0.035 s .* \(0.0004 s\)"):
        tasks.load("random_5hz", {"timestep": 4e-4})
    params = RigParams().replace(**{"actuator.dead_time": 0.0352})
    env = tasks.load("random_5hz", {"timestep": 4e-4, "params": params, "time_limit": SHORT})
    try:
        assert env.physics.substeps == 25
    finally:
        env.close()


def test_controller_policy_drives_the_task_like_run_policy(closing):
    env = closing("random_5hz", seed=3, time_limit=0.5)
    policy = tasks.ControllerPolicy(VelocityFeedback(), env)
    time_step, volts = env.reset(), []
    while not time_step.last():
        time_step = env.step(policy(time_step))
        volts.append(policy.voltage)
    assert policy.controller.applied_volts == volts
    result = tasks.run_policy(env, VelocityFeedback(), settle=0.0)
    np.testing.assert_array_equal(result.series["valve_voltage"], volts)


def test_run_policy_streams_every_recorded_sample(closing):
    env = closing("bump", seed=0, time_limit=0.3)
    seen = []
    result = tasks.run_policy(env, "A", on_record=lambda j, series: seen.append(
        (j, series["body_acc"][j])))
    assert [j for j, _ in seen] == list(range(30))
    np.testing.assert_array_equal([v for _, v in seen], result.series["body_acc"])
    signals = env.physics.signals()
    assert {"t", *SENSOR_KEYS, "susp_defl", "tyre_defl", "road", "force", "valve_voltage",
            "exciting_force", "cost"} <= set(signals)


# ---------------------------------------------------------------------------- excitations


def test_bump_and_sweep_excitations_follow_their_options(closing):
    env = closing("bump", random=3, start=None, time_limit=2.0, height=4e-3)
    env.reset()
    road = env.physics.excitation.road(np.arange(0, 2.0, 1e-3))
    assert road.max() == pytest.approx(4e-3, rel=1e-3)
    onset = np.argmax(road > 0) * 1e-3
    assert 0.5 <= onset <= 1.5 + 1e-3
    sweep = closing("sine_sweep", time_limit=1.0)
    sweep.reset()
    first = sweep.physics.excitation.force_samples.copy()
    sweep.reset()
    np.testing.assert_array_equal(first, sweep.physics.excitation.force_samples)  # deterministic
    assert np.abs(first).max() / sweep.physics.params.support_stiffness == pytest.approx(
        math.sqrt(2) * onewheel_mj.runner.DEFAULT_ROAD_RMS, rel=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("name", tasks.ALL_TASKS)
def test_full_length_episodes_at_default_settings(name):
    """Whole default episodes with the passive rig: finite, within (0, 1], no divergence."""
    env = tasks.load(name, task_kwargs={"random": 0})
    try:
        result = tasks.run_policy(env, "A")
    finally:
        env.close()
    assert result.diverged is None
    assert all(np.isfinite(v) for v in result.rms.values())


def test_dm_env_step_types_over_an_episode(closing):
    env = closing("sine_sweep", time_limit=0.05)
    types = [ts.step_type for ts in trajectory(env, lambda ts: np.zeros(1), num_episodes=1)]
    assert types == [dm_env.StepType.FIRST, *[dm_env.StepType.MID] * 4, dm_env.StepType.LAST]


@pytest.mark.parametrize("task_name,rebuildable", [("random_2p5hz", True), ("bump", False)])
def test_a_task_result_carries_the_spec_that_reruns_it_through_the_runner(task_name,
                                                                         rebuildable):
    """Bit-identical: the episode's spec, run by onewheel_mj.run, is the same simulation. A
    random road is written as the runner's random excitation; a bump as the object."""
    env = tasks.load(task_name, task_kwargs={"random": 4, "time_limit": 2.0, "settle": 0.5})
    try:
        result = tasks.run_policy(env, "D")
    finally:
        env.close()
    assert result.spec.rebuildable is rebuildable and result.spec.seed == env.task.episode_seed
    assert result.meta["task"] and result.meta["seed"] == env.task.episode_seed
    _assert_same_run(result, onewheel_mj.run(result.spec))
    if rebuildable:
        _assert_same_run(result, onewheel_mj.run(
            onewheel_mj.RunSpec.from_dict(result.spec.to_dict())))
