"""The outputs of every study command, handled alike: the printed report (on stdout, or on
stderr when an output goes to stdout), ``--json`` (a file written atomically, or ``-``:
stdout), ``--plots DIR`` (created when the figures are written) and the status lines on
stderr. The paths were checked before any work (:func:`~onewheel_mj.cli.args.check_outputs`)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from onewheel_mj.cli.args import make_dir, report_stream, show, shown, status


def print_report(args, report: str) -> None:
    """The study's tables: stdout, unless an output is written there (then stderr)."""
    show(report, report_stream(args))


def write_document(args, document: Callable[[], dict]) -> None:
    """``--json``: the document (built only when asked for) to the file or to stdout."""
    if getattr(args, "json", None):
        from onewheel_mj.outputs import write_json

        write_json(args.json, document(), "--json")
        status(args, f"results written to {shown(args.json)}")


def write_plots(args, draw: Callable[[Path, str], list], noun: str = "figures") -> None:
    """``--plots DIR``: ``draw(directory, fmt)`` writes the figures and returns their paths."""
    if getattr(args, "plots", None):
        written = draw(make_dir(args.plots, "--plots"), args.format or "png")
        status(args, f"{len(written)} {noun} written to {args.plots}")


def write_study_outputs(args, result, report: str, noun: str = "figures") -> None:
    """What a study (:class:`onewheel_mj.experiments.study.StudyResult`) writes after its
    report: ``--rerun-save`` (every run kept), ``--json`` (its document), ``--plots`` (its
    registered figures, from the JSON data and the series kept beside it)."""
    if getattr(args, "rerun_save", None):
        from onewheel_mj.cli.recording import record_result

        record_result(args.rerun_save, result, report)
        status(args, f"recording of every run written to {args.rerun_save}")
    write_document(args, result.to_document)
    figures = result.study.presentation("figures") if result.study.figures else None
    if figures is not None:
        write_plots(args, lambda outdir, fmt: figures(outdir, result.as_dict(), fmt), noun)
