"""The friction models' limits: how a mass held by friction below its sliding force creeps
(MuJoCo's friction is a soft constraint: no true stiction), per friction model and solver
setting (``onewheel compare --limits``)."""

from __future__ import annotations

import dataclasses

import numpy as np

from onewheel_mj.excitation import zero_force
from onewheel_mj.experiments.compare.variants import DEFAULT_MU, check_number, check_solver
from onewheel_mj.params import FrictionConfig, ParameterError
from onewheel_mj.runner import run
from onewheel_mj.spec import ControllerSpec, CustomExcitation, RunSpec

LIMIT_CASES = (
    ("none", {}), ("coulomb", {}), ("coulomb", {"noslip_iterations": 10}),
    ("contact", {}), ("contact", {"impratio": 10}), ("contact", {"impratio": 100}),
    ("contact", {"noslip_iterations": 10}),
    ("contact", {"cone": "pyramidal", "noslip_iterations": 10}),
)


def creep(mode: str, level: float = 10.0, fraction: float = 0.7, seconds: float = 3.0,
          mu: float = DEFAULT_MU, solver: dict | None = None,
          spec: RunSpec | None = None) -> dict:
    """How far a rig held by friction slides under a steady force below its friction level.

    No excitation; from t = 0 a constant valve voltage gives a steady cylinder force
    ``fraction * level`` between body and wheel (its step response peaks 16 % higher, still
    below ``level`` for fraction <= 0.85). With ideal Coulomb friction nothing moves. Returns
    the suspension deflection as a fraction of the frictionless equilibrium u / k1 at 0.5, 1
    and ``seconds`` s, and the mean creep rate between 0.5 and 1 s [m/s]. ``spec`` gives the
    rig and its MuJoCo options (timestep, integrator, callbacks); friction, solver,
    controller and excitation are set here.
    """
    spec = spec or RunSpec()
    params = spec.rig
    check_number(level, "friction level [N]", strict=True)
    if not 0 < fraction < 1:
        raise ParameterError(f"fraction must lie in (0, 1), got {fraction!r}")
    force = fraction * level
    voltage = force / params.actuator.force_per_volt
    solver = check_solver(solver)
    model = dataclasses.replace(spec.model, friction=FrictionConfig.from_level(mode, level, mu=mu),
                                solver=solver)
    held = spec.replace(
        backend="mujoco", model=model, settle=0.0, duration=seconds,
        excitation=CustomExcitation(zero_force(seconds + 0.01, params.support_stiffness)),
        controller=ControllerSpec("const", {"voltage": voltage}),
    )
    result = run(held)
    d = result.series["susp_defl"]
    t = result.series["t"]
    free = force / params.susp_stiffness  # inside the soft zone for force < k1 a = 9.5 N

    def at(time: float) -> float:
        return float(d[int(np.argmin(np.abs(t - time)))])

    return {
        "mode": mode, "level": level, "force": force, "solver": solver or None,
        "timestep": spec.physics_step, "free_deflection": free,
        "deflection_fraction": {"0.5": at(0.5) / free, "1": at(1.0) / free,
                                f"{seconds:g}": float(d[-1]) / free},
        "creep_rate": (at(1.0) - at(0.5)) / 0.5,
        "wall_time": result.wall_time,
    }


def limits(level: float = 10.0, mu: float = DEFAULT_MU, seconds: float = 3.0,
           spec: RunSpec | None = None) -> list[dict]:
    """:func:`creep` for each friction model and solver setting of :data:`LIMIT_CASES`, on
    the rig and MuJoCo options of ``spec``."""
    return [creep(mode, level, mu=mu, solver=solver, seconds=seconds, spec=spec)
            for mode, solver in LIMIT_CASES]
