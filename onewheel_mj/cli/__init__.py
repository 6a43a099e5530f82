"""The ``onewheel`` command: a thin layer over the Python API, and the only code that parses
arguments or prints.

Subcommands: ``run`` (one run), ``reproduce`` (the paper's experiment, Methods
A-D against Table 2), ``sweep`` (sensitivity of A-D to any spec field),
``compare`` (contact and Coulomb friction against the ideal ODE), ``freqresp``
(frequency responses per method), ``plot`` (a study's figures from its JSON), ``render``
(a picture or video of the rig), ``replay`` (open a Rerun recording), ``fit`` (declared
unknowns against RMS tables), ``tune`` (a method's parameters against J), ``montecarlo``
(J over sampled rigs), ``sensitivity`` (which unknowns move which cells, before a fit),
``train`` (a learned controller to a policy file).
``onewheel SUBCOMMAND --help`` lists the options.
Each subcommand lives in its own module here (:mod:`.run`, :mod:`.studies`,
:mod:`.compare`); their shared option groups and input checks in :mod:`.args`.

Exit codes: 0 success, 1 an output could not be written (disk full, I/O error; one line,
the previous file is kept), 2 bad input (one line naming the bad value), 3 the simulation
diverged or a study failed (what was recorded is still written), 130 interrupted (Ctrl-C;
no partial output is left).
"""

from __future__ import annotations

import argparse
import functools
import sys

from onewheel_mj.errors import (
    EXIT_BAD_INPUT,
    EXIT_BROKEN_PIPE,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_WORKER_LOST,
    EXIT_WRITE_FAILED,
    OutputError,
    RerunUnavailable,
    StudyIncomplete,
    WorkerLost,
)
from onewheel_mj.params import ParameterError


def build_parser() -> argparse.ArgumentParser:
    from onewheel_mj import __version__
    from onewheel_mj.cli import compare, freqresp, plot, render, run, studies
    from onewheel_mj.cli import fit as fit_cli
    from onewheel_mj.cli import montecarlo as montecarlo_cli
    from onewheel_mj.cli import sensitivity as sensitivity_cli
    from onewheel_mj.cli import train as train_cli
    from onewheel_mj.cli import tune as tune_cli

    parser = argparse.ArgumentParser(
        prog="onewheel", allow_abbrev=False,
        description="MuJoCo one-wheel car (quarter-car) pneumatic active-suspension rig.",
    )
    parser.add_argument("--version", action="version", version=f"onewheel-mj {__version__}")
    # no option abbreviations in any subcommand: argparse's prefix matching read
    # 'fit --seed 3' as --seeds 3 and 'freqresp --road 0.002' as --road-rms
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                parser_class=functools.partial(argparse.ArgumentParser,
                                                               allow_abbrev=False))
    run.add_subcommands(sub)
    studies.add_subcommands(sub)
    compare.add_subcommand(sub)
    freqresp.add_subcommand(sub)
    plot.add_subcommand(sub)
    render.add_subcommand(sub)
    fit_cli.add_subcommand(sub)
    tune_cli.add_subcommand(sub)
    montecarlo_cli.add_subcommand(sub)
    sensitivity_cli.add_subcommand(sub)
    train_cli.add_subcommand(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        code = _main(argv)
        sys.stdout.flush()  # a closed pipe shows here, not as the interpreter exits
        return code
    except KeyboardInterrupt:  # also while the parser or the study modules load
        print("onewheel: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # stdout's reader went away (| head): no traceback, no message
        from onewheel_mj.cli.args import stdout_closed

        stdout_closed()
        return EXIT_BROKEN_PIPE


def _import_mujoco_uninterrupted() -> None:
    """Import MuJoCo with SIGINT held back: a Ctrl-C while its C extensions initialise
    surfaces as ``ImportError: initialization failed`` (a traceback, exit 1) instead of a
    KeyboardInterrupt. A Ctrl-C held back meanwhile is delivered right after."""
    import signal

    if not hasattr(signal, "pthread_sigmask"):
        import mujoco  # noqa: F401

        return
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        import mujoco  # noqa: F401
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def _main(argv: list[str] | None) -> int:
    from onewheel_mj.cli.given import parse

    parser = build_parser()
    args = parse(parser, argv)  # with args.given: the options the command line named
    args.argv = list(sys.argv[1:] if argv is None else argv)  # what was typed, for --spec
    if getattr(args, "offscreen_gl", False):  # before MuJoCo is first imported (below)
        import os

        os.environ.setdefault("MUJOCO_GL", "egl")
    _import_mujoco_uninterrupted()
    from onewheel_mj.experiments.batch import StudyFailed

    try:
        with _executor(args):
            code = args.func(args)
        _remove_state(args)
        return code
    except ParameterError as exc:
        print(f"onewheel: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except StudyFailed as exc:
        print(f"onewheel: study stopped: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except RerunUnavailable as exc:
        print(f"onewheel: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OutputError as exc:
        print(f"onewheel: error: {exc}", file=sys.stderr)
        return EXIT_WRITE_FAILED
    except StudyIncomplete as exc:
        return _incomplete(args, exc)
    except WorkerLost as exc:
        print(f"onewheel: study stopped: {exc}", file=sys.stderr)
        return EXIT_WORKER_LOST


def _remove_state(args) -> None:
    """A study that finished (its outputs written) needs its state file no more: removed,
    so that a later run of the same command runs again (on the code of then)."""
    import contextlib
    import os

    path = getattr(args, "study_state_file", None)
    if path:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)


def _incomplete(args, exc: StudyIncomplete) -> int:
    """A study stopped by a lost batch: its document of the finished runs to ``--json``
    (marked incomplete), one line naming the loss and where the runs are kept; exit 1."""
    from onewheel_mj.cli.results import write_document

    kept = []
    try:
        write_document(args, lambda: exc.document)
    except OutputError as error:
        kept.append(f"(the document could not be written: {error})")
    else:
        if getattr(args, "json", None):
            kept.append(f"{exc.document['incomplete']['finished']} finished run(s) written "
                        f"to {args.json}, marked incomplete")
    if getattr(args, "state", None) or (getattr(args, "json", None) not in (None, "-")):
        kept.append("they are kept in the state file: run the command again to resume")
    print(f"onewheel: study incomplete: {exc}{'; ' if kept else ''}{'; '.join(kept)}",
          file=sys.stderr)
    return EXIT_WORKER_LOST


def _executor(args):
    """The study's executor (``--executor``/``--address``) for the command's duration; a
    command without those options runs locally."""
    import contextlib

    if not hasattr(args, "executor"):
        return contextlib.nullcontext()
    from onewheel_mj.experiments import executors

    return executors.using(executors.make(args.executor, args.address))


if __name__ == "__main__":
    sys.exit(main())
