"""The loop's unknown families of docs/model.md §6.1, §7.1 and §9.7 (the control period, the
measurement chain, the vibrator's own dynamics) and the s scale of §9.6, each against an
independent reference: the same rig driven by the held commands by hand, scipy.signal's
lfilter and lsim, the closed-form step response of a second-order lag, the shifted signal,
and MuJoCo against the ODE.

Each test states its tolerance and why it is fair in its docstring."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

import onewheel_mj
from onewheel_mj.excitation import Excitation
from onewheel_mj.experiments.fit.ranges import parse_unknown
from onewheel_mj.measurement import SensorChain, chain_on, filter_coefficients
from onewheel_mj.params import SAMPLE_PERIOD, ParameterError, RigParams
from onewheel_mj.spec import CONTROL_DT, RunSpec
from onewheel_mj.vibrator import foh_lag, through_vibrator

RUN = dict(seed=0, settle=1.0, duration=4.0)
MJ_STEP = dict(timestep=1e-3)  # the MuJoCo step the agreement tolerances were measured at


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b**2)))


# ---------------------------------------------------------------- off by default, fields


def test_every_loop_family_is_off_by_default():
    """Exact: the command changes every 10 ms, no vibrator lag, no chain."""
    rig = RigParams()
    assert SAMPLE_PERIOD == CONTROL_DT and rig.control_samples == 1
    assert rig.vibrator_freq == 0.0 and rig.sensor_cutoff == 0.0 and rig.sensor_delay == 0
    assert not chain_on(rig)
    exc = Excitation(np.arange(5.0), 1e-3, 1e5)
    assert through_vibrator(exc, rig) is exc


@pytest.mark.parametrize("field, value", [
    ("control_period", 0.015), ("control_period", 0.0), ("control_period", 2.0),
    ("vibrator_freq", -1.0), ("vibrator_damping", 0.0), ("sensor_cutoff", 50.0),
    ("sensor_cutoff", float("nan")), ("sensor_order", 3), ("sensor_delay", -1),
    ("sensor_delay", 1.5)])
def test_a_bad_loop_family_value_is_one_error_naming_it(field, value):
    with pytest.raises(ParameterError, match=f"RigParams.{field}"):
        RigParams(**{field: value})


def test_every_loop_family_is_a_spec_field_and_an_unknown():
    """Reachable by their bare names (spec, file, fit --unknowns, per table); the control
    period moves on the 10 ms grid, the delay is an integer."""
    spec = RunSpec().replace(control_period=0.03, vibrator_freq=20.0, sensor_cutoff=15.0,
                             sensor_delay=2)
    assert RunSpec.from_dict(spec.to_dict()) == spec
    period = parse_unknown("control_period=10..50ms", spec)
    assert period.path == "rig.control_period" and period.step == pytest.approx(0.01)
    assert {period.value(u) for u in np.linspace(0, 1, 41)} == {0.01, 0.02, 0.03, 0.04, 0.05}
    delay = parse_unknown("sensor_delay=0..3", spec)
    assert delay.integer and delay.value(0.4) == 1
    assert parse_unknown("vibrator_freq@3=5..40", spec).table == "3"


def test_the_s_scale_is_declared_by_the_controller_options():
    """s_max, alpha, beta and gamma are options of B, C and D, so fit declares them as
    controller.NAME; a unit reading of alpha, beta or gamma (e.g. z1 in mm: gamma x 1000) is
    a list of choices (docs/model.md §9.6)."""
    spec = RunSpec().replace(**{"controller.name": "B"})
    for text in ("controller.s_max=1..5", "controller.alpha=0.5..2",
                 "controller.beta=10..60", "controller.gamma=-200,-200000"):
        unknown = parse_unknown(text, spec)
        value = unknown.value(1.0)
        changed = spec.replace(**{unknown.path: value})
        assert changed.controller.options_dict[unknown.path.split(".", 1)[1]] == value


# ---------------------------------------------------------------- the control period


class _Ramp:
    """Commands k * 0.1 V at sample k (a plug-in controller), remembering what it was told."""

    name = "ramp"

    def reset(self) -> None:
        self.k, self.told = 0, []

    def step(self, reading) -> float:
        self.k += 1
        return (self.k - 1) * 0.1

    def applied(self, voltage: float) -> None:
        self.told.append(voltage)


class _Sequence:
    """Commands a given sequence (the hand-held reference)."""

    name = "sequence"

    def __init__(self, values) -> None:
        self.values = list(values)

    def reset(self) -> None:
        self.k = 0

    def step(self, reading) -> float:
        self.k += 1
        return self.values[self.k - 1]


@pytest.mark.parametrize("backend", ["ode", "mujoco"])
def test_the_control_period_holds_every_kth_command(backend):
    """30 ms: the voltage is the command of samples 0, 3, 6, ... held for three samples, the
    controller is told that voltage; the run is bit for bit the run of a controller that
    commands the held sequence itself at 10 ms."""
    rig = RigParams(control_period=0.03)
    ramp = _Ramp()
    held = onewheel_mj.run(ramp, backend=backend, params=rig, settle=0.0, duration=0.6)
    k = np.arange(60)
    expected = np.minimum((k - k % 3) * 0.1, 10.0)
    np.testing.assert_allclose(held.series["valve_voltage"], expected, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(ramp.told, held.series["valve_voltage"])
    by_hand = onewheel_mj.run(_Sequence(held.series["valve_voltage"]), backend=backend,
                              settle=0.0, duration=0.6)
    for name in ("force", "body_disp", "body_acc"):
        np.testing.assert_array_equal(held.series[name], by_hand.series[name], err_msg=name)


def test_the_control_period_agrees_mujoco_with_the_ode_on_the_batch_and_alone():
    """Method D at 30 ms: MuJoCo (batched) within 1e-4 of the ODE's RMS z1 and force (measured
    1.5e-5 and 7e-6), and the batch the one-rig loop (Python callbacks) bit for bit."""
    rig = RigParams(control_period=0.03)
    ode = onewheel_mj.run(method="D", backend="ode", params=rig, **RUN)
    mj = onewheel_mj.run(method="D", backend="mujoco", params=rig, **RUN, **MJ_STEP)
    alone = onewheel_mj.run(method="D", backend="mujoco", params=rig, callbacks_impl="python",
                            **RUN, **MJ_STEP)
    assert ode.diverged is None and mj.diverged is None
    assert _relative(mj.series["body_disp"], ode.series["body_disp"]) < 1e-4
    assert _relative(mj.series["force"], ode.series["force"]) < 1e-4
    for name, values in mj.series.items():
        np.testing.assert_array_equal(alone.series[name], values, err_msg=name)
    default = onewheel_mj.run(method="D", backend="ode", **RUN)
    assert _relative(ode.series["force"], default.series["force"]) > 1e-2


# ---------------------------------------------------------------- the measurement chain


@pytest.mark.parametrize("cutoff, order, delay", [(15.0, 2, 0), (8.0, 1, 3), (0.0, 2, 2),
                                                  (30.0, 2, 1)])
def test_the_sensor_chain_is_lfilter_then_the_shifted_signal(cutoff, order, delay):
    """Seven random channels through the chain against scipy.signal.lfilter (from rest) then
    shifted by the delay with zeros in front; 1e-13 of the signal's scale (the same
    recursion, its sums in another order)."""
    rng = np.random.default_rng(3)
    x = rng.standard_normal((400, 7))
    chain = SensorChain(RigParams(sensor_cutoff=cutoff, sensor_order=order,
                                  sensor_delay=delay))
    got = np.array([chain.step(row) for row in x])
    y = x if cutoff == 0.0 else signal.lfilter(*filter_coefficients(cutoff, order), x, axis=0)
    expected = np.vstack([np.zeros((delay, 7)), y[:x.shape[0] - delay]])
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-13)
    batch = SensorChain(RigParams(sensor_cutoff=cutoff, sensor_order=order,
                                  sensor_delay=delay))
    both = np.array([batch.step(np.stack([row, row], axis=1)) for row in x])
    np.testing.assert_array_equal(both[:, :, 0], got)  # a batch column is the one rig


@pytest.mark.parametrize("order", [1, 2])
def test_the_anti_alias_filter_is_a_butterworth_at_its_cutoff(order):
    """The digital filter's gain: 1 at DC, 1/sqrt(2) at the cutoff (the bilinear transform
    with the cutoff prewarped keeps the analog Butterworth's -3 dB point), below it beyond;
    1e-12 (freqz of a 2nd-order polynomial)."""
    b, a = filter_coefficients(12.0, order)
    freqs, response = signal.freqz(b, a, worN=[0.0, 12.0, 30.0], fs=1.0 / SAMPLE_PERIOD)
    gain = np.abs(response)
    assert gain[0] == pytest.approx(1.0, abs=1e-12)
    assert gain[1] == pytest.approx(1.0 / math.sqrt(2.0), abs=1e-12)
    assert gain[2] < gain[1]


@pytest.mark.parametrize("backend", ["ode", "mujoco"])
def test_the_passive_rig_s_record_is_its_sensors_through_the_chain(backend):
    """Method A commands nothing, so the physics does not see the chain: the record with the
    chain on is the record without it through lfilter and the shift; 1e-12 of each series'
    scale. The truth (road, force) does not pass the chain."""
    rig = RigParams(sensor_cutoff=10.0, sensor_delay=2)
    plain = onewheel_mj.run(method="A", backend=backend, settle=0.0, duration=2.0)
    chained = onewheel_mj.run(method="A", backend=backend, params=rig, settle=0.0,
                              duration=2.0)
    b, a = filter_coefficients(10.0, 2)
    for name in ("body_acc", "body_vel", "body_disp", "wheel_disp", "wheel_acc"):
        y = signal.lfilter(b, a, plain.series[name])
        expected = np.concatenate([np.zeros(2), y[:-2]])
        scale = np.max(np.abs(plain.series[name]))
        np.testing.assert_allclose(chained.series[name], expected, rtol=0, atol=1e-12 * scale,
                                   err_msg=name)
    np.testing.assert_array_equal(chained.series["road"], plain.series["road"])


def test_the_sensor_chain_agrees_mujoco_with_the_ode_in_closed_loop():
    """Method D, 15 Hz 2nd order and one sample's delay: MuJoCo (batched) within 1e-4 of the
    ODE's RMS z1 and force (measured 1e-5), the batch the one-rig loop bit for bit."""
    rig = RigParams(sensor_cutoff=15.0, sensor_delay=1)
    ode = onewheel_mj.run(method="D", backend="ode", params=rig, **RUN)
    mj = onewheel_mj.run(method="D", backend="mujoco", params=rig, **RUN, **MJ_STEP)
    alone = onewheel_mj.run(method="D", backend="mujoco", params=rig, callbacks_impl="python",
                            **RUN, **MJ_STEP)
    assert ode.diverged is None and mj.diverged is None
    assert _relative(mj.series["body_disp"], ode.series["body_disp"]) < 1e-4
    assert _relative(mj.series["force"], ode.series["force"]) < 1e-4
    for name, values in mj.series.items():
        np.testing.assert_array_equal(alone.series[name], values, err_msg=name)


