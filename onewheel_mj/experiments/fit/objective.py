"""The fit's objective: the runs of one candidate (every target table, method and seed, on
common random numbers) and the weighted misfit of their cells against the targets.

A cell is (table, method, signal). Its residual is the log ratio of the simulated mean over
seeds to the target, r = log(mean / target); its weight is 1 / sigma^2 with
sigma^2 = (se / mean)^2 + floor^2, se the standard error of the mean over the seeds (the
relative standard error is the standard error of log(mean) to first order) and ``floor`` a
relative model-error floor, so that no cell with little seed noise dominates. The misfit is
chi^2 = sum r^2 / sigma^2 over the chosen cells. Cells whose target is 0 (the passive
method's force) are left out: their log ratio does not exist.

``sigmas`` fixes every cell's sigma instead (``fit --sigma fixed``, the default): a
candidate's own seed spread forgives it when it hunts (a limit cycle on one seed of eight
makes a large mean and a larger standard error), so its residuals would count for little.
:func:`fixed_sigmas` takes them from a pilot run before the search: the reference candidate
(every unknown at the middle of its bounds) and 15 more from a seeded Latin hypercube
(``--sigma-pilot``). Per cell sqrt(floor^2 + s^2), s the median over the pilot of the cell's
robust relative standard error over the seeds (1.4826 times the median absolute deviation,
over sqrt(n) and the median), which one or two hunting seeds of eight do not move, nor a
few pilot candidates whose cell is unusually noisy (one reference alone weighed Table 3's
forces at a thirtieth: its seed spread there was 0.35, the median candidate's 0.05).

With ``ratios`` the cells of every method but A are its ratios to A instead (the paper's
claims are in them): per seed, the method's value over A's on the same excitation, their
mean and its standard error against the target's ratio. A's own cells stay absolute (they
set the amplitude), and so does the force (A's is 0).
"""

from __future__ import annotations

import math

import numpy as np

from onewheel_mj.experiments.batch import StudyFailed, for_method, run_groups
from onewheel_mj.experiments.fit.ranges import Unknown
from onewheel_mj.experiments.fit.targets import TargetTable
from onewheel_mj.spec import RunSpec

DEFAULT_SIGNALS = ("body_acc", "body_vel", "body_disp", "susp_defl", "force")
DEFAULT_FLOOR = 0.02  # relative; a 2 % model error per cell
SIGMAS = ("fixed", "candidate")  # the cells' sigmas: a pilot's (fixed_sigmas), or each own
MAD_TO_SD = 1.4826  # the normal distribution's standard deviation over its median abs. dev.


def takes(method: str, option: str) -> bool:
    """True if ``method`` takes the controller option ``option``."""
    from onewheel_mj.controllers import options_for

    return option in options_for(method, {option: None})


def table_spec(base: RunSpec, table: TargetTable, method: str, params: dict,
               unknowns: list[Unknown], options: dict | None = None) -> RunSpec:
    """The spec of one method of one table at the candidate ``params``: the table's
    bandwidth, the method, and each unknown that applies (to this table; a controller option
    only to the methods that take it)."""
    spec = for_method(base.replace(bandwidth=table.bandwidth), method, options)
    changes = {}
    for unknown in unknowns:
        if unknown.table not in (None, table.name):
            continue
        if unknown.path.startswith("controller.") and not takes(
                method, unknown.path.split(".", 1)[1]):
            continue
        changes[unknown.path] = params[unknown.name]
    return spec.replace(**changes) if changes else spec


def select_tables(names, targets: dict[str, TargetTable], what: str) -> list[str]:
    """``names`` as distinct names of target tables, or a ParameterError naming ``what``."""
    from onewheel_mj.errors import ParameterError

    names = [str(n) for n in names]
    for name in names:
        if name not in targets:
            raise ParameterError(f"{what} {name}: no such target table; tables: "
                                 f"{', '.join(targets)}")
    if not names or len(set(names)) != len(names):
        raise ParameterError(f"{what} needs distinct table names, got {names}")
    return names


def cells(targets: dict[str, TargetTable], tables: list[str],
          signals=DEFAULT_SIGNALS, methods=None) -> list[tuple[str, str, str]]:
    """The (table, method, signal) cells of ``tables`` with a nonzero target."""
    out = []
    for name in tables:
        for method, values in targets[name].cells.items():
            if methods is not None and method not in methods:
                continue
            out.extend((name, method, s) for s in signals if values.get(s))
    return out


