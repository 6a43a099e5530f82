"""Options shared by ``onewheel fit``, ``sensitivity``, ``tune`` and ``montecarlo``: the
unknowns and target tables (fit and sensitivity), the run length, the state file, and the
outputs written on Ctrl-C too."""

from __future__ import annotations

import argparse

from onewheel_mj.cli.args import (
    add_format,
    add_jobs,
    add_quiet,
    add_rig_options,
    add_road_rms,
    key_values,
    output_path,
    seed_value,
    spec_from_args,
    writable_file,
)
from onewheel_mj.cli.results import (
    print_report,
    write_study_outputs,
)
from onewheel_mj.errors import ParameterError
from onewheel_mj.excitation import SHAPES
from onewheel_mj.spec import RandomExcitation, RunSpec

_RUN = RunSpec()  # the defaults the options state
_EXCITATION = RandomExcitation()

# The defaults of fit and sensitivity (as in onewheel_mj.experiments.fit; not imported, so
# that the parser does not load MuJoCo).
DEFAULT_UNKNOWNS = ("actuator.dead_time=5..40ms", "road_rms=1.0..2.0mm")
DEFAULT_SIGNALS = ("body_acc", "body_vel", "body_disp", "susp_defl", "force")
DEFAULT_FLOOR = 0.02


def add_target_options(p: argparse.ArgumentParser, seeds: int, ratios: str,
                       rng_seed: str) -> None:
    """The options of a study of declared unknowns against target tables (``fit``,
    ``sensitivity``): the unknowns, the tables and their cells, the misfit's floor and
    ``--ratios`` (``ratios``: its help), the seeds (``seeds``: the default), ``--rng-seed``
    (``rng_seed``: what it seeds), the run length, ``--option`` and ``--jobs``."""
    p.add_argument("--unknowns", nargs="+", default=list(DEFAULT_UNKNOWNS),
                   metavar="NAME=LOW..HIGH",
                   help="spec fields with bounds (units ms, mm, s, m, Hz, N), NAME@TABLE for one "
                        "table only, NAME=a,b for choices (default: "
                        + " ".join(DEFAULT_UNKNOWNS) + ")")
    p.add_argument("--targets", metavar="FILE",
                   help="target tables, JSON or CSV (default: the paper's Tables 2 and 3)")
    p.add_argument("--tables", nargs="+", metavar="T",
                   help="target tables to run (default: all of them)")
    p.add_argument("--signals", nargs="+", default=list(DEFAULT_SIGNALS),
                   help="signals of the cells (default: " + " ".join(DEFAULT_SIGNALS)
                        + "; z2-w is left out, the paper's column is probably another "
                          "quantity)")
    p.add_argument("--methods", nargs="+", help="methods of the cells (default: every "
                                                "method of a table)")
    p.add_argument("--floor", type=float, default=DEFAULT_FLOOR,
                   help=f"relative model-error floor of each cell's sigma in the misfit "
                        f"(default: {DEFAULT_FLOOR:g})")
    p.add_argument("--ratios", action="store_true", help=ratios)
    p.add_argument("--seeds", type=int, default=seeds,
                   help=f"seeds 0..N-1, the same for every candidate (default: {seeds})")
    p.add_argument("--rng-seed", type=seed_value, default=0,
                   help=f"{rng_seed} seed (default: 0)")
    add_run_length(p, bandwidth=False)
    p.add_argument("--option", action="append", metavar="KEY=VALUE",
                   help="controller option for every method that takes it (repeatable)")
    add_jobs(p)


def target_inputs(args):
    """The run spec, target tables and controller options of :func:`add_target_options`'
    arguments, before any run: ``--road-rms`` is refused when an unknown sets the amplitude
    (it would be unused)."""
    from onewheel_mj.experiments.fit.targets import load_targets, paper_targets
    from onewheel_mj.spec import resolve

    if args.road_rms is not None and any(
            resolve(text.split("=", 1)[0].split("@")[0]) == "excitation.road_rms"
            for text in args.unknowns):
        raise ParameterError("--road-rms is unused: road_rms is among --unknowns")
    targets = load_targets(args.targets) if args.targets else paper_targets()
    spec = spec_from_args(args, method="A", options={})
    return spec, targets, key_values(args.option, "--option")


def add_run_length(p: argparse.ArgumentParser, bandwidth: bool) -> None:
    """The excitation and run options a study of many rigs takes (``--bandwidth`` only where
    the study does not set it per table)."""
    if bandwidth:
        p.add_argument("--bandwidth", type=float, default=_EXCITATION.bandwidth, metavar="HZ",
                       help=f"excitation band limit [Hz] (default: {_EXCITATION.bandwidth:g})")
    p.add_argument("--duration", type=float, default=_RUN.duration,
                   help=f"recorded time [s] (default: {_RUN.duration:g})")
    p.add_argument("--settle", type=float, default=_RUN.settle,
                   help=f"settling time before the record [s] (default: {_RUN.settle:g})")
    p.add_argument("--shape", default=_EXCITATION.shape, choices=SHAPES,
                   help="excitation spectrum shape (default: ideal band limit)")
    p.add_argument("--order", type=int, default=None,
                   help=f"Butterworth order, with --shape butterworth (default: "
                        f"{_EXCITATION.order})")
    add_road_rms(p)
    add_rig_options(p)


def add_state(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--state", metavar="FILE",
                   help=f"{what} state file, written after every evaluation and resumed from "
                        f"when it exists (default: OUT.json.state beside --json OUT.json; "
                        f"none without --json; --json - needs --state FILE)")


def state_path(args) -> str | None:
    """``--state``, else ``OUT.json.state`` beside a real ``--json OUT.json``, else none.

    ``--json -`` (stdout) has no folder to put the state file in: a name made from ``-``
    would land in the working folder, so ``--json -`` without ``--state`` is refused
    (ParameterError, exit 2). Checked writable, and distinct from ``--json``, before any
    work."""
    from onewheel_mj.outputs import STDOUT, distinct_outputs

    path = args.state
    if path is None and args.json == STDOUT:
        raise ParameterError("--json - (stdout) leaves no place for the state file; "
                             "give --state FILE")
    if path is None and args.json:
        path = f"{args.json}.state"
    if path:
        writable_file(path, "--state")
        distinct_outputs({"--json": args.json, "--state": path})
    return path


def add_outputs(p: argparse.ArgumentParser, plots: str) -> None:
    """``--json`` (``-``: stdout), ``--plots DIR`` with ``--format``, ``--quiet``: as the
    other studies have them."""
    p.add_argument("--json", metavar="OUT.json", type=output_path,
                   help="write the result as JSON ('-': stdout)")
    p.add_argument("--plots", metavar="DIR", type=output_path, help=f"write {plots} into DIR")
    add_format(p)
    add_quiet(p)


def write_study(args, result) -> None:
    """A registered study's result (:class:`~onewheel_mj.experiments.study.StudyResult`):
    its report on stdout (stderr when ``--json -``), then its outputs
    (:func:`~onewheel_mj.cli.results.write_study_outputs`)."""
    report = result.report()
    print_report(args, report)
    write_study_outputs(args, result, report)
