"""The controller of a run spec: a registered method by name with its options, or a Python
object."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from onewheel_mj.params import ParameterError
from onewheel_mj.spec.common import json_object, plain


class OptionGroup(tuple):
    """A group of options given as a JSON object (e.g. ``"observer": {"gain": [...]}``),
    held as sorted (name, value) pairs so that the spec stays hashable."""


def _option_value(key: str, value: object) -> object:
    if isinstance(value, bool | int | float | str) or value is None:
        if isinstance(value, float) and not math.isfinite(value):
            raise ParameterError(f"controller option {key} must be finite, got {value!r}")
        return value
    if isinstance(value, list | tuple) and not isinstance(value, OptionGroup):
        return tuple(_option_value(key, v) for v in value)
    if isinstance(value, dict | OptionGroup):
        items = value.items() if isinstance(value, dict) else value
        return OptionGroup(sorted((str(k), _option_value(f"{key}.{k}", v)) for k, v in items))
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        try:
            hash(value)
        except TypeError:
            raise ParameterError(f"controller option {key}: a {type(value).__name__} that is "
                                 f"not frozen cannot be held in a spec") from None
        return value  # e.g. ObserverParams(...): written to a file as its fields
    raise ParameterError(f"controller option {key} must be a number, a string, a list, an "
                         f"object of options or an options dataclass, got {value!r}")


def _plain_option(value: object) -> object:
    """An option as it is passed to the controller's options and written to JSON."""
    if isinstance(value, OptionGroup):
        return {k: _plain_option(v) for k, v in value}
    if isinstance(value, tuple):
        return [_plain_option(v) for v in value]
    return value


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
        """The options as given: lists and objects of options as lists and dicts, options
        dataclasses as themselves."""
        return {k: _plain_option(v) for k, v in self.options}

    def with_option(self, key: str, value: object) -> ControllerSpec:
        return ControllerSpec(self.name, {**self.options_dict, key: value})

    def describe(self) -> dict:
        """The JSON form: options dataclasses as their fields (``from_dict`` reads them back as
        objects of options, which the method's options class turns into the dataclass)."""
        return {"name": self.name, "options": {k: plain(v) if dataclasses.is_dataclass(v)
                                               else v for k, v in self.options_dict.items()}}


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
    data = json_object(data, "controller")
    if "object" in data:
        raise ParameterError(f"the run's controller {data.get('name')!r} was a Python object "
                             f"({data['object']}); register it to run it from a spec file")
    unknown = sorted(set(data) - {"name", "options"})
    if unknown:
        raise ParameterError(f"unknown controller field {unknown[0]!r}; known: name, options")
    return ControllerSpec(data.get("name", "A"), data.get("options") or {})


def as_controller(value: Any, options: dict | None = None) -> ControllerSpec | ObjectController:
    """A controller spec from a method name, a ControllerSpec, or a controller object;
    ``options`` (the method's options) only with a name."""
    if options is not None and not isinstance(options, dict):
        raise ParameterError(f"method_options must be a dict of option names and values, got "
                             f"{options!r}")
    if options:
        if not isinstance(value, str | ControllerSpec):
            raise ParameterError("method_options apply to a method given by name, not to a "
                                 "controller object")
        return ControllerSpec(getattr(value, "name", value), options)
    if isinstance(value, ControllerSpec | ObjectController):
        return value
    if isinstance(value, str):
        return ControllerSpec(value)
    if callable(getattr(value, "step", None)) and callable(getattr(value, "reset", None)):
        return ObjectController(value)
    raise ParameterError(f"a controller is a method name or an object with reset() and "
                         f"step(), got {value!r}")
