"""Figures of ``fit``, ``tune`` and ``montecarlo`` (matplotlib, Agg backend; PNG at 200 dpi,
PDF or SVG: :mod:`.style`), drawn from their JSON-ready results and written atomically.

=====================  ======================================================
fit_convergence.png    misfit per evaluation and the best so far
fit_residuals.png      log residual of every cell, one heat map per table
fit_profiles.png       misfit over each numeric unknown: evaluations, profile, interval
fit_posterior.png      with --posterior: a corner plot of the posterior's samples
tune_history.png       J per evaluation, the best so far and the paper's J
montecarlo_hist.png    histograms of J and of J / J_passive, nominal and quantiles
=====================  ======================================================
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from onewheel_mj.jsonio import atomic_file  # noqa: E402
from onewheel_mj.paper import LABELS  # noqa: E402
from onewheel_mj.report.style import (  # noqa: E402
    DEFAULT_FORMAT,
    PNG_DPI,
    check_format,
    figure_path,
    save_figure,
)


def _save(fig, path: Path) -> Path:
    return save_figure(fig, path)


def _best_so_far(values: list) -> np.ndarray:
    v = np.array([math.inf if x is None else x for x in values], dtype=float)
    return np.minimum.accumulate(v)


def _history_plot(ax, values: list, what: str, log: bool) -> None:
    n = np.arange(1, len(values) + 1)
    v = np.array([np.nan if x is None else x for x in values], dtype=float)
    ax.plot(n, v, "o", ms=3, color="0.6", label="evaluation")
    ax.plot(n, _best_so_far(values), "-", color="tab:blue", label="best so far")
    ax.set_xlabel("evaluation")
    ax.set_ylabel(what)
    if log and np.nanmin(v) > 0:
        ax.set_yscale("log")
    ax.legend()


def fit_figures(directory: str | Path, result: dict, fmt: str = DEFAULT_FORMAT) -> list[Path]:
    """The convergence, residual heat map and profile figures of a fit."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    fig, ax = plt.subplots(figsize=(6, 4))
    _history_plot(ax, [h["misfit"] for h in result["history"]], "misfit chi^2", log=True)
    ax.set_title(f"fit on Table(s) {' '.join(result['fit_on'])}")
    written.append(_save(fig, figure_path(out, "fit_convergence", fmt)))
    if result["tables"]:
        written.append(_residuals(figure_path(out, "fit_residuals", fmt), result["tables"]))
    profile = result["uncertainty"].get("profile", {}).get("unknowns", {})
    numeric = [n for n in result["unknowns"] if "interval" in profile.get(n, {})]
    if numeric:
        written.append(_profiles(figure_path(out, "fit_profiles", fmt), result, numeric,
                                 profile))
    posterior = result["uncertainty"].get("posterior")
    if posterior:
        written.append(corner_plot(figure_path(out, "fit_posterior", fmt), posterior,
                                   result["best"]["params"]))
    return written


def corner_plot(path: Path, posterior: dict, best: dict) -> Path:
    """The posterior's samples as a corner plot: each unknown's histogram on the diagonal
    with its 16/50/84 % lines, each pair's 2-D histogram below it, the best candidate in red
    (matplotlib only)."""
    names = posterior["names"]
    samples = np.asarray(posterior["samples"], dtype=float)
    n = len(names)
    fig, axes = plt.subplots(n, n, figsize=(2.4 * n + 0.6, 2.4 * n + 0.6), squeeze=False)
    for i in range(n):
        for j in range(n):
            ax = axes[i][j]
            if j > i:
                ax.set_axis_off()
                continue
            if i == j:
                ax.hist(samples[:, i], bins=30, color="tab:blue", histtype="step")
                q = posterior["unknowns"][names[i]]
                for key in ("p16", "median", "p84"):
                    ax.axvline(q[key], color="k", ls="--" if key != "median" else "-", lw=0.8)
                ax.axvline(best[names[i]], color="tab:red", lw=1)
                ax.set_yticks([])
            else:
                ax.hist2d(samples[:, j], samples[:, i], bins=30, cmap="Blues")
                ax.plot(best[names[j]], best[names[i]], "+", color="tab:red", ms=10)
            if i == n - 1:
                ax.set_xlabel(names[j], fontsize=8)
            if j == 0 and i > 0:
                ax.set_ylabel(names[i], fontsize=8)
            ax.tick_params(labelsize=6)
    fig.suptitle(f"posterior on a Gaussian-process surrogate ({len(samples)} samples)",
                 fontsize=9)
    return _save(fig, path)


