"""The rig's callbacks: compiled vs Python identity, isolation, installation, cross-checks.

Tolerances: "exact" where both sides perform the same IEEE-754 operations in the
same order (the compiled callbacks mirror python_impl expression by expression
and call the same mj_readCtrl), a stated bound otherwise.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from mujoco import batch as mj_batch

import onewheel_mj
from onewheel_mj import callbacks
from onewheel_mj.callbacks import compiled, python_impl
from onewheel_mj.experiments.verification import SPRING_STATES, RandomValve, spring_run
from onewheel_mj.model import RIG_MAGIC, TAG_WN, TAG_ZETA, build_model
from onewheel_mj.spec import ModelSettings

IMPLS = ("python", "compiled")


def _random_run(
    impl: str, duration: float = 3.0, scale: float = 6.0, **kwargs
) -> onewheel_mj.RunResult:
    return onewheel_mj.run(
        RandomValve(11, scale), duration=duration, settle=0.5, seed=5, callbacks_impl=impl,
        **kwargs,
    )


def _series_equal(a: dict, b: dict) -> list[str]:
    return [k for k in a if not np.array_equal(a[k], b[k], equal_nan=True)]


@pytest.fixture(autouse=True)
def _no_callbacks_leak():
    """Every test starts and ends with no passive/act_dyn callback installed."""
    mujoco.set_mjcb_passive(None)
    mujoco.set_mjcb_act_dyn(None)
    yield
    leaked = mujoco.get_mjcb_passive(), mujoco.get_mjcb_act_dyn()
    mujoco.set_mjcb_passive(None)
    mujoco.set_mjcb_act_dyn(None)
    assert leaked == (None, None), "a test left callbacks installed"


# --------------------------------------------------------------------------- layout


def test_struct_offsets_verified_against_live_binding():
    """Exact: every offset the C code reads matches the binding's pointers and values."""
    assert compiled.layout_problems() == []
    passive, act_dyn = compiled.callbacks()
    assert passive is not python_impl.passive and act_dyn is not python_impl.act_dyn


def test_layout_check_runs_while_python_callbacks_are_installed():
    """Exact: the probe models compile with callbacks suspended (MuJoCo would raise)."""
    compiled._problems_for.cache_clear()
    with callbacks.installed("python"):
        assert compiled.layout_problems() == []
        assert mujoco.get_mjcb_passive() is python_impl.passive


# --------------------------------------------------------------------------- identity


def test_compiled_run_equals_python_run_bit_for_bit():
    """Exact: a 3.5 s random-valve run gives identical series with either implementation."""
    py, cc = _random_run("python"), _random_run("compiled")
    assert cc.meta["callbacks"] == "compiled" and py.meta["callbacks"] == "python"
    assert np.nanmax(np.abs(py.series["force"])) > 100.0  # the valve saturates: act_dyn works
    assert _series_equal(py.series, cc.series) == []


def _step_record(model, impl: str, ctrl: np.ndarray) -> np.ndarray:
    d = mujoco.MjData(model)
    rows = []
    with callbacks.installed(impl):
        for u in ctrl:
            d.ctrl[:] = u
            mujoco.mj_step(model, d)
            rows.append(np.concatenate([d.qpos, d.qvel, d.act, d.act_dot, d.qfrc_passive]))
    return np.array(rows)


@pytest.mark.parametrize("friction", ["none", "coulomb"])
def test_compiled_state_equals_python_at_every_physics_step(friction):
    """Exact: qpos, qvel, act, act_dot, qfrc_passive after each of 3000 raw mj_step calls."""
    from onewheel_mj.params import FrictionConfig

    model = build_model(model=ModelSettings(friction=FrictionConfig.from_level(friction, 5.0)))
    rng = np.random.default_rng(2)
    ctrl = np.zeros((3000, model.nu))
    ctrl[:, model.actuator("cylinder").id] = np.repeat(rng.normal(0, 8, 150), 20)  # beyond +-10 V
    ctrl[:, model.actuator("vibrator").id] = rng.normal(0, 300, 3000)
    py, cc = _step_record(model, "python", ctrl), _step_record(model, "compiled", ctrl)
    assert np.abs(py[:, : model.nq]).max() > 1e-3
    np.testing.assert_array_equal(py, cc)


