"""``onewheel fit``: identify the declared unknowns from target RMS tables."""

from __future__ import annotations

from onewheel_mj.cli.args import check_study_args
from onewheel_mj.cli.fitting import (
    add_outputs,
    add_state,
    add_target_options,
    state_path,
    target_inputs,
    write_study,
)

# The study's defaults (as in onewheel_mj.experiments.fit; not imported, so that the parser
# does not load MuJoCo).
DEFAULT_SEEDS, DEFAULT_BUDGET, DEFAULT_PILOT, DEFAULT_CMA_STEP = 8, 60, 16, 0.3


def add_subcommand(sub) -> None:
    p = sub.add_parser(
        "fit", help="fit declared unknowns (dead time, valve, amplitude...) to RMS tables",
        description="Find the values of declared spec fields for which the model's RMS tables "
                    "match target tables (the paper's Tables 2 and 3 by default): weighted "
                    "misfit of log ratios on common random numbers, differential evolution "
                    "on a budget, profiles and a bootstrap over seeds for the uncertainty.")
    add_target_options(p, DEFAULT_SEEDS,
                       ratios="fit the active methods' cells as ratios to A on the same seeds "
                              "(the paper's claims); A's cells and the force stay absolute",
                       rng_seed="optimiser")
    p.add_argument("--fit-on", nargs="+", metavar="T",
                   help="tables the misfit uses; the others are predicted (default: all run)")
    p.add_argument("--budget", type=int, default=DEFAULT_BUDGET,
                   help=f"candidates evaluated (default: {DEFAULT_BUDGET})")
    p.add_argument("--optimizer", choices=("de", "nelder-mead", "cma"), default="de",
                   help="differential evolution (default), bounded Nelder-Mead, or CMA-ES "
                        "(the fit extra's cma package)")
    p.add_argument("--cross-validate", action="store_true",
                   help="also fit on each table alone and predict the others (3x the budget "
                        "for two tables)")
    p.add_argument("--profile-budget", type=int, default=0, metavar="K",
                   help="evaluations per profile bin, the other unknowns minimised (12 bins "
                        "per numeric unknown; default: 0, the profile over the search's "
                        "evaluations)")
    p.add_argument("--posterior", action="store_true",
                   help="a posterior of the numeric unknowns: emcee on a Gaussian-process "
                        "surrogate of the misfit over the evaluations, with a corner plot "
                        "(the fit extra)")
    p.add_argument("--sigma", choices=("fixed", "candidate"), default="fixed",
                   help="the cells' sigmas: a pilot's median seed spread (--sigma-pilot "
                        "candidates run once before the search; default), or each "
                        "candidate's own seed spread, which forgives a candidate that hunts")
    p.add_argument("--sigma-pilot", type=int, default=DEFAULT_PILOT, metavar="K",
                   help=f"--sigma fixed: the pilot's candidates, whose median seed spread "
                        f"sets the sigmas (the middle of the bounds and a Latin hypercube; "
                        f"default {DEFAULT_PILOT})")
    p.add_argument("--start", metavar="FIT.json",
                   help="start the search at the best parameters of an earlier fit (its JSON "
                        "or a rig file, a value for every unknown) instead of the middle of "
                        "the bounds")
    p.add_argument("--cma-step", type=float, default=DEFAULT_CMA_STEP, metavar="S",
                   help=f"--optimizer cma: the initial step in units of the bounds (default "
                        f"{DEFAULT_CMA_STEP}; smaller to refine around --start)")
    add_state(p, "the fit's")
    add_outputs(p, "the misfit convergence, residual heat map and profiles")
    p.set_defaults(func=cmd_fit)


def cmd_fit(args) -> int:
    from onewheel_mj.cli.rig import read_fit
    from onewheel_mj.experiments.batch import Progress
    from onewheel_mj.experiments.study import get

    args.seeds = check_study_args(args, args.seeds)
    state = state_path(args)
    start = (read_fit(args.start, f"--start {args.start!r}")["best"]["params"]
             if args.start else None)
    spec, targets, options = target_inputs(args)
    study = get("fit")
    plan = study.plan(spec, unknowns=args.unknowns, targets=targets, tables=args.tables,
                      fit_on=args.fit_on, seeds=args.seeds, budget=args.budget,
                      signals=args.signals, methods=args.methods, floor=args.floor,
                      optimizer=args.optimizer, cross_validate=args.cross_validate,
                      options=options, state=state, rng_seed=args.rng_seed,
                      ratios=args.ratios, profile_budget=args.profile_budget,
                      posterior=args.posterior, sigma=args.sigma,
                      sigma_pilot=args.sigma_pilot, start=start,
                      cma_step=args.cma_step)
    write_study(args, study.execute(plan, Progress(not args.quiet), args.jobs))
    return 0
