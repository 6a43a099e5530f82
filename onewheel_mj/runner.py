"""One run of the rig: excitation + backend + controller, recorded at 10 ms.

:func:`run` is the Python API behind ``onewheel run``::

    import onewheel_mj
    result = onewheel_mj.run(method="A", backend="mujoco", bandwidth=5.0, seed=0)
    result.rms["body_acc"], result.series["body_acc"]

The record starts after a settling run (default 2 s, not recorded) and holds
``duration / 0.01`` samples taken at the controller's sample instants.
"""

from __future__ import annotations

import contextlib
import math
import time as wallclock
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from onewheel_mj import callbacks
from onewheel_mj.backends.base import Backend, SimulationDiverged
from onewheel_mj.controllers.base import Controller
from onewheel_mj.excitation import Excitation, fade_for, random_road
from onewheel_mj.jsonio import write_json
from onewheel_mj.metrics import RESULT_KEYS, summarize
from onewheel_mj.model import CONTROL_DT, ModelOptions
from onewheel_mj.params import FrictionConfig, ParameterError, RigParams

BACKENDS = ("mujoco", "ode", "ode2")
SERIES = (
    "t", "body_acc", "body_vel", "body_disp", "wheel_disp", "table_disp",
    "susp_defl", "tyre_defl", "road", "force", "valve_voltage",
)
EXTRA_SERIES = ("wheel_acc", "wheel_vel", "road_hat", "fuzzy_s", "valve_command")

# Process RMS of the road input w = fe / K used when none is given [m]. A calibrated
# unknown, not a paper value: the paper gives no amplitude. It is what `onewheel reproduce`
# finds on the MuJoCo rig at 5 Hz so that Method A's mean RMS body acceleration is the
# paper's 0.8732 m/s^2 (a test keeps it within 3% of a fresh calibration).
DEFAULT_ROAD_RMS = 1.43e-3
DEFAULT_SETTLE = 2.0  # s, not recorded
DEFAULT_DURATION = 10.0  # s, recorded


