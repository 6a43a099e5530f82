"""``onewheel sensitivity``: a global screen of the declared unknowns (SALib's Morris, then
Sobol on the survivors) over the cells of target RMS tables, before a fit."""

from __future__ import annotations

from onewheel_mj.cli.args import check_study_args
from onewheel_mj.cli.fitting import add_outputs, add_target_options, target_inputs, write_study

# The study's defaults (as in onewheel_mj.experiments.sensitivity; not imported, so that
# the parser does not load MuJoCo).
DEFAULT_SEEDS, DEFAULT_TRAJECTORIES, DEFAULT_LEVELS, DEFAULT_SOBOL_SAMPLES = 4, 10, 4, 32
DEFAULT_THRESHOLD = 0.02


def add_subcommand(sub) -> None:
    p = sub.add_parser(
        "sensitivity", help="which declared unknowns move which cells of the RMS tables "
                            "(Morris, then Sobol; before a fit)",
        description="A global sensitivity screen of declared spec fields over their bounds: "
                    "SALib's Morris elementary effects on every cell (table x method x "
                    "signal), the ratios B/A, C/A, D/A and the fit's misfit, all as logs; "
                    "the unknowns that move no cell by the threshold are inert, and Sobol "
                    "indices are computed on the others. Indices come with 95 % bootstrap "
                    "half-widths. Needs the fit extra (SALib).")
    add_target_options(p, DEFAULT_SEEDS,
                       ratios="the misfit output on the ratios to A, as fit --ratios",
                       rng_seed="sampling and bootstrap")
    p.add_argument("--trajectories", type=int, default=DEFAULT_TRAJECTORIES,
                   help=f"Morris trajectories, (unknowns + 1) evaluations each (default: "
                        f"{DEFAULT_TRAJECTORIES})")
    p.add_argument("--levels", type=int, default=DEFAULT_LEVELS,
                   help=f"Morris grid levels, even (default: {DEFAULT_LEVELS})")
    p.add_argument("--sobol-samples", type=int, default=DEFAULT_SOBOL_SAMPLES,
                   help=f"Sobol base samples, a power of 2, samples x (survivors + 2) "
                        f"evaluations; 0: Morris only (default: {DEFAULT_SOBOL_SAMPLES})")
    p.add_argument("--threshold", type=float, default=DEFAULT_THRESHOLD,
                   help=f"Morris mu* (log units over the bounds) an unknown must reach on "
                        f"some cell or ratio to survive (default: {DEFAULT_THRESHOLD:g}, the "
                        f"fit's floor)")
    add_outputs(p, "the Morris and Sobol heat maps")
    p.set_defaults(func=cmd_sensitivity)


def cmd_sensitivity(args) -> int:
    from onewheel_mj.experiments.batch import Progress
    from onewheel_mj.experiments.study import get

    args.seeds = check_study_args(args, args.seeds)
    spec, targets, options = target_inputs(args)
    study = get("sensitivity")
    plan = study.plan(spec, unknowns=args.unknowns, targets=targets, tables=args.tables,
                      seeds=args.seeds, signals=args.signals, methods=args.methods,
                      floor=args.floor, ratios=args.ratios, trajectories=args.trajectories,
                      levels=args.levels, sobol_samples=args.sobol_samples,
                      threshold=args.threshold, options=options, rng_seed=args.rng_seed)
    write_study(args, study.execute(plan, Progress(not args.quiet), args.jobs))
    return 0
