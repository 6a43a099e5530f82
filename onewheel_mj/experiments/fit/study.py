"""``fit``: which values of the declared unknowns make the model reproduce the target tables.

Every candidate runs every method of every target table on the same seeds (common random
numbers); the misfit (:mod:`.objective`) uses the cells of the tables in ``fit_on``, and
the other tables are predicted. The optimiser (:mod:`.optimize`) is stopped by the budget;
the uncertainty (:mod:`.uncertainty`) comes from profiles over the evaluations and a
bootstrap over seeds. Cross-validation fits on each table alone and on all of them, sharing
the evaluations (a candidate's runs do not depend on which tables its misfit uses).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from onewheel_mj.errors import ParameterError, is_number
from onewheel_mj.experiments.batch import Progress, StudyFailed, check_seeds
from onewheel_mj.experiments.fit import objective, uncertainty
from onewheel_mj.experiments.fit import profile as prof
from onewheel_mj.experiments.fit.optimize import DEFAULT_CMA_STEP, check_optimizer, minimise
from onewheel_mj.experiments.fit.ranges import Unknown, current_value, parse_unknown
from onewheel_mj.experiments.fit.search import Search
from onewheel_mj.experiments.fit.targets import TargetTable, paper_targets, targets_to_dict
from onewheel_mj.experiments.study import Study, StudyResult, register
from onewheel_mj.metrics import RESULT_KEYS
from onewheel_mj.runner import check
from onewheel_mj.spec import RunSpec

SCHEMA = "onewheel-mj/fit"
VERSION = 1
DEFAULT_UNKNOWNS = ("actuator.dead_time=5..40ms", "road_rms=1.0..2.0mm")
DEFAULT_SEEDS = 8
DEFAULT_BUDGET = 60


def check_unknowns(texts, base: RunSpec, targets: dict[str, TargetTable],
                   options: dict | None = None) -> list[Unknown]:
    """The unknowns of ``texts``, each checked at its bounds (every choice) for every method
    of every table it applies to, before any run."""
    unknowns = [u if isinstance(u, Unknown) else parse_unknown(u, base) for u in texts]
    if not unknowns:
        raise ParameterError("--unknowns needs at least one NAME=LOW..HIGH")
    names = [u.name for u in unknowns]
    if len(set(names)) != len(names):
        twice = sorted(n for n in names if names.count(n) > 1)[0]
        raise ParameterError(f"--unknowns names {twice} twice")
    for u in unknowns:
        if u.table is not None and u.table not in targets:
            raise ParameterError(f"--unknowns {u.name}: no target table {u.table!r}; tables: "
                                 f"{', '.join(targets)}")
        for other in unknowns:
            if other is not u and other.path == u.path and (
                    u.table is None or other.table is None or u.table == other.table):
                raise ParameterError(f"--unknowns {u.name} and {other.name} set the same field "
                                     f"{u.path} on the same table")
        if u.path in ("seed", "backend", "controller", "controller.name",
                      "excitation.bandwidth", "bandwidth"):
            raise ParameterError(f"--unknowns {u.name}: {u.path} is set by the study, not fitted")
        applies = False
        for table in targets.values():
            if u.table not in (None, table.name):
                continue
            for method in table.methods:
                if u.path.startswith("controller.") and not objective.takes(
                        method, u.path.split(".", 1)[1]):
                    continue
                applies = True
                points = u.choices if not u.numeric else (u.value(0.0), u.value(1.0))  # as run
                for value in points:
                    params = {v.name: (value if v is u else v.value(0.5)) for v in unknowns}
                    try:
                        check(objective.table_spec(base, table, method, params, unknowns,
                                                   options))
                    except ParameterError as exc:
                        raise ParameterError(f"--unknowns {u.name}={value}: {exc}") from None
        if not applies:
            raise ParameterError(f"--unknowns {u.name}: no method of the target tables takes "
                                 f"{u.path}")
    return unknowns


def fit(
    spec: RunSpec | None = None,
    unknowns=DEFAULT_UNKNOWNS,
    targets: dict[str, TargetTable] | None = None,
    tables=None,
    fit_on=None,
    seeds: int | list[int] = DEFAULT_SEEDS,
    budget: int = DEFAULT_BUDGET,
    signals=objective.DEFAULT_SIGNALS,
    methods=None,
    floor: float = objective.DEFAULT_FLOOR,
    optimizer: str = "de",
    cross_validate: bool = False,
    options: dict | None = None,
    state=None,
    progress: Progress | None = None,
    jobs: int = 1,
    rng_seed: int = 0,
    resamples: int = 200,
    ratios: bool = False,
    profile_budget: int = 0,
    posterior: bool = False,
    sigma: str = "fixed",
    sigma_pilot: int = objective.DEFAULT_PILOT,
    start: dict | None = None,
    cma_step: float = DEFAULT_CMA_STEP,
) -> dict:
    """Fit ``unknowns`` to the target tables; return the JSON-ready result (:class:`Fit`'s
    plan and execute).

    Parameters
    ----------
    spec : RunSpec
        The rig and excitation the unknowns change (its controller and bandwidth are set per
        table and method; its ``road_rms`` is used unless an unknown sets it).
    unknowns : list of str or Unknown
        ``NAME[@TABLE]=LOW..HIGH`` or ``NAME=a,b`` (:mod:`.ranges`).
    targets : dict of TargetTable
        Default: the paper's Tables 2 and 3.
    tables : list of str
        The tables run (default: every target table); ``fit_on`` those the misfit uses
        (default: all of ``tables``), the rest are predicted.
    signals, methods : the cells the misfit uses (methods default: every method of a table).
    floor : relative model-error floor of each cell's sigma (:mod:`.objective`).
    ratios : the active methods' cells as ratios to A on the same seeds (:mod:`.objective`).
    cross_validate : also fit on each table alone and on all of them.
    profile_budget : evaluations per profile bin, the other unknowns minimised
        (:mod:`.profile`; 0: the profile over the search's evaluations). The main fit only.
    posterior : a posterior of the numeric unknowns on a surrogate of the misfit
        (:func:`.uncertainty.posterior`; the fit extra). The main fit only.
    sigma : {"fixed", "candidate"}
        The cells' sigmas: the median seed spread of a pilot of ``sigma_pilot`` candidates
        (the middle of the bounds and a seeded Latin hypercube), fixed before the search
        (default), or each candidate's own seed spread (which forgives a candidate that
        hunts; :mod:`.objective`).
    state : path of a state file: resumed from if it exists, written after each batch.
    start : dict, optional
        ``{unknown name: value}`` (a fit's best parameters): where the search starts
        (CMA-ES's mean, Nelder-Mead's first vertex, the first member of DE's population)
        instead of the middle of the bounds; an unknown it does not name starts at its
        field's value in ``spec``.
    cma_step : CMA-ES's initial step, in units of the bounds (default 0.3; smaller to
        refine around ``start``).

    Returns
    -------
    dict
        ``{"schema", "version", "unknowns": {name: [low, high]}, "fit_on": [...],
        "best": {"params", "misfit", "misfit_by_table"}, "uncertainty": {...}, "tables":
        {name: {"bandwidth", "paper": cells, "model": cells, "stderr": cells,
        "residual": cells}}, "history": [...], "cross_validation": {...}, ...}``.
    """
    study = Fit()
    plan = study.plan(spec, unknowns=unknowns, targets=targets, tables=tables, fit_on=fit_on,
                      seeds=seeds, budget=budget, signals=signals, methods=methods,
                      floor=floor, optimizer=optimizer, cross_validate=cross_validate,
                      options=options, state=state, rng_seed=rng_seed, resamples=resamples,
                      ratios=ratios, profile_budget=profile_budget, posterior=posterior,
                      sigma=sigma, sigma_pilot=sigma_pilot, start=start,
                      cma_step=cma_step)
    return study.execute(plan, progress, jobs).data


@dataclass(frozen=True)
class FitPlan:
    """The checked inputs of :class:`Fit` (see :func:`fit`): ``targets`` only the tables
    run, ``unknowns`` parsed and checked, ``chosen`` each table's cells the misfit may use."""

    spec: RunSpec
    unknowns: list
    targets: dict
    tables: list[str]
    fit_on: list[str]
    seeds: list[int]
    budget: int
    signals: tuple
    methods: list[str] | None
    floor: float
    optimizer: str
    cross_validate: bool
    options: dict | None
    state: object
    rng_seed: int
    resamples: int
    ratios: bool
    profile_budget: int
    posterior: bool
    sigma: str
    sigma_pilot: int
    chosen: dict
    start: dict | None = None
    cma_step: float = DEFAULT_CMA_STEP

    def config(self) -> dict:
        """What a state file must match to be resumed from."""
        return {"unknowns": {u.name: u.bounds() for u in self.unknowns},
                "tables": self.tables, "targets": targets_to_dict(self.targets),
                "seeds": self.seeds, "spec": self.spec.to_dict(),
                "options": self.options or {}, "optimizer": self.optimizer,
                "rng_seed": self.rng_seed,
                # only when set, so that the states of searches from the centre still resume
                **({"start": self.start} if self.start is not None else {}),
                **({"cma_step": self.cma_step} if self.cma_step != DEFAULT_CMA_STEP
                   else {})}

    def fits(self) -> list[list[str]]:
        """The table sets fitted on: ``fit_on`` first, then (cross-validation) each table
        alone and all of them."""
        runs = [self.fit_on]
        if self.cross_validate:
            runs += [[name] for name in self.tables if [name] != self.fit_on]
            if sorted(self.fit_on) != sorted(self.tables):
                runs.append(self.tables)
        return runs


@register
class Fit(Study):
    """The unknowns fitted to target tables (module docstring); its runs are not kept."""

    name = "fit"
    report = "onewheel_mj.report.fit_tables:format_fit"
    document = "onewheel_mj.experiments.study:as_written"
    figures = "onewheel_mj.report.fit_plots:fit_figures"

    def plan(self, spec: RunSpec | None = None, unknowns=DEFAULT_UNKNOWNS,
             targets: dict[str, TargetTable] | None = None, tables=None, fit_on=None,
             seeds: int | list[int] = DEFAULT_SEEDS, budget: int = DEFAULT_BUDGET,
             signals=objective.DEFAULT_SIGNALS, methods=None,
             floor: float = objective.DEFAULT_FLOOR, optimizer: str = "de",
             cross_validate: bool = False, options: dict | None = None, state=None,
             rng_seed: int = 0, resamples: int = 200, ratios: bool = False,
             profile_budget: int = 0, posterior: bool = False,
             sigma: str = "fixed",
             sigma_pilot: int = objective.DEFAULT_PILOT, start: dict | None = None,
             cma_step: float = DEFAULT_CMA_STEP) -> FitPlan:
        spec = spec or RunSpec()
        tables, fit_on, targets = _check_tables(targets or paper_targets(), tables, fit_on)
        seeds = check_seeds(seeds)
        check_cells(targets, signals, methods, floor)
        check_options(targets, methods, options)
        _check_search(optimizer, budget, posterior)
        if sigma not in objective.SIGMAS:
            raise ParameterError(f"--sigma {sigma!r}; choose from {', '.join(objective.SIGMAS)}")
        if not (isinstance(sigma_pilot, int) and not isinstance(sigma_pilot, bool)
                and 1 <= sigma_pilot <= 1000):
            raise ParameterError(f"--sigma-pilot must be an integer in 1..1000, got "
                                 f"{sigma_pilot!r}")
        if sigma != "fixed" and sigma_pilot != objective.DEFAULT_PILOT:
            raise ParameterError("--sigma-pilot is used by --sigma fixed only")
        unknowns = check_unknowns(unknowns, spec, targets, options)
        start = _check_start(start, unknowns, spec)
        _check_cma_step(cma_step, optimizer)
        prof.check_per_bin(profile_budget, unknowns)
        chosen = {name: objective.cells(targets, [name], signals, methods) for name in tables}
        for name in fit_on:
            if not chosen[name]:
                raise ParameterError(f"table {name} has no cell with a nonzero target among "
                                     f"the chosen signals and methods")
        return FitPlan(spec, unknowns, targets, tables, fit_on, seeds, budget, signals,
                       methods, floor, optimizer, cross_validate, options, state, rng_seed,
                       resamples, ratios, profile_budget, posterior, sigma, sigma_pilot,
                       chosen, start, cma_step)

    def execute(self, plan: FitPlan, progress: Progress | None = None, jobs: int = 1,
                keep_runs: bool = False) -> StudyResult:
        config = plan.config()

        def evaluate(candidates):
            return objective.run_candidates(plan.spec, plan.targets, plan.unknowns,
                                            plan.seeds, candidates, plan.options, None, jobs)

        memo: dict = {}
        pilot, sigmas = _pilot_sigmas(plan, evaluate, config, memo, progress)

        def chi2(record, cells, index=None):
            return objective.misfit(record, plan.targets, cells, plan.floor, index,
                                    plan.ratios, sigmas)

        fits = {" ".join(on): _fit_on(plan, on, i == 0, evaluate, config, memo, progress,
                                      chi2)
                for i, on in enumerate(plan.fits())}
        return StudyResult(self, _document(plan, fits, pilot, sigmas), {}, plan.seeds)


STATE_KIND = "onewheel-mj/fit-state"


def _pilot_sigmas(plan: FitPlan, evaluate, config: dict, memo: dict,
                  progress: Progress | None) -> tuple[list | None, dict | None]:
    """With ``--sigma fixed``, the pilot's candidates and the cells' sigmas from their runs
    (:func:`.objective.fixed_sigmas`), run once before the search in one batch (those the
    state file holds are taken from it, into ``memo``); (None, None) with ``--sigma
    candidate``."""
    if plan.sigma != "fixed":
        return None, None
    from onewheel_mj.experiments.fit.search import _key, remember

    if plan.state:
        remember(memo, plan.state, STATE_KIND, config)
    pilot = objective.pilot_params(plan.unknowns, plan.sigma_pilot, plan.rng_seed)
    todo = list({_key(p): p for p in pilot if _key(p) not in memo}.values())
    if todo:
        if progress:
            progress(f"[fit] the sigmas' pilot: {len(todo)} candidate(s) (the middle of the "
                     f"bounds and a Latin hypercube), before the search")
        for params, record in zip(todo, evaluate(todo), strict=True):
            memo[_key(params)] = {"params": params, **record}
    finished = [memo[_key(p)] for p in pilot if "cells" in memo[_key(p)]]
    if not finished:
        raise StudyFailed(f"--sigma fixed: every candidate of the pilot failed (first: "
                          f"{memo[_key(pilot[0])].get('error')}); narrow the bounds or use "
                          f"--sigma candidate")
    chosen = [c for name in plan.tables for c in plan.chosen[name]]
    return pilot, objective.fixed_sigmas(finished, plan.targets, chosen, plan.floor,
                                         plan.ratios)


def _check_tables(targets: dict[str, TargetTable], tables, fit_on):
    """The tables run and fitted on (each a target table; those fitted on among those run),
    and the targets of the tables run."""
    tables = objective.select_tables(tables if tables is not None else list(targets), targets,
                                     "--tables")
    fit_on = objective.select_tables(fit_on if fit_on is not None else tables, targets,
                                     "--fit-on")
    if not set(fit_on) <= set(tables):
        raise ParameterError(f"--fit-on {' '.join(fit_on)}: every fitted table must be among "
                             f"--tables {' '.join(tables)}")
    return tables, fit_on, {name: targets[name] for name in tables}


def check_cells(targets: dict[str, TargetTable], signals, methods, floor) -> None:
    """The signals and methods of the misfit's cells, and its error floor."""
    for signal in signals:
        if signal not in RESULT_KEYS:
            raise ParameterError(f"--signals {signal!r}; known: {', '.join(RESULT_KEYS)}")
    if methods is not None:
        for method in methods:
            if not any(method in t.cells for t in targets.values()):
                raise ParameterError(f"--methods {method!r}: in no target table")
    if not (is_number(floor) and floor >= 0):  # inf would make every misfit 0
        raise ParameterError(f"--floor must be a finite number >= 0, got {floor!r}")


def check_options(targets: dict[str, TargetTable], methods, options: dict | None) -> None:
    """``options`` against what the methods of the cells take: an option none of them
    takes would be taken and ignored."""
    if options:
        from onewheel_mj.controllers import check_study_options

        check_study_options(list(methods) if methods is not None else
                            sorted({m for t in targets.values() for m in t.cells}), options)


def _check_start(start: dict | None, unknowns: list[Unknown], spec: RunSpec) -> dict | None:
    """``start`` as a value within its bounds (or among its choices) for every unknown: an
    unknown it does not name starts at its field's value in ``spec`` (a controller option's
    default), so that a restart may add unknowns. A value for a field that is not an
    unknown would be silently dropped: refused."""
    if start is None:
        return None
    if not isinstance(start, dict):
        raise ParameterError(f"--start: the start point must be an object of unknown values, "
                             f"got {start!r}")
    names = [u.name for u in unknowns]
    extra = [name for name in start if name not in names]
    if extra:
        raise ParameterError(f"--start sets {', '.join(extra)}, not among the --unknowns "
                             f"({', '.join(names)}): declare it an unknown or fix it with --set")
    out = {}
    for u in unknowns:
        given = u.name in start
        value = start[u.name] if given else current_value(spec, u.path)
        what = (f"--start {u.name}={value!r}" if given else
                f"--start has no value for the unknown {u.name}, and its nominal {value!r}")
        if u.choices is not None:
            if value not in u.choices:
                raise ParameterError(f"{what} is not among its choices "
                                     f"{', '.join(map(str, u.choices))}")
        elif not (is_number(value) and u.low - 1e-12 <= value <= u.high + 1e-12):
            raise ParameterError(f"{what} is outside its bounds {u.low:g}..{u.high:g}")
        out[u.name] = value
    return out


def _check_cma_step(cma_step, optimizer: str) -> None:
    if not (is_number(cma_step) and 0 < cma_step <= 1):
        raise ParameterError(f"--cma-step must be a number in (0, 1], got {cma_step!r}")
    if optimizer != "cma" and cma_step != DEFAULT_CMA_STEP:
        raise ParameterError("--cma-step is used by --optimizer cma only")


def _check_search(optimizer: str, budget, posterior: bool) -> None:
    check_optimizer(optimizer)
    if not (isinstance(budget, int) and budget >= 1):
        raise ParameterError(f"--budget must be an integer >= 1, got {budget!r}")
    if posterior:
        uncertainty.check_posterior_packages()


def _fit_on(plan: FitPlan, on: list[str], main: bool, evaluate, config: dict, memo: dict,
            progress: Progress | None, chi2) -> dict:
    """One search fitted on the tables ``on`` (the ``main`` one resumes from the state file
    and has the profile and posterior), sharing ``memo``'s evaluations; its summary.
    ``chi2(record, cells, index=None)`` is the misfit of ``cells``."""
    use = [c for name in on for c in plan.chosen[name]]

    def score(record):
        return chi2(record, use)

    label = f"[fit on {' '.join(on)}] "
    search = Search(evaluate, score, plan.budget, config, plan.state if main else None,
                    (lambda m: progress(label + m)) if progress else None,
                    kind=STATE_KIND, memo=memo)
    minimise(search, plan.unknowns, plan.optimizer, start=plan.start, seed=plan.rng_seed,
             cma_step=plan.cma_step)
    extra = ([], {})
    if main and plan.profile_budget and search.best is not None:
        extra = prof.profile_search(
            lambda b: Search(evaluate, score, b, config, None, None, kind=STATE_KIND,
                             memo=memo),
            plan.unknowns, search.best["params"], plan.profile_budget, plan.rng_seed,
            save=search.save)
    return _summary(search, plan.unknowns, plan.targets, plan.chosen, use, on, chi2,
                    len(plan.seeds), plan.resamples, plan.rng_seed, extra,
                    plan.posterior and main)


def _document(plan: FitPlan, fits: dict, pilot: list | None,
              sigmas: dict | None) -> dict:
    """The JSON-ready result: the main fit's summary with the inputs (with ``--sigma fixed``
    the pilot's candidates, the first the reference, and the cells' sigmas), and the
    cross-validation's fits."""
    main = fits[" ".join(plan.fit_on)]
    out = {"schema": SCHEMA, "version": VERSION,
           "unknowns": {u.name: u.bounds() for u in plan.unknowns}, "fit_on": plan.fit_on,
           **main, "signals": list(plan.signals), "methods": plan.methods, "floor": plan.floor,
           "ratios": plan.ratios, "sigma": plan.sigma,
           **({"reference": {"params": pilot[0], "pilot": pilot,
                             "pilot_size": plan.sigma_pilot, "sigmas": _nested(sigmas)}}
              if sigmas is not None else {}),
           "seeds": plan.seeds, "budget": plan.budget, "optimizer": plan.optimizer,
           "start": plan.start, "cma_step": plan.cma_step if plan.optimizer == "cma" else None,
           "spec": plan.spec.to_dict(), "options": plan.options or {}}
    if plan.cross_validate:
        out["cross_validation"] = {k: {key: v[key] for key in ("best", "uncertainty")}
                                   for k, v in fits.items()}
    return out


def _nested(sigmas: dict) -> dict:
    """``{(table, method, signal): sigma}`` as ``{table: {method: {signal: sigma}}}``."""
    out: dict = {}
    for (name, method, signal), sigma in sigmas.items():
        out.setdefault(name, {}).setdefault(method, {})[signal] = sigma
    return out


def _summary(search: Search, unknowns, targets, chosen, use, on, chi2, n_seeds, resamples,
             rng_seed, extra=((), {}), posterior=False) -> dict:
    best = search.best
    history = [{"params": r["params"], "misfit": r["score"],
                "misfit_by_table": _by_table(r, targets, chosen, chi2)}
               for r in search.history]
    if best is None:
        return {"best": None, "history": history, "tables": {}, "uncertainty": {},
                "evaluations": {"run": search.evaluated, "from_state": search.replayed}}
    dof = objective.dof(len(use), unknowns)
    records, points = list(extra[0]), extra[1]
    profile = uncertainty.profiles(search.history + records, unknowns, dof)
    if points:
        profile["unknowns"].update(prof.summarise(points, unknowns, profile["threshold"]))
        profile["evaluations"] = len(records)
    boot = uncertainty.bootstrap(
        search.history, unknowns, lambda r, index: chi2(r, use, index), n_seeds, resamples,
        rng_seed)
    return {
        "best": {"params": best["params"], "misfit": best["score"], "cells": len(use),
                 "dof": dof, "misfit_by_table": _by_table(best, targets, chosen, chi2)},
        "uncertainty": {"profile": profile, "bootstrap": boot,
                        "identified": uncertainty.identified(profile, boot, unknowns),
                        **({"posterior": uncertainty.posterior(
                            search.history + records, unknowns, dof, rng_seed)}
                           if posterior else {})},
        "tables": _tables_of(best, targets, on),
        "best_by_table": _best_by_table(search.history, targets, chosen, chi2),
        "history": history,
        "evaluations": {"run": search.evaluated, "from_state": search.replayed},
    }


def _best_by_table(history, targets, chosen, chi2) -> dict:
    """For each table alone, the evaluated candidate that fits it best and its misfit on
    every table: a cross-validation over the evaluations made (no extra runs; a search of
    its own, ``cross_validate``, may find a better candidate)."""
    out = {}
    for name in targets:
        scored = [(chi2(r, chosen[name]), r) for r in history if "cells" in r]
        if not scored:
            continue
        _, record = min(scored, key=lambda pair: pair[0])
        out[name] = {"params": record["params"],
                     "misfit_by_table": _by_table(record, targets, chosen, chi2)}
    return out


def _by_table(record, targets, chosen, chi2) -> dict:
    return {name: chi2(record, chosen[name]) for name in targets}


def _tables_of(record: dict, targets: dict[str, TargetTable], on: list[str]) -> dict:
    """Per table: the target ("paper"), the model's mean, standard error and log residual."""
    out = {}
    for name, table in targets.items():
        model, stderr, residual = {}, {}, {}
        for method, values in record["cells"][name].items():
            stats = {k: objective.cell_stats(v) for k, v in values.items()}
            model[method] = {k: s[0] for k, s in stats.items()}
            stderr[method] = {k: s[1] for k, s in stats.items()}
            residual[method] = {k: (_log_ratio(model[method][k], table.cells[method].get(k)))
                                for k in table.cells.get(method, {})}
        out[name] = {"bandwidth": table.bandwidth, "fitted": name in on,
                     "paper": table.cells, "model": model, "stderr": stderr,
                     "residual": residual}
    return out


def _log_ratio(model: float, target: float | None) -> float | None:
    if not target or model <= 0:
        return None
    return math.log(model / target)
