"""The MuJoCo rig as a :class:`~onewheel_mj.backends.base.Backend`.

Each control step holds the valve voltage on the cylinder's ``ctrl`` (the
native history buffer delays it by the dead time) and takes
``control_dt / timestep`` physics steps. The vibrator force is set before
every physics step to fe at the step's midpoint, the exact step average of
the piecewise-linear excitation. Sensors are read after ``mj_forward`` at
the sample instant, so they describe the state at that instant (after
``mj_step`` alone, ``sensordata`` describes the start of the last step).

The rig's callbacks must be installed (``onewheel_mj.callbacks.installed``)
while the backend steps, unless the model was built with ``spring="native"``
and ``actuator="bare"``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from onewheel_mj.backends.base import SensorReading, check_finite
from onewheel_mj.excitation import Excitation
from onewheel_mj.model import CONTROL_DT, ModelOptions, build_model

SENSOR_MAP = {  # reading field -> (sensor name, component)
    "body_acc": ("S1_body_acc", 2),
    "wheel_acc": ("S2_wheel_acc", 2),
    "body_vel": ("S3_body_vel", 2),
    "wheel_vel": ("S4_wheel_vel", 2),
    "body_disp": ("S5_body_disp", 0),
    "wheel_disp": ("S6_wheel_disp", 0),
    "table_disp": ("S7_table_disp", 0),
}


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
        self._step_index = 0
        self.reset()

    @property
    def time(self) -> float:
        """Simulated time [s], counted in whole steps (d.time accumulates rounding)."""
        return self._step_index * self.model.opt.timestep

    def reset(self) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self._step_index = 0
        self.data.ctrl[self._vib] = float(self.excitation.force(0.0))
        mujoco.mj_forward(self.model, self.data)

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
        m, d = self.model, self.data
        h = m.opt.timestep
        forces = self.excitation.force_at_midpoints(self.time, h, self.substeps)
        d.ctrl[self._cyl] = valve_voltage
        for force in forces:
            d.ctrl[self._vib] = force
            mujoco.mj_step(m, d)
        self._step_index += self.substeps
        mujoco.mj_forward(m, d)
        check_finite(self.time, {name: d.qpos[adr] for name, adr in self._qpos_adr.items()})

    def state(self) -> dict[str, np.ndarray]:
        """A copy of the full MuJoCo state (for replay and tests)."""
        return {"qpos": self.data.qpos.copy(), "qvel": self.data.qvel.copy(),
                "act": self.data.act.copy()}
