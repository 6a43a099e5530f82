"""One run of the rig: a :class:`~onewheel_mj.spec.RunSpec` in, a :class:`RunResult` out.

:func:`run` is the Python API behind ``onewheel run``::

    import onewheel_mj
    result = onewheel_mj.run(onewheel_mj.RunSpec())          # Method A, MuJoCo, 5 Hz, seed 0
    result = onewheel_mj.run(method="D", bandwidth=2.5, seed=3)   # the keyword shorthand
    result.rms["body_acc"], result.series["body_acc"], result.spec.to_dict()

The record starts after a settling run (default 2 s, not recorded) and holds
``duration / 0.01`` samples taken at the controller's sample instants.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time as wallclock
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from onewheel_mj import callbacks
from onewheel_mj.backends.base import Backend, Divergence, OneRig
from onewheel_mj.comfort import comfort_metrics
from onewheel_mj.controllers.base import Controller
from onewheel_mj.engine import (  # noqa: F401 (SERIES, EXTRA_SERIES: re-exported)
    EXTRA_SERIES,
    SERIES,
    OneAtATime,
    simulate_batch,
)
from onewheel_mj.excitation import Excitation
from onewheel_mj.metrics import RESULT_KEYS, stop_hits, summarize
from onewheel_mj.params import RigParams
from onewheel_mj.spec import (  # noqa: F401 (BACKENDS, DEFAULT_*, samples: re-exported)
    BACKENDS,
    DEFAULT_DURATION,
    DEFAULT_ROAD_RMS,
    DEFAULT_SETTLE,
    ControllerSpec,
    ModelSettings,
    RunSpec,
    samples,
    spec_from_kwargs,  # re-exported: the keyword form of run()
)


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
    divergence : Divergence or None
        Why the run stopped early, if it did (the series hold what was recorded).
    diverged : str or None
        Read-only: the divergence's message, or None.
    wall_time : float
        Seconds of wall-clock time the run took.
    meta : dict
        Method, backend, friction, excitation, seed and parameters of the run.
    spec : RunSpec
        The run's specification: ``run(result.spec)`` repeats it bit for bit (its ``rig``
        and ``model`` are what the MuJoCo model was compiled from).
    """

    series: dict[str, np.ndarray]
    rms: dict[str, float]
    saturated: int = 0
    divergence: Divergence | None = None
    wall_time: float = 0.0
    meta: dict = field(default_factory=dict)
    spec: RunSpec | None = None

    def __post_init__(self) -> None:
        if self.divergence is not None and not isinstance(self.divergence, Divergence):
            raise TypeError(f"RunResult.divergence is a Divergence record or None, got "
                            f"{self.divergence!r}")

    @property
    def saturated_fraction(self) -> float:
        """The fraction of recorded samples whose commanded voltage exceeded the valve's range
        (0.0 for an empty record)."""
        n = len(self.series.get("t", ()))
        return self.saturated / n if n else 0.0

    @property
    def susp_travel(self) -> float | None:
        """The bump stops' travel [m] of the run's model, or None (no stops)."""
        return None if self.spec is None else self.spec.model.susp_travel

    @property
    def stop_hits(self) -> int:
        """How often the suspension reached a bump stop in the record (0 without stops)."""
        return stop_hits(self.series.get("susp_defl", ()), self.susp_travel)[0]

    @property
    def stop_fraction(self) -> float:
        """The fraction of recorded samples with the suspension on a bump stop."""
        n = len(self.series.get("t", ()))
        return stop_hits(self.series.get("susp_defl", ()), self.susp_travel)[1] / n if n else 0.0

    @property
    def comfort(self) -> dict:
        """Ride comfort and road holding of the record (:mod:`onewheel_mj.comfort`): the
        Wk-weighted a_w, VDV, crest factor, MTVV, the dynamic tyre load and the travel used,
        under :data:`~onewheel_mj.comfort.COMFORT_KEYS`; empty without a spec (no rig)."""
        if self.spec is None:
            return {}
        return comfort_metrics(self.series, self.spec.rig, self.susp_travel)

    @property
    def diverged(self) -> str | None:
        """The divergence message if the run stopped early, or None."""
        return None if self.divergence is None else self.divergence.message

    def save(self, path: str | Path) -> Path:
        """Write the series by the extension of ``path`` (``.npz``, ``.csv``, ``.mat``), with
        the units, RMS values, run facts and spec in their metadata: what ``onewheel run
        --save`` writes, atomically. Returns the path. A file that cannot be written raises
        ``OSError`` (with the reason), an unknown extension ``ParameterError``."""
        from onewheel_mj.errors import OutputError
        from onewheel_mj.outputs import write_series

        try:
            write_series(path, self.series, self.summary(), "RunResult.save")
        except OutputError as exc:  # the CLI's error type; Python callers catch OSError
            raise OSError(str(exc)) from exc
        return Path(path)

    def save_npz(self, path: str | Path) -> Path:
        """:meth:`save` as ``.npz`` (added to a name that lacks it); returns the path written."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        return self.save(path)

    def summary(self) -> dict:
        """JSON-ready dict: the RMS keys and J, run facts (``diverged``, the message, and
        ``divergence``, the record's fields, both None for a complete run), the ride comfort
        and road holding section (``"comfort"``, :attr:`comfort`) and the spec (``"spec"``),
        which ``onewheel run --spec FILE`` and :meth:`RunSpec.from_dict` read."""
        out = {key: self.rms[key] for key in RESULT_KEYS}
        divergence = None if self.divergence is None else self.divergence.to_dict()
        out.update(saturated=self.saturated, saturated_fraction=self.saturated_fraction,
                   susp_travel=self.susp_travel, stop_hits=self.stop_hits,
                   stop_fraction=self.stop_fraction,
                   diverged=self.diverged, divergence=divergence,
                   wall_time=self.wall_time, meta=self.meta)
        if self.spec is not None:
            out["comfort"] = self.comfort
            out["spec"] = self.spec.to_dict()
        return out

    def save_json(self, path: str | Path) -> None:
        """Write :meth:`summary` as JSON (NaN, e.g. the RMS of an empty record, as null),
        atomically. A file that cannot be written raises ``OSError`` (with the reason)."""
        from onewheel_mj.errors import OutputError
        from onewheel_mj.outputs import write_json

        try:
            write_json(path, self.summary(), "RunResult.save_json")
        except OutputError as exc:  # the CLI's error type; Python callers catch OSError
            raise OSError(str(exc)) from exc


def make_backend(spec: RunSpec, excitation: Excitation) -> Backend:
    """The simulated rig of ``spec`` (``mujoco``, ``ode`` = 3-DOF, ``ode2`` = reduced 2-DOF)
    driven by ``excitation``."""
    if spec.backend == "mujoco":
        from onewheel_mj.backends.mujoco_rig import MujocoRig

        return MujocoRig(excitation, spec.rig, spec.model)
    from onewheel_mj.backends import ode

    cls = ode.Ode3Dof if spec.backend == "ode" else ode.Ode2Dof
    return cls(excitation, spec.rig)


def simulate(
    backend: Backend,
    controller: Controller,
    max_voltage: float,
    n_settle: int,
    n_record: int,
    progress=None,
    on_record=None,
    hold: int = 1,
    chain=None,
) -> tuple[dict[str, np.ndarray], int, Divergence | None]:
    """Drive ``backend`` with ``controller`` for ``n_settle + n_record`` samples.

    Returns the recorded series, the number of saturated samples in the record
    and the :class:`Divergence` (None if the run completed). On divergence the
    series are cut to what was recorded.

    ``progress(k, n)`` is called after every sample; ``on_record(j, series)``
    after every recorded sample j (the arrays are filled up to index j), e.g.
    to stream a run live.

    The loop is the engine's (:func:`~onewheel_mj.engine.simulate_batch`): the backend
    as a batch of one (:class:`~onewheel_mj.backends.base.OneRig`), the controller
    stepped with readings of floats (:class:`~onewheel_mj.engine.OneAtATime`). ``hold`` (the
    control period in samples) and ``chain`` (a measurement chain, or None) are the
    engine's (docs/model.md §9.7, §6.1).
    """
    (outcome,) = simulate_batch(OneRig(backend, max_voltage), [(OneAtATime(controller), None)],
                                n_settle, n_record, progress, on_record, hold, chain)
    return outcome.series, outcome.saturated, outcome.divergence


def run(
    spec: RunSpec | str | Controller | None = None,
    /,
    *,
    progress=None,
    on_record=None,
    **fields,
) -> RunResult:
    """Run the rig once and return the recorded series and their RMS values.

    Parameters
    ----------
    spec : RunSpec, or a method name or controller object
        The whole run (:class:`~onewheel_mj.spec.RunSpec`). Without one, the keyword
        shorthand of :func:`spec_from_kwargs` builds it (``method``, ``backend``,
        ``bandwidth``, ``seed``, ...); a method name or controller object given first
        stands for ``method=``.
    progress : callable, optional
        ``progress(k, n)`` after every sample.
    on_record : callable, optional
        ``on_record(j, series)`` after every recorded sample j (e.g. live streaming).

    Returns
    -------
    RunResult
        With ``result.spec``, the spec that ran: ``run(result.spec)`` gives the same
        numbers bit for bit.
    """
    if not isinstance(spec, RunSpec):
        if spec is not None:
            if "method" in fields:
                raise TypeError("give the method once: positionally or as method=")
            fields["method"] = spec
        spec = spec_from_kwargs(**fields)
    elif fields:
        raise TypeError(f"run(spec) takes no run fields besides the spec; got "
                        f"{', '.join(sorted(fields))} (use spec.replace(...))")
    if batchable(spec):
        return run_batch([spec], progress=progress, on_record=on_record)[0]
    return _run_single(spec, progress, on_record)


def _run_single(spec: RunSpec, progress=None, on_record=None) -> RunResult:
    """One run stepped by its own backend (:func:`simulate`): the ODE backends, controller
    objects, and Python callbacks (which ``mujoco.batch`` does not take)."""
    controller = build_controller(spec)
    excitation = build_excitation(spec)
    sim = make_backend(spec, excitation)
    start = wallclock.perf_counter()
    mujoco_backend = spec.backend == "mujoco"
    guard = (callbacks.installed(spec.model.callbacks) if mujoco_backend
             else contextlib.nullcontext())
    with guard as impl:
        series, saturated, divergence = simulate(
            sim, controller, spec.rig.actuator.max_voltage, spec.n_settle, spec.n_record,
            progress, on_record, **loop_families(spec.rig),
        )
    wall = wallclock.perf_counter() - start
    meta = run_meta(spec, getattr(controller, "name", spec.method), excitation.description,
                    impl if mujoco_backend else None)
    return RunResult(series, summarize(series), saturated, divergence, wall, meta, spec=spec)


def build_controller(spec: RunSpec) -> Controller:
    """The controller of ``spec``: a registered method built with its options on the spec's
    rig, or the object the spec holds."""
    if isinstance(spec.controller, ControllerSpec):
        from onewheel_mj.controllers import make_controller

        return make_controller(spec.method, spec.rig, **spec.controller.options_dict)
    return spec.controller.controller


def check(spec: RunSpec) -> RunSpec:
    """``spec``, after building what its run would build first (the controller and the
    excitation), so that a bad method name or option, or an excitation that cannot be made
    for the record, raises :class:`~onewheel_mj.params.ParameterError` before any run of a
    study starts."""
    build_controller(spec)
    build_excitation(spec)
    return spec


def build_excitation(spec: RunSpec) -> Excitation:
    """The force on the table of ``spec``: its excitation, through the vibrator's own
    dynamics when the rig has them (docs/model.md §7.1)."""
    from onewheel_mj.vibrator import through_vibrator

    return through_vibrator(spec.excitation.build(spec), spec.rig)


def loop_families(rig: RigParams) -> dict:
    """The loop's families of ``rig`` as :func:`simulate` takes them: the control period in
    samples (``hold``) and the measurement chain (``chain``, None when off; docs/model.md
    §9.7, §6.1)."""
    from onewheel_mj.measurement import SensorChain, chain_on

    return {"hold": rig.control_samples, "chain": SensorChain(rig) if chain_on(rig) else None}


def run_meta(spec: RunSpec, method: str, excitation: str, callbacks_impl: str | None) -> dict:
    """The facts of a run for people and files (the spec holds the rest): one place for the
    runner and the dm-control tasks."""
    friction = spec.model.friction
    return {
        "method": method,
        "backend": spec.backend,
        "friction": friction.summary(),
        "excitation": excitation,
        "bandwidth": getattr(spec.excitation, "bandwidth", None),
        "seed": spec.seed,
        "road_rms": getattr(spec.excitation, "road_rms", None),
        "settle": spec.settle,
        "duration": spec.duration,
        "timestep": spec.physics_step if spec.backend == "mujoco" else None,
        "callbacks": callbacks_impl,
    }


# -- many runs in one batch ------------------------------------------------------------------


def batchable(spec: RunSpec) -> bool:
    """Whether ``spec`` runs on the batched engine (:mod:`onewheel_mj.engine`): a MuJoCo run
    of a registered method that declares it steps batches (``register(..., batched=True)``,
    or a plug-in class with ``batched = True``). Other methods and controller objects (whose
    arithmetic may not work on a batch) and the ODE backends run one at a time in
    :func:`simulate`."""
    if spec.backend != "mujoco" or not isinstance(spec.controller, ControllerSpec):
        return False
    from onewheel_mj.controllers import method_info

    return method_info(spec.method).batched


def _loop_key(rig: RigParams) -> tuple:
    """What the runs of one batch share besides the model's layout: the control period and
    the measurement chain (the engine runs one of each per batch)."""
    return (rig.control_period, rig.sensor_cutoff, rig.sensor_order, rig.sensor_delay)


def _needs_callbacks(settings: ModelSettings) -> bool:
    return not (settings.spring == "native" and settings.actuator == "bare")


def _compiled_key(spec: RunSpec) -> tuple:
    """What decides the compiled model of ``spec``: its rig and model settings (the callback
    implementation only decides who runs the callbacks)."""
    return spec.rig, dataclasses.replace(spec.model, callbacks=ModelSettings.callbacks)


def run_batch(specs: list[RunSpec], *, nthread: int = 1, progress=None,
              on_record=None) -> list[RunResult]:
    """``[run(spec) for spec in specs]``, bit for bit, with the runs that can share a batch
    advanced together (one ``mujoco.batch.Batch`` per group of compatible models, each
    controller called once per sample for all the rigs it drives).

    Runs that cannot be batched (:func:`batchable`) run one at a time. A rig that diverges
    stops with its record (``RunResult.divergence``); the others finish. ``wall_time`` of a
    batched run is its share (1/n) of its batch's wall time. ``progress`` and ``on_record``
    are for a single spec (the runner's live streaming).
    """
    from onewheel_mj.backends.batched import layout_key
    from onewheel_mj.model import build_model

    results: list[RunResult | None] = [None] * len(specs)
    models: dict[tuple, object] = {}
    groups: dict[tuple, list[int]] = {}
    built: dict[tuple, Controller] = {}  # controllers first: a bad option before any compile
    for spec in specs:
        if batchable(spec) and (spec.controller, spec.rig) not in built:
            built[(spec.controller, spec.rig)] = build_controller(spec)
    for i, spec in enumerate(specs):
        if not batchable(spec):
            results[i] = _run_single(spec, progress, on_record)
            continue
        compiled = _compiled_key(spec)
        if compiled not in models:
            models[compiled] = build_model(spec)
        key = (spec.model.callbacks, spec.n_settle, spec.n_record, _needs_callbacks(spec.model),
               _loop_key(spec.rig), layout_key(models[compiled]))
        groups.setdefault(key, []).append(i)
    for (impl_name, n_settle, n_record, needs, _, _), members in groups.items():
        group = [specs[i] for i in members]
        for i, result in zip(members, _run_group(group, models, impl_name, n_settle, n_record,
                                                 needs, nthread, progress, on_record, built),
                             strict=True):
            results[i] = result
    return results  # type: ignore[return-value]


def _run_group(specs, models, impl_name, n_settle, n_record, needs, nthread, progress,
               on_record, built: dict | None = None) -> list[RunResult]:
    """One batch of compatible runs; ``built`` holds controllers already built (each is
    used by one group only: taken out when used)."""
    from onewheel_mj.backends.batched import BatchedRig

    built = {} if built is None else built
    compiled = [_compiled_key(spec) for spec in specs]
    controllers: dict[tuple, tuple[Controller, list[int]]] = {}
    for i, spec in enumerate(specs):
        key = (spec.controller, spec.rig)
        if key not in controllers:
            controller = built.pop(key, None)
            controllers[key] = (build_controller(spec) if controller is None else controller,
                                [])
        controllers[key][1].append(i)
    excitations = [build_excitation(spec) for spec in specs]
    pairs = [(c, None if len(rows) == len(specs) else np.array(rows))
             for c, rows in controllers.values()]
    with callbacks.installed(impl_name) as impl:
        if needs and impl != "compiled":  # mujoco.batch takes C callbacks only
            return [_run_single(spec, progress, on_record) for spec in specs]
        start = wallclock.perf_counter()
        rig = BatchedRig([models[key] for key in compiled], excitations,
                         [spec.rig.actuator.max_voltage for spec in specs],
                         n_settle + n_record, needs_callbacks=needs, nthread=nthread,
                         backlashes=[spec.rig.actuator.backlash for spec in specs])
        outcomes = simulate_batch(rig, pairs, n_settle, n_record, progress, on_record,
                                  **loop_families(specs[0].rig))
        wall = (wallclock.perf_counter() - start) / len(specs)
    results = []
    for i, (spec, outcome) in enumerate(zip(specs, outcomes, strict=True)):
        controller = pairs[0][0] if len(pairs) == 1 else next(
            c for c, rows in pairs if rows is not None and i in rows)
        meta = run_meta(spec, getattr(controller, "name", spec.method),
                        excitations[i].description, impl)
        results.append(RunResult(outcome.series, summarize(outcome.series), outcome.saturated,
                                 outcome.divergence, wall, meta, spec=spec))
    return results
