"""``tune``: minimise J, or another metric, over a method's parameters with bounds (the
controller the paper tuned by hand), on common random numbers, resumable.

The objective is the mean over seeds of J (the default), of an RMS value or of a ride
comfort and road holding value (:data:`OBJECTIVES`: the ISO 2631-1 Wk-weighted a_w, the
VDV, the dynamic tyre load...); every evaluation keeps the others beside it, and the
result reports them for the paper's and the best parameters.

The parameters are controller options (:func:`onewheel_mj.controllers.options_for`:
fuzzy scaling and gains, compensator, g_d and the observer pole, skyhook damping, LQR
weights), declared ``NAME=LOW..HIGH``. The search starts from the paper's values (the
options' defaults) with a bounded Nelder-Mead (or differential evolution), through a
budgeted, memoised search whose state file is written after every evaluation
(:mod:`onewheel_mj.experiments.fit.search`): an interrupted tuning given the same state
file resumes where it stopped. The amplitude is calibrated on A at the nominal spec (the
paper's protocol) unless the spec's is to be used as it is. The paper's and the best
parameters are then run, unchanged, at the robustness bandwidth (2.5 Hz, amplitude kept: the
paper's Table 3 protocol).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from onewheel_mj.errors import ParameterError
from onewheel_mj.experiments import ride
from onewheel_mj.experiments.batch import (
    Progress,
    StudyFailed,
    check_seeds,
    for_method,
    run_specs,
)
from onewheel_mj.experiments.calibration import calibrate
from onewheel_mj.experiments.fit.optimize import check_optimizer, minimise
from onewheel_mj.experiments.fit.ranges import Unknown, current_value, parse_unknown
from onewheel_mj.experiments.fit.search import Search, saved_records
from onewheel_mj.experiments.study import Study, StudyResult, register
from onewheel_mj.metrics import RMS_KEYS
from onewheel_mj.runner import check
from onewheel_mj.spec import RunSpec

SCHEMA = "onewheel-mj/tune"
VERSION = 1
DEFAULT_PARAMS = {
    "B": ("beta=0..100", "gamma=-500..0", "s_max=1..10"),
    "C": ("beta=0..100", "gamma=-500..0", "s_max=1..10", "lead_ratio=1..10"),
    "D": ("beta=0..100", "s_max=1..10", "g_d=0..10000", "observer_pole=20..300"),
    "skyhook": ("sky_damping=0..600",),
    "lqr": ("voltage_weight=1e-5..1e-2", "susp_defl_weight=0.01..1"),
}
DEFAULT_SEEDS = 8
DEFAULT_BUDGET = 40
ROBUSTNESS_BANDWIDTH = 2.5
DEFAULT_OBJECTIVE = "J"
# What can be minimised: J, an RMS value, or a comfort and road holding value that a
# controller moves (not the static tyre load; the travel ratio is the travel used over a
# constant).
COMFORT_OBJECTIVES = ("a_w", "vdv", "crest_factor", "mtvv", "tyre_load_dyn_rms",
                      "tyre_load_ratio", "tyre_liftoff_fraction", "susp_travel_used")
OBJECTIVES = ("J", *RMS_KEYS, *COMFORT_OBJECTIVES)


def check_objective(objective) -> str:
    """``objective`` if it is one of :data:`OBJECTIVES`, else ParameterError naming it."""
    if objective not in OBJECTIVES:
        raise ParameterError(f"--objective {objective!r}; choose from {', '.join(OBJECTIVES)}")
    return objective


def objective_of(runs, objective: str) -> list[float]:
    """The ``objective``'s value on each of ``runs`` (J, an RMS key or a comfort key)."""
    if objective == "J" or objective in RMS_KEYS:
        return [float(r.rms[objective]) for r in runs]
    return [float(r.comfort[objective]) for r in runs]


