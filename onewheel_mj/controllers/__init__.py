"""Controllers: one interface (:mod:`.base`), used unchanged by every backend and the task.

:func:`make_controller` builds one by method name (``METHODS``).
"""

from __future__ import annotations

from collections.abc import Callable

from onewheel_mj.controllers.base import ConstantVoltage, Controller, Passive
from onewheel_mj.params import ParameterError, RigParams


def _passive(params: RigParams, **options) -> Controller:
    if options:
        raise ParameterError(f"method A takes no options, got {sorted(options)}")
    return Passive()


def _constant(params: RigParams, voltage: float = 1.0, t_on: float = 0.0) -> Controller:
    return ConstantVoltage(voltage, t_on)


# name -> factory(params, **options). Closed-loop methods register themselves below.
METHODS: dict[str, Callable[..., Controller]] = {"A": _passive, "const": _constant}


def options_for(method: str, options: dict) -> dict:
    """The subset of ``options`` that ``method``'s factory accepts (for study-wide options)."""
    import inspect

    factory = METHODS.get(method)
    if factory is None:
        return {}
    parameters = inspect.signature(factory).parameters
    if any(p.kind is p.VAR_KEYWORD for p in parameters.values()) and method != "A":
        return dict(options)
    return {k: v for k, v in options.items() if k in parameters}


def make_controller(method: str, params: RigParams | None = None, **options) -> Controller:
    """The controller for ``method`` (see ``METHODS``) on a rig with ``params``."""
    if method not in METHODS:
        raise ParameterError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    return METHODS[method](params or RigParams(), **options)


# Registers B, C, D, skyhook and lqr into METHODS (imported last: it imports METHODS).
from onewheel_mj.controllers import methods as _methods  # noqa: E402, F401
