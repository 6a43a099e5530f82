"""The controller registry: every method by name, with its options and its plot style.

One :class:`MethodInfo` per method in :data:`METHODS` (the paper's order: A, B, C, D,
then ``const``, ``skyhook``, ``lqr``). Everything that needs to know the methods reads
it: :func:`make_controller` (``onewheel_mj.run(method=...)``, the tasks, the studies),
the valid ``--option`` keys and their error messages, the CLI's method help
(:func:`methods_help`) and the plots' colours and labels (:func:`method_style`).

Options
    A method's options are a frozen dataclass with defaults and validation (its
    ``__post_init__``). They arrive as keyword arguments (``method_options`` of
    :func:`onewheel_mj.run`, ``--option KEY=VALUE``) and are checked against it
    by :func:`parse_options`:

    * a field is an option by its name (``g_d=3000``);
    * a field whose type is itself a dataclass is a *group*: it takes a whole object
      (``fuzzy=FuzzyParams(...)``) and each of its fields by name (``beta=30``); the
      fields given by name are applied on top of the whole object or the defaults;
    * text from a command line becomes a tuple (``observer_gain="0,0,0.03,0"``) or a
      boolean (``actuator_model=false``) where the field's annotation says so;
    * ``None`` for a group means its defaults (so ``{key: None}`` asks "is it valid");
    * any other key is an error naming the valid ones:
      ``method D: unknown option 'foo'; valid: fuzzy, alpha, ...``.

Registering your own controller (one call; it is then runnable by name everywhere)::

    from dataclasses import dataclass
    from onewheel_mj.controllers import register
    from onewheel_mj.params import ParameterError

    @dataclass(frozen=True)
    class GainOptions:
        gain: float = 0.01  # V s/m

        def __post_init__(self):
            if not self.gain >= 0:
                raise ParameterError(f"gain must be >= 0, got {self.gain!r}")

    class VelocityFeedback:
        name = "mine"
        road_estimate = fuzzy_variable = float("nan")

        def __init__(self, gain):
            self.gain = gain

        def reset(self):
            pass

        def step(self, reading):
            return -self.gain * reading.body_vel

    @register("mine", options=GainOptions, summary="v = -gain z1'",
              color="tab:brown", label="velocity feedback")
    def _build(params, options):
        return VelocityFeedback(options.gain)

    onewheel_mj.run(method="mine", method_options={"gain": 0.02})

The builder takes ``(params: RigParams, options)``, ``options`` being an instance of
the options class (``None`` when the method has none). A plain factory
``factory(params, name=default, ...)`` may also be stored directly,
``METHODS["mine"] = factory``: its keyword parameters become its options.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import inspect
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from onewheel_mj.controllers.base import Controller
from onewheel_mj.params import ParameterError, RigParams

Builder = Callable[[RigParams, Any], Controller]


@dataclass(frozen=True)
class PlotStyle:
    """How the plots draw a method: a matplotlib colour (None: the next in the cycle)."""

    color: str | None
    label: str


@dataclass(frozen=True)
class MethodInfo:
    """One registered method.

    Attributes
    ----------
    name : str
        The name used by ``run(method=...)``, ``--method`` and the studies.
    summary : str
        One line for the CLI help.
    options : type or None
        The options dataclass (frozen, defaults for every field), or None: no options.
    build : callable
        ``build(params: RigParams, options) -> Controller``.
    style : PlotStyle
        Colour and label in the plots.
    batched : bool
        Whether its controllers take a batch: every reading field an ``(n,)`` array, one
        command per rig returned, with the same bits for each rig as alone. Such methods
        run on the batched engine (:mod:`onewheel_mj.engine`); the others one run at a time.
    """

    name: str
    summary: str
    options: type | None
    build: Builder
    style: PlotStyle
    batched: bool = False

    def __post_init__(self) -> None:
        if self.options is not None:
            if not (dataclasses.is_dataclass(self.options) and isinstance(self.options, type)):
                raise TypeError(f"method {self.name}: options must be a dataclass type, "
                                f"got {self.options!r}")
            names = option_names_of(self.options)
            repeated = sorted({n for n in names if names.count(n) > 1})
            if repeated:
                raise TypeError(f"method {self.name}: option {repeated[0]!r} is in two groups")

    @classmethod
    def from_factory(cls, name: str, factory: Callable[..., Controller]) -> MethodInfo:
        """A method from ``factory(params, opt=default, ...)``: its keywords are the options."""
        parameters = list(inspect.signature(factory).parameters.values())[1:]
        if any(p.kind in (p.VAR_KEYWORD, p.VAR_POSITIONAL) for p in parameters):
            raise TypeError(f"method {name}: a factory with *args/**kwargs does not say its "
                            f"options; register it with an options dataclass")
        if not parameters:
            return cls(name, "", None, lambda params, _options: factory(params),
                       PlotStyle(None, name))
        fields = [(p.name, object, dataclasses.field(default=p.default))
                  if p.default is not p.empty else (p.name, object) for p in parameters]
        options = dataclasses.make_dataclass(f"{name}_options", fields, frozen=True)

        def build(params: RigParams, values) -> Controller:
            return factory(params, **{f.name: getattr(values, f.name)
                                      for f in dataclasses.fields(values)})

        return cls(name, "", options, build, PlotStyle(None, name))


class MethodRegistry(dict):
    """``name -> MethodInfo`` in registration order; a plain factory stored by ``[]`` is
    wrapped with :meth:`MethodInfo.from_factory`."""

    def __setitem__(self, name: str, value: MethodInfo | Callable[..., Controller]) -> None:
        if not isinstance(value, MethodInfo):
            value = MethodInfo.from_factory(name, value)
        super().__setitem__(name, value)

    def update(self, *args, **kwargs) -> None:
        for name, value in dict(*args, **kwargs).items():
            self[name] = value


METHODS: MethodRegistry = MethodRegistry()


def register(
    name: str,
    build: Builder | None = None,
    *,
    options: type | None = None,
    summary: str = "",
    color: str | None = None,
    label: str | None = None,
    replace: bool = False,
    batched: bool = False,
):
    """Register method ``name``; usable as ``register(name, build, ...)`` or as a decorator.

    ``build(params, options) -> Controller``; ``options`` is the options dataclass (or
    None); ``color``/``label`` style its curves in the plots (defaults: next colour, the
    name). ``batched=True`` declares that its controllers step a batch of rigs at once
    (see :class:`MethodInfo`): then studies run it on the batched engine. Registering a
    name twice is an error unless ``replace=True``.
    """

    def add(builder: Builder) -> Builder:
        if name in METHODS and not replace:
            raise ValueError(f"method {name!r} is already registered (replace=True to replace)")
        METHODS[name] = MethodInfo(name, summary, options, builder,
                                   PlotStyle(color, label if label is not None else name),
                                   batched)
        return builder

    return add if build is None else add(build)


def method_info(method: str) -> MethodInfo:
    """The registered method ``method``; a :class:`ParameterError` naming the choices if none.

    A name not yet registered is looked up in the plug-ins (:func:`load_plugins`) and, when
    it reads ``package.module:Object``, imported (:func:`register_reference`).
    """
    info = METHODS.get(method)
    if info is None and isinstance(method, str):
        load_plugins()
        info = METHODS.get(method)
        if info is None and ":" in method:
            info = register_reference(method)
    if info is None:
        raise ParameterError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}, "
                             f"or package.module:Class")
    return info


# --------------------------------------------------------------------------- plug-ins

# The entry-point group of controller plug-ins: ``name = package.module:Object`` in a
# distribution's ``[project.entry-points."onewheel_mj.controllers"]``.
ENTRY_POINT_GROUP = "onewheel_mj.controllers"
_loaded_entry_points: set[tuple[str, str]] = set()


def method_from_object(name: str, obj: Any) -> MethodInfo:
    """A method made from a controller class or factory.

    ``obj(params, key=default, ...)`` when its first parameter is named ``params`` (it
    receives the :class:`RigParams`), else ``obj(key=default, ...)``; in both, the keyword
    parameters are the method's options (``--option key=value``). Optional attributes of
    ``obj``: ``summary`` (default: its docstring's first line), ``color`` and ``label``
    (the plots').
    """
    if isinstance(obj, MethodInfo):
        return dataclasses.replace(obj, name=name)
    if not callable(obj):
        raise ParameterError(f"method {name!r}: {obj!r} is not a controller class or factory")
    try:
        parameters = list(inspect.signature(obj).parameters.values())
    except (TypeError, ValueError):
        parameters = []
    if parameters and parameters[0].name == "params":
        info = MethodInfo.from_factory(name, obj)
    else:
        def factory(params, **options):
            return obj(**options)

        factory.__signature__ = inspect.Signature(
            [inspect.Parameter("params", inspect.Parameter.POSITIONAL_OR_KEYWORD), *parameters])
        info = MethodInfo.from_factory(name, factory)
    doc = (inspect.getdoc(obj) or "").strip().splitlines()
    summary = getattr(obj, "summary", None) or (doc[0] if doc else "")
    style = PlotStyle(getattr(obj, "color", None), getattr(obj, "label", None) or name)
    return dataclasses.replace(info, summary=str(summary), style=style,
                               batched=bool(getattr(obj, "batched", False)))


def _import_reference(reference: str) -> Any:
    module_name, _, attribute = reference.partition(":")
    if not (module_name and attribute):
        raise ParameterError(f"method {reference!r}: a reference reads package.module:Class")
    try:
        try:
            obj = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            # As `python -m` does: a module in the current directory is found (the
            # `onewheel` script's sys.path starts at its own bin directory).
            cwd = os.getcwd()
            if exc.name != module_name.split(".")[0] or cwd in sys.path:
                raise
            sys.path.insert(0, cwd)
            obj = importlib.import_module(module_name)
    except ImportError as exc:
        raise ParameterError(f"method {reference!r}: cannot import {module_name!r} ({exc})"
                             ) from None
    for part in attribute.split("."):
        if not hasattr(obj, part):
            raise ParameterError(f"method {reference!r}: {module_name!r} has no {attribute!r}")
        obj = getattr(obj, part)
    return obj


def register_reference(reference: str) -> MethodInfo:
    """Register ``package.module:Object`` (a controller class or factory, see
    :func:`method_from_object`) under that name, so that a spec naming it reruns."""
    info = method_from_object(reference, _import_reference(reference))
    METHODS[reference] = info
    return info


def load_plugins() -> list[str]:
    """Register the controllers of the ``onewheel_mj.controllers`` entry points not yet
    loaded; return their names. A plug-in that fails to load, or whose name is taken, is
    skipped with a warning (a broken package must not break the command)."""
    import importlib.metadata
    import warnings

    added = []
    for entry in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        key = (entry.name, entry.value)
        if key in _loaded_entry_points:
            continue
        _loaded_entry_points.add(key)
        if entry.name in METHODS:
            warnings.warn(f"controller plug-in {entry.name!r} ({entry.value}) is skipped: the "
                          f"name is already registered", stacklevel=2)
            continue
        try:
            obj = entry.load()
            if entry.name not in METHODS:  # a module may register itself when imported
                METHODS[entry.name] = method_from_object(entry.name, obj)
        except Exception as exc:  # noqa: BLE001 - a third party's error, reported
            warnings.warn(f"controller plug-in {entry.name!r} ({entry.value}) failed to load: "
                          f"{type(exc).__name__}: {exc}", stacklevel=2)
            continue
        added.append(entry.name)
    return added


# --------------------------------------------------------------------------- options


def _groups(cls: type) -> dict[str, type]:
    """The fields of ``cls`` that are themselves dataclasses (their fields are options too)."""
    hints = _field_types(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)
            if isinstance(hints[f.name], type) and dataclasses.is_dataclass(hints[f.name])}


@functools.cache  # a class's annotations are resolved once (read by every controller built)
def _field_types(cls: type) -> dict[str, Any]:
    """Field name -> resolved type where it resolves (annotations may be strings); not to be
    edited (shared between calls)."""
    try:
        import typing

        return typing.get_type_hints(cls)
    except Exception:  # an annotation that does not resolve: treat it as a plain option
        return {f.name: f.type for f in dataclasses.fields(cls)}


def option_names_of(cls: type) -> list[str]:
    """Every option name of an options class: each field, a group followed by its fields."""
    groups = _groups(cls)
    names = []
    for f in dataclasses.fields(cls):
        names.append(f.name)
        if f.name in groups:
            names += [g.name for g in dataclasses.fields(groups[f.name])]
    return names


def option_names(method: str) -> tuple[str, ...]:
    """The option keys ``method`` accepts (empty when it has none)."""
    info = method_info(method)
    return () if info.options is None else tuple(option_names_of(info.options))


def option_defaults(method: str) -> dict:
    """``{option: default}`` for every option of ``method`` (groups as whole default objects)."""
    info = method_info(method)
    if info.options is None:
        return {}
    defaults = info.options()
    groups = _groups(info.options)
    out = {}
    for f in dataclasses.fields(defaults):
        value = getattr(defaults, f.name)
        out[f.name] = value
        if f.name in groups:
            out.update({g.name: getattr(value, g.name) for g in dataclasses.fields(value)})
    return out


def coerce_text(cls: type, name: str, value: object) -> object:
    """Text from a command line -> the field's type (tuples of numbers, booleans)."""
    if not isinstance(value, str):
        return value
    annotation = {f.name: str(f.type) for f in dataclasses.fields(cls)}[name]
    if "tuple" in annotation:
        try:
            return tuple(float(part) for part in value.split(","))
        except ValueError:
            raise ParameterError(
                f"{cls.__name__}.{name} must be comma-separated numbers, got {value!r}"
            ) from None
    if annotation == "bool":
        lowered = value.strip().lower()
        if lowered in ("true", "1", "yes", "on"):
            return True
        if lowered in ("false", "0", "no", "off"):
            return False
        raise ParameterError(f"{cls.__name__}.{name} must be true or false, got {value!r}")
    return value


def _unknown(method: str, key: str) -> ParameterError:
    valid = ", ".join(option_names(method)) or "none (it takes no options)"
    return ParameterError(f"method {method}: unknown option {key!r}; valid: {valid}")


def parse_options(method: str, options: dict | None = None):
    """``options`` (keyword values) as an instance of ``method``'s options class, validated.

    Returns None for a method without options (any option is then an error).
    """
    info = method_info(method)
    options = dict(options or {})
    if info.options is None:
        if options:
            raise _unknown(method, sorted(options)[0])
        return None
    cls = info.options
    groups = _groups(cls)
    own = {f.name for f in dataclasses.fields(cls)}
    owner = {g.name: group for group, gcls in groups.items() for g in dataclasses.fields(gcls)}
    unknown = sorted(k for k in options if k not in own and k not in owner)
    if unknown:
        raise _unknown(method, unknown[0])
    values = {}
    for name in own:
        if name in groups:
            continue
        if name in options:
            values[name] = coerce_text(cls, name, options[name])
    for group, gcls in groups.items():
        whole = options.get(group)
        if isinstance(whole, dict):  # a group written to a spec file as its fields
            whole = from_fields(gcls, whole, f"method {method}: option {group!r}")
        if whole is not None and not isinstance(whole, gcls):
            raise ParameterError(f"method {method}: option {group!r} must be a {gcls.__name__}, "
                                 f"got {type(whole).__name__}")
        flat = {k: coerce_text(gcls, k, v) for k, v in options.items() if owner.get(k) == group}
        if whole is None and not flat:
            continue  # the options class's own default
        base = whole if whole is not None else _default_of(cls, group)
        values[group] = dataclasses.replace(base, **flat) if flat else base
    try:
        return cls(**values)
    except TypeError as exc:  # a required option is missing
        raise ParameterError(f"method {method}: {exc}") from None


def from_fields(cls: type, fields: dict, where: str):
    """An options dataclass from the plain fields :meth:`RunSpec.to_dict` wrote: nested
    dataclasses (and tuples of them, like the fuzzy rules) are rebuilt by the type of the
    class's default for that field; lists become tuples."""
    known = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(fields) - set(known))
    if unknown:
        raise ParameterError(f"{where}: unknown field {unknown[0]!r}; known: "
                             f"{', '.join(sorted(known))}")
    values = {}
    for name, value in fields.items():
        f = known[name]
        default = (f.default if f.default is not dataclasses.MISSING
                   else f.default_factory() if f.default_factory is not dataclasses.MISSING
                   else None)
        if isinstance(value, dict) and dataclasses.is_dataclass(default):
            value = from_fields(type(default), value, f"{where}.{name}")
        elif isinstance(value, list):
            kind = type(default[0]) if isinstance(default, tuple) and default else None
            value = tuple(from_fields(kind, v, f"{where}.{name}")
                          if isinstance(v, dict) and kind and dataclasses.is_dataclass(kind)
                          else v for v in value)
        values[name] = value
    try:
        return cls(**values)
    except TypeError as exc:
        raise ParameterError(f"{where}: {exc}") from None


def _default_of(cls: type, name: str):
    field = next(f for f in dataclasses.fields(cls) if f.name == name)
    if field.default_factory is not dataclasses.MISSING:
        return field.default_factory()
    return field.default


# --------------------------------------------------------------------------- public helpers


def make_controller(method: str, params: RigParams | None = None, **options) -> Controller:
    """The controller for ``method`` (see ``METHODS``) on a rig with ``params``."""
    info = method_info(method)
    return info.build(params or RigParams(), parse_options(method, options))


def options_for(method: str, options: dict) -> dict:
    """The subset of ``options`` that ``method`` accepts (for study-wide options)."""
    if method not in METHODS:
        try:
            method_info(method)  # a plug-in or package.module:Class
        except ParameterError:
            return {}
    names = set(option_names(method))
    return {k: v for k, v in options.items() if k in names}


def check_study_options(methods: list[str], options: dict) -> None:
    """Raise if an option applies to none of ``methods`` (a misspelling would be ignored)."""
    for key in options:
        if not any(key in options_for(m, {key: None}) for m in methods):
            valid = sorted({n for m in methods if m in METHODS for n in option_names(m)})
            raise ParameterError(
                f"option {key!r} applies to none of the methods {', '.join(methods)}; "
                f"valid: {', '.join(valid) or '(none)'}"
            )


def methods_help() -> str:
    """One line per method: name, summary and option keys (for ``--help``), plug-ins
    included."""
    load_plugins()
    width = max(len(name) for name in METHODS)
    lines = []
    for name, info in METHODS.items():
        names = option_names(name)
        keys = f" [options: {', '.join(names)}]" if names else ""
        lines.append(f"  {name:<{width}}  {info.summary or info.style.label}{keys}")
    return "\n".join(lines)


def method_style(method: str) -> PlotStyle:
    """Colour and label of ``method`` in the plots (an unregistered name: next colour, itself)."""
    info = METHODS.get(method)
    return info.style if info is not None else PlotStyle(None, method)
