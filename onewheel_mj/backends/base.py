"""What every simulation backend offers the runner and the controllers.

A backend simulates the rig (MuJoCo, or an ODE integrated by scipy) and is
driven one controller sample (10 ms) at a time:

    backend.reset()
    reading = backend.read()           # sensors S1-S7 at the current instant
    backend.advance(valve_voltage)     # hold the voltage for one control step

The controller sees only :class:`SensorReading`; the runner also records
:meth:`Backend.truth` (road input, actuator force) for the performance index.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Protocol

import numpy as np

SENSOR_FIELDS = (
    "body_acc",  # S1, accelerometer on the body, z1'' [m/s^2]
    "wheel_acc",  # S2, accelerometer on the wheel, z2'' [m/s^2]
    "body_vel",  # S3, velocity sensor on the body, z1' [m/s]
    "wheel_vel",  # S4, velocity sensor on the wheel, z2' [m/s]
    "body_disp",  # S5, linear encoder, z1 [m]
    "wheel_disp",  # S6, linear encoder, z2 [m]
    "table_disp",  # S7, linear encoder, z3 [m]
)


@dataclass(frozen=True)
class SensorReading:
    """The rig's sensors at one sample instant (scalars, or arrays with a leading batch axis)."""

    time: float
    body_acc: float | np.ndarray
    wheel_acc: float | np.ndarray
    body_vel: float | np.ndarray
    wheel_vel: float | np.ndarray
    body_disp: float | np.ndarray
    wheel_disp: float | np.ndarray
    table_disp: float | np.ndarray

    def as_dict(self) -> dict[str, float | np.ndarray]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


class SimulationDiverged(RuntimeError):
    """The simulation blew up; ``time`` and ``quantity`` say when and what."""

    def __init__(self, time: float, quantity: str, value: float, reason: str = "") -> None:
        self.time, self.quantity, self.value = time, quantity, value
        why = f" ({reason})" if reason else ""
        super().__init__(
            f"simulation diverged at t = {time:.3f} s: {quantity} = {value:.3g}{why}"
        )


# A rig displacement beyond this is not physical (the springs are mm-scale): call it divergence.
DIVERGENCE_LIMIT = 1.0  # m


def check_finite(time: float, values: dict[str, float]) -> None:
    """Raise :class:`SimulationDiverged` for a non-finite or absurd displacement."""
    for name, value in values.items():
        if not np.isfinite(value):
            raise SimulationDiverged(time, name, float(value), "not finite")
        if name.endswith("_disp") and abs(value) > DIVERGENCE_LIMIT:
            raise SimulationDiverged(
                time, name, float(value), f"beyond +-{DIVERGENCE_LIMIT} m"
            )


class Backend(Protocol):
    """A simulated rig driven at the controller's sampling interval."""

    name: str
    control_dt: float

    @property
    def time(self) -> float: ...

    def reset(self) -> None:
        """Back to rest (static equilibrium, actuator at zero, time 0)."""

    def read(self) -> SensorReading:
        """Sensors S1-S7 at the current instant."""

    def truth(self) -> dict[str, float]:
        """Quantities the rig's sensors do not give: ``road`` w [m], ``force`` u [N] applied."""

    def advance(self, valve_voltage: float) -> None:
        """Hold ``valve_voltage`` [V] (already saturated) for one control step."""
