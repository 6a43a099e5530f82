"""Text tables shaped like the paper's Tables 2 and 3."""

from __future__ import annotations

from onewheel_mj.experiments import stats
from onewheel_mj.metrics import RESULT_KEYS
from onewheel_mj.paper import LABELS, UNITS, paper_table, table_number
from onewheel_mj.report.comfort_tables import comfort_block, comfort_rows


def format_rms(rms: dict[str, float]) -> str:
    """One run's RMS values, one line per signal."""
    labels = {key: LABELS[key] if key != "J" else "J (10 E[..])" for key in RESULT_KEYS}
    width = max(len("RMS of"), *map(len, labels.values()))
    lines = [f"{'RMS of':<{width}} {'value':>11}  unit"]
    for key, label in labels.items():
        lines.append(f"{label:<{width}} {rms[key]:>11.4g}  {UNITS[key]}  ({key})")
    return "\n".join(lines)


COMFORT_LABELS = {
    "a_w": "Wk-weighted body acc a_w", "vdv": "vibration dose VDV",
    "crest_factor": "crest factor", "mtvv": "MTVV (1 s)",
    "tyre_load_static": "static tyre load", "tyre_load_dyn_rms": "dynamic tyre load RMS",
    "tyre_load_ratio": "dynamic / static load", "tyre_liftoff_fraction": "time lifted off",
    "susp_travel_used": "max |susp defl|", "susp_travel_ratio": "travel used / stops",
}


def format_comfort(comfort: dict) -> str:
    """One run's ride comfort and road holding (ISO 2631-1 Wk; docs/model.md §17), one line
    per value; the travel ratio only with bump stops."""
    from onewheel_mj.comfort import COMFORT_KEYS, COMFORT_UNITS

    width = max(map(len, COMFORT_LABELS.values()))
    lines = [f"{'comfort, road holding':<{width}} {'value':>11}  unit"]
    for key in COMFORT_KEYS:
        value = comfort.get(key)
        if value is None:
            continue
        lines.append(f"{COMFORT_LABELS[key]:<{width}} {value:>11.4g}  {COMFORT_UNITS[key]}  "
                     f"({key})")
    return "\n".join(lines)


def format_comparison(
    methods: list[str],
    mean: dict[str, dict[str, float]],
    spread: dict[str, dict[str, float]],
    paper: dict[str, dict[str, float]] | None,
    title: str,
) -> str:
    """Our mean and standard deviation over seeds beside the paper, per method (columns),
    then the ratios to Method A (ours | paper)."""
    col = {m: max(12, 1 + len(m)) for m in methods}  # a plug-in's 'module:Class' name fits
    lines = [title, f"{'RMS of':<14}{'unit':<7}" + "".join(f"{m:>{col[m]}}" for m in methods)]
    for key in RESULT_KEYS:
        rows = [("ours", mean), ("+-sd", spread)]
        if paper:
            rows.append(("paper", {m: paper.get(m, {}) for m in methods}))
        for i, (what, table) in enumerate(rows):
            label = f"{LABELS[key]:<7}{what:<7}" if i == 0 else f"{'':<7}{what:<7}"
            unit = UNITS[key] if i == 0 else ""
            cells = "".join(
                f"{_fmt(table[m][key]) if key in table[m] else '-':>{col[m]}}" for m in methods
            )
            lines.append(f"{label}{unit:<7}{cells}")
    if "A" in methods and len(methods) > 1:
        lines.append("")
        lines.append("ratio to A" + ("   ours | paper" if paper else ""))
        for key in RESULT_KEYS:
            if key == "force":
                continue
            cells = ""
            for m in methods:
                cell = f"{mean[m][key] / mean['A'][key]:.3f}"
                if paper and m in paper:
                    cell += f"|{paper[m][key] / paper['A'][key]:.3f}"
                cells += f"{cell:>{col[m] + 2}}"
            lines.append(f"{LABELS[key]:<21}{cells}")
    return "\n".join(lines)


def format_findings(
    methods: list[str], mean: dict[str, dict[str, float]], paper: dict[str, dict[str, float]],
    paired: dict[str, dict[str, float]] | None = None, threshold: float = 0.2,
    calibrated: bool = True,
) -> str:
    """Where our numbers disagree with the paper's, in words and numbers.

    ``paired[m]`` holds the mean and standard error over seeds of each seed's body_acc
    ratio to A; a method "beats" passive only if that mean is below 1 by
    :data:`~onewheel_mj.experiments.stats.SIGNIFICANCE` standard errors
    (:func:`~onewheel_mj.experiments.stats.verdict`). ``calibrated`` says whether A was
    calibrated on this table's body_acc (else body_acc is among A's compared signals).
    """
    shared = [m for m in methods if m in paper]
    ours_acc = {m: mean[m]["body_acc"] for m in shared}
    paper_acc = {m: paper[m]["body_acc"] for m in shared}
    lines = ["findings (ours against the paper):",
             f"  body_acc ordering: ours {stats.ordering(ours_acc)}; "
             f"paper {stats.ordering(paper_acc)}"]
    for m in shared:
        if m == "A":
            continue
        theirs = paper[m]["body_acc"] / paper["A"]["body_acc"] - 1
        if paired and m in paired:
            ours, se = paired[m]["mean"] - 1, paired[m]["stderr"]
            lines.append(f"  {m} {stats.phrase(paired[m])} passive: body_acc {ours:+.1%} "
                         f"+-{se:.1%} (paired seeds, 1 SE); paper {theirs:+.1%}")
        else:
            ratio = mean[m]["body_acc"] / mean["A"]["body_acc"]
            lines.append(f"  {m} {stats.phrase_of_means(ratio)} passive: body_acc "
                         f"{ratio - 1:+.1%} against A (paper {theirs:+.1%})")
    off = []
    for key in RESULT_KEYS:
        if key == "force" or (calibrated and key == "body_acc") or not paper["A"][key]:
            continue
        rel = mean["A"][key] / paper["A"][key] - 1
        if abs(rel) > threshold:
            off.append(f"{key} {rel:+.0%}")
    if off:
        what = "calibrated on body_acc" if calibrated else "amplitude kept, not calibrated here"
        lines.append(f"  Method A ({what}) beyond {threshold:.0%} of the paper: "
                     + ", ".join(off))
    return "\n".join(lines)