@dataclass
class RunResult:
    """What one run produced.

    Attributes
    ----------
    series : dict of ndarray
        Recorded signals at 10 ms (names in :data:`SERIES`, plus :data:`EXTRA_SERIES`).
    rms : dict of float
        RMS of body_acc, body_vel, body_disp, susp_defl, tyre_defl, force, and J.
    saturated : int
        Samples where the commanded valve voltage exceeded the valve's range.
    diverged : str or None
        The divergence message if the run stopped early (the series hold what was recorded).
    wall_time : float
        Seconds of wall-clock time the run took.
    meta : dict
        Method, backend, friction, excitation, seed and parameters of the run.
    """

    series: dict[str, np.ndarray]
    rms: dict[str, float]
    saturated: int = 0
    diverged: str | None = None
    wall_time: float = 0.0
    meta: dict = field(default_factory=dict)
    model_options: ModelOptions | None = None

    def save_npz(self, path: str | Path) -> Path:
        """Write the series as named arrays (numpy .npz); returns the path written
        (numpy adds ``.npz`` when the name lacks it)."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        np.savez(path, **self.series)
        return path

    def summary(self) -> dict:
        """JSON-ready dict: the RMS keys and J, plus run facts."""
        out = {key: self.rms[key] for key in RESULT_KEYS}
        out.update(saturated=self.saturated, diverged=self.diverged, wall_time=self.wall_time,
                   meta=self.meta)
        return out

    def save_json(self, path: str | Path) -> None:
        """Write :meth:`summary` as JSON (NaN, e.g. the RMS of an empty record, as null)."""
        write_json(path, self.summary())


def make_backend(
    backend: str,
    excitation: Excitation,
    params: RigParams,
    friction: FrictionConfig,
    timestep: float = 5e-4,
    **model_kwargs,
) -> Backend:
    """Instantiate a backend by name (``mujoco``, ``ode`` = 3-DOF, ``ode2`` = reduced 2-DOF)."""
    if backend == "mujoco":
        from onewheel_mj.backends.mujoco_rig import MujocoRig

        options = ModelOptions(params=params, friction=friction, timestep=timestep, **model_kwargs)
        return MujocoRig(excitation, options)
    if backend in ("ode", "ode2"):
        if model_kwargs:
            raise ParameterError(
                f"{', '.join(sorted(model_kwargs))} apply to the MuJoCo backend only, "
                f"not to {backend!r}"
            )
        if not friction.supports(backend):
            raise ParameterError(
                f"the ODE backends are the ideal equations (no friction); friction "
                f"{friction.mode!r} needs --backend {' or '.join(friction.backends)}"
            )
        from onewheel_mj.backends import ode

        cls = ode.Ode3Dof if backend == "ode" else ode.Ode2Dof
        return cls(excitation, params)
    raise ParameterError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")


def simulate(
    backend: Backend,
    controller: Controller,
    max_voltage: float,
    n_settle: int,
    n_record: int,
    progress=None,
    on_record=None,
) -> tuple[dict[str, np.ndarray], int, str | None]:
    """Drive ``backend`` with ``controller`` for ``n_settle + n_record`` samples.

    Returns the recorded series, the number of saturated samples in the record
    and the divergence message (None if the run completed). On divergence the
    series are cut to what was recorded.

    ``progress(k, n)`` is called after every sample; ``on_record(j, series)``
    after every recorded sample j (the arrays are filled up to index j), e.g.
    to stream a run live.
    """
    names = (*SERIES, *EXTRA_SERIES)
    rec = {name: np.full(n_record, np.nan) for name in names}
    backend.reset()
    controller.reset()
    saturated, n_done, diverged = 0, 0, None
    applied = getattr(controller, "applied", None)
    for k in range(n_settle + n_record):
        reading = backend.read()
        command = float(controller.step(reading))
        if not np.isfinite(command):
            diverged = str(SimulationDiverged(reading.time, "valve_voltage", command,
                                              "controller output not finite"))
            break
        voltage = min(max(command, -max_voltage), max_voltage)
        if applied is not None:
            applied(voltage)
        j = k - n_settle
        if j >= 0:
            truth = backend.truth()
            r = rec
            r["t"][j] = reading.time
            for name in ("body_acc", "body_vel", "body_disp", "wheel_disp", "table_disp",
                         "wheel_acc", "wheel_vel"):
                r[name][j] = getattr(reading, name)
            r["susp_defl"][j] = reading.body_disp - reading.wheel_disp
            r["road"][j] = truth["road"]
            r["tyre_defl"][j] = reading.wheel_disp - truth["road"]
            r["force"][j] = truth["force"]
            r["valve_voltage"][j] = voltage
            r["valve_command"][j] = command
            r["road_hat"][j] = getattr(controller, "road_estimate", np.nan)
            r["fuzzy_s"][j] = getattr(controller, "fuzzy_variable", np.nan)
            saturated += abs(command) > max_voltage
            n_done = j + 1
            if on_record is not None:
                on_record(j, rec)
        if progress is not None:
            progress(k + 1, n_settle + n_record)
        try:
            backend.advance(voltage)
        except SimulationDiverged as exc:
            diverged = str(exc)
            break
    if diverged is not None:
        rec = {name: values[:n_done] for name, values in rec.items()}
    return rec, int(saturated), diverged


def samples(seconds: float, what: str) -> int:
    """Whole 10 ms samples in ``seconds`` (which must be a multiple of 10 ms)."""
    if not (isinstance(seconds, int | float) and math.isfinite(seconds) and seconds >= 0):
        raise ParameterError(f"{what} must be a finite number of seconds >= 0, got {seconds!r}")
    n = round(seconds / CONTROL_DT)
    if abs(n * CONTROL_DT - seconds) > 1e-9:
        raise ParameterError(f"{what} must be a multiple of 10 ms, got {seconds!r}")
    return int(n)


def run(
    method: str | Controller = "A",
    backend: str = "mujoco",
    friction: str | FrictionConfig = "none",
    friction_level: float = 0.0,
    bandwidth: float = 5.0,
    duration: float = DEFAULT_DURATION,
    seed: int = 0,
    *,
    road_rms: float = DEFAULT_ROAD_RMS,
    settle: float = DEFAULT_SETTLE,
    shape: str = "ideal",
    order: int = 4,
    params: RigParams | None = None,
    timestep: float = 5e-4,
    callbacks_impl: str = callbacks.DEFAULT_IMPLEMENTATION,
    excitation: Excitation | None = None,
    method_options: dict | None = None,
    mu: float = 0.3,
    progress=None,
    on_record=None,
    **model_kwargs,
) -> RunResult:
    """Run the rig once and return the recorded series and their RMS values.

    Parameters
    ----------
    method : str or Controller
        A method name (``onewheel_mj.controllers.METHODS``: ``A``, ``const``, and the
        paper's ``B``, ``C``, ``D``, baselines ``skyhook``, ``lqr``) or a controller object.
    backend : {"mujoco", "ode", "ode2"}
        MuJoCo rig, 3-DOF ODE, or reduced 2-DOF ODE (both by scipy).
    friction : {"none", "coulomb", "contact"} or FrictionConfig
        Guide friction mode (MuJoCo only); ``friction_level`` [N] is the sliding friction
        on body and wheel (contact mode: ``preload = level / (2 mu)`` per bushing).
    bandwidth : float
        Band limit of the random excitation [Hz] (ignored when ``excitation`` is given).
    duration, settle : float
        Recorded time and unrecorded settling time [s], multiples of 10 ms.
    seed : int
        Seed of the random excitation.
    road_rms : float
        Process RMS of the road input w = fe/K [m] (default: the calibrated 5 Hz value).
    params : RigParams
        Rig parameters (paper's defaults).
    method_options : dict
        Keyword arguments for the method's controller (e.g. ``voltage`` for ``const``).
    """
    from onewheel_mj.controllers import make_controller

    params = params or RigParams()
    if isinstance(friction, str):
        friction = FrictionConfig.from_level(friction, friction_level, mu=mu)
    n_settle, n_record = samples(settle, "settle"), samples(duration, "duration")
    if n_record == 0:
        raise ParameterError("duration must be at least 10 ms")
    if excitation is None:
        excitation = random_road(settle + duration + CONTROL_DT, bandwidth, road_rms, seed,
                                 params.support_stiffness, shape=shape, order=order,
                                 fade=fade_for(settle))
    controller = (
        make_controller(method, params, **(method_options or {}))
        if isinstance(method, str) else method
    )
    sim = make_backend(backend, excitation, params, friction, timestep, **model_kwargs)
    start = wallclock.perf_counter()
    guard = callbacks.installed(callbacks_impl) if backend == "mujoco" else contextlib.nullcontext()
    with guard as impl:
        series, saturated, diverged = simulate(
            sim, controller, params.actuator.max_voltage, n_settle, n_record, progress, on_record
        )
    wall = wallclock.perf_counter() - start
    meta = {
        "method": getattr(controller, "name", str(method)),
        "backend": backend,
        "friction": friction.summary(),
        "excitation": excitation.description,
        "bandwidth": bandwidth,
        "seed": seed,
        "road_rms": road_rms,
        "settle": settle,
        "duration": duration,
        "timestep": timestep if backend == "mujoco" else None,
        "callbacks": impl if backend == "mujoco" else None,
    }
    options = getattr(sim, "options", None)
    return RunResult(series, summarize(series), saturated, diverged, wall, meta, options)
