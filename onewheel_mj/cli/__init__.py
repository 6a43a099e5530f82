"""The ``onewheel`` command: a thin layer over the Python API, and the only code that parses
arguments or prints.

Subcommands: ``run`` (one run), ``reproduce`` (the paper's experiment, Methods
A-D against Table 2), ``sweep`` (sensitivity of A-D to any spec field),
``compare`` (contact and Coulomb friction against the ideal ODE), ``replay``
(open a Rerun recording), ``fit`` (declared unknowns against RMS tables), ``tune`` (a
method's parameters against J), ``montecarlo`` (J over sampled rigs).
``onewheel SUBCOMMAND --help`` lists the options.
Each subcommand lives in its own module here (:mod:`.run`, :mod:`.studies`,
:mod:`.compare`); their shared option groups and input checks in :mod:`.args`.

Exit codes: 0 success, 2 bad input (one line naming the bad value),
3 the simulation diverged or a study failed (what was recorded is still written).
"""

from __future__ import annotations

import argparse
import sys

from onewheel_mj.errors import EXIT_BAD_INPUT, EXIT_FAILED, RerunUnavailable
from onewheel_mj.params import ParameterError


def build_parser() -> argparse.ArgumentParser:
    from onewheel_mj import __version__
    from onewheel_mj.cli import compare, run, studies
    from onewheel_mj.cli import fit as fit_cli
    from onewheel_mj.cli import montecarlo as montecarlo_cli
    from onewheel_mj.cli import tune as tune_cli

    parser = argparse.ArgumentParser(
        prog="onewheel",
        description="MuJoCo one-wheel car (quarter-car) pneumatic active-suspension rig.",
    )
    parser.add_argument("--version", action="version", version=f"onewheel-mj {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    run.add_subcommands(sub)
    studies.add_subcommands(sub)
    compare.add_subcommand(sub)
    fit_cli.add_subcommand(sub)
    tune_cli.add_subcommand(sub)
    montecarlo_cli.add_subcommand(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # what was typed, for --spec
    from onewheel_mj.experiments.batch import StudyFailed

    try:
        return args.func(args)
    except ParameterError as exc:
        print(f"onewheel: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except StudyFailed as exc:
        print(f"onewheel: study stopped: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except RerunUnavailable as exc:
        print(f"onewheel: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("onewheel: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
