"""The unknown families of docs/model.md §5.1-§5.4 and §9.6, each against an independent
reference: closed-form describing functions (dead band, asymmetric gain, backlash), a
hand-integrated step, the polytropic chamber, the MuJoCo rig against the ODE, and the
defaults leaving the paper's model as it was.

Each test states its tolerance and why it is fair in its docstring."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

import onewheel_mj
from onewheel_mj import runner
from onewheel_mj.callbacks import python_impl
from onewheel_mj.controllers import kernels
from onewheel_mj.controllers.fuzzy import PAPER_RULES, FuzzyParams, FuzzyReasoner, FuzzyRule
from onewheel_mj.excitation import zero_force
from onewheel_mj.experiments.fit.ranges import parse_unknown
from onewheel_mj.model import build_model
from onewheel_mj.params import ActuatorParams, ParameterError, RigParams
from onewheel_mj.spec import RunSpec

PERIOD_SAMPLES = 1 << 14  # samples of one period of a sine for the describing functions


def _fundamental(values: np.ndarray) -> tuple[float, float]:
    """(mean, amplitude of the sin component) of one period sampled uniformly."""
    n = values.size
    phase = 2 * np.pi * (np.arange(n) + 0.5) / n  # the midpoints _sine samples
    return float(values.mean()), float(2.0 / n * np.sum(values * np.sin(phase)))


def _sine(amplitude: float) -> np.ndarray:
    return amplitude * np.sin(2 * np.pi * (np.arange(PERIOD_SAMPLES) + 0.5) / PERIOD_SAMPLES)


# ---------------------------------------------------------------- off by default


def test_every_family_is_off_by_default():
    """Exact: the defaults are the paper's linear valve, no air, and the rules as given."""
    act = ActuatorParams()
    assert (act.dead_band, act.negative_gain, act.force_rate_limit) == (0.0, 1.0, 0.0)
    assert (act.air_stiffness, act.air_damping, act.air_pressure_force) == (0.0, 0.0, 0.0)
    assert math.isinf(act.drive_limit) and act.air_per_volt == 0.0
    assert FuzzyReasoner(FuzzyParams()).rules is PAPER_RULES
    assert all(act.valve_voltage(v) == v for v in (-10.0, -0.3, 0.0, 0.2, 7.5))
    assert act.backlash == 0.0
    assert all(act.backlash_output(h, v) == v for h in (-2.0, 0.0, 3.0) for v in (-1.0, 0.5))


@pytest.mark.parametrize("field, value", [
    ("dead_band", -0.1), ("negative_gain", 0.0), ("force_rate_limit", float("nan")),
    ("air_stiffness", -1.0), ("air_damping", float("inf")), ("air_pressure_force", -5.0),
    ("backlash", -0.1)])
def test_a_bad_actuator_family_value_is_one_error_naming_it(field, value):
    """The message names the field (the CLI prints it as its one-line error)."""
    with pytest.raises(ParameterError, match=f"ActuatorParams.{field}"):
        ActuatorParams(**{field: value})


@pytest.mark.parametrize("field, value", [
    ("output_gain", float("nan")), ("consequents", "linear"), ("membership_width", 0.0)])
def test_a_bad_fuzzy_family_value_is_one_error_naming_it(field, value):
    with pytest.raises(ParameterError, match=f"FuzzyParams.{field}"):
        FuzzyParams(**{field: value})


def test_every_family_is_a_spec_field_and_an_unknown():
    """Reachable as --set / --option / fit --unknowns / sweep --param paths (exact values)."""
    spec = RunSpec().replace(**{"rig.actuator.dead_band": 0.25, "actuator.air_stiffness": 3e3,
                                "controller.name": "B", "controller.output_gain": 2.0,
                                "controller.consequents": "constant"})
    assert spec.rig.actuator.dead_band == 0.25 and spec.rig.actuator.air_stiffness == 3e3
    rebuilt = RunSpec.from_dict(spec.to_dict())
    assert rebuilt == spec
    for text in ("actuator.force_rate_limit=100..1000", "controller.membership_width=0.5..2",
                 "controller.consequents=abs,constant"):
        assert parse_unknown(text, spec).path


# ---------------------------------------------------------------- the valve's static map


