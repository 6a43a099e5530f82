"""The ideal-ODE backends (3-DOF and reduced 2-DOF) on their own: equations, actuator, accuracy.

Each test states its tolerance and why it is fair in its docstring's first line.
"""

from __future__ import annotations

import numpy as np
import pytest

import onewheel_mj
from onewheel_mj.backends.base import SENSOR_FIELDS, SimulationDiverged
from onewheel_mj.backends.ode import (
    ABOVE,
    BELOW,
    INSIDE,
    Ode2Dof,
    Ode3Dof,
    spring_pieces,
    spring_zone,
)
from onewheel_mj.controllers.base import Passive
from onewheel_mj.excitation import band_limited_noise, step_force, zero_force
from onewheel_mj.experiments.verification import actuator_step_reference
from onewheel_mj.params import RigParams, susp_spring_force
from onewheel_mj.runner import simulate

PARAMS = RigParams()
BACKENDS = (Ode3Dof, Ode2Dof)
CONTROL_DT = 0.01


def random_excitation(duration: float, road_rms: float = 1.43e-3, seed: int = 0):
    return band_limited_noise(duration + CONTROL_DT, 5.0, road_rms, seed,
                              PARAMS.support_stiffness, nyquist_limit=50.0)


def record(backend, n_steps: int, voltage=0.0) -> dict[str, np.ndarray]:
    """Readings and truth at the n_steps + 1 control instants 0, 10 ms, ...

    ``voltage`` is a constant [V] or a function of the step index.
    """
    schedule = voltage if callable(voltage) else (lambda k: voltage)
    rows = []
    for k in range(n_steps + 1):
        reading = backend.read().as_dict()
        reading.update(backend.truth())
        rows.append(reading)
        if k < n_steps:
            backend.advance(schedule(k))
    return {key: np.array([row[key] for row in rows]) for key in rows[0]}


@pytest.mark.parametrize("cls", BACKENDS)
def test_ode_at_rest_with_zero_input_stays_exactly_at_zero(cls):
    """Exact zeros: every force vanishes at the origin, so any nonzero value is a model error."""
    backend = cls(zero_force(2.0, PARAMS.support_stiffness), PARAMS)
    rec = record(backend, 200)
    for name in (*SENSOR_FIELDS, "road", "force"):
        assert np.all(rec[name] == 0.0), name
    assert backend.time == pytest.approx(2.0, abs=1e-12)


@pytest.mark.parametrize("cls", BACKENDS)
@pytest.mark.parametrize("dead_time", [0.0, 0.012, 0.035, 0.0395])
def test_ode_actuator_step_matches_scipy_signal_with_exact_dead_time(cls, dead_time):
    """1e-6 N (spec: 0.5 N): the filter is integrated to rtol 1e-9, its input switch a boundary."""
    params = PARAMS.replace(**{"actuator.dead_time": dead_time})
    backend = cls(zero_force(0.5, params.support_stiffness), params)
    rec = record(backend, 50, voltage=1.0)
    reference = actuator_step_reference(rec["time"], params)
    assert np.max(np.abs(rec["force"] - reference)) < 1e-6
    before = rec["time"] <= dead_time + 1e-12
    assert np.all(rec["force"][before] == 0.0)  # nothing before the dead time has passed...
    first_after = np.argmax(~before)
    assert rec["force"][first_after] > 0.0  # ...and a force at the first instant after it
    # 0.5 ms after onset (dead time 39.5 ms) the force is only ~77*900*tau^2/2 = 8.7 mN: a dead
    # time off by 0.1 ms would change it by 40 %, far outside the 1e-6 N above.


def test_ode_actuator_saturates_the_valve_voltage_like_the_mujoco_ctrlrange():
    """1e-6 relative: after 1.5 s the filter (decay exp(-15 t)) has settled to 77 N/V * 10 V."""
    backend = Ode3Dof(zero_force(1.5, PARAMS.support_stiffness), PARAMS)
    for _ in range(150):
        backend.advance(25.0)
    limit = PARAMS.actuator.force_per_volt * PARAMS.actuator.max_voltage
    assert backend.truth()["force"] == pytest.approx(limit, rel=1e-6)


