"""The ``onewheel`` command: a thin layer over the Python API.

Subcommands: ``run`` (one run), ``reproduce`` (the paper's experiment, Methods
A-D against Table 2), ``sweep`` (sensitivity of A-D to one parameter),
``compare`` (contact and Coulomb friction against the ideal ODE), ``replay``
(open a Rerun recording). ``onewheel SUBCOMMAND --help`` lists the options.

Exit codes: 0 success, 2 bad input (one line naming the bad value),
3 the simulation diverged (what was recorded is still written).
"""

from __future__ import annotations

import argparse
import sys

from onewheel_mj.cli_args import (
    add_excitation_options,
    add_rig_options,
    key_values,
    params_from,
    writable_file,
)
from onewheel_mj.params import ParameterError

EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="onewheel",
        description="MuJoCo one-wheel car (quarter-car) pneumatic active-suspension rig.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    from onewheel_mj.controllers import METHODS, methods_help

    p = sub.add_parser("run", help="one run of the rig", description="One run of the rig: "
                       "excitation, backend and controller; prints the RMS table.",
                       epilog="methods (--method) and their --option keys:\n" + methods_help(),
                       formatter_class=argparse.RawDescriptionHelpFormatter)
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
    p.add_argument("--seed", type=int, default=0, help="excitation seed (default: 0)")
    p.add_argument("--road-rms", type=float, default=None, metavar="M",
                   help="process RMS of the road input w = fe/K [m] (default: calibrated 1.43 mm)")
    p.add_argument("--save", metavar="RUN.npz", help="write the recorded series (.npz)")
    p.add_argument("--json", metavar="OUT.json", help="write RMS values and J (.json)")
    p.add_argument("--rerun-save", metavar="RUN.rrd", help="write a Rerun recording")
    p.add_argument("--rerun-live", nargs="?", const=True, default=None, metavar="URL",
                   help="stream to a Rerun viewer while the run goes: spawns one (needs a "
                        "display) or, given a URL such as rerun+http://127.0.0.1:9876/proxy, "
                        "streams to a running viewer")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("replay", help="open a Rerun recording",
                       description="Open a Rerun recording (.rrd) in the Rerun viewer.")
    p.add_argument("path", help="the .rrd file")
    p.set_defaults(func=cmd_replay)

    from onewheel_mj.experiments import cli as experiments_cli

    experiments_cli.add_subcommands(sub)
    return parser


def _print_table(rms: dict[str, float]) -> None:
    from onewheel_mj.report.tables import format_rms

    print(format_rms(rms))


def cmd_run(args) -> int:
    import onewheel_mj

    params = params_from(args)
    options = key_values(args.option, "--option")
    if args.method == "const":
        if args.voltage is not None:
            options["voltage"] = args.voltage
        if args.t_on is not None:
            options["t_on"] = args.t_on
    elif args.voltage is not None or args.t_on is not None:
        raise ParameterError("--voltage and --t-on belong to --method const")
    if args.friction == "none" and args.friction_level:
        raise ParameterError(f"--friction-level {args.friction_level:g} needs --friction "
                             f"coulomb or contact")
    for flag, path in (("--save", args.save), ("--json", args.json)):
        if path:
            writable_file(path, flag)
    recorder = model_options = None
    if args.rerun_save or args.rerun_live:
        from onewheel_mj import rerun_log
        from onewheel_mj.model import ModelOptions
        from onewheel_mj.params import FrictionConfig

        if args.rerun_save:
            rerun_log.check_output_path(args.rerun_save)
        # The geometry drawn in Rerun; the ODE backends are drawn on the same rig.
        model_options = ModelOptions(
            params=params, timestep=args.timestep, integrator=args.integrator,
            friction=FrictionConfig.from_level(args.friction, args.friction_level, mu=args.mu),
        )
    kwargs = dict(
        method=args.method, backend=args.backend, friction=args.friction,
        friction_level=args.friction_level, mu=args.mu, bandwidth=args.bandwidth,
        duration=args.duration, settle=args.settle, seed=args.seed, shape=args.shape,
        order=args.order, params=params, timestep=args.timestep, callbacks_impl=args.callbacks,
        method_options=options,
    )
    if args.integrator != "implicitfast":
        kwargs["integrator"] = args.integrator
    if args.road_rms is not None:
        kwargs["road_rms"] = args.road_rms
    if args.rerun_live:
        recorder = rerun_log.RerunRecorder(model_options, save_path=args.rerun_save,
                                           live=args.rerun_live)
        kwargs["on_record"] = recorder.on_record
    try:
        result = onewheel_mj.run(**kwargs)
        if recorder is not None:
            recorder.log_result(result)  # the unsent tail and the run's metadata
    finally:
        if recorder is not None:
            recorder.close()
    if args.rerun_save and not args.rerun_live:
        with rerun_log.RerunRecorder(model_options, save_path=args.rerun_save) as rec:
            rec.log_result(result)
    meta = result.meta
    print(f"method {meta['method']}, backend {meta['backend']}, friction "
          f"{meta['friction']['mode']} ({meta['friction']['sliding_force']:g} N), "
          f"{meta['excitation']}; {result.wall_time:.2f} s wall")
    _print_table(result.rms)
    if result.saturated:
        n = len(result.series["t"])
        print(f"valve saturated on {result.saturated} of {n} samples "
              f"(+-{params.actuator.max_voltage:g} V)")
    if args.save:
        print(f"series written to {result.save_npz(args.save)}")
    if args.json:
        result.save_json(args.json)
        print(f"RMS values written to {args.json}")
    if result.diverged:
        print(f"onewheel: {result.diverged}; kept {len(result.series['t'])} recorded samples",
              file=sys.stderr)
        return EXIT_DIVERGED
    return 0


def cmd_replay(args) -> int:
    from onewheel_mj import rerun_log

    rerun_log.replay(args.path)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ParameterError as exc:
        print(f"onewheel: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except RuntimeError as exc:
        from onewheel_mj.experiments.batch import StudyFailed

        if isinstance(exc, StudyFailed):
            print(f"onewheel: study stopped: {exc}", file=sys.stderr)
            return EXIT_DIVERGED
        if type(exc).__name__ != "RerunUnavailable":
            raise
        print(f"onewheel: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("onewheel: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