@pytest.mark.parametrize("ratio", [0.1, 0.5, 0.9])
def test_the_dead_band_s_describing_function_is_the_closed_form(ratio):
    """Fundamental of a sine of amplitude A through a dead band of half-width delta against
    N(A) = 1 - (2/pi)(asin(r) + r sqrt(1 - r^2)), r = delta/A; 1e-7: the midpoint rule over
    2^14 samples of a function with two kinks per half period."""
    band, amplitude = 0.3, 0.3 / ratio
    act = ActuatorParams(dead_band=band)
    tag = _tag(act)
    for through in (act.valve_voltage, lambda v: python_impl.valve_input(tag, v, 0.0)):
        out = np.array([through(v) for v in _sine(amplitude)])
        mean, fundamental = _fundamental(out)
        closed = 1 - 2 / np.pi * (math.asin(ratio) + ratio * math.sqrt(1 - ratio**2))
        assert abs(mean) < 1e-12
        assert fundamental / amplitude == pytest.approx(closed, abs=1e-7)


def test_the_negative_gain_s_describing_function_is_the_closed_form():
    """Gain 1 above zero and g below: fundamental (1 + g)/2 A and a mean (1 - g) A / pi;
    1e-8, the midpoint rule's h^2 / 24 error ((2 pi / 2^14)^2 / 24 = 6e-9) on |sin|."""
    g, amplitude = 0.4, 2.0
    act = ActuatorParams(negative_gain=g)
    tag = _tag(act)
    for through in (act.valve_voltage, lambda v: python_impl.valve_input(tag, v, 0.0)):
        mean, fundamental = _fundamental(np.array([through(v) for v in _sine(amplitude)]))
        assert fundamental == pytest.approx((1 + g) / 2 * amplitude, abs=1e-9)
        assert mean == pytest.approx((1 - g) * amplitude / np.pi, abs=1e-8)


@pytest.mark.parametrize("ratio", [0.1, 0.5, 0.9])
def test_the_backlash_s_describing_function_is_the_closed_form(ratio):
    """Second period of a sine of amplitude A through a play of half-width b (r = b/A):
    in phase A/pi [pi/2 + asin(1 - 2r) + 2 (1 - 2r) sqrt(r (1 - r))], in quadrature
    -4 A r (1 - r) / pi (Gelb and Vander Velde, Multiple-Input Describing Functions, 1968,
    the backlash of slope 1), no mean; 1e-7 of A: the midpoint rule over 2^14 samples of a
    function with two kinks per period (measured 9e-9)."""
    amplitude = 2.0
    act = ActuatorParams(backlash=ratio * amplitude)
    phase = 2 * np.pi * (np.arange(2 * PERIOD_SAMPLES) + 0.5) / PERIOD_SAMPLES
    held, out = 0.0, np.empty(phase.size)
    for i, v in enumerate(amplitude * np.sin(phase)):
        out[i] = held = act.backlash_output(held, v)
    out, phase = out[PERIOD_SAMPLES:], phase[PERIOD_SAMPLES:]  # after the first rise
    in_phase = 2.0 / PERIOD_SAMPLES * np.sum(out * np.sin(phase))
    quadrature = 2.0 / PERIOD_SAMPLES * np.sum(out * np.cos(phase))
    u = 1 - 2 * ratio
    closed = (math.pi / 2 + math.asin(u) + u * math.sqrt(1 - u * u)) / math.pi
    assert in_phase / amplitude == pytest.approx(closed, abs=1e-7)
    assert quadrature / amplitude == pytest.approx(-4 * ratio * (1 - ratio) / math.pi, abs=1e-7)
    assert abs(out.mean()) < 1e-12


def test_the_mujoco_rig_holds_the_voltage_after_the_play():
    """The rig's held voltage (its ctrl, the play's memory) against the play applied to the
    commands by hand, exactly; the play starts from 0 V after reset."""
    from onewheel_mj.backends.mujoco_rig import MujocoRig

    act = ActuatorParams(backlash=0.5)
    rig = MujocoRig(zero_force(1.0, 1e5), RigParams(actuator=act))
    held = 0.0
    for v in (0.3, 1.0, 0.8, 0.2, -0.4, -0.1, 12.0, 9.8, -3.0):
        held = act.backlash_output(held, min(max(v, -10.0), 10.0))
        assert rig.set_valve_voltage(v) == held == rig.valve_voltage()
    rig.reset()
    assert rig.set_valve_voltage(0.4) == 0.0


def _tag(act: ActuatorParams) -> np.ndarray:
    """The rig tag the callbacks read, written for ``act``."""
    m = build_model(rig=RigParams(actuator=act))
    return np.array(m.numeric_data[m.numeric_adr[0]:])


# ---------------------------------------------------------------- the flow limit


def _step_force(backend: str, act: ActuatorParams, volts: float) -> np.ndarray:
    spec = runner.spec_from_kwargs(method="const", method_options={"voltage": volts, "t_on": 0.0},
                                   excitation=zero_force(2.0, 1e5), backend=backend,
                                   params=RigParams(actuator=act), settle=0.0, duration=1.5)
    return onewheel_mj.run(spec).series["force"]


