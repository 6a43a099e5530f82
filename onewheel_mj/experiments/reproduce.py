"""The paper's experiment: calibrate on Method A, run A-D on the same seeds, compare with
Tables 2 and 3.

1. calibrate the road-input amplitude at 5 Hz so that Method A's mean RMS body
   acceleration over the seeds is the paper's 0.8732 m/s^2 (Table 2);
2. run the methods on the same seeds at each bandwidth. Under the paper's protocol
   (``amplitude="kept"``, the default) the vibrator keeps the 5 Hz amplitude at 2.5 Hz and
   the controllers are unchanged: Table 3 is that robustness test (its A is 0.5166, not
   0.8732, so the paper did not recalibrate). ``amplitude="per-bandwidth"`` calibrates A to
   0.8732 at every bandwidth instead (each bandwidth then starts from the same A);
3. report mean and standard deviation over seeds, the paper's values beside ours
   (Table 2 at 5 Hz, Table 3 at 2.5 Hz), and the ratios to Method A.
"""

from __future__ import annotations

from dataclasses import dataclass

from onewheel_mj.experiments import ride, spectra, stats
from onewheel_mj.experiments.batch import (
    Progress,
    StudyFailed,
    check_seeds,
    for_method,
    per_seed,
    run_groups,
    run_seeds,
    statistics,
)
from onewheel_mj.experiments.calibration import calibrate
from onewheel_mj.experiments.limits import limit_counts
from onewheel_mj.experiments.records import seed_values
from onewheel_mj.experiments.study import Study, StudyResult, check_methods, register
from onewheel_mj.metrics import RESULT_KEYS
from onewheel_mj.params import ParameterError
from onewheel_mj.runner import check
from onewheel_mj.spec import RandomExcitation, RunSpec

PAPER_METHODS = ("A", "B", "C", "D")
DEFAULT_SEEDS = 16  # one record's RMS body_acc scatters ~17%: 16 seeds give a ~4% standard error
NYQUIST = 50.0  # Hz, of the 10 ms record
CALIBRATION_BANDWIDTH = 5.0  # Hz: Table 2's, where the paper's A is the calibration target
AMPLITUDE_PROTOCOLS = ("kept", "per-bandwidth", "given")
DEFAULT_AMPLITUDE = "kept"  # the paper's protocol for Table 3
GIVEN = object()  # the amplitude protocol "given": no calibration


def check_bandwidths(bandwidths, what: str = "--bandwidths") -> list[float]:
    """The bandwidths as floats, each checked as the random excitation checks it (a
    ParameterError naming ``what``, the option that gave them)."""
    out = []
    for bw in bandwidths:
        try:
            out.append(float(RandomExcitation(bandwidth=bw).bandwidth))
        except ParameterError as exc:
            raise ParameterError(f"{what} {bw!r}: {exc}") from None
    return out


def reproduce(
    spec: RunSpec | None = None,
    bandwidths=(5.0, 2.5),
    seeds: int | list[int] = DEFAULT_SEEDS,
    methods=PAPER_METHODS,
    options: dict | None = None,
    progress: Progress | None = None,
    keep_series: bool = False,
    jobs: int = 1,
    amplitude: str = DEFAULT_AMPLITUDE,
    changes_at: dict | None = None,
) -> dict:
    """Run the experiment on the rig of ``spec`` (its controller and bandwidth are set here);
    return the JSON-ready result (:class:`Reproduce`'s plan and execute, as a dict).

    ``options`` are controller options for every method that takes them. ``amplitude`` is
    the protocol: ``"kept"`` (calibrate once at 5 Hz and keep that amplitude at every
    bandwidth, the paper's), ``"per-bandwidth"`` (calibrate A at every bandwidth) or
    ``"given"`` (no calibration: the spec's ``road_rms`` at every bandwidth, as a fitted
    rig's). ``changes_at`` maps a bandwidth to spec changes made there only (a fitted
    rig's ``NAME@TABLE`` values).

    Returns
    -------
    dict
        ``{"<bandwidth>": {"<method>": {"body_acc": mean, ..., "J": mean, "spread": {...},
        "stderr": {...}, "ratio_to_A": {...}, "paired_body_acc_ratio": {...},
        "saturated": n, "per_seed": {"seed": [...], "body_acc": [...], ...,
        "comfort": {"a_w": [...], ...}}, "comfort": {"mean", "sd", "ratio_to_A"}}},
        "calibration": {"<bandwidth>": {...}}, "meta": {...}}``;
        bandwidth keys like "5.0" and "2.5". A method whose runs diverged has
        ``{"error": message}`` instead (and ``"errors"`` lists the messages); the other
        methods' results are kept. Under ``"kept"`` the calibration entry of a bandwidth
        other than 5 Hz has ``"kept_from": "5.0"`` and A's mean RMS z1'' there. ``"figures"``
        holds, per bandwidth, what the figures need (mean PSD over seeds per method, the
        observer's record: :func:`.spectra.study_figures`). With ``keep_series`` the first
        seed's RunResult per method is under ``"_runs"`` and every seed's under
        ``"_all_runs"`` (not JSON; for the plots and a recording).
    """
    study = Reproduce()
    result = study.execute(study.plan(spec, bandwidths=bandwidths, seeds=seeds,
                                      methods=methods, options=options,
                                      amplitude=amplitude, changes_at=changes_at),
                           progress, jobs, keep_runs=keep_series)
    return result.as_dict()


