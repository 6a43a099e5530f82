"""Text tables shaped like the paper's Table 2."""

from __future__ import annotations

from onewheel_mj.metrics import RESULT_KEYS
from onewheel_mj.paper import LABELS, UNITS


def format_rms(rms: dict[str, float]) -> str:
    """One run's RMS values, one line per signal."""
    lines = [f"{'RMS of':<8} {'value':>11}  unit"]
    for key in RESULT_KEYS:
        label = LABELS[key] if key != "J" else "J (10E[])"
        lines.append(f"{label:<8} {rms[key]:>11.4g}  {UNITS[key]}  ({key})")
    return "\n".join(lines)


def format_comparison(
    methods: list[str],
    mean: dict[str, dict[str, float]],
    spread: dict[str, dict[str, float]],
    paper: dict[str, dict[str, float]] | None,
    title: str,
) -> str:
    """Our mean (+- standard deviation over seeds) beside the paper, per method, and the
    ratios to Method A (ours / paper) where A is among the methods."""
    col = 22
    head = f"{'RMS of':<7}{'unit':<7}" + "".join(f"{m + ' ours (+-sd)':>{col}}" for m in methods)
    if paper:
        head += "".join(f"{m + ' paper':>{11}}" for m in methods if m in paper)
    lines = [title, head]
    for key in RESULT_KEYS:
        row = f"{LABELS[key]:<7}{UNITS[key]:<7}"
        for m in methods:
            row += f"{_fmt(mean[m][key]) + ' +-' + _fmt(spread[m][key], 2):>{col}}"
        if paper:
            row += "".join(f"{_fmt(paper[m][key]):>11}" for m in methods if m in paper)
        lines.append(row)
    if "A" in methods and len(methods) > 1:
        lines.append("")
        lines.append("ratio to A" + ("  (ours / paper)" if paper else ""))
        for key in RESULT_KEYS:
            if key == "force":
                continue
            row = f"{LABELS[key]:<14}"
            for m in methods:
                ours = mean[m][key] / mean["A"][key]
                cell = f"{ours:.3f}"
                if paper and m in paper:
                    cell += f" / {paper[m][key] / paper['A'][key]:.3f}"
                row += f"{m + ': ' + cell:>{col}}"
            lines.append(row)
    return "\n".join(lines)


def _fmt(value: float, digits: int = 4) -> str:
    return f"{value:.{digits}g}"
