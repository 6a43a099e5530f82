"""The controller of a run spec: a registered method by name with its options, or a Python
object."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from onewheel_mj.params import ParameterError
from onewheel_mj.spec.common import is_number


def _option_value(key: str, value: object) -> object:
    if isinstance(value, bool | int | float | str) or value is None:
        if isinstance(value, float) and not math.isfinite(value):
            raise ParameterError(f"controller option {key} must be finite, got {value!r}")
        return value
    if isinstance(value, list | tuple) and all(is_number(v) for v in value):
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
