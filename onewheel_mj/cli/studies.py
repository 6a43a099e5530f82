"""``onewheel reproduce`` and ``onewheel sweep``: the paper's experiment and sensitivity
sweeps of any spec field."""

from __future__ import annotations

import sys

from onewheel_mj.cli.args import (
    add_excitation_options,
    add_rig_options,
    add_study_options,
    check_outputs,
    key_values,
    parse_value,
    spec_from_args,
)
from onewheel_mj.errors import EXIT_FAILED
from onewheel_mj.jsonio import write_json
from onewheel_mj.params import ParameterError

# The protocol's names only (the study module loads MuJoCo; the parser must not).
AMPLITUDE_PROTOCOLS = ("kept", "per-bandwidth")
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
    p.add_argument("--methods", nargs="+", default=["A", "B", "C", "D"],
                   help="methods to run (default: A B C D; A is always run)")
    p.add_argument("--amplitude", choices=AMPLITUDE_PROTOCOLS, default=DEFAULT_AMPLITUDE,
                   help="kept: calibrate on A at 5 Hz and keep that amplitude at 2.5 Hz, the "
                        "paper's protocol for Table 3 (default); per-bandwidth: calibrate A to "
                        "0.8732 m/s^2 at every bandwidth")
    add_study_options(p, plots="the paper's figures")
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
    add_rig_options(p)
    p.add_argument("--seeds", type=int, default=8, help="seeds per method (default: 8)")
    p.add_argument("--methods", nargs="+", default=["A", "B", "C", "D"],
                   help="methods to run (default: A B C D; A is always run)")
    p.add_argument("--recalibrate", action="store_true",
                   help="recalibrate the amplitude on A at every value (default: once, nominal)")
    add_study_options(p, plots=None)
    p.set_defaults(func=cmd_sweep)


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
    from onewheel_mj.experiments.reproduce import check_bandwidths, public, reproduce
    from onewheel_mj.report.tables import reproduce_report

    seeds = args.seeds if args.seeds is not None else (QUICK_SEEDS if args.quick
                                                       else DEFAULT_SEEDS)
    if seeds < 1:
        raise ParameterError(f"--seeds must be >= 1, got {seeds}")
    check_bandwidths(args.bandwidth)
    check_outputs(args)
    spec = spec_from_args(args, method="A", options={})
    options = key_values(args.option, "--option")
    result = reproduce(spec, args.bandwidth, seeds, args.methods, options,
                       Progress(not args.quiet), keep_series=bool(args.plots), jobs=args.jobs,
                       amplitude=args.amplitude)
    print(reproduce_report(public(result)))
    if args.json:
        write_json(args.json, public(result))
        print(f"\nresults written to {args.json}")
    if args.plots:
        from onewheel_mj.report import plots

        written = plots.paper_figures(args.plots, result, spec.rig)
        print(f"{len(written)} figures written to {args.plots}")
    return _exit_code(result, "part(s) of the study")


def cmd_sweep(args) -> int:
    from onewheel_mj.experiments.batch import Progress
    from onewheel_mj.experiments.sweep import sweep
    from onewheel_mj.report.tables import format_sweep

    check_outputs(args)
    spec = spec_from_args(args, method="A", options={})
    options = key_values(args.option, "--option")
    result = sweep(spec, args.param, args.values, args.methods, args.seeds, options,
                   args.recalibrate, Progress(not args.quiet), jobs=args.jobs)
    print(format_sweep(result))
    if args.json:
        write_json(args.json, result)
        print(f"\nresults written to {args.json}")
    return _exit_code(result, "value(s) of the sweep")
