"""Many MuJoCo rigs advanced together: one ``mujoco.batch.Batch`` rollout per 10 ms sample.

:class:`BatchedRig` is the physics side of the batched closed loop
(:mod:`onewheel_mj.engine`): N simulations whose models share MjData's layout (the same
compiled rig, or rigs compiled from one MjSpec with other parameters, each simulation on
its own model through ``Batch.set_models``). It steps them exactly as
:class:`~onewheel_mj.backends.mujoco_rig.MujocoRig` steps one (``mujoco.batch`` is
bit-identical to a loop over one MjData per simulation):

* the valve voltage is held on the cylinder's ``ctrl`` for the ``control_dt / timestep``
  substeps of a sample, the vibrator's ``ctrl`` set before each substep to fe at the
  step's midpoint, or, when the vibrator integrates its ctrl (RK4 models:
  :func:`~onewheel_mj.backends.mujoco_rig.vibrator_act`), to fe's slope over the
  substep, its act set to fe at the sample's start; these inputs are computed for the
  whole run when the rig is made (the same arithmetic as ``Excitation.force_at_midpoints``
  or :func:`~onewheel_mj.backends.mujoco_rig.ramp_inputs` called sample by sample);
* after the substeps, one ``forward`` makes the sensors describe the new instant;
* the state is checked once per sample for the whole batch (MuJoCo's state warnings,
  non-finite or absurd displacements); a simulation found invalid is reported by
  :meth:`advance` and is not stepped again (the others go on). That the rig's callbacks
  are installed is checked once per sample too; the models' callback tags once, when the
  batch is made (the batch's models are its own: nothing edits them during the run).

The model is whatever :func:`onewheel_mj.model.build_model` produces: nothing here knows
how the valve's dead time or the spring is implemented, beyond the actuator and sensor
names the rig's MJCF gives. Physics callbacks must be compiled (C) functions: a Python
callback makes every batch call raise ``ValueError`` (``mujoco.batch``'s rule).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import mujoco.batch
import numpy as np

from onewheel_mj.backends.base import (
    DIVERGENCE_LIMIT,
    SENSOR_FIELDS,
    Divergence,
    SensorReading,
    find_divergence,
)
from onewheel_mj.backends.mujoco_rig import (
    SENSOR_MAP,
    STATE_WARNINGS,
    ramp_inputs,
    vibrator_act,
)
from onewheel_mj.callbacks import require_installed
from onewheel_mj.excitation import Excitation
from onewheel_mj.model import CONTROL_DT, check_tag, is_rig
from onewheel_mj.params import ParameterError

QPOS_NAMES = ("body_disp", "wheel_disp", "table_disp")
_CTRL_SPEC = int(mujoco.mjtState.mjSTATE_CTRL)
_ACC_STAGE = int(mujoco.mjtStage.mjSTAGE_ACC)
_LIMIT_SQUARED = DIVERGENCE_LIMIT**2


def layout_key(model: mujoco.MjModel) -> tuple:
    """What must agree for two models to share one batch: MjData's layout (every size of
    the model), the timestep (the substeps of a sample) and the integrator (how the
    vibrator is driven: :func:`~onewheel_mj.backends.mujoco_rig.vibrator_act`)."""
    sizes = tuple((name, getattr(model, name)) for name in _size_names(model))
    return (float(model.opt.timestep), int(model.opt.integrator), vibrator_act(model),
            mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_INTEGRATION), sizes)


_SIZE_NAMES: tuple[str, ...] = ()


def _size_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """MjModel's integer size attributes (nq, nv, nu, ...), found once per process."""
    global _SIZE_NAMES
    if not _SIZE_NAMES:
        _SIZE_NAMES = tuple(name for name in sorted(dir(model)) if name.startswith("n")
                            and isinstance(getattr(model, name, None), int))
    return _SIZE_NAMES


