"""The friction study itself: :func:`compare` runs every method through every variant on the
same seeds (one :func:`~onewheel_mj.experiments.batch.run_specs` call) and summarises them;
``calibrate=True`` adds the calibrated view. See :mod:`onewheel_mj.experiments.compare`."""

from __future__ import annotations

import time as wallclock
from dataclasses import dataclass

from onewheel_mj.experiments import ride, stats
from onewheel_mj.experiments.batch import (
    Progress,
    check_seeds,
    for_method,
    per_seed,
    run_specs,
    statistics,
)
from onewheel_mj.experiments.compare.measures import (
    HOLDING_RATIO,
    STICK_THRESHOLD,
    contact_vs_coulomb,
    summarise,
)
from onewheel_mj.experiments.compare.ranking import FRICTIONLESS, ranking
from onewheel_mj.experiments.compare.variants import (
    DEFAULT_LEVELS,
    DEFAULT_MU,
    Variant,
    check_number,
    check_solver,
    make_variants,
    variant_spec,
)
from onewheel_mj.experiments.records import seed_values
from onewheel_mj.experiments.spectra import psd_over_seeds
from onewheel_mj.experiments.study import Study, StudyResult, check_methods, register
from onewheel_mj.metrics import RESULT_KEYS
from onewheel_mj.params import ParameterError, RigParams
from onewheel_mj.runner import RunResult, check
from onewheel_mj.spec import RunSpec

DEFAULT_METHODS = ("A", "B", "C", "D")
DEFAULT_SEEDS = 4
RATIO_KEYS = ("body_acc", "J")


def compare(
    spec: RunSpec | None = None,
    methods=DEFAULT_METHODS,
    levels=DEFAULT_LEVELS,
    mu: float = DEFAULT_MU,
    preloads=None,
    seeds: int | list[int] = DEFAULT_SEEDS,
    calibrate: bool = False,
    stick_threshold: float = STICK_THRESHOLD,
    solver: dict | None = None,
    progress: Progress | None = None,
    jobs: int = 1,
    keep_series: bool = False,
    variants: list[Variant] | None = None,
    options: dict | None = None,
    keep_runs: bool = False,
) -> dict:
    """Run the study on ``spec`` (excitation, rig, settle/duration, timestep, integrator,
    callbacks; its backend, friction and controller are set per row); return a JSON-ready
    dict (see :func:`public`): :class:`Compare`'s plan and execute, as a dict. ``options``
    are controller options for the methods that take them. ``variants`` replaces the rows
    built from ``levels``, ``mu`` and ``preloads`` (:func:`make_variants`).

    Returns ``{"variants": [entry, ...], "ranking": {...}, "meta": {...}}``, one entry per
    method and variant: ``name, method, backend, friction, road_rms, rms, spread, J,
    ratio_to_A, diff_vs_ode3, diff_vs_ode3_max, diff_vs_coulomb (contact rows with a Coulomb
    row at the same force), stick_fraction, holding_fraction, friction_peak, wall_time,
    saturated, calibrated``. With ``keep_series`` the first seed's
    series per method and variant are under ``"_series"`` (not JSON; for the plots); with
    ``keep_runs`` every seed's RunResult, ``{method: {variant name: [RunResult per seed]}}``,
    is under ``"_all_runs"`` (for a recording).
    """
    study = Compare()
    plan = study.plan(spec, methods=methods, levels=levels, mu=mu, preloads=preloads,
                      seeds=seeds, calibrate=calibrate, stick_threshold=stick_threshold,
                      solver=solver, variants=variants, options=options,
                      keep_series=keep_series)
    result = study.execute(plan, progress, jobs, keep_runs=keep_runs)
    return result.as_dict()


@dataclass(frozen=True)
class ComparePlan:
    """The checked inputs of :class:`Compare` (see :func:`compare`); ``specs``: every
    method's run spec on every variant (seed 0 of the list), each controller built once;
    ``limits``: the friction level of the creep measurement (``--limits``), or None."""

    spec: RunSpec
    methods: list[str]
    rows: list[Variant]
    seeds: list[int]
    mu: float
    preloads: list | None
    solver: dict
    calibrate: bool
    stick_threshold: float
    options: dict
    keep_series: bool
    limits: float | None = None


