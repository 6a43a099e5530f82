"""``onewheel freqresp``: each method's frequency responses w -> z1'', z1 - z2, z2 - w from
random runs (H1 with coherence over the seeds) and a sine sweep, with the linearised
passive model's analytic curve."""

from __future__ import annotations

import sys

from onewheel_mj.cli.args import (
    add_excitation_options,
    add_rig_options,
    add_road_rms,
    add_study_options,
    check_study_args,
    key_values,
    spec_from_args,
    study_state,
)
from onewheel_mj.cli.results import print_report, write_study_outputs

DEFAULT_BANDWIDTH = 20.0  # Hz: a frequency response wants a broad band, not the paper's 5 Hz
# The study's defaults (as in onewheel_mj.experiments.freqresp; not imported, so that the
# parser does not load MuJoCo): 0.1 Hz bins over 60 s records of 8 seeds.
DEFAULT_SEEDS, DEFAULT_DURATION, DEFAULT_RESOLUTION = 8, 60.0, 0.1


def add_subcommand(sub) -> None:
    p = sub.add_parser(
        "freqresp", help="transmissibility w -> z1'', z1 - z2, z2 - w per method",
        description="Estimate each method's frequency responses from random runs (H1 "
                    "estimator with coherence, spectra summed over the seeds) and from a "
                    "sine sweep of the road, beside the linearised passive 3-DOF model's "
                    "analytic curves; magnitudes |output / w| in SI units.")
    add_excitation_options(p)
    for action in p._actions:  # the same option as run's, with this command's default
        if action.dest == "bandwidth":
            action.default = DEFAULT_BANDWIDTH
            action.help = (f"random excitation band limit [Hz] (default: {DEFAULT_BANDWIDTH:g}"
                           f" here, broad enough for the wheel-hop resonance)")
        if action.dest == "duration":
            action.default = DEFAULT_DURATION
            action.help = (f"recorded time [s] (default: {DEFAULT_DURATION:g} here: six "
                           f"segments of 1 / --resolution per seed)")
    add_rig_options(p)
    add_road_rms(p)
    p.add_argument("--seeds", type=int, default=DEFAULT_SEEDS,
                   help=f"random runs (seeds 0..N-1) per method (default: {DEFAULT_SEEDS})")
    p.add_argument("--methods", nargs="+", default=["A", "B", "C", "D"],
                   help="methods (default: A B C D)")
    p.add_argument("--resolution", type=float, default=None, metavar="HZ",
                   help=f"bin width of the random estimate [Hz]: Welch segments of 1 / HZ "
                        f"seconds, which must fit in --duration (default: "
                        f"{DEFAULT_RESOLUTION:g}, or the whole record when it is shorter than "
                        f"{1 / DEFAULT_RESOLUTION:g} s; coarser bins read the flank below the "
                        f"body resonance high)")
    p.add_argument("--no-sweep", action="store_true", help="skip the sine-sweep estimate")
    add_study_options(p, plots="the frequency-response figure")
    p.set_defaults(func=cmd_freqresp)


def cmd_freqresp(args) -> int:
    from onewheel_mj.experiments.batch import Progress
    from onewheel_mj.experiments.study import get

    args.seeds = check_study_args(args, args.seeds)
    state = study_state(args)
    study = get("freqresp")
    plan = study.plan(spec_from_args(args, method="A", options={}), methods=args.methods,
                      seeds=list(range(args.seeds)),
                      options=key_values(args.option, "--option"), sweep=not args.no_sweep,
                      resolution=args.resolution)
    if args.resolution is None and plan.coarser_than_default and not args.quiet:
        print(f"freqresp: note: a {args.duration:g} s record holds no "
              f"{1 / DEFAULT_RESOLUTION:g} s segment: bins of {plan.resolution_hz:.3g} Hz, "
              f"coarser than the default {DEFAULT_RESOLUTION:g} Hz", file=sys.stderr)
    result = study.execute(plan, Progress(not args.quiet), args.jobs, state=state)
    report = result.report()
    print_report(args, report)
    write_study_outputs(args, result, report, "figure(s)")
    return 0