class BatchedRig:
    """N rigs in one ``mujoco.batch.Batch``, advanced one 10 ms sample at a time.

    Parameters
    ----------
    models : sequence of mujoco.MjModel
        One per rig, all of one :func:`layout_key` (the same object for rigs of one model).
    excitations : sequence of Excitation
        The vibrator force of each rig.
    max_voltages : sequence of float
        Each rig's valve range [V] (the saturation of :meth:`advance`).
    n_samples : int
        Samples the run will take (the excitation is precomputed for them).
    needs_callbacks : bool
        Whether the models rely on the rig's callbacks (checked once per sample).
    nthread : int
        Threads of the batch (1: the caller's only).
    backlashes : sequence of float, optional
        Each rig's valve play [V] (``ActuatorParams.backlash``; None: none has one), applied
        to the held voltage as :meth:`MujocoRig.set_valve_voltage` applies it.
    """

    control_dt = CONTROL_DT

    def __init__(
        self,
        models: Sequence[mujoco.MjModel],
        excitations: Sequence[Excitation],
        max_voltages: Sequence[float],
        n_samples: int,
        needs_callbacks: bool = True,
        nthread: int = 1,
        backlashes: Sequence[float] | None = None,
    ) -> None:
        first = _check_models(models, excitations, max_voltages, needs_callbacks)
        self.model, self.n = first, len(models)
        self.batch = mujoco.batch.Batch(first, self.n, nthread)
        if any(m is not first for m in models):
            self.batch.set_models(list(models))
        self.excitations = list(excitations)
        self.max_voltage = np.array([float(v) for v in max_voltages])
        self._min_voltage = -self.max_voltage
        plays = np.zeros(self.n) if backlashes is None else np.array(
            [float(b) for b in backlashes])
        self._backlash = plays if plays.any() else None  # docs/model.md eq. (29)
        self.timestep = float(first.opt.timestep)
        self.substeps = int(round(CONTROL_DT / self.timestep))
        self.n_samples = int(n_samples)
        self.needs_callbacks = needs_callbacks
        self._bind(first)
        if self._vib_act is None:
            self.forces, self.start_forces = self._midpoint_forces(), None
        else:
            self.start_forces, self.forces = self._ramp_inputs()
        self.roads = self._sample_roads()
        self.active = np.ones(self.n, dtype=bool)
        self._everyone = True  # every rig active (kept with active by stop and reset)
        self.sample = 0

    def _bind(self, m: mujoco.MjModel) -> None:
        """The rig's indices in model ``m`` and live views of the batch's arrays: what
        every sample reads and writes."""
        self._cyl = m.actuator("cylinder").id
        self._vib = m.actuator("vibrator").id
        self._vib_act = vibrator_act(m)  # None: ctrl is the force (not an integrator)
        self._sensor_columns = np.array([m.sensor_adr[m.sensor(SENSOR_MAP[f][0]).id]
                                         + SENSOR_MAP[f][1] for f in SENSOR_FIELDS])
        self._qpos_columns = np.array([int(m.jnt_qposadr[m.joint(f"{mass}_z").id])
                                       for mass in ("body", "wheel", "table")])
        self._ctrl = self.batch.bind("ctrl")
        self._act = self.batch.bind("act")
        if self._vib_act is not None:
            self._vibrator_act = self._act[:, self._vib_act]  # a live view
        self._qpos = self.batch.bind("qpos")
        self._sensordata_by_column = self.batch.bind("sensordata").T  # a live view
        self._actuator_force = self.batch.bind("actuator_force")
        self._warning_ids = np.array([int(w) for w in STATE_WARNINGS])
        self._warning_counts = self.batch.warning[:, :, 1]  # a live view
        # what the per-sample check reads: live views where the indices are a range
        self._checked_warnings = _columns(self._warning_counts, np.sort(self._warning_ids))
        # the per-sample test takes the displacements in any order: sorted, they are a
        # range (a live view) in the rig's MJCF
        self._checked_qpos = _columns(self._qpos, np.sort(self._qpos_columns))
        # the inputs other than the valve and the vibrator: held as they are over a sample
        self._held = np.array([i for i in range(self._ctrl.shape[1])
                               if i not in (self._cyl, self._vib)], dtype=np.int64)
        self._control = np.empty((self.n, self.substeps, self._ctrl.shape[1]))
        self._valve_inputs = self._control[:, :, self._cyl].T  # (substeps, n)
        self._vibrator_inputs = self._control[:, :, self._vib]  # (n, substeps)

    # -- the excitation, precomputed ---------------------------------------------------------

    def _midpoint_forces(self) -> np.ndarray:
        """(n, n_samples, substeps): fe at each substep's midpoint, per rig
        (:meth:`_midpoint_forces_of`)."""
        out = np.empty((self.n, self.n_samples, self.substeps))
        for i, exc in enumerate(self.excitations):
            out[i] = self._midpoint_forces_of(exc)
        return out

    def _midpoint_forces_of(self, exc: Excitation) -> np.ndarray:
        """(n_samples, substeps): fe of ``exc`` at each substep's midpoint, computed as
        ``force_at_midpoints(k substeps h, h, substeps)`` computes it for sample k."""
        h, s = self.timestep, self.substeps
        starts = (np.arange(self.n_samples) * s) * h  # int * float, as (end - nstep) * h
        offsets = (np.arange(s) + 0.5) * h
        out = np.asarray(exc.force(starts[:, None] + offsets[None, :]), dtype=float)
        # the batch assumes the rig's definition of the substep force: check it on sample 0
        if not np.array_equal(out[0], np.asarray(exc.force_at_midpoints(0.0, h, s))):
            raise ValueError("the excitation's force_at_midpoints is not fe at the midpoints:"
                             " the batched rig cannot precompute it")
        return out

    def _ramp_inputs(self) -> tuple[np.ndarray, np.ndarray]:
        """(n, n_samples) fe at each sample's start and (n, n_samples, substeps) fe's slope
        over each substep [N/s], per rig (:meth:`_ramp_inputs_of`)."""
        starts = np.empty((self.n, self.n_samples))
        slopes = np.empty((self.n, self.n_samples, self.substeps))
        for i, exc in enumerate(self.excitations):
            starts[i], slopes[i] = self._ramp_inputs_of(exc)
        return starts, slopes

    def _ramp_inputs_of(self, exc: Excitation) -> tuple[np.ndarray, np.ndarray]:
        """(n_samples,) fe of ``exc`` at each sample's start and (n_samples, substeps) its
        slope over each substep, computed as ``ramp_inputs(k substeps, substeps, h)``
        computes them for sample k (fe elementwise at the step boundaries, then np.diff)."""
        h, s, k = self.timestep, self.substeps, self.n_samples
        force = np.asarray(exc.force(np.arange(k * s + 1) * h))  # as ramp_inputs' boundaries
        starts, slopes = force[:-1:s], (np.diff(force) / h).reshape(k, s)
        # the batch assumes the rig's definition of the substep inputs: check the first and
        # the last sample
        for sample in (0, k - 1):
            start, slope = ramp_inputs(exc, sample * s, s, h)
            if not (start == starts[sample] and np.array_equal(slope, slopes[sample])):
                raise ValueError("the excitation's force is not elementwise: the batched"
                                 " rig cannot precompute its slopes")
        return starts, slopes

    def _sample_roads(self) -> np.ndarray:
        """(n, n_samples + 1): the road input w at each sample instant [m]."""
        return np.stack([self._roads_of(exc) for exc in self.excitations])

    def _roads_of(self, exc: Excitation) -> np.ndarray:
        """(n_samples + 1,): the road input w of ``exc`` at each sample instant [m]."""
        times = (np.arange(self.n_samples + 1) * self.substeps) * self.timestep
        return np.asarray(exc.road(times), dtype=float)

    def _inputs_at(self, k, ids: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The vibrator's substep inputs of sample ``k`` and fe at its start (the ramped
        vibrator's act; unused otherwise) for every rig, or for rigs ``ids``."""
        starts = self.start_forces if self.start_forces is not None else self.forces[:, :, 0]
        if ids is None:
            return self.forces[:, k], starts[:, k]
        return self.forces[ids, k], starts[ids, k]

    # -- time and state ----------------------------------------------------------------------

    def time_of(self, sample: int) -> float:
        """The instant of sample ``sample`` [s] (whole steps, as MujocoRig.time)."""
        return (sample * self.substeps) * self.timestep

    @property
    def time(self) -> float:
        return self.time_of(self.sample)

    def reset(self) -> None:
        """Every rig back to rest, vibrator force fe(0), derived quantities up to date."""
        self.batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        fe0 = [float(exc.force(0.0)) for exc in self.excitations]
        if self._vib_act is None:
            self._ctrl[:, self._vib] = fe0
        else:  # as MujocoRig.reset: act = fe, ctrl (the slope) set before each step
            self._act[:, self._vib_act] = fe0
            self._ctrl[:, self._vib] = 0.0
        self.batch.forward()
        self.active[:] = True
        self._everyone = True
        self.sample = 0

    def stop(self, rig: int) -> None:
        """Step rig ``rig`` no more (it reads zeros from now on)."""
        self.active[rig] = False
        self._everyone = False

    def sensors(self, out: np.ndarray | None = None) -> np.ndarray:
        """(7, n): sensors S1-S7 of every rig in SensorReading's field order (a rig no
        longer active reads zeros), in a new array or written into ``out`` (7, n)."""
        # the method, not np.take (whose wrapper costs three times the copy)
        s = self._sensordata_by_column.take(self._sensor_columns, 0, out, "clip")
        if not self._everyone:
            s[:, ~self.active] = 0.0
        return s

    def read(self) -> SensorReading:
        """Sensors S1-S7 of every rig, (n,) arrays (a rig no longer active reads zeros)."""
        return SensorReading.from_rows(self.time, self.sensors())

    def road(self) -> np.ndarray:
        """True road input w of every rig at the sample instant [m]."""
        return self.roads[:, self.sample]

    def cylinder_force(self) -> np.ndarray:
        """Force u of every rig's cylinder now applied [N]."""
        return self._actuator_force[:, self._cyl]

    # -- stepping ----------------------------------------------------------------------------

    def advance(self, voltages: np.ndarray,
                saturated: bool = False) -> list[tuple[int, Divergence]]:
        """Hold each active rig's voltage, saturated to its valve range, for one sample;
        returns the rigs that became invalid (index, record), which are not stepped again.
        ``saturated``: the voltages are already within the range (the engine's, which it
        records): not clipped again."""
        voltages = self._valve_input(voltages, saturated)
        k = self.sample
        failed = (self._advance_everyone(voltages, k) if self._everyone
                  else self._advance_active(voltages, k))
        self.sample = k + 1
        invalid = self._invalid(k + 1)
        return failed + invalid if failed else invalid

    def _valve_input(self, voltages: np.ndarray, saturated: bool) -> np.ndarray:
        """The voltages the valves hold for the next sample: saturated to the valve range
        (unless ``saturated``: already within it) and through the backlash, whose memory is
        the voltage held now; checks that the callbacks are installed (without them the
        valve and the extra spring vanish)."""
        if self.needs_callbacks:
            require_installed()
        if not saturated:
            voltages = np.minimum(np.maximum(voltages, self._min_voltage), self.max_voltage)
        if self._backlash is not None:  # the held voltage is the play's memory
            held = self._ctrl[:, self._cyl]
            voltages = np.minimum(np.maximum(held, voltages - self._backlash),
                                  voltages + self._backlash)
        return voltages

    def _advance_everyone(self, volts: np.ndarray, k: int) -> list[tuple[int, Divergence]]:
        """Sample ``k`` for every rig: the inputs written through views of the control
        array and the batch stepped whole (the run's most frequent call, in the fewest
        operations); returns the rigs MuJoCo stopped."""
        if self._held.size:  # the inputs held as they are
            self._control[:, :, self._held] = self._ctrl[:, None, self._held]
        self._valve_inputs[...] = volts
        forces, starts = self._inputs_at(k)
        self._vibrator_inputs[...] = forces
        if self._vib_act is not None:  # fe itself at the sample's start, as MujocoRig.step
            self._vibrator_act[...] = starts
        try:
            self._rollout_all(self._control)
        except mujoco.batch.SimulationError as exc:
            failed = self._failed(exc, self.time_of(k + 1))
            if self.active.any():
                self.batch.forward(np.flatnonzero(self.active))
            return failed
        self._forward_all()
        return []

    def _advance_active(self, volts: np.ndarray, k: int) -> list[tuple[int, Divergence]]:
        """Sample ``k`` for the rigs still active (through the public API, their ids);
        returns the rigs MuJoCo stopped."""
        ids = np.flatnonzero(self.active)
        control = np.empty((len(ids), self.substeps, self._ctrl.shape[1]))
        if self._held.size:
            control[:, :, self._held] = self._ctrl[ids][:, None, self._held]
        control[:, :, self._cyl] = volts[ids][:, None]
        forces, starts = self._inputs_at(k, ids)
        control[:, :, self._vib] = forces
        if self._vib_act is not None:
            self._act[ids, self._vib_act] = starts
        failed: list[tuple[int, Divergence]] = []
        try:
            self.batch.rollout(self.substeps, control, record=(), ids=ids)
        except mujoco.batch.SimulationError as exc:
            failed = self._failed(exc, self.time_of(k + 1))
            ids = np.flatnonzero(self.active)
        if len(ids):
            self.batch.forward(ids)
        return failed

    def _failed(self, exc: mujoco.batch.SimulationError,
                time: float) -> list[tuple[int, Divergence]]:
        """The rigs MuJoCo stopped in a rollout (``exc``), each stopped here with its
        record at ``time``."""
        failed = []
        for i in exc.ids:
            failed.append((int(i), Divergence(time, "MuJoCo", float("nan"),
                                              f"MuJoCo error: {self.batch.error(int(i))}")))
            self.stop(int(i))
        return failed

    def _rollout_all(self, control: np.ndarray) -> None:
        """``batch.rollout(substeps, control, record=())`` for every simulation: the same C
        call without the wrapper's per-call argument handling (broadcasting, a contiguous
        copy, record buffers), which costs as much as a tenth of the physics of a sample.
        ``control`` is already the C-contiguous float64 (n, substeps, nu) array it wants."""
        batch = self.batch
        batch._check(None, batch._b.rollout(None, self.substeps, control, _CTRL_SPEC, []))

    def _forward_all(self) -> None:
        """``batch.forward()`` for every simulation, likewise without the wrapper."""
        batch = self.batch
        batch._check(None, batch._b.forward(None, _ACC_STAGE))

    def _invalid(self, sample: int) -> list[tuple[int, Divergence]]:
        """Active rigs whose state is not valid now (at sample ``sample``), as
        MujocoRig.invalid_state judges one."""
        checked = self._checked_qpos()
        # every |q| <= limit if the sum of squares is (NaN and inf fail the <= too), in one
        # call; the exact test below decides when it is not
        if (np.vdot(checked, checked) <= _LIMIT_SQUARED
                and not np.count_nonzero(self._checked_warnings())):
            return []
        qpos = self._qpos[:, self._qpos_columns]  # in QPOS_NAMES' order
        time = self.time_of(sample)
        warned = (self._warning_counts[:, self._warning_ids] > 0) & self.active[:, None]
        with np.errstate(invalid="ignore"):
            bad = ~np.isfinite(qpos) | (np.abs(qpos) > DIVERGENCE_LIMIT)
        suspects = np.flatnonzero((warned.any(axis=1) | bad.any(axis=1)) & self.active)
        out = []
        for i in suspects:
            if warned[i].any():
                warning = STATE_WARNINGS[int(np.argmax(warned[i]))]
                divergence = Divergence(time, "MuJoCo state", float("nan"),
                                        f"MuJoCo warning {warning.name}")
            else:
                divergence = find_divergence(time, dict(zip(QPOS_NAMES, qpos[i], strict=True)))
            out.append((int(i), divergence))
            self.stop(int(i))
        return out


def _check_models(models: Sequence[mujoco.MjModel], excitations: Sequence[Excitation],
                  max_voltages: Sequence[float], needs_callbacks: bool) -> mujoco.MjModel:
    """The first of ``models`` after checking that there is one model, excitation and
    valve range per rig, that the models are the rig's, of one layout and (when the rig
    relies on them) tagged for its callbacks."""
    if not (len(models) == len(excitations) == len(max_voltages) and len(models) >= 1):
        raise ValueError("one model, excitation and valve range per rig")
    first = models[0]
    if not is_rig(first):
        raise ParameterError("the model carries no onewheel_rig tag: build it with "
                             "onewheel_mj.model.build_model")
    key = layout_key(first)
    if any(m is not first and layout_key(m) != key for m in models):
        raise ValueError("the models of one batch must share MjData's layout and timestep")
    if needs_callbacks:
        for model in {id(m): m for m in models}.values():
            check_tag(model)
    return first


def _columns(array: np.ndarray, indices: np.ndarray):
    """A function returning ``array[:, indices]`` as it is now: one live view made here
    when the indices are consecutive increasing integers (the same elements in the same
    order), else a fancy index per call."""
    n = len(indices)
    if n and np.array_equal(indices, np.arange(indices[0], indices[0] + n)):
        view = array[:, int(indices[0]):int(indices[0]) + n]
        return lambda: view
    return lambda: array[:, indices]
