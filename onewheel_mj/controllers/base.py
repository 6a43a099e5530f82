"""The controller interface shared by every backend and the dm-control task.

A controller is a small object sampled every 10 ms:

    controller.reset()
    valve_voltage = controller.step(reading)   # SensorReading -> volts

``reading`` fields may be floats or numpy arrays with a leading batch axis;
a controller must then return an array of valve voltages of the same shape
(one object steps a whole batch of rigs). Controllers return the *commanded*
voltage; the runner saturates it to the valve's range and tells the
controller what was applied through :meth:`Controller.applied`, if it has it.

Optional attributes read by the runner and the Rerun logger after each step:
``road_estimate`` (an observer's estimate of w [m], or NaN) and
``fuzzy_variable`` (the normalised fuzzy input s, or NaN).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from onewheel_mj.backends.base import SensorReading
from onewheel_mj.params import ParameterError


@runtime_checkable
class Controller(Protocol):
    name: str

    def reset(self) -> None: ...

    def step(self, reading: SensorReading) -> float | np.ndarray: ...


def _like(reading: SensorReading, value: float) -> float | np.ndarray:
    """``value`` shaped like the reading's signals (scalar or batch)."""
    shape = np.shape(reading.body_acc)
    return float(value) if shape == () else np.full(shape, float(value))


class Passive:
    """Method A: the valve stays shut, v = 0."""

    name = "A"
    road_estimate = float("nan")
    fuzzy_variable = float("nan")

    def reset(self) -> None:
        pass

    def step(self, reading: SensorReading) -> float | np.ndarray:
        return _like(reading, 0.0)


class ConstantVoltage:
    """Open loop: a constant valve voltage from ``t_on`` on (a step input when t_on > 0)."""

    road_estimate = float("nan")
    fuzzy_variable = float("nan")

    def __init__(self, voltage: float, t_on: float = 0.0) -> None:
        if not (np.isfinite(voltage) and np.isfinite(t_on)):
            raise ParameterError(
                f"constant valve voltage and t_on must be finite, got {voltage!r}, {t_on!r}"
            )
        self.voltage, self.t_on = float(voltage), float(t_on)
        self.name = f"const{self.voltage:g}V"

    def reset(self) -> None:
        pass

    def step(self, reading: SensorReading) -> float | np.ndarray:
        on = reading.time >= self.t_on - 1e-12
        return _like(reading, self.voltage if on else 0.0)