def check_params(method: str, texts, spec: RunSpec) -> list[Unknown]:
    """The tuned parameters: controller options of ``method`` with bounds, checked at both
    bounds before any run."""
    from onewheel_mj.controllers import METHODS, options_for

    if method not in METHODS:
        raise ParameterError(f"--method {method!r}; choose from {', '.join(METHODS)}")
    if texts is None:
        if method not in DEFAULT_PARAMS:
            raise ParameterError(f"method {method} has no default parameters to tune; give "
                                 f"--params NAME=LOW..HIGH")
        texts = DEFAULT_PARAMS[method]
    base = for_method(spec, method)
    params = []
    for text in texts:
        name = text.split("=", 1)[0].strip()
        option = name.removeprefix("controller.")
        if option not in options_for(method, {option: None}):
            raise ParameterError(f"--params {name}: method {method} has no option {option!r}")
        unknown = parse_unknown(f"controller.{option}={text.split('=', 1)[1]}"
                                if "=" in text else text, base, "--params")
        unknown = Unknown(option, unknown.path, unknown.low, unknown.high, unknown.choices,
                          None, unknown.integer, unknown.step)
        for value in unknown.bounds():
            try:
                check(base.replace(**{unknown.path: value}))
            except ParameterError as exc:
                raise ParameterError(f"--params {option}={value}: {exc}") from None
        params.append(unknown)
    if not params or len({p.name for p in params}) != len(params):
        raise ParameterError("--params needs distinct option names")
    return params


def tune(
    spec: RunSpec | None = None,
    method: str = "D",
    params=None,
    bandwidth: float = 5.0,
    seeds: int | list[int] = DEFAULT_SEEDS,
    budget: int = DEFAULT_BUDGET,
    optimizer: str = "nelder-mead",
    state=None,
    calibrate_amplitude: bool = True,
    robustness_bandwidth: float | None = ROBUSTNESS_BANDWIDTH,
    progress: Progress | None = None,
    jobs: int = 1,
    on_update=None,
    options: dict | None = None,
    objective: str = DEFAULT_OBJECTIVE,
) -> dict:
    """Tune ``method``'s ``params`` to minimise the mean ``objective`` (J by default, or any
    of :data:`OBJECTIVES`) over ``seeds``; return the JSON-ready result ``{"objective",
    "paper": {"params", "J", ...}, "best": {"params", "J", ...}, "history": [...],
    "robustness": {...}, ...}`` (:class:`Tune`'s plan and execute). ``on_update(result)``
    is called with the partial result after every evaluation (for writing it
    incrementally). ``options`` are the method's other controller options (a fitted rig's),
    the start of the tuned ones included."""
    study = Tune()
    plan = study.plan(spec, method=method, params=params, bandwidth=bandwidth, seeds=seeds,
                      budget=budget, optimizer=optimizer, state=state,
                      calibrate_amplitude=calibrate_amplitude,
                      robustness_bandwidth=robustness_bandwidth, on_update=on_update,
                      options=options, objective=objective)
    return study.execute(plan, progress, jobs).data


@dataclass(frozen=True)
class TunePlan:
    """The checked inputs of :class:`Tune` (see :func:`tune`); ``base``: the method at the
    tuning bandwidth, before the calibration; ``paper``: the options' default values."""

    spec: RunSpec
    base: RunSpec
    method: str
    unknowns: list
    paper: dict
    bandwidth: float
    robustness_bandwidth: float | None
    seeds: list[int]
    budget: int
    optimizer: str
    state: object
    calibrate_amplitude: bool
    on_update: Callable | None
    objective: str = DEFAULT_OBJECTIVE


