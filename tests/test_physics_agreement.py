"""The MuJoCo rig (friction none) against the ideal equations: docs/model.md §13's reference check.

Each test states its tolerance and why it is fair in its docstring's first line.

The readings (seed 0, a 10 s record after 2 s settling, 5 Hz, road RMS 1.43 mm) are
written by scripts/verification_numbers.py (docs/results/verification.json, checked against
these runs by tests/test_verification_numbers.py) and scripts/convergence_physics.py
(docs/results/convergence-physics.json); docs/verification.md renders them.

MuJoCo's Euler-type integrators (Euler, implicit, implicitfast: semi-implicit Euler) are
first order, so at 0.5 ms implicitfast misses the 0.5 % target; it meets it open loop from
0.25 ms on. RK4 is 4th order with the valve in the loop too (every stage reads the delayed
voltage at the step's start, the vibrator force is fe(t) itself at every stage); the
spring's kinks at +-a leave it second order near 1e-7 (passive A shows it first).
scripts/convergence_physics.py measures the whole table of errors and orders.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from helpers import agreement_run

from onewheel_mj import callbacks
from onewheel_mj.backends.base import SENSOR_FIELDS
from onewheel_mj.backends.mujoco_rig import MujocoRig
from onewheel_mj.controllers.base import Passive
from onewheel_mj.excitation import zero_force
from onewheel_mj.experiments.verification import (
    CONTROL_DT,
    DURATION,
    SETTLE,
    actuator_step,
    actuator_step_reference,
    excitation,
    linear_eigenvalues,
    linearised_eigenvalue_errors,
    relative_rms_difference,
)
from onewheel_mj.metrics import rms
from onewheel_mj.model import build_model
from onewheel_mj.params import RigParams
from onewheel_mj.runner import simulate
from onewheel_mj.spec import ModelSettings

PARAMS = RigParams()
AGREEMENT = 0.005  # RMS(z1_mujoco - z1_ode) / RMS(z1_ode), the project's target


def test_mujoco_rig_at_rest_with_zero_input_stays_exactly_at_zero():
    """Exact zeros: every spring rests at qpos = 0, so any nonzero value is a model error."""
    rig = MujocoRig(zero_force(2.0, PARAMS.support_stiffness))
    with callbacks.installed("python"):
        rig.reset()
        for _ in range(200):
            reading = rig.read()
            for name in SENSOR_FIELDS:
                assert getattr(reading, name) == 0.0, (reading.time, name)
            assert rig.truth() == {"road": 0.0, "force": 0.0}
            rig.advance(0.0)
    assert all(np.all(values == 0.0) for values in rig.state().values())


@pytest.mark.parametrize("timestep", [5e-4, 2.5e-4, 1e-4])
def test_mujoco_linearised_eigenvalues_equal_the_3dof_equations(timestep):
    """0.5 % per 0.5 ms of step (first-order scheme), the valve filter to 1e-8.

    ``linearised_eigenvalue_errors``: mjd_transitionFD around rest (f(d) = k1 d inside the
    soft zone), dead time 0 (it shifts the input and changes no eigenvalue), each
    eigenvalue's relative distance from the linearised 3-DOF equations' nearest.
    """
    relative = linearised_eigenvalue_errors(PARAMS, timestep)
    assert len(relative) == len(linear_eigenvalues(PARAMS)) == 8  # 3 x (pos, vel) + 2 valve
    assert np.all(relative[:6] < 0.005 * timestep / 5e-4), relative
    assert np.all(relative[6:] < 1e-8), relative  # act_dyn integrates the filter exactly


@pytest.mark.parametrize("integrator,tolerance", [("implicitfast", 1e-9), ("RK4", 1e-6)])
@pytest.mark.parametrize("dead_time", [0.0, 0.012, 0.035])
def test_mujoco_actuator_step_matches_scipy_signal_with_exact_dead_time(dead_time, integrator,
                                                                        tolerance):
    """1e-9 N implicitfast, 1e-6 N RK4 at 1 ms (spec: 0.5 N; measured 4.1e-7 N): act_dyn's
    exact filter step for a held input, or RK4 on its true derivative; delay to one step."""
    params = PARAMS.replace(**{"actuator.dead_time": dead_time})
    h = 5e-4 if integrator == "implicitfast" else 1e-3
    t, forces = actuator_step(params, integrator, h)
    assert np.max(np.abs(forces - actuator_step_reference(t, params))) < tolerance
    onset = int(round(dead_time / h))  # forces[onset - 1] is at t = dead_time
    assert np.all(forces[:onset] == 0.0)  # exactly nothing up to the dead time...
    assert forces[onset] > 0.0  # ...and a force one physics step after it

    rig = MujocoRig(zero_force(0.3, params.support_stiffness), params,
                    ModelSettings(integrator=integrator, timestep=h))
    # The same through the Backend interface, sampled at the 10 ms control instants.
    with callbacks.installed("python"):
        rig.reset()
        sampled = []
        for _ in range(30):
            rig.advance(1.0)
            sampled.append(rig.truth()["force"])
    t_ctrl = (np.arange(30) + 1) * CONTROL_DT
    assert np.max(np.abs(np.array(sampled) - actuator_step_reference(t_ctrl, params))) < tolerance


@pytest.mark.parametrize("method", ["A", "const"])
def test_mujoco_matches_the_3dof_ode_within_half_a_percent_at_quarter_ms_step(method):
    """0.5 % of RMS z1, the project's target; measured 0.37 % (passive), 0.40 % (2 V step)."""
    ode = agreement_run("ode", method)
    mj = agreement_run("mujoco", method, 2.5e-4)
    error = relative_rms_difference(mj, ode)
    print(f"\nMuJoCo 0.25 ms vs ODE, method {method}: z1 {error:.3%}, "
          f"S1 {relative_rms_difference(mj, ode, 'body_acc'):.3%}")
    assert error < AGREEMENT
    np.testing.assert_allclose(mj["t"], ode["t"], rtol=0, atol=1e-12)


