"""The paper's experiment: calibrate on Method A, run A-D on the same seeds, compare with Table 2.

For each bandwidth:

1. calibrate the road-input amplitude so that Method A's mean RMS body
   acceleration over the seeds is the paper's 0.8732 m/s^2 (the same procedure
   at 2.5 Hz, for which the paper publishes no table);
2. run the other methods on the same seeds and amplitude;
3. report mean and standard deviation over seeds, the paper's values beside
   ours (5 Hz), and the ratios to Method A.
"""

from __future__ import annotations

import math

import numpy as np

from onewheel_mj.experiments.batch import Progress, check_seeds, run_seeds, statistics
from onewheel_mj.experiments.calibration import calibrate
from onewheel_mj.metrics import RESULT_KEYS
from onewheel_mj.paper import paper_table
from onewheel_mj.params import ParameterError
from onewheel_mj.report.tables import format_comparison, format_findings

PAPER_METHODS = ("A", "B", "C", "D")
DEFAULT_SEEDS = 16  # one record's RMS body_acc scatters ~17%: 16 seeds give a ~4% standard error
NYQUIST = 50.0  # Hz, of the 10 ms record


def check_bandwidths(bandwidths) -> list[float]:
    out = []
    for bw in bandwidths:
        if not (isinstance(bw, int | float) and math.isfinite(bw) and 0 < bw < NYQUIST):
            raise ParameterError(
                f"bandwidth must be > 0 and below the record's Nyquist frequency "
                f"{NYQUIST:g} Hz, got {bw!r}"
            )
        out.append(float(bw))
    return out


def reproduce(
    bandwidths=(5.0, 2.5),
    seeds: int | list[int] = DEFAULT_SEEDS,
    methods=PAPER_METHODS,
    progress: Progress | None = None,
    keep_series: bool = False,
    **run_kwargs,
) -> dict:
    """Run the experiment; return the JSON-ready result.

    Returns
    -------
    dict
        ``{"<bandwidth>": {"<method>": {"body_acc": mean, ..., "J": mean, "spread": {...},
        "stderr": {...}, "ratio_to_A": {...}, "saturated": n}}, "calibration": {"<bandwidth>":
        {...}}, "meta": {...}}``; bandwidth keys like "5.0" and "2.5". With
        ``keep_series`` the first seed's RunResult per method is under ``"_runs"``
        (not JSON; for the plots).
    """
    bandwidths = check_bandwidths(bandwidths)
    seeds = check_seeds(seeds)
    methods = list(methods)
    if "A" not in methods:
        methods = ["A", *methods]
    from onewheel_mj.controllers import METHODS

    for m in methods:
        if m not in METHODS:
            raise ParameterError(f"unknown method {m!r}; choose from {', '.join(METHODS)}")
    out: dict = {"calibration": {}, "meta": {
        "seeds": seeds, "methods": methods,
        "run_options": {k: v for k, v in run_kwargs.items() if k not in ("params",)},
    }}
    runs: dict = {}
    reports = []
    for bw in bandwidths:
        key = f"{bw:.1f}"
        label = f"[{bw:g} Hz] "
        cal = calibrate(seeds, progress=progress, label=label, bandwidth=bw, **run_kwargs)
        out["calibration"][key] = cal.as_dict()
        results = {"A": cal.passive_results}
        for m in methods:
            if m == "A":
                continue
            results[m] = run_seeds(m, seeds, progress, label, bandwidth=bw,
                                   road_rms=cal.road_rms, **run_kwargs)
        mean, spread = {}, {}
        table: dict = {}
        for m in methods:
            mean[m], spread[m] = statistics(results[m])
            n = len(results[m])
            entry = dict(mean[m])
            entry["spread"] = spread[m]
            entry["stderr"] = {k: v / math.sqrt(n) for k, v in spread[m].items()}
            entry["ratio_to_A"] = {
                k: (mean[m][k] / mean["A"][k] if mean["A"][k] else None)
                for k in RESULT_KEYS
            }
            # Paired over seeds: each seed's ratio to A on the same excitation. Much less
            # noisy than the ratio of means, whose numerator and denominator both scatter ~17%.
            paired = np.array([r.rms["body_acc"] / a.rms["body_acc"]
                               for r, a in zip(results[m], results["A"], strict=True)])
            entry["paired_body_acc_ratio"] = {
                "mean": float(paired.mean()),
                "stderr": float(paired.std(ddof=1) / math.sqrt(n)) if n > 1 else 0.0,
            }
            entry["saturated"] = int(sum(r.saturated for r in results[m]))
            table[m] = entry
        out[key] = table
        runs[key] = {m: results[m][0] for m in methods}
        title = (f"{bw:g} Hz band-limited excitation, {len(seeds)} seeds, road RMS "
                 f"{cal.road_rms * 1e3:.4f} mm (fe RMS {cal.force_rms:.1f} N), calibrated on "
                 f"A to {cal.body_acc:.4f} m/s^2 in {cal.iterations} iterations")
        report = format_comparison(methods, mean, spread, paper_table(bw), title)
        paired = {m: table[m]["paired_body_acc_ratio"] for m in methods}
        if paper_table(bw):
            report += "\n\n" + format_findings(methods, mean, paper_table(bw), paired)
        reports.append(report)
    out["_report"] = "\n\n".join(reports)
    if keep_series:
        out["_runs"] = runs
    return out


def public(result: dict) -> dict:
    """The JSON part of :func:`reproduce`'s result (without the report text and series)."""
    return {k: v for k, v in result.items() if not k.startswith("_")}
