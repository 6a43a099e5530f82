"""Argument helpers shared by every ``onewheel`` subcommand: option groups, output-path
checks before any work, ``KEY=VALUE`` parsing, and :func:`spec_from_args`, the one place
where command-line options become a :class:`~onewheel_mj.spec.RunSpec`."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from onewheel_mj import friction
from onewheel_mj.cli.given import named
from onewheel_mj.errors import check_count
from onewheel_mj.excitation import SHAPES
from onewheel_mj.params import FRICTION_MODES, FrictionConfig, ParameterError, RigParams
from onewheel_mj.spec import (
    BACKENDS,
    CALLBACK_IMPLEMENTATIONS,
    DEFAULT_ROAD_RMS,
    INTEGRATORS,
    ModelSettings,
    RandomExcitation,
    RunSpec,
    spec_from_kwargs,
)


def writable_file(path: str, what: str, formats: tuple[str, ...] | None = None,
                  stdout: bool = False) -> str:
    """Fail before any work if ``path`` cannot be written: tries to create the very file
    (:func:`onewheel_mj.outputs.check_output`); nothing is left behind."""
    from onewheel_mj.outputs import check_output

    return check_output(path, what, formats, stdout)


def writable_dir(path: str, what: str) -> Path:
    """Fail before any work if the folder ``path`` cannot be created or written; it is not
    created here (:func:`make_dir` does, once every check has passed)."""
    import tempfile

    target = Path(path)
    if not str(path).strip():
        raise ParameterError(f"{what} needs a folder name, got {path!r}")
    if target.exists() and not target.is_dir():
        raise ParameterError(f"{what} {path!r} exists and is not a directory")
    existing = target
    while not existing.exists():  # the nearest folder that exists: the new ones go there
        existing = existing.parent
    if not existing.is_dir():
        raise ParameterError(f"{what} {path!r} cannot be created: {str(existing)!r} is a file")
    try:
        fd, probe = tempfile.mkstemp(prefix=".onewheel-probe.", dir=existing)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ParameterError(f"{what} {path!r} is not writable: {exc.strerror}") from None
    return target


def make_dir(path: str, what: str) -> Path:
    """Create the folder ``path`` (checked by :func:`writable_dir`) when it is written to."""
    from onewheel_mj.errors import OutputError

    try:
        Path(path).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{what} {path!r} could not be created: {exc.strerror}") from None
    return Path(path)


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
        if "=" not in item or not item.split("=", 1)[0].strip():
            raise ParameterError(f"{what} {item!r} must look like NAME=VALUE")
        key, value = item.split("=", 1)
        out[key.strip()] = parse_value(value.strip())
    return out


def seed_value(text: str) -> int:
    """argparse type of a random seed: a whole number >= 0 (numpy's generators take no
    negative seed)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a seed must be a whole number >= 0, got {text!r}") \
            from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"a seed must be a whole number >= 0, got {text!r}")
    return value


