"""Figures of ``onewheel compare`` (friction against the ideal ODE) as PNG files.

======================================  ===================================================
file                                    what
======================================  ===================================================
``compare_timeseries_<M>.png``          body acceleration over a few seconds: the 3-DOF ODE
                                        against the rig with Coulomb (top) and contact
                                        (bottom) friction at each level, first seed
``compare_psd_<M>.png``                 Welch PSD of the body acceleration per variant
``compare_loop_<M>.png``                the suspension's force-deflection loop (net force on
                                        the body m1 z1'' against z1 - z2), and the guide
                                        friction recovered from the series against the body
                                        velocity (friction law) and displacement (hysteresis)
``compare_J_vs_friction.png``           J and the body acceleration ratio to A against the
                                        friction level per method, Coulomb and contact
======================================  ===================================================

The force in the loop is m1 z1'', the net vertical force on the body: the suspension's
spring, damper and cylinder force minus the guide friction. The friction itself is the
residual of the body's equation of motion (``experiments.compare.guide_friction``).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import signal  # noqa: E402

from onewheel_mj.controllers.registry import method_style  # noqa: E402
from onewheel_mj.experiments.compare import guide_friction  # noqa: E402
from onewheel_mj.paper import TABLE2_5HZ  # noqa: E402
from onewheel_mj.params import susp_spring_force  # noqa: E402

ODE_STYLE = dict(color="k", lw=2.6, alpha=0.35)
NONE_STYLE = dict(color="tab:gray", lw=1.0, ls="--")
MODE_TITLE = {"coulomb": "Coulomb frictionloss", "contact": "pole contacts"}
WINDOW = 2.5  # s of the record shown in the time overlays


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _friction_rows(variants, mode: str) -> list:
    return sorted((v for v in variants if v.mode == mode and v.level > 0), key=lambda v: v.level)


LEVEL_COLOURS = ("tab:blue", "tab:green", "tab:orange", "tab:red", "tab:purple", "tab:brown",
                 "tab:pink", "tab:olive", "tab:cyan")


def _colours(variants) -> dict[float, str]:
    """One colour per friction level, the same in every figure."""
    levels = sorted({v.level for v in variants if v.level > 0})
    return {level: LEVEL_COLOURS[i % len(LEVEL_COLOURS)] for i, level in enumerate(levels)}


def fig_timeseries(result: dict, method: str, path: Path, window: float = WINDOW) -> Path:
    series, variants = result["_series"][method], result["_variants"]
    colours = _colours(variants)
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.4), sharex=True)
    for ax, mode in zip(axes, ("coulomb", "contact"), strict=True):
        t = series["ode3"]["t"]
        keep = t <= t[0] + window
        ax.plot(t[keep], series["ode3"]["body_acc"][keep], label="3-DOF ODE", **ODE_STYLE)
        ax.plot(t[keep], series["mujoco none"]["body_acc"][keep], label="rig, no friction",
                **NONE_STYLE)
        for v in _friction_rows(variants, mode):
            ax.plot(t[keep], series[v.name]["body_acc"][keep], color=colours[v.level],
                    lw=1.1, label=f"rig, {v.level:g} N")
        ax.set(ylabel="body acceleration z1'' [m/s^2]",
               title=f"{MODE_TITLE[mode]}: Method {method}, seed {result['meta']['seeds'][0]}")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=3)
    axes[-1].set_xlabel("time from the start of the run [s] (record starts after settling)")
    return _save(fig, path)


def fig_psd(result: dict, method: str, path: Path) -> Path:
    series, variants = result["_series"][method], result["_variants"]
    colours = _colours(variants)

    def welch(name):
        acc = series[name]["body_acc"]
        return signal.welch(acc, fs=100.0, nperseg=min(256, len(acc)))

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), sharey=True)
    for ax, mode in zip(axes, ("coulomb", "contact"), strict=True):
        ax.semilogy(*welch("ode3"), label="3-DOF ODE", **ODE_STYLE)
        ax.semilogy(*welch("mujoco none"), label="rig, no friction", **NONE_STYLE)
        for v in _friction_rows(variants, mode):
            ax.semilogy(*welch(v.name), color=colours[v.level], lw=1.1,
                        label=f"rig, {v.level:g} N")
        ax.set(xlabel="frequency [Hz]", xlim=(0, 15),
               title=f"{MODE_TITLE[mode]}: Method {method}, seed {result['meta']['seeds'][0]}")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("PSD of body acceleration [(m/s^2)^2/Hz]")
    return _save(fig, path)


def fig_loop(result: dict, method: str, path: Path, window: float = 2.0,
             loop_window: float = 1.0) -> Path:
    series, variants, params = result["_series"][method], result["_variants"], result["_params"]
    chosen = [rows[-1] for rows in (_friction_rows(variants, "coulomb"),
                                    _friction_rows(variants, "contact")) if rows]
    styles = {"coulomb": "tab:red", "contact": "tab:blue"}
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.6))
    t = series["ode3"]["t"]
    keep = t <= t[0] + window
    loop = t <= t[0] + loop_window

    ax = axes[0]
    d = np.linspace(*np.percentile(series["ode3"]["susp_defl"], [0.5, 99.5]), 100)
    ax.plot(d * 1e3, -susp_spring_force(params, d), color="tab:gray", lw=0.8, ls=":",
            label="-f(d), spring alone")
    for name, label, style in [("ode3", "3-DOF ODE (no friction)", dict(color="k", lw=1.0,
                                                                       alpha=0.5))] + [
            (v.name, f"rig, {v.mode} {v.level:g} N", dict(color=styles[v.mode], lw=1.0))
            for v in chosen]:
        s = series[name]
        ax.plot(s["susp_defl"][loop] * 1e3, params.body_mass * s["body_acc"][loop],
                label=label, **style)
    ax.set(xlabel="suspension deflection z1 - z2 [mm]",
           ylabel="net force on the body m1 z1'' [N]",
           title=f"force-deflection loop, Method {method}, first {loop_window:g} s")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)

    for v in chosen:
        s = series[v.name]
        friction = guide_friction(s, params)["body"]
        axes[1].plot(s["body_vel"] * 1e3, friction, ".", ms=2.5, color=styles[v.mode],
                     label=f"{v.mode} {v.level:g} N")
        axes[2].plot(s["body_disp"][keep] * 1e3, friction[keep], color=styles[v.mode], lw=1.0,
                     label=f"{v.mode} {v.level:g} N")
    for ax in axes[1:]:
        for v in chosen[:1]:
            for sign in (-1, 1):
                ax.axhline(sign * v.level, color="tab:gray", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[1].set(xlabel="body velocity z1' [mm/s]", ylabel="guide friction on the body [N]",
                title="friction law (whole record; dotted: nominal)", xlim=(-60, 60))
    axes[2].set(xlabel="body displacement z1 [mm]", ylabel="guide friction on the body [N]",
                title=f"friction hysteresis, first {window:g} s")
    return _save(fig, path)


def fig_j_vs_friction(result: dict, path: Path) -> Path:
    entries, meta = result["variants"], result["meta"]
    methods = meta["methods"]
    by = {(e["name"], e["method"]): e for e in entries}
    variants = result["_variants"]
    ratios = "A" in methods and len(methods) > 1
    fig, axes = plt.subplots(1, 2 if ratios else 1, figsize=(12 if ratios else 6.5, 4.6),
                             squeeze=False)
    axes = axes[0]
    marks = {"coulomb": ("o", "-"), "contact": ("s", "--")}

    def curve(mode, m, value):
        rows = [v for v in variants if v.mode == mode]
        if mode == "coulomb":
            rows = [v for v in variants if v.name == "mujoco none"] + rows
        rows = sorted(rows, key=lambda v: v.level)
        return [v.level for v in rows], [value(by[(v.name, m)]) for v in rows]

    for m in methods:
        style = method_style(m)
        color, label = style.color, style.label
        for mode, (marker, ls) in marks.items():
            x, y = curve(mode, m, lambda e: e["J"])
            axes[0].plot(x, y, marker=marker, ls=ls, color=color, label=f"{label}, {mode}")
            if any(by[(v.name, m)]["calibrated"] for v in variants if v.backend == "mujoco"):
                x, y = curve(mode, m, lambda e: e["calibrated"]["J"] if e["calibrated"] else np.nan)
                axes[0].plot(x, y, marker=marker, ls=":", color=color, alpha=0.5, mfc="none",
                             label=f"{label}, {mode}, recalibrated")
            if ratios and m != "A":
                x, y = curve(mode, m, lambda e: e["ratio_to_A"]["body_acc"]["mean"])
                axes[1].plot(x, y, marker=marker, ls=ls, color=color, label=f"{label}, {mode}")
        if ratios and m != "A" and m in TABLE2_5HZ and abs(meta["bandwidth"] - 5.0) < 1e-9:
            paper = TABLE2_5HZ[m]["body_acc"] / TABLE2_5HZ["A"]["body_acc"]
            axes[1].axhline(paper, color=color, lw=0.8, ls=":")
    axes[0].set(xlabel="sliding friction on body and wheel [N]",
                ylabel="J (paper's form, 10 E[...]) [-]",
                title=f"J against friction, {meta['bandwidth']:g} Hz, mean of "
                      f"{len(meta['seeds'])} seeds")
    axes[0].grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    if ratios:
        axes[1].axhline(1.0, color="k", lw=0.8)
        axes[1].set(xlabel="sliding friction on body and wheel [N]",
                    ylabel="RMS body acceleration / Method A's [-]",
                    title="ratio to passive (dotted: paper's Table 2)")
        axes[1].grid(alpha=0.3)
        axes[1].legend(fontsize=7, ncol=2)
    return _save(fig, path)


def write_figures(outdir: str | Path, result: dict) -> list[Path]:
    """Write every figure of a :func:`~onewheel_mj.experiments.compare.compare` result that
    kept its series (``keep_series=True``); returns the paths."""
    if "_series" not in result:
        raise ValueError("the compare result has no series: run it with keep_series=True")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    names = {v.name for v in result["_variants"]}
    written = []
    for m in result["meta"]["methods"]:
        if {"ode3", "mujoco none"} <= names:
            written.append(fig_timeseries(result, m, outdir / f"compare_timeseries_{m}.png"))
            written.append(fig_psd(result, m, outdir / f"compare_psd_{m}.png"))
            written.append(fig_loop(result, m, outdir / f"compare_loop_{m}.png"))
    if "mujoco none" in names:
        written.append(fig_j_vs_friction(result, outdir / "compare_J_vs_friction.png"))
    return written
