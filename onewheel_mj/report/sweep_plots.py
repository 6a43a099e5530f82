"""The figure of ``onewheel sweep``: each method's RMS body acceleration (with standard-error
bars over the seeds) and its ratio to Method A against the swept value, drawn from the
sweep's JSON alone."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from onewheel_mj.report.style import (  # noqa: E402
    DEFAULT_FORMAT,
    figure_path,
    method_color,
    method_label,
    save_figure,
)

ACC_UNIT = "m/s\N{SUPERSCRIPT TWO}"


def fig_sweep(result: dict, path: Path) -> Path:
    """RMS body acceleration and ratio to A per method against the swept value."""
    rows = [r for r in result["rows"] if "error" not in r]
    values = [r["value"] for r in rows]
    numeric = all(isinstance(v, int | float) for v in values)
    x = np.asarray(values, dtype=float) if numeric else np.arange(len(values))
    n_seeds = len(result["seeds"])
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.6))
    for m in result["methods"]:
        color, label = method_color(m), method_label(m)
        mean = [r["mean"][m]["body_acc"] for r in rows]
        err = [r["spread"][m]["body_acc"] / np.sqrt(n_seeds) if n_seeds > 1 else 0.0
               for r in rows]
        ax1.errorbar(x, mean, yerr=err, marker="o", color=color, capsize=3, label=label)
        if m != "A":
            ax2.plot(x, [r["ratio_to_A"][m]["body_acc"] for r in rows], marker="o",
                     color=color, label=label)
    ax2.axhline(1.0, color="k", lw=0.8, label="ratio = 1 (as passive)")
    for ax in (ax1, ax2):
        ax.set_xlabel(f"{result['param']} (SI units, as the spec holds it)")
        if not numeric:
            ax.set_xticks(x, [str(v) for v in values])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    ax1.set(ylabel=f"RMS body acceleration [{ACC_UNIT}]",
            title=f"sweep of {result['param']}: mean of {n_seeds} seeds (bars: standard error)")
    ax2.set(ylabel="RMS body acceleration / Method A's [-]", title="ratio of means to passive")
    return save_figure(fig, path)


def write_figures(outdir: str | Path, result: dict, fmt: str = DEFAULT_FORMAT) -> list[Path]:
    """Write the sweep's figure into ``outdir``; returns the paths."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    stem = "sweep_" + "".join(c if c.isalnum() else "_" for c in result["param"])
    return [fig_sweep(result, figure_path(outdir, stem, fmt))]
