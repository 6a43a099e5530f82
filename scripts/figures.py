"""Regenerate every figure the documentation shows, from the code (issue 21).

    python scripts/figures.py                 # all of them (about two minutes on 2 cores)
    python scripts/figures.py --only rig.png img/comfort-wk.png
    python scripts/figures.py --list          # what each image is and what makes it

:data:`FIGURES` maps each image's path under ``docs/`` to the function that draws it;
``tests/test_doc_figures.py`` checks that every image a page (or the README) references
exists, is a PNG under :data:`MAX_BYTES`, and is listed here. The docs build does not run
this script: the images are committed. Figures come from the project's own commands
(``onewheel render``, ``onewheel plot`` on a committed result, the tutorial's study run as
the page writes it) or from its functions (the comfort weighting), never from numbers
typed here. Each is shrunk to at most :data:`MAX_WIDTH` pixels and a 256-colour palette,
and written atomically.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
REPRODUCE_JSON = DOCS / "results" / "reproduce.json"
FREQRESP_JSON = DOCS / "results" / "freqresp.json"
COMPARE_JSON = DOCS / "results" / "compare.json"
FIT_JSON = ROOT / "rigs" / "fitted-2026-12.json"
TUTORIAL = DOCS / "tutorial.md"
MAX_BYTES = 200_000  # per image
MAX_WIDTH = 1200  # pixels


@dataclass(frozen=True)
class Figure:
    """One image of the docs: where it goes (under ``docs/``), what it shows, its maker."""

    path: str
    what: str
    make: Callable[[Path], None]  # writes the full-size PNG to the given path


FIGURES: dict[str, Figure] = {}


def figure(path: str, what: str):
    """Register the decorated function as the maker of ``docs/PATH``."""
    def register(make: Callable[[Path], None]) -> Callable[[Path], None]:
        FIGURES[path] = Figure(path, what, make)
        return make
    return register


def _onewheel(*args: str, cwd: Path | None = None) -> None:
    """Run ``onewheel ARGS`` (this interpreter's) quietly; its failure stops the script."""
    cli = Path(sys.executable).with_name("onewheel")
    subprocess.run([str(cli), *args], check=True, cwd=cwd, stdout=subprocess.DEVNULL)


def _plot_of(result: Path, name: str, out: Path) -> None:
    """Figure ``name`` of ``onewheel plot RESULT``, redrawn from the JSON, moved to ``out``."""
    with tempfile.TemporaryDirectory() as tmp:
        _onewheel("plot", str(result), "--plots", tmp)
        os.replace(Path(tmp) / name, out)


@figure("rig.png", "the rig rendered by MuJoCo: Method D at its largest suspension "
        "deflection, displacements x20 (onewheel render)")
def rig(out: Path) -> None:
    _onewheel("render", "--out", str(out), "--method", "D", "--width", "800", "--height", "600")


@figure("img/rerun-viewer.png", "the Rerun viewer on a 4 s Method D run (onewheel run "
        "--rerun-save), captured headless: rerun FILE --screenshot-to under Xvfb "
        "(needs xvfb-run and Mesa's Vulkan: apt-get install xvfb mesa-vulkan-drivers)")
def rerun_viewer(out: Path) -> None:
    import shutil

    if shutil.which("xvfb-run") is None:
        raise SystemExit("img/rerun-viewer.png needs xvfb-run: apt-get install xvfb "
                         "mesa-vulkan-drivers")
    viewer = Path(sys.executable).with_name("rerun")
    with tempfile.TemporaryDirectory() as tmp:
        recording = Path(tmp) / "run.rrd"
        _onewheel("run", "--method", "D", "--duration", "4", "--quiet",
                  "--rerun-save", str(recording))
        subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1600x1000x24", str(viewer),
                        str(recording), "--window-size", "1600x1000", "--screenshot-to",
                        str(out)], check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL, timeout=300)


@figure("img/reproduce-table2-psd.png", "Fig. 6 of the committed reproduce result "
        "(docs/results/reproduce.json): body-acceleration PSD at 5 Hz, A-D, 16 seeds")
