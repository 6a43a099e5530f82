"""The MuJoCo rig as a :class:`~onewheel_mj.backends.base.Backend`.

Each control step holds the valve voltage on the cylinder's ``ctrl`` (the
native history buffer delays it by the dead time) and takes
``control_dt / timestep`` physics steps. The vibrator force is set before
every physics step to fe at the step's midpoint, the exact step average of
the piecewise-linear excitation. Sensors are read after ``mj_forward`` at
the sample instant, so they describe the state at that instant (after
``mj_step`` alone, ``sensordata`` describes the start of the last step).

The reset and the stepping of one control step live in the module-level
:func:`reset_rig` and :func:`advance_rig`, shared with the dm-control task's
Physics (``onewheel_mj.tasks``) so that both simulate identically.

The rig's callbacks must be installed (``onewheel_mj.callbacks.installed``)
while the backend steps, unless the model was built with ``spring="native"``
and ``actuator="bare"``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from onewheel_mj.backends.base import SensorReading, SimulationDiverged, check_finite
from onewheel_mj.callbacks import require_installed
from onewheel_mj.excitation import Excitation
from onewheel_mj.model import CONTROL_DT, ModelOptions, build_model, check_tag

SENSOR_MAP = {  # reading field -> (sensor name, component)
    "body_acc": ("S1_body_acc", 2),
    "wheel_acc": ("S2_wheel_acc", 2),
    "body_vel": ("S3_body_vel", 2),
    "wheel_vel": ("S4_wheel_vel", 2),
    "body_disp": ("S5_body_disp", 0),
    "wheel_disp": ("S6_wheel_disp", 0),
    "table_disp": ("S7_table_disp", 0),
}


def reset_rig(
    model: mujoco.MjModel, data: mujoco.MjData, excitation: Excitation, vibrator_id: int
) -> None:
    """Back to rest at time 0, vibrator force fe(0), derived quantities up to date.

    Shared by :class:`MujocoRig` and the dm-control task's Physics
    (:mod:`onewheel_mj.tasks.onewheel`), so that both start identically.
    """
    mujoco.mj_resetData(model, data)
    data.ctrl[vibrator_id] = float(excitation.force(0.0))
    mujoco.mj_forward(model, data)


def advance_rig(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    excitation: Excitation,
    step_index: int,
    nstep: int,
    vibrator_id: int,
) -> None:
    """``nstep`` physics steps from physics step number ``step_index``, then ``mj_forward``.

    Before each step the vibrator's ``ctrl`` is set to fe at the step's midpoint;
    every other control (the valve voltage) is held as it is in ``data.ctrl``.
    The closing ``mj_forward`` makes the sensors describe the new instant.
    Shared by :class:`MujocoRig` and the dm-control task's Physics.
    """
    h = model.opt.timestep
    forces = excitation.force_at_midpoints(step_index * h, h, nstep)
    for force in forces:
        data.ctrl[vibrator_id] = force
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)


class MujocoRig:
    """The rig simulated by MuJoCo.

    Parameters
    ----------
    excitation : Excitation
        Vibrator force fe(t).
    options : ModelOptions
        Parameters, friction mode, timestep and callback variants.
    model : mujoco.MjModel, optional
        A model already built from ``options`` (to share one between runs).
    """

    name = "mujoco"
    control_dt = CONTROL_DT

    def __init__(
        self,
        excitation: Excitation,
        options: ModelOptions | None = None,
        model: mujoco.MjModel | None = None,
    ) -> None:
        self.options = options or ModelOptions()
        self.model = model if model is not None else build_model(self.options)
        self.data = mujoco.MjData(self.model)
        self.excitation = excitation
        self.substeps = int(round(CONTROL_DT / self.model.opt.timestep))
        m = self.model
        self._cyl = m.actuator("cylinder").id
        self._vib = m.actuator("vibrator").id
        self._sensor_index = {
            field: m.sensor_adr[m.sensor(name).id] + comp
            for field, (name, comp) in SENSOR_MAP.items()
        }
        self._qpos_adr = {
            f"{mass}_disp": int(m.jnt_qposadr[m.joint(f"{mass}_z").id])
            for mass in ("body", "wheel", "table")
        }
        self._needs_callbacks = not (self.options.spring == "native"
                                     and self.options.actuator == "bare")
        self._step_index = 0
        self.reset()

    @property
    def time(self) -> float:
        """Simulated time [s], counted in whole steps (d.time accumulates rounding)."""
        return self._step_index * self.model.opt.timestep

    def reset(self) -> None:
        reset_rig(self.model, self.data, self.excitation, self._vib)
        self._step_index = 0

    def read(self) -> SensorReading:
        s = self.data.sensordata
        idx = self._sensor_index
        return SensorReading(self.time, **{field: float(s[i]) for field, i in idx.items()})

    def truth(self) -> dict[str, float]:
        return {
            "road": float(self.excitation.road(self.time)),
            "force": float(self.data.actuator_force[self._cyl]),
        }

    def advance(self, valve_voltage: float) -> None:
        d = self.data
        if self._needs_callbacks:
            require_installed()
            check_tag(self.model)
        d.ctrl[self._cyl] = valve_voltage
        advance_rig(self.model, d, self.excitation, self._step_index, self.substeps, self._vib)
        self._step_index += self.substeps
        for warning in (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                        mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADCTRL):
            if d.warning[warning].number:
                # MuJoCo resets the state after such a warning: report it, don't hide it.
                raise SimulationDiverged(self.time, "MuJoCo state", float("nan"),
                                         f"MuJoCo warning {warning.name}")
        check_finite(self.time, {name: d.qpos[adr] for name, adr in self._qpos_adr.items()})

    def state(self) -> dict[str, np.ndarray]:
        """A copy of the full MuJoCo state (for replay and tests)."""
        return {"qpos": self.data.qpos.copy(), "qvel": self.data.qvel.copy(),
                "act": self.data.act.copy()}
