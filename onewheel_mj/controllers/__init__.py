"""Controllers: one interface (:mod:`.base`), used unchanged by every backend and the task.

:func:`make_controller` builds one by method name (``METHODS``).
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable

from onewheel_mj.controllers.base import ConstantVoltage, Controller, Passive
from onewheel_mj.params import ParameterError, RigParams


def _passive(params: RigParams, **options) -> Controller:
    if options:
        raise ParameterError(f"method A takes no options, got {sorted(options)}")
    return Passive()


def _constant(params: RigParams, voltage: float = 1.0, t_on: float = 0.0) -> Controller:
    for name, value in (("voltage", voltage), ("t_on", t_on)):
        if not (isinstance(value, int | float) and not isinstance(value, bool)
                and math.isfinite(value)):
            raise ParameterError(f"method const: {name} must be a finite number, got {value!r}")
    return ConstantVoltage(voltage, t_on)


# name -> factory(params, **options). Closed-loop methods register themselves below.
METHODS: dict[str, Callable[..., Controller]] = {"A": _passive, "const": _constant}


def options_for(method: str, options: dict) -> dict:
    """The subset of ``options`` that ``method``'s factory accepts (for study-wide options)."""
    factory = METHODS.get(method)
    if factory is None:
        return {}
    parameters = inspect.signature(factory).parameters
    if any(p.kind is p.VAR_KEYWORD for p in parameters.values()) and method != "A":
        return dict(options)
    return {k: v for k, v in options.items() if k in parameters}


def check_study_options(methods: list[str], options: dict) -> None:
    """Raise if an option applies to none of ``methods`` (a misspelling would be ignored)."""
    for key in options:
        if not any(key in options_for(m, {key: None}) for m in methods):
            raise ParameterError(
                f"option {key!r} applies to none of the methods {', '.join(methods)}"
            )


def make_controller(method: str, params: RigParams | None = None, **options) -> Controller:
    """The controller for ``method`` (see ``METHODS``) on a rig with ``params``."""
    if method not in METHODS:
        raise ParameterError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    factory = METHODS[method]
    parameters = inspect.signature(factory).parameters
    if not any(p.kind is p.VAR_KEYWORD for p in parameters.values()):
        unknown = [k for k in options if k not in parameters or k == "params"]
        if unknown:
            raise ParameterError(f"method {method}: unknown option {unknown[0]!r}")
    return factory(params or RigParams(), **options)


# Registers B, C, D, skyhook and lqr into METHODS (imported last: it imports METHODS).
from onewheel_mj.controllers import methods as _methods  # noqa: E402, F401
