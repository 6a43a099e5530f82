"""MkDocs hook: measured numbers rendered into the pages from the committed result files.

A page never types a number a result file holds. It writes

- ``{{ NAME:KEY/PATH | FORMAT }}`` for one value: ``NAME`` a file of :data:`FILES`,
  ``KEY/PATH`` the keys down to the value (``/``-separated: keys such as ``5.0`` hold
  dots, some spaces or a ``/``), ``FORMAT`` a Python format spec, optionally
  ``FORMAT * SCALE`` (``.4g * 1e3`` for millimetres): ``{{ fit:best/misfit | .1f }}`` is
  the fit's chi^2; ``derived:NAME`` is a value of :data:`DERIVED`, computed from the files.
- ``<!-- results-table: KIND NAME ARG -->`` on a line of its own for a whole table, drawn
  by :data:`TABLES`: ``reproduce`` (a reproduce study at a bandwidth), ``fit`` (a fit's
  table), ``fit_ratios`` and ``fit_shape`` (the fit's best from its state file),
  ``frontier`` (``scripts/frontier_physics.py``'s table of its JSON).

A missing file, key or table is an error, so ``mkdocs build --strict`` (``tests/
test_docs.py``) fails rather than show a stale number; ``tests/test_results_pages.py``
checks that no placeholder is left unrendered.
"""

from __future__ import annotations

import json
import math
import re
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FILES = {
    "reproduce": "docs/results/reproduce.json",
    "freqresp": "docs/results/freqresp.json",
    "fit": "rigs/fitted-2026-12.json",
    "screen": "docs/fit-2026-12-screen.json",
    "fitstate": "docs/fit-2026-12-cma.state",
    "frontier": "docs/frontier-physics.json",
}
VALUE = re.compile(r"\{\{\s*(\w+):([^|{}]+?)\s*\|\s*([^{}*]*?)\s*(?:\*\s*([0-9.e+-]+)\s*)?\}\}")
TABLE = re.compile(r"^<!-- results-table: (\w+) (\w+) (\S+) -->$", re.M)
SIGNALS = ("body_acc", "body_vel", "body_disp", "susp_defl", "tyre_defl", "force", "J")
LABELS = {"body_acc": "z1''", "body_vel": "z1'", "body_disp": "z1", "susp_defl": "z1 - z2",
          "tyre_defl": "z2 - w", "force": "u", "J": "J"}
UNITS = {"body_acc": "m/s^2", "body_vel": "m/s", "body_disp": "m", "susp_defl": "m",
         "tyre_defl": "m", "force": "N", "J": "-"}
EXPONENT = {"body_vel": -2, "body_disp": -3, "susp_defl": -3, "tyre_defl": -3}


@cache
def load(name: str) -> dict:
    """The result file ``name`` of :data:`FILES`, parsed (once per build)."""
    if name not in FILES:
        raise ValueError(f"no result file named {name!r} (known: {', '.join(FILES)})")
    return json.loads((ROOT / FILES[name]).read_text())


def lookup(name: str, path: str):
    """The value at ``path`` of file ``name``: ``/``-separated keys, integers indexing
    lists; a key holding a ``/`` itself (``3 B/A body_acc``) is found as the shortest run
    of parts that names a key."""
    value, parts, i = load(name), path.split("/"), 0
    while i < len(parts):
        if isinstance(value, list) and parts[i].isdigit() and int(parts[i]) < len(value):
            value, i = value[int(parts[i])], i + 1
            continue
        for j in range(i + 1, len(parts) + 1):
            key = "/".join(parts[i:j])
            if isinstance(value, dict) and key in value:
                value, i = value[key], j
                break
        else:
            raise ValueError(f"{FILES[name]} has no {path!r} (at {parts[i]!r})")
    return value


def render_value(match: re.Match) -> str:
    """One ``{{ NAME:PATH | FORMAT [* SCALE] }}`` placeholder, rendered."""
    name, path, spec, scale = match.groups()
    if name == "derived":
        if path not in DERIVED:
            raise ValueError(f"no derived value {path!r} (known: {', '.join(DERIVED)})")
        value = DERIVED[path]()
    else:
        value = lookup(name, path)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return format(value * float(scale) if scale else value, spec)
    if scale:
        raise ValueError(f"{FILES[name]}:{path} is {value!r}, which cannot be scaled")
    return format(str(value), spec)


