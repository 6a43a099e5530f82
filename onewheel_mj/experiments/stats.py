"""Statistics over seeds, the paired ratio, its verdict and the methods' ranking: the one
statistics module of every study (``reproduce``, ``sweep``, ``compare``, the calibration) and of
the report's findings.

Every study runs each method on the same seeds, so two methods can be compared seed by seed:
the *paired ratio* of ``a`` to ``b`` is the mean over seeds of ``a[s] / b[s]`` with the
standard error of that mean. It is much less noisy than the ratio of the means, whose
numerator and denominator both scatter with the excitation (~17 % for one 10 s record).

A paired ratio *differs* from 1 when it is more than :data:`SIGNIFICANCE` standard errors
away from it; the verdict is +1 (``a`` above ``b``), -1 (below) or 0 (they cannot be told
apart). With one seed the standard error is taken as 0, so any difference counts: a one-seed
study is a smoke test, not evidence.

Numbers only (numpy): the inputs are per-seed values, never run results, and nothing here
formats a table.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

SIGNIFICANCE = 2.0  # standard errors of the paired per-seed ratio

PHRASES = {-1: "beats", 0: "is not distinguishable from", 1: "is worse than"}


def mean_sd(table: Mapping[str, Sequence[float]]) -> tuple[dict[str, float], dict[str, float]]:
    """Mean and sample standard deviation (ddof 1; 0.0 for one value) of each column."""
    mean, sd = {}, {}
    for key, values in table.items():
        v = np.asarray(values)
        mean[key] = float(np.mean(v))
        sd[key] = float(np.std(v, ddof=1)) if len(v) > 1 else 0.0
    return mean, sd


def standard_error(sd: float, n: int) -> float:
    """Standard error of a mean of ``n`` values of sample standard deviation ``sd``."""
    return sd / math.sqrt(n)


def standard_errors(sd: Mapping[str, float], n: int) -> dict[str, float]:
    """:func:`standard_error` of each column."""
    return {key: standard_error(value, n) for key, value in sd.items()}


def ratio_of_means(mean: Mapping[str, float], reference: Mapping[str, float],
                   keys: Sequence[str]) -> dict[str, float | None]:
    """``mean[k] / reference[k]`` for each key (None where the reference is 0)."""
    return {k: (mean[k] / reference[k] if reference[k] else None) for k in keys}


def paired_ratio(values: Sequence[float], reference: Sequence[float]) -> dict[str, float]:
    """``{"mean", "stderr"}`` of the per-seed ratio ``values[s] / reference[s]`` (same seeds,
    same order); the standard error is 0.0 for one seed."""
    if len(values) != len(reference) or len(values) == 0:
        raise ValueError(f"paired values need the same non-empty list of seeds, got "
                         f"{len(values)} and {len(reference)} values")
    ratios = np.asarray(values) / np.asarray(reference)
    n = len(ratios)
    return {"mean": float(ratios.mean()),
            "stderr": float(ratios.std(ddof=1) / math.sqrt(n)) if n > 1 else 0.0}


def verdict(paired: Mapping[str, float], significance: float = SIGNIFICANCE) -> int:
    """+1 (-1) if a paired ratio is above (below) 1 by more than ``significance`` standard
    errors, 0 if it cannot be told from 1."""
    excess = paired["mean"] - 1.0
    return int(np.sign(excess)) if abs(excess) > significance * paired["stderr"] else 0


def compare_paired(a: Sequence[float], b: Sequence[float]) -> int:
    """The :func:`verdict` of ``a`` against ``b`` on the same seeds."""
    return verdict(paired_ratio(a, b))


def phrase(paired: Mapping[str, float]) -> str:
    """The verdict of a method's paired ratio to a reference in words, for
    "<method> <phrase> <reference>": "beats", "is worse than", "is not distinguishable from"
    (a lower value is better)."""
    return PHRASES[verdict(paired)]


def phrase_of_means(ratio: float) -> str:
    """The words for a ratio of means without per-seed data: "beats" below 1, else "does not
    beat" (no significance can be claimed)."""
    return "beats" if ratio < 1.0 else "does not beat"


def largest_first(values: Mapping[str, float]) -> list[str]:
    """Names sorted by value, largest first (ties keep the given order)."""
    return sorted(values, key=values.get, reverse=True)


def ordering(values: Mapping[str, float]) -> str:
    """Names sorted by value, largest first: 'B > C > A > D'."""
    return " > ".join(largest_first(values))


def rank(per_seed: Mapping[str, Sequence[float]]) -> dict:
    """The methods' order by their paired ratio to the first method, largest first.

    Returns ``{"order": "B > C ~ A", "sequence": "B > C > A", "pairs": {"A-B": -1, ...}}``:
    in ``order`` neighbours are joined by ``>`` if they differ significantly
    (:func:`compare_paired`) and by ``~`` otherwise; ``sequence`` is the plain sorted order;
    ``pairs`` holds the verdict of every pair in the given order of the methods.
    """
    methods = list(per_seed)
    reference = per_seed[methods[0]]
    key = {m: paired_ratio(v, reference)["mean"] for m, v in per_seed.items()}
    ordered = largest_first(key)
    text = ordered[0]
    for hi, lo in zip(ordered, ordered[1:], strict=False):
        text += (" > " if compare_paired(per_seed[hi], per_seed[lo]) > 0 else " ~ ") + lo
    pairs = {f"{a}-{b}": compare_paired(per_seed[a], per_seed[b])
             for i, a in enumerate(methods) for b in methods[i + 1:]}
    return {"order": text, "sequence": " > ".join(ordered), "pairs": pairs}


def first_changes(base: dict, by_level: Sequence[tuple[float, dict]]
                  ) -> tuple[float | None, float | None]:
    """The smallest levels at which a :func:`rank` differs from ``base`` (``by_level`` holds
    (level, rank) pairs in increasing level): where the sorted sequence first differs at all,
    and where a pair ordered significantly in ``base`` is first significantly reversed (the
    robust answer). None where it never happens."""
    reorder = next((level for level, r in by_level if r["sequence"] != base["sequence"]), None)
    reversal = next((level for level, r in by_level if any(
        sign and r["pairs"][pair] == -sign for pair, sign in base["pairs"].items())), None)
    return reorder, reversal