@pytest.mark.parametrize("zeta", [0.2, 0.5, 1.0, 1.8])
def test_act_dyn_single_call_equals_python_in_every_damping_regime(zeta):
    """Exact: act_dot from one call, under-, critically and over-damped branches of the filter
    (the exact-step form, used by the Euler-type integrators)."""
    model = build_model(model=ModelSettings(integrator="implicitfast"))
    model.numeric_data[model.numeric_adr[0] + TAG_ZETA] = zeta
    _, c_act_dyn = compiled.callbacks()
    cyl = model.actuator("cylinder").id
    rng = np.random.default_rng(int(zeta * 10))
    d = mujoco.MjData(model)
    for k in range(200):
        d.ctrl[cyl] = rng.normal(0, 12)
        mujoco.mj_step(model, d)  # fills the history buffer (no callbacks: act stays 0)
        d.act[:] = rng.normal(0, 3, model.na)
        python_impl.act_dyn(model, d, cyl)
        expected = d.act_dot.copy()
        d.act_dot[:] = np.nan
        assert c_act_dyn(model._address, d._address, cyl) == 0.0
        np.testing.assert_array_equal(d.act_dot, expected, err_msg=f"call {k}")


@pytest.mark.parametrize("impl", IMPLS)
def test_rk4_stages_of_a_step_all_read_the_delayed_voltage_of_the_step_start(impl):
    """Exact: at d.time = t, t + h/2 and t + h (RK4's stages) act_dyn reads the voltage
    pushed dead_time before t, although a new voltage was pushed every step."""
    model = build_model(model=ModelSettings(integrator="RK4"))
    cyl = model.actuator("cylinder").id
    act_dyn = (python_impl.act_dyn if impl == "python"
               else lambda m, d, i: compiled.callbacks()[1](m._address, d._address, i))
    d = mujoco.MjData(model)
    h, delay_steps = model.opt.timestep, round(0.035 / model.opt.timestep)
    pushed = []
    for k in range(200):
        d.ctrl[cyl] = 0.01 * (k + 1)  # a different voltage every step
        pushed.append(d.ctrl[cyl])
        mujoco.mj_step(model, d)  # no callbacks: act stays 0, so act_dot[0] = wn^2 v
    start, wn = d.time, model.numeric_data[model.numeric_adr[0] + TAG_WN]
    seen = []
    for fraction in (0.0, 0.5, 1.0):
        d.time = start + fraction * h
        act_dyn(model, d, cyl)
        seen.append(d.act_dot[model.actuator_actadr[cyl]])
    assert seen == [wn * wn * pushed[200 - delay_steps]] * 3


def test_passive_single_call_equals_python_across_the_kinks():
    """Exact: qfrc_passive after one call, deflections inside, at and outside +-a."""
    model = build_model()
    c_passive, _ = compiled.callbacks()
    d = mujoco.MjData(model)
    body, wheel = model.joint("body_z").qposadr[0], model.joint("wheel_z").qposadr[0]
    a = 1.4e-3
    rng = np.random.default_rng(4)
    for defl in (*rng.uniform(-4 * a, 4 * a, 300), a, -a, 0.0, np.nextafter(a, 1)):
        d.qpos[:] = rng.normal(0, 1e-3, model.nq)
        d.qpos[body] = d.qpos[wheel] + defl
        d.qfrc_passive[:] = rng.normal(0, 10, model.nv)
        start = d.qfrc_passive.copy()
        python_impl.passive(model, d)
        expected = d.qfrc_passive.copy()
        d.qfrc_passive[:] = start
        c_passive(model._address, d._address)
        np.testing.assert_array_equal(d.qfrc_passive, expected)


# --------------------------------------------------------------------------- isolation


def _trajectory(model, ctrl, impl: str | None) -> np.ndarray:
    d = mujoco.MjData(model)
    rows = []
    guard = callbacks.installed(impl) if impl else callbacks.suspended()
    with guard:
        for u in ctrl:
            d.ctrl[:] = u
            mujoco.mj_step(model, d)
            rows.append(np.concatenate([d.qpos, d.qvel, d.act, d.act_dot, d.qfrc_passive]))
    return np.array(rows)