def run_candidates(base: RunSpec, targets: dict[str, TargetTable], unknowns: list[Unknown],
                   seeds: list[int], candidates: list[dict], options: dict | None = None,
                   progress=None, jobs: int = 1) -> list[dict]:
    """For each candidate, ``{"cells": {table: {method: {signal: [per-seed values]}}}}``
    (``{"error": message}`` naming the first of its runs that diverged), from one
    :func:`run_groups` call for the whole batch (a batched engine gets every run at once; a
    candidate that diverges costs only its own runs, the others keep theirs). A single
    candidate that diverges raises :class:`StudyFailed` instead."""
    pairs = [(name, method) for name, table in targets.items() for method in table.methods]
    groups = {}
    for i, params in enumerate(candidates):
        specs = [table_spec(base, targets[name], method, params, unknowns, options)
                 for name, method in pairs]
        groups[i] = [spec.replace(seed=s) for spec in specs for s in seeds]
    outcomes = run_groups(groups, progress, "", jobs)
    if len(candidates) == 1 and isinstance(outcomes[0], StudyFailed):
        raise outcomes[0]
    out, n = [], len(seeds)
    for i in range(len(candidates)):
        if isinstance(outcomes[i], StudyFailed):
            out.append({"error": str(outcomes[i])})
            continue
        cells: dict = {name: {} for name in targets}
        for k, (name, method) in enumerate(pairs):
            runs = outcomes[i][k * n:(k + 1) * n]
            cells[name][method] = {key: [r.rms[key] for r in runs] for key in runs[0].rms}
        out.append({"cells": cells})
    return out


def cell_stats(values, index=None) -> tuple[float, float]:
    """Mean and standard error over seeds (``index`` resamples the seeds)."""
    v = np.asarray(values, dtype=float)
    if index is not None:
        v = v[index]
    n = len(v)
    se = float(v.std(ddof=1) / math.sqrt(n)) if n > 1 else 0.0
    return float(v.mean()), se


def cell_values(record: dict, targets: dict[str, TargetTable], cell: tuple,
                ratios: bool = False) -> tuple[np.ndarray, float]:
    """A cell's per-seed values in ``record`` and its target (``ratios``: the active methods'
    cells as ratios to A's on the same seeds, see the module docstring)."""
    name, method, signal = cell
    values = np.asarray(record["cells"][name][method][signal], dtype=float)
    target = targets[name].cells[method][signal]
    passive = targets[name].cells["A"].get(signal)
    if ratios and method != "A" and passive:
        values = values / np.asarray(record["cells"][name]["A"][signal], dtype=float)
        target = target / passive
    return values, target


def residuals(record: dict, targets: dict[str, TargetTable], chosen: list[tuple],
              floor: float = DEFAULT_FLOOR, index=None, ratios: bool = False,
              sigmas: dict | None = None) -> dict[tuple, tuple[float, float]]:
    """Each cell's (log ratio, sigma) for one candidate's record (``ratios``, ``sigmas``:
    see the module docstring; ``sigmas`` maps a cell to its fixed sigma)."""
    out = {}
    for cell in chosen:
        values, target = cell_values(record, targets, cell, ratios)
        mean, se = cell_stats(values, index)
        if mean <= 0:
            out[cell] = (math.inf, 1.0)
            continue
        sigma = sigmas[cell] if sigmas is not None else math.sqrt((se / mean) ** 2
                                                                  + floor ** 2)
        out[cell] = (math.log(mean / target), sigma)
    return out


def misfit(record: dict, targets: dict[str, TargetTable], chosen: list[tuple],
           floor: float = DEFAULT_FLOOR, index=None, ratios: bool = False,
           sigmas: dict | None = None) -> float:
    """chi^2 of the chosen cells (inf for a failed candidate)."""
    if "error" in record:
        return math.inf
    return float(sum((r / s) ** 2 for r, s in
                     residuals(record, targets, chosen, floor, index, ratios,
                               sigmas).values()))


DEFAULT_PILOT = 16  # candidates whose median seed spread sets the fixed sigmas


def dof(n_cells: int, unknowns: list[Unknown]) -> int:
    """The degrees of freedom of a fit of ``unknowns`` to ``n_cells`` cells: the cells less
    the numeric unknowns (an integer range, a filter's order, counts; a choice among named
    values does not). Every chi^2/dof the project prints divides by this."""
    return n_cells - sum(1 for u in unknowns if u.numeric)


