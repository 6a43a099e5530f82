"""``onewheel reproduce`` and ``onewheel sweep``: the paper's experiment and sensitivity
sweeps of any spec field."""

from __future__ import annotations

import sys

from onewheel_mj.cli.args import (
    add_excitation_options,
    add_rig_options,
    add_road_options,
    add_study_options,
    check_study_args,
    key_values,
    parse_value,
    spec_from_args,
    study_state,
)
from onewheel_mj.cli.recording import add_rerun_save, check_rerun_save
from onewheel_mj.cli.results import print_report, write_study_outputs
from onewheel_mj.cli.rig import add_rig, apply_rig, fitted_rig, rig_at_bandwidths
from onewheel_mj.cli.saturation import warn_saturation
from onewheel_mj.errors import EXIT_FAILED

# The protocol's names only (the study module loads MuJoCo; the parser must not).
AMPLITUDE_PROTOCOLS = ("kept", "per-bandwidth", "given")
DEFAULT_AMPLITUDE = "kept"
QUICK_SEEDS = 8
DEFAULT_SEEDS = 16


def add_subcommands(sub) -> None:
    p = sub.add_parser(
        "reproduce", help="the paper's experiment: Methods A-D against Tables 2 and 3",
        description="Calibrate the excitation on Method A to the paper's 0.8732 m/s^2, run "
                    "Methods A-D on the same seeds at 5 and 2.5 Hz, and print tables shaped like "
                    "the paper's Tables 2 and 3 with the paper's numbers beside ours.")
    add_excitation_options(p, bandwidth_nargs="+")
    add_rig_options(p)
    p.add_argument("--seeds", type=int, default=None,
                   help=f"seeds per method (default: {DEFAULT_SEEDS}; --quick: {QUICK_SEEDS})")
    p.add_argument("--quick", action="store_true",
                   help=f"a quick setting ({QUICK_SEEDS} seeds) for a first look")
    add_methods(p)
    p.add_argument("--amplitude", choices=AMPLITUDE_PROTOCOLS, default=None,
                   help="kept: calibrate on A at 5 Hz and keep that amplitude at 2.5 Hz, the "
                        "paper's protocol for Table 3 (default); per-bandwidth: calibrate A to "
                        "0.8732 m/s^2 at every bandwidth; given: --road-rms as it is (the "
                        "default on a fitted rig whose fit has the amplitude)")
    add_rig(p)
    add_study_options(p, plots="the paper's figures")
    add_rerun_save(p, "each bandwidth")
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser(
        "sweep", help="sensitivity of Methods A-D to any field of the run spec",
        description="Run Methods A-D for each value of one spec field and print the ratios to "
                    "A and J: the tool to see why the published 5 Hz table is or is not "
                    "reproduced.")
    p.add_argument("--param", required=True,
                   help="a spec field by dotted path or short name: actuator.dead_time (any "
                        "rig parameter), excitation.road_rms, excitation.bandwidth, "
                        "friction_level, model.timestep, controller.sky_damping, g_d (a "
                        "controller option reaches the methods that take it)")
    p.add_argument("--values", nargs="+", required=True, type=parse_value,
                   help="values to run (numbers, or names for fields such as excitation.shape)")
    add_excitation_options(p)
    add_road_options(p)
    add_rig_options(p)
    p.add_argument("--seeds", type=int, default=8, help="seeds per method (default: 8)")
    add_methods(p)
    p.add_argument("--recalibrate", action="store_true",
                   help="recalibrate the amplitude on A at every value (default: once, nominal)")
    add_study_options(p, plots="the sweep's figure (RMS and ratio to A against the value)")
    add_rerun_save(p, "each value")
    add_rig(p)
    p.set_defaults(func=cmd_sweep)


def add_methods(p) -> None:
    """``--methods M [M ...]``: the controllers of a study (every study spells it so)."""
    from onewheel_mj.controllers import METHODS

    p.add_argument("--methods", nargs="+", default=["A", "B", "C", "D"], metavar="M",
                   help=f"methods to run, of {', '.join(METHODS)} (default: A B C D; A, the "
                        f"passive reference, is always run)")


def _exit_code(result: dict, what: str) -> int:
    """0, or EXIT_FAILED with one line on stderr if parts of the study failed."""
    errors = result.get("errors")
    if not errors:
        return 0
    print(f"onewheel: {len(errors)} {what} failed; the rest is kept: {errors[0]}",
          file=sys.stderr)
    return EXIT_FAILED


def cmd_reproduce(args) -> int:
    from onewheel_mj.experiments.batch import Progress
    from onewheel_mj.experiments.reproduce import check_bandwidths
    from onewheel_mj.experiments.study import get

    seeds = args.seeds if args.seeds is not None else (QUICK_SEEDS if args.quick
                                                       else DEFAULT_SEEDS)
    seeds = check_study_args(args, seeds, **{"--rerun-save": args.rerun_save})
    state = study_state(args)
    check_bandwidths(args.bandwidth)
    check_rerun_save(args.rerun_save)
    spec = spec_from_args(args, method="A", options={})
    options = key_values(args.option, "--option")
    rig = fitted_rig(args)
    spec, options, changes_at = rig_at_bandwidths(rig, spec, options, args.bandwidth)
    amplitude = args.amplitude or ("given" if rig and rig.has_amplitude else DEFAULT_AMPLITUDE)
    study = get("reproduce")
    plan = study.plan(spec, bandwidths=args.bandwidth, seeds=seeds, methods=args.methods,
                      options=options, amplitude=amplitude, changes_at=changes_at)
    result = study.execute(plan, Progress(not args.quiet), args.jobs,
                           keep_runs=bool(args.rerun_save), state=state)
    result.data["meta"]["rig"] = args.rig
    report = result.report()
    print_report(args, report)
    warn_saturation((f"{key} Hz, method {m}", entry.get("saturated_fraction"))
                    for key in result.data["calibration"]
                    for m, entry in result.data[key].items())
    write_study_outputs(args, result, report)
    return _exit_code(result.data, "part(s) of the study")


def cmd_sweep(args) -> int:
    from onewheel_mj.experiments.batch import Progress
    from onewheel_mj.experiments.study import get

    args.seeds = check_study_args(args, args.seeds, **{"--rerun-save": args.rerun_save})
    state = study_state(args)
    check_rerun_save(args.rerun_save)
    spec = spec_from_args(args, method="A", options={})
    options = key_values(args.option, "--option")
    spec, options = apply_rig(fitted_rig(args), spec, options, spec.excitation.bandwidth)
    study = get("sweep")
    plan = study.plan(spec, param=args.param, values=args.values, methods=args.methods,
                      seeds=args.seeds, options=options, recalibrate=args.recalibrate)
    result = study.execute(plan, Progress(not args.quiet), args.jobs,
                           keep_runs=bool(args.rerun_save), state=state)
    report = result.report()
    print_report(args, report)
    warn_saturation((f"{args.param}={_text(row['value'])}, method {m}", fraction)
                    for row in result.data["rows"] for m, fraction in
                    row.get("saturated_fraction", {}).items())
    write_study_outputs(args, result, report, "figure(s)")
    return _exit_code(result.data, "value(s) of the sweep")


def _text(value) -> str:
    return f"{value:g}" if isinstance(value, int | float) else str(value)
