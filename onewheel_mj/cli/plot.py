"""``onewheel plot RESULT.json``: a study's figures redrawn from its JSON (reproduce, compare,
sweep, freqresp), in any format, without running anything."""

from __future__ import annotations

from pathlib import Path

from onewheel_mj.cli.args import add_format, read_json_file, writable_dir
from onewheel_mj.params import ParameterError


def add_subcommand(sub) -> None:
    p = sub.add_parser(
        "plot", help="a study's figures from its JSON (reproduce, compare, sweep, freqresp)",
        description="Redraw the figures of a study from the JSON its --json wrote: "
                    "reproduce (Figs. 2-9), compare (PSDs and J against friction; the time "
                    "series and loops need the run's series, so only compare --plots draws "
                    "them), sweep, freqresp.")
    p.add_argument("result", metavar="RESULT.json", help="a study's --json output")
    p.add_argument("--plots", metavar="DIR", default=None,
                   help="directory for the figures (default: beside RESULT.json)")
    add_format(p)
    p.set_defaults(func=cmd_plot)


def study_kind(data: dict) -> str:
    """Which study wrote ``data``: ``reproduce``, ``compare``, ``sweep`` or ``freqresp``."""
    if data.get("schema") == "onewheel-mj/freqresp":
        return "freqresp"
    if "calibration" in data and "meta" in data:
        return "reproduce"
    if "variants" in data and "ranking" in data:
        return "compare"
    if "rows" in data and "param" in data:
        return "sweep"
    raise ParameterError("the JSON is not a reproduce, compare, sweep or freqresp result")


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
    kind, data = load_result(args.result)
    outdir = writable_dir(args.plots or str(Path(args.result).resolve().parent), "--plots")
    fmt = args.format or "png"
    if kind == "reproduce":
        from onewheel_mj.report import plots
        from onewheel_mj.spec import RunSpec

        if "figures" not in data:
            raise ParameterError(f"{args.result!r} has no figure data (written before "
                                 f"reproduce kept it): run reproduce again")
        written = plots.paper_figures(outdir, data, RunSpec.from_dict(data["meta"]["spec"]).rig,
                                      fmt)
    elif kind == "compare":
        from onewheel_mj.report import compare_plots

        if "figures" not in data:
            raise ParameterError(f"{args.result!r} has no figure data: run compare again")
        written = compare_plots.write_figures(outdir, data, fmt)
    elif kind == "sweep":
        from onewheel_mj.report import sweep_plots

        written = sweep_plots.write_figures(outdir, data, fmt)
    else:
        from onewheel_mj.report import freqresp_plots

        written = freqresp_plots.write_figures(outdir, data, fmt)
    print(f"{len(written)} {kind} figure(s) written to {outdir}")
    return 0
