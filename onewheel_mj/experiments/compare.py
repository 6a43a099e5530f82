"""Contact and Coulomb friction against the ideal ODE (docs/model.md §13): ``onewheel compare``.

One excitation and one controller go through every variant of the rig, on the
same seeds:

=========================  ===========================================================
variant                    what
=========================  ===========================================================
``ode3``                   the 3-DOF ideal equations (scipy): the reference
``ode2``                   the reduced 2-DOF equations (table mass neglected)
``mujoco none``            the MuJoCo rig with ideal guides (it is also "coulomb 0 N")
``mujoco coulomb F N``     joint ``frictionloss`` F [N] on the body and on the wheel
``mujoco contact F N``     two bushings per mass on horizontal preload springs against
                           the pole capsules, friction ``mu``, preload ``F / (2 mu)``
                           per bushing (``preloads`` gives explicit preloads instead)
=========================  ===========================================================

For every method and variant the study reports (means over the seeds):

* the RMS of the paper's signals and J (:mod:`onewheel_mj.metrics`);
* ``diff_vs_ode3``: the difference from the 3-DOF ODE *on the same seed*,
  RMS(x - x_ode3) / RMS(x_ode3) for z1 (``body_disp``) and z1'' (``body_acc``);
* ``stick_fraction``: the fraction of the 10 ms samples at which the body
  (wheel) moves relative to its poles slower than :data:`STICK_THRESHOLD`,
  |z1'| (|z2'|) < 1 mm/s; the poles are fixed to the ground, so the relative
  velocity is the mass's own. Why 1 mm/s: the sliding motion has an RMS
  velocity of 30-60 mm/s, so a frictionless rig spends only ~2-3 % of its
  samples below 1 mm/s (its zero crossings; the frictionless rows report this
  baseline), while MuJoCo's soft Coulomb friction lets a "stuck" mass creep at
  v = (1 - d)/d f/(b m) ~ f/(950 m) under a net force f (impedance d = 0.9,
  b = 2/(0.95 x 20 ms) for the default solimp/solref), i.e. at most ~0.2 mm/s for the
  body and ~0.8 mm/s for the wheel at 10 N: every stuck sample counts, few sliding
  ones do.
  Contact mode creeps faster (up to a few mm/s): its stuck phases partly escape
  this threshold, which is one of its limits (see ``holding_fraction``);
* ``holding_fraction``: the fraction of samples at which the guide friction,
  recovered from the series as the residual of the equation of motion
  (:func:`guide_friction`), is below 90 % of the nominal sliding force: stuck
  in the model's own sense (frictionless variants: None);
* ``diff_vs_coulomb`` (contact rows): the contact rig against the Coulomb rig at the
  same sliding force on the same seed, relative to Coulomb's RMS and to the friction's
  own effect RMS(coulomb - none);
* ``friction_peak``: the largest recovered guide friction [N] (contact mode
  exceeds its nominal force when the bushings' normal force fluctuates);
* the wall time of one run (the simulation, not the model's compilation).

``calibrate=True`` adds a second view: for every MuJoCo variant the excitation
amplitude is recalibrated on Method A (:mod:`.calibration`) so that A's mean
RMS body acceleration is the paper's 0.8732 m/s^2 *with that friction*, and
every method runs again at that amplitude (``entry["calibrated"]``). Friction
damps the passive rig, so with the amplitude fixed friction lowers A's body
acceleration; the calibrated view answers "what if the paper's rig had this
friction" (the ODE rows are not recalibrated: the frictionless rig stands for
them within 1 %).

``solver`` (e.g. ``{"impratio": 100}``, ``{"noslip_iterations": 10}``) runs the
MuJoCo variants with changed MuJoCo solver options, a study of the friction
models' limits; :func:`creep` measures how a mass held by friction below its
sliding force creeps (MuJoCo's friction is a soft constraint: no true
stiction).
"""