def test_spring_pieces_reproduce_susp_spring_force():
    """1e-9 relative: the pieces are sampled from susp_spring_force, which is piecewise linear."""
    pieces = spring_pieces(PARAMS)
    a = PARAMS.soft_zone
    d = np.linspace(-5 * a, 5 * a, 1001)
    expected = susp_spring_force(PARAMS, d)
    for zone, (stiffness, offset) in pieces.items():
        in_zone = np.array([spring_zone(PARAMS, x) == zone for x in d])
        assert np.allclose(stiffness * d[in_zone] + offset, expected[in_zone],
                           rtol=1e-9, atol=1e-9)
    assert pieces[INSIDE][0] == pytest.approx(PARAMS.susp_stiffness, rel=1e-12)
    for zone in (ABOVE, BELOW):
        assert pieces[zone][0] == pytest.approx(
            PARAMS.susp_stiffness + PARAMS.susp_extra_stiffness, rel=1e-12)


@pytest.mark.parametrize("cls", BACKENDS)
def test_ode_sensors_satisfy_the_spec_equations_in_every_spring_zone(cls):
    """1e-9 of the force scale: S1, S2 are the RHS at the sample instant; only rounding remains."""
    p = PARAMS
    backend = cls(random_excitation(3.0, road_rms=3e-3), p)
    # A 2 V step at 0.5 s as well, so that the actuator force enters the equations.
    rec = record(backend, 300, voltage=lambda k: 2.0 if k >= 50 else 0.0)
    assert backend.kink_events > 10  # the run crossed the spring's kinks many times
    d = rec["body_disp"] - rec["wheel_disp"]
    assert np.max(np.abs(d)) > 2 * p.soft_zone
    susp = p.susp_damping * (rec["body_vel"] - rec["wheel_vel"]) + susp_spring_force(p, d)
    u = rec["force"]
    scale = np.max(np.abs(susp)) + np.max(np.abs(u))
    body = p.body_mass * rec["body_acc"] - (u - susp)
    if cls is Ode3Dof:
        tyre = p.tyre_stiffness * (rec["wheel_disp"] - rec["table_disp"])
    else:
        tyre = p.reduced_tyre_stiffness * (rec["wheel_disp"] - rec["road"])
    wheel = p.wheel_mass * rec["wheel_acc"] - (susp - u - tyre)
    assert np.max(np.abs(body)) < 1e-9 * scale
    assert np.max(np.abs(wheel)) < 1e-9 * scale
    assert np.max(np.abs(u)) > 100.0


def spec_state_matrix(params: RigParams, reduced: bool) -> np.ndarray:
    """docs/model.md §4 linearised (f(d) ~ k1 d), with the valve filter, in the ODE's state order.

    3-DOF state [z1, z2, z3, z1', z2', z3', y, y']; 2-DOF [z1, z2, z1', z2', y, y'].
    """
    p, act = params, params.actuator
    k1, c = p.susp_stiffness, p.susp_damping
    if reduced:
        masses = [p.body_mass, p.wheel_mass]
        k2 = p.reduced_tyre_stiffness
        stiffness = np.array([[k1, -k1], [-k1, k1 + k2]])
        damping = np.array([[c, -c], [-c, c]])
    else:
        masses = [p.body_mass, p.wheel_mass, p.table_mass]
        k2p, big_k = p.tyre_stiffness, p.support_stiffness
        stiffness = np.array([[k1, -k1, 0.0], [-k1, k1 + k2p, -k2p], [0.0, -k2p, k2p + big_k]])
        damping = np.array([[c, -c, 0.0], [-c, c, 0.0], [0.0, 0.0, 0.0]])
    n = len(masses)
    actuator = np.zeros(n)
    actuator[:2] = [act.force_per_volt, -act.force_per_volt]  # +u on the body, -u on the wheel
    inv_mass = np.diag(1.0 / np.array(masses))
    matrix = np.zeros((2 * n + 2, 2 * n + 2))
    matrix[:n, n : 2 * n] = np.eye(n)
    matrix[n : 2 * n, :n] = -inv_mass @ stiffness
    matrix[n : 2 * n, n : 2 * n] = -inv_mass @ damping
    matrix[n : 2 * n, 2 * n] = inv_mass @ actuator
    wn, zeta = act.natural_freq, act.damping_ratio
    matrix[2 * n, 2 * n + 1] = 1.0
    matrix[2 * n + 1, 2 * n : 2 * n + 2] = [-(wn**2), -2 * zeta * wn]
    return matrix


