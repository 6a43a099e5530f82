"""One run, as data: :class:`RunSpec`, the frozen and typed specification of a run.

Everything that decides a run's numbers is in its spec: the backend, the rig's
parameters, the MuJoCo model's options, the excitation, the controller, the
settling and recorded times and the seed. A spec is validated when it is made
(one error naming the bad value), is hashable, turns into a plain dict with a
schema version and back, and travels with every result (``RunResult.spec``), so
that any result file can be run again::

    from onewheel_mj import RunSpec, run
    spec = RunSpec().replace(**{"controller.name": "D", "excitation.bandwidth": 2.5,
                                "rig.actuator.dead_time": 0.015, "seed": 3})
    result = run(spec)
    again = run(RunSpec.from_dict(result.spec.to_dict()))     # the same numbers, bit for bit

:meth:`RunSpec.replace` takes dotted paths to any field. Short names are
accepted where they are unambiguous (see :data:`ALIASES`): a rig parameter
name alone (``actuator.dead_time``, ``susp_damping``), ``road_rms``,
``bandwidth``, ``timestep``, ``friction_level``, ``method``.

This module imports neither MuJoCo nor scipy, nor any layer above the excitation: a
spec is data. What runs it (the controller built from its name, the compiled model) is
built by :mod:`onewheel_mj.runner` (``build_controller``, ``check``) and
:meth:`onewheel_mj.model.ModelOptions.from_spec`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar

from onewheel_mj.excitation import RECORD_NYQUIST, SHAPES, Excitation, fade_for, random_road
from onewheel_mj.friction import FRICTION_MODES, FrictionConfig
from onewheel_mj.params import ParameterError, RigParams, parameter_names

SCHEMA = "onewheel-mj/run-spec"
SCHEMA_VERSION = 1

CONTROL_DT = 0.01  # s; the paper's 10 ms sampling
BACKENDS = ("mujoco", "ode", "ode2")
# Process RMS of the road input w = fe / K used when none is given [m]. A calibrated
# unknown, not a paper value: the paper gives no amplitude. It is what `onewheel reproduce`
# finds on the MuJoCo rig at 5 Hz so that Method A's mean RMS body acceleration is the
# paper's 0.8732 m/s^2 (a test keeps it within 3% of a fresh calibration).
DEFAULT_ROAD_RMS = 1.43e-3
DEFAULT_SETTLE = 2.0  # s, not recorded
DEFAULT_DURATION = 10.0  # s, recorded

MIN_TIMESTEP = 1e-4  # s; the MJCF's history buffer is sized for it
MAX_TIMESTEP = 1e-3  # s
INTEGRATORS = ("implicitfast", "RK4")
SPRINGS = ("callback", "native")
ACTUATORS = ("callback", "bare")
CALLBACK_IMPLEMENTATIONS = ("compiled", "python")
# MuJoCo solver options a study may change (spec.option fields); enums by name.
SOLVER_OPTIONS = {
    "impratio": float, "noslip_iterations": int, "noslip_tolerance": float,
    "iterations": int, "tolerance": float, "cone": str, "solver": str,
}
SOLVER_CHOICES = {"cone": ("elliptic", "pyramidal"), "solver": ("newton", "cg", "pgs")}


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _choice(what: str, value: object, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ParameterError(f"unknown {what} {value!r}; choose one of {', '.join(choices)}")


def samples(seconds: float, what: str) -> int:
    """Whole 10 ms samples in ``seconds`` (which must be a multiple of 10 ms)."""
    if not (_is_number(seconds) and seconds >= 0):
        raise ParameterError(f"{what} must be a finite number of seconds >= 0, got {seconds!r}")
    n = round(seconds / CONTROL_DT)
    if abs(n * CONTROL_DT - seconds) > 1e-9:
        raise ParameterError(f"{what} must be a multiple of 10 ms, got {seconds!r}")
    return int(n)


# --------------------------------------------------------------------------- model options


def check_solver(solver) -> tuple:
    """Validated MuJoCo solver options (see :data:`SOLVER_OPTIONS`) as sorted pairs."""
    items = solver.items() if isinstance(solver, dict) else (solver or ())
    out = {}
    for key, value in items:
        if key not in SOLVER_OPTIONS:
            raise ParameterError(f"unknown solver option {key!r}; choose from "
                                 f"{', '.join(SOLVER_OPTIONS)}")
        kind = SOLVER_OPTIONS[key]
        if kind is str:
            choices = SOLVER_CHOICES[key]
            if str(value).lower() not in choices:
                raise ParameterError(f"solver option {key}={value!r}: choose one of "
                                     f"{', '.join(choices)}")
            out[key] = str(value).lower()
        elif kind is int:
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= 0):
                raise ParameterError(f"solver option {key} must be an integer >= 0, got {value!r}")
            out[key] = value
        else:
            if not (_is_number(value) and value > 0):
                raise ParameterError(f"solver option {key} must be a finite number > 0, "
                                     f"got {value!r}")
            out[key] = float(value)
    return tuple(sorted(out.items()))


def validate_timestep(timestep: float, dead_time: float) -> None:
    """The physics step must lie in [0.1, 1] ms, divide the 10 ms control step and the dead time."""
    if not (_is_number(timestep) and MIN_TIMESTEP - 1e-15 <= timestep <= MAX_TIMESTEP + 1e-15):
        raise ParameterError(
            f"timestep must be between {MIN_TIMESTEP} and {MAX_TIMESTEP} s, got {timestep!r}"
        )
    for what, span in (("the 10 ms control step", CONTROL_DT), ("the dead time", dead_time)):
        ratio = span / timestep
        if abs(ratio - round(ratio)) > 1e-6:
            raise ParameterError(
                f"timestep {timestep!r} s must divide {what} ({span!r} s) into whole steps"
            )


@dataclass(frozen=True)
class ModelSettings:
    """The MuJoCo rig's options: friction mode, physics step, integrator, solver, variants.

    ``spring`` and ``actuator`` select implementations of the extra spring stiffness and of
    the valve (see :mod:`onewheel_mj.model`); ``callbacks`` which implementation of the
    MuJoCo callbacks runs them (both give identical numbers). The ODE backends take none
    of these: a spec for them keeps the defaults (friction ``none``).
    """

    friction: FrictionConfig = FrictionConfig()
    timestep: float = 5e-4
    integrator: str = "implicitfast"
    # MuJoCo solver options, e.g. {"impratio": 100}; stored as sorted (name, value) pairs so
    # that the settings stay hashable.
    solver: tuple = ()
    spring: str = "callback"
    actuator: str = "callback"
    callbacks: str = "compiled"

    def __post_init__(self) -> None:
        if not isinstance(self.friction, FrictionConfig):
            raise ParameterError(f"model.friction must be a FrictionConfig, got "
                                 f"{type(self.friction).__name__}")
        object.__setattr__(self, "solver", check_solver(self.solver))
        validate_timestep(self.timestep, CONTROL_DT)
        _choice("integrator", self.integrator, INTEGRATORS)
        _choice("spring implementation", self.spring, SPRINGS)
        _choice("actuator implementation", self.actuator, ACTUATORS)
        _choice("callback implementation", self.callbacks, CALLBACK_IMPLEMENTATIONS)


# --------------------------------------------------------------------------- excitations


@dataclass(frozen=True)
class RandomExcitation:
    """Gaussian random road, band-limited (the paper's excitation), from the run's seed.

    ``road_rms`` is the process RMS of the road input w = fe / K [m]; ``shape`` the
    spectrum's shape (``ideal`` band limit, or ``butterworth`` of ``order``). The force
    fades in over min(0.5 s, settle) (:func:`onewheel_mj.excitation.fade_for`).
    """

    kind: ClassVar[str] = "random"
    bandwidth: float = 5.0
    road_rms: float = DEFAULT_ROAD_RMS
    shape: str = "ideal"
    order: int = 4

    def __post_init__(self) -> None:
        if not (_is_number(self.bandwidth) and 0 < self.bandwidth < RECORD_NYQUIST):
            raise ParameterError(
                f"bandwidth must be > 0 and below the record's Nyquist frequency "
                f"{RECORD_NYQUIST:g} Hz, got {self.bandwidth!r}"
            )
        if not (_is_number(self.road_rms) and self.road_rms > 0):
            raise ParameterError(f"road_rms must be a finite number > 0 m, got {self.road_rms!r}")
        _choice("excitation shape", self.shape, SHAPES)
        if not (isinstance(self.order, int) and not isinstance(self.order, bool)
                and self.order >= 1):
            raise ParameterError(f"Butterworth order must be an integer >= 1, got {self.order!r}")

    def build(self, spec: RunSpec) -> Excitation:
        """The :class:`~onewheel_mj.excitation.Excitation` of ``spec``'s run."""
        return random_road(spec.settle + spec.duration + CONTROL_DT, self.bandwidth,
                           self.road_rms, spec.seed, spec.rig.support_stiffness,
                           shape=self.shape, order=self.order, fade=fade_for(spec.settle))

    def describe(self) -> dict:
        return {"kind": self.kind, **dataclasses.asdict(self)}


@dataclass(frozen=True, eq=False)
class CustomExcitation:
    """An :class:`~onewheel_mj.excitation.Excitation` object given from Python.

    It runs, but a file cannot rebuild it: its spec records only the description.
    """

    kind: ClassVar[str] = "custom"
    excitation: Any = None

    def build(self, spec: RunSpec) -> Excitation:
        return self.excitation

    def describe(self) -> dict:
        return {"kind": self.kind, "description": getattr(self.excitation, "description", "")}


# kind -> spec class; a new excitation kind is a frozen dataclass with ``kind``, ``build`` and
# ``describe``, registered here.
EXCITATIONS: dict[str, type] = {"random": RandomExcitation}


def excitation_from_dict(data: dict):
    data = dict(data)
    kind = data.pop("kind", "random")
    if kind == "custom":
        raise ParameterError("the run's excitation was a Python object (kind 'custom'); a "
                             "spec file cannot rebuild it")
    if kind not in EXCITATIONS:
        raise ParameterError(f"unknown excitation kind {kind!r}; choose one of "
                             f"{', '.join(EXCITATIONS)}")
    return _build(EXCITATIONS[kind], data, "excitation")


# --------------------------------------------------------------------------- controllers


def _option_value(key: str, value: object) -> object:
    if isinstance(value, bool | int | float | str) or value is None:
        if isinstance(value, float) and not math.isfinite(value):
            raise ParameterError(f"controller option {key} must be finite, got {value!r}")
        return value
    if isinstance(value, list | tuple) and all(_is_number(v) for v in value):
        return tuple(value)
    raise ParameterError(f"controller option {key} must be a number, a string or a list of "
                         f"numbers, got {value!r}")


@dataclass(frozen=True)
class ControllerSpec:
    """A registered controller by name (``onewheel_mj.controllers.METHODS``) and its options.

    ``options`` holds only the options given (the method's defaults apply to the rest), as
    sorted (name, value) pairs; :attr:`options_dict` gives them as a dict.
    """

    name: str = "A"
    options: tuple = ()

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and self.name):
            raise ParameterError(f"controller name must be a non-empty string, got {self.name!r}")
        items = self.options.items() if isinstance(self.options, dict) else self.options
        try:
            pairs = {str(k): _option_value(str(k), v) for k, v in items}
        except (TypeError, ValueError) as exc:
            if isinstance(exc, ParameterError):
                raise
            raise ParameterError(f"controller options must be NAME=VALUE pairs, got "
                                 f"{self.options!r}") from None
        object.__setattr__(self, "options", tuple(sorted(pairs.items())))

    @property
    def options_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in self.options}

    def with_option(self, key: str, value: object) -> ControllerSpec:
        return ControllerSpec(self.name, {**self.options_dict, key: value})

    def describe(self) -> dict:
        return {"name": self.name, "options": self.options_dict}