def reproduce_psd(out: Path) -> None:
    _plot_of(REPRODUCE_JSON, "fig6_psd_5.0hz.png", out)


@figure("img/reproduce-bode.png", "Fig. 3: Bode plot of the actuator Ga and of Ga Gc "
        "(onewheel plot on docs/results/reproduce.json; analytic, no run)")
def reproduce_bode(out: Path) -> None:
    _plot_of(REPRODUCE_JSON, "fig3_bode.png", out)


@figure("img/freqresp.png", "frequency responses of A-D (random H1 estimate, sine sweep, "
        "the linearised passive model), onewheel plot on docs/results/freqresp.json")
def freqresp(out: Path) -> None:
    _plot_of(FREQRESP_JSON, "freqresp.png", out)


ROUND5_OUTPUTS = ("2 C/B body_disp", "2 C/B susp_defl", "3 C/B body_disp", "3 C/B force",
                  "3 D/C body_disp", "3 D/C susp_defl", "2 B body_disp", "3 C force")


@figure("img/fit-round5-sobol.png", "issue 19, round five: the local screen's total Sobol "
        "indices on the cells and ratios the fits miss (docs/fit-2026-12e-screen.json)")
def round5_sobol(out: Path) -> None:
    import json

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    sobol = json.loads((DOCS / "fit-2026-12e-screen.json").read_text())["sobol"]
    names = sobol["unknowns"]
    st = np.array([[sobol["indices"][o][n]["ST"] for n in names] for o in ROUND5_OUTPUTS])
    fig, ax = plt.subplots(figsize=(11, 4.2))
    image = ax.imshow(st, cmap="viridis", vmin=0, aspect="auto")
    ax.set_xticks(range(len(names)),
                  [n.removeprefix("controller.").removeprefix("actuator.") for n in names],
                  rotation=60, ha="right", fontsize=8)
    ax.set_yticks(range(len(ROUND5_OUTPUTS)), ROUND5_OUTPUTS, fontsize=8)
    for (r, c), value in np.ndenumerate(st):
        if value >= 0.1:
            ax.text(c, r, f"{value:.2f}", ha="center", va="center", fontsize=6,
                    color="black" if value > 0.6 * st.max() else "white")
    fig.colorbar(image, ax=ax, label="total Sobol index ST")
    ax.set_title(f"Round five's local screen: ST on the missed cells and ratios "
                 f"({sobol['samples']} base samples; wide intervals, see the JSON)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=150)
    plt.close(fig)


@figure("img/compare-j-vs-friction.png", "J and the z1'' ratio to A against guide friction, "
        "Coulomb and contact, A-D (onewheel plot on docs/results/compare.json)")
def compare_j(out: Path) -> None:
    _plot_of(COMPARE_JSON, "compare_J_vs_friction.png", out)


@figure("img/compare-psd-A.png", "PSD of body acceleration of Method A per compare variant "
        "(the ODEs, the rig without friction, Coulomb and contact; onewheel plot on "
        "docs/results/compare.json)")
def compare_psd(out: Path) -> None:
    _plot_of(COMPARE_JSON, "compare_psd_A.png", out)


@figure("img/reproduce-bars.png", "RMS body acceleration per method, ours (mean and "
        "standard deviation over seeds) beside the paper's Tables 2 and 3, from "
        "docs/results/reproduce.json")
def reproduce_bars(out: Path) -> None:
    import json

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from onewheel_mj.paper import TABLE2_5HZ as TABLE2
    from onewheel_mj.paper import TABLE3_2_5HZ as TABLE3
    from onewheel_mj.report.style import method_color, save_figure

    study = json.loads(REPRODUCE_JSON.read_text())
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    for ax, band, paper, name in ((axes[0], "5.0", TABLE2, "Table 2"),
                                  (axes[1], "2.5", TABLE3, "Table 3")):
        methods = [m for m in study[band] if m in paper]
        x = range(len(methods))
        ours = [study[band][m]["body_acc"] for m in methods]
        spread = [study[band][m]["spread"]["body_acc"] for m in methods]
        ax.bar([i - 0.2 for i in x], ours, 0.4, yerr=spread, capsize=3, label="ours",
               color=[method_color(m) for m in methods])
        ax.bar([i + 0.2 for i in x], [paper[m]["body_acc"] for m in methods], 0.4,
               label="paper", color="white", edgecolor=[method_color(m) for m in methods],
               hatch="//")
        ax.set_xticks(list(x), methods)
        ax.set_title(f"{float(band):g} Hz: {name}, {len(study['seeds'])} seeds")
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("RMS body acceleration z1'' [m/s\N{SUPERSCRIPT TWO}]")
    axes[1].legend(title="filled: ours (+- sd over seeds)\nhatched: paper", fontsize=8,
                   title_fontsize=8)
    save_figure(fig, out)


@figure("img/fit-2026-12-residuals.png", "the December 2026 fit's log residual of every "
        "cell, one heat map per table (fit --plots' fit_residuals, from rigs/fitted-2026-12.json)")
def fit_residuals(out: Path) -> None:
    import json

    from onewheel_mj.report import fit_plots

    fit_plots._residuals(out, json.loads(FIT_JSON.read_text())["tables"])  # fit --plots' own


@figure("img/policy-training.png", "the learned baselines: SAC's, TD3's and PPO's training "
        "curves, and J over passive of every method and policy at both bandwidths "
        "(docs/results/policy-baseline*.json, scripts/compare_policy.py)")
def policy_training(out: Path) -> None:
    import json

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from onewheel_mj.report.style import save_figure

    studies = [json.loads((DOCS / "results" / f"policy-baseline{suffix}.json").read_text())
               for suffix in ("", "-td3", "-ppo")]
    colours = {"sac": "tab:red", "td3": "tab:purple", "ppo": "tab:orange"}
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4),
                                      gridspec_kw={"width_ratios": [1.2, 1]})
    for study in studies:
        algo = study["policy"]["trained_on"]["algo"]
        curve = [p for p in study["policy"]["curve"] if p["J"] is not None]
        left.semilogy(np.array([p["steps"] for p in curve]) / 1e6, [p["J"] for p in curve],
                      color=colours[algo], lw=1.2,
                      label=f"{algo.upper()}, {study['policy']['trained_on']['wall_s'] / 60:.0f}"
                            f" min")
    at5 = studies[0]["bandwidths"]["5"]
    for method, colour, style in (("A", "tab:gray", ":"), ("D", "tab:blue", "--"),
                                  ("lqr", "tab:green", "--")):
        left.axhline(at5[method]["J"], color=colour, ls=style, lw=2 if style == ":" else 1,
                     label=f"{method} ({studies[0]['seeds']} seeds)")
    left.set(xlabel="environment steps [millions]", ylabel="J over an episode [-]",
             title="Training on Random5Hz-v0 (exploring; mean of the last 20 episodes)")
    left.grid(alpha=0.3, which="both")
    left.legend(fontsize=7, ncol=2)
    methods = [m for m in at5 if m != "policy"]
    labels = methods + [s["policy"]["trained_on"]["algo"].upper() for s in studies]
    x = np.arange(len(labels))
    for offset, bandwidth, colour in ((-0.2, "5", "tab:red"), (0.2, "2.5", "tab:orange")):
        values = [studies[0]["bandwidths"][bandwidth][m]["J_ratio"] for m in methods]
        values += [s["bandwidths"][bandwidth]["policy"]["J_ratio"] for s in studies]
        right.bar(x + offset, values, 0.4, color=colour, label=f"{bandwidth} Hz")
    right.axhline(1.0, color="k", lw=0.8)
    right.set_xticks(x, labels, fontsize=8)
    right.set(ylabel="J / J of A (passive)", title="Trained at 5 Hz, run unchanged at 2.5 Hz")
    right.grid(alpha=0.3, axis="y")
    right.legend(fontsize=8)
    save_figure(fig, out)


