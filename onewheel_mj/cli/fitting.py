"""Options shared by ``onewheel fit``, ``tune`` and ``montecarlo``: the run length, the
state file, and the outputs written on Ctrl-C too."""

from __future__ import annotations

import argparse

from onewheel_mj.cli.args import (
    add_format,
    add_quiet,
    add_rig_options,
    add_road_rms,
    make_dir,
    output_path,
    report_stream,
    shown,
    status,
    writable_file,
)
from onewheel_mj.excitation import SHAPES
from onewheel_mj.spec import RandomExcitation, RunSpec

_RUN = RunSpec()  # the defaults the options state
_EXCITATION = RandomExcitation()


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
                        f"when it exists (default: OUT.json.state with --json, else none)")


def state_path(args) -> str | None:
    """``--state``, or ``--json`` + ".state"; checked writable before any work."""
    path = args.state or (f"{args.json}.state" if args.json else None)
    if path:
        writable_file(path, "--state")
    return path


def add_outputs(p: argparse.ArgumentParser, plots: str) -> None:
    """``--json`` (``-``: stdout), ``--plots DIR`` with ``--format``, ``--quiet``: as the
    other studies have them."""
    p.add_argument("--json", metavar="OUT.json", type=output_path,
                   help="write the result as JSON ('-': stdout)")
    p.add_argument("--plots", metavar="DIR", type=output_path, help=f"write {plots} into DIR")
    add_format(p)
    add_quiet(p)


def write_outputs(args, result: dict, report: str, figures) -> None:
    """The report on stdout (stderr when ``--json -``), the JSON written atomically, the
    figures (``figures(directory, result, fmt)``) into ``--plots``; status on stderr."""
    from onewheel_mj.outputs import write_json

    print(report, file=report_stream(args))
    if args.json:
        write_json(args.json, result, "--json")
        status(args, f"results written to {shown(args.json)}")
    if args.plots:
        written = figures(make_dir(args.plots, "--plots"), result, args.format or "png")
        status(args, f"{len(written)} figures written to {args.plots}")
