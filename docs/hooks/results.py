"""MkDocs hook: measured numbers rendered into the pages from the committed result files.

A page never types a number a result file holds. It writes

- ``{{ NAME:KEY/PATH | FORMAT }}`` for one value: ``NAME`` a file of :data:`FILES`,
  ``KEY/PATH`` the keys down to the value (``/``-separated: keys such as ``5.0`` hold
  dots, some spaces or a ``/``; in a list an index, or ``key=value,key=value`` for the
  one item with those fields), ``FORMAT`` a Python format spec, optionally
  ``FORMAT * SCALE`` (``.4g * 1e3`` for millimetres): ``{{ fit:best/misfit | .1f }}`` is
  the fit's chi^2; ``derived:NAME`` is a value of :data:`DERIVED`, computed from the files,
  and ``derived:NAME/ARG/ARG`` one of :data:`DERIVED_OF`, computed from its arguments (the
  fits' evaluations: ``{{ derived:hunting/state2b | d }}`` counts the candidates of round
  two's state that hunt, ``{{ derived:chi2/rig2b/candidate | .1f }}`` is the rig's chi^2
  with each candidate's own sigmas).
- ``<!-- results-table: KIND NAME ARG -->`` on a line of its own for a whole table, drawn
  by :data:`TABLES`: ``reproduce`` (a reproduce study at a bandwidth), ``fit`` (a fit's
  table), ``fit_ratios`` and ``fit_shape`` (the fit's best from its state file),
  ``frontier`` and ``convergence`` (``scripts/frontier_physics.py``'s and
  ``scripts/convergence_physics.py``'s tables of their JSON), ``sweep`` (a sweep's ratios
  to A, ``ARG`` the unit of its values), ``bench_physics`` and ``step_cost``
  (``scripts/bench_physics.py``'s throughput and cost per simulated second), ``bench_rigs``
  (``scripts/bench_studies.py``'s batches), ``compare`` and ``compare_ratios`` (a compare
  study's variants of one method and its ratios to A), ``measured_on`` (the sentence
  naming a benchmark file's command, date, commit, cores and load average), and for the
  fits of rounds two to four ``step_effect`` (``scripts/fit_step_effect.py``'s rows),
  ``chi2_shares`` (the cells of largest share of an evaluation's chi^2 under named sigmas)
  and ``uncertainty`` (a fit's profile, bootstrap and posterior intervals); ``fit`` and
  ``target_check`` also draw a fitted rig's reproduce file, and ``target_check NAME
  paired`` adds the mean of the per-seed ratios.
- A ``.gz`` file (a fit's committed state) is read through gzip.

A missing file, key or table is an error, so ``mkdocs build --strict`` (``tests/
test_docs.py``) fails rather than show a stale number; ``tests/test_results_pages.py``
checks that no placeholder is left unrendered.
"""

from __future__ import annotations

import math
import re
import statistics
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
    "convergence": "docs/results/convergence-physics.json",
    "convergence_linear": "docs/results/convergence-physics-linear.json",
    "verification": "docs/results/verification.json",
    "bench_physics": "docs/results/bench-physics.json",
    "bench_studies": "docs/results/bench-studies.json",
    "bench_studies_cpu": "docs/results/bench-studies-cpu.json",
    "bench_ode": "docs/results/bench-ode.json",
    "bench_gym_vector": "docs/results/bench-gym-vector.json",
    "bench_startup": "docs/results/bench-startup.json",
    "bench_rerun": "docs/results/bench-rerun.json",
    "compare": "docs/results/compare.json",
    "limits": "docs/results/compare-limits.json",
    "calibrate": "docs/results/compare-calibrate.json",
    "compare_implicitfast": "docs/results/compare-implicitfast.json",
    "reproduce_per_bandwidth": "docs/results/reproduce-per-bandwidth.json",
    "reproduce_implicitfast": "docs/results/reproduce-implicitfast.json",
    "sweep_dead_time": "docs/results/sweep-dead-time.json",
    "sweep_natural_freq": "docs/results/sweep-natural-freq.json",
    "sweep_friction": "docs/results/sweep-friction.json",
    "sweep_g_d": "docs/results/sweep-g-d.json",
    "sweep_policy_dead_time": "docs/results/sweep-policy-dead-time.json",
    "pool": "docs/fit-2026-12-pool.json",
    "screen5": "docs/fit-2026-12e-screen.json",
    "screenglobal": "docs/fit-2026-12e-screen-global.json",
    "bench_memory": "docs/results/bench-memory.json",
    "fit5h": "docs/fit-2026-12h.json",
    "fit2b": "docs/fit-2026-12b.json",
    "state2b": "docs/fit-2026-12b-cma.state.gz",
    "step2b": "docs/fit-2026-12b-step-effect.json",
    "rig2b": "rigs/fitted-2026-12b.json",
    "reproduce2b": "docs/results/reproduce-fitted-2026-12b.json",
    "fit3c": "docs/fit-2026-12c.json",
    "state3c": "docs/fit-2026-12c-cma.state.gz",
    "step3c": "docs/fit-2026-12c-step-effect.json",
    "rig3c": "rigs/fitted-2026-12c.json",
    "reproduce3c": "docs/results/reproduce-fitted-2026-12c.json",
    "fit4d": "docs/fit-2026-12d.json",
    "state4d": "docs/fit-2026-12d-cma.state.gz",
    "policy": "docs/results/policy-baseline.json",
    "policy_td3": "docs/results/policy-baseline-td3.json",
    "policy_ppo": "docs/results/policy-baseline-ppo.json",
}
# The state holding the evaluation of a fit's (or rig file's) best, for its per-seed cells.
STATE_OF = {"fit": "fitstate", "fit2b": "state2b", "rig2b": "state2b", "fit3c": "state3c",
            "rig3c": "state3c", "fit4d": "state4d"}
FIT_SIGNALS = ("body_acc", "body_vel", "body_disp", "susp_defl", "force")  # the fits' cells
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
    """The result file ``name`` of :data:`FILES`, parsed (once per build); a ``.gz`` file
    (a fit's state, as committed) is read through gzip."""
    if name not in FILES:
        raise ValueError(f"no result file named {name!r} (known: {', '.join(FILES)})")
    from onewheel_mj.jsonio import read_json

    return read_json(ROOT / FILES[name])


def lookup(name: str, path: str):
    """The value at ``path`` of file ``name``: ``/``-separated keys, integers indexing
    lists; a key holding a ``/`` itself (``3 B/A body_acc``) is found as the shortest run
    of parts that names a key."""
    value, parts, i = load(name), path.split("/"), 0
    while i < len(parts):
        if isinstance(value, list) and parts[i].isdigit() and int(parts[i]) < len(value):
            value, i = value[int(parts[i])], i + 1
            continue
        if isinstance(value, list) and "=" in parts[i]:
            found = [item for item in value if _matches(item, parts[i])]
            if len(found) != 1:
                raise ValueError(f"{FILES[name]}: {len(found)} items of {path!r} match "
                                 f"{parts[i]!r}, not one")
            value, i = found[0], i + 1
            continue
        for j in range(i + 1, len(parts) + 1):
            key = "/".join(parts[i:j])
            if isinstance(value, dict) and key in value:
                value, i = value[key], j
                break
        else:
            raise ValueError(f"{FILES[name]} has no {path!r} (at {parts[i]!r})")
    return value


