"""The ride comfort and road holding block of the study tables (ISO 2631-1 Wk a_w, VDV,
the dynamic tyre load over the static one, the share of time lifted off, the travel used;
docs/comfort.md): what :mod:`onewheel_mj.experiments.ride` summarised, as text."""

from __future__ import annotations

from onewheel_mj.experiments.ride import RATIO_KEYS, TABLE_KEYS

# (label, unit, scale from SI) of each shown key
SHOWN = {
    "a_w": ("a_w", "m/s^2", 1.0),
    "vdv": ("VDV", "m/s^1.75", 1.0),
    "tyre_load_ratio": ("tyre dyn/st", "-", 1.0),
    "tyre_liftoff_fraction": ("lifted off", "%", 100.0),
    "susp_travel_used": ("max |z1-z2|", "mm", 1e3),
}
TITLE = ("ride comfort, road holding (ISO 2631-1 Wk; tyre dyn/st: dynamic tyre load RMS / "
         "static (m1+m2) g)")


def _cell(value, scale: float = 1.0, digits: int = 4) -> str:
    return "-" if value is None else f"{value * scale:.{digits}g}"


def _ratio(entry: dict | None, key: str) -> str:
    ratio = ((entry or {}).get("ratio_to_A") or {}).get(key)
    return "-" if ratio is None else f"{ratio['mean']:.3f}"


def comfort_block(methods: list[str], comfort: dict[str, dict]) -> str:
    """Methods as columns (12 characters, or a plug-in's name and one), as the RMS table
    above it: mean and sd over seeds of each :data:`TABLE_KEYS` value, then the paired
    ratios to A (when A is among ``methods``). ``comfort[m]`` is a method's
    :func:`onewheel_mj.experiments.ride.summary`."""
    col = {m: max(12, 1 + len(m)) for m in methods}
    lines = [TITLE, f"{'':<16}{'unit':<9}" + "".join(f"{m:>{col[m]}}" for m in methods)]
    for key in TABLE_KEYS:
        label, unit, scale = SHOWN[key]
        for what in ("mean", "sd"):
            head = f"{label:<16}{unit:<9}" if what == "mean" else f"{'  +-sd':<25}"
            lines.append(head + "".join(
                f"{_cell(comfort[m][what].get(key), scale):>{col[m]}}" for m in methods))
    if "A" in methods and len(methods) > 1:
        lines.append("ratio to A (paired seeds)")
        for key in RATIO_KEYS:
            lines.append(f"{SHOWN[key][0]:<25}" + "".join(
                f"{_ratio(comfort[m], key):>{col[m]}}" for m in methods))
    return "\n".join(lines)


def comfort_rows(rows: list[tuple[str, str, dict]], head: str) -> str:
    """One line per ``(group, method, summary)``: the means of :data:`TABLE_KEYS` with
    a_w's paired ratio to A; ``head`` names the group column."""
    width = max([len(head), *(len(g) for g, _, _ in rows)]) + 1
    named = max([7, *(len(m) for _, m, _ in rows)]) + 1  # a plug-in's 'module:Class'
    cells = [("a_w", "a_w"), ("a_w/A", None), *((SHOWN[k][0], k) for k in TABLE_KEYS[1:])]
    widths = [max(9, len(label) + 1) for label, _ in cells]
    units = ["m/s^2", "paired", *(SHOWN[k][1] for k in TABLE_KEYS[1:])]
    lines = [TITLE,
             f"{head:<{width}}{'method':>{named}}" + "".join(
                 f"{label:>{w}}" for (label, _), w in zip(cells, widths, strict=True)),
             f"{'':<{width}}{'':>{named}}" + "".join(
                 f"{unit:>{w}}" for unit, w in zip(units, widths, strict=True))]
    for group, method, summary in rows:
        mean = summary["mean"]
        values = [_cell(mean.get("a_w")), _ratio(summary, "a_w"),
                  *(_cell(mean.get(k), SHOWN[k][2]) for k in TABLE_KEYS[1:])]
        lines.append(f"{group:<{width}}{method:>{named}}" + "".join(
            f"{v:>{w}}" for v, w in zip(values, widths, strict=True)))
    return "\n".join(lines)