# ---------------------------------------------------------------- the vibrator's dynamics


def test_the_vibrator_lag_is_scipy_s_lsim_of_the_piecewise_linear_force():
    """A random force on the 1 ms grid through a 25 Hz, zeta 0.3 lag against
    scipy.signal.lsim (which integrates a linearly interpolated input exactly) from the
    steady state at fe(0); 1e-9 of the force's scale (two discretisations in double)."""
    rng = np.random.default_rng(7)
    fe = 100.0 * np.cumsum(rng.standard_normal(3000)) / 30.0 + 40.0
    exc = Excitation(fe, 1e-3, 1e5)
    rig = RigParams(vibrator_freq=25.0, vibrator_damping=0.3)
    table = through_vibrator(exc, rig).force_samples
    wn = 2 * math.pi * 25.0
    lag = signal.lti([wn * wn], [1.0, 2 * 0.3 * wn, wn * wn])
    t = np.arange(fe.size) * 1e-3
    ss = lag.to_ss()
    x0 = np.linalg.solve(ss.A, -ss.B[:, 0] * fe[0])  # the steady state at fe(0)
    _, reference, _ = signal.lsim(ss, fe, t, X0=x0, interp=True)
    np.testing.assert_allclose(table, reference, rtol=0, atol=1e-9 * np.max(np.abs(fe)))