@figure("img/comfort-wk.png", "the ISO 2631-1 Wk weighting's magnitude, as "
        "onewheel_mj.comfort applies it (analog, and the digital filter of a 100 Hz record)")
def comfort_weighting(out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from scipy import signal

    from onewheel_mj import comfort
    from onewheel_mj.report.style import save_figure

    f = np.logspace(-1, np.log10(49), 400)
    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    ax.loglog(f, np.abs(comfort.analog_response(f)), "k-", lw=1.6,
              label="Wk, analog (ISO 2631-1 Annex A)")
    rate = 100.0 * comfort.OVERSAMPLE  # a 100 Hz record, interpolated before the filter
    _, h = signal.sosfreqz(comfort.weighting_sos(rate), worN=f, fs=rate)
    ax.loglog(f, np.abs(h), color="tab:red", ls="--", lw=1.2,
              label=f"as applied: a 100 Hz record interpolated x{comfort.OVERSAMPLE}, "
                    "bilinear, prewarped")
    ax.axvspan(0.5, 80, color="0.9", zorder=0, label="ISO 2631-1's band, 0.5-80 Hz")
    ax.set(xlabel="frequency [Hz]", ylabel="|Wk| [-]", ylim=(0.02, 1.5),
           title="The Wk weighting of a_w, VDV and MTVV")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    save_figure(fig, out)


def _tutorial_pieces(page: Path = TUTORIAL) -> tuple[str, str, list[str]]:
    """The tutorial's controller module (its ``title="mycontrol.py"`` block), that file's
    name, and the words of its ``onewheel reproduce`` command, as the page writes them."""
    import shlex

    text = page.read_text()
    module = re.search(r'```python title="([^"]+)"\n(.*?)\n```', text, re.S)
    command = re.search(r"```bash\n(onewheel reproduce .*?)\n```", text, re.S)
    if not module or not command:
        raise SystemExit(f"{page}: no controller module or reproduce command found")
    words = shlex.split(re.sub(r"\\\n\s*", " ", command.group(1)))
    return module.group(2) + "\n", module.group(1), words


@figure("img/tutorial-psd-5hz.png", "Fig. 6 of the tutorial's study: the tutorial's "
        "controller beside A-D, 2 seeds of 2 s (its commands, taken from docs/tutorial.md)")
def tutorial_psd(out: Path) -> None:
    code, filename, words = _tutorial_pieces()
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / filename).write_text(code)
        _onewheel(*words[1:], "--quiet", cwd=Path(tmp))
        plots = words[words.index("--plots") + 1]
        os.replace(Path(tmp) / plots / "fig6_psd_5.0hz.png", out)