@pytest.mark.parametrize("backend, tolerance", [("ode", 1e-7), ("mujoco", 1e-5)])
def test_the_force_rate_limit_on_a_step_is_the_hand_integrated_ramp(backend, tolerance):
    """A 10 V step against a 300 N/s limit: the drive stays saturated, so
    y'' = wn^2 L - 2 zeta wn y' from the delayed step on, whose solution is
    F = Kf wn L / (2 zeta) [t - (1 - exp(-2 zeta wn t)) / (2 zeta wn)]; the slope tends to r
    and never exceeds it. Tolerance relative to the final force: DOP853 at rtol 1e-9 (ODE);
    RK4 at 1 ms, fourth order on a smooth ramp (MuJoCo)."""
    act = ActuatorParams(force_rate_limit=300.0)
    force = _step_force(backend, act, 10.0)
    t = np.arange(force.size) * 0.01 - act.dead_time
    sigma2 = 2 * act.damping_ratio * act.natural_freq
    tt = np.clip(t, 0.0, None)
    ramp = act.force_per_volt * act.natural_freq * act.drive_limit / (2 * act.damping_ratio) * (
        tt - (1 - np.exp(-sigma2 * tt)) / sigma2)
    np.testing.assert_allclose(force, ramp, rtol=0, atol=tolerance * ramp[-1])
    slope = np.diff(force) / 0.01
    assert slope.max() <= 300.0 * (1 + 1e-6)
    assert slope[-1] == pytest.approx(300.0, rel=1e-3)


# ---------------------------------------------------------------- the air spring


def test_the_air_spring_s_stiffness_is_the_polytropic_chamber_s():
    """A chamber of area A, volume V and pressure p (p V^n constant) has the stiffness
    d(pA)/dx = n p A^2 / V; with the valve adding u/A to p, n (p + u/A) A^2 / V. The callback's
    force per metre of deflection (central difference, 1e-7: the force is linear in d) against
    that chamber's, at three valve forces."""
    n, p, volume = 1.4, 2.0e5, 4.0e-5
    area = 77.0 / 90e3  # Kf / Ka: the paper's N/V over its Pa/V (docs/model.md §5.3)
    act = ActuatorParams(air_stiffness=n * p * area**2 / volume, air_pressure_force=p * area)
    m = build_model(rig=RigParams(actuator=act))
    d = mujoco.MjData(m)
    body = m.joint("body_z").qposadr[0]
    adr = m.actuator_actadr[m.actuator("cylinder").id]
    for force in (-30.0, 0.0, 40.0):
        d.act[adr + 1] = force / act.force_per_volt
        qfrc = []
        for defl in (-1e-4, 1e-4):
            d.qpos[:] = 0.0
            d.qpos[body] = defl
            d.qfrc_passive[:] = 0.0
            python_impl.passive(m, d)
            qfrc.append(d.qfrc_passive[body])
        stiffness = -(qfrc[1] - qfrc[0]) / 2e-4
        chamber = _chamber_stiffness(n, p + force / area, area, volume)
        assert stiffness == pytest.approx(chamber, rel=1e-7)


def _chamber_stiffness(n: float, p: float, area: float, volume: float) -> float:
    """d(p A)/dx of a polytropic chamber compressed by x, by a central difference."""
    def force(x: float) -> float:
        return p * (volume / (volume - area * x)) ** n * area
    h = 1e-9
    return (force(h) - force(-h)) / (2 * h)


# ---------------------------------------------------------------- MuJoCo against the ODE


FAMILIES = {
    "dead band": dict(dead_band=0.3),
    "negative gain": dict(negative_gain=0.6),
    "flow limit": dict(force_rate_limit=300.0),
    "backlash": dict(backlash=0.3),
    "air spring": dict(air_stiffness=4000.0, air_damping=100.0, air_pressure_force=90.0),
}


def _run(backend: str, act: ActuatorParams, **kwargs) -> dict:
    if backend == "mujoco":  # the step these tolerances were measured at, not the default's
        kwargs = {"timestep": 1e-3, **kwargs}
    result = onewheel_mj.run(method="D", backend=backend, seed=0, settle=1.0, duration=4.0,
                             params=RigParams(actuator=act), **kwargs)
    assert result.diverged is None
    return result.series


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b**2)))


def test_all_cylinder_families_at_once_agree_mujoco_with_the_ode():
    """Method D, every valve and air family on: RMS of the z1 and force differences below
    1e-4 of their RMS (measured about 1e-5; the project's target is 5e-3), the compiled
    callbacks the Python ones bit for bit."""
    act = ActuatorParams(**{k: v for family in FAMILIES.values() for k, v in family.items()})
    ode = _run("ode", act)
    compiled = _run("mujoco", act)
    assert _relative(compiled["body_disp"], ode["body_disp"]) < 1e-4
    assert _relative(compiled["force"], ode["force"]) < 1e-4
    python = _run("mujoco", act, callbacks_impl="python")
    np.testing.assert_array_equal(python["body_disp"], compiled["body_disp"])


