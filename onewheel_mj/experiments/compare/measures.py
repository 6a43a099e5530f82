"""What the friction study measures on each run's series, and a variant's summary over seeds.

See :mod:`onewheel_mj.experiments.compare` for the definitions and why
:data:`STICK_THRESHOLD` is 1 mm/s.
"""

from __future__ import annotations

import numpy as np

from onewheel_mj.experiments import stats
from onewheel_mj.experiments.batch import per_seed, statistics
from onewheel_mj.experiments.compare.variants import Variant
from onewheel_mj.experiments.limits import limit_counts
from onewheel_mj.experiments.records import seed_values
from onewheel_mj.metrics import RESULT_KEYS, rms
from onewheel_mj.params import RigParams, susp_spring_force
from onewheel_mj.runner import RunResult

STICK_THRESHOLD = 1e-3  # m/s; see the package docstring for why
HOLDING_RATIO = 0.9  # stuck in the model's sense: guide friction below 90 % of sliding
DIFF_KEYS = ("body_disp", "body_acc")
MASSES = ("body", "wheel")


def difference_from(series: dict, reference: dict, keys=DIFF_KEYS) -> dict[str, float]:
    """RMS(x - x_ref) / RMS(x_ref) for each key: the series difference on the same seed."""
    return {k: rms(series[k] - reference[k]) / rms(reference[k]) for k in keys}


def stick_fraction(series: dict, threshold: float = STICK_THRESHOLD) -> dict[str, float]:
    """Fraction of samples with |z1'| (body) and |z2'| (wheel) below ``threshold`` [m/s]."""
    return {mass: float(np.mean(np.abs(series[f"{mass}_vel"]) < threshold))
            for mass in MASSES}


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


def friction_peak(series: dict, params: RigParams) -> dict[str, float]:
    """The largest recovered guide friction on body and wheel [N]."""
    return {k: float(np.max(np.abs(v))) for k, v in guide_friction(series, params).items()}


def summarise(results: list[RunResult], references: list[RunResult] | None, variant: Variant,
              params: RigParams, threshold: float) -> dict:
    """One variant's entry over the seeds: RMS means and spread, J, the difference from the
    reference runs on the same seeds (None without them), stick and holding fractions,
    friction peak, wall time, saturated samples, the per-seed body acceleration and every
    per-seed value (``per_seed``)."""
    mean, spread = statistics(results)
    diffs = ([difference_from(r.series, ref.series)
              for r, ref in zip(results, references, strict=True)]
             if references is not None else None)
    sticks = [stick_fraction(r.series, threshold) for r in results]
    holds = [holding_fraction(r.series, params, variant.level) for r in results]
    peaks = [friction_peak(r.series, params) for r in results]
    return {
        "rms": {k: mean[k] for k in RESULT_KEYS if k != "J"},
        "spread": spread,
        "J": mean["J"],
        "diff_vs_ode3": ({k: float(np.mean([d[k] for d in diffs])) for k in DIFF_KEYS}
                         if diffs else None),
        "diff_vs_ode3_max": ({k: float(np.max([d[k] for d in diffs])) for k in DIFF_KEYS}
                             if diffs else None),
        "stick_fraction": {m: float(np.mean([s[m] for s in sticks])) for m in MASSES},
        "holding_fraction": (None if holds[0] is None else
                             {m: float(np.mean([h[m] for h in holds])) for m in MASSES}),
        "friction_peak": {m: float(np.max([p[m] for p in peaks])) for m in MASSES},
        "wall_time": float(np.mean([r.wall_time for r in results])),
        **limit_counts(results),  # saturated, saturated_fraction, stop_hits, stop_fraction
        "body_acc_per_seed": [r.rms["body_acc"] for r in results],
        "per_seed": seed_values(results),
    }


def contact_vs_coulomb(contact: list[RunResult], coulomb: list[RunResult],
                       frictionless: list[RunResult] | None) -> dict:
    """Contact mode against Coulomb mode at the same sliding force, seed by seed (means):
    RMS(contact - coulomb) / RMS(coulomb) and, as ``of_effect_*``, over RMS(coulomb - none),
    the size of the friction's own effect on the series; ``rms_body_acc_ratio`` is the paired
    ratio contact / coulomb of the RMS body acceleration."""
    out = {}
    for key in DIFF_KEYS:
        out[key] = float(np.mean([rms(c.series[key] - k.series[key]) / rms(k.series[key])
                                  for c, k in zip(contact, coulomb, strict=True)]))
        if frictionless is not None:
            out[f"of_effect_{key}"] = float(np.mean([
                rms(c.series[key] - k.series[key]) / rms(k.series[key] - n.series[key])
                for c, k, n in zip(contact, coulomb, frictionless, strict=True)]))
    out["rms_body_acc_ratio"] = stats.paired_ratio(
        per_seed(contact, ("body_acc",))["body_acc"],
        per_seed(coulomb, ("body_acc",))["body_acc"])["mean"]
    return out