def shrink(path: Path, max_width: int = MAX_WIDTH) -> int:
    """Downscale ``path`` to at most ``max_width`` pixels wide and a 256-colour palette, in
    place (atomically); returns its size in bytes."""
    from PIL import Image

    with Image.open(path) as image:
        image = image.convert("RGB")
        if image.width > max_width:
            height = round(image.height * max_width / image.width)
            image = image.resize((max_width, height), Image.Resampling.LANCZOS)
        small = image.quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    tmp = path.with_name(f".{path.name}.tmp")
    small.save(tmp, format="PNG", optimize=True)
    os.replace(tmp, path)
    return path.stat().st_size


def make(name: str) -> int:
    """Draw figure ``name`` into ``docs/``, shrunk; returns its size in bytes."""
    target = DOCS / name
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        full = Path(tmp) / target.name
        FIGURES[name].make(full)
        size = shrink(full)
        if size > MAX_BYTES:
            raise SystemExit(f"{name}: {size} bytes, over the {MAX_BYTES} limit")
        staged = target.with_name(f".{target.name}.tmp")  # same directory: the rename is atomic
        staged.write_bytes(full.read_bytes())
        os.replace(staged, target)
    return size


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", metavar="PATH", help="these images only")
    parser.add_argument("--list", action="store_true", help="list the images and stop")
    args = parser.parse_args(argv)
    if args.list:
        for fig in FIGURES.values():
            print(f"docs/{fig.path}: {fig.what}")
        return 0
    unknown = sorted(set(args.only or ()) - set(FIGURES))
    if unknown:
        print(f"--only: no figure {unknown[0]!r} (known: {', '.join(FIGURES)})", file=sys.stderr)
        return 2
    for name in args.only or FIGURES:
        print(f"docs/{name}: {make(name) / 1000:.0f} kB", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