def output_path(text: str) -> str:
    """argparse type of an output file or folder: not empty (an empty name was ignored)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"an output path must not be empty, got {text!r}")
    return text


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


def timestep_value(text: str) -> float | str:
    """``--timestep``: ``auto`` or a number of seconds."""
    if text == "auto":
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not 'auto' or a number of seconds: {text!r}") \
            from None


def add_model_options(p: argparse.ArgumentParser) -> None:
    """``--timestep``, ``--integrator``, ``--callbacks`` (MuJoCo) and ``--set`` (the rig)."""
    p.add_argument("--timestep", type=timestep_value, default=_MODEL.timestep,
                   help="MuJoCo physics step [s], dividing 10 ms, or 'auto' (the default): "
                        "the coarsest 10 ms / n up to 5/3 ms that the valve's dead time is a "
                        "whole number of (5/3 ms for the paper's 35 ms)")
    p.add_argument("--integrator", default=_MODEL.integrator, choices=INTEGRATORS,
                   help="MuJoCo integrator: RK4 (4th order, default) or implicitfast / Euler "
                        "(1st order: less accurate at the same step; docs/verification.md)")
    p.add_argument("--callbacks", default=_MODEL.callbacks, choices=CALLBACK_IMPLEMENTATIONS,
                   help=f"MuJoCo callback implementation (default: {_MODEL.callbacks})")
    p.add_argument("--susp-travel", type=float, default=None, metavar="M",
                   help="suspension bump stops at +-M of z1 - z2 [m], MuJoCo only (default: "
                        "none, the paper's rig)")
    p.add_argument("--set", action="append", metavar="PARAM=VALUE",
                   help="override a rig parameter, e.g. --set actuator.dead_time=0.012 "
                        "(repeatable)")


def add_excitation_options(p: argparse.ArgumentParser, bandwidth_nargs: str | None = None) -> None:
    if bandwidth_nargs:
        p.add_argument("--bandwidths", type=float, nargs=bandwidth_nargs, default=[5.0, 2.5],
                       metavar="HZ", dest="bandwidth",
                       help="excitation band limits [Hz] (default: 5 2.5)")
        add_alias(p, "--bandwidth", "--bandwidths", "bandwidth", type=float,
                  nargs=bandwidth_nargs)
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
    p.add_argument("--order", type=int, default=None,
                   help=f"Butterworth order, with --shape butterworth (default: "
                        f"{_EXCITATION.order})")


def add_road_rms(p: argparse.ArgumentParser) -> None:
    p.add_argument("--road-rms", type=float, default=None, metavar="M",
                   help=f"process RMS of the road input w = fe/K [m] (default: the calibrated "
                        f"{DEFAULT_ROAD_RMS * 1e3:g} mm)")


def check_outputs(args, **more: str | None) -> None:
    """Check ``--json`` and ``--plots`` of a study (and the outputs in ``more``, by option
    name) before it starts: each can be written, and no two name the same file."""
    from onewheel_mj.outputs import distinct_outputs

    outputs = {"--json": getattr(args, "json", None), **more}
    if outputs["--json"] is not None:
        writable_file(outputs["--json"], "--json", stdout=True)
    if getattr(args, "format", None) and not getattr(args, "plots", None):
        raise ParameterError(f"--format {args.format} needs --plots DIR")
    if getattr(args, "plots", None) is not None:
        writable_dir(args.plots, "--plots")
    # the figures' folder may not be a file's name either (--json o --plots o)
    distinct_outputs({**outputs, "--plots": getattr(args, "plots", None)})


def to_stdout(args) -> bool:
    """Whether an output of ``args`` goes to stdout (``-``): then the tables go to stderr."""
    return any(getattr(args, name, None) == "-" for name in ("json", "save"))


def report_stream(args):
    """Where the tables go: stdout, unless an output is written there (``-``)."""
    return sys.stderr if to_stdout(args) else sys.stdout


def show(text: str, stream=None) -> None:
    """Print ``text`` on ``stream`` (stdout by default), flushed. A closed stdout (``onewheel
    run | head -3``) is let go quietly: the rest of the output goes nowhere
    (:func:`stdout_closed`) and the command goes on to write its files."""
    stream = stream or sys.stdout
    try:
        print(text, file=stream, flush=True)
    except BrokenPipeError:
        if stream is not sys.stdout:
            raise
        stdout_closed()


def stdout_closed() -> None:
    """Point the standard output at the null device: its reader has gone (a closed pipe),
    and what is still buffered or printed later would raise BrokenPipeError again, at the
    latest when the interpreter flushes it on exit."""
    import os

    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, sys.stdout.fileno())
    finally:
        os.close(devnull)


def shown(path: str) -> str:
    """An output's name in a status line (``-`` is stdout)."""
    return "stdout" if path == "-" else path


def status(args, message: str) -> None:
    """A status line ("results written to ...") on stderr, unless ``--quiet``."""
    if not getattr(args, "quiet", False):
        print(message, file=sys.stderr, flush=True)


def add_quiet(p: argparse.ArgumentParser) -> None:
    """``--quiet``: no progress or status lines on stderr (errors are still printed)."""
    p.add_argument("--quiet", action="store_true",
                   help="no progress or status lines on stderr (errors are still printed)")


class DeprecatedAlias(argparse.Action):
    """A deprecated spelling of an option: stores into the current one's ``dest`` and warns."""

    def __init__(self, option_strings, dest, new: str = "", **kwargs) -> None:
        self.new = new
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        print(f"onewheel: warning: {option_string} is deprecated here; use {self.new}",
              file=sys.stderr)
        setattr(namespace, self.dest, values)


def add_alias(p: argparse.ArgumentParser, old: str, new: str, dest: str, **kwargs) -> None:
    """``old`` as a hidden, deprecated spelling of ``new`` (same ``dest``, same parsing; a
    warning on stderr each time it is used)."""
    p.add_argument(old, dest=dest, action=DeprecatedAlias, new=new, help=argparse.SUPPRESS,
                   default=argparse.SUPPRESS, **kwargs)


