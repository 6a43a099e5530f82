"""``onewheel run`` (one run of the rig) and ``onewheel replay`` (open a Rerun recording)."""

from __future__ import annotations

import argparse
import sys

from onewheel_mj.cli.args import (
    add_excitation_options,
    add_quiet,
    add_rig_options,
    add_road_options,
    add_run_options,
    key_values,
    load_spec,
    output_path,
    report_stream,
    show,
    shown,
    spec_from_args,
    status,
    writable_file,
)
from onewheel_mj.cli.saturation import warn_saturation
from onewheel_mj.drawing import DISPLAY_SCALE
from onewheel_mj.errors import EXIT_FAILED
from onewheel_mj.params import ParameterError

# The options of `run` that do not describe the run itself; every other one does, and
# --spec FILE gives those all at once.
OUTPUT_OPTIONS = ("help", "spec", "save", "json", "rerun_save", "rerun_live", "quiet",
                  "rerun_scale")


def add_subcommands(sub) -> None:
    from onewheel_mj.controllers import METHODS, methods_help

    p = sub.add_parser("run", allow_abbrev=False, help="one run of the rig",
                       description="One run of the rig: "
                       "excitation, backend and controller; prints the RMS table. "
                       "`--spec result.json` runs a written result (or spec) again, bit for bit.",
                       epilog="methods (--method) and their --option keys:\n" + methods_help(),
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--spec", metavar="FILE.json",
                   help="run the spec in FILE: a result of `onewheel run --json` or a spec of "
                        "its own (RunSpec.to_dict()); the options that describe a run are then "
                        "not allowed")
    p.add_argument("--method", default="A",
                   help=f"one of {', '.join(METHODS)}, listed below (default: A)")
    p.add_argument("--voltage", type=float, default=None,
                   help="const method: valve voltage [V] (default: 1)")
    p.add_argument("--t-on", type=float, default=None,
                   help="const method: time the voltage is switched on [s] (default: 0)")
    p.add_argument("--option", action="append", metavar="KEY=VALUE",
                   help="controller option, e.g. --option observer_sign=-1 (repeatable)")
    add_rig_options(p)
    add_excitation_options(p)
    add_road_options(p)
    add_run_options(p)
    p.add_argument("--save", metavar="RUN.npz", type=output_path,
                   help="write the recorded series, by extension: .npz (numpy, with units and "
                        "metadata), .csv, .mat (MATLAB); '-': CSV on stdout")
    p.add_argument("--json", metavar="OUT.json", type=output_path,
                   help="write RMS values, J and the run's spec as a study document "
                        "(docs/study.schema.json; '-': stdout)")
    p.add_argument("--rerun-save", metavar="RUN.rrd", type=output_path,
                   help="write a Rerun recording")
    p.add_argument("--rerun-live", nargs="?", const=True, default=None, metavar="URL",
                   help="stream to a Rerun viewer while the run goes: spawns one (needs a "
                        "display) or, given a URL such as rerun+http://127.0.0.1:9876/proxy, "
                        "streams to a running viewer")
    add_quiet(p)
    add_rerun_scale(p)
    p.set_defaults(func=cmd_run, parser=p)

    p = sub.add_parser("replay", help="open a Rerun recording",
                       description="Open a Rerun recording (.rrd) in the Rerun viewer.")
    p.add_argument("path", help="the .rrd file")
    add_quiet(p)
    p.set_defaults(func=cmd_replay)


def add_rerun_scale(p: argparse.ArgumentParser) -> None:
    """``--rerun-scale N``: the factor on the displacements in the Rerun 3D view."""
    p.add_argument("--rerun-scale", type=float, default=None, metavar="N",
                   help=f"factor on the displacements in the Rerun 3D view, stated in its "
                        f"title (default: {DISPLAY_SCALE:g}; 1 is true scale, "
                        f"millimetres on a 1 m rig)")


def rerun_scale(args) -> float:
    """The ``--rerun-scale`` of ``args`` (checked), or the default; an error without a
    Rerun output."""
    scale = getattr(args, "rerun_scale", None)
    if scale is None:
        return DISPLAY_SCALE
    if not (getattr(args, "rerun_save", None) or getattr(args, "rerun_live", None)):
        raise ParameterError("--rerun-scale applies to a Rerun recording (--rerun-save or "
                             "--rerun-live)")
    if not (scale > 0 and scale < 1e4):
        raise ParameterError(f"--rerun-scale must be in (0, 1e4), got {scale:g}")
    return float(scale)