@pytest.mark.parametrize("method", ["A", "const"])
def test_mujoco_implicitfast_at_half_a_ms_is_within_1_percent_of_the_3dof_ode(method):
    """1 % of RMS z1 at 0.5 ms (measured 0.74 % passive, 0.80 % step): first-order integration
    error, which the 0.5 % target does not allow at this step (the default before RK4 at 1 ms);
    see the 0.25 ms and RK4 tests."""
    error = relative_rms_difference(agreement_run("mujoco", method), agreement_run("ode", method))
    print(f"\nMuJoCo 0.5 ms vs ODE, method {method}: z1 {error:.3%}")
    assert error < 2 * AGREEMENT


@pytest.mark.parametrize("method", ["A", "const"])
def test_mujoco_difference_from_the_ode_halves_with_the_timestep(method):
    """Ratio 2 +- 0.2: a first-order integrator's error, so the rig converges to the ODE itself."""
    ode = agreement_run("ode", method)
    coarse = relative_rms_difference(agreement_run("mujoco", method, 5e-4), ode)
    fine = relative_rms_difference(agreement_run("mujoco", method, 2.5e-4), ode)
    assert 1.8 < coarse / fine < 2.2, (coarse, fine)


def test_mujoco_rk4_matches_the_3dof_ode_to_1e_5():
    """1e-5 of RMS z1, about 4x the measured 2.3e-6: RK4 is 4th order and |h lambda| <= 0.2 at
    0.5 ms. The run is fixed (one seed, one step), so the margin only covers platform
    rounding; the ODE's own error (rtol 1e-9) is far below it, and a scheme of 2nd order or a
    misplaced delay (implicitfast: 7.4e-3) fails it by orders of magnitude."""
    settings = ModelSettings(timestep=5e-4, integrator="RK4")
    model = build_model(rig=PARAMS, model=settings)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    rig = MujocoRig(excitation(), PARAMS, settings, model=model)
    n_settle, n_record = round(SETTLE / CONTROL_DT), round(DURATION / CONTROL_DT)
    with callbacks.installed("python"):
        series, _, diverged = simulate(rig, Passive(), PARAMS.actuator.max_voltage,
                                       n_settle, n_record)
    assert diverged is None
    error = relative_rms_difference(series, agreement_run("ode", "A"))
    print(f"\nMuJoCo RK4 0.5 ms vs ODE, passive: z1 {error:.2e}")
    assert error < 1e-5