@dataclass(frozen=True)
class ReproducePlan:
    """The checked inputs of :class:`Reproduce` (see :func:`reproduce`)."""

    spec: RunSpec
    bandwidths: list[float]
    seeds: list[int]
    methods: list[str]
    options: dict
    amplitude: str
    changes_at: dict

    def spec_at(self, bw: float) -> RunSpec:
        """The spec at bandwidth ``bw``, with the changes made there only."""
        changes = next((c for b, c in self.changes_at.items() if abs(b - bw) < 1e-9), {})
        return self.spec.replace(bandwidth=bw, **changes)


@register
class Reproduce(Study):
    """The paper's experiment (module docstring); groups are the bandwidths ("5.0Hz")."""

    name = "reproduce"
    resumable = True
    marker_keys = ("calibration", "meta")
    report = "onewheel_mj.report.tables:reproduce_report"
    document = "onewheel_mj.report.documents:reproduce_document"
    figures = "onewheel_mj.report.plots:reproduce_figures"


    def plan(self, spec: RunSpec | None = None, bandwidths=(5.0, 2.5),
             seeds: int | list[int] = DEFAULT_SEEDS, methods=PAPER_METHODS,
             options: dict | None = None, amplitude: str = DEFAULT_AMPLITUDE,
             changes_at: dict | None = None) -> ReproducePlan:
        spec = spec or RunSpec()
        if amplitude not in AMPLITUDE_PROTOCOLS:
            raise ParameterError(f"amplitude protocol {amplitude!r}; choose from "
                                 f"{', '.join(AMPLITUDE_PROTOCOLS)}")
        bandwidths = check_bandwidths(bandwidths, "bandwidths")
        seeds = check_seeds(seeds)
        methods, options = check_methods(spec, methods, options, build=False)
        changes_at = {float(bw): dict(c) for bw, c in (changes_at or {}).items()}
        plan = ReproducePlan(spec, bandwidths, seeds, methods, options, amplitude, changes_at)
        for m in methods:  # every method's controller is built once before any run
            for bw in bandwidths:
                check(for_method(plan.spec_at(bw), m, options))
        return plan

    def execute(self, plan: ReproducePlan, progress: Progress | None = None, jobs: int = 1,
                keep_runs: bool = False) -> StudyResult:
        out: dict = {"calibration": {}, "meta": {
            "seeds": plan.seeds, "methods": plan.methods, "options": plan.options,
            "spec": plan.spec.to_dict(), "amplitude": plan.amplitude,
        }}
        first_runs: dict = {}  # the first seed's RunResult per method (the API's "_runs")
        all_runs: dict = {}  # every seed's RunResult per method (a recording)
        figures: dict = {}  # what Figs. 6-9 need, JSON-ready (spectra.study_figures)
        diverged: list[str] = []
        kept = _kept_calibration(plan, progress, jobs)
        for bw in plan.bandwidths:
            key = f"{bw:.1f}"
            try:
                cal, table, results = _at_bandwidth(plan, bw, kept, progress, jobs, diverged)
            except StudyFailed as exc:
                out["calibration"][key] = {"error": str(exc)}
                out[key] = {m: {"error": str(exc)} for m in plan.methods}  # a success's shape
                diverged.append(str(exc))
                continue
            out["calibration"][key] = cal
            out[key] = table
            first_runs[key] = {m: results[m][0] for m in results}
            all_runs[key] = results
            figures[key] = spectra.study_figures(results)
        out["figures"] = figures
        if diverged:
            out["errors"] = diverged
        if not keep_runs:
            return StudyResult(self, out, {}, plan.seeds)
        return StudyResult(self, out, {f"{key}Hz": runs for key, runs in all_runs.items()},
                           plan.seeds, {"_runs": first_runs, "_all_runs": all_runs})


