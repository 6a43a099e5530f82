#!/usr/bin/env python
"""Convergence of the MuJoCo rig to the 3-DOF ODE: error against step, per integrator.

For each method (A open loop, C and D closed loop) and each integrator, the rig
(friction none, compiled callbacks) runs the same seeded 5 Hz road as the
reference, the 3-DOF ODE integrated by scipy's DOP853 at a tight tolerance
(``--rtol``, default 1e-11: about 1e-13 of RMS z1, far below every error here).
The error is RMS(z1_mujoco - z1_ode) / RMS(z1_ode) over the record; the order
between two steps h1 > h2 is log(e1 / e2) / log(h1 / h2).

The road is the un-faded one of tests/test_physics_agreement.py (seed 0, road
RMS 1.43 mm, 2 s settling then the record). Closed loop, the controller sees
the rig's own sensors, so two rigs that differ by integration error drive
slightly different valve voltages; the loop's 35 ms delay amplifies that.

Usage::

    python scripts/convergence_physics.py                  # ~3-6 min on a shared machine
    python scripts/convergence_physics.py --duration 4 --methods A D --json out.json
"""

from __future__ import annotations

import argparse
import math
import sys

from onewheel_mj.outputs import measurement_start

STEPS = (1e-3, 5e-4, 2.5e-4, 1.25e-4)
INTEGRATORS = ("Euler", "implicitfast", "RK4")


def _runs(methods, integrators, steps, duration: float, settle: float, rtol: float,
          linear_spring: bool = False) -> dict:
    from onewheel_mj import callbacks
    from onewheel_mj.backends.mujoco_rig import MujocoRig
    from onewheel_mj.backends.ode import Ode3Dof
    from onewheel_mj.controllers import make_controller
    from onewheel_mj.excitation import band_limited_noise
    from onewheel_mj.metrics import rms
    from onewheel_mj.params import RigParams
    from onewheel_mj.runner import DEFAULT_ROAD_RMS, simulate
    from onewheel_mj.spec import ModelSettings

    params = RigParams()
    if linear_spring:  # no kinks at |z1 - z2| = a, which no fixed-step scheme steps over smoothly
        params = params.replace(susp_extra_stiffness=0.0)
    control_dt = 0.01
    excitation = band_limited_noise(settle + duration + control_dt, 5.0, DEFAULT_ROAD_RMS, 0,
                                    params.support_stiffness, nyquist_limit=0.5 / control_dt)
    n_settle, n_record = round(settle / control_dt), round(duration / control_dt)
    vmax = params.actuator.max_voltage

    def series(backend, method):
        out, _, diverged = simulate(backend, make_controller(method, params), vmax,
                                    n_settle, n_record)
        if diverged is not None:
            raise RuntimeError(f"{method}: diverged: {diverged}")
        return out["body_disp"]

    errors: dict = {}
    for method in methods:
        reference = series(Ode3Dof(excitation, params, rtol=rtol), method)
        scale = rms(reference)
        for integrator in integrators:
            for h in steps:
                settings = ModelSettings(timestep=h, integrator=integrator)
                with callbacks.installed("compiled"):
                    z1 = series(MujocoRig(excitation, params, settings), method)
                error = float(rms(z1 - reference) / scale)
                errors[(method, integrator, h)] = error
                print(f"  {method} {integrator:12s} {h * 1e3:6.4g} ms  {error:.3e}",
                      file=sys.stderr, flush=True)
    return errors


def _table(errors: dict, methods, integrators, steps) -> str:
    lines = ["| method | integrator | " + " | ".join(f"{h * 1e3:g} ms" for h in steps)
             + " | orders |", "|---" * (len(steps) + 3) + "|"]
    for method in methods:
        for integrator in integrators:
            e = [errors[(method, integrator, h)] for h in steps]
            orders = [math.log(e[i] / e[i + 1]) / math.log(steps[i] / steps[i + 1])
                      for i in range(len(steps) - 1)]
            lines.append(f"| {method} | {integrator} | " + " | ".join(f"{x:.2e}" for x in e)
                         + " | " + ", ".join(f"{p:.2f}" for p in orders) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="Error of the MuJoCo rig against the 3-DOF ODE for several steps and "
        "integrators, and the convergence orders.")
    parser.add_argument("--methods", nargs="+", default=["A", "C", "D"])
    parser.add_argument("--integrators", nargs="+", default=list(INTEGRATORS),
                        choices=INTEGRATORS)
    parser.add_argument("--steps", nargs="+", type=float, default=list(STEPS),
                        help="physics steps [s], coarse to fine")
    parser.add_argument("--duration", type=float, default=10.0, help="record [s]")
    parser.add_argument("--settle", type=float, default=2.0, help="settling run [s]")
    parser.add_argument("--rtol", type=float, default=1e-11, help="the ODE's DOP853 rtol")
    parser.add_argument("--linear-spring", action="store_true",
                        help="k1' = 0: a linear suspension spring, without the kinks at +-a")
    parser.add_argument("--json", metavar="PATH", help="also write the errors as JSON")
    args = parser.parse_args(argv)
    steps = sorted(args.steps, reverse=True)
    measuring = measurement_start()
    errors = _runs(args.methods, args.integrators, steps, args.duration, args.settle,
                   args.rtol, args.linear_spring)
    print(_table(errors, args.methods, args.integrators, steps))
    if args.json:
        from onewheel_mj.outputs import measured_on, write_json

        rows = [{"method": k[0], "integrator": k[1], "timestep": k[2], "z1_error": v}
                for k, v in errors.items()]
        write_json(args.json, {"measured_on": measured_on(measuring), "rtol": args.rtol,
                               "duration": args.duration, "linear_spring": args.linear_spring,
                               "settle": args.settle, "errors": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