@pytest.mark.parametrize("cls", BACKENDS)
def test_ode_right_hand_side_is_the_spec_equations_linearised_at_rest(cls):
    """1e-9 relative: the RHS is affine inside the soft zone, so a finite difference is exact."""
    backend = cls(zero_force(0.1, PARAMS.support_stiffness), PARAMS)
    rhs = backend._rhs[INSIDE]  # the transcribed equations (private: this is their unit test)
    n = backend.state_size
    eps = 1e-7  # m-scale perturbation, well inside the 1.4 mm soft zone
    jacobian = np.zeros((n, n))
    for j in range(n):
        step = np.zeros(n)
        step[j] = eps
        plus = np.array(rhs(0.0, step, 0.0, 0.0, 0.0, 0.0))
        minus = np.array(rhs(0.0, -step, 0.0, 0.0, 0.0, 0.0))
        jacobian[:, j] = (plus - minus) / (2 * eps)
    expected = spec_state_matrix(PARAMS, reduced=cls is Ode2Dof)
    np.testing.assert_allclose(jacobian, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_ode2_table_sensor_is_the_quasi_static_table_of_the_reduced_model():
    """1e-12 relative: S7 is computed in closed form, z3 = (fe + k2' z2)/(k2' + K)."""
    p = PARAMS
    backend = Ode2Dof(random_excitation(1.0), p)
    rec = record(backend, 100)
    fe = rec["road"] * p.support_stiffness
    z2, z3, w = rec["wheel_disp"], rec["table_disp"], rec["road"]
    expected = (fe + p.tyre_stiffness * z2) / (p.tyre_stiffness + p.support_stiffness)
    assert np.allclose(z3, expected, rtol=1e-12, atol=1e-15)
    # docs/model.md eq. (8): z2 - w = (k2'/k2)(z2 - z3)
    ratio = p.tyre_stiffness / p.reduced_tyre_stiffness
    assert np.allclose(z2 - w, ratio * (z2 - z3), rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("cls", BACKENDS)
def test_ode_default_tolerance_agrees_with_a_much_tighter_one(cls):
    """z1 1e-9, S1 1e-7 of their RMS (measured 2e-12, 3e-10): far below the 0.5 % MuJoCo check."""
    excitation = random_excitation(2.0)
    runs = {}
    for rtol in (None, 1e-13):
        backend = cls(excitation, PARAMS) if rtol is None else cls(excitation, PARAMS, rtol=rtol)
        runs[rtol], _, _ = simulate(backend, Passive(), 10.0, 50, 150)
        assert backend.kink_events > 5
    for name, bound in (("body_disp", 1e-9), ("body_acc", 1e-7)):
        ref = runs[1e-13][name]
        err = np.sqrt(np.mean((runs[None][name] - ref) ** 2)) / np.sqrt(np.mean(ref**2))
        assert err < bound, (name, err)


@pytest.mark.parametrize("backend", ["ode", "ode2"])
def test_run_with_an_ode_backend_is_reproducible_and_reset_restarts_it(backend):
    """Bitwise equality: the integration is deterministic and reset() forgets every past state."""
    first = onewheel_mj.run(backend=backend, duration=1.0, settle=0.5, seed=3)
    second = onewheel_mj.run(backend=backend, duration=1.0, settle=0.5, seed=3)
    assert first.diverged is None
    assert first.meta["backend"] == backend
    for name, values in first.series.items():
        np.testing.assert_array_equal(values, second.series[name], err_msg=name)
    assert first.rms["body_acc"] > 0.1

    cls = Ode3Dof if backend == "ode" else Ode2Dof
    sim = cls(random_excitation(1.0, seed=3), PARAMS)
    once = record(sim, 50, voltage=1.0)
    sim.reset()
    assert sim.time == 0.0
    again = record(sim, 50, voltage=1.0)
    for name in once:
        np.testing.assert_array_equal(once[name], again[name], err_msg=name)
    assert sim.name == backend and sim.control_dt == CONTROL_DT


@pytest.mark.parametrize("cls", BACKENDS)
def test_ode_divergence_raises_simulation_diverged(cls):
    """A 1 MN table force drives the rig metres away: beyond the 1 m limit of check_finite."""
    excitation = step_force(1.0, 1e6, 0.0, PARAMS.support_stiffness)
    backend = cls(excitation, PARAMS)
    with pytest.raises(SimulationDiverged):
        for _ in range(100):
            backend.advance(0.0)
    result = onewheel_mj.run(backend=cls.name, excitation=excitation, duration=0.5, settle=0.0)
    assert result.diverged is not None and "diverged" in result.diverged
