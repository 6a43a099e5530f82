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

from onewheel_mj.experiments import spectra, stats
from onewheel_mj.experiments.batch import (
    Progress,
    StudyFailed,
    check_seeds,
    for_method,
    per_seed,
    run_groups,
    statistics,
)
from onewheel_mj.experiments.calibration import calibrate
from onewheel_mj.experiments.limits import limit_counts
from onewheel_mj.experiments.records import seed_values
from onewheel_mj.metrics import RESULT_KEYS
from onewheel_mj.runner import check
from onewheel_mj.spec import RandomExcitation, RunSpec

PAPER_METHODS = ("A", "B", "C", "D")
DEFAULT_SEEDS = 16  # one record's RMS body_acc scatters ~17%: 16 seeds give a ~4% standard error
NYQUIST = 50.0  # Hz, of the 10 ms record


def check_bandwidths(bandwidths) -> list[float]:
    """The bandwidths as floats, each checked as the random excitation checks it."""
    return [float(RandomExcitation(bandwidth=bw).bandwidth) for bw in bandwidths]


def reproduce(
    spec: RunSpec | None = None,
    bandwidths=(5.0, 2.5),
    seeds: int | list[int] = DEFAULT_SEEDS,
    methods=PAPER_METHODS,
    options: dict | None = None,
    progress: Progress | None = None,
    keep_series: bool = False,
    jobs: int = 1,
) -> dict:
    """Run the experiment on the rig of ``spec`` (its controller and bandwidth are set here);
    return the JSON-ready result.

    ``options`` are controller options for every method that takes them.

    Returns
    -------
    dict
        ``{"<bandwidth>": {"<method>": {"body_acc": mean, ..., "J": mean, "spread": {...},
        "stderr": {...}, "ratio_to_A": {...}, "paired_body_acc_ratio": {...},
        "saturated": n, "per_seed": {"seed": [...], "body_acc": [...], ...}}},
        "calibration": {"<bandwidth>": {...}}, "meta": {...}}``;
        bandwidth keys like "5.0" and "2.5". A method whose runs diverged has
        ``{"error": message}`` instead (and ``"errors"`` lists the messages); the other
        methods' results are kept. ``"figures"`` holds, per bandwidth, what the figures
        need (mean PSD over seeds per method, the observer's record:
        :func:`.spectra.study_figures`). With ``keep_series`` the first seed's RunResult per
        method is under ``"_runs"`` (not JSON; for the plots).
    """
    spec = spec or RunSpec()
    bandwidths = check_bandwidths(bandwidths)
    seeds = check_seeds(seeds)
    methods = list(methods)
    if "A" not in methods:
        methods = ["A", *methods]
    from onewheel_mj.controllers import check_study_options, method_info

    for m in methods:
        method_info(m)  # a registered name, a plug-in or package.module:Class; else an error
    options = options or {}
    check_study_options(methods, options)
    for m in methods:  # every method's controller is built once before any run
        check(for_method(spec, m, options))
    out: dict = {"calibration": {}, "meta": {
        "seeds": seeds, "methods": methods, "options": options, "spec": spec.to_dict(),
    }}
    runs: dict = {}
    all_runs: dict = {}  # every seed's RunResult per method (keep_series; a recording)
    figures: dict = {}  # what Figs. 6-9 need, JSON-ready (spectra.study_figures)
    diverged: list[str] = []
    for bw in bandwidths:
        key = f"{bw:.1f}"
        label = f"[{bw:g} Hz] "
        at_bw = spec.replace(bandwidth=bw)
        try:
            cal = calibrate(for_method(at_bw, "A", options), seeds, progress=progress,
                            label=label, jobs=jobs)
        except StudyFailed as exc:
            out["calibration"][key] = {"error": str(exc)}
            out[key] = {m: {"error": str(exc)} for m in methods}  # same shape as a success
            diverged.append(str(exc))
            continue
        out["calibration"][key] = cal.as_dict()
        results = {"A": cal.passive_results}
        table: dict = {}
        calibrated = at_bw.replace(road_rms=cal.road_rms)
        groups = {m: [for_method(calibrated, m, options).replace(seed=s) for s in seeds]
                  for m in methods if m != "A"}  # one call: the methods share batches
        for m, outcome in run_groups(groups, progress, label, jobs=jobs).items():
            if isinstance(outcome, StudyFailed):  # keep the other methods' results
                table[m] = {"error": str(outcome)}
                diverged.append(str(outcome))
            else:
                results[m] = outcome
        for m in results:
            table[m] = _method_entry(results[m], results["A"])
        out[key] = {m: table[m] for m in methods}
        runs[key] = {m: results[m][0] for m in results}
        all_runs[key] = results
        figures[key] = spectra.study_figures(results)
    out["figures"] = figures
    if diverged:
        out["errors"] = diverged
    if keep_series:
        out["_runs"] = runs
        out["_all_runs"] = all_runs
    return out


def _method_entry(results: list, passive: list) -> dict:
    """Mean, spread, standard error, ratios to A and the paired body_acc ratio of one method."""
    mean, spread = statistics(results)
    entry = dict(mean)
    entry["spread"] = spread
    entry["stderr"] = stats.standard_errors(spread, len(results))
    entry["ratio_to_A"] = stats.ratio_of_means(mean, statistics(passive)[0], RESULT_KEYS)
    # Paired over seeds: each seed's ratio to A on the same excitation (see .stats).
    entry["paired_body_acc_ratio"] = stats.paired_ratio(per_seed(results)["body_acc"],
                                                        per_seed(passive)["body_acc"])
    entry["per_seed"] = seed_values(results)
    entry.update(limit_counts(results))  # saturated (kept), saturated_fraction, stop_hits, ...
    return entry


def public(result: dict) -> dict:
    """The JSON part of :func:`reproduce`'s result (without the series)."""
    return {k: v for k, v in result.items() if not k.startswith("_")}
