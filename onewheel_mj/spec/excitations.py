"""The excitation of a run spec: one frozen dataclass per kind, registered in
:data:`EXCITATIONS`."""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
from dataclasses import dataclass
from typing import Any, ClassVar

from onewheel_mj.excitation import (
    ISO8608_BAND,
    ISO8608_CLASSES,
    RECORD_NYQUIST,
    SHAPES,
    Excitation,
    chirp_road,
    fade_for,
    fade_in,
    iso8608_road,
    profile_road,
    random_road,
    read_profile,
    road_bump,
    sine_force,
    step_force,
)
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


def _length(spec: Any) -> float:
    """The excitation's length for a run of ``spec``: settle + duration + one sample."""
    return spec.settle + spec.duration + CONTROL_DT


def _number(what: str, value: Any, low: float = 0.0, strict: bool = True,
            unit: str = "") -> None:
    ok = is_number(value) and (value > low if strict else value >= low)
    if not ok:
        raise ParameterError(f"{what} must be a finite number {'>' if strict else '>='} "
                             f"{low:g}{unit}, got {value!r}")


def _described(exc: Excitation, description: str) -> Excitation:
    return Excitation(exc.force_samples, exc.sample_dt, exc.support_stiffness, description)


class _Road:
    """What the deterministic road kinds share: their file form."""

    kind: ClassVar[str]

    def describe(self) -> dict:
        return {"kind": self.kind, **dataclasses.asdict(self)}


@dataclass(frozen=True)
class BumpExcitation(_Road):
    """One raised-cosine road bump of ``height`` [m] lasting ``length`` [s], starting
    ``start`` seconds after the record begins (the seed plays no part)."""

    kind: ClassVar[str] = "bump"
    height: float = 5e-3
    length: float = 0.1
    start: float = 0.5

    def __post_init__(self) -> None:
        _number("bump height", self.height, -math.inf, unit=" m")
        _number("bump length", self.length, unit=" s")
        _number("bump start", self.start, strict=False, unit=" s")

    def build(self, spec: Any) -> Excitation:
        exc = road_bump(_length(spec), self.height, self.length, spec.settle + self.start,
                        spec.rig.support_stiffness)
        return _described(exc, f"{exc.description} at {self.start:g} s into the record")


@dataclass(frozen=True)
class StepExcitation(_Road):
    """A road step of ``height`` [m], ``start`` seconds after the record begins (it rises
    over one 1 ms grid interval)."""

    kind: ClassVar[str] = "step"
    height: float = 1e-3
    start: float = 0.5

    def __post_init__(self) -> None:
        _number("step height", self.height, -math.inf, unit=" m")
        _number("step start", self.start, strict=False, unit=" s")

    def build(self, spec: Any) -> Excitation:
        k = spec.rig.support_stiffness
        exc = step_force(_length(spec), self.height * k, spec.settle + self.start, k)
        return _described(exc, f"road step {self.height * 1e3:g} mm at {self.start:g} s into "
                               f"the record")


@dataclass(frozen=True)
class SineExcitation(_Road):
    """A sinusoidal road ``amplitude sin(2 pi f t)`` [m] from the start of the run, faded
    in over min(0.5 s, settle) as the random road."""

    kind: ClassVar[str] = "sine"
    amplitude: float = 2e-3
    frequency: float = 2.0

    def __post_init__(self) -> None:
        _number("sine amplitude", self.amplitude, strict=False, unit=" m")
        if not (is_number(self.frequency) and 0 < self.frequency < RECORD_NYQUIST):
            raise ParameterError(f"sine frequency must be > 0 and below the record's Nyquist "
                                 f"frequency {RECORD_NYQUIST:g} Hz, got {self.frequency!r}")

    def build(self, spec: Any) -> Excitation:
        k = spec.rig.support_stiffness
        exc = fade_in(sine_force(_length(spec), self.amplitude * k, self.frequency, k),
                      fade_for(spec.settle))
        return _described(exc, f"road sine {self.amplitude * 1e3:g} mm {self.frequency:g} Hz")


@dataclass(frozen=True)
class ChirpExcitation(_Road):
    """A linear sine sweep of the road, ``amplitude`` [m], from ``f_start`` at the start of
    the record to ``f_end`` [Hz] at its end (road zero while settling)."""

    kind: ClassVar[str] = "chirp"
    amplitude: float = 2e-3
    f_start: float = 0.5
    f_end: float = 25.0

    def __post_init__(self) -> None:
        _number("chirp amplitude", self.amplitude, strict=False, unit=" m")
        for name in ("f_start", "f_end"):
            value = getattr(self, name)
            if not (is_number(value) and 0 < value < RECORD_NYQUIST):
                raise ParameterError(f"chirp {name} must be > 0 and below the record's "
                                     f"Nyquist frequency {RECORD_NYQUIST:g} Hz, got {value!r}")

    def build(self, spec: Any) -> Excitation:
        exc = chirp_road(_length(spec), self.amplitude, self.f_start, self.f_end,
                         spec.rig.support_stiffness, t_start=spec.settle,
                         sweep_time=spec.duration)
        return _described(exc, f"road chirp {self.f_start:g}-{self.f_end:g} Hz over the record, "
                               f"{self.amplitude * 1e3:g} mm")