def _residuals(path: Path, tables: dict) -> Path:
    fig, axes = plt.subplots(1, len(tables), figsize=(4.2 * len(tables), 4), squeeze=False)
    image = None
    for ax, (name, table) in zip(axes[0], tables.items(), strict=True):
        methods = list(table["model"])
        signals = list(table["model"][methods[0]])
        grid = np.array([[np.nan if table["residual"].get(m, {}).get(s) is None
                          else table["residual"][m][s] for m in methods] for s in signals])
        image = ax.imshow(grid, cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto")
        ax.set_xticks(range(len(methods)), methods)
        ax.set_yticks(range(len(signals)), [LABELS.get(s, s) for s in signals])
        for i in range(len(signals)):
            for j in range(len(methods)):
                if not np.isnan(grid[i, j]):
                    ax.text(j, i, f"{grid[i, j]:+.2f}", ha="center", va="center", fontsize=8)
        ax.set_title(f"Table {name} ({table['bandwidth']:g} Hz, "
                     f"{'fitted' if table['fitted'] else 'predicted'})")
    fig.colorbar(image, ax=axes[0].tolist(), label="log(model / target)")
    # Not save_figure: its tight_layout cannot place a colorbar shared by several axes.
    fmt = check_format(path.suffix.lstrip("."))
    try:
        with atomic_file(path) as tmp:
            fig.savefig(tmp, format=fmt, dpi=PNG_DPI if fmt == "png" else None)
    finally:
        plt.close(fig)
    return path


def _profiles(path: Path, result: dict, names: list[str], profile: dict) -> Path:
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.6), squeeze=False)
    for ax, name in zip(axes[0], names, strict=True):
        xs = [h["params"][name] for h in result["history"] if h["misfit"] is not None]
        ys = [h["misfit"] for h in result["history"] if h["misfit"] is not None]
        ax.plot(xs, ys, "o", ms=3, color="0.6", label="evaluations")
        entry = profile[name]
        px = [x for x, y in zip(entry["values"], entry["misfit"], strict=True) if y is not None]
        py = [y for y in entry["misfit"] if y is not None]
        how = ("minimised per bin" if entry.get("by") == "minimisation"
               else "lowest evaluated per bin")
        ax.plot(px, py, "-", color="tab:blue", label=f"profile ({how})")
        lo, hi = entry["interval"]
        ax.axvspan(lo, hi, color="tab:orange", alpha=0.2, label="interval")
        ax.axvline(result["best"]["params"][name], color="tab:red", lw=1, label="best")
        ax.set_xlabel(name)
        ax.set_ylabel("misfit chi^2")
        if ys and min(ys) > 0:
            ax.set_yscale("log")
        ok = result["uncertainty"].get("identified", {}).get(name)
        ax.set_title("identified" if ok else "not identified")
    axes[0][0].legend(fontsize=7)
    return _save(fig, path)


def tune_figures(directory: str | Path, result: dict, fmt: str = DEFAULT_FORMAT) -> list[Path]:
    """The tuning history of its objective (J unless it named another)."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    objective = result.get("objective", "J")
    key = "J" if objective == "J" else "objective_value"
    fig, ax = plt.subplots(figsize=(6, 4))
    _history_plot(ax, [h[key] for h in result["history"]], objective, log=False)
    if result["paper"].get(key) is not None:
        ax.axhline(result["paper"][key], color="tab:green", ls="--",
                   label="paper's parameters")
        ax.legend()
    ax.set_title(f"tune {result['method']} for {objective} at {result['bandwidth']:g} Hz")
    return [_save(fig, figure_path(out, "tune_history", fmt))]


def montecarlo_figures(directory: str | Path, result: dict,
                       fmt: str = DEFAULT_FORMAT) -> list[Path]:
    """Histograms of J and of its ratio to passive over the sampled rigs."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    ok = [r for r in result["samples"] if "error" not in r]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for ax, key, label in ((axes[0], "J", "J"),
                           (axes[1], "ratio_to_passive", "J / J_passive")):
        values = [r[key] for r in ok]
        if values:
            ax.hist(values, bins=max(5, min(30, len(values) // 2)), color="tab:blue",
                    alpha=0.7)
            for q, v in result["summary"][key]["quantiles"].items():
                if q in ("0.05", "0.95"):
                    ax.axvline(v, color="0.4", ls=":", lw=1)
        if "error" not in result["nominal"]:
            ax.axvline(result["nominal"][key], color="tab:red", label="nominal")
            ax.legend()
        ax.set_xlabel(label)
        ax.set_ylabel("samples")
    fig.suptitle(f"method {result['method']}: {len(ok)} sampled rigs (dotted: 5% and 95%)")
    return [_save(fig, figure_path(out, "montecarlo_hist", fmt))]
