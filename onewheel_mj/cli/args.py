"""Argument helpers shared by every ``onewheel`` subcommand: option groups, output-path
checks before any work, ``KEY=VALUE`` parsing, and :func:`spec_from_args`, the one place
where command-line options become a :class:`~onewheel_mj.spec.RunSpec`."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from onewheel_mj import friction
from onewheel_mj.excitation import SHAPES
from onewheel_mj.params import FRICTION_MODES, FrictionConfig, ParameterError, RigParams
from onewheel_mj.spec import (
    BACKENDS,
    CALLBACK_IMPLEMENTATIONS,
    DEFAULT_ROAD_RMS,
    INTEGRATORS,
    ControllerSpec,
    ModelSettings,
    RandomExcitation,
    RunSpec,
)


def writable_file(path: str, what: str) -> Path:
    """Fail before any work if ``path`` cannot be written (no file is left behind)."""
    target = Path(path)
    if target.is_dir():
        raise ParameterError(f"{what} {path!r} is a directory, not a file")
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise ParameterError(f"{what} {path!r}: directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK) or (target.exists() and not os.access(target, os.W_OK)):
        raise ParameterError(f"{what} {path!r} is not writable")
    return target


def writable_dir(path: str, what: str) -> Path:
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise ParameterError(f"{what} {path!r} exists and is not a directory")
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(f"{what} {path!r} cannot be created: {exc.strerror}") from None
    if not os.access(target, os.W_OK):
        raise ParameterError(f"{what} {path!r} is not writable")
    return target


def parse_value(text: str):
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def key_values(items: list[str] | None, what: str) -> dict:
    out = {}
    for item in items or []:
        if "=" not in item:
            raise ParameterError(f"{what} {item!r} must look like NAME=VALUE")
        key, value = item.split("=", 1)
        out[key.strip()] = parse_value(value.strip())
    return out


def params_from(args) -> RigParams:
    changes = key_values(args.set, "--set")
    for key, value in changes.items():
        if not isinstance(value, int | float):
            raise ParameterError(f"--set {key}={value!r}: the value must be a number")
    return RigParams().replace(**changes) if changes else RigParams()


_RUN = RunSpec()  # the defaults every option group states
_MODEL = ModelSettings()
_EXCITATION = RandomExcitation()


def add_rig_options(p: argparse.ArgumentParser, backend: bool = True,
                    friction_options: bool = True) -> None:
    """The rig's options: ``--backend``, the friction mode, and :func:`add_model_options`."""
    if backend:
        p.add_argument("--backend", default=_RUN.backend, choices=BACKENDS,
                       help=f"MuJoCo rig, 3-DOF ODE or reduced 2-DOF ODE (default: "
                            f"{_RUN.backend})")
    if friction_options:
        p.add_argument("--friction", default="none", choices=FRICTION_MODES,
                       help="guide friction mode, MuJoCo only (default: none)")
        p.add_argument("--friction-level", type=float, default=None, metavar="N",
                       help="sliding friction force on body and wheel [N] (default: 0)")
        p.add_argument("--mu", type=float, default=None,
                       help=f"contact mode: bushing-pole friction coefficient (default: "
                            f"{friction.DEFAULT_MU})")
    add_model_options(p)


def add_model_options(p: argparse.ArgumentParser) -> None:
    """``--timestep``, ``--integrator``, ``--callbacks`` (MuJoCo) and ``--set`` (the rig)."""
    p.add_argument("--timestep", type=float, default=_MODEL.timestep,
                   help=f"MuJoCo physics step [s], dividing 10 ms (default: {_MODEL.timestep})")
    p.add_argument("--integrator", default=_MODEL.integrator, choices=INTEGRATORS,
                   help="MuJoCo integrator: RK4 (4th order, default) or implicitfast / Euler "
                        "(1st order; the former default was implicitfast at 0.5 ms)")
    p.add_argument("--callbacks", default=_MODEL.callbacks, choices=CALLBACK_IMPLEMENTATIONS,
                   help=f"MuJoCo callback implementation (default: {_MODEL.callbacks})")
    p.add_argument("--set", action="append", metavar="PARAM=VALUE",
                   help="override a rig parameter, e.g. --set actuator.dead_time=0.012 "
                        "(repeatable)")


def add_excitation_options(p: argparse.ArgumentParser, bandwidth_nargs: str | None = None) -> None:
    if bandwidth_nargs:
        p.add_argument("--bandwidth", type=float, nargs=bandwidth_nargs, default=[5.0, 2.5],
                       metavar="HZ", help="excitation band limits [Hz] (default: 5 2.5)")
    else:
        p.add_argument("--bandwidth", type=float, default=_EXCITATION.bandwidth, metavar="HZ",
                       help=f"excitation band limit [Hz] (default: {_EXCITATION.bandwidth:g})")
    p.add_argument("--duration", type=float, default=_RUN.duration,
                   help=f"recorded time [s] (default: {_RUN.duration:g})")
    p.add_argument("--settle", type=float, default=_RUN.settle,
                   help=f"settling time before the record, not recorded [s] (default: "
                        f"{_RUN.settle:g})")
    p.add_argument("--shape", default=_EXCITATION.shape, choices=SHAPES,
                   help="excitation spectrum shape (default: ideal band limit)")
    p.add_argument("--order", type=int, default=_EXCITATION.order,
                   help=f"Butterworth order (default: {_EXCITATION.order})")


