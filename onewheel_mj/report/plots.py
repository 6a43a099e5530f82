"""The paper's figures as PNG files (matplotlib, Agg backend; no display needed).

=========  ==============================================================
Fig. 2     actuator step response: MuJoCo rig against scipy's 77 Ga(s)
Fig. 3     Bode plot of Ga and Ga*Gc (the compensator's gain and phase lead)
Fig. 4     piecewise suspension spring curve
Fig. 5     fuzzy membership functions and the resulting u_f(s)
Fig. 6/8   Welch PSD of body acceleration per method (5 Hz / 2.5 Hz)
Fig. 7/9   observer estimate of the road input against the true one
=========  ==============================================================
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import signal  # noqa: E402

from onewheel_mj.controllers.registry import method_style  # noqa: E402
from onewheel_mj.params import RigParams, susp_spring_force  # noqa: E402


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def actuator_reference(params: RigParams, t: np.ndarray, voltage: float = 1.0) -> np.ndarray:
    """77 Ga(s) response to a ``voltage`` step at t = 0, delayed by the dead time [N] (scipy)."""
    act = params.actuator
    wn, zeta = act.natural_freq, act.damping_ratio
    system = signal.lti([act.force_per_volt * wn**2], [1.0, 2 * zeta * wn, wn**2])
    shifted = t - act.dead_time
    out = np.zeros_like(t)
    positive = shifted > 0
    if np.any(positive):
        _, y = signal.step(system, T=np.concatenate([[0.0], shifted[positive]]))
        out[positive] = voltage * y[1:]
    return out


def actuator_step_mujoco(params: RigParams, duration: float = 0.4,
                         voltage: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Cylinder force [N] at every physics step after a valve step at t = 0, rig held still."""
    import mujoco

    from onewheel_mj import callbacks
    from onewheel_mj.model import build_model

    model = build_model(params=params)
    data = mujoco.MjData(model)
    cyl = model.actuator("cylinder").id
    n = int(round(duration / model.opt.timestep))
    force = np.zeros(n)
    with callbacks.installed():
        data.ctrl[cyl] = voltage
        for k in range(n):
            mujoco.mj_forward(model, data)
            force[k] = data.actuator_force[cyl]
            mujoco.mj_step(model, data)
    return np.arange(n) * model.opt.timestep, force


def fig_actuator_step(params: RigParams, path: Path) -> Path:
    t, force = actuator_step_mujoco(params)
    ref = actuator_reference(params, t)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(t * 1e3, ref, "k-", lw=2.5, alpha=0.4, label="scipy: 77 Ga(s), 35 ms delay")
    ax.plot(t * 1e3, force, "tab:red", lw=1.2, label="MuJoCo rig (history delay + act_dyn)")
    error = np.max(np.abs(force - ref))
    ax.set(xlabel="time after the 1 V valve step [ms]", ylabel="cylinder force u [N]",
           title=f"Fig. 2: actuator step response (max |error| {error:.2g} N)")
    ax.grid(alpha=0.3)
    ax.legend()
    return _save(fig, path)


def fig_bode(params: RigParams, path: Path) -> Path:
    from onewheel_mj.controllers.compensator import CompensatorParams

    act = params.actuator
    f = np.logspace(-1, np.log10(50), 400)
    w = 2 * np.pi * f
    s = 1j * w
    ga = act.natural_freq**2 / (s**2 + 2 * act.damping_ratio * act.natural_freq * s
                                + act.natural_freq**2) * np.exp(-act.dead_time * s)
    gc = CompensatorParams().frequency_response(w)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for g, label, color in ((ga, "Ga (valve, delay)", "k"),
                            (ga * gc, "Ga Gc (with compensator)", "tab:orange")):
        ax1.semilogx(f, 20 * np.log10(np.abs(g)), color=color, label=label)
        ax2.semilogx(f, np.degrees(np.unwrap(np.angle(g))), color=color, label=label)
    ax1.set(ylabel="gain [dB]", title="Fig. 3: Bode plot of Ga and Ga*Gc")
    ax2.set(xlabel="frequency [Hz]", ylabel="phase [deg]")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3, which="both")
        ax.legend()
    return _save(fig, path)


