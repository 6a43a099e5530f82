"""The rig's physical parameters: one source of truth for the MJCF and the ODE.

Every number defaults to the paper's value (../shared/SPEC.md sections 1-2).
SI units throughout; the valve voltage is in volts.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np


class ParameterError(ValueError):
    """A parameter has an invalid value; the message names it."""


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _check_positive(owner: str, name: str, value: float) -> None:
    if not (_is_number(value) and value > 0):
        raise ParameterError(f"{owner}.{name} must be a finite number > 0, got {value!r}")


def _check_nonnegative(owner: str, name: str, value: float) -> None:
    if not (_is_number(value) and value >= 0):
        raise ParameterError(f"{owner}.{name} must be a finite number >= 0, got {value!r}")


@dataclass(frozen=True)
class ActuatorParams:
    """Pneumatic cylinder: valve voltage -> dead time -> 2nd-order filter -> force.

    ``u = force_per_volt * y``, ``y = wn^2 / (s^2 + 2 zeta wn s + wn^2) * v(t - dead_time)``.
    """

    dead_time: float = 0.035  # s; Reference: SPEC 2, exp(-0.035 s)
    natural_freq: float = 30.0  # rad/s; Reference: SPEC 2, 900 = 30^2
    damping_ratio: float = 0.5  # -; Reference: SPEC 2, 30 s = 2 * 0.5 * 30 s
    force_per_volt: float = 77.0  # N/V; Reference: SPEC 2, u = 77.0 y
    max_voltage: float = 10.0  # V; valve saturation, symmetric (our documented choice)

    def __post_init__(self) -> None:
        _check_nonnegative("ActuatorParams", "dead_time", self.dead_time)
        for name in ("natural_freq", "damping_ratio", "force_per_volt", "max_voltage"):
            _check_positive("ActuatorParams", name, getattr(self, name))


@dataclass(frozen=True)
class RigParams:
    """Masses, springs and damper of the one-wheel car rig (quarter car).

    Attributes follow the paper's symbols with readable names:
    ``body_mass`` m1 (sprung), ``wheel_mass`` m2 (unsprung), ``table_mass`` m3,
    ``susp_stiffness`` k1, ``susp_extra_stiffness`` k1', ``soft_zone`` a,
    ``susp_damping`` c, ``tyre_stiffness`` k2', ``support_stiffness`` K.
    """

    body_mass: float = 46.16  # kg; Reference: SPEC 1, m1
    wheel_mass: float = 13.4  # kg; Reference: SPEC 1, m2
    table_mass: float = 1.28  # kg; Reference: SPEC 1, m3
    susp_stiffness: float = 6.8e3  # N/m; Reference: SPEC 1, k1
    susp_extra_stiffness: float = 20.0e3  # N/m; Reference: SPEC 1, k1'
    soft_zone: float = 1.4e-3  # m; Reference: SPEC 1, a
    susp_damping: float = 400.0  # N s/m; Reference: SPEC 1, c
    tyre_stiffness: float = 100.0e3  # N/m; Reference: SPEC 1, k2'
    support_stiffness: float = 100.0e3  # N/m; Reference: SPEC 1, K
    actuator: ActuatorParams = field(default_factory=ActuatorParams)

    def __post_init__(self) -> None:
        for name in (
            "body_mass",
            "wheel_mass",
            "table_mass",
            "susp_stiffness",
            "tyre_stiffness",
            "support_stiffness",
        ):
            _check_positive("RigParams", name, getattr(self, name))
        for name in ("susp_extra_stiffness", "soft_zone", "susp_damping"):
            _check_nonnegative("RigParams", name, getattr(self, name))
        if not isinstance(self.actuator, ActuatorParams):
            raise ParameterError(
                f"RigParams.actuator must be an ActuatorParams, got {type(self.actuator).__name__}"
            )

    @property
    def reduced_tyre_stiffness(self) -> float:
        """k2 = k2' K / (k2' + K): tyre and support springs in series (reduced 2-DOF model)."""
        return self.tyre_stiffness * self.support_stiffness / (
            self.tyre_stiffness + self.support_stiffness
        )

    def replace(self, **changes: float) -> RigParams:
        """A copy with some fields changed; ``actuator.dead_time=...`` keys reach the actuator."""
        actuator_changes = {
            k.split(".", 1)[1]: v for k, v in changes.items() if k.startswith("actuator.")
        }
        rig_changes = {k: v for k, v in changes.items() if not k.startswith("actuator.")}
        unknown = [k for k in rig_changes if k not in _field_names(RigParams)] + [
            f"actuator.{k}" for k in actuator_changes if k not in _field_names(ActuatorParams)
        ]
        if unknown:
            raise ParameterError(
                f"unknown parameter {unknown[0]!r}; known: {', '.join(parameter_names())}"
            )
        actuator = dataclasses.replace(self.actuator, **actuator_changes)
        return dataclasses.replace(self, actuator=actuator, **rig_changes)


def susp_spring_force(params: RigParams, susp_defl):
    """Piecewise suspension spring force f(d) [N], d = z1 - z2 (SPEC 1); vectorised.

    Continuous, k1 inside the soft zone |d| <= a and k1 + k1' outside it.
    """
    d = np.asarray(susp_defl, dtype=float)
    k1, k1x, a = params.susp_stiffness, params.susp_extra_stiffness, params.soft_zone
    extra = np.where(d > a, k1x * (d - a), np.where(d < -a, k1x * (d + a), 0.0))
    return k1 * d + extra


def _field_names(cls: type) -> list[str]:
    return [f.name for f in dataclasses.fields(cls)]


def parameter_names() -> list[str]:
    """All names accepted by :meth:`RigParams.replace` (``actuator.*`` for the actuator)."""
    names = [n for n in _field_names(RigParams) if n != "actuator"]
    return names + [f"actuator.{n}" for n in _field_names(ActuatorParams)]


def __getattr__(name: str):
    # FrictionConfig and FRICTION_MODES live in onewheel_mj.friction (which imports this
    # module); they are still importable from here, loaded on first use (no import cycle).
    if name in ("FrictionConfig", "FRICTION_MODES"):
        from onewheel_mj import friction

        return getattr(friction, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
