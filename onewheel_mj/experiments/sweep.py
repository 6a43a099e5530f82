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

from onewheel_mj.controllers import check_study_options, method_info, options_for
from onewheel_mj.experiments import stats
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
    """Run ``methods`` for each value of ``param`` on ``spec``; return a JSON-ready dict.

    With ``keep_series`` every seed's RunResult per value and method is under
    ``"_all_runs"`` (``{row index: {method: [RunResult per seed]}}``, not JSON; for a
    recording); without it the runs are dropped once summarised."""
    spec = spec or RunSpec()
    path = resolve(param)
    if path in NOT_SWEPT:
        raise ParameterError(f"{param!r} cannot be swept: a study runs every method on the "
                             f"same seeds and backend")
    if not values:
        raise ParameterError("--values needs at least one value")
    seeds = check_seeds(seeds)
    methods = list(methods) if "A" in methods else ["A", *methods]
    options = options or {}
    for m in methods:
        method_info(m)  # an unknown name first, before what the methods take
    check_study_options(methods, options)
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
        raise ParameterError(f"{param} is the amplitude the calibration would set: sweep it "
                             f"without --recalibrate")
    configs = []
    for value in values:  # every value is checked before any run
        if any(value == seen for seen, _ in configs):
            raise ParameterError(f"{param}={value} is given twice")
        try:
            configs.append((value, _specs_for(spec, path, value, methods, options)))
        except ParameterError as exc:
            raise ParameterError(f"{param}={value}: {exc}") from None
    road_rms = None
    if calibrated and not (recalibrate or amplitude):
        road_rms = calibrate(for_method(spec, "A", options), seeds, progress=progress,
                             label="[nominal] ", jobs=jobs).road_rms
    rows = []
    all_runs: dict = {}  # keep_series: every seed's RunResult per value and method
    labels = {i: f"[{param}={value}] " for i, (value, _) in enumerate(configs)}
    if not recalibrate:  # every value's runs in one call: they share batches
        done = run_groups({(i, m): [_at(per_method[m], amplitude, road_rms).replace(seed=s)
                                    for s in seeds]
                           for i, (_, per_method) in enumerate(configs) for m in methods},
                          progress, {(i, m): labels[i] for i in labels for m in methods}, jobs)
    for i, (value, per_method) in enumerate(configs):
        label = labels[i]
        try:
            if recalibrate:
                road_rms = calibrate(per_method["A"], seeds, progress=progress, label=label,
                                     jobs=jobs).road_rms
                done = {(i, m): outcome for m, outcome in run_groups(
                    {m: [_at(per_method[m], amplitude, road_rms).replace(seed=s)
                         for s in seeds] for m in methods}, progress, label, jobs).items()}
            summary, values, limits = {}, {}, {}
            for m in methods:
                outcome = done[(i, m)]
                if isinstance(outcome, StudyFailed):
                    raise outcome
                summary[m] = statistics(outcome)
                values[m] = seed_values(outcome)
                limits[m] = limit_counts(outcome)
            if keep_series:
                all_runs[i] = {m: done[(i, m)] for m in methods}
        except StudyFailed as exc:  # keep the other values' rows
            rows.append({"value": value, "error": str(exc)})
            continue
        mean = {m: summary[m][0] for m in methods}
        rows.append({
            "value": value,
            "road_rms": per_method["A"].excitation.road_rms if amplitude else road_rms,
            "mean": mean,
            "spread": {m: summary[m][1] for m in methods},
            "ratio_to_A": {m: stats.ratio_of_means(mean[m], mean["A"], ("body_acc", "J"))
                           for m in methods},
            "per_seed": values,
            **{key: {m: limits[m][key] for m in methods}
               for key in ("saturated_fraction", "stop_hits", "stop_fraction")},
        })
    errors = [row["error"] for row in rows if "error" in row]
    bandwidth = getattr(spec.excitation, "bandwidth", None)
    out = {"param": param, "path": path, "bandwidth": bandwidth,
           "seeds": seeds, "methods": methods, "recalibrate": recalibrate,
           "spec": spec.to_dict(), "rows": rows, **({"errors": errors} if errors else {})}
    if keep_series:
        out["_all_runs"] = all_runs
    return out