from __future__ import annotations

import dataclasses
import math
import time as wallclock
from dataclasses import dataclass, field

import numpy as np

from onewheel_mj.experiments.batch import (
    Progress,
    StudyFailed,
    check_seeds,
    for_method,
    statistics,
    worker_pool,
)
from onewheel_mj.metrics import RESULT_KEYS, rms
from onewheel_mj.params import FrictionConfig, ParameterError, RigParams, susp_spring_force
from onewheel_mj.runner import RunResult, check, run
from onewheel_mj.spec import ModelSettings, RunSpec
from onewheel_mj.spec import check_solver as spec_check_solver

DEFAULT_METHODS = ("A", "B", "C", "D")
DEFAULT_LEVELS = (0.0, 1.0, 2.0, 5.0, 10.0)  # N, sliding friction on body and on wheel
DEFAULT_SEEDS = 4
DEFAULT_MU = 0.3
STICK_THRESHOLD = 1e-3  # m/s; see the module docstring for why
HOLDING_RATIO = 0.9  # stuck in the model's sense: guide friction below 90 % of sliding
DIFF_KEYS = ("body_disp", "body_acc")


# --------------------------------------------------------------------------- variants


@dataclass(frozen=True)
class Variant:
    """One row of the study: a backend and, for MuJoCo, a friction configuration."""

    name: str
    backend: str  # "ode", "ode2" or "mujoco"
    friction: FrictionConfig = field(default_factory=FrictionConfig)

    @property
    def mode(self) -> str:
        return self.friction.mode

    @property
    def level(self) -> float:
        """Nominal sliding friction force on each of body and wheel [N]."""
        return self.friction.sliding_force

    def describe(self) -> dict:
        return self.friction.describe()


def _check_number(value, what: str, minimum: float = 0.0, strict: bool = False) -> float:
    ok = (isinstance(value, int | float) and not isinstance(value, bool)
          and math.isfinite(value))
    ok = ok and (value > minimum if strict else value >= minimum)
    if not ok:
        sign = ">" if strict else ">="
        raise ParameterError(f"{what} must be a finite number {sign} {minimum:g}, got {value!r}")
    return float(value)


def make_variants(levels=DEFAULT_LEVELS, mu: float = DEFAULT_MU, preloads=None) -> list[Variant]:
    """The study's rows: ODEs, frictionless rig, Coulomb and contact at each friction level.

    ``levels`` [N] are sliding friction forces on body and wheel (level 0 of the Coulomb
    mode is the frictionless rig and is not repeated; contact mode at 0 N keeps its bushings
    touching the poles without preload, a check of the contact model itself). ``preloads``
    [N per bushing] replace the contact rows' preloads ``level / (2 mu)``.
    """
    levels = sorted({_check_number(v, "friction level [N]") for v in levels})
    mu = _check_number(mu, "mu", strict=True)
    rows = [Variant("ode3", "ode"), Variant("ode2", "ode2"), Variant("mujoco none", "mujoco")]
    rows += [Variant(f"mujoco coulomb {v:g}N", "mujoco", FrictionConfig.from_level("coulomb", v))
             for v in levels if v > 0]
    if preloads is None:
        rows += [Variant(f"mujoco contact {v:g}N", "mujoco",
                         FrictionConfig.from_level("contact", v, mu=mu)) for v in levels]
    else:
        for p in sorted({_check_number(p, "preload [N]") for p in preloads}):
            config = FrictionConfig(mode="contact", mu=mu, preload=p)
            rows.append(Variant(f"mujoco contact {config.sliding_force:g}N (preload {p:g}N)",
                                "mujoco", config))
    return rows


# --------------------------------------------------------------------------- measures


def difference_from(series: dict, reference: dict, keys=DIFF_KEYS) -> dict[str, float]:
    """RMS(x - x_ref) / RMS(x_ref) for each key: the series difference on the same seed."""
    return {k: rms(series[k] - reference[k]) / rms(reference[k]) for k in keys}


