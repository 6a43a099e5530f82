"""``onewheel reproduce``, ``sweep`` and ``compare`` (the experiment subcommands).

``compare`` defines its own options and command in :mod:`onewheel_mj.experiments.compare`.
"""

from __future__ import annotations

import sys

from onewheel_mj.cli_args import (
    add_excitation_options,
    add_rig_options,
    add_study_options,
    check_outputs,
)
from onewheel_mj.jsonio import write_json
from onewheel_mj.params import ParameterError

QUICK_SEEDS = 8
EXIT_STUDY_FAILED = 3  # as a diverged `onewheel run`


def add_subcommands(sub) -> None:
    p = sub.add_parser(
        "reproduce", help="the paper's experiment: Methods A-D against Table 2",
        description="Calibrate the excitation on Method A to the paper's 0.8732 m/s^2, run "
                    "Methods A-D on the same seeds, and print a table shaped like the paper's "
                    "Table 2 with the paper's numbers beside ours.")
    add_excitation_options(p, bandwidth_nargs="+")
    add_rig_options(p)
    p.add_argument("--seeds", type=int, default=None,
                   help="seeds per method (default: 16; --quick: 8)")
    p.add_argument("--quick", action="store_true",
                   help=f"a quick setting ({QUICK_SEEDS} seeds) for a first look")
    p.add_argument("--methods", nargs="+", default=["A", "B", "C", "D"],
                   help="methods to run (default: A B C D; A is always run)")
    add_study_options(p, plots="the paper's figures")
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser(
        "sweep", help="sensitivity of Methods A-D to one parameter",
        description="Run Methods A-D for each value of one parameter and print the ratios to "
                    "A and J: the tool to see why the published 5 Hz table is or is not "
                    "reproduced.")
    p.add_argument("--param", required=True,
                   help="actuator.dead_time, actuator.natural_freq, friction_level, g_d, or any "
                        "rig parameter name")
    p.add_argument("--values", type=float, nargs="+", required=True, help="values to run")
    add_excitation_options(p)
    add_rig_options(p)
    p.add_argument("--seeds", type=int, default=8, help="seeds per method (default: 8)")
    p.add_argument("--methods", nargs="+", default=["A", "B", "C", "D"])
    p.add_argument("--recalibrate", action="store_true",
                   help="recalibrate the amplitude on A at every value (default: once, nominal)")
    add_study_options(p, plots=None)
    p.set_defaults(func=cmd_sweep)

    from onewheel_mj.experiments.compare import add_subcommand as add_compare

    add_compare(sub)


def _common_run_kwargs(args) -> dict:
    from onewheel_mj.cli_args import params_from

    kwargs = dict(
        backend=args.backend, friction=args.friction, friction_level=args.friction_level,
        mu=args.mu, timestep=args.timestep, callbacks_impl=args.callbacks,
        duration=args.duration, settle=args.settle, params=params_from(args),
        jobs=args.jobs,
    )
    if args.integrator != "implicitfast":
        kwargs["integrator"] = args.integrator
    if getattr(args, "shape", None):
        kwargs.update(shape=args.shape, order=args.order)
    return kwargs


def cmd_reproduce(args) -> int:
    from onewheel_mj.cli_args import key_values
    from onewheel_mj.experiments.batch import Progress
    from onewheel_mj.experiments.reproduce import check_bandwidths, public, reproduce
    from onewheel_mj.report.tables import reproduce_report

    seeds = args.seeds if args.seeds is not None else (QUICK_SEEDS if args.quick else 16)
    if seeds < 1:
        raise ParameterError(f"--seeds must be >= 1, got {seeds}")
    check_bandwidths(args.bandwidth)
    check_outputs(args)
    kwargs = _common_run_kwargs(args)
    options = key_values(args.option, "--option")
    if options:
        kwargs["method_options"] = options
    result = reproduce(args.bandwidth, seeds, args.methods, Progress(not args.quiet),
                       keep_series=bool(args.plots), **kwargs)
    print(reproduce_report(public(result)))
    if args.json:
        write_json(args.json, public(result))
        print(f"\nresults written to {args.json}")
    if args.plots:
        from onewheel_mj.report import plots

        written = plots.paper_figures(args.plots, result, kwargs["params"])
        print(f"{len(written)} figures written to {args.plots}")
    return _exit_code(result, "part(s) of the study")


def _exit_code(result: dict, what: str) -> int:
    """0, or EXIT_STUDY_FAILED with one line on stderr if parts of the study failed."""
    errors = result.get("errors")
    if not errors:
        return 0
    print(f"onewheel: {len(errors)} {what} failed; the rest is kept: {errors[0]}",
          file=sys.stderr)
    return EXIT_STUDY_FAILED


def cmd_sweep(args) -> int:
    from onewheel_mj.cli_args import key_values
    from onewheel_mj.experiments.batch import Progress
    from onewheel_mj.experiments.sweep import sweep
    from onewheel_mj.report.tables import format_sweep

    check_outputs(args)
    kwargs = _common_run_kwargs(args)
    options = key_values(args.option, "--option")
    if options:
        kwargs["method_options"] = options
    result = sweep(args.param, args.values, args.methods, args.bandwidth, args.seeds,
                   args.recalibrate, Progress(not args.quiet), **kwargs)
    print(format_sweep(result))
    if args.json:
        write_json(args.json, {k: v for k, v in result.items() if not k.startswith("_")})
        print(f"\nresults written to {args.json}")
    return _exit_code(result, "value(s) of the sweep")
