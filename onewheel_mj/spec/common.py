"""What every part of a run spec shares: the run's constants and the small validators."""

from __future__ import annotations

import dataclasses
from typing import Any

from onewheel_mj.errors import ParameterError, is_number
from onewheel_mj.friction import FrictionConfig

CONTROL_DT = 0.01  # s; the paper's 10 ms sampling
BACKENDS = ("mujoco", "ode", "ode2")
# Process RMS of the road input w = fe / K used when none is given [m]. A calibrated
# unknown, not a paper value: the paper gives no amplitude. It is what `onewheel reproduce`
# finds on the MuJoCo rig at 5 Hz so that Method A's mean RMS body acceleration is the
# paper's 0.8732 m/s^2 (a test keeps it within 3% of a fresh calibration).
DEFAULT_ROAD_RMS = 1.43e-3
DEFAULT_SETTLE = 2.0  # s, not recorded
DEFAULT_DURATION = 10.0  # s, recorded


def choice(what: str, value: object, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ParameterError(f"unknown {what} {value!r}; choose one of {', '.join(choices)}")


def samples(seconds: float, what: str) -> int:
    """Whole 10 ms samples in ``seconds`` (which must be a multiple of 10 ms)."""
    if not (is_number(seconds) and seconds >= 0):
        raise ParameterError(f"{what} must be a finite number of seconds >= 0, got {seconds!r}")
    n = round(seconds / CONTROL_DT)
    if abs(n * CONTROL_DT - seconds) > 1e-9:
        raise ParameterError(f"{what} must be a multiple of 10 ms, got {seconds!r}")
    return int(n)


def plain(obj: Any) -> Any:
    if isinstance(obj, FrictionConfig):  # its mode is its class, not a field
        return obj.to_dict()
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple | list):
        return [plain(v) for v in obj]
    return obj


def json_object(data: Any, where: str) -> dict:
    """``data`` as a dict, or one ParameterError naming ``where`` (a spec file's part)."""
    if not isinstance(data, dict):
        raise ParameterError(f"{where} must be a JSON object, got {data!r}")
    return dict(data)


def build(cls: type, data: Any, where: str) -> Any:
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