@dataclass(frozen=True, eq=False)
class ObjectController:
    """A controller object given from Python (not in the registry): it runs, but a spec file
    cannot rebuild it. Register it (``onewheel_mj.controllers``) to make it a name."""

    controller: Any = None

    @property
    def name(self) -> str:
        return str(getattr(self.controller, "name", type(self.controller).__name__))

    def describe(self) -> dict:
        return {"name": self.name, "object": type(self.controller).__qualname__}


def controller_from_dict(data: dict) -> ControllerSpec:
    if "object" in data:
        raise ParameterError(f"the run's controller {data.get('name')!r} was a Python object "
                             f"({data['object']}); register it to run it from a spec file")
    unknown = sorted(set(data) - {"name", "options"})
    if unknown:
        raise ParameterError(f"unknown controller field {unknown[0]!r}; known: name, options")
    return ControllerSpec(data.get("name", "A"), data.get("options") or {})


# --------------------------------------------------------------------------- the run


# Short names accepted by RunSpec.replace and by studies, with the full path they stand for.
ALIASES = {
    "method": "controller.name",
    "params": "rig",
    "bandwidth": "excitation.bandwidth",
    "road_rms": "excitation.road_rms",
    "shape": "excitation.shape",
    "order": "excitation.order",
    "friction": "model.friction",
    "friction_level": "model.friction.level",
    "timestep": "model.timestep",
    "integrator": "model.integrator",
    "solver": "model.solver",
    "callbacks": "model.callbacks",
    "g_d": "controller.g_d",
}


