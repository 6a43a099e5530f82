"""Ride comfort and road holding over a study's seeds: the per-seed values
(:mod:`onewheel_mj.comfort`, one run each), their mean and sample standard deviation, and
the paired ratio to Method A, which every study's table and JSON carry beside J.

Numbers only: the inputs are run results or per-seed lists, nothing here formats a table.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from onewheel_mj.comfort import COMFORT_KEYS
from onewheel_mj.experiments import stats

# What a study's second block of its printed table shows (the issue-23 set): the weighted
# r.m.s., the dose, the dynamic / static tyre load, the lift-off share and the travel used.
TABLE_KEYS = ("a_w", "vdv", "tyre_load_ratio", "tyre_liftoff_fraction", "susp_travel_used")
# The keys with a paired ratio to Method A: a share of time (often 0 for A) has none.
RATIO_KEYS = ("a_w", "vdv", "tyre_load_ratio", "susp_travel_used")


def seed_comfort(results) -> dict[str, list]:
    """Every :data:`~onewheel_mj.comfort.COMFORT_KEYS` value over ``results``
    (:class:`~onewheel_mj.runner.RunResult`, in run order): ``{key: [value per run]}``;
    a value is None where it does not exist (the travel ratio without bump stops)."""
    per_run = [r.comfort for r in results]
    return {key: [_number(c.get(key)) for c in per_run] for key in COMFORT_KEYS}


def _number(value) -> float | None:
    return None if value is None else float(value)


def mean_sd(per_seed: Mapping[str, Sequence]) -> tuple[dict, dict]:
    """Mean and sample standard deviation (ddof 1; 0.0 for one value) of each key; both
    None for a key with a None among its values."""
    mean, sd = {}, {}
    for key, values in per_seed.items():
        if not values or any(v is None for v in values):
            mean[key] = sd[key] = None
            continue
        v = np.asarray(values, dtype=float)
        mean[key] = float(np.mean(v))
        sd[key] = float(np.std(v, ddof=1)) if len(v) > 1 else 0.0
    return mean, sd


def paired_ratios(per_seed: Mapping[str, Sequence], reference: Mapping[str, Sequence],
                  keys: Sequence[str] = RATIO_KEYS) -> dict:
    """The paired per-seed ratio (``{"mean", "stderr"}``, :func:`.stats.paired_ratio`) of
    each of ``keys`` to ``reference`` on the same seeds; None where a value is missing,
    not finite, or the reference is 0."""
    out: dict = {}
    for key in keys:
        ours, theirs = per_seed.get(key), reference.get(key)
        if not ours or not theirs or not all(_usable(v) for v in ours) or not all(
                _usable(v) and v != 0 for v in theirs):
            out[key] = None
            continue
        out[key] = stats.paired_ratio(ours, theirs)
    return out


def _usable(value) -> bool:
    return value is not None and math.isfinite(value)


def summary(per_seed: Mapping[str, Sequence], reference: Mapping[str, Sequence] | None
            ) -> dict:
    """``{"mean": {...}, "sd": {...}, "ratio_to_A": {...}}`` of a method's per-seed comfort
    values (:func:`seed_comfort`); ``ratio_to_A`` is None without ``reference`` (A's
    per-seed values on the same seeds)."""
    mean, sd = mean_sd(per_seed)
    return {"mean": mean, "sd": sd,
            "ratio_to_A": None if reference is None else paired_ratios(per_seed, reference)}


def means(results, keys: Sequence[str] = COMFORT_KEYS) -> dict[str, float | None]:
    """The mean over ``results`` of each of ``keys`` (for the studies that keep means
    only: montecarlo's samples, tune's evaluations)."""
    mean, _ = mean_sd({k: v for k, v in seed_comfort(results).items() if k in keys})
    return mean