def fig_spring(params: RigParams, path: Path) -> Path:
    d = np.linspace(-5e-3, 5e-3, 501)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(d * 1e3, susp_spring_force(params, d), "k-", label="f(d), piecewise")
    ax.plot(d * 1e3, params.susp_stiffness * d, "k--", lw=0.8, label="k1 d")
    for x in (-params.soft_zone, params.soft_zone):
        ax.axvline(x * 1e3, color="tab:gray", lw=0.6, ls=":")
    ax.set(xlabel="suspension deflection z1 - z2 [mm]", ylabel="spring force [N]",
           title=f"Fig. 4: spring curve (k1 {params.susp_stiffness / 1e3:g} kN/m, "
                 f"+k1' {params.susp_extra_stiffness / 1e3:g} kN/m beyond "
                 f"+-{params.soft_zone * 1e3:g} mm)")
    ax.grid(alpha=0.3)
    ax.legend()
    return _save(fig, path)


def fig_membership(path: Path) -> Path:
    from onewheel_mj.controllers.fuzzy import FuzzyParams, FuzzyReasoner

    fuzzy = FuzzyReasoner(FuzzyParams())
    s = np.linspace(-2, 2, 401)
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for rule in fuzzy.params.rules:
        ax.plot(s, rule.membership(s), label=f"set {rule.label}")
    ax.set(xlabel="normalised fuzzy input s [-]", ylabel="membership grade [-]",
           title="Fig. 5: membership functions and u_f(s)")
    ax2 = ax.twinx()
    ax2.plot(s, fuzzy.output(s), "k--", label="u_f(s) [V]")
    ax2.set_ylabel("fuzzy output u_f [V]")
    lines = ax.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], loc="lower left")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def fig_psd(runs: dict, bandwidth: float, path: Path, number: int) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for method, result in runs.items():
        acc = result.series["body_acc"]
        f, pxx = signal.welch(acc, fs=100.0, nperseg=min(256, len(acc)))
        style = method_style(method)
        color, label = style.color, style.label
        ax.semilogy(f, pxx, color=color, label=f"{label} (RMS {result.rms['body_acc']:.3f})")
    ax.set(xlabel="frequency [Hz]", ylabel="PSD of body acceleration [(m/s^2)^2/Hz]",
           title=f"Fig. {number}: body acceleration PSD, {bandwidth:g} Hz excitation, "
                 f"seed {runs['A'].meta['seed']}", xlim=(0, 20))
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    return _save(fig, path)


def fig_observer(result, bandwidth: float, path: Path, number: int, seconds: float = 4.0) -> Path:
    t = result.series["t"]
    keep = t <= t[0] + seconds
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(t[keep], result.series["road"][keep] * 1e3, "k-", label="true road input w")
    ax.plot(t[keep], result.series["road_hat"][keep] * 1e3, "tab:green", label="observer w_hat")
    ax.set(xlabel="time [s]", ylabel="road input [mm]",
           title=f"Fig. {number}: observer estimate, Method D, {bandwidth:g} Hz")
    ax.grid(alpha=0.3)
    ax.legend()
    return _save(fig, path)


def paper_figures(outdir: str | Path, reproduce_result: dict, params: RigParams) -> list[Path]:
    """Write Figs. 2-9 for a :func:`onewheel_mj.experiments.reproduce.reproduce` result."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    written = [
        fig_actuator_step(params, outdir / "fig2_actuator_step.png"),
        fig_bode(params, outdir / "fig3_bode.png"),
        fig_spring(params, outdir / "fig4_spring.png"),
        fig_membership(outdir / "fig5_membership.png"),
    ]
    for key, runs in reproduce_result.get("_runs", {}).items():
        bw = float(key)
        psd_no, obs_no = (6, 7) if abs(bw - 5.0) < 1e-9 else (8, 9)
        written.append(fig_psd(runs, bw, outdir / f"fig{psd_no}_psd_{key}hz.png", psd_no))
        if "D" in runs and np.any(np.isfinite(runs["D"].series["road_hat"])):
            written.append(fig_observer(runs["D"], bw, outdir / f"fig{obs_no}_observer_{key}hz.png",
                                        obs_no))
    return written