@dataclass(frozen=True)
class RunSpec:
    """Everything one run depends on. Validated when made; hashable; see the module docstring.

    Attributes
    ----------
    backend : {"mujoco", "ode", "ode2"}
        MuJoCo rig, 3-DOF ODE or reduced 2-DOF ODE (both by scipy).
    rig : RigParams
        The rig's physical parameters (the paper's by default).
    model : ModelSettings
        MuJoCo options (friction mode, timestep, integrator, solver, variants); the ODE
        backends take the defaults only.
    excitation : RandomExcitation or another kind of :data:`EXCITATIONS`
        The vibrator's force; random ones are drawn from ``seed``.
    controller : ControllerSpec or ObjectController
        A registered method and its options (or a Python object, which a file cannot hold).
    settle, duration : float
        Unrecorded settling time and recorded time [s], multiples of 10 ms.
    seed : int
        Seed of the random excitation.
    """

    backend: str = "mujoco"
    rig: RigParams = RigParams()
    model: ModelSettings = ModelSettings()
    excitation: Any = RandomExcitation()
    controller: Any = ControllerSpec()
    settle: float = DEFAULT_SETTLE
    duration: float = DEFAULT_DURATION
    seed: int = 0

    def __post_init__(self) -> None:
        _choice("backend", self.backend, BACKENDS)
        for name, cls in (("rig", RigParams), ("model", ModelSettings)):
            if not isinstance(getattr(self, name), cls):
                raise ParameterError(f"RunSpec.{name} must be a {cls.__name__}, got "
                                     f"{type(getattr(self, name)).__name__}")
        if not hasattr(self.excitation, "build"):
            raise ParameterError(f"RunSpec.excitation must be an excitation spec, got "
                                 f"{type(self.excitation).__name__}")
        if not isinstance(self.controller, ControllerSpec | ObjectController):
            raise ParameterError(f"RunSpec.controller must be a ControllerSpec, got "
                                 f"{type(self.controller).__name__}")
        samples(self.settle, "settle")
        if samples(self.duration, "duration") == 0:
            raise ParameterError("duration must be at least 10 ms")
        if not (isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0):
            raise ParameterError(f"seed must be an integer >= 0, got {self.seed!r}")
        if self.backend == "mujoco":
            validate_timestep(self.model.timestep, self.rig.actuator.dead_time)
        else:
            friction = self.model.friction
            if not friction.supports(self.backend):
                raise ParameterError(
                    f"the ODE backends are the ideal equations (no friction); friction "
                    f"{friction.mode!r} needs backend {' or '.join(friction.backends)}"
                )
            changed = [f.name for f in dataclasses.fields(ModelSettings)
                       if getattr(self.model, f.name) != getattr(ModelSettings(), f.name)]
            if changed:
                raise ParameterError(f"model.{changed[0]} applies to the MuJoCo backend only, "
                                     f"not to {self.backend!r}")

    # -- derived ---------------------------------------------------------------------------

    @property
    def n_settle(self) -> int:
        return samples(self.settle, "settle")

    @property
    def n_record(self) -> int:
        return samples(self.duration, "duration")

    @property
    def method(self) -> str:
        """The controller's name."""
        return self.controller.name

    @property
    def rebuildable(self) -> bool:
        """True if :meth:`to_dict` holds everything (no Python objects inside)."""
        return (isinstance(self.controller, ControllerSpec)
                and not isinstance(self.excitation, CustomExcitation))

    # -- changes ---------------------------------------------------------------------------

    def replace(self, **changes: Any) -> RunSpec:
        """A copy with fields changed, by dotted path (``"rig.actuator.dead_time"``,
        ``"controller.sky_damping"``, ``"excitation.road_rms"``, ``"model.friction.level"``)
        or by the short names of :data:`ALIASES` and bare rig parameter names. The changes
        are applied together and the new spec is validated once."""
        top = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for key, value in changes.items():
            path = resolve(key)
            head, _, rest = path.partition(".")
            if head not in top:
                raise ParameterError(f"unknown spec field {head!r}; known: "
                                     f"{', '.join(top)}")
            top[head] = _replace_field(head, top[head], rest, value)
        return RunSpec(**top)

    # -- files -----------------------------------------------------------------------------

    def to_dict(self) -> dict:
        """A JSON-ready dict with the schema name and version; :meth:`from_dict` reads it."""
        return {
            "schema": SCHEMA,
            "version": SCHEMA_VERSION,
            "backend": self.backend,
            "rig": _plain(self.rig),
            "model": {**_plain(self.model), "solver": dict(self.model.solver)},
            "excitation": self.excitation.describe(),
            "controller": self.controller.describe(),
            "settle": self.settle,
            "duration": self.duration,
            "seed": self.seed,
        }

    @classmethod
    def from_dict(cls, data: dict) -> RunSpec:
        """The spec of :meth:`to_dict` (missing fields take their defaults; unknown ones and
        another schema version are errors)."""
        if not isinstance(data, dict):
            raise ParameterError(f"a run spec is a JSON object, got {type(data).__name__}")
        data = dict(data)
        schema = data.pop("schema", SCHEMA)
        version = data.pop("version", SCHEMA_VERSION)
        if schema != SCHEMA:
            raise ParameterError(f"not a run spec: schema {schema!r}, expected {SCHEMA!r}")
        if version != SCHEMA_VERSION:
            raise ParameterError(f"run spec version {version!r}; this onewheel-mj reads "
                                 f"version {SCHEMA_VERSION}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ParameterError(f"unknown run spec field {unknown[0]!r}; known: "
                                 f"{', '.join(sorted(known))}")
        kwargs = dict(data)
        if "rig" in data:
            kwargs["rig"] = rig_from_dict(data["rig"])
        if "model" in data:
            kwargs["model"] = model_from_dict(data["model"])
        if "excitation" in data:
            kwargs["excitation"] = excitation_from_dict(data["excitation"])
        if "controller" in data:
            kwargs["controller"] = controller_from_dict(data["controller"])
        return cls(**kwargs)


