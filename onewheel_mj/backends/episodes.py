"""Batched rigs that each run their own episode: the physics of the vectorised environment.

:class:`EpisodeRigs` is a :class:`~onewheel_mj.backends.batched.BatchedRig` whose rigs keep
their own sample count, so that one rig can start a new episode (a new excitation, back to
rest) while the others go on: :meth:`EpisodeRigs.restart`. Each rig is stepped as
``BatchedRig`` steps it, which is as :class:`~onewheel_mj.backends.mujoco_rig.MujocoRig`
steps one (bit for bit), whichever rigs share the batch and whenever each one restarted.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from onewheel_mj.backends.base import Divergence
from onewheel_mj.backends.batched import BatchedRig
from onewheel_mj.excitation import Excitation

_NO_STAGE = mujoco.mjtStage.mjSTAGE_NONE


class EpisodeRigs(BatchedRig):
    """N rigs in one batch, each on its own episode of ``n_samples`` samples at most.

    The parameters are :class:`BatchedRig`'s (``excitations``: each rig's first episode).
    ``samples[i]`` counts rig ``i``'s samples since its (re)start; a rig whose episode has
    all its samples, or that became invalid, is stopped until it restarts.
    """

    def __init__(self, models: Sequence[mujoco.MjModel], excitations: Sequence[Excitation],
                 max_voltages: Sequence[float], n_samples: int, **options) -> None:
        super().__init__(models, excitations, max_voltages, n_samples, **options)
        self._all = np.arange(self.n)
        self.samples = np.zeros(self.n, dtype=np.int64)
        self.reset()

    def reset(self) -> None:
        """Every rig back to rest on its current excitation, at sample 0."""
        super().reset()
        self.samples = np.zeros(self.n, dtype=np.int64)

    def restart(self, ids: Sequence[int], excitations: Sequence[Excitation]) -> None:
        """Rigs ``ids`` start a new episode on ``excitations`` (one each): back to rest with
        fe(0) applied, active, at sample 0, as :meth:`BatchedRig.reset` puts a rig."""
        ids = np.asarray(ids, dtype=np.int64)
        if len(ids) != len(excitations):
            raise ValueError("one excitation per restarted rig")
        if not len(ids):
            return
        for i, exc in zip(ids.tolist(), excitations, strict=True):
            self.excitations[i] = exc
            if self._vib_act is None:
                self.forces[i] = self._midpoint_forces_of(exc)
            else:
                self.start_forces[i], self.forces[i] = self._ramp_inputs_of(exc)
            self.roads[i] = self._roads_of(exc)
        self.batch.reset(ids, stage=_NO_STAGE)
        fe0 = [float(self.excitations[i].force(0.0)) for i in ids.tolist()]
        if self._vib_act is None:
            self._ctrl[ids, self._vib] = fe0
        else:  # as BatchedRig.reset: act = fe, ctrl (the slope) set before each step
            self._act[ids, self._vib_act] = fe0
            self._ctrl[ids, self._vib] = 0.0
        self.batch.forward(ids)
        self.active[ids] = True
        self._everyone = bool(self.active.all())
        self.samples[ids] = 0

    def sensors_all(self) -> np.ndarray:
        """(7, n): sensors S1-S7 of every rig as its state is, stopped rigs included."""
        return self._sensordata_by_column.take(self._sensor_columns, 0)

    def road(self) -> np.ndarray:
        """True road input w of every rig at its own sample instant [m]."""
        return self.roads[self._all, self.samples]

    def valve_voltage(self) -> np.ndarray:
        """The voltage held on every rig's valve [V] (after saturation and play)."""
        return self._ctrl[:, self._cyl].copy()

    def _inputs_at(self, k, ids: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """As :meth:`BatchedRig._inputs_at`, ``k`` holding each rig's own sample."""
        starts = self.start_forces if self.start_forces is not None else self.forces[:, :, 0]
        if ids is None:
            return self.forces[self._all, k], starts[self._all, k]
        return self.forces[ids, k[ids]], starts[ids, k[ids]]

    def advance(self, voltages: np.ndarray,
                saturated: bool = False) -> list[tuple[int, Divergence]]:
        """One sample for every active rig, each at its own sample (see
        :meth:`BatchedRig.advance`); returns the rigs that became invalid. A rig that has
        taken its episode's ``n_samples`` samples must restart before it is stepped again."""
        if not self.active.any():
            return []
        if np.any(self.samples[self.active] >= self.n_samples):
            raise RuntimeError("a rig has run its whole episode: restart it first")
        voltages = self._valve_input(voltages, saturated)
        k = self.samples
        moving = self.active.copy()
        failed = (self._advance_everyone(voltages, k) if self._everyone
                  else self._advance_active(voltages, k))
        self.samples[moving] += 1
        latest = int(self.samples.max())
        self.sample = latest  # the time of a divergence found now (its message only)
        invalid = self._invalid(latest)
        return failed + invalid if failed else invalid