@register
class Tune(Study):
    """A method's options tuned for J or another objective (module docstring); its runs
    are not kept."""

    name = "tune"
    report = "onewheel_mj.report.fit_tables:format_tune"
    document = "onewheel_mj.experiments.study:as_written"
    figures = "onewheel_mj.report.fit_plots:tune_figures"

    def plan(self, spec: RunSpec | None = None, method: str = "D", params=None,
             bandwidth: float = 5.0, seeds: int | list[int] = DEFAULT_SEEDS,
             budget: int = DEFAULT_BUDGET, optimizer: str = "nelder-mead", state=None,
             calibrate_amplitude: bool = True,
             robustness_bandwidth: float | None = ROBUSTNESS_BANDWIDTH,
             on_update: Callable | None = None, options: dict | None = None,
             objective: str = DEFAULT_OBJECTIVE) -> TunePlan:
        from onewheel_mj.experiments.reproduce import check_bandwidths

        objective = check_objective(objective)
        spec = spec or RunSpec()
        bandwidth = check_bandwidths([bandwidth], "--bandwidth")[0]
        if robustness_bandwidth is not None:
            robustness_bandwidth = check_bandwidths([robustness_bandwidth],
                                                    "--robustness-bandwidth")[0]
        seeds = check_seeds(seeds)
        check_optimizer(optimizer)
        base = for_method(spec.replace(bandwidth=bandwidth), method, options)
        unknowns = check_params(method, params, base)
        paper = {u.name: current_value(base, u.path) for u in unknowns}
        plan = TunePlan(spec, base, method, unknowns, paper, bandwidth, robustness_bandwidth,
                        seeds, budget, optimizer, state, calibrate_amplitude, on_update,
                        objective)
        if state:  # a bad or foreign state file is refused before the calibration runs
            saved_records(state, STATE_KIND, state_config(plan, base), unknown=("spec",))
        return plan

    def execute(self, plan: TunePlan, progress: Progress | None = None, jobs: int = 1,
                keep_runs: bool = False) -> StudyResult:
        road_rms = plan.spec.excitation.road_rms
        if plan.calibrate_amplitude:
            road_rms = calibrate(for_method(plan.base, "A"), plan.seeds, progress=progress,
                                 label="[calibration] ", jobs=jobs).road_rms
        base = plan.base.replace(road_rms=road_rms)

        def spec_of(candidate, at=base):
            return at.replace(**{f"controller.{k}": v for k, v in candidate.items()})

        result = _search(plan, base, road_rms, spec_of, progress, jobs)
        if plan.robustness_bandwidth is not None and result["best"]:
            result["robustness"] = _robustness(spec_of, base, result, plan,
                                               progress, jobs)
        return StudyResult(self, result, {}, plan.seeds)


STATE_KIND = "onewheel-mj/tune-state"


def state_config(plan: TunePlan, base: RunSpec) -> dict:
    """What a tuning's state file is written for, ``base`` the spec at the calibrated
    amplitude (before the calibration: all of it but the spec can be checked)."""
    config = {"method": plan.method, "params": {u.name: u.bounds() for u in plan.unknowns},
              "bandwidth": plan.bandwidth, "seeds": plan.seeds, "spec": base.to_dict(),
              "optimizer": plan.optimizer}
    if plan.objective != "J":  # a J state file of before the objectives is J's still
        config["objective"] = plan.objective
    return config


def _search(plan: TunePlan, base: RunSpec, road_rms: float, spec_of, progress,
            jobs: int) -> dict:
    """The budgeted search from the paper's values; the result without its robustness."""
    say = progress or (lambda message: None)
    unknowns, seeds, objective = plan.unknowns, plan.seeds, plan.objective
    config = state_config(plan, base)

    def evaluate(candidates):
        out = []
        for candidate in candidates:  # one at a time: a diverging candidate fails alone
            try:
                runs = run_specs([spec_of(candidate).replace(seed=s) for s in seeds], None,
                                 "", jobs)
            except StudyFailed as exc:
                out.append({"J": None, "error": str(exc)})
                continue
            out.append(_record(runs, objective))
        return out

    def report(message):
        say(f"[tune {plan.method}] {message}")
        if plan.on_update:
            plan.on_update(_result(search, result_base(), plan.paper, unknowns, objective))

    def result_base():
        return {"schema": SCHEMA, "version": VERSION, "method": plan.method,
                "objective": objective,
                "bandwidth": plan.bandwidth, "params": {u.name: u.bounds() for u in unknowns},
                "seeds": seeds, "budget": plan.budget, "optimizer": plan.optimizer,
                "road_rms": road_rms, "spec": base.to_dict()}

    search = Search(evaluate, _scorer(objective), plan.budget, config, plan.state, report,
                    what=objective, kind=STATE_KIND)
    search([plan.paper])  # the paper's parameters: the first evaluation and the start
    minimise(search, unknowns, plan.optimizer, start=plan.paper)
    return _result(search, result_base(), plan.paper, unknowns, objective)


def _record(runs, objective: str) -> dict:
    """One evaluation: mean J over the seeds and each seed's, what J does not weigh
    (:func:`_costs`), the comfort and road holding means, and for another objective than
    J its mean and per-seed values."""
    values = [r.rms["J"] for r in runs]
    record = {"J": sum(values) / len(values), "per_seed_J": values, **_costs(runs),
              "comfort": ride.means(runs)}
    if objective != "J":
        per_seed = objective_of(runs, objective)
        record.update(objective_value=sum(per_seed) / len(per_seed),
                      per_seed_objective=per_seed)
    return record


def objective_value(record: dict | None, objective: str) -> float | None:
    """An evaluation's value of ``objective`` (None for a failed one or none yet)."""
    if not record:
        return None
    return record.get("J") if objective == "J" else record.get("objective_value")


