"""Per-seed values of a study's runs, as its JSON keeps them (so that anyone can redo the
statistics): :func:`seed_values`."""

from __future__ import annotations

from onewheel_mj.experiments.ride import seed_comfort
from onewheel_mj.metrics import RESULT_KEYS
from onewheel_mj.runner import RunResult


def seed_values(results: list[RunResult]) -> dict[str, list]:
    """``{"seed": [...], "body_acc": [...], ..., "J": [...], "saturated": [...],
    "comfort": {"a_w": [...], ...}}`` over ``results`` in run order: each RMS key and J
    [SI units], the saturated samples, and the ride comfort and road holding values
    (:func:`.ride.seed_comfort`)."""
    out: dict[str, list] = {"seed": [r.spec.seed if r.spec is not None else r.meta.get("seed")
                                     for r in results]}
    for key in RESULT_KEYS:
        out[key] = [float(r.rms[key]) for r in results]
    out["saturated"] = [int(r.saturated) for r in results]
    out["comfort"] = seed_comfort(results)
    return out
