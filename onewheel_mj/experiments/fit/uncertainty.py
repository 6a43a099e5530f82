"""How well the targets pin the unknowns down: profiles over the evaluated candidates and a
bootstrap over seeds.

Profile
    For each numeric unknown, the lowest misfit among the evaluated candidates in each of
    ``bins`` equal intervals of its bounds (a profile over the evaluations, not a fresh
    minimisation at fixed values). The interval is the run of neighbouring bins around the
    best candidate's whose lowest misfit is within ``delta`` of the best, an empty bin
    counting as inside (nothing shows it is outside, so few evaluations give a wide
    interval), with ``delta = max(1, chi2_min / dof)``: chi^2 + 1 is one standard error when
    the weights are the errors; when the fit is poor (chi2_min / dof > 1) the threshold is
    scaled by it, the usual inflation of the errors by the Birge ratio. With few evaluations
    over several unknowns a bin's lowest misfit comes from a candidate whose other unknowns
    are off, so this interval is too narrow rather than too wide: see :func:`identified`.
Bootstrap
    The seeds are resampled with replacement (the same resample for every candidate), the
    misfit of every evaluated candidate recomputed, and the best one taken; the spread of the
    best value over the resamples is the seed noise's share of the uncertainty.
"""

from __future__ import annotations

import math

import numpy as np

from onewheel_mj.experiments.fit.ranges import Unknown

IDENTIFIED_FRACTION = 0.5


def threshold(best: float, dof: int) -> float:
    """The misfit rise that bounds the interval: max(1, chi2_min / dof)."""
    return max(1.0, best / max(dof, 1))


def profiles(history: list[dict], unknowns: list[Unknown], dof: int, bins: int = 12) -> dict:
    """Per unknown: ``{"values": [...], "misfit": [...]}`` (the lowest misfit per bin, None
    where no candidate fell), ``"interval": [lo, hi]``, ``"identified"`` and ``"at_bound"``."""
    finite = [r for r in history if r["score"] is not None and math.isfinite(r["score"])]
    if not finite:
        return {}
    best = min(r["score"] for r in finite)
    delta = threshold(best, dof)
    out = {}
    for u in unknowns:
        near = [r["params"][u.name] for r in finite if r["score"] <= best + delta]
        if not u.numeric:
            per_choice = {str(c): min((r["score"] for r in finite if r["params"][u.name] == c),
                                      default=None) for c in u.choices}
            out[u.name] = {"choices": per_choice, "within": sorted({str(v) for v in near}),
                           "narrow": len(set(near)) == 1}
            continue
        edges = np.linspace(u.low, u.high, bins + 1)
        values, lowest = [], []
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            inside = [r["score"] for r in finite if lo <= r["params"][u.name] <= hi]
            values.append(0.5 * (lo + hi))
            lowest.append(min(inside) if inside else None)
        span = u.high - u.low
        best_value = min(finite, key=lambda r: r["score"])["params"][u.name]
        at = min(int((best_value - u.low) / span * bins), bins - 1) if span else 0

        inside = [v is None or v <= best + delta for v in lowest]
        first = last = at
        while first > 0 and inside[first - 1]:
            first -= 1
        while last < bins - 1 and inside[last + 1]:
            last += 1
        lo, hi = float(edges[first]), float(edges[last + 1])
        out[u.name] = {
            "values": values, "misfit": lowest, "interval": [lo, hi],
            "narrow": span == 0 or (hi - lo) <= IDENTIFIED_FRACTION * span,
            "best_at_bound": bool(span and min(best_value - u.low, u.high - best_value)
                                  <= 0.02 * span),
        }
    return {"threshold": delta, "unknowns": out}


def bootstrap(history: list[dict], unknowns: list[Unknown], score, n_seeds: int,
              resamples: int = 200, seed: int = 0) -> dict:
    """Per numeric unknown ``{"mean", "sd", "p16", "p84"}`` of the best candidate's value over
    seed resamples; ``score(record, index)`` is the misfit on the resampled seeds."""
    rng = np.random.default_rng(seed)
    usable = [r for r in history if "cells" in r]
    if n_seeds < 2 or not usable:
        return {}
    picks = {u.name: [] for u in unknowns if u.numeric}
    for _ in range(resamples):
        index = rng.integers(0, n_seeds, n_seeds)
        scores = [score(r, index) for r in usable]
        best = usable[int(np.argmin(scores))]
        for name in picks:
            picks[name].append(best["params"][name])
    out = {}
    for name, values in picks.items():
        v = np.asarray(values, dtype=float)
        out[name] = {"mean": float(v.mean()), "sd": float(v.std(ddof=1)),
                     "p16": float(np.percentile(v, 16)), "p84": float(np.percentile(v, 84))}
    return {"resamples": resamples, "unknowns": out}


def identified(profile: dict, boot: dict, unknowns: list[Unknown]) -> dict[str, bool]:
    """An unknown is *identified* when both its profile interval and its bootstrap 16-84 %
    range cover at most half of its bounds (a choice: when one choice alone is within the
    profile threshold)."""
    out = {}
    for u in unknowns:
        entry = profile.get("unknowns", {}).get(u.name, {})
        ok = bool(entry.get("narrow"))
        spread = boot.get("unknowns", {}).get(u.name)
        if u.numeric and spread is not None and u.high > u.low:
            ok = ok and (spread["p84"] - spread["p16"]) <= IDENTIFIED_FRACTION * (u.high - u.low)
        out[u.name] = ok
    return out
