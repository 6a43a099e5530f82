"""The run spec itself: :class:`RunSpec`, its dotted-path changes and its file form."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from onewheel_mj import friction
from onewheel_mj.friction import FrictionConfig
from onewheel_mj.params import ActuatorParams, ParameterError, RigParams, parameter_names
from onewheel_mj.spec.common import (
    BACKENDS,
    DEFAULT_DURATION,
    DEFAULT_SETTLE,
    build,
    check_run_length,
    check_seed,
    choice,
    json_object,
    plain,
    samples,
)
from onewheel_mj.spec.controller import (
    ControllerSpec,
    ObjectController,
    as_controller,
    controller_from_dict,
)
from onewheel_mj.spec.excitations import CustomExcitation, RandomExcitation, excitation_from_dict
from onewheel_mj.spec.model import ModelSettings, model_from_dict, validate_timestep

SCHEMA = "onewheel-mj/run-spec"
SCHEMA_VERSION = 1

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
    "observer_sign": "controller.observer_sign",
}


@dataclass(frozen=True)
class RunSpec:
    """Everything one run depends on. Its values are validated when made (the controller's
    name and options when it is built: :func:`onewheel_mj.runner.check`); hashable; see the
    module docstring.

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
        choice("backend", self.backend, BACKENDS)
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
        check_run_length(self.settle, "settle")
        check_run_length(self.duration, "duration")
        check_run_length(self.settle + self.duration, "settle + duration")
        object.__setattr__(self, "seed", check_seed(self.seed))
        if self.backend == "mujoco":
            validate_timestep(self.model.timestep, self.rig.actuator.dead_time,
                              self.model.friction.max_auto_step)
            self.model.friction.check_params(self.rig)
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
    def physics_step(self) -> float:
        """The MuJoCo physics step of this run [s]: ``model.timestep``, with ``"auto"``
        resolved for the rig's dead time and the friction mode
        (:func:`onewheel_mj.spec.model.physics_step`)."""
        return self.model.step(self.rig.actuator.dead_time)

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
            "rig": plain(self.rig),
            "model": {**plain(self.model), "solver": dict(self.model.solver)},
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
        try:
            return cls._from_parts(data)
        except ParameterError:
            raise
        except (TypeError, ValueError, AttributeError, KeyError) as exc:
            raise ParameterError(f"malformed run spec: {exc}") from None

    @classmethod
    def _from_parts(cls, data: dict) -> RunSpec:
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
        rest, value = "friction", friction.with_level(current.friction, value)
    elif head == "model" and rest == "friction" and isinstance(value, str):
        value = friction.with_mode(current.friction, value)
    elif head == "model" and rest == "friction" and isinstance(value, dict):
        value = FrictionConfig.from_dict(value)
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


def rig_from_dict(data: dict) -> RigParams:
    data = json_object(data, "rig")

    if "actuator" in data:
        data["actuator"] = build(ActuatorParams, data["actuator"], "rig.actuator")
    return build(RigParams, data, "rig")