def _matches(item, selector: str) -> bool:
    """Whether a list's item (a dict) has every ``key=value`` of ``selector`` (``,``
    between them; a number compared as a number)."""
    if not isinstance(item, dict):
        return False
    for pair in selector.split(","):
        key, _, want = pair.partition("=")
        have = item.get(key.strip())
        if isinstance(have, (int, float)) and not isinstance(have, bool):
            try:
                if have != float(want):
                    return False
            except ValueError:
                return False
        elif str(have) != want.strip():
            return False
    return True


def render_value(match: re.Match) -> str:
    """One ``{{ NAME:PATH | FORMAT [* SCALE] }}`` placeholder, rendered."""
    name, path, spec, scale = match.groups()
    if name == "derived":
        head, *args = path.split("/")
        if path in DERIVED:
            value = DERIVED[path]()
        elif head in DERIVED_OF:
            value = DERIVED_OF[head](*args)
        else:
            raise ValueError(f"no derived value {path!r} (known: {', '.join(DERIVED)}; of "
                             f"arguments: {', '.join(DERIVED_OF)})")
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
    cell, methods as columns (``name`` a fit's JSON, or a reproduce file of a fitted rig:
    :func:`_fit_tables`)."""
    fitted = _fit_tables(name)[table]
    signals = [s for s in load(name).get("signals", FIT_SIGNALS) if s in SIGNALS]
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


@cache
def _script(name: str):
    """``scripts/NAME.py`` as a module, for a table its own code draws."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(f"_docs_{name}", ROOT / "scripts" / f"{name}.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    return script


def pool_cells_table(name: str, _: str) -> str:
    """The pooled fits' cells (``scripts/fit_pool.py --json``), drawn by that script."""
    return _script("fit_pool").markdown_cells(load(name))


def pool_ratios_table(name: str, _: str) -> str:
    """The ratios between methods over the pooled fits, drawn by ``scripts/fit_pool.py``."""
    return _script("fit_pool").markdown_ratios(load(name))


def screen_top_table(name: str, outputs: str) -> str:
    """A sensitivity screen's largest total Sobol indices on the named outputs (``|``
    between them, ``:`` for a space: ``2:C/B:body_disp|3:D/C:susp_defl``), three per
    output with their 95 % half-widths."""
    indices = load(name)["sobol"]["indices"]
    lines = ["| output | largest total indices ST (+- 95 % half-width) |", "|---|---|"]
    for output in outputs.split("|"):
        key = output.replace(":", " ")
        entry = indices.get(key)
        if entry is None:
            raise ValueError(f"{FILES[name]}: no Sobol indices for {key!r}")
        top = _script("fit_pool").largest_st(entry, 3)
        lines.append(f"| {key} | " + "; ".join(
            f"{unknown.removeprefix('controller.').removeprefix('actuator.')} "
            f"{v['ST']:.2f} +- {v['ST_conf']:.2f}" for unknown, v in top) + " |")
    return "\n".join(lines)


def target_check_table(name: str, paired: str) -> str:
    """A fit's best against issue 19's target, from the fit's JSON (or a fitted rig's
    reproduce file): per table, the z1'' ratios B/A, C/A, D/A (of the mean cells) and the
    forces, model / paper, with the difference and whether it is within 0.05 (ratios) or
    20 % (forces). ``paired`` (instead of ``-``) adds, last, the ratios' mean over the seeds
    of the per-seed ratio to the same seed's A, from the evaluation's per-seed cells
    (:func:`_record`)."""
    extra = paired == "paired"
    lines = ["| table | cell | model | paper | difference | within the target |"
             + (" paired per seed |" if extra else ""),
             "|---|---|---|---|---|---|" + ("---|" if extra else "")]
    for table, entry in _fit_tables(name).items():
        model, paper = entry["model"], entry["paper"]
        for method in ("B", "C", "D"):
            ours = model[method]["body_acc"] / model["A"]["body_acc"]
            theirs = paper[method]["body_acc"] / paper["A"]["body_acc"]
            within = "yes" if abs(ours - theirs) <= 0.05 else "no"
            seeds = (f" {_paired_ratio(_record(name)['cells'][table], method):.3f} |"
                     if extra else "")
            lines.append(f"| {table} | {method}/A z1'' | {ours:.3f} | {theirs:.3f} | "
                         f"{ours - theirs:+.3f} | {within} |{seeds}")
        for method in ("B", "C", "D"):
            ours, theirs = model[method]["force"], paper[method]["force"]
            rel = ours / theirs - 1
            lines.append(f"| {table} | {method} u [N] | {ours:.1f} | {theirs:.1f} | "
                         f"{100 * rel:+.0f} % | {'yes' if abs(rel) <= 0.2 else 'no'} |"
                         + (" |" if extra else ""))
    return "\n".join(lines)


@cache
def _wk() -> dict:
    """ISO 2631-1's Wk weighting's magnitude (``onewheel_mj.comfort``, the formula the
    metrics filter with): its peak and where, its value at 1 and 50 Hz, and the band where
    it is at least 0.9; on a fine grid, computed at build time (a property of the formula,
    no run)."""
    import numpy as np

    from onewheel_mj.comfort import analog_response

    f = np.linspace(0.1, 100.0, 200_000)
    m = np.abs(analog_response(f))
    near = f[m >= 0.99 * m.max()]
    band = f[m >= 0.9]
    return {"peak": float(m.max()), "peak_low": float(near.min()),
            "peak_high": float(near.max()),
            "at_1": float(abs(analog_response(np.array([1.0]))[0])),
            "at_50": float(abs(analog_response(np.array([50.0]))[0])),
            "band_low": float(band.min()), "band_high": float(band.max())}


def _susp_peak_hz(method: str = "A") -> float:
    """Where ``method``'s random estimate of |w -> z1 - z2| peaks in the committed
    freqresp file, among the bins of coherence at least 0.9."""
    data = load("freqresp")
    curve = data["methods"][method]["susp_defl"]
    best = max((m, f) for m, f, c in zip(curve["magnitude"], data["frequency_hz"],
                                         curve["coherence"], strict=True) if c >= 0.9)
    return best[1]


def _paper_shape(table: str, method: str) -> float:
    """The paper's z1 over z1'' of one method [mm per m/s^2], from the pooled file's
    paper cells."""
    cells = load("pool")["by_name"]["cells"]
    return 1e3 * (cells[f"{table} {method} body_disp"]["paper"]
                  / cells[f"{table} {method} body_acc"]["paper"])


def frontier_table(name: str, _: str) -> str:
    """The physics step's accuracy-cost table of ``scripts/frontier_physics.py --json``,
    drawn by that script's own ``markdown`` from the file's measurements."""
    script = _script("frontier_physics")
    rows = load(name)["steps"]
    steps = [row["timestep"] for row in rows]
    errors = {(m, row["timestep"]): e for row in rows for m, e in row["z1_error"].items()}
    cost = {(m, row["timestep"]): c for row in rows
            for m, c in row["cpu_seconds_8_runs"].items()}
    shifts = {row["timestep"]: (row["table_shift_over_stderr"], row["worst_cell"])
              for row in rows}
    return script.markdown(steps, errors, cost, shifts)


def convergence_table(name: str, _: str) -> str:
    """The error-against-step table of ``scripts/convergence_physics.py --json``, drawn by
    that script's own ``_table`` from the file's errors."""
    rows = load(name)["errors"]
    errors = {(r["method"], r["integrator"], r["timestep"]): r["z1_error"] for r in rows}
    unique = lambda key: list(dict.fromkeys(r[key] for r in rows))  # noqa: E731
    steps = sorted(unique("timestep"), reverse=True)
    return _script("convergence_physics")._table(errors, unique("method"),
                                                 unique("integrator"), steps)


