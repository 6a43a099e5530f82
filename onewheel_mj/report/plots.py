"""The paper's figures (matplotlib, Agg backend; PNG, PDF or SVG through :mod:`.style`).

=========  ==============================================================
Fig. 2     actuator step response: MuJoCo rig against scipy's 77 Ga(s)
Fig. 3     Bode plot of Ga and Ga*Gc (the compensator's gain and phase lead)
Fig. 4     piecewise suspension spring curve
Fig. 5     fuzzy membership functions and the resulting u_f(s)
Fig. 6/8   Welch PSD of body acceleration per method (5 Hz / 2.5 Hz): the mean
           over all seeds, shaded from the lowest to the highest seed's PSD
Fig. 7/9   observer estimate of the road input against the true one
=========  ==============================================================

Figs. 2-5 need only the rig's parameters; Figs. 6-9 read the ``"figures"`` part of a
reproduce result (mean PSDs, the observer record: :mod:`onewheel_mj.experiments.spectra`),
so a result's JSON redraws them (``onewheel plot RESULT.json``).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from onewheel_mj.params import RigParams, susp_spring_force  # noqa: E402
from onewheel_mj.report.style import (  # noqa: E402
    DEFAULT_FORMAT,
    WELCH_NOTE,
    figure_path,
    level_colors,
    method_color,
    method_label,
    save_figure,
)

DEG = "\N{DEGREE SIGN}"
PHASE_TICK = 90  # degrees between phase ticks
BODE_BAND = (0.1, 20.0)  # Hz


def fig_actuator_step(params: RigParams, path: Path) -> Path:
    """The valve step at the default physics step against scipy's (the verification's own
    pair, :mod:`onewheel_mj.experiments.verification`)."""
    from onewheel_mj.experiments.verification import actuator_step, actuator_step_reference
    from onewheel_mj.spec import ModelSettings, RunSpec

    step = RunSpec(rig=params).physics_step
    t, force = actuator_step(params, ModelSettings().integrator, step, duration=0.4)
    ref = actuator_step_reference(t, params, grid=step)
    fig, ax = plt.subplots(figsize=(7, 4))
    act = params.actuator
    ax.plot(t * 1e3, ref, "k-", lw=2.5, alpha=0.4,
            label=f"scipy: {act.force_per_volt:g} Ga(s), {act.dead_time * 1e3:g} ms delay")
    ax.plot(t * 1e3, force, "tab:purple", lw=1.2, label="MuJoCo rig (history delay + act_dyn)")
    error = np.max(np.abs(force - ref))
    ax.set(xlabel="time after the 1 V valve step [ms]", ylabel="cylinder force u [N]",
           title=f"Fig. 2: actuator step response (max |error| {error:.2g} N)")
    ax.grid(alpha=0.3)
    ax.legend()
    return save_figure(fig, path)


def fig_bode(params: RigParams, path: Path) -> Path:
    """Ga and Ga*Gc without the pure delay (its phase drawn on its own), 0.1-20 Hz."""
    from onewheel_mj.controllers.compensator import CompensatorParams

    act = params.actuator
    f = np.logspace(np.log10(BODE_BAND[0]), np.log10(BODE_BAND[1]), 400)
    w = 2 * np.pi * f
    s = 1j * w
    ga = act.natural_freq**2 / (s**2 + 2 * act.damping_ratio * act.natural_freq * s
                                + act.natural_freq**2)
    gc = CompensatorParams().frequency_response(w)
    delay_deg = -360.0 * f * act.dead_time
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 6.4), sharex=True)
    for g, label, color in ((ga, "Ga (valve filter, delay removed)", "0.1"),
                            (ga * gc, "Ga Gc (with compensator)", "tab:orange"),
                            (gc, "Gc (compensator alone)", "0.5")):
        ls = ":" if g is gc else "-"
        ax1.semilogx(f, 20 * np.log10(np.abs(g)), color=color, ls=ls, label=label)
        ax2.semilogx(f, np.degrees(np.unwrap(np.angle(g))), color=color, ls=ls, label=label)
    ax2.semilogx(f, delay_deg, color="0.55", ls="--", lw=1.0,
                 label=f"pure delay exp(-{act.dead_time * 1e3:g} ms \N{MIDDLE DOT} s) alone "
                       f"(not in the curves above)")
    ax1.set(ylabel="gain [dB]",
            title="Fig. 3: Bode plot of Ga and Ga*Gc (the delay shown separately)")
    ax2.set(xlabel="frequency [Hz]", ylabel=f"phase [{DEG}]", xlim=BODE_BAND)
    low = PHASE_TICK * np.floor(min(delay_deg.min(), -180) / PHASE_TICK)
    ax2.set_ylim(low, PHASE_TICK)
    ax2.set_yticks(np.arange(low, PHASE_TICK + 1, PHASE_TICK))
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, loc="lower left")
    return save_figure(fig, path)


def fig_spring(params: RigParams, path: Path) -> Path:
    d = np.linspace(-5e-3, 5e-3, 501)
    a = params.soft_zone
    fig, ax = plt.subplots(figsize=(6.5, 4.4))
    ax.plot(d * 1e3, susp_spring_force(params, d), "k-", label="f(d), piecewise")
    ax.plot(d * 1e3, params.susp_stiffness * d, "k--", lw=0.8, label="k1 d (soft zone slope)")
    for i, x in enumerate((-a, a)):
        ax.axvline(x * 1e3, color="tab:gray", lw=0.8, ls=":",
                   label=f"\N{PLUS-MINUS SIGN}a = \N{PLUS-MINUS SIGN}{a * 1e3:g} mm, "
                         f"soft-zone limits" if i == 0 else None)
        ax.annotate("+a" if x > 0 else "\N{MINUS SIGN}a", (x * 1e3, 1.0),
                    xycoords=("data", "axes fraction"), xytext=(3, -12),
                    textcoords="offset points", color="tab:gray")
    ax.set(xlabel="suspension deflection z1 - z2 [mm]", ylabel="spring force f(d) [N]",
           title=f"Fig. 4: spring curve, k1 {params.susp_stiffness / 1e3:g} kN/m,\n"
                 f"+k1' {params.susp_extra_stiffness / 1e3:g} kN/m beyond "
                 f"\N{PLUS-MINUS SIGN}a = \N{PLUS-MINUS SIGN}{a * 1e3:g} mm")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    return save_figure(fig, path)


def fig_membership(path: Path) -> Path:
    from onewheel_mj.controllers.fuzzy import FuzzyParams, FuzzyReasoner

    fuzzy = FuzzyReasoner(FuzzyParams())
    s = np.linspace(-2, 2, 401)
    fig, ax = plt.subplots(figsize=(6.5, 4))
    rules = fuzzy.params.rules
    shades = level_colors(range(len(rules)))  # not the methods' colours
    for i, rule in enumerate(rules):
        ax.plot(s, rule.membership(s), color=shades[float(i)], label=f"set {rule.label}")
    ax.set(xlabel="normalised fuzzy input s [-]", ylabel="membership grade [-]",
           title="Fig. 5: membership functions and u_f(s)")
    ax2 = ax.twinx()
    ax2.plot(s, fuzzy.output(s), "k--", label="u_f(s) [V]")
    ax2.set_ylabel("fuzzy output u_f [V]")
    lines = ax.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], loc="lower left")
    ax.grid(alpha=0.3)
    return save_figure(fig, path)


def fig_psd(figures: dict, table: dict, bandwidth: float, path: Path, number: int) -> Path:
    """Mean PSD of body acceleration over all seeds per method, shaded from the lowest to
    the highest seed's PSD; the legend gives each method's mean RMS over the seeds."""
    psd = figures["psd"]
    fig, ax = plt.subplots(figsize=(7.5, 4.6))
    n_seeds = 0
    for method, entry in psd.items():
        f = np.asarray(entry["frequency_hz"])
        mean, low, high = (np.asarray(entry[k], dtype=float) for k in ("mean", "low", "high"))
        n_seeds = len(entry["seeds"])
        color = method_color(method)
        rms = table.get(method, {}).get("body_acc")
        rms_text = f": RMS {rms:.3f} m/s\N{SUPERSCRIPT TWO}" if rms is not None else ""
        ax.semilogy(f, mean, color=color, lw=1.4, label=f"{method_label(method)}{rms_text}")
        if n_seeds > 1:
            ax.fill_between(f, low, high, color=color, alpha=0.12, lw=0)
    ax.set(xlabel=f"frequency [Hz]   ({WELCH_NOTE})",
           ylabel="PSD of body acceleration [(m/s\N{SUPERSCRIPT TWO})\N{SUPERSCRIPT TWO}/Hz]",
           title=f"Fig. {number}: body acceleration PSD, {bandwidth:g} Hz excitation,\n"
                 f"mean over {n_seeds} seeds (shaded: lowest to highest seed)", xlim=(0, 20))
    ax.grid(alpha=0.3, which="both")
    ax.legend(title=f"method: mean RMS over {n_seeds} seeds", fontsize=8, title_fontsize=8)
    return save_figure(fig, path)


def fig_observer(record: dict, bandwidth: float, path: Path, number: int) -> Path:
    """The true road input and the observer's estimate over the first seconds of one seed."""
    t = np.asarray(record["t"], dtype=float)
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    ax.plot(t, np.asarray(record["road"], dtype=float) * 1e3, "k-", label="true road input w")
    ax.plot(t, np.asarray(record["road_hat"], dtype=float) * 1e3, color=method_color("D"),
            label="observer estimate w_hat")
    ratio = record.get("error_ratio")
    ratio_text = f", RMS(w_hat - w)/RMS(w) = {ratio:.3f}" if ratio is not None else ""
    ax.set(xlabel="time [s]", ylabel="road input [mm]",
           title=f"Fig. {number}: observer estimate, Method D, {bandwidth:g} Hz, "
                 f"seed {record['seed']}\n{ratio_text.lstrip(', ')} (whole record)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    return save_figure(fig, path)


def paper_figures(outdir: str | Path, reproduce_result: dict, params: RigParams,
                  fmt: str = DEFAULT_FORMAT) -> list[Path]:
    """Write Figs. 2-9 for a :func:`onewheel_mj.experiments.reproduce.reproduce` result (its
    JSON as read back works as well: Figs. 6-9 use only its ``"figures"`` part)."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    written = [
        fig_actuator_step(params, figure_path(outdir, "fig2_actuator_step", fmt)),
        fig_bode(params, figure_path(outdir, "fig3_bode", fmt)),
        fig_spring(params, figure_path(outdir, "fig4_spring", fmt)),
        fig_membership(figure_path(outdir, "fig5_membership", fmt)),
    ]
    for key, figures in reproduce_result.get("figures", {}).items():
        bw = float(key)
        psd_no, obs_no = (6, 7) if abs(bw - 5.0) < 1e-9 else (8, 9)
        table = reproduce_result.get(key, {})
        if figures.get("psd"):
            written.append(fig_psd(figures, table, bw,
                                   figure_path(outdir, f"fig{psd_no}_psd_{key}hz", fmt), psd_no))
        observer = figures.get("observer")
        if observer and np.any(np.isfinite(np.asarray(observer["road_hat"], dtype=float))):
            written.append(fig_observer(observer, bw,
                                        figure_path(outdir, f"fig{obs_no}_observer_{key}hz", fmt),
                                        obs_no))
    return written


def reproduce_figures(outdir: str | Path, data: dict, fmt: str = DEFAULT_FORMAT) -> list[Path]:
    """:func:`paper_figures` of a reproduce result or its JSON, on the rig of its spec."""
    from onewheel_mj.params import ParameterError
    from onewheel_mj.spec import RunSpec

    if "figures" not in data:
        raise ParameterError("has no figure data (written before reproduce kept it): run "
                             "reproduce again")
    return paper_figures(outdir, data, RunSpec.from_dict(data["meta"]["spec"]).rig, fmt)