def test_the_vibrator_lag_s_response_to_a_ramp_is_the_closed_form():
    """fe from rest: 0 at t = 0, 1 N from the first grid point on (a ramp over the first
    1 ms, then held). At the grid points the lag's output is (r(t) - r(t - h)) / h with r the
    closed-form ramp response of wn^2 / (s^2 + 2 zeta wn s + wn^2),
    r(t) = t - 2 zeta / wn + exp(-zeta wn t) (2 zeta / wn cos wd t + (2 zeta^2 - 1) / wd
    sin wd t) (r = 0 for t <= 0); 1e-12 N."""
    freq, zeta, h = 15.0, 0.4, 1e-3
    b, a = foh_lag(freq, zeta, h)
    fe = np.ones(400)
    fe[0] = 0.0
    y = signal.lfilter(b, a, fe)
    wn = 2 * math.pi * freq
    wd = wn * math.sqrt(1 - zeta**2)

    def ramp(t):
        t = np.clip(t, 0.0, None)
        return t - 2 * zeta / wn + np.exp(-zeta * wn * t) * (
            2 * zeta / wn * np.cos(wd * t) + (2 * zeta**2 - 1) / wd * np.sin(wd * t))

    t = np.arange(400) * h
    np.testing.assert_allclose(y, (ramp(t) - ramp(t - h)) / h, rtol=0, atol=1e-12)