@register
class Compare(Study):
    """The friction study (:mod:`onewheel_mj.experiments.compare`); groups are the
    variants, each with every method."""

    name = "compare"
    resumable = True
    marker_keys = ("variants", "ranking")
    report = "onewheel_mj.report.compare_tables:format_compare"
    document = "onewheel_mj.report.documents:compare_document"
    figures = "onewheel_mj.report.compare_plots:drawn_figures"


    def plan(self, spec: RunSpec | None = None, methods=DEFAULT_METHODS, levels=DEFAULT_LEVELS,
             mu: float = DEFAULT_MU, preloads=None, seeds: int | list[int] = DEFAULT_SEEDS,
             calibrate: bool = False, stick_threshold: float = STICK_THRESHOLD,
             solver: dict | None = None, variants: list[Variant] | None = None,
             options: dict | None = None, keep_series: bool = False,
             limits: float | None = None) -> ComparePlan:
        spec = spec or RunSpec()
        options = options or {}
        methods = _check_methods(methods)
        stick_threshold = check_number(stick_threshold, "stick threshold [m/s]", strict=True)
        seeds = check_seeds(seeds)
        solver = check_solver(solver)
        if solver and calibrate:
            raise ParameterError("--calibrate runs through the standard rig; it cannot be "
                                 "combined with solver options")
        rows = _check_rows(variants if variants is not None
                           else make_variants(levels, mu, preloads))
        _, options = check_methods(spec, methods, options, reference=None, build=False)
        for v in rows:  # every controller is built once before any run
            row_spec = variant_spec(v, spec, solver)
            for m in methods:
                check(for_method(row_spec, m, options).replace(seed=seeds[0]))
        return ComparePlan(spec, methods, rows, seeds, mu, preloads, solver, calibrate,
                           stick_threshold, options, keep_series, limits)

    def execute(self, plan: ComparePlan, progress: Progress | None = None, jobs: int = 1,
                keep_runs: bool = False) -> StudyResult:
        started = wallclock.perf_counter()
        methods, rows = plan.methods, plan.rows
        results = _run_rows(plan.spec, methods, rows, plan.seeds, plan.solver, plan.options,
                            progress, jobs)
        entries = _entries(results, methods, rows, plan.spec, plan.stick_threshold)
        if plan.calibrate:
            calibrations = calibrated_view(methods, rows, plan.seeds, plan.spec, plan.options,
                                           progress, jobs)
            for entry in entries:
                entry["calibrated"] = calibrations.get(entry["name"], {}).get(entry["method"])
        out = {"variants": entries, "ranking": ranking(entries, methods, rows),
               "meta": _meta(plan.spec, methods, rows, plan.seeds, plan.mu, plan.preloads,
                             plan.solver, plan.calibrate, plan.stick_threshold, plan.options)}
        out["meta"]["wall_time_total"] = wallclock.perf_counter() - started
        # What the PSD figures need, JSON-ready: the mean PSD over seeds per method and variant.
        out["figures"] = {"psd": {m: {v.name: _mean_psd(results[m][v.name]) for v in rows}
                                  for m in methods}}
        if plan.limits is not None:
            from onewheel_mj.experiments.compare.creep import limits

            if progress is not None:
                progress(f"[limits] creep at {plan.limits:g} N")
            out["limits"] = limits(plan.limits, plan.mu, spec=plan.spec)
        extras: dict = {}
        if plan.keep_series:
            extras = {"_series": {m: {v.name: results[m][v.name][0].series for v in rows}
                                  for m in methods}, "_variants": rows, "_params": plan.spec.rig}
        if keep_runs:
            extras["_all_runs"] = results
        by_variant = {v.name: {m: results[m][v.name] for m in methods} for v in rows}
        return StudyResult(self, out, by_variant if keep_runs else {}, plan.seeds, extras)


def _mean_psd(runs: list[RunResult]) -> dict:
    """The mean body-acceleration PSD over the runs (no spread: it would triple the file)."""
    psd = psd_over_seeds(runs)
    return {k: psd[k] for k in ("frequency_hz", "mean", "seeds", "welch")}


