"""``sensitivity``: a global screen of the declared unknowns before a fit, with SALib.

Which unknowns move which cells, over their whole bounds at once (not one at a time from
the paper's rig, as ``sweep``). The unknowns, target tables and cells are those of ``fit``
(:mod:`.fit.ranges`, :mod:`.fit.objective`); every candidate runs every method of every
table on the same seeds (common random numbers), so an output is a deterministic function
of the unknowns and an inert unknown has an effect of exactly 0.

Outputs (each a log, so that an effect is a relative change)
    ``cell``: log of the mean over seeds of one (table, method, signal) cell with a nonzero
    target (a mean of zero, a valve that never opens, counts at :data:`ZERO_FLOOR` of the
    target, and the evaluations so floored are counted); ``ratio``: log of the mean over
    seeds of a method's cell over A's on the same seed (B/A, C/A, D/A, where the paper's
    claims are), and of C's over B's and D's over C's (what the compensator and the
    observer add, :data:`BETWEEN`); ``misfit``: log of the fit's chi^2 over all the cells
    (``ratios``: the ratio misfit), with its ``floor``.
Morris
    ``trajectories`` one-at-a-time paths on a grid of ``levels`` over the unit cube of the
    unknowns ((unknowns + 1) evaluations each). ``mu_star`` is the mean absolute
    elementary effect per unit of the bounds: about how far an output moves, in log units,
    when the unknown crosses its bounds; ``sigma`` its spread (interaction or
    nonlinearity); ``mu_star_conf`` the bootstrap half-width of the 95 % interval. An
    unknown *survives* when its ``mu_star`` reaches ``threshold`` (default: the fit's 2 %
    floor) on some cell or ratio; the others are *inert* to the tables.
Sobol
    On the survivors only (the others held at the middle of their bounds): Saltelli's
    sampling with ``samples`` base points (samples x (survivors + 2) evaluations), first
    order ``S1`` and total ``ST`` indices of each output's variance with their 95 %
    bootstrap half-widths. Few samples give wide intervals: the point of stating them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from onewheel_mj.errors import ParameterError
from onewheel_mj.experiments.batch import Progress, check_seeds
from onewheel_mj.experiments.fit import objective
from onewheel_mj.experiments.fit.ranges import Unknown
from onewheel_mj.experiments.fit.study import DEFAULT_UNKNOWNS, check_options, check_unknowns
from onewheel_mj.experiments.fit.targets import TargetTable, paper_targets
from onewheel_mj.experiments.study import Study, StudyResult, register
from onewheel_mj.metrics import RESULT_KEYS
from onewheel_mj.spec import RunSpec

SCHEMA = "onewheel-mj/sensitivity"
VERSION = 1
DEFAULT_SEEDS = 4
DEFAULT_TRAJECTORIES = 10
DEFAULT_LEVELS = 4
DEFAULT_SOBOL_SAMPLES = 32
DEFAULT_THRESHOLD = objective.DEFAULT_FLOOR
CONF_LEVEL = 0.95
RESAMPLES = 200
# A cell's mean of zero (a valve dead band wider than every command the controller gives:
# no force) has no log; it counts at this share of the cell's target, so that the
# unknowns that silence the valve stay in the indices, as a large but finite effect.
ZERO_FLOOR = 0.01
BETWEEN = (("C", "B"), ("D", "C"))  # ratios between active methods among the outputs


def _salib():
    try:
        from SALib.analyze import morris as morris_analyze
        from SALib.analyze import sobol as sobol_analyze
        from SALib.sample import morris as morris_sample
        from SALib.sample import sobol as sobol_sample
    except ImportError:
        raise ParameterError("onewheel sensitivity needs SALib: "
                             "pip install 'onewheel-mj[fit]'") from None
    return morris_sample, morris_analyze, sobol_sample, sobol_analyze


def output_names(targets: dict[str, TargetTable], chosen: list[tuple]) -> list[dict]:
    """The outputs: every chosen cell, each active method's ratio to A where A's target
    is nonzero, and the misfit."""
    out = [{"name": f"{t} {m} {s}", "kind": "cell", "table": t, "method": m, "signal": s}
           for t, m, s in chosen]
    out += [{"name": f"{t} {m}/A {s}", "kind": "ratio", "table": t, "method": m, "signal": s}
            for t, m, s in chosen if m != "A" and targets[t].cells["A"].get(s)]
    cells = set(chosen)  # what the compensator adds (C/B) and the observer (D/C)
    out += [{"name": f"{t} {m}/{over} {s}", "kind": "ratio", "table": t, "method": m,
             "signal": s, "over": over}
            for t, m, s in chosen for mm, over in BETWEEN
            if m == mm and (t, over, s) in cells]
    out.append({"name": "misfit", "kind": "misfit"})
    return out


def output_target(entry: dict, targets: dict[str, TargetTable]) -> float:
    """The target of a cell or ratio output (a ratio: its method's target over its
    denominator's, ``over``, A by default)."""
    cells = targets[entry["table"]].cells
    target = cells[entry["method"]][entry["signal"]]
    if entry["kind"] == "ratio":
        target = target / cells[entry.get("over", "A")][entry["signal"]]
    return target


def output_values(record: dict, outputs: list[dict], targets, chosen, floor: float,
                  ratios: bool, floored: list | None = None) -> list[float]:
    """The outputs of one candidate's record (NaN for every output of a failed one); a
    mean of zero counts at :data:`ZERO_FLOOR` of its target, its output's name appended
    to ``floored``."""
    if "error" in record:
        return [math.nan] * len(outputs)
    values = []
    for entry in outputs:
        if entry["kind"] == "misfit":
            chi2 = objective.misfit(record, targets, chosen, floor, ratios=ratios)
            values.append(math.log(chi2) if 0 < chi2 < math.inf else math.nan)
            continue
        cells = record["cells"][entry["table"]]
        v = np.asarray(cells[entry["method"]][entry["signal"]], dtype=float)
        if entry["kind"] == "ratio":
            v = v / np.asarray(cells[entry.get("over", "A")][entry["signal"]], dtype=float)
        mean = float(v.mean())
        if mean <= 0:
            mean = ZERO_FLOOR * output_target(entry, targets)
            if floored is not None:
                floored.append(entry["name"])
        values.append(math.log(mean) if mean > 0 else math.nan)
    return values


def _evaluate(spec, targets, unknowns, seeds, units, options, progress, jobs, outputs,
              chosen, floor, ratios) -> tuple[np.ndarray, int]:
    """The (evaluations, outputs) array of the candidates at ``units`` (one batch), how
    many candidates failed, and how many outputs were floored (:data:`ZERO_FLOOR`) per
    output."""
    candidates = [{u.name: u.value(x) for u, x in zip(unknowns, row, strict=True)}
                  for row in units]
    records = objective.run_candidates(spec, targets, unknowns, seeds, candidates, options,
                                       progress, jobs)
    floored: list = []
    y = np.array([output_values(r, outputs, targets, chosen, floor, ratios, floored)
                  for r in records])
    counts = {name: floored.count(name) for name in dict.fromkeys(floored)}
    return y, sum("error" in r for r in records), counts


def _indices(analyse, y: np.ndarray, outputs: list[dict], names: list[str],
             keys: tuple[str, ...]) -> dict:
    """``{output: {unknown: {key: value}}}`` from ``analyse(column)`` per output (None
    where the output is undefined for some candidate)."""
    out = {}
    for j, entry in enumerate(outputs):
        column = y[:, j]
        if not np.all(np.isfinite(column)):
            out[entry["name"]] = None
            continue
        if np.ptp(column) == 0:  # nothing moves it (Sobol's variance ratios would be 0/0)
            out[entry["name"]] = {name: dict.fromkeys(keys, 0.0) for name in names}
            continue
        result = analyse(column)
        out[entry["name"]] = {name: {k: float(result[k][i]) for k in keys}
                              for i, name in enumerate(names)}
    return out


def _check(trajectories, levels, samples, threshold) -> None:
    if not (isinstance(trajectories, int) and trajectories >= 2):
        raise ParameterError(f"--trajectories must be an integer >= 2, got {trajectories!r}")
    if not (isinstance(levels, int) and levels >= 2 and levels % 2 == 0):
        raise ParameterError(f"--levels must be an even integer >= 2, got {levels!r}")
    if not (isinstance(samples, int) and (samples == 0 or (samples >= 2
                                                            and samples & (samples - 1) == 0))):
        raise ParameterError(f"--sobol-samples must be 0 or a power of 2 >= 2, got {samples!r}")
    if not (isinstance(threshold, int | float) and threshold >= 0):
        raise ParameterError(f"--threshold must be a number >= 0, got {threshold!r}")


def sensitivity(
    spec: RunSpec | None = None,
    unknowns=DEFAULT_UNKNOWNS,
    targets: dict[str, TargetTable] | None = None,
    tables=None,
    seeds: int | list[int] = DEFAULT_SEEDS,
    signals=objective.DEFAULT_SIGNALS,
    methods=None,
    floor: float = objective.DEFAULT_FLOOR,
    ratios: bool = False,
    trajectories: int = DEFAULT_TRAJECTORIES,
    levels: int = DEFAULT_LEVELS,
    sobol_samples: int = DEFAULT_SOBOL_SAMPLES,
    threshold: float = DEFAULT_THRESHOLD,
    options: dict | None = None,
    progress: Progress | None = None,
    jobs: int = 1,
    rng_seed: int = 0,
) -> dict:
    """Morris over ``unknowns``, then Sobol on the survivors; the JSON-ready result
    (:class:`Sensitivity`'s plan and execute).

    The arguments are ``fit``'s (:func:`onewheel_mj.experiments.fit.fit`) and the
    screen's (module docstring). Returns ``{"schema", "version", "unknowns", "tables",
    "outputs": [...], "morris": {"indices": {output: {unknown: {"mu_star",
    "mu_star_conf", "sigma", "mu"}}}, "survivors", "inert", ...}, "sobol": {"indices":
    {output: {unknown: {"S1", "S1_conf", "ST", "ST_conf"}}}, ...} or None, ...}``.
    """
    study = Sensitivity()
    plan = study.plan(spec, unknowns=unknowns, targets=targets, tables=tables, seeds=seeds,
                      signals=signals, methods=methods, floor=floor, ratios=ratios,
                      trajectories=trajectories, levels=levels, sobol_samples=sobol_samples,
                      threshold=threshold, options=options, rng_seed=rng_seed)
    return study.execute(plan, progress, jobs).data


@dataclass(frozen=True)
class SensitivityPlan:
    """The checked inputs of :class:`Sensitivity` (see :func:`sensitivity`): ``targets``
    only the tables run, ``chosen`` the cells, ``outputs`` what the indices are of."""

    spec: RunSpec
    unknowns: list
    targets: dict
    tables: list[str]
    seeds: list[int]
    signals: tuple
    methods: list[str] | None
    floor: float
    ratios: bool
    trajectories: int
    levels: int
    sobol_samples: int
    threshold: float
    options: dict | None
    rng_seed: int
    chosen: list
    outputs: list


@register
class Sensitivity(Study):
    """The Morris screen and Sobol indices of the unknowns (module docstring); its runs
    are not kept."""

    name = "sensitivity"
    report = "onewheel_mj.report.sensitivity_tables:format_sensitivity"
    document = "onewheel_mj.experiments.study:as_written"
    figures = "onewheel_mj.report.sensitivity_plots:sensitivity_figures"

    def plan(self, spec: RunSpec | None = None, unknowns=DEFAULT_UNKNOWNS,
             targets: dict[str, TargetTable] | None = None, tables=None,
             seeds: int | list[int] = DEFAULT_SEEDS, signals=objective.DEFAULT_SIGNALS,
             methods=None, floor: float = objective.DEFAULT_FLOOR, ratios: bool = False,
             trajectories: int = DEFAULT_TRAJECTORIES, levels: int = DEFAULT_LEVELS,
             sobol_samples: int = DEFAULT_SOBOL_SAMPLES, threshold: float = DEFAULT_THRESHOLD,
             options: dict | None = None, rng_seed: int = 0) -> SensitivityPlan:
        spec = spec or RunSpec()
        targets = targets or paper_targets()
        tables = objective.select_tables(tables if tables is not None else list(targets),
                                         targets, "--tables")
        targets = {name: targets[name] for name in tables}
        seeds = check_seeds(seeds)
        for signal in signals:
            if signal not in RESULT_KEYS:
                raise ParameterError(f"--signals {signal!r}; known: {', '.join(RESULT_KEYS)}")
        if not (isinstance(floor, int | float) and floor >= 0):
            raise ParameterError(f"--floor must be a number >= 0, got {floor!r}")
        _check(trajectories, levels, sobol_samples, threshold)
        check_options(targets, methods, options)
        unknowns = check_unknowns(unknowns, spec, targets, options)
        chosen = objective.cells(targets, tables, signals, methods)
        if not chosen:
            raise ParameterError("no cell with a nonzero target among the chosen signals and "
                                 "methods")
        _salib()
        return SensitivityPlan(spec, unknowns, targets, tables, seeds, signals, methods, floor,
                               ratios, trajectories, levels, sobol_samples, threshold, options,
                               rng_seed, chosen, output_names(targets, chosen))

    def execute(self, plan: SensitivityPlan, progress: Progress | None = None, jobs: int = 1,
                keep_runs: bool = False) -> StudyResult:
        morris_sample, morris_analyze, sobol_sample, sobol_analyze = _salib()
        names = [u.name for u in plan.unknowns]

        def run(units):
            return _evaluate(plan.spec, plan.targets, plan.unknowns, plan.seeds, units,
                             plan.options, progress, jobs, plan.outputs, plan.chosen,
                             plan.floor, plan.ratios)

        problem = {"num_vars": len(names), "names": names,
                   "bounds": [[0.0, 1.0]] * len(names)}
        x = morris_sample.sample(problem, plan.trajectories, num_levels=plan.levels,
                                 seed=plan.rng_seed)
        y, failed, floored = run(x)
        morris = _indices(lambda col: morris_analyze.analyze(
            problem, x, col, num_resamples=RESAMPLES, conf_level=CONF_LEVEL,
            num_levels=plan.levels, seed=plan.rng_seed), y, plan.outputs, names,
            ("mu_star", "mu_star_conf", "sigma", "mu"))
        survivors = _survivors(morris, plan.outputs, names, plan.threshold)
        out = _document(plan, {"evaluations": len(x), "failed": failed, "floored": floored,
                               "indices": morris,
                               "survivors": survivors, "y": y})
        if plan.sobol_samples and survivors:
            out["sobol"] = _sobol(run, plan.unknowns, survivors, plan.sobol_samples,
                                  plan.outputs, plan.rng_seed, sobol_sample, sobol_analyze)
        return StudyResult(self, out, {}, plan.seeds)


def _document(plan: SensitivityPlan, screen: dict) -> dict:
    """The JSON-ready result with the Morris screen (``screen``: its evaluations, failures,
    indices, survivors and the outputs ``y``) and no Sobol part yet."""
    names = [u.name for u in plan.unknowns]
    morris, survivors = screen["indices"], screen["survivors"]
    return {"schema": SCHEMA, "version": VERSION,
            "unknowns": {u.name: u.bounds() for u in plan.unknowns}, "tables": plan.tables,
            "seeds": plan.seeds, "signals": list(plan.signals), "methods": plan.methods,
            "floor": plan.floor, "ratios": plan.ratios, "outputs": plan.outputs,
            "morris": {"trajectories": plan.trajectories, "levels": plan.levels,
                       "evaluations": screen["evaluations"], "failed": screen["failed"],
                       "floored": screen.get("floored", {}), "zero_floor": ZERO_FLOOR,
                       "threshold": plan.threshold, "conf_level": CONF_LEVEL,
                       "indices": morris, "survivors": survivors,
                       "inert": [n for n in names if n not in survivors],
                       "strongest": _strongest(morris, plan.outputs, names),
                       "reach": reach(screen["y"], plan.outputs, plan.targets)},
            "sobol": None, "spec": plan.spec.to_dict(), "options": plan.options or {},
            "rng_seed": plan.rng_seed}


def reach(y: np.ndarray, outputs: list[dict], targets: dict[str, TargetTable]) -> dict:
    """Per cell and ratio: the lowest and highest value over the evaluated candidates
    (``y`` holds logs), the target, and whether the target lies between them: a target
    outside was reached by no candidate anywhere in the bounds the screen sampled."""
    out = {}
    for j, entry in enumerate(outputs):
        if entry["kind"] == "misfit":
            continue
        column = y[:, j][np.isfinite(y[:, j])]
        if not len(column):
            continue
        target = output_target(entry, targets)
        low, high = float(np.exp(column.min())), float(np.exp(column.max()))
        out[entry["name"]] = {"low": low, "high": high, "target": target,
                              "reached": low <= target <= high}
    return out


def _survivors(morris: dict, outputs: list[dict], names: list[str],
               threshold: float) -> list[str]:
    """The unknowns whose mu_star reaches ``threshold`` on some cell or ratio (an output
    undefined somewhere keeps every unknown: nothing shows they are inert)."""
    keep = set()
    for entry in outputs:
        if entry["kind"] == "misfit":
            continue
        indices = morris[entry["name"]]
        if indices is None:
            return list(names)
        keep |= {n for n in names if indices[n]["mu_star"] >= threshold}
    return [n for n in names if n in keep]


def _strongest(morris: dict, outputs: list[dict], names: list[str]) -> dict:
    """Per unknown, the output it moves most and its mu_star there."""
    out = {}
    for name in names:
        best = max(((entry["name"], morris[entry["name"]][name]["mu_star"])
                    for entry in outputs if morris[entry["name"]] is not None),
                   key=lambda pair: pair[1], default=(None, None))
        out[name] = {"output": best[0], "mu_star": best[1]}
    return out


def _sobol(run, unknowns: list[Unknown], survivors: list[str], samples: int, outputs,
           rng_seed: int, sobol_sample, sobol_analyze) -> dict:
    """Saltelli's sampling over the survivors, the others at the middle of their bounds."""
    problem = {"num_vars": len(survivors), "names": survivors,
               "bounds": [[0.0, 1.0]] * len(survivors)}
    z = sobol_sample.sample(problem, samples, calc_second_order=False, seed=rng_seed)
    columns = [survivors.index(u.name) if u.name in survivors else None for u in unknowns]
    units = np.array([[row[c] if c is not None else 0.5 for c in columns] for row in z])
    y, failed, floored = run(units)
    indices = _indices(lambda col: sobol_analyze.analyze(
        problem, col, calc_second_order=False, num_resamples=RESAMPLES,
        conf_level=CONF_LEVEL, seed=rng_seed), y, outputs, survivors,
        ("S1", "S1_conf", "ST", "ST_conf"))
    return {"samples": samples, "evaluations": len(units), "failed": failed,
            "floored": floored,
            "conf_level": CONF_LEVEL, "unknowns": survivors,
            "fixed": {u.name: u.value(0.5) for u in unknowns if u.name not in survivors},
            "indices": indices}