@pytest.mark.parametrize("impl", IMPLS)
def test_dm_control_cartpole_steps_identically_with_rig_callbacks_installed(impl):
    """Exact: the suite's cartpole (no numerics) is untouched by our global callbacks."""
    suite = pytest.importorskip("dm_control.suite")
    model = suite.load("cartpole", "swingup").physics.model.ptr
    ctrl = np.random.default_rng(0).uniform(-1, 1, (500, model.nu))
    reference = _trajectory(model, ctrl, None)
    assert np.abs(reference[:, : model.nq]).max() > 0.1
    np.testing.assert_array_equal(_trajectory(model, ctrl, impl), reference)


FOREIGN_XML = """
<mujoco>
  <custom>
    {numerics}
  </custom>
  <worldbody>
    <body>
      <joint name="a" type="slide" axis="1 0 0" stiffness="50"/><geom size=".1" mass="1"/>
    </body>
    <body pos="1 0 0">
      <joint name="b" type="hinge" damping="0.1"/><geom size=".1" mass="1"/>
    </body>
  </worldbody>
  <actuator>
    <motor joint="a" gear="20"/>
    <motor joint="b" gear="5"/>
    <general joint="a" dyntype="user" gainprm="3" ctrlrange="-1 1"/>
    <general joint="b" dyntype="user" actdim="2" gainprm="2" ctrlrange="-1 1"/>
  </actuator>
</mujoco>"""
FOREIGN_NUMERICS = {
    "none": "",
    "foreign": '<numeric name="other" data="1 0 0 0 0 0 0 0 0 1"/>',
    # the magic in a second numeric (the guard reads only the first)
    "magic_second": f'<numeric name="other" data="7"/>'
    f'<numeric name="looks_like_rig" data="{RIG_MAGIC} 1 0 1 20000 0.0014 0 30 0.5 1"/>',
}


@pytest.mark.parametrize("impl", IMPLS)
@pytest.mark.parametrize("numerics", sorted(FOREIGN_NUMERICS))
def test_user_actuator_model_without_rig_tag_is_untouched(impl, numerics):
    """Exact: dyntype="user" actuators of an untagged model step as with no callback at all."""
    xml = FOREIGN_XML.replace("{numerics}", FOREIGN_NUMERICS[numerics])
    model = mujoco.MjModel.from_xml_string(xml)
    ctrl = np.random.default_rng(1).uniform(-2, 2, (400, model.nu))
    reference = _trajectory(model, ctrl, None)
    assert np.abs(reference[:, : model.nq]).max() > 0.1
    np.testing.assert_array_equal(_trajectory(model, ctrl, impl), reference)


# --------------------------------------------------------------------------- installation


def _foreign_passive(m, d):
    pass


def _foreign_act_dyn(m, d, i):
    return 0.0


@pytest.mark.parametrize("impl", IMPLS)
def test_installed_restores_previous_callbacks_even_on_exception(impl):
    """Exact (identity of objects): the foreign callbacks are back after an error in the block."""
    mujoco.set_mjcb_passive(_foreign_passive)
    mujoco.set_mjcb_act_dyn(_foreign_act_dyn)
    with pytest.raises(KeyError):
        with callbacks.installed(impl) as actual:
            assert actual == impl
            assert mujoco.get_mjcb_passive() is not _foreign_passive
            with callbacks.installed("python"):
                assert mujoco.get_mjcb_passive() is python_impl.passive
            assert mujoco.get_mjcb_passive() is not python_impl.passive or impl == "python"
            raise KeyError("boom")
    assert mujoco.get_mjcb_passive() is _foreign_passive
    assert mujoco.get_mjcb_act_dyn() is _foreign_act_dyn
    mujoco.set_mjcb_passive(None)
    mujoco.set_mjcb_act_dyn(None)


@pytest.mark.parametrize("impl", IMPLS)
def test_build_model_works_while_callbacks_are_installed(impl):
    """Exact: build_model suspends the callbacks around compile and reinstalls the same ones."""
    with callbacks.installed(impl):
        before = mujoco.get_mjcb_passive(), mujoco.get_mjcb_act_dyn()
        model = build_model()
        assert (mujoco.get_mjcb_passive(), mujoco.get_mjcb_act_dyn()) == before
        d = mujoco.MjData(model)
        mujoco.mj_step(model, d)


def test_python_callbacks_make_plain_compile_raise():
    """MuJoCo 4.0 (docs/model.md §16): compiling with a Python mjcb_passive installed raises."""
    with callbacks.installed("python"), pytest.raises(Exception, match="Python exception"):
        mujoco.MjModel.from_xml_string(FOREIGN_XML.replace("{numerics}", ""))


