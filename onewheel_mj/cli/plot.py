"""``onewheel plot RESULT.json``: a study's figures redrawn from its JSON, in any format,
without running anything; the study and its figures are found in the registry
(:mod:`onewheel_mj.experiments.study`)."""

from __future__ import annotations

from pathlib import Path

from onewheel_mj.cli.args import add_format, make_dir, read_json_file, writable_dir
from onewheel_mj.params import ParameterError


def add_subcommand(sub) -> None:
    p = sub.add_parser(
        "plot", help="a study's figures from its JSON (reproduce, compare, sweep, freqresp, "
                     "fit, sensitivity, tune, montecarlo)",
        description="Redraw the figures of a study from the JSON its --json wrote: "
                    "reproduce (Figs. 2-9), compare (PSDs and J against friction; the time "
                    "series and loops need the run's series, so only compare --plots draws "
                    "them), sweep, freqresp, fit, sensitivity, tune, montecarlo.")
    p.add_argument("result", metavar="RESULT.json", help="a study's --json output")
    p.add_argument("--plots", metavar="DIR", default=None,
                   help="directory for the figures (default: beside RESULT.json)")
    add_format(p)
    p.set_defaults(func=cmd_plot)


def study_kind(data: dict) -> str:
    """Which registered study wrote ``data`` (:func:`onewheel_mj.experiments.study.recognise`:
    one with figures)."""
    from onewheel_mj.experiments.study import recognise

    return recognise(data).name


def _unwrap(data):
    """A study result inside an envelope (``{"result": {...}}``) or as it is."""
    if isinstance(data, dict) and isinstance(data.get("result"), dict):
        return data["result"]
    return data


def load_result(path: str) -> tuple[str, dict]:
    data = _unwrap(read_json_file(path, repr(path)))
    if not isinstance(data, dict):
        raise ParameterError(f"{path!r} is not a study result")
    try:
        return study_kind(data), data
    except ParameterError as exc:
        raise ParameterError(f"{path!r}: {exc}") from None


def cmd_plot(args) -> int:
    from onewheel_mj.experiments.study import get

    kind, data = load_result(args.result)
    outdir = writable_dir(args.plots or str(Path(args.result).resolve().parent), "--plots")
    figures = get(kind).presentation("figures")
    written = _drawn(lambda folder: figures(folder, data, args.format or "png"), outdir,
                     f"{args.result!r}", kind)
    print(f"{len(written)} {kind} figure(s) written to {outdir}")
    return 0


def _drawn(draw, outdir: Path, name: str, kind: str) -> list[Path]:
    """The figures ``draw(folder)`` writes, drawn into a temporary folder inside ``outdir``
    and moved into it only when all of them are drawn: a JSON whose keys are there but whose
    data is not (a KeyError deep in a figure) is a ParameterError naming the file, and
    leaves no figure behind."""
    import os
    import shutil
    import tempfile

    beside = next(p for p in (outdir, *outdir.resolve().parents) if p.is_dir())
    folder = Path(tempfile.mkdtemp(prefix=".plot-", dir=beside))  # outdir made on success
    try:
        try:
            drawn = draw(folder)
        except ParameterError as exc:  # "has no figure data ...": name the file
            raise ParameterError(f"{name} {exc}") from None
        except (KeyError, IndexError, TypeError, ValueError, AttributeError) as exc:
            raise ParameterError(f"{name} is not a whole {kind} result: its figures need "
                                 f"{type(exc).__name__} {exc}".rstrip()) from None
        make_dir(str(outdir), "--plots")
        written = []
        for path in drawn:
            target = outdir / Path(path).relative_to(folder)
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(path, target)
            written.append(target)
        return written
    finally:
        shutil.rmtree(folder, ignore_errors=True)
