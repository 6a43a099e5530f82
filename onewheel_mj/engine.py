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

from onewheel_mj.backends.base import Divergence, SensorReading
from onewheel_mj.controllers.base import Controller

if TYPE_CHECKING:  # the batch loads MuJoCo: imported by whoever builds one
    from onewheel_mj.backends.batched import BatchedRig

SERIES = (
    "t", "body_acc", "body_vel", "body_disp", "wheel_disp", "table_disp",
    "susp_defl", "tyre_defl", "road", "force", "valve_voltage",
)
EXTRA_SERIES = ("wheel_acc", "wheel_vel", "road_hat", "fuzzy_s", "valve_command")
_READ = ("body_acc", "body_vel", "body_disp", "wheel_disp", "table_disp", "wheel_acc",
         "wheel_vel")


@dataclass
class RigOutcome:
    """What one rig of a batch recorded: the runner's ``simulate`` triple."""

    series: dict[str, np.ndarray]
    saturated: int
    divergence: Divergence | None


def _rows(reading: SensorReading, rows: np.ndarray | None) -> SensorReading:
    if rows is None:
        return reading
    return SensorReading(reading.time, *(getattr(reading, f)[rows] for f in
                                         ("body_acc", "wheel_acc", "body_vel", "wheel_vel",
                                          "body_disp", "wheel_disp", "table_disp")))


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
    names = (*SERIES, *EXTRA_SERIES)
    rec = {name: np.full((n, n_record), np.nan) for name in names}
    first = {name: values[0] for name, values in rec.items()}
    rig.reset()
    for controller, _ in controllers:
        controller.reset()
    applied = [getattr(c, "applied", None) for c, _ in controllers]
    saturated = np.zeros(n, dtype=np.int64)
    n_done = np.zeros(n, dtype=np.int64)
    divergence: list[Divergence | None] = [None] * n
    command = np.empty(n)
    road_hat = np.full(n, np.nan)
    fuzzy_s = np.full(n, np.nan)
    max_voltage = rig.max_voltage
    total = n_settle + n_record
    for k in range(total):
        reading = rig.read()
        for controller, rows in controllers:
            out = controller.step(_rows(reading, rows))
            where = slice(None) if rows is None else rows
            command[where] = out
            road_hat[where] = getattr(controller, "road_estimate", np.nan)
            fuzzy_s[where] = getattr(controller, "fuzzy_variable", np.nan)
        finite = np.isfinite(command)
        if not finite[rig.active].all():
            for i in np.flatnonzero(~finite & rig.active):
                divergence[i] = Divergence(reading.time, "valve_voltage", float(command[i]),
                                           "controller output not finite")
                rig.active[i] = False
            if not rig.active.any():
                break
        voltage = np.minimum(np.maximum(command, -max_voltage), max_voltage)
        for (_, rows), tell in zip(controllers, applied, strict=True):
            if tell is not None:
                tell(voltage if rows is None else voltage[rows])
        j = k - n_settle
        if j >= 0:
            live = rig.active
            road = rig.road()
            r = rec
            r["t"][:, j] = reading.time
            for name in _READ:
                r[name][:, j] = getattr(reading, name)
            r["susp_defl"][:, j] = reading.body_disp - reading.wheel_disp
            r["road"][:, j] = road
            r["tyre_defl"][:, j] = reading.wheel_disp - road
            r["force"][:, j] = rig.cylinder_force()
            r["valve_voltage"][:, j] = voltage
            r["valve_command"][:, j] = command
            r["road_hat"][:, j] = road_hat
            r["fuzzy_s"][:, j] = fuzzy_s
            saturated += live & (np.abs(command) > max_voltage)
            n_done[live] = j + 1
            if on_record is not None:
                on_record(j, first)
        if progress is not None:
            progress(k + 1, total)
        for i, record in rig.advance(voltage):
            divergence[i] = record
        if not rig.active.any():
            break
    outcomes = []
    for i in range(n):
        series = {name: values[i] for name, values in rec.items()}
        if divergence[i] is not None:
            series = {name: values[:n_done[i]].copy() for name, values in series.items()}
        else:
            series = {name: values.copy() for name, values in series.items()}
        outcomes.append(RigOutcome(series, int(saturated[i]), divergence[i]))
    return outcomes