def _scorer(objective: str) -> Callable[[dict], float]:
    """The search's score of a record: the objective's mean, inf for a failed candidate."""
    def score(record: dict) -> float:
        value = objective_value(record, objective)
        return math.inf if value is None or not math.isfinite(value) else value

    return score


# What J does not weigh, beside it: the mean over seeds of these RMS values, and the share of
# samples the valve saturates on (a tuning that buys comfort with travel or force shows it).
COSTS = ("body_acc", "susp_defl", "tyre_defl", "force")


def _costs(runs) -> dict:
    samples = sum(len(r.series["t"]) for r in runs)
    return {"rms": {key: sum(r.rms[key] for r in runs) / len(runs) for key in COSTS},
            "saturated_fraction": sum(r.saturated for r in runs) / samples if samples else 0.0}


def _entry(record: dict | None, params: dict, objective: str) -> dict:
    """A result's paper or best entry: the parameters, J, the objective's value and (for
    evaluations made since they were recorded) the costs J does not weigh and the comfort
    and road holding means."""
    entry = {"params": params, "J": record["J"] if record else None}
    if objective != "J":
        entry["objective_value"] = objective_value(record, objective)
    for key in ("rms", "saturated_fraction", "comfort"):
        if record and key in record:
            entry[key] = record[key]
    return entry


def at_bounds(params: dict, unknowns: list[Unknown]) -> list[str]:
    """The numeric parameters of ``params`` that sit on a bound of their search range: the
    optimum may lie beyond it."""
    out = []
    for u in unknowns:
        if u.numeric and u.name in params:
            tol = 1e-9 * (u.high - u.low)
            if abs(params[u.name] - u.low) <= tol or abs(params[u.name] - u.high) <= tol:
                out.append(u.name)
    return out


def _result(search: Search, base: dict, paper: dict, unknowns: list[Unknown],
            objective: str) -> dict:
    first = search.history[0] if search.history else None
    best = search.best
    return {**base,
            "paper": _entry(first, paper, objective),
            "best": ({**_entry(best, best["params"], objective),
                      "at_bounds": at_bounds(best["params"], unknowns)} if best else None),
            "history": [_history_entry(r, objective) for r in search.history],
            "evaluations": {"run": search.evaluated, "from_state": search.replayed}}


def _history_entry(record: dict, objective: str) -> dict:
    entry = {"params": record["params"], "J": record["J"]}
    if objective != "J":
        entry["objective_value"] = objective_value(record, objective)
    if "error" in record:
        entry["error"] = record["error"]
    return entry


def _robustness(spec_of, base: RunSpec, result: dict, plan: TunePlan, progress,
                jobs) -> dict:
    """The paper's and the best parameters, and A, unchanged at the robustness bandwidth
    (amplitude kept), and A at the tuning bandwidth: J (and another objective's value)
    and the ratio to passive."""
    bandwidth, seeds, objective = plan.robustness_bandwidth, plan.seeds, plan.objective
    at = base.replace(bandwidth=bandwidth)
    out = {"bandwidth": bandwidth}
    label = f"[{bandwidth:g} Hz, unchanged] "
    for name, spec in (("A", for_method(at, "A")),
                       ("paper", spec_of(result["paper"]["params"], at)),
                       ("best", spec_of(result["best"]["params"], at))):
        try:
            runs = run_specs([spec.replace(seed=s) for s in seeds], progress, label, jobs)
            out[name] = _summary(runs, objective)
        except StudyFailed as exc:
            out[name] = {"J": None, "error": str(exc)}
    runs = run_specs([for_method(base, "A").replace(seed=s) for s in seeds], None, "", jobs)
    result["passive"] = _summary(runs, objective)
    for name in ("paper", "best"):
        if out[name]["J"] is not None and out["A"]["J"]:
            out[name]["ratio_to_A"] = out[name]["J"] / out["A"]["J"]
        value, passive = (out[k].get("objective_value") for k in (name, "A"))
        if value is not None and passive:
            out[name]["objective_ratio_to_A"] = value / passive
    return out


def _summary(runs, objective: str) -> dict:
    """Mean J over ``runs``, with another objective's mean beside it."""
    out = {"J": sum(r.rms["J"] for r in runs) / len(runs)}
    if objective != "J":
        values = objective_of(runs, objective)
        out["objective_value"] = sum(values) / len(values)
    return out