def add_format(p: argparse.ArgumentParser) -> None:
    """``--format``: the figures' file format (the list is :data:`report.style.FORMATS`)."""
    p.add_argument("--format", choices=("png", "pdf", "svg"), default=None,
                   help="figure format: png (200 dpi, default), pdf or svg (vector)")


# Seeds per study at most: every method runs on every seed (reproduce: 4 methods x 12 s of
# simulated time per seed and bandwidth); 1000 seeds are hours, 100000 were days and 50 GB.
MAX_SEEDS = 1000
MAX_JOBS = 256  # a typo guard; workers are also capped at the cores and at the runs


def check_study_args(args, seeds: int, **more_outputs: str | None) -> int:
    """The checks every study shares, before any work: ``seeds`` (returned as an int),
    ``--jobs`` (None becomes :func:`default_jobs`; more than the machine's cores is cut
    to them, with a line on stderr) and the output paths (with ``more_outputs``, by option
    name: :func:`check_outputs`)."""
    seeds = check_count("--seeds", seeds, MAX_SEEDS,
                        " (every method runs on every seed)")
    if args.jobs is None:
        args.jobs = default_jobs()
    else:
        args.jobs = check_count("--jobs", args.jobs, MAX_JOBS)
        cores = os.cpu_count() or 1
        if args.jobs > cores:
            print(f"onewheel: --jobs {args.jobs} is more than this machine's {cores} cores; "
                  f"using {cores}", file=sys.stderr)
            args.jobs = cores
    check_outputs(args, **more_outputs)
    return seeds


def default_jobs() -> int:
    """Worker processes for many-run studies: the machine's cores, at most 4."""
    return max(1, min(4, os.cpu_count() or 1))


def add_jobs(p: argparse.ArgumentParser) -> None:
    """``--jobs``: worker processes for a study (results do not depend on it)."""
    p.add_argument("--jobs", type=int, default=None,
                   help=f"worker processes; results do not depend on it (default: "
                        f"{default_jobs()}, this machine's cores up to 4)")


def add_executor(p: argparse.ArgumentParser) -> None:
    """``--executor`` and ``--address``: where a study's batches run (results do not depend
    on it)."""
    p.add_argument("--executor", choices=("local", "ray"), default="local",
                   help="local: this machine's processes (default); ray: a Ray cluster "
                        '(pip install "onewheel-mj[ray]"); results do not depend on it')
    p.add_argument("--address", default=None, metavar="ADDR",
                   help="--executor ray: the cluster (auto, or ray://HOST:10001; default: "
                        "start a Ray instance on this machine)")


def add_study_options(p: argparse.ArgumentParser, plots: str | None) -> None:
    """``--option``, ``--jobs``, ``--json``, ``--plots`` (when ``plots`` says what they are)
    and ``--quiet``: the options every study shares."""
    p.add_argument("--option", action="append", metavar="KEY=VALUE",
                   help="controller option for every method that takes it, e.g. "
                        "observer_sign=-1 (repeatable)")
    add_jobs(p)
    add_executor(p)
    p.add_argument("--json", metavar="OUT.json", type=output_path,
                   help="write the results as JSON (the study document, docs/study.schema.json;"
                        " '-': stdout)")
    if plots:
        p.add_argument("--plots", metavar="DIR", type=output_path,
                       help=f"write {plots} into DIR")
        add_format(p)
    add_study_state(p)
    add_quiet(p)


def add_study_state(p: argparse.ArgumentParser) -> None:
    """``--state FILE``: a resumable study's finished runs (:func:`study_state`)."""
    p.add_argument("--state", metavar="FILE",
                   help="the study's state file: its finished runs, written after every "
                        "batch; when it exists the study resumes from it (only the runs "
                        "missing are run); removed once the study has finished (default: "
                        "OUT.json.state beside --json OUT.json; none without --json or with "
                        "--json -)")