def public(result: dict) -> dict:
    """The JSON part of :func:`compare`'s result (no report text, no series)."""
    return {k: v for k, v in result.items() if not k.startswith("_")}


def _check_methods(methods) -> list[str]:
    from onewheel_mj.controllers import method_info

    methods = list(dict.fromkeys(methods))
    if not methods:
        raise ParameterError("--method needs at least one method")
    for m in methods:
        method_info(m)  # a registered name, a plug-in or package.module:Class; else an error
    return methods


def _check_rows(rows: list[Variant]) -> list[Variant]:
    if not rows:
        raise ParameterError("no variants to compare")
    names = [v.name for v in rows]
    if len(set(names)) != len(names):
        raise ParameterError(f"variant names must be unique, got {names}")
    return rows


def _run_rows(spec: RunSpec, methods: list[str], rows: list[Variant], seeds: list[int],
              solver: dict, options: dict, progress, jobs: int) -> dict:
    """Every method on every variant and seed, through the one seed loop:
    ``{method: {variant name: [RunResult per seed]}}``."""
    row_specs = {v.name: variant_spec(v, spec, solver) for v in rows}
    cells = [(m, v) for m in methods for v in rows]
    specs = [for_method(row_specs[v.name], m, options).replace(seed=s)
             for m, v in cells for s in seeds]  # each checked in the plan
    labels = [f"[{v.name}] " for _, v in cells for _ in seeds]
    flat = iter(run_specs(specs, progress, labels, jobs))
    return {m: {v.name: [next(flat) for _ in seeds] for v in rows} for m in methods}


def _ratio_to_a(results: list[RunResult], passive: list[RunResult]) -> dict:
    """The paired per-seed ratio to Method A's runs of body_acc and J."""
    ours, theirs = per_seed(results, RATIO_KEYS), per_seed(passive, RATIO_KEYS)
    return {k: stats.paired_ratio(ours[k], theirs[k]) for k in RATIO_KEYS}


def _entries(results: dict, methods: list[str], rows: list[Variant], spec: RunSpec,
             stick_threshold: float) -> list[dict]:
    """One entry per method and variant (the ``calibrated`` view is filled in later)."""
    reference = "ode3" if any(v.name == "ode3" for v in rows) else None
    coulomb_at = {v.level: v.name for v in rows if v.mode == "coulomb"}
    entries = []
    for m in methods:
        refs = results[m][reference] if reference else None
        for v in rows:
            entry = {"name": v.name, "method": m, "backend": v.backend,
                     "friction": v.describe(), "road_rms": spec.excitation.road_rms}
            entry.update(summarise(results[m][v.name], refs, v, spec.rig, stick_threshold))
            twin = coulomb_at.get(v.level) if v.mode == "contact" else None
            entry["diff_vs_coulomb"] = (
                contact_vs_coulomb(results[m][v.name], results[m][twin],
                                   results[m].get(FRICTIONLESS))
                if twin else None)
            entry["ratio_to_A"] = (_ratio_to_a(results[m][v.name], results["A"][v.name])
                                   if "A" in methods else None)
            entry["comfort"] = _comfort(entry["per_seed"], results, v.name, methods)
            entry["calibrated"] = None
            entries.append(entry)
    return entries


def _comfort(per_seed: dict, results: dict, name: str, methods: list[str]) -> dict:
    """Ride comfort and road holding of one method on one variant: mean, sd and the paired
    ratio to Method A on the same variant (None without A)."""
    reference = ride.seed_comfort(results["A"][name]) if "A" in methods else None
    return ride.summary(per_seed["comfort"], reference)