def reference_params(unknowns: list[Unknown]) -> dict:
    """The pilot's first candidate (:func:`pilot_params`): every unknown at the middle of its
    bounds (the middle choice of a list)."""
    return {u.name: u.value(0.5) for u in unknowns}


def pilot_params(unknowns: list[Unknown], size: int = DEFAULT_PILOT,
                 seed: int = 0) -> list[dict]:
    """The pilot of :func:`fixed_sigmas`: the reference candidate and ``size - 1`` more from a
    Latin hypercube over the bounds, seeded (the same unknowns, size and seed give the same
    pilot, so a state file's pilot is found again)."""
    from scipy.stats import qmc

    out = [reference_params(unknowns)]
    if size > 1:
        units = qmc.LatinHypercube(d=len(unknowns), seed=seed + 7919).random(size - 1)
        out += [{u.name: u.value(x) for u, x in zip(unknowns, row, strict=True)}
                for row in units]
    return out


def pilot_records(history: list[dict], unknowns: list[Unknown], size: int = DEFAULT_PILOT,
                  seed: int = 0) -> list[dict]:
    """The pilot's finished records (a failed candidate has no cells) among a saved fit's
    evaluations (a state file's history); empty unless every pilot candidate is there (a
    fit made with ``--sigma candidate``, before ``--sigma`` or with another pilot size)."""
    from onewheel_mj.experiments.fit.search import _key

    by_params = {_key(r["params"]): r for r in history}
    keys = [_key(p) for p in pilot_params(unknowns, size, seed)]
    if not all(k in by_params for k in keys):
        return []
    return [by_params[k] for k in keys if "cells" in by_params[k]]


def saved_pilot_sigmas(history: list[dict], unknowns: list[Unknown],
                       targets: dict[str, TargetTable], chosen: list[tuple], size: int,
                       seed: int, where: str) -> dict[tuple, float]:
    """A saved fit's fixed sigmas, from the pilot its history holds (:func:`pilot_records`),
    or a ParameterError naming ``where`` (the state file) when it holds none of ``size``."""
    from onewheel_mj.errors import ParameterError

    pilot = pilot_records(history, unknowns, size, seed)
    if not pilot:
        raise ParameterError(f"{where} holds no pilot of {size} candidates (a fit made before "
                             f"--sigma, with --sigma candidate or another --sigma-pilot)")
    return fixed_sigmas(pilot, targets, chosen)


def median_sigmas(history: list[dict], chosen: list[tuple],
                  floor: float = DEFAULT_FLOOR) -> dict:
    """Per cell sqrt(floor^2 + s^2), s the median over the evaluations in ``history`` of the
    cell's relative standard error over the seeds: sigmas the same for every candidate,
    for ranking the evaluations of fits made with other sigmas (or pooled from several)."""
    out = {}
    for cell in chosen:
        rel = []
        for record in history:
            mean, se = cell_stats(record["cells"][cell[0]][cell[1]][cell[2]])
            if mean > 0:
                rel.append(se / mean)
        out[cell] = math.sqrt(floor ** 2 + float(np.median(rel)) ** 2)
    return out


def robust_relative_se(values) -> float:
    """The relative standard error of the mean of ``values`` from their median absolute
    deviation (0 for fewer than 2 values or a median <= 0)."""
    v = np.asarray(values, dtype=float)
    median = float(np.median(v)) if len(v) else 0.0
    if len(v) < 2 or median <= 0:
        return 0.0
    mad = float(np.median(np.abs(v - median)))
    return MAD_TO_SD * mad / math.sqrt(len(v)) / median


def fixed_sigmas(records: dict | list[dict], targets: dict[str, TargetTable],
                 chosen: list[tuple], floor: float = DEFAULT_FLOOR,
                 ratios: bool = False) -> dict[tuple, float]:
    """Per cell sqrt(floor^2 + s^2), s the median over the pilot's ``records`` (one record:
    itself) of the cell's robust relative standard error (:func:`robust_relative_se`)."""
    records = [records] if isinstance(records, dict) else list(records)
    if not records:
        raise ValueError("fixed_sigmas needs at least one finished record")
    return {cell: math.sqrt(floor ** 2 + float(np.median([robust_relative_se(
        cell_values(r, targets, cell, ratios)[0]) for r in records])) ** 2) for cell in chosen}