def stick_fraction(series: dict, threshold: float = STICK_THRESHOLD) -> dict[str, float]:
    """Fraction of samples with |z1'| (body) and |z2'| (wheel) below ``threshold`` [m/s]."""
    return {mass: float(np.mean(np.abs(series[f"{mass}_vel"]) < threshold))
            for mass in ("body", "wheel")}


def guide_friction(series: dict, params: RigParams) -> dict[str, np.ndarray]:
    """Force of the guide poles on the body and on the wheel [N], from the recorded series.

    The residual of the equations of motion (3)-(4) of docs/model.md with the recorded signals::

        F_body  = m1 z1'' - u + f(z1 - z2) + c (z1' - z2')
        F_wheel = m2 z2'' + u - f(z1 - z2) - c (z1' - z2') + k2' (z2 - z3)

    It is zero to rounding for the ODE and the frictionless rig (the sensors are read after
    ``mj_forward`` at the sample instant), so for the friction variants it is the friction.
    In contact mode m1 and m2 include the bushings (they move with their mass vertically).
    """
    p = params
    spring_damper = (susp_spring_force(p, series["susp_defl"])
                     + p.susp_damping * (series["body_vel"] - series["wheel_vel"]))
    u = series["force"]
    body = p.body_mass * series["body_acc"] - u + spring_damper
    wheel = (p.wheel_mass * series["wheel_acc"] + u - spring_damper
             + p.tyre_stiffness * (series["wheel_disp"] - series["table_disp"]))
    return {"body": body, "wheel": wheel}


def holding_fraction(series: dict, params: RigParams, sliding_force: float,
                     ratio: float = HOLDING_RATIO) -> dict[str, float] | None:
    """Fraction of samples at which the guide friction is below ``ratio`` x sliding force."""
    if sliding_force <= 0:
        return None
    forces = guide_friction(series, params)
    return {mass: float(np.mean(np.abs(f) < ratio * sliding_force))
            for mass, f in forces.items()}


def check_solver(solver: dict | None) -> dict:
    """Validated MuJoCo solver options as a dict (:func:`onewheel_mj.model.check_solver`)."""
    return dict(spec_check_solver(solver or {}))


# --------------------------------------------------------------------------- running


def _run_calls(calls: list[tuple[str, RunSpec]], progress: Progress | None,
               jobs: int) -> list[RunResult]:
    """Every spec, in order, on ``jobs`` forked workers; a progress line per finished run."""
    pool = worker_pool(jobs) if jobs > 1 and len(calls) > 1 else None
    specs = [c for _, c in calls]
    outcomes = map(run, specs) if pool is None else pool.map(run, specs)
    results = []
    for i, ((label, spec), result) in enumerate(zip(calls, outcomes, strict=True)):
        results.append(result)
        if progress:
            progress(f"{label} seed {spec.seed} ({i + 1}/{len(calls)}): body_acc "
                     f"{result.rms['body_acc']:.4f} m/s^2, J {result.rms['J']:.3f}, "
                     f"{result.wall_time:.2f} s")
        if result.diverged:
            raise StudyFailed(f"{label} seed {spec.seed}: {result.diverged}")
    return results


def variant_spec(variant: Variant, base: RunSpec, solver: dict) -> RunSpec:
    """``base`` on the variant's backend and friction (the ODEs take no model options)."""
    if variant.backend != "mujoco":
        return base.replace(backend=variant.backend, model=ModelSettings())
    model = dataclasses.replace(base.model, friction=variant.friction,
                                solver=spec_check_solver(solver))
    return base.replace(backend="mujoco", model=model)


