"""The excitation of a run spec: one frozen dataclass per kind, registered in
:data:`EXCITATIONS`."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar

from onewheel_mj.excitation import RECORD_NYQUIST, SHAPES, Excitation, fade_for, random_road
from onewheel_mj.params import ParameterError
from onewheel_mj.spec.common import (
    CONTROL_DT,
    DEFAULT_ROAD_RMS,
    build,
    choice,
    is_integer,
    is_number,
    json_object,
)

DEFAULT_ORDER = 4  # Butterworth order of the "butterworth" shape


@dataclass(frozen=True)
class RandomExcitation:
    """Gaussian random road, band-limited (the paper's excitation), from the run's seed.

    ``road_rms`` is the process RMS of the road input w = fe / K [m]; ``shape`` the
    spectrum's shape (``ideal`` band limit, or ``butterworth`` of ``order``). The force
    fades in over min(0.5 s, settle) (:func:`onewheel_mj.excitation.fade_for`).
    """

    kind: ClassVar[str] = "random"
    bandwidth: float = 5.0
    road_rms: float = DEFAULT_ROAD_RMS
    shape: str = "ideal"
    order: int = DEFAULT_ORDER

    def __post_init__(self) -> None:
        if not (is_number(self.bandwidth) and 0 < self.bandwidth < RECORD_NYQUIST):
            raise ParameterError(
                f"bandwidth must be > 0 and below the record's Nyquist frequency "
                f"{RECORD_NYQUIST:g} Hz, got {self.bandwidth!r}"
            )
        if not (is_number(self.road_rms) and self.road_rms > 0):
            raise ParameterError(f"road_rms must be a finite number > 0 m, got {self.road_rms!r}")
        choice("excitation shape", self.shape, SHAPES)
        if not (is_integer(self.order) and self.order >= 1):
            raise ParameterError(f"Butterworth order must be an integer >= 1, got {self.order!r}")
        if self.shape != "butterworth" and self.order != DEFAULT_ORDER:
            raise ParameterError(f"order {self.order!r} applies to shape 'butterworth' only, "
                                 f"not to shape {self.shape!r}")
        object.__setattr__(self, "order", int(self.order))
        object.__setattr__(self, "bandwidth", float(self.bandwidth))
        object.__setattr__(self, "road_rms", float(self.road_rms))

    def build(self, spec: Any) -> Excitation:
        """The :class:`~onewheel_mj.excitation.Excitation` of the run of ``spec`` (a
        :class:`~onewheel_mj.spec.RunSpec`: its settle, duration, seed and rig)."""
        return random_road(spec.settle + spec.duration + CONTROL_DT, self.bandwidth,
                           self.road_rms, spec.seed, spec.rig.support_stiffness,
                           shape=self.shape, order=self.order, fade=fade_for(spec.settle))

    def describe(self) -> dict:
        return {"kind": self.kind, **dataclasses.asdict(self)}


@dataclass(frozen=True, eq=False)
class CustomExcitation:
    """An :class:`~onewheel_mj.excitation.Excitation` object given from Python.

    It runs, but a file cannot rebuild it: its spec records only the description.
    """

    kind: ClassVar[str] = "custom"
    excitation: Any = None

    def __post_init__(self) -> None:
        if not isinstance(self.excitation, Excitation):
            raise ParameterError(f"excitation must be an onewheel_mj.excitation.Excitation, got "
                                 f"{self.excitation!r}")

    def build(self, spec: Any) -> Excitation:
        return self.excitation

    def describe(self) -> dict:
        return {"kind": self.kind, "description": getattr(self.excitation, "description", "")}


# kind -> spec class; a new excitation kind is a frozen dataclass with ``kind``, ``build`` and
# ``describe``, registered here.
EXCITATIONS: dict[str, type] = {"random": RandomExcitation}


def excitation_from_dict(data: dict):
    data = json_object(data, "excitation")
    kind = data.pop("kind", "random")
    if kind == "custom":
        raise ParameterError("the run's excitation was a Python object (kind 'custom'); a "
                             "spec file cannot rebuild it")
    if kind not in EXCITATIONS:
        raise ParameterError(f"unknown excitation kind {kind!r}; choose one of "
                             f"{', '.join(EXCITATIONS)}")
    return build(EXCITATIONS[kind], data, "excitation")
