"""``onewheel compare``: contact and Coulomb friction against the ideal ODE."""

from __future__ import annotations

from onewheel_mj import friction
from onewheel_mj.cli.args import (
    add_alias,
    add_excitation_options,
    add_model_options,
    add_road_rms,
    add_study_options,
    check_study_args,
    key_values,
    spec_from_args,
    study_state,
)
from onewheel_mj.cli.recording import add_rerun_save, check_rerun_save
from onewheel_mj.cli.results import print_report, write_study_outputs
from onewheel_mj.cli.rig import add_rig, apply_rig, fitted_rig
from onewheel_mj.cli.saturation import warn_saturation

# The study's defaults, as in onewheel_mj.experiments.compare (not imported here, so that
# `onewheel --help` does not load MuJoCo).
DEFAULT_METHODS = ("A", "B", "C", "D")
DEFAULT_LEVELS = (0.0, 1.0, 2.0, 5.0, 10.0)
DEFAULT_SEEDS = 4
DEFAULT_MU = friction.DEFAULT_MU
STICK_THRESHOLD = 1e-3


def add_subcommand(sub) -> None:
    p = sub.add_parser(
        "compare", help="contact and Coulomb friction against the ideal ODE",
        description="Run one excitation and each controller through the 3-DOF and 2-DOF ODEs, "
                    "the frictionless MuJoCo rig, Coulomb frictionloss and real pole contacts "
                    "at several friction levels; print RMS values, J, the difference from the "
                    "3-DOF ODE on the same seed, stick fractions and wall time per variant.")
    p.add_argument("--methods", nargs="+", default=list(DEFAULT_METHODS), metavar="M",
                   dest="method", help="controllers (default: A B C D)")
    add_alias(p, "--method", "--methods", "method", nargs="+", metavar="M")
    add_excitation_options(p)
    add_road_rms(p)
    p.add_argument("--friction-levels", type=float, nargs="+", default=list(DEFAULT_LEVELS),
                   metavar="N", help="sliding friction forces on body and wheel [N] "
                                     "(default: 0 1 2 5 10)")
    p.add_argument("--mu", type=float, default=DEFAULT_MU, dest="contact_mu",
                   help=f"contact mode: bushing-pole friction coefficient (default: {DEFAULT_MU})")
    p.add_argument("--preload", type=float, nargs="+", default=None, metavar="N",
                   help="contact mode: explicit normal preloads per bushing [N] instead of "
                        "level / (2 mu)")
    p.add_argument("--seeds", type=int, default=DEFAULT_SEEDS,
                   help=f"seeds 0..N-1 per method and variant (default: {DEFAULT_SEEDS})")
    p.add_argument("--calibrate", action="store_true",
                   help="also recalibrate the amplitude on A for each MuJoCo variant and rerun "
                        "every method there (a second view)")
    p.add_argument("--stick-threshold", type=float, default=STICK_THRESHOLD, metavar="M/S",
                   help=f"speed below which a mass counts as stuck to its poles (default: "
                        f"{STICK_THRESHOLD:g} m/s)")
    p.add_argument("--solver", action="append", metavar="KEY=VALUE",
                   help="MuJoCo solver option for the rig variants, e.g. impratio=100 or "
                        "noslip_iterations=10 (repeatable)")
    p.add_argument("--limits", action="store_true",
                   help="also measure creep under a steady force below the friction level, per "
                        "friction model and solver setting")
    add_model_options(p)
    add_study_options(p, plots="the study's figures")
    add_rerun_save(p, "each variant")
    add_rig(p)
    p.set_defaults(func=cmd_compare)


def cmd_compare(args) -> int:
    from onewheel_mj.experiments.batch import Progress
    from onewheel_mj.experiments.compare import check_number, check_solver
    from onewheel_mj.experiments.study import get

    args.seeds = check_study_args(args, args.seeds, **{"--rerun-save": args.rerun_save})
    state = study_state(args)
    check_rerun_save(args.rerun_save)
    check_number(args.stick_threshold, "--stick-threshold [m/s]", strict=True)
    for level in args.friction_levels:
        check_number(level, "--friction-levels: a friction level [N]")
    check_number(args.contact_mu, "--mu", strict=True)
    for p in args.preload or []:
        check_number(p, "--preload [N]")
    solver = check_solver(key_values(args.solver, "--solver"))
    study = get("compare")
    # The rows set backend, friction and solver; the base spec carries the rest.
    spec = spec_from_args(args, method="A", options={})
    options = key_values(args.option, "--option")
    spec, options = apply_rig(fitted_rig(args), spec, options, spec.excitation.bandwidth)
    plan = study.plan(spec, methods=args.method, levels=args.friction_levels,
                      mu=args.contact_mu, preloads=args.preload, seeds=args.seeds,
                      calibrate=args.calibrate, stick_threshold=args.stick_threshold,
                      solver=solver, options=options, keep_series=bool(args.plots),
                      limits=(max([*args.friction_levels, 0.0]) or 10.0) if args.limits
                      else None)
    result = study.execute(plan, Progress(not args.quiet), args.jobs,
                           keep_runs=bool(args.rerun_save), state=state)
    report = result.report()
    print_report(args, report)
    warn_saturation((f"method {e['method']}, {e['name']}", e.get("saturated_fraction"))
                    for e in result.data["variants"])
    write_study_outputs(args, result, report)  # a recording: per variant, methods overlaid
    return 0
