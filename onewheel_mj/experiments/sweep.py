"""Sensitivity sweeps: how Methods A-D respond to one parameter.

``sweep("actuator.dead_time", [0.035, 0.02, 0.012])`` runs every method on the
same seeds for each value and reports the ratios to Method A and J. The
excitation amplitude is calibrated once, at the nominal parameters (it is a
property of the vibrator, not of the rig), unless ``recalibrate`` asks for a
fresh calibration at every value.

Sweepable names: every rig parameter (``onewheel_mj.params.parameter_names()``,
e.g. ``actuator.dead_time``, ``actuator.natural_freq``, ``susp_damping``),
``friction_level`` (Coulomb guide friction [N], MuJoCo backend; contact mode if
``friction="contact"`` is given) and ``g_d`` (Method D's observer gain magnitude
[N/m]; its sign is the controller option ``observer_sign``). Every value is
checked before the first run.
"""

from __future__ import annotations

import math

from onewheel_mj.controllers import (
    check_study_options,
    make_controller,
    option_names,
    options_for,
)
from onewheel_mj.experiments.batch import (
    Progress,
    StudyFailed,
    check_seeds,
    run_seeds,
    statistics,
)
from onewheel_mj.experiments.calibration import calibrate
from onewheel_mj.model import ModelOptions
from onewheel_mj.params import FrictionConfig, ParameterError, RigParams, parameter_names

SPECIAL = ("friction_level", "g_d")


def sweepable() -> list[str]:
    return [*parameter_names(), *SPECIAL]


def _configure(param: str, value: float, base: dict, methods: list[str]) -> dict:
    """run() keyword arguments for one sweep value, per method."""
    per_method = {}
    for m in methods:
        kw = dict(base)
        if param == "friction_level":
            kw["friction_level"] = value
            if kw.get("friction", "none") == "none":
                kw["friction"] = "coulomb"
        elif param == "g_d":
            if "g_d" in option_names(m):
                kw["method_options"] = {**kw.get("method_options", {}), "g_d": value}
        else:
            kw["params"] = (kw.get("params") or RigParams()).replace(**{param: value})
        per_method[m] = kw
    return per_method


def _validate(per_method: dict) -> None:
    """Build what each run would build (controller, model options) without running it."""
    for method, kw in per_method.items():
        params = kw.get("params") or RigParams()
        make_controller(method, params, **options_for(method, kw.get("method_options") or {}))
        friction = FrictionConfig.from_level(kw.get("friction", "none"),
                                             kw.get("friction_level", 0.0), kw.get("mu", 0.3))
        if kw.get("backend", "mujoco") == "mujoco":
            ModelOptions(params=params, friction=friction, timestep=kw.get("timestep", 5e-4))


def sweep(
    param: str,
    values: list[float],
    methods=("A", "B", "C", "D"),
    bandwidth: float = 5.0,
    seeds: int | list[int] = 8,
    recalibrate: bool = False,
    progress: Progress | None = None,
    **run_kwargs,
) -> dict:
    """Run ``methods`` for each value of ``param``; return a JSON-ready dict and a report."""
    if param not in sweepable():
        raise ParameterError(f"unknown sweep parameter {param!r}; choose one of "
                             f"{', '.join(sweepable())}")
    if not values:
        raise ParameterError("--values needs at least one value")
    for v in values:
        if not (isinstance(v, int | float) and math.isfinite(v)):
            raise ParameterError(f"sweep value {v!r} is not a finite number")
    seeds = check_seeds(seeds)
    methods = list(methods) if "A" in methods else ["A", *methods]
    base = dict(run_kwargs, bandwidth=bandwidth)
    check_study_options(methods, base.get("method_options") or {})
    if param == "g_d" and not any("g_d" in options_for(m, {"g_d": None}) for m in methods):
        raise ParameterError("sweeping g_d needs method D among --methods")
    configs = {value: _configure(param, value, base, methods) for value in values}
    for value, per_method in configs.items():  # every value is checked before any run
        try:
            _validate(per_method)
        except ParameterError as exc:
            raise ParameterError(f"{param}={value:g}: {exc}") from None
    cal = None
    if not recalibrate:
        cal = calibrate(seeds, progress=progress, label="[nominal] ", **base)
    rows = []
    for value, per_method in configs.items():
        label = f"[{param}={value:g}] "
        try:
            if recalibrate:
                cal = calibrate(seeds, progress=progress, label=label, **per_method["A"])
            stats = {}
            for m in methods:
                kw = per_method[m]
                results = run_seeds(m, seeds, progress, label, road_rms=cal.road_rms, **kw)
                stats[m] = statistics(results)
        except StudyFailed as exc:  # keep the other values' rows
            rows.append({"value": value, "error": str(exc)})
            continue
        mean = {m: stats[m][0] for m in methods}
        rows.append({
            "value": value,
            "road_rms": cal.road_rms,
            "mean": mean,
            "spread": {m: stats[m][1] for m in methods},
            "ratio_to_A": {m: {k: mean[m][k] / mean["A"][k] for k in ("body_acc", "J")}
                           for m in methods},
        })
    errors = [row["error"] for row in rows if "error" in row]
    return {"param": param, "bandwidth": bandwidth, "seeds": seeds, "methods": methods,
            "recalibrate": recalibrate, "rows": rows, **({"errors": errors} if errors else {})}