def study_state(args) -> str | None:
    """``--state``, else ``OUT.json.state`` beside a real ``--json OUT.json``, else None;
    checked writable and distinct from the other outputs, before any work. The file is
    removed once the study has finished and written its outputs (an interrupted or
    incomplete study keeps it)."""
    from onewheel_mj.outputs import STDOUT, distinct_outputs

    path = args.state
    if path is None and args.json and args.json != STDOUT:
        path = f"{args.json}.state"
    if path:
        writable_file(path, "--state")
        distinct_outputs({"--json": args.json, "--plots": getattr(args, "plots", None),
                          "--rerun-save": getattr(args, "rerun_save", None), "--state": path})
    args.study_state_file = path  # removed once the study's outputs are written
    return path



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
    """The run spec the options of ``args`` describe: the one place the CLI builds it, with
    the builder of ``onewheel_mj.run(**fields)`` and the tasks
    (:func:`onewheel_mj.spec.spec_from_kwargs`).

    Options a subcommand does not define take the spec's defaults. ``method`` and
    ``options`` name the controller (default: ``--method`` and ``--option``).
    """
    method = method if method is not None else getattr(args, "method", "A")
    if options is None:
        options = key_values(getattr(args, "option", None), "--option")
    backend = getattr(args, "backend", _RUN.backend)
    if backend != "mujoco":  # before the values are checked: the option itself is the error
        for field in ("timestep", "integrator", "callbacks", "solver", "susp_travel"):
            value = getattr(args, field, None)
            if field in ("timestep", "integrator", "callbacks"):
                differs = value is not None and value != getattr(_MODEL, field)
            else:  # --solver KEY=VALUE ... (an empty list sets nothing), --susp-travel M
                differs = bool(value) if field == "solver" else value is not None
            if named(args, field, differs):
                raise ParameterError(f"--{field.replace('_', '-')} applies to --backend "
                                     f"mujoco only, not to {backend!r}")
    shape = getattr(args, "shape", _EXCITATION.shape)
    order = getattr(args, "order", None)
    if order is not None and shape != "butterworth":
        raise ParameterError(f"--order {order} applies to --shape butterworth only, not to "
                             f"--shape {shape}")
    road_rms = getattr(args, "road_rms", None)
    bandwidth = getattr(args, "bandwidth", _EXCITATION.bandwidth)
    return spec_from_kwargs(
        method, backend, friction_from(args),
        timestep=getattr(args, "timestep", _MODEL.timestep),
        integrator=getattr(args, "integrator", _MODEL.integrator),
        callbacks_impl=getattr(args, "callbacks", _MODEL.callbacks),
        solver=key_values(getattr(args, "solver", None), "--solver"),
        susp_travel=getattr(args, "susp_travel", None),
        excitation=road_from_args(args),
        bandwidth=bandwidth[0] if isinstance(bandwidth, list) else bandwidth,
        road_rms=DEFAULT_ROAD_RMS if road_rms is None else road_rms,
        shape=shape, order=_EXCITATION.order if order is None else order,
        params=params_from(args), method_options=options,
        settle=getattr(args, "settle", _RUN.settle),
        duration=getattr(args, "duration", _RUN.duration), seed=getattr(args, "seed", _RUN.seed),
    )


def read_json_file(path: str, where: str):
    """The JSON in file ``path``, or a ParameterError that starts with ``where`` (the
    option and the file) and says why not: unreadable, or not JSON."""
    try:
        return json.loads(Path(path).read_text())
    except OSError as exc:
        raise ParameterError(f"{where}: {exc.strerror}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{where} is not JSON: {exc}") from None


def load_spec(path: str) -> RunSpec:
    """The spec in a JSON file: a result of ``onewheel run --json`` (its ``"spec"``) or a spec
    of its own (:meth:`RunSpec.to_dict`)."""
    data = read_json_file(path, f"--spec {path!r}")
    if isinstance(data, dict) and "spec" in data:
        data = data["spec"]
    try:
        return RunSpec.from_dict(data)
    except ParameterError as exc:
        raise ParameterError(f"--spec {path!r}: {exc}") from None


# ------------------------------------------------------------------------------ roads
# The road options come from the road kinds' declarations (onewheel_mj.roads.ROADS): each
# field's option, help, unit and checks. The default road's fields are the run's
# excitation options (add_excitation_options, add_road_rms), which every study takes.


def _road_options() -> dict[str, list]:
    """``--road-...`` option -> the ``(kind class, field, Param)`` that take it."""
    from onewheel_mj.roads import DEFAULT_KIND, ROADS, params
    from onewheel_mj.roads.declare import option_of

    options: dict[str, list] = {}
    for kind, cls in ROADS.items():
        for field, declared in params(cls):
            flag = option_of(field, declared)
            if flag and kind != DEFAULT_KIND:
                options.setdefault(flag, []).append((cls, field, declared))
    return options