def _summarise(results: list[RunResult], references: list[RunResult] | None, variant: Variant,
               params: RigParams, threshold: float) -> dict:
    mean, spread = statistics(results)
    diffs = ([difference_from(r.series, ref.series) for r, ref in zip(results, references,
                                                                       strict=True)]
             if references is not None else None)
    sticks = [stick_fraction(r.series, threshold) for r in results]
    holds = [holding_fraction(r.series, params, variant.level) for r in results]
    peaks = [{k: float(np.max(np.abs(v))) for k, v in guide_friction(r.series, params).items()}
             for r in results]
    masses = ("body", "wheel")
    return {
        "rms": {k: mean[k] for k in RESULT_KEYS if k != "J"},
        "spread": spread,
        "J": mean["J"],
        "diff_vs_ode3": ({k: float(np.mean([d[k] for d in diffs])) for k in DIFF_KEYS}
                         if diffs else None),
        "diff_vs_ode3_max": ({k: float(np.max([d[k] for d in diffs])) for k in DIFF_KEYS}
                             if diffs else None),
        "stick_fraction": {m: float(np.mean([s[m] for s in sticks])) for m in masses},
        "holding_fraction": (None if holds[0] is None else
                             {m: float(np.mean([h[m] for h in holds])) for m in masses}),
        "friction_peak": {m: float(np.max([p[m] for p in peaks])) for m in masses},
        "wall_time": float(np.mean([r.wall_time for r in results])),
        "saturated": int(sum(r.saturated for r in results)),
        "body_acc_per_seed": [r.rms["body_acc"] for r in results],
    }


def _contact_vs_coulomb(contact: list[RunResult], coulomb: list[RunResult],
                        frictionless: list[RunResult] | None) -> dict:
    """Contact mode against Coulomb mode at the same sliding force, seed by seed (means):
    RMS(contact - coulomb) / RMS(coulomb) and, as ``of_effect_*``, over RMS(coulomb - none),
    the size of the friction's own effect on the series."""
    out = {}
    for key in DIFF_KEYS:
        out[key] = float(np.mean([rms(c.series[key] - k.series[key]) / rms(k.series[key])
                                  for c, k in zip(contact, coulomb, strict=True)]))
        if frictionless is not None:
            out[f"of_effect_{key}"] = float(np.mean([
                rms(c.series[key] - k.series[key]) / rms(k.series[key] - n.series[key])
                for c, k, n in zip(contact, coulomb, frictionless, strict=True)]))
    out["rms_body_acc_ratio"] = float(np.mean([c.rms["body_acc"] / k.rms["body_acc"]
                                               for c, k in zip(contact, coulomb, strict=True)]))
    return out


