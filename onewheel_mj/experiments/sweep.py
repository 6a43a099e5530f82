"""Sensitivity sweeps: how Methods A-D respond to one parameter.

``sweep("actuator.dead_time", [0.035, 0.02, 0.012])`` runs every method on the
same seeds for each value and reports the ratios to Method A and J. The
excitation amplitude is calibrated once, at the nominal parameters (it is a
property of the vibrator, not of the rig), unless ``recalibrate`` asks for a
fresh calibration at every value.

Sweepable names: every rig parameter (``onewheel_mj.params.parameter_names()``,
e.g. ``actuator.dead_time``, ``actuator.natural_freq``, ``susp_damping``),
``friction_level`` (Coulomb guide friction [N], MuJoCo backend; contact mode if
``friction="contact"`` is given) and ``g_d`` (Method D's observer gain [N/m],
the sign included).
"""

from __future__ import annotations

import math

from onewheel_mj.experiments.batch import Progress, check_seeds, run_seeds, statistics
from onewheel_mj.experiments.calibration import calibrate
from onewheel_mj.params import ParameterError, RigParams, parameter_names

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
            if m == "D":
                kw["method_options"] = {**kw.get("method_options", {}), "g_d": value}
        else:
            kw["params"] = (kw.get("params") or RigParams()).replace(**{param: value})
        per_method[m] = kw
    return per_method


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
    cal = None
    if not recalibrate:
        cal = calibrate(seeds, progress=progress, label="[nominal] ", **base)
    rows = []
    for value in values:
        per_method = _configure(param, value, base, methods)
        label = f"[{param}={value:g}] "
        if recalibrate:
            cal = calibrate(seeds, progress=progress, label=label, **per_method["A"])
        stats = {}
        for m in methods:
            kw = per_method[m]
            results = run_seeds(m, seeds, progress, label, road_rms=cal.road_rms, **kw)
            stats[m] = statistics(results)
        mean = {m: stats[m][0] for m in methods}
        rows.append({
            "value": value,
            "road_rms": cal.road_rms,
            "mean": mean,
            "spread": {m: stats[m][1] for m in methods},
            "ratio_to_A": {m: {k: mean[m][k] / mean["A"][k] for k in ("body_acc", "J")}
                           for m in methods},
        })
    return {"param": param, "bandwidth": bandwidth, "seeds": seeds, "methods": methods,
            "recalibrate": recalibrate, "rows": rows, "_report": format_sweep(param, methods, rows)}


def format_sweep(param: str, methods: list[str], rows: list[dict]) -> str:
    head = f"{param:>22} {'A body_acc':>11}" + "".join(
        f"{m + '/A acc':>10}" for m in methods if m != "A") + "".join(
        f"{'J ' + m:>9}" for m in methods)
    lines = [head]
    for row in rows:
        line = f"{row['value']:>22g} {row['mean']['A']['body_acc']:>11.4f}"
        line += "".join(f"{row['ratio_to_A'][m]['body_acc']:>10.3f}" for m in methods if m != "A")
        line += "".join(f"{row['mean'][m]['J']:>9.3f}" for m in methods)
        lines.append(line)
    return "\n".join(lines)