@pytest.mark.slow
@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_each_cylinder_family_agrees_mujoco_with_the_ode_and_changes_the_run(family):
    """One family at a time: MuJoCo (RK4, 1 ms) within 1e-4 of the ODE's RMS z1 (measured
    1e-5), and more than 1e-3 away from the run without it (the family acts)."""
    act = ActuatorParams(**FAMILIES[family])
    ode, mj = _run("ode", act), _run("mujoco", act)
    assert _relative(mj["body_disp"], ode["body_disp"]) < 1e-4
    assert _relative(_run("ode", ActuatorParams())["force"], ode["force"]) > 1e-3


# ---------------------------------------------------------------- the fuzzy law's reading


S = np.linspace(-2.5, 2.5, 1001)


def test_the_output_gain_scales_u_f():
    """Exact for a power of two (the consequents are scaled, then the same operations)."""
    base = FuzzyReasoner(FuzzyParams()).output(S)
    np.testing.assert_array_equal(FuzzyReasoner(FuzzyParams(output_gain=2.0)).output(S),
                                  2.0 * base)


def test_the_membership_width_is_eq_17_with_wider_sets():
    """u_f = -0.6 s|s|/w inside |s| <= w and -0.6 s beyond; 1e-15 V of rounding."""
    w = 1.7
    expected = np.where(np.abs(S) <= w, -0.6 * S * np.abs(S) / w, -0.6 * S)
    got = FuzzyReasoner(FuzzyParams(membership_width=w)).output(S)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-15)


def test_the_constant_reading_is_linear_inside_and_saturates_beyond():
    """f_P = -0.6, f_N = 0.6: u_f = -0.6 s inside |s| <= 1, -+0.6 beyond; 1e-15 V."""
    got = FuzzyReasoner(FuzzyParams(consequents="constant")).output(S)
    np.testing.assert_allclose(got, -0.6 * np.clip(S, -1, 1), rtol=0, atol=1e-15)


def test_the_signed_reading_equals_abs_unless_a_set_straddles_zero():
    """With the paper's sets bit for bit; with a P set reaching down to s = -0.5 the two
    readings differ where P is active below zero, by 2 0.6 |s| w_P / sum w (hand-computed)."""
    np.testing.assert_array_equal(FuzzyReasoner(FuzzyParams(consequents="signed")).output(S),
                                  FuzzyReasoner(FuzzyParams()).output(S))
    rules = (PAPER_RULES[0], PAPER_RULES[1],
             FuzzyRule("P", breakpoints=(-0.5, 1.0), grades=(0.0, 1.0), abs_slope=-0.6))
    s = -0.25  # N 0.25, Z 0.75, P (0.25 / 1.5): P's consequent -0.15 (abs) or +0.15 (signed)
    grades = (0.25, 0.75, 0.25 / 1.5)
    for reading, f_p in (("abs", -0.15), ("signed", 0.15)):
        expected = (grades[0] * 0.15 + grades[2] * f_p) / sum(grades)
        got = FuzzyReasoner(FuzzyParams(rules=rules, consequents=reading)).output(s)
        assert got == pytest.approx(expected, abs=1e-15)


def _bits(values) -> np.ndarray:
    return np.ascontiguousarray(values, dtype=float).view(np.int64)


@pytest.mark.parametrize("method", ["B", "D"])
def test_the_kernels_give_the_numpy_bits_with_the_fuzzy_families_on(monkeypatch, method):
    """Method D's fused compiled step and B's law against the numpy reference, bit for bit."""
    options = {"output_gain": 1.7, "consequents": "constant", "membership_width": 0.8}
    specs = [runner.spec_from_kwargs(method=method, method_options=options, seed=s,
                                     settle=0.3, duration=1.0) for s in (0, 1)]
    runs = []
    for enabled in (False, True):
        monkeypatch.setattr(kernels, "ENABLED", enabled)
        runs.append(runner.run_batch(specs) + [onewheel_mj.run(specs[0])])
    for ref, new in zip(*runs, strict=True):
        for name, values in ref.series.items():
            np.testing.assert_array_equal(_bits(new.series[name]), _bits(values), err_msg=name)
    default = onewheel_mj.run(dataclasses.replace(specs[0]).replace(
        **{"controller.output_gain": 1.0}))
    assert not np.array_equal(default.series["valve_voltage"], runs[1][0].series["valve_voltage"])