def _fmt(value: float, digits: int = 4) -> str:
    return f"{value:.{digits}g}"


def reproduce_report(result: dict) -> str:
    """The text report of :func:`onewheel_mj.experiments.reproduce.reproduce`'s result."""
    reports = []
    methods = result["meta"]["methods"]
    n_seeds = len(result["meta"]["seeds"])
    for key, cal in result["calibration"].items():
        bw = float(key)
        if "error" in cal:
            reports.append(f"{bw:g} Hz: no table, {cal['error']}")
            continue
        table = result[key]
        done = [m for m in methods if "error" not in table[m]]
        mean = {m: {k: table[m][k] for k in RESULT_KEYS} for m in done}
        spread = {m: table[m]["spread"] for m in done}
        title = (f"{bw:g} Hz band-limited excitation, {n_seeds} seeds, road RMS "
                 f"{cal['road_rms'] * 1e3:.4f} mm (fe RMS {cal['force_rms']:.1f} N), ")
        if cal.get("given"):
            title += f"the rig's own (not calibrated; A gives {cal['body_acc']:.4f} m/s^2)"
        elif "kept_from" in cal:
            title += (f"kept from the {float(cal['kept_from']):g} Hz calibration (the paper's "
                      f"protocol; controllers unchanged)")
        else:
            n = cal["iterations"]
            title += (f"calibrated on A to {cal['body_acc']:.4f} m/s^2 in {n} "
                      f"iteration{'' if n == 1 else 's'}")
        paper = paper_table(bw)
        if paper:
            title += f"; paper: Table {table_number(bw)}"
        report = format_comparison(done, mean, spread, paper, title)
        if paper and "A" in done:
            paired = {m: table[m]["paired_body_acc_ratio"] for m in done}
            report += "\n\n" + format_findings(done, mean, paper, paired,
                                                calibrated="kept_from" not in cal)
        report += "\n\n" + format_limits(done, {m: table[m] for m in done})
        if done and all("comfort" in table[m] for m in done):
            report += "\n\n" + comfort_block(done, {m: table[m]["comfort"] for m in done})
        for m in methods:
            if m not in done:
                report += f"\n  method {m}: {table[m]['error']}"
        reports.append(report)
    return "\n\n".join(reports)


def format_limits(methods: list[str], entries: dict[str, dict]) -> str:
    """One line: the valve-saturated fraction of the samples per method, and the bump-stop
    hits when any method hit a stop."""
    line = "valve saturated: " + ", ".join(
        f"{m} {entries[m].get('saturated_fraction', 0.0):.1%}" for m in methods)
    if any(entries[m].get("stop_hits") for m in methods):
        line += "; bump-stop hits: " + ", ".join(
            f"{m} {entries[m]['stop_hits']}" for m in methods)
    return line


def format_sweep(result: dict) -> str:
    """The text table of :func:`onewheel_mj.experiments.sweep.sweep`'s result, then its
    ride comfort and road holding block (a line per value and method)."""
    param, methods, rows = result["param"], result["methods"], result["rows"]
    head = f"{param:>22} {'A body_acc':>11}" + "".join(
        f"{m + '/A acc':>10}" for m in methods if m != "A") + "".join(
        f"{'J ' + m:>9}" for m in methods) + f"{'max sat':>11}"
    stops = any(any(row.get("stop_hits", {}).values()) for row in rows if "error" not in row)
    if stops:
        head += f"{'stop hits':>11}"
    lines = [head]
    for row in rows:
        if "error" in row:
            lines.append(f"{_value(row['value']):>22}  {row['error']}")
            continue
        line = f"{_value(row['value']):>22} {row['mean']['A']['body_acc']:>11.4f}"
        line += "".join(f"{row['ratio_to_A'][m]['body_acc']:>10.3f}" for m in methods if m != "A")
        line += "".join(f"{row['mean'][m]['J']:>9.3f}" for m in methods)
        sat = row.get("saturated_fraction", {})
        worst = max(methods, key=lambda m: sat.get(m, 0.0))
        top = sat.get(worst, 0.0)
        line += f"{(worst + ' ' if top else '') + format(top, '.0%'):>11}"
        if stops:
            line += f"{max(row['stop_hits'].values()):>11}"
        lines.append(line)
    comfort = [(_value(row["value"]), m, row["comfort"][m]) for row in rows
               if "comfort" in row for m in methods]
    if comfort:
        lines += ["", comfort_rows(comfort, param)]
    return "\n".join(lines)


def _value(value) -> str:
    """A swept value as text: numbers in ``g`` format, anything else as it is."""
    return f"{value:g}" if isinstance(value, int | float) else str(value)