# Above this the 10 ms record aliases; the table's 63 Hz mode lies beyond it (README, Roads).
ISO_MAX_FREQUENCY = RECORD_NYQUIST


@dataclass(frozen=True)
class Iso8608Excitation(_Road):
    """A random road of ISO 8608 class ``road_class`` (A-H) driven at ``speed`` [m/s], from
    the run's seed: w(t) = profile(v t), PSD Gd(n0) (n / n0)^-2 with n0 = 0.1 cycle/m
    between the spatial frequencies ``n_min`` and ``n_max`` [cycle/m], and in time below
    ``max_frequency`` [Hz] (at most the record's 50 Hz Nyquist frequency). Faded in over
    min(0.5 s, settle) as the random road."""

    kind: ClassVar[str] = "iso8608"
    road_class: str = "A"
    speed: float = 20.0
    n_min: float = ISO8608_BAND[0]
    n_max: float = ISO8608_BAND[1]
    max_frequency: float = 25.0

    def __post_init__(self) -> None:
        choice("ISO 8608 road class", self.road_class, tuple(ISO8608_CLASSES))
        _number("vehicle speed", self.speed, unit=" m/s")
        _number("n_min", self.n_min, unit=" cycle/m")
        if not (is_number(self.n_max) and self.n_max > self.n_min):
            raise ParameterError(f"n_max must be a finite number > n_min = {self.n_min:g} "
                                 f"cycle/m, got {self.n_max!r}")
        if not (is_number(self.max_frequency) and 0 < self.max_frequency <= ISO_MAX_FREQUENCY):
            raise ParameterError(f"max_frequency must be > 0 and at most the record's Nyquist "
                                 f"frequency {ISO_MAX_FREQUENCY:g} Hz, got {self.max_frequency!r}")
        if not self.speed * self.n_min < self.max_frequency:
            raise ParameterError(
                f"at {self.speed:g} m/s the road starts at {self.speed * self.n_min:.3g} Hz, "
                f"above max_frequency {self.max_frequency:g} Hz: drive slower"
            )

    def build(self, spec: Any) -> Excitation:
        exc = iso8608_road(_length(spec), self.road_class, self.speed, spec.seed,
                           spec.rig.support_stiffness, n_min=self.n_min, n_max=self.n_max,
                           max_frequency=self.max_frequency)
        return fade_in(exc, fade_for(spec.settle))


def _sha256(path: str) -> str:
    try:
        with open(path, "rb") as handle:
            return hashlib.sha256(handle.read()).hexdigest()
    except OSError as exc:
        raise ParameterError(f"road file {path!r}: {exc.strerror}") from None


@dataclass(frozen=True)
class FileExcitation(_Road):
    """A measured road from a CSV file (:func:`onewheel_mj.excitation.read_profile`): time
    [s] and displacement [m], or distance [m] and displacement driven at ``speed`` [m/s].

    The file's time 0 (distance 0) is the start of the run, settling included: the record
    plays the file from ``settle`` on, exactly (linear interpolation between its rows); only
    the first min(0.5 s, settle) are faded in, as the random road. The file is read when
    the spec is made (a bad file is an error before any run); ``path`` is stored absolute
    and ``sha256`` holds the file's hash, so that a spec file reruns the same road or
    refuses to run a changed file.
    """

    kind: ClassVar[str] = "file"
    path: str = ""
    speed: float | None = None
    sha256: str | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.path, str) and self.path):
            raise ParameterError("a file road needs a path (--road-file FILE.csv)")
        if self.speed is not None:
            _number("vehicle speed", self.speed, unit=" m/s")
        object.__setattr__(self, "path", os.path.abspath(self.path))
        read_profile(self.path, self.speed)  # every error of the file, now
        digest = _sha256(self.path)
        if self.sha256 is None:
            object.__setattr__(self, "sha256", digest)
        elif self.sha256 != digest:
            raise ParameterError(f"road file {self.path!r} has changed since the spec was "
                                 f"written (sha256 {digest[:12]}..., the spec has "
                                 f"{str(self.sha256)[:12]}...)")

    def build(self, spec: Any) -> Excitation:
        abscissa, displacement = read_profile(self.path, self.speed)
        exc = profile_road(_length(spec), abscissa, displacement, spec.rig.support_stiffness,
                           self.speed, description=f"road file {os.path.basename(self.path)}"
                           + (f" at {self.speed:g} m/s" if self.speed is not None else ""))
        return fade_in(exc, fade_for(spec.settle))


# kind -> spec class; a new excitation kind is a frozen dataclass with ``kind``, ``build`` and
# ``describe``, registered here.
EXCITATIONS: dict[str, type] = {
    cls.kind: cls for cls in (RandomExcitation, BumpExcitation, SineExcitation, StepExcitation,
                              ChirpExcitation, Iso8608Excitation, FileExcitation)
}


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