def definitions(stick_threshold: float) -> dict[str, str]:
    """The study's measures in words (``meta["definitions"]``)."""
    return {
        "diff_vs_ode3": "mean over seeds of RMS(x - x_ode3) / RMS(x_ode3) on the same "
                        "seed, x = z1 (body_disp) and z1'' (body_acc)",
        "stick_fraction": f"fraction of 10 ms samples with |z1'| (body), |z2'| (wheel) "
                          f"below {stick_threshold:g} m/s (velocity relative to the "
                          f"fixed poles)",
        "holding_fraction": f"fraction of samples with the recovered guide friction "
                            f"below {HOLDING_RATIO:g} x the sliding force",
        "J": "the paper's table form: 10 E[z1''^2 + 0.1 (z1-z2)^2 + 0.1 (z2-w)^2 + "
             "3e-4 v^2], v the valve voltage [V]",
        "wall_time": "seconds per run, simulation only (mean over seeds)",
        "ratio_to_A": "paired over seeds: mean and standard error of each seed's "
                      "ratio to Method A on the same variant",
        "comfort": "ride comfort and road holding (ISO 2631-1 Wk; docs/comfort.md): mean "
                   "and sample sd over seeds, ratio_to_A paired over seeds as ratio_to_A",
        "diff_vs_coulomb": "contact rows: mean over seeds of RMS(contact - coulomb) / "
                           "RMS(coulomb) at the same sliding force; of_effect_*: over "
                           "RMS(coulomb - none) instead; rms_body_acc_ratio: "
                           "contact / coulomb",
    }


def _meta(spec: RunSpec, methods, rows, seeds, mu, preloads, solver, calibrate,
          stick_threshold, options) -> dict:
    return {
        "methods": methods, "seeds": seeds, "bandwidth": spec.excitation.bandwidth,
        "road_rms": spec.excitation.road_rms,
        "levels": sorted({v.level for v in rows if v.mode != "none"}),
        "mu": mu, "preloads": list(preloads) if preloads is not None else None,
        "solver": solver or None, "calibrated": bool(calibrate),
        "stick_threshold": stick_threshold, "holding_ratio": HOLDING_RATIO,
        "options": options, "spec": spec.to_dict(),
        "params_changed": _params_changed(spec.rig),
        "definitions": definitions(stick_threshold),
        "wall_time_total": None,
    }


def _params_changed(params: RigParams) -> dict:
    from onewheel_mj.params import parameter_names

    default = RigParams()

    def value(p: RigParams, name: str):
        obj = p
        for part in name.split("."):
            obj = getattr(obj, part)
        return obj

    return {n: value(params, n) for n in parameter_names()
            if value(params, n) != value(default, n)}


def calibrated_view(methods: list[str], rows: list[Variant], seeds: list[int], spec: RunSpec,
                    options: dict, progress, jobs: int) -> dict:
    """Per MuJoCo variant: recalibrate on A with that friction, rerun every method there.
    ``{variant name: {method: entry}}``."""
    from onewheel_mj.experiments.calibration import calibrate as calibrate_amplitude

    out: dict = {}
    for v in rows:
        if v.backend != "mujoco":
            continue
        label = f"[calibrate {v.name}] "
        row = variant_spec(v, spec, {})
        cal = calibrate_amplitude(for_method(row, "A", options), seeds, progress=progress,
                                  label=label, jobs=jobs)
        per_method = {"A": cal.passive_results}
        others = [m for m in methods if m != "A"]
        calibrated = row.replace(road_rms=cal.road_rms)
        specs = [for_method(calibrated, m, options).replace(seed=s)
                 for m in others for s in seeds]
        flat = iter(run_specs(specs, progress, label, jobs))
        for m in others:
            per_method[m] = [next(flat) for _ in seeds]
        out[v.name] = {}
        for m in methods:
            mean, _ = statistics(per_method[m])
            out[v.name][m] = {
                "road_rms": cal.road_rms, "force_rms": cal.force_rms,
                "calibration_iterations": cal.iterations,
                "passive_body_acc": cal.body_acc,
                "rms": {k: mean[k] for k in RESULT_KEYS if k != "J"}, "J": mean["J"],
                "body_acc_per_seed": [r.rms["body_acc"] for r in per_method[m]],
                "per_seed": seed_values(per_method[m]),
                "ratio_to_A": (_ratio_to_a(per_method[m], per_method["A"])
                               if "A" in methods else None),
            }
            out[v.name][m]["comfort"] = ride.summary(
                out[v.name][m]["per_seed"]["comfort"],
                ride.seed_comfort(per_method["A"]) if "A" in methods else None)
    return out
