"""Declared unknowns and variations: ``NAME=LOW..HIGH``, ``NAME=a,b,c``, ``NAME=+-10%``.

An *unknown* (``fit``, ``tune``) is a spec field with bounds, or a list of choices for a
field that takes names or a few integers (``observer_sign=-1,1``, ``order=1,2,4``). A name may
end in ``@TABLE`` (``road_rms@3``): the unknown then applies to that target table only (an
amplitude per table instead of the paper's one amplitude for both).

A *variation* (``montecarlo``) is a range to sample uniformly: ``LOW..HIGH`` or ``+-X%`` of the
nominal value (``+-X`` with a unit: an absolute half-width).

Numbers may carry one unit, parsed only where unambiguous: ``20..50ms``, ``20ms..50ms``,
``1.2..1.6mm``, ``+-5ms``; ``ms`` and ``mm`` mean 1e-3, ``s``, ``m``, ``Hz``, ``N`` mean 1
(SI inside; nothing checks that the unit fits the field's dimension, so the unit is only a
scale). Anything else is an error naming the text. The MuJoCo dead time moves on the
timestep's grid (1 ms by default): its delay buffer holds whole steps.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from onewheel_mj.errors import ParameterError
from onewheel_mj.params import SAMPLE_PERIOD
from onewheel_mj.spec import RunSpec, resolve
from onewheel_mj.spec.model import AUTO, MAX_AUTO_TIMESTEP

UNIT_SCALES = {"ms": 1e-3, "mm": 1e-3, "s": 1.0, "m": 1.0, "Hz": 1.0, "N": 1.0}
_NUMBER = r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?"
_UNIT = "|".join(sorted(UNIT_SCALES, key=len, reverse=True))
_RANGE = re.compile(rf"^({_NUMBER})\s*({_UNIT})?\s*\.\.\s*({_NUMBER})\s*({_UNIT})?$")
_PLUSMINUS = re.compile(rf"^(?:\+-|±)\s*({_NUMBER})\s*(%|{_UNIT})?$")


@dataclass(frozen=True)
class Unknown:
    """One declared unknown: a spec field (``path``) with bounds or choices.

    ``name`` is what was typed (before ``=``, including any ``@table``), ``table`` the target
    table it is restricted to (None: every table), ``integer`` True when the field holds an
    integer (values are rounded).
    """

    name: str
    path: str
    low: float | None = None
    high: float | None = None
    choices: tuple | None = None
    table: str | None = None
    integer: bool = False
    step: float | None = None  # values on a grid of this spacing from ``low``

    def value(self, unit: float):
        """The field's value at ``unit`` in [0, 1] (the optimisers' coordinate)."""
        unit = min(max(float(unit), 0.0), 1.0)
        if self.choices is not None:
            return self.choices[min(int(unit * len(self.choices)), len(self.choices) - 1)]
        if self.high == self.low:
            return self.low  # exactly the given value (a zero variation is the nominal)
        value = self.low + unit * (self.high - self.low)
        value = float(f"{value:.12g}")  # the start's value comes back as it was given
        if self.step:
            value = self.low + round((value - self.low) / self.step) * self.step
            value = min(round(value, 12), self.high)
        return int(round(value)) if self.integer else value

    def sample(self, unit: float):
        """The value a uniform draw ``unit`` in [0, 1) stands for: :meth:`value`, except
        that an integer field takes each integer of its bounds with equal chance (rounding
        would give the two ends half a chance each)."""
        if not (self.integer and self.choices is None):
            return self.value(unit)
        low, high = int(self.low), int(self.high)
        return min(low + int(float(unit) * (high - low + 1)), high)

    def unit(self, value) -> float:
        """The [0, 1] coordinate of ``value`` (the middle of a choice's interval)."""
        if self.choices is not None:
            return (self.choices.index(value) + 0.5) / len(self.choices)
        span = self.high - self.low
        return 0.5 if span == 0 else min(max((value - self.low) / span, 0.0), 1.0)

    def bounds(self) -> list:
        """``[low, high]``, or the list of choices."""
        return list(self.choices) if self.choices is not None else [self.low, self.high]

    @property
    def numeric(self) -> bool:
        return self.choices is None


def _number(text: str, unit: str | None, where: str) -> float:
    value = float(text) * UNIT_SCALES.get(unit or "", 1.0)
    if not math.isfinite(value):
        raise ParameterError(f"{where}: {text!r} is not a finite number")
    return value


def split_assignment(text: str, what: str) -> tuple[str, str]:
    """``NAME=VALUE`` as (name, value), or a ParameterError naming ``text``."""
    if not isinstance(text, str) or "=" not in text:
        raise ParameterError(f"{what} {text!r} must look like NAME=LOW..HIGH")
    name, value = (part.strip() for part in text.split("=", 1))
    if not name or not value:
        raise ParameterError(f"{what} {text!r} must look like NAME=LOW..HIGH")
    return name, value


def parse_range(text: str, where: str) -> tuple[float, float]:
    """``LOW..HIGH`` with an optional unit as (low, high) in SI; low <= high."""
    match = _RANGE.match(text)
    if not match:
        raise ParameterError(f"{where}: {text!r} is not LOW..HIGH (e.g. 0.01..0.04 or "
                             f"10..40ms)")
    lo, lo_unit, hi, hi_unit = match.groups()
    if lo_unit and hi_unit and lo_unit != hi_unit:
        raise ParameterError(f"{where}: {text!r} mixes units {lo_unit} and {hi_unit}")
    if lo_unit and not hi_unit:
        raise ParameterError(f"{where}: {text!r}: put the unit after both numbers or after "
                             f"the second only")
    unit = hi_unit or lo_unit
    low, high = _number(lo, unit, where), _number(hi, unit, where)
    if low > high:
        raise ParameterError(f"{where}: {text!r} has LOW above HIGH")
    return low, high


def _choice(text: str):
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def current_value(spec: RunSpec, path: str):
    """The value of the dotted ``path`` in ``spec`` (a controller option: its default when
    the controller does not set it; None when no such option is known)."""
    head, _, rest = path.partition(".")
    if head == "controller":
        from onewheel_mj.controllers import option_defaults

        options = dict(getattr(spec.controller, "options", ()))
        if rest in options:
            return options[rest]
        for method in ("D", "C", "B", "skyhook", "lqr"):
            defaults = option_defaults(method)
            if rest in defaults:
                return defaults[rest]
        return None
    obj = spec
    for part in path.split("."):
        if part == "friction" and obj is getattr(spec, "model", None):
            obj = spec.model.friction
            continue
        if not hasattr(obj, part):
            return None
        obj = getattr(obj, part)
    return obj


def parse_unknown(text: str, spec: RunSpec, what: str = "--unknowns") -> Unknown:
    """``NAME[@TABLE]=LOW..HIGH`` or ``NAME[@TABLE]=a,b,...`` as an :class:`Unknown`."""
    name, value = split_assignment(text, what)
    field, _, table = name.partition("@")
    path = resolve(field)
    where = f"{what} {name}"
    current = current_value(spec, path)
    integer = isinstance(current, int) and not isinstance(current, bool)
    if "," in value:
        choices = tuple(_choice(v.strip()) for v in value.split(","))
        if len(set(choices)) != len(choices) or "" in choices:
            raise ParameterError(f"{where}: the choices {value!r} must be distinct")
        return Unknown(name, path, choices=choices, table=table or None)
    low, high = parse_range(value, where)
    if integer and (low != int(low) or high != int(high)):
        raise ParameterError(f"{where}: {path} holds an integer; give integer bounds")
    return Unknown(name, path, low, high, table=table or None, integer=integer,
                   step=grid_step(spec, path))


def grid_step(spec: RunSpec, path: str) -> float | None:
    """The spacing a field's values must keep: the MuJoCo dead time is a whole number of
    physics steps (a delay buffer), so it moves on the timestep's grid (with the ``auto``
    step, on the 5/3 ms grid of its coarsest step, so that candidates from a low bound on it
    all run at that step); the control period is a whole number of 10 ms samples."""
    if path == "rig.actuator.dead_time" and spec.backend == "mujoco":
        return MAX_AUTO_TIMESTEP if spec.model.timestep == AUTO else spec.model.timestep
    if path == "rig.control_period":  # whole samples of the loop (docs/model.md §9.7)
        return SAMPLE_PERIOD
    return None


def parse_variation(text: str, spec: RunSpec, what: str = "--vary") -> Unknown:
    """``NAME=+-X%``, ``NAME=+-X[unit]`` or ``NAME=LOW..HIGH`` as bounds to sample uniformly
    (an :class:`Unknown` used as a range); ``+-`` is relative to the field's value in
    ``spec``."""
    name, value = split_assignment(text, what)
    path = resolve(name)
    where = f"{what} {name}"
    match = _PLUSMINUS.match(value)
    step = grid_step(spec, path)
    current = current_value(spec, path)
    integer = isinstance(current, int) and not isinstance(current, bool)
    if not match:
        low, high = parse_range(value, where)
        return _variation(name, path, low, high, step, integer, where)
    amount, unit = match.groups()
    if not (isinstance(current, int | float) and not isinstance(current, bool)):
        raise ParameterError(f"{where}: +- needs a numeric field with a nominal value; "
                             f"{path} has {current!r}")
    if unit == "%":
        half = abs(float(current)) * float(amount) / 100.0
    else:
        half = _number(amount, unit, where)
    if half < 0:
        raise ParameterError(f"{where}: {value!r}: the half-width must be >= 0")
    return _variation(name, path, float(current) - half, float(current) + half, step,
                      integer, where)


def _variation(name: str, path: str, low: float, high: float, step: float | None,
               integer: bool, where: str) -> Unknown:
    """A variation's range; a field holding an integer (a Butterworth order) needs integer
    bounds, and is sampled over its integers."""
    if integer and (low != int(low) or high != int(high)):
        raise ParameterError(f"{where}: {path} holds an integer; give integer bounds "
                             f"(got {low:g}..{high:g})")
    return Unknown(name, path, low, high, step=step, integer=integer)


def unknowns_from_bounds(bounds: dict, spec: RunSpec) -> list[Unknown]:
    """The unknowns of a fit's JSON or state (``{name: [low, high] or [choices...]}``, as
    :meth:`Unknown.bounds` writes them), parsed again against ``spec``. Bounds are floats
    (``[1.0, 8.0]``); two choices that are integers (``observer_sign=-1,1``: ``[-1, 1]``)
    are choices, not the range -1..1 with a 0 in it."""
    out = []
    for name, values in bounds.items():
        if len(values) == 2 and all(isinstance(b, float) for b in values):
            text = f"{name}={values[0]!r}..{values[1]!r}"
        else:
            text = f"{name}={','.join(str(b) for b in values)}"
        out.append(parse_unknown(text, spec))
    return out