def run_spec(args: argparse.Namespace):
    """The spec of ``onewheel run``: from ``--spec FILE``, or from the options."""
    if args.spec:
        typed = getattr(args, "argv", [])
        for action in args.parser._actions:
            if action.dest in OUTPUT_OPTIONS:
                continue
            for flag in action.option_strings:
                if any(word == flag or word.startswith(flag + "=") for word in typed):
                    raise ParameterError(f"{flag} cannot be combined with --spec (the file "
                                         f"gives the whole run)")
        return load_spec(args.spec)
    options = key_values(args.option, "--option")
    if args.method == "const":
        if args.voltage is not None:
            options["voltage"] = args.voltage
        if args.t_on is not None:
            options["t_on"] = args.t_on
    elif args.voltage is not None or args.t_on is not None:
        raise ParameterError("--voltage and --t-on belong to --method const")
    return spec_from_args(args, options=options)


def cmd_run(args) -> int:
    import onewheel_mj
    from onewheel_mj.model import build_model
    from onewheel_mj.runner import check

    spec = check(run_spec(args))
    scale = rerun_scale(args)
    check_run_outputs(args)
    recorder = geometry = None
    if args.rerun_save or args.rerun_live:
        from onewheel_mj.rerun.files import check_output_path
        from onewheel_mj.rerun.recorder import RerunRecorder

        if args.rerun_save:
            check_output_path(args.rerun_save)
        # The geometry drawn in Rerun, compiled before the run (the ODE backends are drawn
        # on the same rig).
        geometry = build_model(spec)
    on_record = None
    if args.rerun_live:
        recorder = RerunRecorder(geometry, save_path=args.rerun_save,
                                 live=args.rerun_live, displacement_scale=scale)
        on_record = recorder.on_record
    try:
        result = onewheel_mj.run(spec, on_record=on_record)
        if recorder is not None:
            recorder.log_result(result)  # the unsent tail and the run's metadata
    finally:
        if recorder is not None:
            recorder.close()
    if args.rerun_save and not args.rerun_live:
        with RerunRecorder(geometry, save_path=args.rerun_save,
                           displacement_scale=scale) as rec:
            rec.log_result(result)
    _print_run(result, report_stream(args))
    write_run_outputs(args, result)
    if result.diverged:
        print(f"onewheel: {result.diverged}; kept {len(result.series['t'])} recorded samples",
              file=sys.stderr)
        return EXIT_FAILED
    return 0


def check_run_outputs(args) -> None:
    """Before the run: every output can be written, and no two name the same file."""
    from onewheel_mj.outputs import SERIES_FORMATS, distinct_outputs

    if args.save is not None:
        writable_file(args.save, "--save", SERIES_FORMATS, stdout=True)
    if args.json is not None:
        writable_file(args.json, "--json", stdout=True)
    distinct_outputs({"--save": args.save, "--json": args.json,
                      "--rerun-save": args.rerun_save})


def write_run_outputs(args, result) -> None:
    """The series (``--save``, by extension) and the study document (``--json``)."""
    from onewheel_mj.outputs import write_json, write_series
    from onewheel_mj.report.documents import run_document

    if args.save is not None:
        write_series(args.save, result.series, result.summary(), "--save")
        status(args, f"series written to {shown(args.save)}")
    if args.json is not None:
        write_json(args.json, run_document(result.summary()), "--json")
        status(args, f"RMS values and spec written to {shown(args.json)}")


def _print_run(result, stream=None) -> None:
    from onewheel_mj.report.tables import format_comfort, format_rms

    meta = result.meta
    lines = [f"method {meta['method']}, backend {meta['backend']}, friction "
             f"{meta['friction']['mode']} ({meta['friction']['sliding_force']:g} N), "
             f"{meta['excitation']}; {result.wall_time:.2f} s wall", format_rms(result.rms)]
    comfort = result.comfort
    if comfort:
        lines.append(format_comfort(comfort))
    if result.saturated:
        n = len(result.series["t"])
        lines.append(f"valve saturated on {result.saturated} of {n} samples "
                     f"(+-{result.spec.rig.actuator.max_voltage:g} V)")
    if result.susp_travel is not None:
        lines.append(f"bump stops (+-{result.susp_travel * 1e3:g} mm): {result.stop_hits} "
                     f"hits, {result.stop_fraction:.1%} of samples on a stop")
    show("\n".join(lines), stream)  # a closed stdout (| head) does not stop the outputs
    warn_saturation([("", result.saturated_fraction)])


def cmd_replay(args) -> int:
    from onewheel_mj.rerun.viewer import replay

    replay(args.path)
    return 0
