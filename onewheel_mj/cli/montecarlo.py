"""``onewheel montecarlo``: J and its ratio to passive over sampled rigs."""

from __future__ import annotations

from onewheel_mj.cli.args import (
    add_jobs,
    add_study_state,
    check_study_args,
    spec_from_args,
    study_state,
)
from onewheel_mj.cli.fitting import add_outputs, add_run_length, write_study
from onewheel_mj.cli.rig import add_rig, apply_rig, fitted_rig
from onewheel_mj.params import ParameterError

DEFAULT_SAMPLES, DEFAULT_SEEDS = 32, 4  # as in onewheel_mj.experiments.montecarlo


def add_subcommand(sub) -> None:
    p = sub.add_parser(
        "montecarlo", help="robustness: J and its ratio to passive over sampled rigs",
        description="Sample rigs uniformly from declared variations, run the method and the "
                    "passive rig on the same seeds on each, and report the distribution of J "
                    "and of its ratio to passive (quantiles, worst case).")
    p.add_argument("--method", required=True, help="the controller (A-D, skyhook, lqr, ...)")
    p.add_argument("--vary", nargs="+", required=True, metavar="NAME=+-X%|LOW..HIGH",
                   help="e.g. body_mass=+-10%% susp_damping=+-20%% "
                        "actuator.dead_time=20..50ms friction_level=0..5")
    p.add_argument("--samples", type=int, default=DEFAULT_SAMPLES,
                   help=f"sampled rigs (default: {DEFAULT_SAMPLES})")
    p.add_argument("--seeds", type=int, default=DEFAULT_SEEDS,
                   help=f"seeds 0..N-1 per rig (default: {DEFAULT_SEEDS})")
    p.add_argument("--sample-seed", type=int, default=0,
                   help="seed of the rig sampling (default: 0)")
    p.add_argument("--no-calibration", action="store_true",
                   help="use --road-rms as it is (default: calibrate on A at the nominal rig)")
    add_run_length(p, bandwidth=True)
    p.add_argument("--option", action="append", metavar="KEY=VALUE",
                   help="controller option of the method (repeatable)")
    add_jobs(p)
    add_outputs(p, "the histogram of J and of the ratio")
    add_study_state(p)
    add_rig(p)
    p.set_defaults(func=cmd_montecarlo)


def cmd_montecarlo(args) -> int:
    from onewheel_mj.cli.args import key_values
    from onewheel_mj.experiments.batch import Progress
    from onewheel_mj.experiments.study import get

    if args.no_calibration is False and args.road_rms is not None:
        raise ParameterError("--road-rms is calibrated over; give --no-calibration with it")
    args.seeds = check_study_args(args, args.seeds)
    state = study_state(args)
    options = key_values(args.option, "--option")
    rig = fitted_rig(args)
    spec = spec_from_args(args, method=args.method, options=options)
    spec, options = apply_rig(rig, spec, options, spec.excitation.bandwidth)
    calibrate = not args.no_calibration and not (rig and rig.has_amplitude)
    study = get("montecarlo")
    plan = study.plan(spec, method=args.method, vary=args.vary, samples=args.samples,
                      seeds=args.seeds, sample_seed=args.sample_seed,
                      calibrate_amplitude=calibrate, options=options)
    result = study.execute(plan, Progress(not args.quiet), args.jobs, state=state)
    result.data["rig"] = args.rig
    write_study(args, result)
    return 0
