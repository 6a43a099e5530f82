"""``onewheel tune``: minimise J (or another metric) over a method's parameters."""

from __future__ import annotations

from onewheel_mj.cli.args import add_jobs, check_study_args, spec_from_args
from onewheel_mj.cli.fitting import (
    add_outputs,
    add_run_length,
    add_state,
    state_path,
    write_study,
)
from onewheel_mj.cli.rig import add_rig, apply_rig, fitted_rig
from onewheel_mj.outputs import STDOUT, write_json
from onewheel_mj.params import ParameterError

DEFAULT_SEEDS, DEFAULT_BUDGET = 8, 40  # as in onewheel_mj.experiments.tune


def add_subcommand(sub) -> None:
    p = sub.add_parser(
        "tune", help="minimise J over a method's parameters (fuzzy gains, g_d, skyhook...)",
        description="Minimise the mean J (or --objective) over seeds (common random numbers) "
                    "over a method's options within bounds, starting from the paper's "
                    "values; report both, with the other metrics, and both unchanged at "
                    "2.5 Hz. Resumable: the state file is written after every evaluation.")
    p.add_argument("--method", required=True, help="B, C, D, skyhook, lqr (or any registered)")
    p.add_argument("--params", nargs="+", metavar="NAME=LOW..HIGH",
                   help="options with bounds (default per method, e.g. D: beta=0..100 "
                        "s_max=1..10 g_d=0..10000 observer_pole=20..300)")
    p.add_argument("--objective", default="J", metavar="NAME",
                   help="what to minimise, its mean over the seeds: J (default), an RMS "
                        "value (body_acc, susp_defl, force...) or a ride comfort and road "
                        "holding value (a_w, vdv, mtvv, crest_factor, tyre_load_dyn_rms, "
                        "tyre_load_ratio, tyre_liftoff_fraction, susp_travel_used; "
                        "docs/comfort.md)")
    add_rig(p)
    p.add_argument("--seeds", type=int, default=DEFAULT_SEEDS,
                   help=f"seeds 0..N-1 (default: {DEFAULT_SEEDS})")
    p.add_argument("--budget", type=int, default=DEFAULT_BUDGET,
                   help=f"distinct candidates evaluated (default: {DEFAULT_BUDGET})")
    p.add_argument("--optimizer", choices=("nelder-mead", "de"), default="nelder-mead",
                   help="bounded Nelder-Mead from the paper's values (default) or "
                        "differential evolution")
    p.add_argument("--robustness-bandwidth", type=float, default=2.5, metavar="HZ",
                   help="run the paper's and the best parameters unchanged there (default: "
                        "2.5, the paper's Table 3)")
    p.add_argument("--no-calibration", action="store_true",
                   help="use --road-rms as it is (default: calibrate on A at the nominal rig; "
                        "on a fitted rig whose fit has the amplitude, the fitted amplitude)")
    add_run_length(p, bandwidth=True)
    add_jobs(p)
    add_state(p, "the tuning's")
    add_outputs(p, "the tuning history plot (the JSON is rewritten after every evaluation)")
    p.set_defaults(func=cmd_tune)


def cmd_tune(args) -> int:
    from onewheel_mj.experiments.batch import Progress
    from onewheel_mj.experiments.study import get

    rig = fitted_rig(args)
    if args.no_calibration is False and args.road_rms is not None:
        raise ParameterError("--road-rms is calibrated over; give --no-calibration with it")
    args.seeds = check_study_args(args, args.seeds)
    state = state_path(args)
    spec = spec_from_args(args, method="A", options={})
    calibrate = not args.no_calibration
    spec, options = apply_rig(rig, spec, {}, spec.excitation.bandwidth)
    if rig is not None:
        calibrate = calibrate and not rig.has_amplitude  # the fit's amplitude is the rig's
    # Written after every evaluation (atomically): an interrupted tuning keeps its file.
    on_update = ((lambda partial: write_json(args.json, partial, "--json"))
                 if args.json and args.json != STDOUT else None)
    study = get("tune")
    plan = study.plan(spec, method=args.method, params=args.params,
                      bandwidth=spec.excitation.bandwidth, seeds=args.seeds,
                      budget=args.budget, optimizer=args.optimizer, state=state,
                      calibrate_amplitude=calibrate,
                      robustness_bandwidth=args.robustness_bandwidth, on_update=on_update,
                      options=options, objective=args.objective)
    result = study.execute(plan, Progress(not args.quiet), args.jobs)
    result.data["rig"] = args.rig
    write_study(args, result)
    return 0
