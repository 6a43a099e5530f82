"""The methods' ranking per variant and the friction level at which it changes: the friction
study's headline finding. The statistics (paired ratios, significance, order) are
:mod:`onewheel_mj.experiments.stats`; this module only walks the study's entries."""

from __future__ import annotations

from onewheel_mj.experiments import stats
from onewheel_mj.experiments.compare.variants import Variant

VIEWS = ("fixed", "calibrated")
MODES = ("coulomb", "contact")
FRICTIONLESS = "mujoco none"


def orders(entries: list[dict], methods: list[str], rows: list[Variant], view: str) -> dict:
    """:func:`~onewheel_mj.experiments.stats.rank` of the methods' per-seed body
    acceleration, per variant; the calibrated view leaves out variants that were not
    recalibrated."""
    by_name = {(e["name"], e["method"]): e for e in entries}
    out = {}
    for v in rows:
        cells = {m: by_name[(v.name, m)] for m in methods}
        if view == "calibrated":
            if any(c["calibrated"] is None for c in cells.values()):
                continue
            cells = {m: c["calibrated"] for m, c in cells.items()}
        out[v.name] = stats.rank({m: c["body_acc_per_seed"] for m, c in cells.items()})
    return out


def ranking(entries: list[dict], methods: list[str], rows: list[Variant]) -> dict | None:
    """The methods' order by RMS body acceleration per variant (largest first), and per
    friction mode the smallest level at which it changes from the frictionless rig's:
    ``first_reorder`` (the sorted sequence differs at all) and ``first_reversal`` (a pair
    ordered significantly without friction is significantly reversed: the robust answer).
    Significance: the paired per-seed ratio differs from 1 by more than
    :data:`~onewheel_mj.experiments.stats.SIGNIFICANCE` standard errors. None for one method.
    """
    if len(methods) < 2:
        return None
    result = {"by": "RMS body acceleration, paired over seeds, largest first ('>' differs by "
                    f"more than {stats.SIGNIFICANCE:g} standard errors, '~' does not)"}
    for view in VIEWS:
        ranks = orders(entries, methods, rows, view)
        base = ranks.get(FRICTIONLESS)
        if not base:
            continue
        first_reorder, first_reversal = {}, {}
        for mode in MODES:
            levels = sorted((v.level, v.name) for v in rows if v.mode == mode and v.level > 0)
            first_reorder[mode], first_reversal[mode] = stats.first_changes(
                base, [(level, ranks[name]) for level, name in levels])
        result[view] = {"order": {n: r["order"] for n, r in ranks.items()},
                        "pairs": {n: r["pairs"] for n, r in ranks.items()},
                        "frictionless": base["order"], "first_reorder": first_reorder,
                        "first_reversal": first_reversal}
    return result
