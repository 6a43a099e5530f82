"""``montecarlo``: how robust a method is to the rig it meets. Rigs are sampled from declared
variations (``body_mass=+-10%``, ``actuator.dead_time=20..50ms``, ``friction_level=0..5``:
uniform, independent), and the method and the passive rig run on each, on the same seeds
(common random numbers), giving the distribution of J and of its ratio to passive, and of
the ISO 2631-1 Wk-weighted a_w and its ratio (the other comfort and road holding means of
:data:`.ride.TABLE_KEYS` are kept per sample).

The amplitude is calibrated once on A at the nominal spec (a property of the vibrator, as in
``sweep``) unless the spec's is to be used as it is; it is then the same for every sample. A
variation of zero width gives the nominal value exactly, so a zero variation is the nominal
run (tested). Quantiles are of the per-sample means over seeds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from onewheel_mj.errors import ParameterError, check_count
from onewheel_mj.experiments import ride
from onewheel_mj.experiments.batch import (
    Progress,
    RunSummary,
    StudyFailed,
    check_seeds,
    for_method,
    run_specs,
)
from onewheel_mj.experiments.calibration import calibrate
from onewheel_mj.experiments.fit.ranges import Unknown, parse_variation
from onewheel_mj.experiments.study import Study, StudyResult, check_methods, register
from onewheel_mj.runner import check
from onewheel_mj.spec import RunSpec

SCHEMA = "onewheel-mj/montecarlo"
VERSION = 1
QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)
DEFAULT_SAMPLES = 32
MAX_SAMPLES = 100_000  # rigs; the study keeps a row per rig
DEFAULT_SEEDS = 4
SUMMARY_KEYS = ("J", "ratio_to_passive", "a_w", "a_w_ratio_to_passive")


def check_variations(texts, spec: RunSpec, methods: list[str],
                     options: dict | None = None) -> list[Unknown]:
    """The variations, each checked at both ends for every method before any run."""
    if not texts:
        raise ParameterError("--vary needs at least one NAME=+-X% or NAME=LOW..HIGH")
    out = [v if isinstance(v, Unknown) else parse_variation(
        v, for_method(spec, methods[0], options)) for v in texts]
    paths = [v.path for v in out]
    if len(set(paths)) != len(paths):
        raise ParameterError(f"--vary sets {sorted(p for p in paths if paths.count(p) > 1)[0]} "
                             f"twice")
    for v in out:
        if v.path in ("seed", "backend", "controller", "controller.name"):
            raise ParameterError(f"--vary {v.name}: {v.path} cannot be varied")
        _check_taken(v, methods[0])
        for method in methods:
            for value in (v.value(0.0), v.value(1.0)):  # an integer field's as integers
                try:
                    check(_apply(for_method(spec, method, options), [v], {v.name: value}))
                except ParameterError as exc:
                    raise ParameterError(f"--vary {v.name}={value:g}: {exc}") from None
    return out


def _check_taken(variation: Unknown, method: str) -> None:
    """A controller option varied must be one the studied method takes (the passive
    reference ignores it); else it would be sampled and never used."""
    from onewheel_mj.experiments.fit.objective import takes

    if variation.path.startswith("controller."):
        key = variation.path.split(".", 1)[1]
        if not takes(method, key):
            raise ParameterError(f"--vary {variation.name}: method {method} has no option "
                                 f"{key!r}, so varying it would change nothing")


def _apply(spec: RunSpec, variations: list[Unknown], values: dict) -> RunSpec:
    from onewheel_mj.experiments.fit.objective import takes

    changes = {}
    for v in variations:
        if v.path.startswith("controller.") and not takes(spec.method,
                                                           v.path.split(".", 1)[1]):
            continue
        changes[v.path] = values[v.name]
    return spec.replace(**changes) if changes else spec


def montecarlo(
    spec: RunSpec | None = None,
    method: str = "D",
    vary=(),
    samples: int = DEFAULT_SAMPLES,
    seeds: int | list[int] = DEFAULT_SEEDS,
    sample_seed: int = 0,
    calibrate_amplitude: bool = True,
    progress: Progress | None = None,
    jobs: int = 1,
    options: dict | None = None,
) -> dict:
    """Sample ``samples`` rigs from ``vary``; run ``method`` and A on each over ``seeds``;
    return the JSON-ready result ``{"nominal", "samples": [...], "summary": {"J": {...},
    "ratio_to_passive": {...}}, ...}`` (:class:`MonteCarlo`'s plan and execute).
    ``options`` are the method's controller options."""
    study = MonteCarlo()
    plan = study.plan(spec, method=method, vary=vary, samples=samples, seeds=seeds,
                      sample_seed=sample_seed, calibrate_amplitude=calibrate_amplitude,
                      options=options)
    return study.execute(plan, progress, jobs).data


@dataclass(frozen=True)
class MonteCarloPlan:
    """The checked inputs of :class:`MonteCarlo` (see :func:`montecarlo`)."""

    spec: RunSpec
    method: str
    methods: list[str]
    variations: list
    samples: int
    seeds: list[int]
    sample_seed: int
    calibrate_amplitude: bool
    options: dict


@register
class MonteCarlo(Study):
    """J and its ratio to passive over sampled rigs (module docstring)."""

    name = "montecarlo"
    resumable = True
    report = "onewheel_mj.report.fit_tables:format_montecarlo"
    document = "onewheel_mj.experiments.study:as_written"
    figures = "onewheel_mj.report.fit_plots:montecarlo_figures"

    def plan(self, spec: RunSpec | None = None, method: str = "D", vary=(),
             samples: int = DEFAULT_SAMPLES, seeds: int | list[int] = DEFAULT_SEEDS,
             sample_seed: int = 0, calibrate_amplitude: bool = True,
             options: dict | None = None) -> MonteCarloPlan:
        from onewheel_mj.controllers import method_info

        spec = spec or RunSpec()
        method_info(method)  # a registered name, a plug-in, module:Class or policy:FILE
        check_count("--samples", samples, MAX_SAMPLES,
                    " (each sample is a rig run on every seed; split a larger study)")
        seeds = check_seeds(seeds)
        methods, options = check_methods(spec, [method] if method == "A" else [method, "A"],
                                         options, reference=None, build=False)
        variations = check_variations(vary, spec, methods, options)
        return MonteCarloPlan(spec, method, methods, variations, samples, seeds, sample_seed,
                              calibrate_amplitude, options)

    def execute(self, plan: MonteCarloPlan, progress: Progress | None = None, jobs: int = 1,
                keep_runs: bool = False) -> StudyResult:
        spec, variations, seeds = plan.spec, plan.variations, plan.seeds
        road_rms = spec.excitation.road_rms
        if plan.calibrate_amplitude:
            road_rms = calibrate(for_method(spec, "A"), seeds, progress=progress,
                                 label="[calibration] ", jobs=jobs).road_rms
        base = spec.replace(road_rms=road_rms)
        rng = np.random.default_rng(plan.sample_seed)
        draws = [{v.name: v.sample(u) for v, u in zip(variations, rng.random(len(variations)),
                                                     strict=True)} for _ in range(plan.samples)]
        nominal = _evaluate(base, variations, [None], plan.methods, seeds, plan.options,
                            progress, jobs)[0]
        rows = _evaluate(base, variations, draws, plan.methods, seeds, plan.options, progress,
                         jobs)
        for row, params in zip(rows, draws, strict=True):
            row["params"] = params
        return StudyResult(self, {
            "schema": SCHEMA, "version": VERSION, "method": plan.method,
            "vary": {v.name: [v.low, v.high] for v in variations},
            "seeds": seeds, "sample_seed": plan.sample_seed, "road_rms": road_rms,
            "options": plan.options,
            "nominal": nominal, "samples": rows, "summary": summary(rows, nominal),
            "spec": base.to_dict()}, {}, seeds)


def _evaluate(base, variations, draws, methods, seeds, options, progress,
              jobs) -> list[dict]:
    """Mean J (and body_acc, and the ride comfort and road holding values of
    :data:`.ride.TABLE_KEYS`) over seeds of each method on each drawn rig (None: nominal),
    all in one :func:`run_specs` call; a sample whose runs diverge is run again alone and
    marked with its error."""
    specs, labels = [], []
    for k, draw in enumerate(draws):
        for method in methods:
            spec = for_method(base, method, options)
            spec = spec if draw is None else _apply(spec, variations, draw)
            specs.extend(spec.replace(seed=s) for s in seeds)
            labels.extend([f"[{'nominal' if draw is None else f'sample {k + 1}'}] "] * len(seeds))
    try:
        runs = run_specs(specs, progress, labels, jobs, keep=RunSummary.of)  # no series
    except StudyFailed as exc:
        if len(draws) == 1:
            return [{"error": str(exc)}]
        return [_evaluate(base, variations, [d], methods, seeds, options, progress, jobs)[0]
                for d in draws]
    n, out = len(seeds), []
    for k in range(len(draws)):
        row = {}
        for j in range(len(methods)):
            chunk = runs[(k * len(methods) + j) * n:(k * len(methods) + j + 1) * n]
            key = "method" if j == 0 else "passive"
            row[key] = {"J": float(np.mean([r.rms["J"] for r in chunk])),
                        "body_acc": float(np.mean([r.rms["body_acc"] for r in chunk])),
                        **ride.means(chunk, ride.TABLE_KEYS)}
        if "passive" not in row:
            row["passive"] = row["method"]
        row["J"] = row["method"]["J"]
        row["ratio_to_passive"] = row["J"] / row["passive"]["J"]
        row["a_w"] = row["method"]["a_w"]
        row["a_w_ratio_to_passive"] = row["a_w"] / row["passive"]["a_w"]
        out.append(row)
    return out


def _distribution(values: list[float]) -> dict:
    v = np.asarray(values, dtype=float)
    return {"mean": float(v.mean()), "min": float(v.min()), "worst": float(v.max()),
            "quantiles": {f"{q:g}": float(np.quantile(v, q)) for q in QUANTILES}}


def summary(rows: list[dict], nominal: dict) -> dict:
    """Quantiles, mean and worst case (the largest) of J and of the ratio to passive, and of
    the Wk-weighted a_w and its ratio to passive, over the samples that ran; the worst
    sample's parameters."""
    ok = [r for r in rows if "error" not in r]
    out: dict = {"samples": len(rows), "failed": len(rows) - len(ok)}
    if not ok:
        return out
    for key in SUMMARY_KEYS:
        out[key] = _distribution([r[key] for r in ok])
        worst = max(ok, key=lambda r: r[key])
        out[key]["worst_params"] = worst["params"]
        if "error" not in nominal and math.isfinite(nominal[key]):
            out[key]["nominal"] = nominal[key]
    return out