def _kept_calibration(plan: ReproducePlan, progress, jobs: int):
    """Under ``"kept"``: the 5 Hz calibration (or the StudyFailed of its runs); under
    ``"given"``: GIVEN; else None."""
    if plan.amplitude == "given":
        return GIVEN
    if plan.amplitude != "kept":
        return None
    ref = CALIBRATION_BANDWIDTH
    label = f"[{ref:g} Hz] " if ref in plan.bandwidths else f"[{ref:g} Hz calibration] "
    try:
        return calibrate(for_method(plan.spec_at(ref), "A", plan.options),
                         plan.seeds, progress=progress, label=label, jobs=jobs)
    except StudyFailed as exc:
        return exc


def _at_bandwidth(plan: ReproducePlan, bw: float, kept, progress, jobs: int,
                  diverged: list[str]) -> tuple[dict, dict, dict]:
    """The calibration entry, the table (per method) and the runs (per method that ran) at
    one bandwidth; a method whose runs diverged has its error in the table (and in
    ``diverged``). A failed calibration raises StudyFailed."""
    label = f"[{bw:g} Hz] "
    at_bw = plan.spec_at(bw)
    if isinstance(kept, StudyFailed):
        raise kept
    cal, passive = _calibration_at(at_bw, bw, kept, plan.seeds, plan.options, progress,
                                   label, jobs)
    results = {"A": passive}
    table: dict = {}
    calibrated = at_bw.replace(road_rms=cal["road_rms"])
    groups = {m: [for_method(calibrated, m, plan.options).replace(seed=s) for s in plan.seeds]
              for m in plan.methods if m != "A"}  # one call: the methods share batches
    for m, outcome in run_groups(groups, progress, label, jobs=jobs).items():
        if isinstance(outcome, StudyFailed):  # keep the other methods' results
            table[m] = {"error": str(outcome)}
            diverged.append(str(outcome))
        else:
            results[m] = outcome
    for m in results:
        table[m] = _method_entry(results[m], results["A"])
    return cal, {m: table[m] for m in plan.methods}, results


def _calibration_at(at_bw: RunSpec, bw: float, kept, seeds: list[int], options: dict,
                    progress, label: str, jobs: int) -> tuple[dict, list]:
    """The calibration entry and Method A's runs at one bandwidth: A at the spec's own
    amplitude (``kept`` GIVEN), a fresh calibration (``kept`` None), the kept one's own
    runs at its bandwidth, or A run at the kept amplitude."""
    if kept is GIVEN:
        passive = run_seeds(for_method(at_bw, "A", options), seeds, progress, label, jobs=jobs)
        road = at_bw.excitation.road_rms
        return {"road_rms": road, "force_rms": road * at_bw.rig.support_stiffness,
                "body_acc": statistics(passive)[0]["body_acc"], "given": True,
                "method": "given (the rig's own amplitude, not calibrated)"}, passive
    if kept is None:
        cal = calibrate(for_method(at_bw, "A", options), seeds, progress=progress,
                        label=label, jobs=jobs)
        return cal.as_dict(), cal.passive_results
    if abs(bw - CALIBRATION_BANDWIDTH) < 1e-9:
        return kept.as_dict(), kept.passive_results
    passive = run_seeds(for_method(at_bw.replace(road_rms=kept.road_rms), "A", options),
                        seeds, progress, label, jobs=jobs)
    return {"road_rms": kept.road_rms, "force_rms": kept.force_rms,
            "kept_from": f"{CALIBRATION_BANDWIDTH:.1f}",
            "body_acc": statistics(passive)[0]["body_acc"],
            "method": f"the amplitude calibrated at {CALIBRATION_BANDWIDTH:g} Hz, kept (the "
                      f"paper's protocol for Table 3)"}, passive


def _method_entry(results: list, passive: list) -> dict:
    """Mean, spread, standard error, ratios to A and the paired body_acc ratio of one
    method; its per-seed values, ride comfort and road holding, and limit counts."""
    mean, spread = statistics(results)
    entry = dict(mean)
    entry["spread"] = spread
    entry["stderr"] = stats.standard_errors(spread, len(results))
    entry["ratio_to_A"] = stats.ratio_of_means(mean, statistics(passive)[0], RESULT_KEYS)
    # Paired over seeds: each seed's ratio to A on the same excitation (see .stats).
    entry["paired_body_acc_ratio"] = stats.paired_ratio(per_seed(results)["body_acc"],
                                                        per_seed(passive)["body_acc"])
    entry["per_seed"] = seed_values(results)
    # Ride comfort and road holding: mean, sd and the paired ratio to A (see .ride).
    entry["comfort"] = ride.summary(entry["per_seed"]["comfort"], ride.seed_comfort(passive))
    entry.update(limit_counts(results))  # saturated (kept), saturated_fraction, stop_hits, ...
    return entry


def public(result: dict) -> dict:
    """The JSON part of :func:`reproduce`'s result (without the series)."""
    return {k: v for k, v in result.items() if not k.startswith("_")}