def resolve(key: str) -> str:
    """The full dotted path a short name of :data:`ALIASES` (or a bare rig parameter name)
    stands for; full paths are returned unchanged."""
    if not isinstance(key, str) or not key:
        raise ParameterError(f"a spec field is a dotted name, got {key!r}")
    if key in ALIASES:
        return ALIASES[key]
    if key in parameter_names():
        return f"rig.{key}"
    return key


def as_controller(value: Any) -> ControllerSpec | ObjectController:
    """A controller spec from a method name, a ControllerSpec, or a controller object."""
    if isinstance(value, ControllerSpec | ObjectController):
        return value
    if isinstance(value, str):
        return ControllerSpec(value)
    if callable(getattr(value, "step", None)) and callable(getattr(value, "reset", None)):
        return ObjectController(value)
    raise ParameterError(f"a controller is a method name or an object with reset() and "
                         f"step(), got {value!r}")


# --------------------------------------------------------------------------- helpers


def _replace_field(head: str, current: Any, rest: str, value: Any) -> Any:
    """The new value of the top-level field ``head`` with ``rest`` (a dotted path inside it,
    or empty for the whole field) set to ``value``."""
    if head == "controller":
        if not rest:
            return as_controller(value)
        if rest == "name":
            return ControllerSpec(value)
        if not isinstance(current, ControllerSpec):
            raise ParameterError(f"controller.{rest}: the controller is a Python object, not a "
                                 f"registered name")
        return current.with_option(rest, value)
    if head == "model" and rest == "friction.level":
        friction = current.friction
        mode = "coulomb" if friction.mode == "none" else friction.mode
        rest, value = "friction", FrictionConfig.from_level(mode, value, mu=friction.mu)
    if not rest:
        return _coerced(current, value)
    return _replace_path(current, rest.split("."), value, f"{head}.")


