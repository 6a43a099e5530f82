"""Method D's fused compiled step (kernels.observer_controller_step) gives the numpy
reference code's numbers bit for bit on readings of every shape the controller takes:
floats (the dm-control task), a (n,) batch (the engine) and a (2, 3) batch, with and
without the voltage actually applied being reported."""

import numpy as np
import pytest

from onewheel_mj.backends.base import SENSOR_FIELDS, SensorReading
from onewheel_mj.controllers import kernels
from onewheel_mj.controllers.compensator import CompensatorParams
from onewheel_mj.controllers.methods import FuzzyController
from onewheel_mj.controllers.observer import ObserverParams
from onewheel_mj.params import RigParams


def _steps(shape, report_applied, from_rows=False):
    rng = np.random.default_rng(5)
    controller = FuzzyController(RigParams(), "D", compensator=CompensatorParams(),
                                 observer=ObserverParams())
    scale = np.array([3.0, 30.0, 0.1, 0.3, 0.01, 0.01, 0.01])
    out = []
    for k in range(40):
        values = rng.standard_normal((len(SENSOR_FIELDS), *shape)) * scale.reshape(
            -1, *(1,) * len(shape))
        fields = [float(v) for v in values] if shape == () else list(values)
        reading = (SensorReading.from_rows(0.01 * k, values) if from_rows
                   else SensorReading(0.01 * k, *fields))
        voltage = controller.step(reading)
        if report_applied and k % 3:
            controller.applied(np.clip(voltage, -2.0, 2.0))
        out.append(np.array([voltage, controller.road_estimate, controller.fuzzy_variable],
                            dtype=float))
    return np.ascontiguousarray(out).view(np.int64)


@pytest.mark.parametrize("shape", [(), (1,), (4,), (2, 3)])
@pytest.mark.parametrize("report_applied", [True, False])
def test_the_fused_step_is_the_numpy_step_bit_for_bit(monkeypatch, shape, report_applied):
    monkeypatch.setattr(kernels, "ENABLED", False)
    reference = _steps(shape, report_applied)
    monkeypatch.setattr(kernels, "ENABLED", True)
    np.testing.assert_array_equal(_steps(shape, report_applied), reference)


@pytest.mark.parametrize("shape", [(1,), (4,)])
@pytest.mark.parametrize("report_applied", [True, False])
def test_the_engine_s_rows_step_is_the_numpy_step_bit_for_bit(monkeypatch, shape,
                                                              report_applied):
    """Readings made as the engine makes them (SensorReading.from_rows: the sensors as one
    (7, n) array) take the one-array kernel after the first sample, with the same bits."""
    monkeypatch.setattr(kernels, "ENABLED", False)
    reference = _steps(shape, report_applied)
    monkeypatch.setattr(kernels, "ENABLED", True)
    calls = []
    rows_step = kernels.observer_controller_rows_step
    monkeypatch.setattr(kernels, "observer_controller_rows_step",
                        lambda *args: (calls.append(1), rows_step(*args)))
    np.testing.assert_array_equal(_steps(shape, report_applied, from_rows=True), reference)
    assert len(calls) == 39  # every sample after the first


def test_a_reading_from_rows_equals_the_reading_made_field_by_field():
    rows = np.random.default_rng(1).standard_normal((len(SENSOR_FIELDS), 3))
    reading = SensorReading.from_rows(0.25, rows)
    usual = SensorReading(0.25, *rows)
    for name in ("time", *SENSOR_FIELDS):
        assert np.array_equal(getattr(reading, name), getattr(usual, name)), name
    assert reading.matrix is rows and SensorReading(0.25, *rows).matrix is None
    with pytest.raises(AttributeError):  # as frozen as the usual one
        reading.body_acc = rows[1]
