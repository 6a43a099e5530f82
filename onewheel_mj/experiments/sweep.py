"""Sensitivity sweeps: how Methods A-D respond to one field of the run spec.

``sweep(spec, "actuator.dead_time", [0.035, 0.02, 0.012])`` runs every method on
the same seeds for each value and reports the ratios to Method A and J. The
excitation amplitude is calibrated once, at the nominal spec (it is a property
of the vibrator, not of the rig), unless ``recalibrate`` asks for a fresh
calibration at every value.

Any field of :class:`~onewheel_mj.spec.RunSpec` can be swept, by its dotted path
or a short name (:data:`onewheel_mj.spec.ALIASES`): a rig parameter
(``actuator.dead_time``, ``rig.susp_damping``), an excitation field
(``excitation.road_rms``, ``excitation.bandwidth``), a model option
(``model.timestep``, ``friction_level`` = ``model.friction.level``: Coulomb guide
friction [N] unless the spec has the contact mode), or a controller option
(``controller.sky_damping``, ``g_d`` = ``controller.g_d``), which reaches the
methods that take it and leaves the others as they are. Every value is checked,
for every method (its controller and its excitation are built), before the first run;
a value given twice is an error. Sweeping the amplitude itself (``road_rms``) runs
each value as given, without a calibration.
"""

from __future__ import annotations

from dataclasses import dataclass

from onewheel_mj.controllers import options_for
from onewheel_mj.experiments import ride, stats
from onewheel_mj.experiments.batch import (
    Progress,
    StudyFailed,
    check_seeds,
    for_method,
    run_groups,
    statistics,
)
from onewheel_mj.experiments.calibration import calibrate
from onewheel_mj.experiments.limits import limit_counts
from onewheel_mj.experiments.records import seed_values
from onewheel_mj.experiments.study import Study, StudyResult, check_methods, register
from onewheel_mj.params import ParameterError
from onewheel_mj.runner import check
from onewheel_mj.spec import RunSpec, resolve

NOT_SWEPT = ("seed", "controller", "controller.name", "backend")


def _takes(method: str, option: str) -> bool:
    return option in options_for(method, {option: None})


def _at(spec: RunSpec, amplitude: bool, road_rms: float | None) -> RunSpec:
    """``spec`` at the calibrated road RMS, unless the sweep's value is the amplitude or the
    road is not calibrated (``road_rms`` None: a road other than the random one)."""
    return spec if amplitude or road_rms is None else spec.replace(road_rms=road_rms)


def _specs_for(base: RunSpec, path: str, value, methods: list[str], options: dict) -> dict:
    """The spec of each method at one value of ``path``."""
    out = {}
    for m in methods:
        spec = for_method(base, m, options)
        if path.startswith("controller."):
            if _takes(m, path.split(".", 1)[1]):
                spec = spec.replace(**{path: value})
        else:
            spec = spec.replace(**{path: value})
        out[m] = check(spec)
    return out


def sweep(
    spec: RunSpec | None,
    param: str,
    values: list,
    methods=("A", "B", "C", "D"),
    seeds: int | list[int] = 8,
    options: dict | None = None,
    recalibrate: bool = False,
    progress: Progress | None = None,
    jobs: int = 1,
    keep_series: bool = False,
) -> dict:
    """Run ``methods`` for each value of ``param`` on ``spec``; return a JSON-ready dict
    (:class:`Sweep`'s plan and execute, as a dict).

    With ``keep_series`` every seed's RunResult per value and method is under
    ``"_all_runs"`` (``{row index: {method: [RunResult per seed]}}``, not JSON; for a
    recording); without it the runs are dropped once summarised."""
    study = Sweep()
    result = study.execute(study.plan(spec, param=param, values=values, methods=methods,
                                      seeds=seeds, options=options, recalibrate=recalibrate),
                           progress, jobs, keep_runs=keep_series)
    return result.as_dict()


@dataclass(frozen=True)
class SweepPlan:
    """The checked inputs of :class:`Sweep`: ``configs`` holds each value with the spec of
    every method at it; ``amplitude``: the swept field is the road RMS itself;
    ``calibrated``: the road has an amplitude to calibrate."""

    spec: RunSpec
    param: str
    path: str
    configs: list
    methods: list[str]
    seeds: list[int]
    options: dict
    recalibrate: bool
    amplitude: bool
    calibrated: bool