def sweep_table(name: str, unit: str) -> str:
    """A sweep's ratios of mean RMS z1'' to A's per value (``onewheel sweep --json``),
    with A's mean RMS z1'' and, last, the paper's table at the sweep's bandwidth; the
    values written in ``unit`` (``ms`` scales seconds, ``-`` for none), the sweep's base
    value marked."""
    from onewheel_mj.paper import paper_table

    study = load(name)
    methods = [m for m in study["methods"] if m != "A"]
    base = study["spec"]
    for key in study["path"].split("."):
        base = base.get(key) if isinstance(base, dict) else None
    scale, suffix = (1e3, " ms") if unit == "ms" else (1.0, "" if unit == "-" else f" {unit}")
    mark = " (paper)" if study["path"].startswith("rig.") else " (default)"
    head = [study["path"], "A z1'' [m/s^2]"] + [
        f"{Path(m[7:]).stem if m.startswith('policy:') else m}/A" for m in methods]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in study["rows"]:
        label = f"{row['value'] * scale:g}{suffix}" + (mark if row["value"] == base else "")
        if "error" in row:
            lines.append(f"| {label} | diverged: {row['error']} |" + " |" * len(methods))
            continue
        cells = [f"{row['mean']['A']['body_acc']:.3f}"]
        cells += [f"{row['ratio_to_A'][m]['body_acc']:.3f}" for m in methods]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    paper = paper_table(study["bandwidth"])
    if paper:
        cells = [f"{paper['A']['body_acc']:g}"] + [
            f"{paper[m]['body_acc'] / paper['A']['body_acc']:.3f}" if m in paper else "-"
            for m in methods]
        lines.append(f"| the paper's table at {study['bandwidth']:g} Hz | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines)


def _percent(value) -> str:
    return "-" if value is None else f"{100 * value:.2g}%"


def compare_table(name: str, method: str) -> str:
    """A compare study's variants for ``method`` (``onewheel compare --json``): mean RMS
    z1'' and J over seeds, the difference from the 3-DOF ODE on the same seed (RMS of the
    error in z1 and z1'', relative to the ODE's RMS) and the fraction of samples the body
    sticks."""
    entries = [e for e in load(name)["variants"] if e["method"] == method]
    lines = ["| variant | z1'' [m/s^2] | J | z1 diff from ODE | z1'' diff | body stuck |",
             "|---|---|---|---|---|---|"]
    for e in entries:
        diff = e["diff_vs_ode3"] if e["name"] != "ode3" else None  # the reference itself
        diff = diff or {}
        lines.append(f"| {e['name']} | {e['rms']['body_acc']:.3f} | {e['J']:.3g} | "
                     f"{_percent(diff.get('body_disp'))} | {_percent(diff.get('body_acc'))} | "
                     f"{_percent(e['stick_fraction']['body'])} |")
    return "\n".join(lines)


def compare_ratios_table(name: str, _: str) -> str:
    """A compare study's z1'' ratio to A (paired over seeds) per variant and method, and
    the paper's Table 2 last."""
    from onewheel_mj.paper import paper_table

    study = load(name)
    methods = [m for m in study["meta"]["methods"] if m != "A"]
    by = {(e["name"], e["method"]): e for e in study["variants"]}
    names = list(dict.fromkeys(e["name"] for e in study["variants"]))
    lines = ["| variant | " + " | ".join(f"{m}/A" for m in methods) + " |",
             "|---|" + "---|" * len(methods)]
    for n in names:
        cells = [f"{by[n, m]['ratio_to_A']['body_acc']['mean']:.3f}" for m in methods]
        lines.append(f"| {n} | " + " | ".join(cells) + " |")
    paper = paper_table(study["meta"]["bandwidth"])
    if paper:
        cells = [f"{paper[m]['body_acc'] / paper['A']['body_acc']:.3f}" for m in methods]
        lines.append(f"| the paper's table at {study['meta']['bandwidth']:g} Hz | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines)


def bench_physics_table(name: str, _: str) -> str:
    """``scripts/bench_physics.py --json``'s throughput per case: the median steps/s, the
    range over the repeats, and bare's rate over the case's (the ``mj_step(m, d, 20)`` cases
    against bare's of the same loop); the step-cost cases are :func:`step_cost_table`'s."""
    bench = load(name)
    median, raw = bench["median_steps_per_s"], bench["raw_steps_per_s"]
    lines = ["| case | steps/s (median) | range over the repeats | x bare |", "|---|---|---|---|"]
    for case, rate in median.items():
        if case.startswith("step cost"):
            continue
        bare = median["bare [mj_step n=20]" if "n=20" in case else "bare"]
        lines.append(f"| {case} | {rate / 1e3:.1f}k | {min(raw[case]) / 1e3:.1f}k-"
                     f"{max(raw[case]) / 1e3:.1f}k | {bare / rate:.2f} |")
    return "\n".join(lines)


def step_cost_table(name: str, _: str) -> str:
    """``scripts/bench_physics.py --json``'s cost per simulated second of each (integrator,
    step) of its ``STEP_CHOICES``: the bare compiled loop and a closed-loop D run, in ms of
    wall time per simulated second and as a ratio to the first choice."""
    script, median = _script("bench_physics"), load(name)["median_steps_per_s"]
    lines = ["| physics | bare compiled loop | closed-loop run, Method D |", "|---|---|---|"]
    cost = {(kind, choice): 1e3 / (median[f"step cost {kind} {script._choice_label(*choice)}"]
                                   * choice[1])
            for kind in ("loop", "runner D") for choice in script.STEP_CHOICES}
    first = script.STEP_CHOICES[0]
    for choice in script.STEP_CHOICES:
        cells = [f"{cost[kind, choice]:.2f} ms ({cost[kind, choice] / cost[kind, first]:.2f})"
                 for kind in ("loop", "runner D")]
        lines.append(f"| {choice[0]} {choice[1] * 1e3:.4g} ms | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def bench_rigs_table(name: str, _: str) -> str:
    """``scripts/bench_studies.py --json``'s ``rigs`` section: steps/s of the batched runner
    and of one bare ``Batch.rollout`` of the same steps, per method and number of rigs, and
    at the largest batch two Batch threads and two worker processes against one thread."""
    rigs = load(name)["rigs"]
    lines = ["| method, rigs | engine [steps/s] | bare `Batch.rollout` [steps/s] | ratio | "
             "2 Batch threads / 2 worker processes [steps/s] |", "|---|---|---|---|---|"]
    for case, row in rigs.items():
        two = ""
        if "runner, 2 Batch threads" in row:
            threads, procs = row["runner, 2 Batch threads"], row["runner, 2 processes"]
            one = row["batched runner"]
            two = (f"{threads / 1e3:.0f}k / {procs / 1e3:.0f}k ({threads / one:.2f}x / "
                   f"{procs / one:.2f}x one thread)")
        lines.append(f"| {case.replace(' N=', ', N = ')} | {row['batched runner'] / 1e3:.0f}k | "
                     f"{row['bare rollout'] / 1e3:.0f}k | {row['ratio runner / bare']:.2f} | "
                     f"{two} |")
    return "\n".join(lines)


def _batch_ratios(low: int = 16) -> list[float]:
    """The engine's ratios to bare batched stepping from ``low`` rigs on."""
    return [row["ratio runner / bare"] for case, row in load("bench_studies")["rigs"].items()
            if int(case.split("N=")[1]) >= low]


def _verdict(value: float, limit: float, at_most: bool = True) -> str:
    """``met`` or ``not met`` (a target of the issue, at this measurement)."""
    return "met" if (value <= limit if at_most else value >= limit) else "not met"


def measured_on(name: str, _: str) -> str:
    """Where a benchmark's file was measured (its ``measured_on``, written by
    :func:`onewheel_mj.outputs.measured_on`), as one sentence."""
    facts = load(name)["measured_on"]
    start, end = facts["load_average_start"], facts["load_average_end"]
    changed = " (with uncommitted changes to the code)" if facts["uncommitted_changes"] else ""
    return (f"`{facts['command']}`, {facts['date']}, commit `{facts['commit'][:7]}`"
            f"{changed}, on {facts['cores']} cores, load average {start[0]:.1f} at the start and "
            f"{end[0]:.1f} at the end (1 min; {start[2]:.1f} over 15 min at the start); "
            f"MuJoCo {facts['mujoco']}, Python {facts['python']}.")


def _variant(name: str, variant: str, method: str) -> dict:
    """The compare file ``name``'s entry of ``variant`` and ``method``."""
    found = [e for e in load(name)["variants"] if e["name"] == variant and e["method"] == method]
    if len(found) != 1:
        raise ValueError(f"{FILES[name]} has {len(found)} entries {variant!r}, {method!r}")
    return found[0]


def _shape_vs_paper(variant: str, signal: str) -> float:
    """Method A's ``signal`` over its RMS z1'' in ``docs/results/compare.json``'s
    ``variant``, relative to the same ratio in the paper's Table 2, minus 1 (the signal
    scaled to the paper's body acceleration)."""
    from onewheel_mj.paper import paper_table

    rms, paper = _variant("compare", variant, "A")["rms"], paper_table(5.0)["A"]
    return rms[signal] / rms["body_acc"] / (paper[signal] / paper["body_acc"]) - 1


def _calibrated_amplitude(level: str) -> float:
    """The road RMS ``compare --calibrate`` finds for Coulomb friction at ``level`` over
    the frictionless rig's, minus 1."""
    amplitude = {v: _variant("calibrate", v, "A")["calibrated"]["road_rms"]
                 for v in ("mujoco none", f"mujoco coulomb {level}")}
    return amplitude[f"mujoco coulomb {level}"] / amplitude["mujoco none"] - 1


def _contact_zero() -> list[float]:
    """Contact at zero preload against the frictionless rig in ``docs/results/compare.json``:
    the relative difference of every RMS value, every method."""
    out = []
    for method in load("compare")["meta"]["methods"]:
        zero = _variant("compare", "mujoco contact 0N", method)["rms"]
        none = _variant("compare", "mujoco none", method)["rms"]
        out += [abs(zero[s] / none[s] - 1) for s in none if none[s]]
    return out


def _per_seed_ratio(name: str, bandwidth: str, method: str) -> list[float]:
    """``method``'s RMS z1'' over A's, seed by seed, in the reproduce file ``name``."""
    study = load(name)[bandwidth]
    return [x / a for x, a in zip(study[method]["per_seed"]["body_acc"],
                                  study["A"]["per_seed"]["body_acc"], strict=True)]


def _moved(name: str, former: str, bandwidth: str = "5.0") -> list[float]:
    """B, C and D's mean RMS z1'' in reproduce file ``name`` over file ``former``'s, minus 1."""
    return [load(name)[bandwidth][m]["body_acc"] / load(former)[bandwidth][m]["body_acc"] - 1
            for m in ("B", "C", "D")]


def _a_over_paper(signals: tuple[str, ...]) -> list[float]:
    """``docs/results/reproduce.json``'s Method A at 5 Hz over the paper's Table 2, minus 1."""
    from onewheel_mj.paper import paper_table

    ours, paper = load("reproduce")["5.0"]["A"], paper_table(5.0)["A"]
    return [ours[s] / paper[s] - 1 for s in signals]


def _comfort(bandwidth: str, method: str, key: str) -> float:
    """``method``'s comfort ratio to A (``key`` of ``ratio_to_A``, paired over seeds) in
    ``docs/results/reproduce.json``."""
    return load("reproduce")[bandwidth][method]["comfort"]["ratio_to_A"][key]["mean"]


def comfort_table(name: str, _: str) -> str:
    """A reproduce study's ride comfort and road holding per method (``onewheel reproduce
    --json``): the paired ratio of RMS z1'' and of a_w to A, the mean a_w, tyre dynamic
    over static load and largest |z1 - z2|, at each bandwidth of the file."""
    study = load(name)
    bandwidths = [b for b in ("5.0", "2.5") if b in study]
    methods = list(study[bandwidths[0]])
    lines = ["| | " + " | ".join(methods) + " |", "|---|" + "---|" * len(methods)]
    rows = [("RMS z1'' ratio to A", lambda e: f"{e['paired_body_acc_ratio']['mean']:.3f}"),
            ("a_w [m/s^2]", lambda e: f"{e['comfort']['mean']['a_w']:.3f}"),
            ("a_w ratio to A", lambda e: f"{e['comfort']['ratio_to_A']['a_w']['mean']:.3f}"),
            ("tyre dyn/static", lambda e: f"{e['comfort']['mean']['tyre_load_ratio']:.3f}"),
            ("max \\|z1-z2\\| [mm]",
             lambda e: f"{e['comfort']['mean']['susp_travel_used'] * 1e3:.2f}")]
    for bandwidth in bandwidths:
        for label, cell in rows:
            cells = [cell(study[bandwidth][m]) for m in methods]
            lines.append(f"| {float(bandwidth):g} Hz: {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


# The fits of rounds two to four (docs/fit-2026-12-round2.md and -round3.md): what their
# pages say of the evaluations, derived at build time from the committed states, fit
# JSONs, rig files and the fitted rigs' reproduce files with the fit's own objective
# (onewheel_mj.experiments.fit.objective), so no figure of theirs is typed.

_CACHED: list = []
HUNT = 3.0  # a seed's force above HUNT times the median over its seeds: a limit cycle
SIGNAL_UNITS = {"controller.output_gain": "", "controller.membership_width": "",
                "controller.s_max": "", "actuator.dead_time": " [ms]",
                "actuator.natural_freq": " [rad/s]", "actuator.dead_band": " [V]",
                "actuator.air_stiffness": " [N/m]", "actuator.air_damping": " [N s/m]",
                "friction_level": " [N]", "road_rms": " [mm]", "vibrator_freq": " [Hz]"}
SCALE = {"actuator.dead_time": 1e3, "road_rms": 1e3}  # shown in ms and mm


def _cached(function):
    """:func:`functools.cache`, cleared with :func:`load`'s on every build."""
    cached = cache(function)
    _CACHED.append(cached)
    return cached


@_cached
def _paper_tables() -> dict:
    """The paper's tables by name: ``{"2": (5.0, cells), "3": (2.5, cells)}``."""
    from onewheel_mj.paper import TABLES as PAPER

    return dict(PAPER)


@_cached
def _targets() -> dict:
    from onewheel_mj.experiments.fit.targets import paper_targets

    return paper_targets()


@_cached
def _chosen(table: str | None = None) -> list:
    """The fits' cells (:data:`FIT_SIGNALS` of both tables, A's force left out), or one
    table's."""
    from onewheel_mj.experiments.fit import objective

    targets = _targets()
    return objective.cells(targets, [table] if table else list(targets), FIT_SIGNALS)


@_cached
def _history(state: str) -> list[dict]:
    """A state's finished evaluations (each with its per-seed cells)."""
    return [r for r in load(state)["history"] if "cells" in r]


def _cell_arrays(records: list[dict]) -> dict:
    """Per fitted cell, its per-seed values over ``records``: an (evaluations, seeds)
    array, for the rankings over a whole state at once."""
    import numpy as np

    return {cell: np.array([r["cells"][cell[0]][cell[1]][cell[2]] for r in records],
                           dtype=float) for cell in _chosen()}


def _vector_sigmas(records: list[dict], robust: bool) -> dict:
    """:func:`objective.median_sigmas` (``robust`` False) or :func:`objective.fixed_sigmas`
    over ``records`` (True), for every record at once (``tests/test_results_pages.py``
    holds them to the objective's own)."""
    import numpy as np

    from onewheel_mj.experiments.fit import objective

    floor, out = objective.DEFAULT_FLOOR, {}
    for cell, values in _cell_arrays(records).items():
        if robust:
            median = np.median(values, axis=1)
            mad = np.median(np.abs(values - median[:, None]), axis=1)
            with np.errstate(divide="ignore", invalid="ignore"):
                rel = np.where(median > 0, objective.MAD_TO_SD * mad
                               / math.sqrt(values.shape[1]) / median, 0.0)
        else:
            mean = values.mean(axis=1)
            se = values.std(axis=1, ddof=1) / math.sqrt(values.shape[1])
            with np.errstate(divide="ignore", invalid="ignore"):
                rel = (se / mean)[mean > 0]
        out[cell] = math.sqrt(floor ** 2 + float(np.median(rel)) ** 2)
    return out


def _vector_scores(records: list[dict], sigmas: dict | None) -> list[float]:
    """:func:`objective.misfit` of every record at once (the fits' cells; ``sigmas`` None:
    each candidate's own)."""
    import numpy as np

    from onewheel_mj.experiments.fit import objective

    total = np.zeros(len(records))
    for cell, values in _cell_arrays(records).items():
        mean = values.mean(axis=1)
        target = _paper_cell(*cell)
        with np.errstate(divide="ignore", invalid="ignore"):
            if sigmas is None:
                se = values.std(axis=1, ddof=1) / math.sqrt(values.shape[1])
                sigma = np.sqrt((se / mean) ** 2 + objective.DEFAULT_FLOOR ** 2)
            else:
                sigma = sigmas[cell]
            term = np.where(mean > 0, (np.log(mean / target) / sigma) ** 2, np.inf)
        total += term
    return [float(x) for x in total]


@_cached
def _sigmas(spec: str) -> dict | None:
    """Cell sigmas of a ranking: ``candidate`` (each candidate's own seed spread, the fits'
    chi^2 before ``fit --sigma fixed``), ``median:STATE`` (``scripts/fit_finding.py --sigma
    median``: the median over STATE's evaluations of each cell's relative standard error),
    ``robust:STATE`` (the median of the robust one, as a pilot's) or ``own:FIT`` (the fixed
    sigmas a fit's JSON records: its reference's or pilot's)."""
    kind, _, name = spec.partition(":")
    if kind == "candidate":
        return None
    if kind in ("median", "robust"):
        return _vector_sigmas(_history(name), robust=kind == "robust")
    if kind == "own":
        recorded = load(name)["reference"]["sigmas"]
        return {cell: recorded[cell[0]][cell[1]][cell[2]] for cell in _chosen()}
    raise ValueError(f"no sigmas {spec!r} (candidate, median:STATE, robust:STATE, own:FIT)")


def _chi2(record: dict, sigmas: str, table: str | None = None) -> float:
    """``record``'s chi^2 under ``sigmas`` (of one table's cells), by the fit's objective."""
    from onewheel_mj.experiments.fit import objective

    return objective.misfit(record, _targets(), _chosen(table), sigmas=_sigmas(sigmas))


@_cached
def _scores(state: str, sigmas: str) -> list[float]:
    """chi^2 of every evaluation of ``state`` under ``sigmas``."""
    return _vector_scores(_history(state), _sigmas(sigmas))


@_cached
def _record(who: str) -> dict:
    """An evaluation's per-seed cells (``{"cells": {table: {method: {signal: [...]}}}}``):
    of a fit's or rig file's best (found in its state, :data:`STATE_OF`), of a fitted rig's
    reproduce file (its per-seed values), or ``STATE@SIGMAS[@N]``: the best of the state's
    (first N) evaluations under those sigmas (:func:`_sigmas`)."""
    if "@" in who:
        state, sigmas, *first = who.split("@")
        scores = _scores(state, sigmas)[:int(first[0])] if first else _scores(state, sigmas)
        return _history(state)[min(range(len(scores)), key=scores.__getitem__)]
    data = load(who)
    if data.get("schema") == "onewheel-mj/reproduce":
        return {"cells": {table: {m: {s: entry["per_seed"][s] for s in FIT_SIGNALS}
                                  for m, entry in data[str(bw)].items()}
                          for table, (bw, _) in _paper_tables().items() if str(bw) in data}}
    if who not in STATE_OF:
        raise ValueError(f"{FILES[who]}: no state of its evaluations (STATE_OF)")
    best = data["best"]["params"]
    found = [r for r in _history(STATE_OF[who]) if r["params"] == best]
    if not found:
        raise ValueError(f"{FILES[STATE_OF[who]]} holds no evaluation of {FILES[who]}'s best")
    return found[0]


def _seeds(who: str) -> list[int]:
    """The seeds of :func:`_record`'s per-seed lists, in their order."""
    name = who.split("@")[0]
    data = load(STATE_OF.get(name, name))
    return data["seeds"] if data.get("schema") == "onewheel-mj/reproduce" else (
        data["config"]["seeds"])


@_cached
def _fit_tables(name: str) -> dict:
    """A fit's tables (``model``, ``paper`` and log ``residual`` per method and signal): its
    JSON's, or built from a fitted rig's reproduce file (its means over the seeds beside
    the paper's tables)."""
    data = load(name)
    if data.get("schema") != "onewheel-mj/reproduce":
        return data["tables"]
    out = {}
    for table, (bw, paper) in _paper_tables().items():
        if str(bw) not in data:
            continue
        model = {m: {s: entry[s] for s in FIT_SIGNALS} for m, entry in data[str(bw)].items()}
        out[table] = {"model": model, "paper": {m: dict(paper[m]) for m in model},
                      "residual": {m: {s: math.log(model[m][s] / paper[m][s])
                                       if paper[m][s] and model[m][s] > 0 else None
                                       for s in FIT_SIGNALS} for m in model}}
    return out


def _mean(who: str, table: str, method: str, signal: str) -> float:
    return statistics.fmean(_record(who)["cells"][table][method][signal])


def _paper_cell(table: str, method: str, signal: str) -> float:
    return _targets()[table].cells[method][signal]


def _hunting(cells: dict) -> list[int]:
    """The positions of the seeds on which a method hunts: its force above :data:`HUNT`
    times the median of its seeds' (a passive method's, zero, never)."""
    median = statistics.median(cells["force"])
    return [i for i, f in enumerate(cells["force"]) if median > 0 and f > HUNT * median]


def _hunts(record: dict) -> bool:
    return any(_hunting(c) for methods in record["cells"].values() for c in methods.values())


def _join(items: list) -> str:
    """``0``, ``0 and 5``, ``B, C and D``; ``none`` for none."""
    items = [str(i) for i in items]
    if not items:
        return "none"
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _over(methods: str, value, end: str | None = None) -> float:
    """``value(method)`` for one method, or the ``end`` (``min``, ``max``, ``absmax``) over
    several (``BCD``)."""
    values = [value(m) for m in methods]
    if end is None:
        if len(values) != 1:
            raise ValueError(f"several methods {methods!r} need min, max or absmax")
        return values[0]
    return {"min": min, "max": max, "absmax": lambda v: max(map(abs, v))}[end](values)


def _seed_values(who: str, table: str, methods: str, signal: str, which: str) -> list[float]:
    """The per-seed values of ``methods``' ``signal`` (``calm``: on the seeds where the
    method does not hunt)."""
    out = []
    for m in methods:
        cells = _record(who)["cells"][table][m]
        skip = set(_hunting(cells)) if which == "calm" else set()
        out += [v for i, v in enumerate(cells[signal]) if i not in skip]
    return out


def _ratio(who: str, table: str, method: str) -> float:
    """``method``'s mean z1'' over A's (the ratio of the mean cells)."""
    return _mean(who, table, method, "body_acc") / _mean(who, table, "A", "body_acc")


def _ratio_diff(who: str, table: str, method: str) -> float:
    paper = _paper_cell(table, method, "body_acc") / _paper_cell(table, "A", "body_acc")
    return _ratio(who, table, method) - paper


def _share(who: str, sigmas: str, table: str, methods: str, signal: str) -> float:
    """The share of ``who``'s chi^2 (under ``sigmas``) in ``methods``' ``signal`` cells."""
    z2 = _contributions(who, sigmas)
    return sum(z2[table, m, signal] for m in methods) / sum(z2.values())


@_cached
def _residuals(who: str, sigmas: str) -> dict:
    """Each cell's (log residual, sigma) for ``who`` under ``sigmas``."""
    from onewheel_mj.experiments.fit import objective

    return objective.residuals(_record(who), _targets(), _chosen(), sigmas=_sigmas(sigmas))


def _contributions(who: str, sigmas: str) -> dict:
    """Each cell's (log residual / sigma)^2: its term of chi^2."""
    return {cell: (r / s) ** 2 for cell, (r, s) in _residuals(who, sigmas).items()}


def _rank(who: str, sigmas: str, state: str) -> int:
    """``who``'s rank among ``state``'s evaluations under ``sigmas`` (1 the best)."""
    own = _chi2(_record(who), sigmas)
    return 1 + sum(score < own for score in _scores(state, sigmas))


def _reach(state: str, table: str, method: str, signal: str, den: str, end: str) -> float:
    """The lowest or highest, over ``state``'s evaluations, of the mean over seeds of
    ``method``'s per-seed ``signal`` over its ``den`` (``scripts/fit_finding.py``'s
    reach of a shape ratio)."""
    values = [statistics.fmean(x / d for x, d in zip(r["cells"][table][method][signal],
                                                      r["cells"][table][method][den],
                                                      strict=True))
              for r in _history(state)]
    return {"min": min, "max": max}[end](values)


def _step_rows(name: str) -> list[dict]:
    return load(name)["rows"]


def _step_spread(name: str, which: str, n: str) -> float:
    """The spread of chi^2 (at the ``screen`` or ``fine`` step) over the ``n`` rows of
    lowest chi^2 at the screening step."""
    rows = sorted(_step_rows(name), key=lambda r: r["chi2_screen"])[:int(n)]
    values = [r[f"chi2_{which}"] for r in rows]
    return max(values) - min(values)


def _profile_bins(fit: str) -> int:
    return len(next(v["values"] for v in load(fit)["uncertainty"]["profile"]["unknowns"].values()
                    if "values" in v))


def _shape_low(table: str, signal: str) -> float:
    """Round one's (``rigs/fitted-2026-12.json``'s state) lowest candidate of Method A's
    ``signal`` over its z1'', relative to the paper's, minus 1."""
    label = f"Table {table}, A {LABELS[signal]}/z1''"
    row = next(r for r in _shape_rows("fit", "fitstate") if r[0] == label)
    return row[3] / row[1] - 1


def _unreached(state: str) -> list[str]:
    """The cells, ratios to A and shape ratios (``scripts/fit_finding.py``'s rows) whose
    paper value no evaluation of ``state`` reaches: outside the range of their means."""
    finding, targets = _script("fit_finding"), _targets()
    rows = [(t, m, s, False) for t, m, s in _chosen()]
    rows += [(t, m, "body_acc", True) for t in targets for m in ("B", "C", "D")]
    rows += [(t, m, s, "body_acc") for t in targets for m in targets[t].cells
             for s in ("body_vel", "body_disp", "susp_defl")]
    out = []
    for t, m, s, ratio in rows:
        values = [finding.cell_values(r, t, m, s, ratio) for r in _history(state)]
        if not min(values) <= finding.target_of(targets, t, m, s, ratio) <= max(values):
            name = {True: f"{m}/A {s}", False: f"{m} {s}"}.get(ratio, f"{m} {s}/{ratio}")
            out.append(f"Table {t} {name}")
    return out


def _frontier_z1_max(step: str) -> float:
    """The largest error of RMS z1 against the ODE over the methods at ``step`` [s] in the
    frontier's file."""
    row = min(load("frontier")["steps"], key=lambda r: abs(r["timestep"] - float(step)))
    return max(row["z1_error"].values())


# Values of arguments, ``{{ derived:NAME/ARG/ARG | FORMAT }}``; WHO is :func:`_record`'s,
# SIGMAS :func:`_sigmas`', METHODS one or several letters (``BCD``) with ``min``, ``max``
# or ``absmax`` over several.
DERIVED_OF = {
    "chi2": lambda who, sigmas, table=None: _chi2(_record(who), sigmas, table),
    "chi2_per_dof": lambda who, sigmas, fit: (_chi2(_record(who), sigmas)
                                              / load(fit)["best"]["dof"]),
    "rank": _rank,
    "evaluations": lambda state: len(load(state)["history"]),
    "hunting": lambda state: sum(_hunts(r) for r in _history(state)),
    "hunting_methods": lambda who, table: _join(
        [m for m, c in _record(who)["cells"][table].items() if _hunting(c)]),
    "hunting_seeds": lambda who, table, method: _join(
        [_seeds(who)[i] for i in _hunting(_record(who)["cells"][table][method])]),
    "seeds": lambda who, table, methods, signal, end, which="all": {"min": min, "max": max}[
        end](_seed_values(who, table, methods, signal, which)),
    "seed": lambda who, table, method, signal, seed: _record(who)["cells"][table][method][
        signal][_seeds(who).index(int(seed))],
    "ratio": lambda who, table, methods, end=None: _over(
        methods, lambda m: _ratio(who, table, m), end),
    "paper_to_A": lambda table, methods, end=None: _over(
        methods, lambda m: _paper_cell(table, m, "body_acc") / _paper_cell(table, "A",
                                                                           "body_acc"), end),
    "ratio_diff": lambda who, table, methods, end=None: _over(
        methods, lambda m: _ratio_diff(who, table, m), end),
    "rel": lambda who, table, methods, signal, end=None: _over(
        methods, lambda m: _mean(who, table, m, signal) / _paper_cell(table, m, signal) - 1,
        end),
    "share": _share,
    "sigma": lambda sigmas, table, methods, signal, end=None: _over(
        methods, lambda m: _sigmas(sigmas)[table, m, signal], end),
    "sigma_median": lambda sigmas: statistics.median(_sigmas(sigmas).values()),
    "underweight": lambda sigmas, table, method, signal: (
        _sigmas(sigmas)[table, method, signal] / statistics.median(_sigmas(sigmas).values())
    ) ** 2,
    "reach": _reach,
    "paper_ratio": lambda table, method, signal, den: (_paper_cell(table, method, signal)
                                                       / _paper_cell(table, method, den)),
    "step_max_rel": lambda name: max(abs(r["chi2_fine"] / r["chi2_screen"] - 1)
                                     for r in _step_rows(name)),
    "step_max_shift": lambda name: max(r["largest_cell_shift_sigma"] for r in _step_rows(name)),
    "step_spread": _step_spread,
    "identified": lambda fit: sum(load(fit)["uncertainty"]["identified"].values()),
    "profile_bins": _profile_bins,
    "per_bin": lambda fit: sum(load(fit)["evaluations"].values()) / _profile_bins(fit),
    "holdout_factor": lambda fit: math.exp(
        load(fit)["uncertainty"]["posterior"]["surrogate"]["holdout_rmse"]),
    "shape_low": _shape_low,
    "per_dof": lambda fit: load(fit)["best"]["misfit"] / load(fit)["best"]["dof"],
    "unreached": lambda state: _join(_unreached(state)),
    "frontier_z1_max": _frontier_z1_max,
}


def step_effect_table(name: str, _: str) -> str:
    """``scripts/fit_step_effect.py --json``'s rows: chi^2 at the screening and the fine
    step, their difference and the largest shift of a cell in units of its sigma."""
    data = load(name)
    screen, fine = (f"{data[k] * 1e3:g} ms" for k in ("screen_timestep", "fine_timestep"))
    lines = [f"| chi^2 at {screen} | chi^2 at {fine} | difference | largest cell shift "
             "[sigma] |", "|---|---|---|---|"]
    for row in data["rows"]:
        lines.append(f"| {row['chi2_screen']:.1f} | {row['chi2_fine']:.1f} | "
                     f"{row['chi2_fine'] - row['chi2_screen']:+.1f} | "
                     f"{row['largest_cell_shift_sigma']:.2f} |")
    return "\n".join(lines)


def chi2_shares_table(who: str, sigmas: str, n: int = 8) -> str:
    """The ``n`` cells of largest share of ``who``'s chi^2 under ``sigmas``: model / paper,
    log residual, sigma and share."""
    residuals, z2 = _residuals(who, sigmas), _contributions(who, sigmas)
    total = sum(z2.values())
    lines = ["| cell | model / paper | log residual | sigma | share of chi^2 |",
             "|---|---|---|---|---|"]
    for cell in sorted(z2, key=lambda c: -z2[c])[:n]:
        table, method, signal = cell
        (residual, sigma), model = residuals[cell], _mean(who, *cell)
        lines.append(f"| Table {table} {method} {LABELS[signal]} [{UNITS[signal]}] | "
                     f"{model:.4g} / {_paper_cell(*cell):.4g} | {residual:+.2f} | "
                     f"{sigma:.3f} | {100 * z2[cell] / total:.0f} % |")
    return "\n".join(lines)


def uncertainty_table(fit: str, _: str) -> str:
    """A fit's intervals per unknown (its JSON's ``uncertainty``): the best value, the
    profile's interval, the bootstrap's 16-84 % and, when the fit ran ``--posterior``, the
    posterior's median [16-84 %], and whether the fit counts it identified."""
    data = load(fit)
    unc = data["uncertainty"]
    posterior = unc.get("posterior", {}).get("unknowns", {})
    head = ["unknown", "best", "profile", "bootstrap 16-84 %"]
    head += ["posterior median [16-84 %]"] if posterior else []
    lines = ["| " + " | ".join(head + ["identified"]) + " |", "|---|" * 1 + "---|" * len(head)]
    for name, profile in unc["profile"]["unknowns"].items():
        scale = SCALE.get(name, 1.0)

        def show(x, scale=scale):
            return f"{x * scale:,.0f}" if abs(x * scale) >= 1000 else f"{x * scale:.3g}"
        best = data["best"]["params"][name]
        if "choices" in profile:
            cells = [f"`{best}`", "within: " + ", ".join(profile["within"]), "-"]
            cells += ["-"] if posterior else []
        else:
            low, high = profile["interval"]
            boot = unc["bootstrap"]["unknowns"].get(name)
            cells = [show(best), f"{show(low)}-{show(high)}",
                     f"{show(boot['p16'])}-{show(boot['p84'])}" if boot else "-"]
            if posterior:
                post = posterior.get(name)
                cells.append(f"{show(post['median'])} [{show(post['p16'])}-{show(post['p84'])}]"
                             if post else "-")
        identified = "yes" if unc["identified"].get(name) else "no"
        lines.append(f"| {name}{SIGNAL_UNITS.get(name, '')} | " + " | ".join(cells)
                     + f" | {identified} |")
    return "\n".join(lines)


def policy_table(name: str, bandwidth: str) -> str:
    """A learned baseline beside the methods at one bandwidth (``scripts/compare_policy.py
    --json``): each column's mean +- standard deviation over the seeds, and J over A's."""
    study = load(name)
    rows = study["bandwidths"][bandwidth]
    keys = list(study["columns"])
    scale = {"susp_travel_used": 1e3}  # m -> mm
    titles = [study["columns"][k].replace("travel m", "max travel mm") for k in keys]
    lines = ["| method | " + " | ".join(titles) + " | J / J of A |",
             "|---|" + "---:|" * (len(keys) + 1)]
    for method, values in rows.items():
        cells = [f"{values[k] * scale.get(k, 1):.3g} \u00b1 "
                 f"{values[k + '_sd'] * scale.get(k, 1):.2g}" for k in keys]
        label = f"**{method}**" if method == "policy" else method
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {values['J_ratio']:.3f} |")
    return "\n".join(lines)


def learners_table(_: str, names: str) -> str:
    """Learned baselines side by side (``names``: comma-separated files of
    ``scripts/compare_policy.py --json``): the learner, its budget and wall time, and the
    policy's J over passive's, force and a_w at each bandwidth."""
    lines = ["| learner | steps | wall time | J / J of A, 5 Hz | 2.5 Hz (unchanged) "
             "| u [N], 5 Hz | a_w [m/s^2], 5 Hz |", "|---|---:|---:|---:|---:|---:|---:|"]
    for name in names.split(","):
        study = load(name)
        trained = study["policy"]["trained_on"]
        at5, at25 = study["bandwidths"]["5"]["policy"], study["bandwidths"]["2.5"]["policy"]
        lines.append(f"| {trained['algo'].upper()} (`{Path(study['policy']['file']).name}`) "
                     f"| {trained['steps']:,} | {trained['wall_s'] / 60:.0f} min "
                     f"| {at5['J_ratio']:.3f} | {at25['J_ratio']:.3f} | {at5['force']:.0f} "
                     f"| {at5['a_w']:.3f} |")
    return "\n".join(lines)


TABLES = {"reproduce": reproduce_table, "frontier": frontier_table, "fit": fit_table,
          "comfort": comfort_table,
          "fit_ratios": fit_ratios, "fit_shape": fit_shape, "convergence": convergence_table,
          "sweep": sweep_table, "bench_physics": bench_physics_table,
          "step_cost": step_cost_table, "bench_rigs": bench_rigs_table,
          "compare": compare_table, "compare_ratios": compare_ratios_table,
          "measured_on": measured_on, "pool_cells": pool_cells_table,
          "pool_ratios": pool_ratios_table, "screen_top": screen_top_table,
          "target_check": target_check_table, "step_effect": step_effect_table,
          "chi2_shares": chi2_shares_table, "uncertainty": uncertainty_table,
          "policy": policy_table, "learners": learners_table}
# Values derived from the files, for ``{{ derived:NAME | FORMAT }}``.
DERIVED = {
    "policy_hours": lambda: load("policy")["policy"]["trained_on"]["steps"] * 0.01 / 3600,
    "fit5h_chi2_per_dof": lambda: load("fit5h")["best"]["misfit"] / load("fit5h")["best"]["dof"],
    "pool_chi2_per_dof": lambda: load("pool")["best"]["chi2"] / load("pool")["best"]["dof"],
    **{f"wk_{key}": (lambda key=key: _wk()[key])
       for key in ("peak", "peak_low", "peak_high", "at_1", "at_50", "band_low", "band_high")},
    "susp_peak_A_hz": lambda: _susp_peak_hz("A"),
    "screen5_dc_rest": lambda: max(
        v["ST"] for k, v in load("screen5")["sobol"]["indices"]["3 D/C susp_defl"].items()
        if k not in ("controller.observer_sign", "controller.g_d")),
    **{f"paper_shape_{t}_{m}": (lambda t=t, m=m: _paper_shape(t, m))
       for t in ("2", "3") for m in "ABCD"},
    "fit_chi2_per_dof": lambda: load("fit")["best"]["misfit"] / load("fit")["best"]["dof"],
    "fit_shape_chi2": lambda: fit_shape_chi2("fit", "fitstate"),
    "fit_candidates": lambda: sum("cells" in r for r in load("fitstate")["history"]),
    "batch_ratio_min": lambda: min(_batch_ratios()),
    "batch_ratio_max": lambda: max(_batch_ratios()),
    "single_D_target": lambda: _verdict(
        load("bench_studies")["single"]["ratio D / bare mj_step"], 1.5),
    "single_D_1ms_target": lambda: _verdict(
        load("bench_studies")["single"]["ratio D / bare mj_step at 1 ms"], 1.5),
    "single_D_overhead_1ms_ms": lambda: 1e3 * (
        load("bench_studies")["single"]["seconds"]["D run, 1 ms"]
        - load("bench_studies")["single"]["seconds"]["bare mj_step, 1 ms"]),
    "reproduce_target": lambda: _verdict(
        load("bench_studies")["reproduce"]["ratio jobs=1 / bare batched"], 1.2),
    "jobs_target": lambda: _verdict(
        load("bench_studies")["reproduce"]["speed-up jobs=2 over jobs=1"], 1.7, at_most=False),
    "step_auto_over_1ms_loop": lambda: _step_cost_ratio("loop"),
    "step_auto_over_1ms_runner": lambda: _step_cost_ratio("runner D"),
    **{f"contact_{key}_{end}": (lambda key=key, end_of=end_of: end_of(_twins(key)))
       for key in ("acc", "z1", "effect") for end, end_of in (("min", min), ("max", max))},
    "frontier_cost_auto_A": lambda: _frontier_cost("A"),
    "frontier_cost_auto_D": lambda: _frontier_cost("D"),
    "frontier_cost_2.5ms_A": lambda: _frontier_cost("A", 2.5e-3),
    "frontier_cost_2.5ms_D": lambda: _frontier_cost("D", 2.5e-3),
    "single_D_overhead_ms": lambda: 1e3 * (
        load("bench_studies")["single"]["seconds"]["D run"]
        - load("bench_studies")["single"]["seconds"]["bare mj_step"]),
    "compare_A_susp_defl_none": lambda: _shape_vs_paper("mujoco none", "susp_defl"),
    "compare_A_susp_defl_coulomb_10N": lambda: _shape_vs_paper("mujoco coulomb 10N",
                                                               "susp_defl"),
    "calibrate_amplitude_1N": lambda: _calibrated_amplitude("1N"),
    "calibrate_amplitude_10N": lambda: _calibrated_amplitude("10N"),
    "contact_zero_max": lambda: max(_contact_zero()),
    "contact_zero_friction_peak": lambda: max(
        peak for m in load("compare")["meta"]["methods"]
        for peak in _variant("compare", "mujoco contact 0N", m)["friction_peak"].values()),
    "reproduce_A_scatter": lambda: (load("reproduce")["5.0"]["A"]["spread"]["body_acc"]
                                    / load("reproduce")["5.0"]["A"]["body_acc"]),
    "reproduce_BA_seed_sd": lambda: statistics.stdev(_per_seed_ratio("reproduce", "5.0", "B")),
    "reproduce_BA_seed0": lambda: _per_seed_ratio("reproduce", "5.0", "B")[
        load("reproduce")["5.0"]["B"]["per_seed"]["seed"].index(0)],
    "reproduce_moved_min": lambda: min(_moved("reproduce", "reproduce_implicitfast")),
    "reproduce_moved_max": lambda: max(_moved("reproduce", "reproduce_implicitfast")),
    "reproduce_A_above_paper_min": lambda: min(_a_over_paper(("body_vel", "body_disp",
                                                              "susp_defl"))),
    "reproduce_A_above_paper_max": lambda: max(_a_over_paper(("body_vel", "body_disp",
                                                              "susp_defl"))),
    "reproduce_A_tyre_below_paper": lambda: -_a_over_paper(("tyre_defl",))[0],
    **{f"comfort_{bw}_{m}_{key}": (lambda bw=bw, m=m, key=key: _comfort(bw, m, key) - 1)
       for bw in ("5.0", "2.5") for m in "BCD"
       for key in ("a_w", "tyre_load_ratio", "susp_travel_used")},
    "comfort_liftoff_max": lambda: max(
        e["comfort"]["mean"]["tyre_liftoff_fraction"] for bw in ("5.0", "2.5")
        for e in load("reproduce")[bw].values()),
}


def _twins(key: str) -> list[float]:
    """Contact against Coulomb at the same sliding force, over every level and method of
    the compare file: ``acc`` the relative difference of RMS z1'', ``z1`` the z1 series'
    difference relative to Coulomb's RMS, ``effect`` that difference relative to the
    friction's own effect."""
    diffs = [e["diff_vs_coulomb"] for e in load("compare")["variants"] if e["diff_vs_coulomb"]]
    pick = {"acc": lambda d: abs(d["rms_body_acc_ratio"] - 1), "z1": lambda d: d["body_disp"],
            "effect": lambda d: d["of_effect_body_disp"]}[key]
    return [pick(d) for d in diffs]


def _frontier_cost(method: str, step: float = 5e-3 / 3) -> float:
    """CPU cost of ``method``'s runs at ``step`` (by default the default step, 5/3 ms) over
    1 ms, in the frontier's file."""
    cost = {row["timestep"]: row["cpu_seconds_8_runs"][method] for row in load("frontier")["steps"]}
    return cost[min(cost, key=lambda h: abs(h - step))] / cost[1e-3]


def _step_cost_ratio(kind: str) -> float:
    """Cost per simulated second of the default step (RK4 at 5/3 ms) over RK4 at 1 ms, in
    ``scripts/bench_physics.py --json``'s file (``kind``: ``loop`` or ``runner D``)."""
    script, median = _script("bench_physics"), load("bench_physics")["median_steps_per_s"]

    def cost(step):
        return 1.0 / (median[f"step cost {kind} {script._choice_label('RK4', step)}"] * step)
    return cost(script.DEFAULT_STEP) / cost(1e-3)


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
    for cached in _CACHED:
        cached.cache_clear()
    return config


def on_page_markdown(markdown: str, page, config, files) -> str:
    """Render every results placeholder of every page (an error names the page)."""
    try:
        return render(markdown)
    except (ValueError, KeyError) as exc:
        raise ValueError(f"{page.file.src_uri}: {exc}") from exc