# --------------------------------------------------------------------------- native spring


def test_callback_spring_matches_native_tendon_dead_band():
    """1e-9 m: callback k1' vs MuJoCo's tendon dead band (-a, a), a run crossing the kinks often.

    The two add the same force in a different order of floating-point sums, so the states
    differ by rounding only (docs/results/verification.json holds the reading). A 1 V random
    valve keeps the deflection around +-a (about half the time outside).
    """
    cb, native = spring_run("callback"), spring_run("native")
    defl = cb.series["susp_defl"]
    a = 1.4e-3
    crossings = np.count_nonzero(np.diff(np.sign(np.abs(defl) - a)))  # seen at 10 ms samples
    assert crossings > 80, crossings
    assert 0.2 < np.mean(np.abs(defl) > a) < 0.8
    for key in SPRING_STATES:
        assert np.max(np.abs(cb.series[key] - native.series[key])) < 1e-9, key


# --------------------------------------------------------------------------- batch


def _batch_controls(model, nstep: int, nsim: int) -> np.ndarray:
    rng = np.random.default_rng(8)
    ctrl = np.zeros((nstep, nsim, model.nu))
    ctrl[..., model.actuator("cylinder").id] = rng.normal(0, 6, (nstep, nsim))
    ctrl[..., model.actuator("vibrator").id] = rng.normal(0, 400, (nstep, nsim))
    return ctrl


def test_batch_with_compiled_callbacks_matches_single_data_loop():
    """Exact: mujoco.batch.Batch (2 threads) on 4 rigs equals one MjData loop per rig."""
    model = build_model()
    nsim, nstep = 4, 600
    ctrl = _batch_controls(model, nstep, nsim)
    with callbacks.installed("compiled") as actual:
        assert actual == "compiled"
        b = mj_batch.Batch(model, nsim, nthread=2)
        b_ctrl, b_qpos, b_act = b.bind("ctrl"), b.bind("qpos"), b.bind("act")
        got = []
        for u in ctrl:
            b_ctrl[:] = u
            b.step()
            got.append(np.concatenate([b_qpos, b_act], axis=1))
        expected = []
        for i in range(nsim):
            d = mujoco.MjData(model)
            rows = []
            for u in ctrl[:, i]:
                d.ctrl[:] = u
                mujoco.mj_step(model, d)
                rows.append(np.concatenate([d.qpos, d.act]))
            expected.append(rows)
    got, expected = np.array(got), np.array(expected).transpose(1, 0, 2)
    assert np.abs(expected[..., model.nq :]).max() > 1.0  # the valve filter was driven
    np.testing.assert_array_equal(got, expected)


def test_batch_raises_with_python_callbacks_installed():
    """Documents MuJoCo 4.0: a Batch accepts only C callbacks (ValueError otherwise)."""
    model = build_model()
    with callbacks.installed("python"):
        b = mj_batch.Batch(model, 2, nthread=1)
        with pytest.raises(ValueError, match="Python function"):
            b.step()


# --------------------------------------------------------------------------- fallback


@pytest.mark.parametrize(
    "table, field, offset",
    [
        ("MODEL_OFFSETS", "numeric_data", 8),
        ("MODEL_OFFSETS", "nnumeric", 4),
        ("MODEL_OFFSETS", "opt.timestep", 8),
        ("DATA_OFFSETS", "time", -8),
        ("DATA_OFFSETS", "act_dot", 8),
    ],
)
def test_layout_mismatch_falls_back_to_python_with_warning(monkeypatch, table, field, offset):
    """Exact: a shifted offset is detected, named in a warning, and the Python pair returned."""
    offsets = getattr(compiled, table)
    expected, kind = offsets[field]
    monkeypatch.setitem(offsets, field, (expected + offset, kind))
    with pytest.warns(RuntimeWarning, match=field.replace(".", r"\.")):
        passive, act_dyn = compiled.callbacks()
    assert (passive, act_dyn) == (python_impl.passive, python_impl.act_dyn)
    with pytest.warns(RuntimeWarning), callbacks.installed("compiled") as actual:
        assert actual == "python"
        assert mujoco.get_mjcb_passive() is python_impl.passive
    with pytest.raises(RuntimeError, match="unavailable"):
        compiled.cfuncs()


