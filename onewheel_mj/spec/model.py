"""The MuJoCo rig's options in a run spec: :class:`ModelSettings` and its validators.

:class:`ModelSettings` with the rig's :class:`~onewheel_mj.params.RigParams` is what
:func:`onewheel_mj.model.build_model` compiles; the checks that need the rig too (the dead
time in whole physics steps, the friction mode's parameters) are the run spec's
(:class:`onewheel_mj.spec.RunSpec`) and the model builder's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from onewheel_mj.friction import FrictionConfig, NoFriction
from onewheel_mj.params import ParameterError
from onewheel_mj.spec.common import CONTROL_DT, build, choice, is_number, json_object

MIN_TIMESTEP = 1e-4  # s; the MJCF's history buffer is sized for it
MAX_TIMESTEP = 5e-3  # s; above 5/3 ms for screening only (docs/verification.md, the frontier)
AUTO = "auto"  # the default step: the coarsest 10 ms / n, n >= 6, that the dead time fills
# 5/3 ms: the coarsest step of the frontier (docs/verification.md) that keeps every method
# within 0.1 % of RMS z1 against the ODE and moves no reproduce cell by 0.1 seed standard
# error; 2.5 ms fails the first.
MAX_AUTO_TIMESTEP = CONTROL_DT / 6
AUTO_FINEST_N = 10  # the auto step's finest: 1 ms, the default before it
# MuJoCo's integrators by name (onewheel_mj.model maps each to its mjtIntegrator).
INTEGRATORS = ("implicitfast", "RK4", "Euler")
SPRINGS = ("callback", "native")
ACTUATORS = ("callback", "bare")
CALLBACK_IMPLEMENTATIONS = ("compiled", "python")
# MuJoCo solver options a study may change (spec.option fields); enums by name.
SOLVER_OPTIONS = {
    "impratio": float, "noslip_iterations": int, "noslip_tolerance": float,
    "iterations": int, "tolerance": float, "cone": str, "solver": str,
}
SOLVER_CHOICES = {"cone": ("elliptic", "pyramidal"), "solver": ("newton", "cg", "pgs")}


def check_solver(solver) -> tuple:
    """Validated MuJoCo solver options (see :data:`SOLVER_OPTIONS`) as sorted pairs."""
    items = solver.items() if isinstance(solver, dict) else (solver or ())
    out = {}
    for key, value in items:
        if key not in SOLVER_OPTIONS:
            raise ParameterError(f"unknown solver option {key!r}; choose from "
                                 f"{', '.join(SOLVER_OPTIONS)}")
        kind = SOLVER_OPTIONS[key]
        if kind is str:
            choices = SOLVER_CHOICES[key]
            if str(value).lower() not in choices:
                raise ParameterError(f"solver option {key}={value!r}: choose one of "
                                     f"{', '.join(choices)}")
            out[key] = str(value).lower()
        elif kind is int:
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= 0):
                raise ParameterError(f"solver option {key} must be an integer >= 0, got {value!r}")
            out[key] = value
        else:
            if not (is_number(value) and value > 0):
                raise ParameterError(f"solver option {key} must be a finite number > 0, "
                                     f"got {value!r}")
            out[key] = float(value)
    return tuple(sorted(out.items()))


def check_timestep(timestep: float) -> None:
    """The physics step must lie in [0.1, 5] ms and divide the 10 ms control step."""
    if not (is_number(timestep) and MIN_TIMESTEP - 1e-15 <= timestep <= MAX_TIMESTEP + 1e-15):
        raise ParameterError(
            f"timestep must be between {MIN_TIMESTEP} and {MAX_TIMESTEP} s, got {timestep!r}"
        )
    ratio = CONTROL_DT / timestep
    if abs(ratio - round(ratio)) > 1e-6:
        raise ParameterError(f"timestep {timestep!r} s must divide the 10 ms control step "
                             f"into whole steps")


def physics_step(timestep: float | str, dead_time: float,
                 max_step: float | None = None) -> float:
    """The physics step of a rig with valve dead time ``dead_time``: ``timestep``, or for
    ``"auto"`` (the default) the coarsest 10 ms / n, n = 6..10 (5/3 ms down to 1 ms, the
    former default), of which the dead time is a whole number, and at most ``max_step`` (a
    friction mode's own limit: contact's 1 ms): 5/3 ms for the paper's 35 ms or 20 ms,
    1.25 ms for 12.5 or 22.5 ms, 1 ms for 12, 21 or 32 ms. A dead time that none of them
    divides is refused, as it was at the former 1 ms default: give the timestep."""
    if timestep != AUTO:
        return timestep
    if not (is_number(dead_time) and dead_time >= 0):
        raise ParameterError(f"actuator.dead_time must be a finite number >= 0, got "
                             f"{dead_time!r}")
    coarsest = MAX_AUTO_TIMESTEP if max_step is None else min(MAX_AUTO_TIMESTEP, max_step)
    for n in range(math.ceil(CONTROL_DT / coarsest - 1e-9), AUTO_FINEST_N + 1):
        ratio = dead_time / (CONTROL_DT / n)
        if abs(ratio - round(ratio)) <= 1e-6:
            return CONTROL_DT / n
    raise ParameterError(f"actuator.dead_time {dead_time!r} s must be a whole number of "
                         f"timesteps: with the auto timestep, of 10 ms / n for n = "
                         f"{math.ceil(CONTROL_DT / coarsest - 1e-9)}..{AUTO_FINEST_N}; give "
                         f"--timestep (e.g. 0.0001)")


def validate_timestep(timestep: float | str, dead_time: float,
                      max_step: float | None = None) -> None:
    """:func:`check_timestep`, and the valve's dead time must be a whole number of physics
    steps (the rig's: checked where the rig is known, by the run spec and the model builder).
    ``"auto"`` is resolved first (:func:`physics_step`; ``max_step``: the friction mode's
    limit)."""
    timestep = physics_step(timestep, dead_time, max_step)
    check_timestep(timestep)
    ratio = dead_time / timestep
    if abs(ratio - round(ratio)) > 1e-6:
        raise ParameterError(f"actuator.dead_time {dead_time!r} s must be a whole number of "
                             f"timesteps ({timestep!r} s)")


@dataclass(frozen=True)
class ModelSettings:
    """The MuJoCo rig's options: friction mode, physics step, integrator, solver, variants:
    with the rig's parameters, everything that selects a compiled model (``callbacks`` only
    selects who runs its callbacks).

    ``spring`` and ``actuator`` select implementations of the extra spring stiffness and of
    the valve (see :mod:`onewheel_mj.model`); ``callbacks`` which implementation of the
    MuJoCo callbacks runs them (both give identical numbers). The ODE backends take none
    of these: a spec for them keeps the defaults (friction ``none``).
    """

    friction: FrictionConfig = NoFriction()
    # "auto": 5/3 ms for the paper's 35 ms dead time (physics_step), RK4 there 0.015-0.095 %
    # of RMS z1 off the ODE in closed loop (at 1 ms 0.001-0.018 %; implicitfast at 0.5 ms:
    # 2.0-2.1 %; docs/verification.md, scripts/frontier_physics.py).
    timestep: float | str = AUTO
    integrator: str = "RK4"
    # MuJoCo solver options, e.g. {"impratio": 100}; stored as sorted (name, value) pairs so
    # that the settings stay hashable.
    solver: tuple = ()
    spring: str = "callback"
    actuator: str = "callback"
    callbacks: str = "compiled"
    # Suspension bump stops at +-susp_travel of z1 - z2 [m] (a tendon limit); None: none,
    # the paper's rig (its travel is not given).
    susp_travel: float | None = None

    def step(self, dead_time: float) -> float:
        """The physics step for a valve dead time (:func:`physics_step`, with the friction
        mode's own limit)."""
        return physics_step(self.timestep, dead_time, self.friction.max_auto_step)

    def __post_init__(self) -> None:
        if not isinstance(self.friction, FrictionConfig):
            raise ParameterError(f"model.friction must be a FrictionConfig, got "
                                 f"{type(self.friction).__name__}")
        object.__setattr__(self, "solver", check_solver(self.solver))
        if self.timestep != AUTO:
            check_timestep(self.timestep)
        choice("integrator", self.integrator, INTEGRATORS)
        choice("spring implementation", self.spring, SPRINGS)
        choice("actuator implementation", self.actuator, ACTUATORS)
        choice("callback implementation", self.callbacks, CALLBACK_IMPLEMENTATIONS)
        check_travel(self.susp_travel)


def check_travel(travel) -> None:
    """The suspension travel: None (no bump stops) or a finite number > 0 m."""
    if travel is not None and not (is_number(travel) and travel > 0):
        raise ParameterError(f"susp_travel must be None (no bump stops) or a finite number "
                             f"> 0 m, got {travel!r}")


def friction_from_dict(data: dict) -> FrictionConfig:
    data = json_object(data, "model.friction")
    try:
        return FrictionConfig.from_dict(data)
    except (ParameterError, TypeError) as exc:  # TypeError: e.g. a list for the mode
        raise ParameterError(f"model.friction: {exc}") from None


def model_from_dict(data: dict) -> ModelSettings:
    data = json_object(data, "model")
    if "friction" in data:
        data["friction"] = friction_from_dict(data["friction"])
    if "solver" in data:
        data["solver"] = check_solver(json_object(data["solver"] or {}, "model.solver"))
    return build(ModelSettings, data, "model")