@pytest.mark.parametrize("method", ["A", "const"])
def test_reduced_2dof_ode_stays_within_2_percent_of_the_3dof(method):
    """2 % on each RMS: neglecting m3 softens the tyre path by m3 w^2 / 2K, ~1 % at wheel hop.

    Prints the differences (run with ``-s``). Measured on seed 0: RMS body acceleration
    -0.7 % (passive), -0.4 % (step); the series of body acceleration differ by ~1 % of its RMS.
    """
    full, reduced = agreement_run("ode", method), agreement_run("ode2", method)
    names = ("body_acc", "body_vel", "body_disp", "susp_defl", "tyre_defl")
    print(f"\n2-DOF vs 3-DOF ODE, method {method}:")
    for name in names:
        change = rms(reduced[name]) / rms(full[name]) - 1.0
        series_difference = relative_rms_difference(reduced, full, name)
        print(f"  {name:10s} RMS 3-DOF {rms(full[name]):.4e}  2-DOF {rms(reduced[name]):.4e}  "
              f"({change:+.3%}); series difference {series_difference:.3%}")
        assert abs(change) < 0.02, name
        assert series_difference < 0.03, name
    # The two backends really are different models (not one wired twice).
    assert relative_rms_difference(reduced, full, "body_acc") > 1e-4


def test_mujoco_rk4_with_the_valve_active_matches_the_3dof_ode_to_1e_4():
    """1e-4 of RMS z1 (measured 2e-6, 2 V step): under RK4 the act_dyn callback writes the
    filter's true derivative and every stage reads the delayed voltage at the step's start
    (before: 7.9e-4, the mid-step stages read it half a step early); python = compiled."""
    mj = agreement_run("mujoco", "const", integrator="RK4")
    compiled = agreement_run("mujoco", "const", integrator="RK4", callbacks_impl="compiled")
    error = relative_rms_difference(mj, agreement_run("ode", "const"))
    print(f"\nMuJoCo RK4 0.5 ms vs ODE, 2 V step: z1 {error:.2e}")
    assert error < 1e-4
    assert np.array_equal(mj["body_disp"], compiled["body_disp"])  # same RK4 branch in both


def test_closed_loop_method_d_differs_from_the_ode_by_first_order_integration_error():
    """1.5 % of RMS z1 at 0.25 ms (measured 1.01 %; 2.0 % at 0.5 ms): the loop's 35 ms delay
    amplifies the step's error, which still halves with the step (ratio 2 +- 0.2)."""
    ode = agreement_run("ode", "D")
    fine = relative_rms_difference(agreement_run("mujoco", "D", 2.5e-4), ode)
    coarse = relative_rms_difference(agreement_run("mujoco", "D", 5e-4), ode)
    print(f"\nclosed loop D vs ODE: z1 {coarse:.2%} at 0.5 ms, {fine:.2%} at 0.25 ms")
    assert fine < 0.015
    assert 1.8 < coarse / fine < 2.2


@pytest.mark.parametrize("method", ["C", "D"])
def test_rk4_closed_loop_is_fourth_order(method):
    """Error ratio > 10 from 1 ms to 0.5 ms (measured 17 for C, 15 for D; 2^4 = 16): the
    exact delay keeps RK4 4th order with the valve in the loop (before, 1.41 % of RMS z1 for
    D at 0.5 ms and first order); at 1 ms, the former default, it is far inside the 0.5 %
    target (measured 0.018 % C, 0.011 % D). The default is RK4 at the auto step, 5/3 ms for
    the paper's 35 ms dead time (docs/verification.md: 0.095 % for C there)."""
    settings = ModelSettings()
    assert (settings.integrator, settings.timestep) == ("RK4", "auto")  # the default
    assert settings.step(0.035) == pytest.approx(0.01 / 6, rel=1e-12)
    ode = agreement_run("ode", method)
    coarse, fine = (relative_rms_difference(
        agreement_run("mujoco", method, h, integrator="RK4", callbacks_impl="compiled"), ode)
        for h in (1e-3, 5e-4))
    print(f"\nRK4 closed loop {method} vs ODE: z1 {coarse:.2e} at 1 ms, {fine:.2e} at 0.5 ms")
    assert coarse < AGREEMENT / 10
    assert coarse / fine > 10


def test_rk4_vibrator_force_is_the_piecewise_linear_excitation_at_every_step():
    """1e-9 N: under RK4 the vibrator integrates fe's slope into act = fe, exactly at each
    step boundary (grid points of fe lie on step boundaries), so its force is fe itself."""
    rig = MujocoRig(excitation(), PARAMS, ModelSettings(timestep=1e-3, integrator="RK4"))
    vib = rig.model.actuator("vibrator").id
    with callbacks.installed("compiled"):
        rig.reset()
        for _ in range(300):
            assert abs(rig.data.actuator_force[vib] - rig.exciting_force()) < 1e-9
            rig.advance(0.0)