def add_road_rms(p: argparse.ArgumentParser) -> None:
    p.add_argument("--road-rms", type=float, default=None, metavar="M",
                   help=f"process RMS of the road input w = fe/K [m] (default: the calibrated "
                        f"{DEFAULT_ROAD_RMS * 1e3:g} mm)")


def check_outputs(args) -> None:
    """Check ``--json`` and ``--plots`` of a study before it starts."""
    if getattr(args, "json", None):
        writable_file(args.json, "--json")
    if getattr(args, "plots", None):
        writable_dir(args.plots, "--plots")


def default_jobs() -> int:
    """Worker processes for many-run studies: the machine's cores, at most 4."""
    return max(1, min(4, os.cpu_count() or 1))


def add_jobs(p: argparse.ArgumentParser) -> None:
    """``--jobs``: worker processes for a study (results do not depend on it)."""
    p.add_argument("--jobs", type=int, default=default_jobs(),
                   help=f"worker processes; results do not depend on it (default: "
                        f"{default_jobs()}, this machine's cores up to 4)")


def add_study_options(p: argparse.ArgumentParser, plots: str | None) -> None:
    """``--option``, ``--jobs``, ``--json``, ``--plots`` (when ``plots`` says what they are)
    and ``--quiet``: the options every study shares."""
    p.add_argument("--option", action="append", metavar="KEY=VALUE",
                   help="controller option for every method that takes it, e.g. "
                        "observer_sign=-1 (repeatable)")
    add_jobs(p)
    p.add_argument("--json", metavar="OUT.json", help="write the results as JSON")
    if plots:
        p.add_argument("--plots", metavar="DIR", help=f"write {plots} as PNG into DIR")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")



def add_run_options(p: argparse.ArgumentParser) -> None:
    """``--seed`` and ``--road-rms``: the rest of one run's spec beside the rig and excitation
    options."""
    p.add_argument("--seed", type=int, default=_RUN.seed,
                   help=f"excitation seed (default: {_RUN.seed})")
    add_road_rms(p)


def friction_from(args) -> FrictionConfig:
    """The friction mode of ``--friction``, ``--friction-level`` and ``--mu``; a level without
    a mode that has friction, or ``--mu`` without the contact mode, is an error."""
    return friction.from_options(getattr(args, "friction", "none"),
                                 getattr(args, "friction_level", None), getattr(args, "mu", None),
                                 names=("--friction", "--friction-level", "--mu"))


def spec_from_args(args, method: str | None = None, options: dict | None = None) -> RunSpec:
    """The run spec the options of ``args`` describe: the one place the CLI builds it.

    Options a subcommand does not define take the spec's defaults. ``method`` and
    ``options`` name the controller (default: ``--method`` and ``--option``).
    """
    method = method if method is not None else getattr(args, "method", "A")
    if options is None:
        options = key_values(getattr(args, "option", None), "--option")
    model = ModelSettings(
        friction=friction_from(args),
        timestep=getattr(args, "timestep", _MODEL.timestep),
        integrator=getattr(args, "integrator", _MODEL.integrator),
        callbacks=getattr(args, "callbacks", _MODEL.callbacks),
        solver=key_values(getattr(args, "solver", None), "--solver"),
    )
    road_rms = getattr(args, "road_rms", None)
    bandwidth = getattr(args, "bandwidth", _EXCITATION.bandwidth)
    excitation = RandomExcitation(
        bandwidth=bandwidth[0] if isinstance(bandwidth, list) else bandwidth,
        road_rms=DEFAULT_ROAD_RMS if road_rms is None else road_rms,
        shape=getattr(args, "shape", _EXCITATION.shape),
        order=getattr(args, "order", _EXCITATION.order),
    )
    backend = getattr(args, "backend", _RUN.backend)
    if backend != "mujoco":
        for field in ("timestep", "integrator", "callbacks", "solver"):
            if getattr(model, field) != getattr(_MODEL, field):
                raise ParameterError(f"--{field} applies to --backend mujoco only, not to "
                                     f"{backend!r}")
    return RunSpec(
        backend=backend, rig=params_from(args), model=model, excitation=excitation,
        controller=ControllerSpec(method, options), settle=getattr(args, "settle", _RUN.settle),
        duration=getattr(args, "duration", _RUN.duration), seed=getattr(args, "seed", _RUN.seed),
    )


def load_spec(path: str) -> RunSpec:
    """The spec in a JSON file: a result of ``onewheel run --json`` (its ``"spec"``) or a spec
    of its own (:meth:`RunSpec.to_dict`)."""
    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise ParameterError(f"--spec {path!r}: {exc.strerror}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ParameterError(f"--spec {path!r} is not JSON: {exc}") from None
    if isinstance(data, dict) and "spec" in data:
        data = data["spec"]
    try:
        return RunSpec.from_dict(data)
    except ParameterError as exc:
        raise ParameterError(f"--spec {path!r}: {exc}") from None