def _paired_ratio(results: list[RunResult], passive: list[RunResult], key: str) -> dict:
    ratios = np.array([r.rms[key] / a.rms[key] for r, a in zip(results, passive, strict=True)])
    n = len(ratios)
    return {"mean": float(ratios.mean()),
            "stderr": float(ratios.std(ddof=1) / math.sqrt(n)) if n > 1 else 0.0}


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
) -> dict:
    """Run the study on ``spec`` (excitation, rig, settle/duration, timestep, integrator,
    callbacks; its backend, friction and controller are set per row); return a JSON-ready
    dict (see :func:`public`). ``options`` are controller options for the methods that take
    them. ``variants`` replaces the rows built from ``levels``, ``mu`` and ``preloads``
    (:func:`make_variants`).

    Returns ``{"variants": [entry, ...], "ranking": {...}, "meta": {...}}``, one entry per
    method and variant: ``name, method, backend, friction, road_rms, rms, spread, J,
    ratio_to_A, diff_vs_ode3, diff_vs_ode3_max, diff_vs_coulomb (contact rows with a Coulomb
    row at the same force), stick_fraction, holding_fraction, friction_peak, wall_time,
    saturated, calibrated``. With ``keep_series`` the first seed's
    series per method and variant are under ``"_series"`` (not JSON; for the plots).
    """
    from onewheel_mj.controllers import METHODS

    started = wallclock.perf_counter()
    spec = spec or RunSpec()
    options = options or {}
    methods = list(dict.fromkeys(methods))
    if not methods:
        raise ParameterError("--method needs at least one method")
    for m in methods:
        if m not in METHODS:
            raise ParameterError(f"unknown method {m!r}; choose from {', '.join(METHODS)}")
    bandwidth, road_rms = spec.excitation.bandwidth, spec.excitation.road_rms
    stick_threshold = _check_number(stick_threshold, "stick threshold [m/s]", strict=True)
    if not (isinstance(jobs, int) and jobs >= 1):
        raise ParameterError(f"jobs must be an integer >= 1, got {jobs!r}")
    seeds = check_seeds(seeds)
    solver = check_solver(solver)
    if solver and calibrate:
        raise ParameterError("--calibrate runs through the standard rig; it cannot be combined "
                             "with solver options")
    rows = variants if variants is not None else make_variants(levels, mu, preloads)
    if not rows:
        raise ParameterError("no variants to compare")
    names = [v.name for v in rows]
    if len(set(names)) != len(names):
        raise ParameterError(f"variant names must be unique, got {names}")
    params = spec.rig
    from onewheel_mj.controllers import check_study_options

    check_study_options(methods, options)
    row_specs = {v.name: variant_spec(v, spec, solver) for v in rows}
    calls = [(f"[{m} {v.name}]", for_method(row_specs[v.name], m, options).replace(seed=s))
             for m in methods for v in rows for s in seeds]
    for _, call in calls[::len(seeds)]:  # every controller is built once before any run
        check(call)
    flat = iter(_run_calls(calls, progress, jobs))
    results = {m: {v.name: [next(flat) for _ in seeds] for v in rows} for m in methods}

    reference = "ode3" if "ode3" in names else None
    coulomb_at = {v.level: v.name for v in rows if v.mode == "coulomb"}
    entries = []
    for m in methods:
        refs = results[m][reference] if reference else None
        for v in rows:
            entry = {"name": v.name, "method": m, "backend": v.backend,
                     "friction": v.describe(), "road_rms": road_rms}
            entry.update(_summarise(results[m][v.name], refs, v, params, stick_threshold))
            twin = coulomb_at.get(v.level) if v.mode == "contact" else None
            entry["diff_vs_coulomb"] = (
                _contact_vs_coulomb(results[m][v.name], results[m][twin],
                                    results[m].get("mujoco none"))
                if twin else None)
            entry["ratio_to_A"] = (
                {k: _paired_ratio(results[m][v.name], results["A"][v.name], k)
                 for k in ("body_acc", "J")} if "A" in methods else None)
            entry["calibrated"] = None
            entries.append(entry)

    calibrations = {}
    if calibrate:
        calibrations = _calibrated_view(methods, rows, seeds, spec, options, progress, jobs)
        for entry in entries:
            entry["calibrated"] = calibrations.get(entry["name"], {}).get(entry["method"])

    out = {
        "variants": entries,
        "ranking": ranking(entries, methods, rows),
        "meta": {
            "methods": methods, "seeds": seeds, "bandwidth": bandwidth, "road_rms": road_rms,
            "levels": sorted({v.level for v in rows if v.mode != "none"}),
            "mu": mu, "preloads": list(preloads) if preloads is not None else None,
            "solver": solver or None, "calibrated": bool(calibrate),
            "stick_threshold": stick_threshold, "holding_ratio": HOLDING_RATIO,
            "options": options, "spec": spec.to_dict(),
            "params_changed": _params_changed(params),
            "definitions": {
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
                "diff_vs_coulomb": "contact rows: mean over seeds of RMS(contact - coulomb) / "
                                   "RMS(coulomb) at the same sliding force; of_effect_*: over "
                                   "RMS(coulomb - none) instead; rms_body_acc_ratio: "
                                   "contact / coulomb",
            },
            "wall_time_total": None,
        },
    }
    out["meta"]["wall_time_total"] = wallclock.perf_counter() - started
    if keep_series:
        out["_series"] = {m: {v.name: results[m][v.name][0].series for v in rows}
                          for m in methods}
        out["_variants"] = rows
        out["_params"] = params
    return out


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


