"""``onewheel tune``: minimise J over a method's parameters."""

from __future__ import annotations

from onewheel_mj.cli.args import add_jobs, check_study_args, read_json_file, spec_from_args
from onewheel_mj.cli.fitting import (
    add_outputs,
    add_run_length,
    add_state,
    state_path,
    write_outputs,
)
from onewheel_mj.jsonio import write_json
from onewheel_mj.params import ParameterError

DEFAULT_SEEDS, DEFAULT_BUDGET = 8, 40  # as in onewheel_mj.experiments.tune


def add_subcommand(sub) -> None:
    p = sub.add_parser(
        "tune", help="minimise J over a method's parameters (fuzzy gains, g_d, skyhook...)",
        description="Minimise the mean J over seeds (common random numbers) over a method's "
                    "options within bounds, starting from the paper's values; report both, "
                    "and both unchanged at 2.5 Hz. Resumable: the state file is written after "
                    "every evaluation.")
    p.add_argument("--method", required=True, help="B, C, D, skyhook, lqr (or any registered)")
    p.add_argument("--params", nargs="+", metavar="NAME=LOW..HIGH",
                   help="options with bounds (default per method, e.g. D: beta=0..100 "
                        "s_max=1..10 g_d=0..10000 observer_pole=20..300)")
    p.add_argument("--rig", nargs="+", default=["paper"], metavar="paper|fitted FILE",
                   help="the paper's rig (default) or 'fitted FIT.json': the best parameters "
                        "of a fit")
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


def fitted_changes(path: str, bandwidth: float) -> dict:
    """The spec changes of a fit's best parameters (``NAME@TABLE`` ones for the table at
    ``bandwidth`` only)."""
    data = read_json_file(path, f"--rig fitted {path!r}")
    if not (isinstance(data, dict) and data.get("schema") == "onewheel-mj/fit"
            and isinstance(data.get("best"), dict)):
        raise ParameterError(f"--rig fitted {path!r} is not the JSON of onewheel fit")
    tables = data.get("tables", {})
    changes = {}
    for name, value in data["best"]["params"].items():
        field, _, table = name.partition("@")
        if table and abs(tables.get(table, {}).get("bandwidth", -1) - bandwidth) > 1e-9:
            continue
        changes[field] = value
    return changes


def cmd_tune(args) -> int:
    from onewheel_mj.experiments.batch import Progress
    from onewheel_mj.experiments.tune import tune
    from onewheel_mj.report.fit_tables import format_tune

    if args.rig[0] not in ("paper", "fitted") or len(args.rig) != (1 if args.rig[0] == "paper"
                                                                   else 2):
        raise ParameterError(f"--rig {' '.join(args.rig)}: give 'paper' or 'fitted FIT.json'")
    if args.no_calibration is False and args.road_rms is not None:
        raise ParameterError("--road-rms is calibrated over; give --no-calibration with it")
    args.seeds = check_study_args(args, args.seeds)
    state = state_path(args)
    spec = spec_from_args(args, method="A", options={})
    calibrate = not args.no_calibration
    if args.rig[0] == "fitted":
        from onewheel_mj.spec import resolve

        changes = fitted_changes(args.rig[1], spec.excitation.bandwidth)
        spec = spec.replace(**changes)
        if any(resolve(name) == "excitation.road_rms" for name in changes):
            calibrate = False  # the fit's amplitude belongs to the fitted rig
    # Written after every evaluation (atomically): an interrupted tuning keeps its file.
    on_update = ((lambda partial: write_json(args.json, partial))
                 if args.json and args.json != "-" else None)
    result = tune(spec, args.method, args.params, spec.excitation.bandwidth, args.seeds,
                  args.budget, args.optimizer, state, calibrate,
                  args.robustness_bandwidth, Progress(not args.quiet), args.jobs, on_update)
    result["rig"] = args.rig
    from onewheel_mj.report import fit_plots

    write_outputs(args, result, format_tune(result), fit_plots.tune_figures)
    return 0