def _dest(flag: str) -> str:
    return flag.lstrip("-").replace("-", "_")


def _option_type(field) -> type:
    """The option's value type, from the field's annotation (``float | None``: float)."""
    if isinstance(field.type, type):
        return field.type
    return {"float": float, "int": int}.get(str(field.type).split("|")[0].strip(), str)


def _option_help(takers: list) -> str:
    """``KINDS what [unit] (default: ...)``, from the declarations of the kinds that take it."""
    from onewheel_mj.roads.signal import RECORD_NYQUIST

    _, _, first = takers[0]
    kinds = "/".join(cls.kind for cls, _, _ in takers)
    text = f"{kinds} {first.help}" + (f" [{first.unit}]" if first.unit else "")
    if first.nyquist:  # the bound a help line can state in a word
        text += f", {'<' if first.nyquist == 'below' else '<='} {RECORD_NYQUIST:g} Hz"
    defaults = [(cls.kind, field.default) for cls, field, _ in takers
                if field.default not in (None, "")]
    shown = [f"{v:g}" if isinstance(v, float) else str(v) for _, v in defaults]
    if len(defaults) == len(takers) and len(set(shown)) == 1:
        text += f" (default: {shown[0]})"
    elif defaults:
        text += f" (default{'s' if len(defaults) > 1 else ''}: " + ", ".join(
            f"{k} {v}" for (k, _), v in zip(defaults, shown, strict=True)) + ")"
    implied = [cls.kind for cls, _, declared in takers if declared.implies]
    return text + (f" (implies --road {implied[0]})" if implied else "")


def add_road_options(p: argparse.ArgumentParser) -> None:
    """``--road KIND`` and each road's options (defaults: the road kinds')."""
    from onewheel_mj.roads import ROADS

    g = p.add_argument_group("road", "the road the vibrator plays (times count from the start "
                             "of the record; see docs/cli.md, Roads)")
    g.add_argument("--road", choices=tuple(ROADS), default=None,
                   help=", ".join(f"{kind} ({cls.summary})" if cls.summary else kind
                                  for kind, cls in ROADS.items()))
    for flag, takers in _road_options().items():
        _, field, declared = takers[0]
        settings = {"help": _option_help(takers)}
        if declared.choices is not None:
            settings["choices"] = declared.choices
        else:
            settings["type"] = _option_type(field)
            settings["metavar"] = declared.metavar or declared.unit.upper() or None
        g.add_argument(flag, **settings)


def _refuse_default_road_options(args, road: str) -> None:
    """An option of the default road (``--bandwidth``, ``--shape``...) with another road is
    an error."""
    from onewheel_mj.roads import DEFAULT_KIND, ROADS, params
    from onewheel_mj.roads.declare import option_of

    for field, declared in params(ROADS[DEFAULT_KIND]):
        flag = option_of(field, declared)
        value = getattr(args, field.name, None)
        if isinstance(value, list):
            value = value[0] if len(value) == 1 else value
        if flag and named(args, field.name, value is not None and value != field.default):
            raise ParameterError(f"{flag} applies to --road {DEFAULT_KIND}, not to {road}")


def road_from_args(args):
    """The excitation spec of ``--road`` and its options, or None for the default (random)
    road (then the random options make it). An option the chosen road does not take is an
    error."""
    from onewheel_mj.roads import DEFAULT_KIND, ROADS

    options = _road_options()
    given = {flag: getattr(args, _dest(flag)) for flag in options
             if getattr(args, _dest(flag), None) is not None}
    road = getattr(args, "road", None)
    if road is None:  # an option that implies its road (--road-file)
        road = next((cls.kind for flag in given for cls, _, declared in options[flag]
                     if declared.implies), None)
    for flag in given:
        kinds = [cls.kind for cls, _, _ in options[flag]]
        if (road or DEFAULT_KIND) not in kinds:
            raise ParameterError(f"{flag} applies to --road {' or '.join(kinds)}, not to "
                                 f"{road or DEFAULT_KIND}")
    if road in (None, DEFAULT_KIND):
        return None
    _refuse_default_road_options(args, road)
    cls = ROADS[road]
    return cls(**{field.name: value for flag, value in given.items()
                  for owner, field, _ in options[flag] if owner is cls})