@register
class Sweep(Study):
    """Every method at each value of one spec field (module docstring); groups are the
    values ("actuator.dead_time=0.02")."""

    name = "sweep"
    resumable = True
    marker_keys = ("rows", "param")
    report = "onewheel_mj.report.tables:format_sweep"
    document = "onewheel_mj.report.documents:sweep_document"
    figures = "onewheel_mj.report.sweep_plots:write_figures"


    def plan(self, spec: RunSpec | None = None, param: str = "", values=(),
             methods=("A", "B", "C", "D"), seeds: int | list[int] = 8,
             options: dict | None = None, recalibrate: bool = False) -> SweepPlan:
        spec = spec or RunSpec()
        path = resolve(param)
        if path in NOT_SWEPT:
            raise ParameterError(f"{param!r} cannot be swept: a study runs every method on "
                                 f"the same seeds and backend")
        if not values:
            raise ParameterError("--values needs at least one value")
        seeds = check_seeds(seeds)
        methods, options = check_methods(spec, methods, options, build=False)
        if path.startswith("controller.") and not any(
                _takes(m, path.split(".", 1)[1]) for m in methods):
            raise ParameterError(f"sweeping {param} needs a method that takes option "
                                 f"{path.split('.', 1)[1]!r} among --methods")
        amplitude = path == "excitation.road_rms"  # the swept value is the amplitude itself
        # Another road than the random one (bump, ISO 8608, a file) has no amplitude to
        # calibrate: it runs as given.
        calibrated = hasattr(spec.excitation, "road_rms")
        if recalibrate and not calibrated:
            raise ParameterError(f"--recalibrate calibrates the random road's amplitude; the "
                                 f"{spec.excitation.kind} road runs as given")
        if amplitude and recalibrate:
            raise ParameterError(f"{param} is the amplitude the calibration would set: sweep "
                                 f"it without --recalibrate")
        return SweepPlan(spec, param, path, _configs(spec, param, path, values, methods,
                                                     options), methods, seeds, options,
                         recalibrate, amplitude, calibrated)

    def execute(self, plan: SweepPlan, progress: Progress | None = None, jobs: int = 1,
                keep_runs: bool = False) -> StudyResult:
        road_rms = None
        if plan.calibrated and not (plan.recalibrate or plan.amplitude):
            road_rms = calibrate(for_method(plan.spec, "A", plan.options), plan.seeds,
                                 progress=progress, label="[nominal] ", jobs=jobs).road_rms
        labels = {i: f"[{plan.param}={value}] " for i, (value, _) in enumerate(plan.configs)}
        done = {} if plan.recalibrate else _run_all(plan, road_rms, labels, progress, jobs)
        rows, by_row = [], {}
        for i, (value, per_method) in enumerate(plan.configs):
            try:
                if plan.recalibrate:
                    road_rms, done = _recalibrated(plan, i, per_method, labels[i], progress,
                                                   jobs)
                rows.append(_row(plan, value, per_method, road_rms, done, i))
                by_row[i] = {m: done[(i, m)] for m in plan.methods}
            except StudyFailed as exc:  # keep the other values' rows
                rows.append({"value": value, "error": str(exc)})
        errors = [row["error"] for row in rows if "error" in row]
        bandwidth = getattr(plan.spec.excitation, "bandwidth", None)
        out = {"param": plan.param, "path": plan.path, "bandwidth": bandwidth,
               "seeds": plan.seeds, "methods": plan.methods, "recalibrate": plan.recalibrate,
               "spec": plan.spec.to_dict(), "rows": rows,
               **({"errors": errors} if errors else {})}
        runs = {f"{plan.param}={_text(rows[i]['value'])}": by_method
                for i, by_method in by_row.items()}
        return StudyResult(self, out, runs if keep_runs else {}, plan.seeds,
                           {"_all_runs": by_row} if keep_runs else {})


def _text(value) -> str:
    """A swept value in a group's name."""
    return f"{value:g}" if isinstance(value, int | float) else str(value)


def _configs(spec: RunSpec, param: str, path: str, values, methods: list[str],
             options: dict) -> list:
    """Each value with the spec of every method at it, every one checked before any run;
    a value given twice is an error."""
    configs: list = []
    for value in values:
        if any(value == seen for seen, _ in configs):
            raise ParameterError(f"{param}={value} is given twice")
        try:
            configs.append((value, _specs_for(spec, path, value, methods, options)))
        except ParameterError as exc:
            raise ParameterError(f"{param}={value}: {exc}") from None
    return configs


def _run_all(plan: SweepPlan, road_rms, labels: dict, progress, jobs: int) -> dict:
    """Every value's runs in one call (they share batches): ``{(row, method): outcome}``."""
    return run_groups({(i, m): [_at(per_method[m], plan.amplitude, road_rms).replace(seed=s)
                                for s in plan.seeds]
                       for i, (_, per_method) in enumerate(plan.configs) for m in plan.methods},
                      progress, {(i, m): labels[i] for i in labels for m in plan.methods}, jobs)


def _recalibrated(plan: SweepPlan, i: int, per_method: dict, label: str, progress,
                  jobs: int) -> tuple[float, dict]:
    """``--recalibrate``: the amplitude calibrated on A at this value, and the runs there."""
    road_rms = calibrate(per_method["A"], plan.seeds, progress=progress, label=label,
                         jobs=jobs).road_rms
    done = {(i, m): outcome for m, outcome in run_groups(
        {m: [_at(per_method[m], plan.amplitude, road_rms).replace(seed=s)
             for s in plan.seeds] for m in plan.methods}, progress, label, jobs).items()}
    return road_rms, done


def _row(plan: SweepPlan, value, per_method: dict, road_rms, done: dict, i: int) -> dict:
    """One value's row: mean, spread, ratios to A, per-seed values, ride comfort and road
    holding (mean, sd, paired ratio to A) and the limit counts; StudyFailed if a method's
    runs diverged."""
    summary, values, limits = {}, {}, {}
    for m in plan.methods:
        outcome = done[(i, m)]
        if isinstance(outcome, StudyFailed):
            raise outcome
        summary[m] = statistics(outcome)
        values[m] = seed_values(outcome)
        limits[m] = limit_counts(outcome)
    mean = {m: summary[m][0] for m in plan.methods}
    return {
        "value": value,
        "road_rms": per_method["A"].excitation.road_rms if plan.amplitude else road_rms,
        "mean": mean,
        "spread": {m: summary[m][1] for m in plan.methods},
        "ratio_to_A": {m: stats.ratio_of_means(mean[m], mean["A"], ("body_acc", "J"))
                       for m in plan.methods},
        "per_seed": values,
        "comfort": {m: ride.summary(values[m]["comfort"], values["A"]["comfort"])
                    for m in plan.methods},
        **{key: {m: limits[m][key] for m in plan.methods}
           for key in ("saturated_fraction", "stop_hits", "stop_fraction")},
    }
