"""The paper's Methods B, C, D and the baselines, registered in ``controllers.METHODS``.

=========  ===========================================================  ==================
name       controller                                                   options
=========  ===========================================================  ==================
B          fuzzy reasoning on s, no compensator                          fuzzy fields
C          fuzzy reasoning on the lead-lag compensated s                 + compensator fields
D          C plus disturbance-observer feedback v = u_f + g_d what / 77  + observer fields,
                                                                         ``g_d``, ``observer_sign``
skyhook    v = -c_sky z1' / 77                                           ``sky_damping``
lqr        v = -K x, LQR on the reduced model with the paper's J         LQR fields
=========  ===========================================================  ==================

Options are keyword arguments (``method_options`` of :func:`onewheel_mj.run`): either a
whole parameter object (``fuzzy=FuzzyParams(...)``, ``compensator=...``, ``observer=...``,
``skyhook=...``, ``lqr=...``) or its fields by name (``beta=30``, ``lead_ratio=4``,
``observer_force="commanded"``, ``sky_damping=800``...). An unknown option is an error
that names it. Text values from a command line are accepted for tuple fields
(``observer_gain="0,0,0.03,0"``) and booleans (``actuator_model=false``). Each factory's
signature lists its options, so ``controllers.options_for`` can pick a method's own
options out of study-wide ones.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from collections.abc import Callable

import numpy as np

from onewheel_mj.backends.base import SensorReading
from onewheel_mj.controllers import METHODS
from onewheel_mj.controllers.baselines import Lqr, LqrParams, Skyhook, SkyhookParams
from onewheel_mj.controllers.compensator import CompensatorParams, discretize_compensator
from onewheel_mj.controllers.fuzzy import FuzzyParams, FuzzyReasoner
from onewheel_mj.controllers.observer import DisturbanceObserver, ObserverParams, output_like
from onewheel_mj.model import CONTROL_DT
from onewheel_mj.params import ParameterError, RigParams

# Method D's observer feedback gain [N/m] (SPEC 3); its sign is a separate option.
OBSERVER_FEEDBACK_GAIN = 3500.0
# Sign of g_d: the printed matrices lost their minus signs (SPEC 3); v = u_f + sign g_d what / 77.
# Measured on the MuJoCo rig (default road_rms, seeds 0-7, every seed the same way): at the
# paper's 5 Hz, +1 gives RMS z1'' 0.842 m/s^2 against 1.006 for -1 (16 % lower; D then beats C,
# as in the paper); at 2.5 Hz -1 is 18 % lower (0.209 against 0.254). -1 is the quasi-static
# sign (u = -k w keeps the body still at DC); the 35 ms dead time and the valve filter turn
# the force by more than 90 deg above about 3 Hz, which is where the 5 Hz test's energy is.
# Default: the paper's main (5 Hz) protocol.
DEFAULT_OBSERVER_SIGN = +1


class FuzzyController:
    """Methods B, C, D: function-type fuzzy control, optional compensator and observer.

    ``step`` computes s = (alpha z1'' + beta z1' + gamma z1) / s_max (the numerator
    through Gc when a compensator is given), u_f = fuzzy(s), and with an observer adds
    ``observer_sign g_d what / 77``. Works on one rig or a batch.

    Attributes
    ----------
    fuzzy_variable : float or ndarray
        The normalised fuzzy input s of the last step (after the compensator).
    road_estimate : float or ndarray
        The observer's what [m] of the last step (NaN without observer).
    """

    def __init__(
        self,
        rig: RigParams,
        name: str,
        fuzzy: FuzzyParams | None = None,
        compensator: CompensatorParams | None = None,
        observer: ObserverParams | None = None,
        g_d: float = OBSERVER_FEEDBACK_GAIN,
        observer_sign: int = DEFAULT_OBSERVER_SIGN,
        dt: float = CONTROL_DT,
    ) -> None:
        if not (isinstance(g_d, int | float) and math.isfinite(g_d) and g_d >= 0):
            raise ParameterError(
                f"g_d must be a finite gain >= 0 N/m (its sign is observer_sign), got {g_d!r}"
            )
        if observer_sign not in (1, -1):
            raise ParameterError(f"observer_sign must be +1 or -1, got {observer_sign!r}")
        self.rig, self.name = rig, name
        self.reasoner = FuzzyReasoner(fuzzy)
        self.compensator = None if compensator is None else discretize_compensator(compensator, dt)
        self.observer = None if observer is None else DisturbanceObserver(rig, observer, dt)
        self.observer_gain_force = observer_sign * float(g_d)  # N/m, signed
        self.reset()

    def reset(self) -> None:
        if self.compensator is not None:
            self.compensator.reset()
        if self.observer is not None:
            self.observer.reset()
        self.road_estimate: float | np.ndarray = float("nan")
        self.fuzzy_variable: float | np.ndarray = float("nan")

    def step(self, reading: SensorReading) -> float | np.ndarray:
        body = [np.asarray(v, dtype=float)
                for v in (reading.body_acc, reading.body_vel, reading.body_disp)]
        numerator = self.reasoner.switching_variable(*body)
        if self.compensator is not None:
            numerator = self.compensator(numerator)
        s = numerator / self.reasoner.params.s_max
        voltage = self.reasoner.output(s)
        self.fuzzy_variable = output_like(s)
        if self.observer is not None:
            road = np.asarray(self.observer.update(reading))
            voltage = voltage + self.observer_gain_force * road / self.rig.actuator.force_per_volt
            limit = self.rig.actuator.max_voltage
            self.observer.provisional(np.clip(voltage, -limit, limit))
            self.road_estimate = output_like(road)
        return output_like(voltage)

    def applied(self, voltage: float | np.ndarray) -> None:
        """The (saturated) valve voltage [V] applied after the last step (feeds the observer)."""
        if self.observer is not None:
            self.observer.applied(voltage)


def _coerce(cls: type, name: str, value: object) -> object:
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


def _split_options(
    method: str, options: dict, groups: dict[str, type]
) -> dict[str, object | None]:
    """Route flat field options (and whole parameter objects) to their dataclass groups."""
    options = dict(options)
    built: dict[str, object | None] = {}
    for group, cls in groups.items():
        whole = options.pop(group, None)
        fields = {f.name for f in dataclasses.fields(cls)}
        flat = {k: _coerce(cls, k, options.pop(k)) for k in list(options) if k in fields}
        if whole is not None and not isinstance(whole, cls):
            raise ParameterError(
                f"method {method}: option {group!r} must be a {cls.__name__}, got "
                f"{type(whole).__name__}"
            )
        base = whole if whole is not None else cls()
        built[group] = dataclasses.replace(base, **flat) if flat else base
    built["_rest"] = options
    return built


def _reject_rest(method: str, rest: dict, allowed: tuple[str, ...] = ()) -> dict:
    unknown = sorted(k for k in rest if k not in allowed)
    if unknown:
        raise ParameterError(f"method {method}: unknown option {unknown[0]!r}")
    return rest


def _with_signature(
    factory: Callable, groups: dict[str, type], extra: tuple[str, ...] = ()
) -> Callable:
    """Give ``factory(params, **options)`` a signature naming every option it accepts."""
    names = [*groups, *(f.name for cls in groups.values() for f in dataclasses.fields(cls)),
             *extra]
    keyword = [inspect.Parameter(n, inspect.Parameter.KEYWORD_ONLY, default=None) for n in names]
    params = inspect.Parameter("params", inspect.Parameter.POSITIONAL_OR_KEYWORD)
    factory.__signature__ = inspect.Signature([params, *keyword])
    return factory


def _fuzzy_method(
    name: str, with_compensator: bool, with_observer: bool
) -> Callable[..., FuzzyController]:
    groups: dict[str, type] = {"fuzzy": FuzzyParams}
    if with_compensator:
        groups["compensator"] = CompensatorParams
    if with_observer:
        groups["observer"] = ObserverParams
    extra = ("g_d", "observer_sign") if with_observer else ()

    def factory(params: RigParams, **options) -> FuzzyController:
        built = _split_options(name, options, groups)
        rest = _reject_rest(name, built.pop("_rest"), extra)
        return FuzzyController(params, name, **built, **rest)

    factory.__doc__ = f"Method {name} (see :mod:`onewheel_mj.controllers.methods`)."
    return _with_signature(factory, groups, extra)


def _skyhook(params: RigParams, **options) -> Skyhook:
    built = _split_options("skyhook", options, {"skyhook": SkyhookParams})
    _reject_rest("skyhook", built["_rest"])
    return Skyhook(params, built["skyhook"])


def _lqr(params: RigParams, **options) -> Lqr:
    built = _split_options("lqr", options, {"lqr": LqrParams})
    _reject_rest("lqr", built["_rest"])
    return Lqr(params, built["lqr"])


METHODS.update(
    B=_fuzzy_method("B", with_compensator=False, with_observer=False),
    C=_fuzzy_method("C", with_compensator=True, with_observer=False),
    D=_fuzzy_method("D", with_compensator=True, with_observer=True),
    skyhook=_with_signature(_skyhook, {"skyhook": SkyhookParams}),
    lqr=_with_signature(_lqr, {"lqr": LqrParams}),
)