def _calibrated_view(methods, rows, seeds, spec: RunSpec, options: dict, progress,
                     jobs) -> dict:
    """Per MuJoCo variant: recalibrate on A with that friction, rerun every method there."""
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
        calls = [(f"{label.strip()} {m}", for_method(calibrated, m, options).replace(seed=s))
                 for m in others for s in seeds]
        flat = iter(_run_calls(calls, progress, jobs))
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
                "ratio_to_A": ({k: _paired_ratio(per_method[m], per_method["A"], k)
                                for k in ("body_acc", "J")} if "A" in methods else None),
            }
    return out


# --------------------------------------------------------------------------- findings


SIGNIFICANCE = 2.0  # standard errors of the paired per-seed ratio


def _pairwise(a: list[float], b: list[float]) -> int:
    """+1 (-1) if ``a`` is above (below) ``b`` by more than :data:`SIGNIFICANCE` standard errors
    of the per-seed ratio a/b on the same seeds, 0 if they cannot be told apart."""
    ratio = np.asarray(a) / np.asarray(b)
    excess = float(ratio.mean()) - 1.0
    n = len(ratio)
    stderr = float(ratio.std(ddof=1)) / math.sqrt(n) if n > 1 else 0.0
    return int(np.sign(excess)) if abs(excess) > SIGNIFICANCE * stderr else 0


def _ranking_of(per_seed: dict[str, list[float]]) -> dict:
    """Methods sorted by their mean per-seed body acceleration ratio to the first method,
    largest first; ``>`` between neighbours that differ significantly, ``~`` otherwise."""
    methods = list(per_seed)
    ref = np.asarray(per_seed[methods[0]])
    key = {m: float(np.mean(np.asarray(v) / ref)) for m, v in per_seed.items()}
    ordered = sorted(methods, key=key.get, reverse=True)
    text = ordered[0]
    for hi, lo in zip(ordered, ordered[1:], strict=False):
        text += (" > " if _pairwise(per_seed[hi], per_seed[lo]) > 0 else " ~ ") + lo
    pairs = {f"{a}-{b}": _pairwise(per_seed[a], per_seed[b])
             for i, a in enumerate(methods) for b in methods[i + 1:]}
    return {"order": text, "sequence": " > ".join(ordered), "pairs": pairs}


def ranking(entries: list[dict], methods: list[str], rows: list[Variant]) -> dict | None:
    """The methods' order by RMS body acceleration per variant (largest first), and per
    friction mode the smallest level at which it changes from the frictionless rig's:
    ``first_reorder`` (the sorted sequence differs at all) and ``first_reversal`` (a pair
    ordered significantly without friction is significantly reversed: the robust answer).
    Significance: the paired per-seed ratio differs from 1 by more than 2 standard errors."""
    if len(methods) < 2:
        return None
    by_name = {(e["name"], e["method"]): e for e in entries}

    def table(view: str) -> dict[str, dict]:
        out = {}
        for v in rows:
            cells = {m: by_name[(v.name, m)] for m in methods}
            if view == "calibrated":
                if any(c["calibrated"] is None for c in cells.values()):
                    continue
                cells = {m: c["calibrated"] for m, c in cells.items()}
            out[v.name] = _ranking_of({m: c["body_acc_per_seed"] for m, c in cells.items()})
        return out

    result = {"by": "RMS body acceleration, paired over seeds, largest first ('>' differs by "
                    f"more than {SIGNIFICANCE:g} standard errors, '~' does not)"}
    for view in ("fixed", "calibrated"):
        orders = table(view)
        base = orders.get("mujoco none")
        if not base:
            continue
        first_reorder, first_reversal = {}, {}
        for mode in ("coulomb", "contact"):
            levels = sorted((v.level, v.name) for v in rows if v.mode == mode and v.level > 0)
            first_reorder[mode] = next((lv for lv, n in levels
                                        if orders[n]["sequence"] != base["sequence"]), None)
            first_reversal[mode] = next((lv for lv, n in levels if any(
                sign and orders[n]["pairs"][pair] == -sign
                for pair, sign in base["pairs"].items())), None)
        result[view] = {"order": {n: o["order"] for n, o in orders.items()},
                        "pairs": {n: o["pairs"] for n, o in orders.items()},
                        "frictionless": base["order"], "first_reorder": first_reorder,
                        "first_reversal": first_reversal}
    return result