def _coerced(current: Any, value: Any) -> Any:
    """An int where the field holds a float becomes that float (``--values 5`` for 5.0 Hz)."""
    if isinstance(current, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def _replace_path(obj: Any, path: list[str], value: Any, prefix: str) -> Any:
    if not path:
        return _coerced(obj, value)
    head, rest = path[0], path[1:]
    if not dataclasses.is_dataclass(obj):
        raise ParameterError(f"unknown spec field {prefix + '.'.join(path)!r}: "
                             f"{prefix.rstrip('.')!r} has no fields")
    names = [f.name for f in dataclasses.fields(obj)]
    if head not in names:
        raise ParameterError(f"unknown spec field {prefix + head!r}; known under "
                             f"{prefix.rstrip('.') or 'the spec'}: {', '.join(names)}")
    new = _replace_path(getattr(obj, head), rest, value, f"{prefix}{head}.")
    return dataclasses.replace(obj, **{head: new})


def _plain(obj: Any) -> Any:
    if isinstance(obj, FrictionConfig):  # its mode is its class, not a field
        return obj.to_dict()
    if dataclasses.is_dataclass(obj):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    return obj


def _build(cls: type, data: Any, where: str) -> Any:
    """``cls(**data)`` with nested dataclasses, naming unknown fields."""
    if not isinstance(data, dict):
        raise ParameterError(f"{where} must be a JSON object, got {data!r}")
    names = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise ParameterError(f"unknown field {where}.{unknown[0]}; known: "
                             f"{', '.join(sorted(names))}")
    try:
        return cls(**data)
    except TypeError as exc:
        raise ParameterError(f"{where}: {exc}") from None


def rig_from_dict(data: dict) -> RigParams:
    data = dict(data)
    from onewheel_mj.params import ActuatorParams

    if "actuator" in data:
        data["actuator"] = _build(ActuatorParams, data["actuator"], "rig.actuator")
    return _build(RigParams, data, "rig")


def friction_from_dict(data: dict) -> FrictionConfig:
    if not isinstance(data, dict):
        raise ParameterError(f"model.friction must be a JSON object, got {data!r}")
    if data.get("mode", "none") not in FRICTION_MODES:
        _choice("friction mode", data.get("mode"), tuple(FRICTION_MODES))
    try:
        return FrictionConfig.from_dict(data)
    except ParameterError as exc:
        raise ParameterError(f"model.friction: {exc}") from None


def model_from_dict(data: dict) -> ModelSettings:
    data = dict(data)
    if "friction" in data:
        data["friction"] = friction_from_dict(data["friction"])
    if "solver" in data:
        data["solver"] = check_solver(data["solver"] or {})
    return _build(ModelSettings, data, "model")