def _quantity(signal: str, value: float | None, digits: int) -> str:
    """A measured RMS value as the tables write it: lengths and velocities in a fixed
    power of ten per signal (``4.59e-2``), forces with one decimal, the rest to
    ``digits`` significant digits."""
    if value is None or not math.isfinite(value):
        return "-"
    if value == 0:
        return "0"
    if signal in EXPONENT:
        exponent = EXPONENT[signal]
        return f"{value / 10.0 ** exponent:.{digits - 1}f}e{exponent}"
    if signal == "force":
        return f"{value:.1f}"
    return f"{value:.{digits}g}"


def _paper(table: dict, method: str, signal: str) -> str:
    """The paper's value as printed there (``:g``: its own digits)."""
    value = table.get(method, {}).get(signal)
    if value is None:
        return "-"
    return f"{value:g}" if signal not in EXPONENT else (
        f"{value / 10.0 ** EXPONENT[signal]:g}e{EXPONENT[signal]}")


def reproduce_table(name: str, bandwidth: str) -> str:
    """A reproduce study's table at ``bandwidth``: our mean (and, for z1'', the standard
    deviation over seeds in brackets) beside the paper's Table 2 or 3, per method."""
    from onewheel_mj.paper import TABLES as PAPER

    study = load(name)
    rows = study[bandwidth]
    paper = next(cells for bw, cells in PAPER.values() if abs(bw - float(bandwidth)) < 1e-9)
    methods = [m for m in rows if m in paper]
    head = ["RMS of"] + [f"{m} {who}" for m in methods for who in ("ours", "paper")] + ["unit"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for signal in SIGNALS:
        cells = [LABELS[signal]]
        for m in methods:
            ours = _quantity(signal, rows[m][signal], 4 if signal == "body_acc" else 3)
            if signal == "body_acc":
                ours += f" ({rows[m]['spread'][signal]:.2f})"
            cells += [ours, _paper(paper, m, signal)]
        lines.append("| " + " | ".join(cells + [UNITS[signal]]) + " |")
    return "\n".join(lines)


def fit_table(name: str, table: str) -> str:
    """A fit's table ``table`` (``2`` or ``3``): model / paper (log residual) per fitted
    cell, methods as columns."""
    fitted = load(name)["tables"][table]
    signals = [s for s in load(name)["signals"] if s in SIGNALS]
    methods = list(fitted["model"])
    lines = ["| | " + " | ".join(methods) + " |", "|---|" + "---|" * len(methods)]
    for signal in signals:
        cells = [f"{LABELS[signal]} [{UNITS[signal]}]"]
        for m in methods:
            model, paper = fitted["model"][m][signal], fitted["paper"][m][signal]
            residual = fitted["residual"][m][signal]
            text = f"{model:.4g} / {paper:.4g}"
            cells.append(text + (f" ({residual:+.2f})" if residual is not None else ""))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _best_record(fit: str, state: str) -> dict:
    """The state file's evaluation of the fit's best parameters (its per-seed cells)."""
    best = load(fit)["best"]["params"]
    found = [r for r in load(state)["history"] if "cells" in r and r["params"] == best]
    if not found:
        raise ValueError(f"{FILES[state]} holds no evaluation of {FILES[fit]}'s best")
    return found[0]


def _paired_ratio(cells: dict, method: str, signal: str = "body_acc") -> float:
    """The mean over seeds of ``method``'s per-seed ratio to A's ``signal``."""
    ours = [x / a for x, a in zip(cells[method][signal], cells["A"][signal], strict=True)]
    return sum(ours) / len(ours)


def fit_ratios(fit: str, state: str) -> str:
    """The fit's best, per table: B/A, C/A, D/A of z1'' on the same seeds, model / paper
    (difference), and each method's RMS force against the paper's."""
    record, tables = _best_record(fit, state), load(fit)["tables"]
    methods = [m for m in tables["2"]["model"] if m != "A"]
    head = [f"{m}/A z1''" for m in methods] + [f"{m} u / paper's" for m in methods]
    lines = ["| table | " + " | ".join(head) + " |", "|---|" + "---|" * len(head)]
    for table in sorted(tables):
        paper, cells = tables[table]["paper"], record["cells"][table]
        row = []
        for m in methods:
            model, target = _paired_ratio(cells, m), paper[m]["body_acc"] / paper["A"]["body_acc"]
            row.append(f"{model:.3f} / {target:.3f} ({model - target:+.3f})")
        for m in methods:
            row.append(f"{tables[table]['model'][m]['force'] / paper[m]['force'] - 1:+.0%}")
        lines.append(f"| Table {table} | " + " | ".join(row) + " |")
    return "\n".join(lines).replace("%", " %")


def _shape_rows(fit: str, state: str) -> list[tuple[str, float, float, float, float]]:
    """Method A's z1'/z1'' and z1/z1'' per table: (cell, paper, best, lowest, highest)
    over the state's evaluated candidates (means over seeds of the per-seed ratios)."""
    tables, best = load(fit)["tables"], _best_record(fit, state)
    history = [r for r in load(state)["history"] if "cells" in r]
    rows = []
    for table in sorted(tables):
        paper = tables[table]["paper"]["A"]
        for signal in ("body_vel", "body_disp"):
            def shape(record, signal=signal, table=table):
                cells = record["cells"][table]["A"]
                ratios = [x / a for x, a in zip(cells[signal], cells["body_acc"], strict=True)]
                return sum(ratios) / len(ratios)
            values = [shape(r) for r in history]
            rows.append((f"Table {table}, A {LABELS[signal]}/z1''",
                         paper[signal] / paper["body_acc"], shape(best), min(values),
                         max(values)))
    return rows


def fit_shape(fit: str, state: str) -> str:
    """Method A's response shape (ratios no amplitude moves): the paper's, the best
    candidate's, its chi^2 at the fit's floor, and the range over every candidate."""
    floor = load(fit)["floor"]
    n = sum("cells" in r for r in load(state)["history"])
    lines = [f"| cell | paper | best | chi^2 of best at the {floor:.0%} floor | range over the "
             f"{n} candidates |", "|---|---|---|---|---|"]
    for cell, paper, best, low, high in _shape_rows(fit, state):
        chi2 = (math.log(best / paper) / floor) ** 2
        lines.append(f"| {cell} | {paper:.3g} | {best:.3g} | {chi2:.0f} | {low:.3g}-{high:.3g} |")
    return "\n".join(lines).replace("%", " %")


def fit_shape_chi2(fit: str, state: str) -> float:
    """The sum of :func:`fit_shape`'s chi^2 column."""
    floor = load(fit)["floor"]
    return sum((math.log(best / paper) / floor) ** 2
               for _, paper, best, _, _ in _shape_rows(fit, state))


def frontier_table(name: str, _: str) -> str:
    """The physics step's accuracy-cost table of ``scripts/frontier_physics.py --json``,
    drawn by that script's own ``markdown`` from the file's measurements."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "frontier_physics", ROOT / "scripts" / "frontier_physics.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    rows = load(name)["steps"]
    steps = [row["timestep"] for row in rows]
    errors = {(m, row["timestep"]): e for row in rows for m, e in row["z1_error"].items()}
    cost = {(m, row["timestep"]): c for row in rows
            for m, c in row["cpu_seconds_8_runs"].items()}
    shifts = {row["timestep"]: (row["table_shift_over_stderr"], row["worst_cell"])
              for row in rows}
    return script.markdown(steps, errors, cost, shifts)


TABLES = {"reproduce": reproduce_table, "frontier": frontier_table, "fit": fit_table,
          "fit_ratios": fit_ratios, "fit_shape": fit_shape}
# Values derived from the files, for ``{{ derived:NAME | FORMAT }}``.
DERIVED = {
    "fit_chi2_per_dof": lambda: load("fit")["best"]["misfit"] / load("fit")["best"]["dof"],
    "fit_shape_chi2": lambda: fit_shape_chi2("fit", "fitstate"),
    "fit_candidates": lambda: sum("cells" in r for r in load("fitstate")["history"]),
}


def render_table(match: re.Match) -> str:
    """One ``<!-- results-table: KIND NAME ARG -->`` line, rendered."""
    kind, name, arg = match.groups()
    if kind not in TABLES:
        raise ValueError(f"no results table {kind!r} (known: {', '.join(TABLES)})")
    return TABLES[kind](name, arg)


def render(markdown: str) -> str:
    """A page with its tables and values rendered from the result files."""
    return VALUE.sub(render_value, TABLE.sub(render_table, markdown))


def on_config(config):
    """Read the result files afresh on every build (``mkdocs serve`` rebuilds)."""
    load.cache_clear()
    return config


def on_page_markdown(markdown: str, page, config, files) -> str:
    """Render every results placeholder of every page (an error names the page)."""
    try:
        return render(markdown)
    except (ValueError, KeyError) as exc:
        raise ValueError(f"{page.file.src_uri}: {exc}") from exc
