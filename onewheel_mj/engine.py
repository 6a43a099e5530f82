"""The batched closed loop: many MuJoCo runs advanced together, sample by sample.

:func:`simulate_batch` is :func:`onewheel_mj.runner.simulate` for a
:class:`~onewheel_mj.backends.batched.BatchedRig`: each 10 ms sample it reads every rig's
sensors as (n,) arrays, calls each controller once for all the rigs it drives, saturates,
records, and advances the batch by one ``Batch.rollout``. A rig whose controller output
is not finite, or whose state becomes invalid, is stopped there with its
:class:`~onewheel_mj.backends.base.Divergence` and the series it recorded; the others run
to the end.

Bit for bit the same as one run at a time: the batch steps each simulation as an
``mj_step`` loop does, and the controllers' arithmetic works row by row in a fixed order
(no matrix products whose rounding depends on the batch size), so a rig's numbers do not
depend on which rigs share its batch, nor on whether it runs alone.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from onewheel_mj.backends.base import SENSOR_FIELDS, Divergence, SensorReading
from onewheel_mj.controllers.base import Controller

if TYPE_CHECKING:  # the batch loads MuJoCo: imported by whoever builds one
    from onewheel_mj.backends.batched import BatchedRig

SERIES = (
    "t", "body_acc", "body_vel", "body_disp", "wheel_disp", "table_disp",
    "susp_defl", "tyre_defl", "road", "force", "valve_voltage",
)
EXTRA_SERIES = ("wheel_acc", "wheel_vel", "road_hat", "fuzzy_s", "valve_command")
# The sensor fields, in the order of SensorReading (BatchedRig.sensors' rows).
_READ = SENSOR_FIELDS
# What the loop computes per sample, besides the sensors.
_LOOP = ("valve_voltage", "valve_command", "road_hat", "fuzzy_s", "force")


@dataclass
class RigOutcome:
    """What one rig of a batch recorded: the runner's ``simulate`` triple."""

    series: dict[str, np.ndarray]
    saturated: int
    divergence: Divergence | None


def _rows(reading: SensorReading, rows: np.ndarray | None) -> SensorReading:
    if rows is None:
        return reading
    return SensorReading.from_rows(reading.time, reading.matrix[:, rows])


def _series(times: np.ndarray, sensors: np.ndarray, loop: np.ndarray,
            road: np.ndarray) -> dict[str, np.ndarray]:
    """One rig's named series from its (samples, 7) sensors and (samples, 5) loop values;
    the differences computed elementwise as the one-rig loop computes them per sample."""
    out = {"t": times.copy()}
    out.update({name: sensors[:, c].copy() for c, name in enumerate(_READ)})
    out.update({name: loop[:, c].copy() for c, name in enumerate(_LOOP)})
    out["road"] = road.copy()
    out["susp_defl"] = out["body_disp"] - out["wheel_disp"]
    out["tyre_defl"] = out["wheel_disp"] - road
    return {name: out[name] for name in (*SERIES, *EXTRA_SERIES)}


def _fill(series: dict, j: int, time: float, sensors: np.ndarray, loop: np.ndarray,
          road: float) -> None:
    series["t"][j] = time
    for c, name in enumerate(_READ):
        series[name][j] = sensors[c]
    for c, name in enumerate(_LOOP):
        series[name][j] = loop[c]
    series["road"][j] = road
    series["susp_defl"][j] = sensors[4] - sensors[5]
    series["tyre_defl"][j] = sensors[5] - road