def test_the_vibrator_lag_agrees_mujoco_with_the_ode_and_changes_the_road():
    """Method D, 20 Hz zeta 0.3: MuJoCo within 1e-4 of the ODE's RMS z1 and force (measured
    7e-6 and 4e-6); the recorded road is the lagged force / K (it differs from fe / K)."""
    rig = RigParams(vibrator_freq=20.0, vibrator_damping=0.3)
    ode = onewheel_mj.run(method="D", backend="ode", params=rig, **RUN)
    mj = onewheel_mj.run(method="D", backend="mujoco", params=rig, **RUN, **MJ_STEP)
    assert ode.diverged is None and mj.diverged is None
    assert _relative(mj.series["body_disp"], ode.series["body_disp"]) < 1e-4
    assert _relative(mj.series["force"], ode.series["force"]) < 1e-4
    plain = onewheel_mj.run(method="D", backend="ode", **RUN)
    assert _relative(ode.series["road"], plain.series["road"]) > 1e-2


def test_the_excitation_and_the_lag_apply_per_table():
    """Per-table excitation needs nothing new: fit's unknowns NAME@3 set the spectrum's
    shape and order and the vibrator's lag of Table 3's runs only (exact values)."""
    from onewheel_mj.experiments.fit import objective
    from onewheel_mj.experiments.fit.targets import paper_targets

    targets, base = paper_targets(), RunSpec()
    unknowns = [parse_unknown(text, base) for text in
                ("shape@3=ideal,butterworth", "order@3=1,2,4", "vibrator_freq@3=5..40")]
    params = {"shape@3": "butterworth", "order@3": 2, "vibrator_freq@3": 20.0}
    table2 = objective.table_spec(base, targets["2"], "B", params, unknowns)
    table3 = objective.table_spec(base, targets["3"], "B", params, unknowns)
    assert (table3.excitation.shape, table3.excitation.order) == ("butterworth", 2)
    assert table3.rig.vibrator_freq == 20.0
    assert (table2.excitation.shape, table2.rig.vibrator_freq) == ("ideal", 0.0)


def test_a_vibrator_too_fast_for_the_grid_is_one_error_naming_it():
    with pytest.raises(ParameterError, match="vibrator_freq"):
        onewheel_mj.run(method="A", backend="ode", params=RigParams(vibrator_freq=150.0),
                        settle=0.0, duration=1.0)


def test_the_dm_control_task_refuses_the_loop_families():
    """The task's agent replaces the runner's loop: one error naming the field."""
    pytest.importorskip("dm_control")
    from tasks.onewheel import load

    with pytest.raises(ParameterError, match="RigParams.sensor_delay"):
        load("random_5hz", {"params": RigParams(sensor_delay=1)})
