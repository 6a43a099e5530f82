"""The controller registry: every method by name.

One :class:`~.method.MethodInfo` per method in :data:`METHODS` (the paper's order: A, B,
C, D, then ``const``, ``skyhook``, ``lqr``). Everything that needs to know the methods
reads it: :func:`make_controller` (``onewheel_mj.run(method=...)``, the tasks, the
studies), the valid ``--option`` keys and their error messages (:func:`parse_options`;
the rules are :mod:`.options`'), the CLI's method help (:func:`methods_help`) and the
legends' labels. A name not registered is looked for in the plug-ins (:mod:`.plugins`).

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

    @register("mine", options=GainOptions, summary="v = -gain z1'", label="velocity feedback")
    def _build(params, options):
        return VelocityFeedback(options.gain)

    onewheel_mj.run(method="mine", method_options={"gain": 0.02})

The builder takes ``(params: RigParams, options)``, ``options`` being an instance of
the options class (``None`` when the method has none). A plain factory
``factory(params, name=default, ...)`` may also be stored directly,
``METHODS["mine"] = factory``: its keyword parameters become its options. Its colour in
the plots is :data:`onewheel_mj.report.style.METHOD_COLORS`'.
"""

from __future__ import annotations

from collections.abc import Callable

from onewheel_mj.controllers import options as _options
from onewheel_mj.controllers import plugins as _plugins
from onewheel_mj.controllers import policy as _policy
from onewheel_mj.controllers.base import Controller
from onewheel_mj.controllers.method import Builder, MethodInfo
from onewheel_mj.controllers.plugins import ENTRY_POINT_GROUP, method_from_object
from onewheel_mj.params import ParameterError, RigParams

__all__ = [
    "ENTRY_POINT_GROUP", "METHODS", "MethodInfo", "MethodRegistry", "check_study_options",
    "load_plugins", "make_controller", "method_from_object", "method_info", "method_label",
    "methods_help", "option_defaults", "option_names", "options_for", "parse_options",
    "register", "register_reference",
]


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
    label: str | None = None,
    replace: bool = False,
    batched: bool = False,
):
    """Register method ``name``; usable as ``register(name, build, ...)`` or as a decorator.

    ``build(params, options) -> Controller``; ``options`` is the options dataclass (or
    None); ``label`` names it in legends (default: the name). ``batched=True`` declares
    that its controllers step a batch of rigs at once (see :class:`MethodInfo`): then
    studies run it on the batched engine. Registering a name twice is an error unless
    ``replace=True``.
    """

    def add(builder: Builder) -> Builder:
        if name in METHODS and not replace:
            raise ValueError(f"method {name!r} is already registered (replace=True to replace)")
        METHODS[name] = MethodInfo(name, summary, options, builder,
                                   label if label is not None else name, batched)
        return builder

    return add if build is None else add(build)


def method_info(method: str) -> MethodInfo:
    """The registered method ``method``; a :class:`ParameterError` naming the choices if none.

    ``policy:FILE`` loads a trained policy (:mod:`.policy`); another name not yet registered
    is looked up in the plug-ins (:func:`load_plugins`) and, when it reads
    ``package.module:Object``, imported (:func:`register_reference`).
    """
    info = METHODS.get(method)
    if info is None and isinstance(method, str) and method.startswith(_policy.PREFIX):
        info = METHODS[method] = _policy.policy_method(method)
    if info is None and isinstance(method, str):
        load_plugins()
        info = METHODS.get(method)
        if info is None and ":" in method:
            info = register_reference(method)
    if info is None:
        raise ParameterError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}, "
                             f"package.module:Class or policy:FILE")
    return info


def load_plugins() -> list[str]:
    """Register the controllers of the ``onewheel_mj.controllers`` entry points not yet
    loaded; return their names (:func:`.plugins.load_entry_points`)."""
    return _plugins.load_entry_points(METHODS)


def register_reference(reference: str) -> MethodInfo:
    """Register ``package.module:Object`` (a controller class or factory, see
    :func:`method_from_object`) under that name, so that a spec naming it reruns."""
    info = _plugins.reference_method(reference)
    METHODS[reference] = info
    return info


def option_names(method: str) -> tuple[str, ...]:
    """The option keys ``method`` accepts (empty when it has none)."""
    info = method_info(method)
    return () if info.options is None else tuple(_options.option_names_of(info.options))


def option_defaults(method: str) -> dict:
    """``{option: default}`` for every option of ``method`` (groups as whole default objects)."""
    info = method_info(method)
    return {} if info.options is None else _options.defaults_of(info.options)


def parse_options(method: str, options: dict | None = None):
    """``options`` (keyword values) as an instance of ``method``'s options class, validated
    (the rules: :mod:`.options`).

    Returns None for a method without options (any option is then an error).
    """
    return _options.parse(method_info(method).options, dict(options or {}), method)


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
        lines.append(f"  {name:<{width}}  {info.summary or info.label}{keys}")
    return "\n".join(lines)


def method_label(method: str) -> str:
    """The legend label of ``method``: its registered label (an unregistered name: itself)."""
    info = METHODS.get(method)
    return info.label if info is not None else method