def simulate_batch(
    rig: BatchedRig,
    controllers: Sequence[tuple[Controller, np.ndarray | None]],
    n_settle: int,
    n_record: int,
    progress: Callable[[int, int], None] | None = None,
    on_record: Callable[[int, dict], None] | None = None,
) -> list[RigOutcome]:
    """Drive every rig of ``rig`` for ``n_settle + n_record`` samples.

    Parameters
    ----------
    rig : BatchedRig
        The batch (its excitations already precomputed).
    controllers : sequence of (controller, rows)
        Each controller with the rigs it drives (an index array, or None for all of
        them); every rig belongs to exactly one. A controller is called with (len(rows),)
        arrays and returns as many voltages.
    progress : callable, optional
        ``progress(k, n)`` after every sample.
    on_record : callable, optional
        ``on_record(j, series)`` after every recorded sample j, with rig 0's series
        (filled up to index j): for a batch of one, the runner's live streaming.

    Returns
    -------
    list of RigOutcome
        Per rig, in order: the recorded series (cut to what was recorded if it diverged),
        the saturated samples of the record and the divergence (None if it completed).
    """
    n = rig.n
    # per recorded sample: the sensors (as read) and what the loop computed, one row each
    sensors = np.full((n_record, len(_READ), n), np.nan)
    loop = np.full((n_record, len(_LOOP), n), np.nan)
    live_view = on_record is not None
    if live_view:  # rig 0's series, filled sample by sample
        first = {name: np.full(n_record, np.nan) for name in (*SERIES, *EXTRA_SERIES)}
    rig.reset()
    for controller, _ in controllers:
        controller.reset()
    applied = [getattr(c, "applied", None) for c, _ in controllers]
    tells = [(tell, rows) for (_, rows), tell in zip(controllers, applied, strict=True)
             if tell is not None]
    # samples each rig recorded: all of them, unless it stops (set when it does)
    n_done = np.full(n, n_record, dtype=np.int64)
    divergence: list[Divergence | None] = [None] * n
    max_voltage = rig.max_voltage
    min_voltage = -max_voltage
    total = n_settle + n_record
    sample_times = [rig.time_of(k) for k in range(total)]
    drivers = [(c.step, c, rows, slice(None) if rows is None else rows)
               for c, rows in controllers]
    read, advance, cylinder_force = rig.sensors, rig.advance, rig.cylinder_force
    from_rows = SensorReading.from_rows

    def stopped(i: int, record: Divergence, k: int, recorded: bool) -> None:
        divergence[i] = record
        n_done[i] = min(max(k - n_settle + recorded, 0), n_record)

    for k in range(total):
        time = sample_times[k]
        j = k - n_settle
        # read into the record (a new array while settling: a controller may keep a reading)
        measured = read(sensors[j] if j >= 0 else None)
        reading = from_rows(time, measured)
        # row[1] the command, row[0] the voltage (new arrays while settling, as the record's
        # rows are: a controller may keep what it is told)
        row = loop[j] if j >= 0 else np.empty((len(_LOOP), n))
        command = row[1]
        for step, controller, rows, where in drivers:
            command[where] = step(reading if rows is None else _rows(reading, rows))
            if j >= 0:  # what the controller estimated, as it says after its step
                row[2, where] = getattr(controller, "road_estimate", np.nan)
                row[3, where] = getattr(controller, "fuzzy_variable", np.nan)
        # every command finite if its sum of squares is (an overflow to inf only sends it
        # to the exact test, which then finds nothing)
        if not np.vdot(command, command) < np.inf and np.count_nonzero(
                np.isfinite(command)) != n:
            for i in np.flatnonzero(~np.isfinite(command) & rig.active):
                stopped(i, Divergence(time, "valve_voltage", float(command[i]),
                                      "controller output not finite"), k, recorded=False)
                rig.stop(i)
            if not rig.active.any():
                break
        voltage = row[0]  # the command saturated, in place
        np.minimum(np.maximum(command, min_voltage, out=voltage), max_voltage, out=voltage)
        for tell, rows in tells:
            tell(voltage if rows is None else voltage[rows])
        if j >= 0:
            row[4] = cylinder_force()
            if live_view:
                _fill(first, j, time, sensors[j, :, 0], row[:, 0], rig.road()[0])
                on_record(j, first)
        if progress is not None:
            progress(k + 1, total)
        failed = advance(voltage, saturated=True)
        if failed:
            for i, record in failed:
                stopped(i, record, k, recorded=True)
            if not rig.active.any():
                break
    # the saturated samples of each rig's record (a stopped rig's: before it stopped)
    over = np.abs(loop[:, 1, :]) > max_voltage
    saturated = [int(np.count_nonzero(over[:n_done[i], i])) for i in range(n)]
    times = np.array([rig.time_of(n_settle + j) for j in range(n_record)])
    roads = rig.roads[:, n_settle:n_settle + n_record]
    outcomes = []
    for i in range(n):
        series = _series(times, sensors[:, :, i], loop[:, :, i], roads[i])
        if divergence[i] is not None:
            series = {name: values[:n_done[i]].copy() for name, values in series.items()}
        outcomes.append(RigOutcome(series, saturated[i], divergence[i]))
    return outcomes