def creep(mode: str, level: float = 10.0, fraction: float = 0.7, seconds: float = 3.0,
          mu: float = DEFAULT_MU, solver: dict | None = None, timestep: float = 5e-4,
          params: RigParams | None = None) -> dict:
    """How far a rig held by friction slides under a steady force below its friction level.

    No excitation; from t = 0 a constant valve voltage gives a steady cylinder force
    ``fraction * level`` between body and wheel (its step response peaks 16 % higher, still
    below ``level`` for fraction <= 0.85). With ideal Coulomb friction nothing moves. Returns
    the suspension deflection as a fraction of the frictionless equilibrium u / k1 at 0.5, 1
    and ``seconds`` s, and the mean creep rate between 0.5 and 1 s [m/s].
    """
    from onewheel_mj.excitation import zero_force

    params = params or RigParams()
    _check_number(level, "friction level [N]", strict=True)
    if not 0 < fraction < 1:
        raise ParameterError(f"fraction must lie in (0, 1), got {fraction!r}")
    force = fraction * level
    voltage = force / params.actuator.force_per_volt
    friction = (FrictionConfig.from_level(mode, level, mu=mu) if mode != "none"
                else FrictionConfig())
    kwargs = dict(method="const", friction=friction, settle=0.0, duration=seconds,
                  excitation=zero_force(seconds + 0.01, params.support_stiffness),
                  method_options={"voltage": voltage}, params=params, timestep=timestep)
    solver = check_solver(solver)
    result = run(backend="mujoco", solver=solver, **kwargs)
    d = result.series["susp_defl"]
    t = result.series["t"]
    free = force / params.susp_stiffness  # inside the soft zone for force < k1 a = 9.5 N

    def at(time: float) -> float:
        return float(d[int(np.argmin(np.abs(t - time)))])

    return {
        "mode": mode, "level": level, "force": force, "solver": solver or None,
        "timestep": timestep, "free_deflection": free,
        "deflection_fraction": {"0.5": at(0.5) / free, "1": at(1.0) / free,
                                f"{seconds:g}": float(d[-1]) / free},
        "creep_rate": (at(1.0) - at(0.5)) / 0.5,
        "wall_time": result.wall_time,
    }


LIMIT_CASES = (
    ("none", {}), ("coulomb", {}), ("coulomb", {"noslip_iterations": 10}),
    ("contact", {}), ("contact", {"impratio": 10}), ("contact", {"impratio": 100}),
    ("contact", {"noslip_iterations": 10}),
    ("contact", {"cone": "pyramidal", "noslip_iterations": 10}),
)


def limits(level: float = 10.0, mu: float = DEFAULT_MU, seconds: float = 3.0,
           params: RigParams | None = None) -> list[dict]:
    """:func:`creep` for each friction model and solver setting of :data:`LIMIT_CASES`."""
    return [creep(mode, level, mu=mu, solver=solver, seconds=seconds, params=params)
            for mode, solver in LIMIT_CASES]


def public(result: dict) -> dict:
    """The JSON part of :func:`compare`'s result (no report text, no series)."""
    return {k: v for k, v in result.items() if not k.startswith("_")}