def test_self_test_failure_falls_back_to_python_with_warning(monkeypatch):
    """Exact: compiled code disagreeing with python_impl after compile is never handed out."""
    monkeypatch.setattr(compiled, "_self_test", lambda p, a: ["self-test: injected mismatch"])
    compiled._compiled_for.cache_clear()
    try:
        with pytest.warns(RuntimeWarning, match="injected mismatch"):
            passive, act_dyn = compiled.callbacks()
        assert (passive, act_dyn) == (python_impl.passive, python_impl.act_dyn)
    finally:
        compiled._compiled_for.cache_clear()


def test_compiled_available_again_once_layout_matches():
    """Exact: the fallback is per offset table, not sticky (no warning with the true offsets)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        passive, _ = compiled.callbacks()
    assert passive is not python_impl.passive
    assert math.isfinite(compiled.cfuncs()[0].address)


def test_an_environment_opened_inside_a_with_block_keeps_its_callbacks_after_the_block():
    """Exact: one installation stack serves both, so leaving the block removes nothing
    the environment still holds, and closing it restores the state before the block."""
    from onewheel_mj.tasks import load

    before = (mujoco.get_mjcb_passive(), mujoco.get_mjcb_act_dyn())
    with callbacks.installed("python"):
        env = load("bump", task_kwargs={"time_limit": 2.0, "callbacks_impl": "python"})
    assert mujoco.get_mjcb_act_dyn() is python_impl.act_dyn  # still held by the env
    env.close()
    assert (mujoco.get_mjcb_passive(), mujoco.get_mjcb_act_dyn()) == before


def test_stepping_the_rig_without_its_callbacks_raises_instead_of_losing_the_valve():
    from onewheel_mj.backends.mujoco_rig import MujocoRig
    from onewheel_mj.excitation import zero_force

    rig = MujocoRig(zero_force(1.0, 1e5))
    with pytest.raises(RuntimeError, match="callbacks are not installed"):
        rig.advance(1.0)


def test_callbacks_replaced_by_other_code_are_detected_and_reinstalled_on_join():
    """Identity of the installed objects: joining a frame puts its callbacks back, and a
    rig stepped while foreign callbacks sit in the slots raises instead of losing its valve."""
    from onewheel_mj.backends.mujoco_rig import MujocoRig
    from onewheel_mj.excitation import zero_force

    rig = MujocoRig(zero_force(1.0, 1e5))
    with callbacks.installed("python"):
        mujoco.set_mjcb_act_dyn(_foreign_act_dyn)  # someone else's code
        with pytest.raises(RuntimeError, match="replaced by other code"):
            rig.advance(1.0)
        with callbacks.installed("python"):  # joining the frame reinstalls its pair
            assert mujoco.get_mjcb_act_dyn() is python_impl.act_dyn
            rig.advance(1.0)


def test_building_a_model_with_compiled_callbacks_installed_leaves_them_in_place():
    """Exact (identity): C callbacks do not stop a compile, so they stay in their slots. numba
    is a dependency, so here the compiled pair must not have fallen back to Python (the
    fallback itself is tested with a forced layout mismatch above)."""
    with callbacks.installed("compiled") as actual:
        assert actual == "compiled", "the compiled callbacks fell back to Python on this machine"
        pair = (mujoco.get_mjcb_passive(), mujoco.get_mjcb_act_dyn())
        build_model()
        assert (mujoco.get_mjcb_passive(), mujoco.get_mjcb_act_dyn()) == pair


def test_compiled_callbacks_cache_in_the_user_cache_not_in_the_package():
    """A cache written beside an installed package outlives `pip uninstall` and turns
    onewheel_mj into a namespace package that hides the next install (issue: the README's
    two commands broke the CLI)."""
    from pathlib import Path

    from onewheel_mj.callbacks import compiled

    compiled.callbacks()
    package_cache = Path(compiled.__file__).parent / "__pycache__"
    assert not list(package_cache.glob("compiled.*.nb*"))
    user_cache = Path(compiled.cache_dir())
    for callback in ("passive", "act_dyn"):
        assert list(user_cache.glob(f"*/compiled._make_{callback}.*.{callback}-*.nbi"))



def _valve_episode(rig, seed: int) -> np.ndarray:
    """wheel_acc over 60 control steps of seeded random valve voltages from rest."""
    rng = np.random.default_rng(seed)
    rig.reset()
    out = []
    for _ in range(60):
        rig.set_valve_voltage(rng.uniform(-8.0, 8.0))
        rig.step()
        out.append(rig.sensor("wheel_acc"))
    return np.array(out)


def test_python_callbacks_in_two_threads_equal_sequential_stepping():
    """Two rigs with the Python callbacks stepped at once in two threads (MuJoCo releases
    the GIL while stepping, so their callbacks interleave) give the sequential trajectories
    bit for bit: the callbacks keep no state of their own between calls."""
    import threading

    from onewheel_mj.backends.mujoco_rig import MujocoRig
    from onewheel_mj.excitation import random_road

    seeds = (1, 2)
    with callbacks.installed("python"):
        rigs = [MujocoRig(random_road(1.0, 5.0, 1.43e-3, s, 1e5)) for s in seeds]
        sequential = [_valve_episode(rig, s) for rig, s in zip(rigs, seeds, strict=True)]
        for _ in range(5):
            threaded: dict[int, np.ndarray] = {}
            barrier = threading.Barrier(len(rigs))

            def work(i: int, barrier=barrier, threaded=threaded) -> None:
                barrier.wait()
                threaded[i] = _valve_episode(rigs[i], seeds[i])

            threads = [threading.Thread(target=work, args=(i,)) for i in range(len(rigs))]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            for i in range(len(rigs)):
                assert np.array_equal(threaded[i], sequential[i]), f"rig {i}"


def _env_episode(env, seed: int) -> np.ndarray:
    """qpos, act and the observations after every step of a short episode of seeded random
    valve voltages."""
    rng = np.random.default_rng(seed)
    time_step = env.reset()
    rows = []
    while not time_step.last():
        time_step = env.step([rng.uniform(-8.0, 8.0)])
        d = env.physics.data
        rows.append(np.concatenate([d.qpos, d.act, *map(np.ravel, time_step.observation.values())]))
    return np.array(rows)


def test_python_callback_environments_in_two_threads_equal_sequential_stepping():
    """Two dm-control environments with the Python callbacks, stepped at once in two threads,
    give the sequential trajectories bit for bit, over 100 short episodes (issue 13: act_dyn
    read the delayed valve voltage through a view of a freed temporary buffer, which another
    thread's allocations overwrote; 68 of 80 200-step episodes differed, and this test fails
    on that code). A failure rate of 5% per episode would go unseen with probability
    0.95^100 = 0.6%."""
    import threading

    from onewheel_mj.tasks import load

    seeds = (1, 2)
    envs = [load("random_5hz", task_kwargs={"seed": s, "callbacks_impl": "python",
                                            "time_limit": 0.25, "settle": 0.0})
            for s in seeds]
    try:
        sequential = [_env_episode(env, s) for env, s in zip(envs, seeds, strict=True)]
        assert np.abs(sequential[0][:, 3:5]).max() > 1.0  # the valve filter was driven
        differing = 0
        for _ in range(50):
            threaded: dict[int, np.ndarray] = {}
            barrier = threading.Barrier(len(envs))

            def work(i: int, barrier=barrier, threaded=threaded) -> None:
                barrier.wait()
                threaded[i] = _env_episode(envs[i], seeds[i])

            threads = [threading.Thread(target=work, args=(i,)) for i in range(len(envs))]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            differing += sum(not np.array_equal(threaded[i], sequential[i])
                             for i in range(len(envs)))
        assert differing == 0, f"{differing} of 100 threaded episodes differ from sequential"
    finally:
        for env in envs:
            env.close()


def test_mj_readctrl_returns_a_view_of_its_result_buffer():
    """Documents MuJoCo 4.0.1: the array mj_readCtrl returns shares the memory of ``result``
    without keeping it alive, so the caller must hold ``result`` while reading it (why
    python_impl.act_dyn keeps a named buffer)."""
    model = build_model()
    data = mujoco.MjData(model)
    result = np.zeros(1)
    out = mujoco.mj_readCtrl(model, data, model.actuator("cylinder").id, data.time, result, 0)
    assert out.base is None and not out.flags.owndata
    assert out.ctypes.data == result.ctypes.data
