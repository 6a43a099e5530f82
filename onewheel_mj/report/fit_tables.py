"""Text reports of ``fit``, ``tune`` and ``montecarlo`` (from their JSON-ready results)."""

from __future__ import annotations

from onewheel_mj.paper import LABELS


def _value(value) -> str:
    return f"{value:.5g}" if isinstance(value, int | float) else str(value)


def _params(params: dict) -> str:
    return ", ".join(f"{k} = {_value(v)}" for k, v in params.items())


def format_fit(result: dict) -> str:
    """The best parameters with their uncertainty, which unknowns the tables identify, the
    misfit per table, and each table's cells beside the targets with their residuals."""
    best = result["best"]
    lines = [f"fit on Table(s) {' '.join(result['fit_on'])}: {len(result['history'])} "
             f"evaluations ({result['evaluations']['run']} run, "
             f"{result['evaluations']['from_state']} from the state file), "
             f"{len(result['seeds'])} seeds, optimiser {result['optimizer']}"
             + ("; active methods' cells as ratios to A" if result.get("ratios") else "")]
    if best is None:
        return "\n".join(lines + ["no candidate could be evaluated"])
    lines.append(f"misfit chi^2 = {best['misfit']:.4g} over {best['cells']} cells (dof "
                 f"{best['dof']}, chi^2/dof {best['misfit'] / max(best['dof'], 1):.3g}); by "
                 f"table: " + ", ".join(f"{t} {m:.4g}" for t, m in
                                        best["misfit_by_table"].items()))
    profile = result["uncertainty"].get("profile", {})
    boot = result["uncertainty"].get("bootstrap", {}).get("unknowns", {})
    lines.append(f"best parameters (profile interval: misfit within "
                 f"{profile.get('threshold', float('nan')):.3g} of the best; bootstrap over "
                 f"seeds 16-84%):")
    identified, not_identified = [], []
    for name, bounds in result["unknowns"].items():
        value = best["params"][name]
        entry = profile.get("unknowns", {}).get(name, {})
        line = f"  {name:<28} {_value(value):>10}   bounds {bounds}"
        if "interval" in entry:
            lo, hi = entry["interval"]
            line += f"   profile {_value(lo)}..{_value(hi)}"
            if entry.get("best_at_bound"):
                line += " (best at a bound)"
        elif "within" in entry:
            line += f"   within the threshold: {', '.join(entry['within'])}"
        if name in boot:
            line += f"   bootstrap {_value(boot[name]['p16'])}..{_value(boot[name]['p84'])}"
        lines.append(line)
        ok = result["uncertainty"].get("identified", {}).get(name)
        (identified if ok else not_identified).append(name)
    lines.append(f"identified by the tables (profile and bootstrap within half the bounds): "
                 f"{', '.join(identified) or 'none'}; not identified: "
                 f"{', '.join(not_identified) or 'none'}")
    lines += _posterior_lines(result["uncertainty"].get("posterior"))
    for name, other in result.get("best_by_table", {}).items():
        lines.append(f"best evaluated for Table {name} alone: {_params(other['params'])}; "
                     f"misfit " + ", ".join(f"Table {t} {m:.4g}" for t, m in
                                            other["misfit_by_table"].items()))
    for key, cv in result.get("cross_validation", {}).items():
        if cv["best"]:
            lines.append(f"cross-validation, fit on {key}: {_params(cv['best']['params'])}; "
                         f"misfit " + ", ".join(f"Table {t} {m:.4g}" for t, m in
                                                cv["best"]["misfit_by_table"].items()))
    for name, table in result["tables"].items():
        lines += ["", _table_text(name, table)]
    return "\n".join(lines)


def _posterior_lines(posterior: dict | None) -> list[str]:
    if not posterior:
        return []
    rmse, points = posterior["surrogate"]["holdout_rmse"], posterior["surrogate"]["points"]
    error = "n/a" if rmse is None else f"{rmse:.2g}"
    lines = [f"posterior (emcee on a Gaussian-process surrogate of {points} evaluations, "
             f"held-out error {error} in log chi^2; acceptance "
             f"{posterior['acceptance']:.2f}): median [16-84 %]"]
    for name, q in posterior["unknowns"].items():
        lines.append(f"  {name:<28} {_value(q['median']):>10}   "
                     f"[{_value(q['p16'])}..{_value(q['p84'])}]")
    return lines


def _table_text(name: str, table: dict) -> str:
    methods = list(table["model"])
    lines = [f"Table {name} ({table['bandwidth']:g} Hz, "
             f"{'fitted' if table['fitted'] else 'predicted'}): model | target "
             f"(log residual)",
             f"{'RMS of':<8}" + "".join(f"{m:>30}" for m in methods)]
    for signal in table["model"][methods[0]]:
        cells = ""
        for m in methods:
            model = table["model"][m][signal]
            target = table["paper"].get(m, {}).get(signal)
            residual = table["residual"].get(m, {}).get(signal)
            cell = f"{model:.4g} | {'-' if target is None else f'{target:.4g}'}"
            cell += f" ({residual:+.2f})" if residual is not None else ""
            cells += f"{cell:>30}"
        lines.append(f"{LABELS.get(signal, signal):<8}{cells}")
    return "\n".join(lines)


# The other values of a tuning's paper and best entries: (where, key, label, unit, scale).
TUNE_OTHERS = (
    ("", "J", "J", "-", 1.0),
    ("rms", "susp_defl", "z1-z2", "mm", 1e3),
    ("rms", "tyre_defl", "z2-w", "mm", 1e3),
    ("rms", "force", "u", "N", 1.0),
    ("comfort", "a_w", "a_w", "m/s^2", 1.0),
    ("comfort", "vdv", "VDV", "m/s^1.75", 1.0),
    ("comfort", "tyre_load_ratio", "tyre dyn/st", "-", 1.0),
    ("comfort", "tyre_liftoff_fraction", "lifted off", "%", 100.0),
    ("comfort", "susp_travel_used", "max |z1-z2|", "mm", 1e3),
)


def _objective(entry: dict, objective: str):
    return entry.get("J") if objective == "J" else entry.get("objective_value")


def format_tune(result: dict) -> str:
    """The paper's and the best parameters with their objective (J unless the tuning
    named another), the other values of both (what the objective does not weigh), and
    both unchanged at the robustness bandwidth."""
    paper, best = result["paper"], result["best"]
    objective = result.get("objective", "J")
    lines = [f"tune method {result['method']} for {objective} at {result['bandwidth']:g} Hz: "
             f"{len(result['history'])} evaluations ({result['evaluations']['run']} run, "
             f"{result['evaluations']['from_state']} from the state file), "
             f"{len(result['seeds'])} seeds, road RMS {result['road_rms'] * 1e3:.4f} mm"]
    start = _objective(paper, objective)
    if start is not None:
        lines.append(f"  paper: {objective} {start:.4g}   {_params(paper['params'])}")
    if best:
        value = _objective(best, objective)
        change = f" ({value / start - 1:+.1%} against the paper's)" if start else ""
        lines.append(f"  best:  {objective} {value:.4g}{change}   {_params(best['params'])}")
    if "passive" in result:
        passive = _objective(result["passive"], objective)
        lines.append(f"  passive (A): {objective} {passive:.4g}")
    if best and "rms" in best and "rms" in paper:
        lines += _tune_others(paper, best, objective)
    if best and best.get("at_bounds"):
        lines.append(f"  at a bound of the search: {', '.join(best['at_bounds'])} (the optimum "
                     f"may lie beyond: widen --params)")
    robust = result.get("robustness")
    if robust:
        lines += _tune_robustness(robust, objective)
    return "\n".join(lines)


def _tune_others(paper: dict, best: dict, objective: str) -> list[str]:
    """What the objective does not weigh (mean over the seeds), paper -> best."""
    lines = [f"  what {objective} does not weigh (mean over the seeds), paper -> best:"]
    for where, key, label, unit, scale in TUNE_OTHERS:
        if key == objective:
            continue
        before = (paper.get(where) or {}).get(key) if where else paper.get(key)
        after = (best.get(where) or {}).get(key) if where else best.get(key)
        if before is None or after is None:
            continue
        change = f" ({after / before - 1:+.0%})" if before else ""
        unit = "" if unit == "-" else f" {unit}"
        lines.append(f"    {label:11s} {before * scale:.3g} -> {after * scale:.3g}"
                     f"{unit}{change}")
    lines.append(f"    valve saturated on {paper['saturated_fraction']:.1%} -> "
                 f"{best['saturated_fraction']:.1%} of samples")
    return lines


def _tune_robustness(robust: dict, objective: str) -> list[str]:
    lines = [f"unchanged at {robust['bandwidth']:g} Hz (amplitude kept):"]
    for name in ("A", "paper", "best"):
        entry = robust[name]
        if entry.get("J") is None:
            lines.append(f"  {name}: {entry.get('error', 'no result')}")
            continue
        text = f"  {name}: J {entry['J']:.4g}"
        if "ratio_to_A" in entry:
            text += f", ratio to A {entry['ratio_to_A']:.3f}"
        if objective != "J" and entry.get("objective_value") is not None:
            text += f"; {objective} {entry['objective_value']:.4g}"
            if "objective_ratio_to_A" in entry:
                text += f", ratio to A {entry['objective_ratio_to_A']:.3f}"
        lines.append(text)
    return lines


def format_montecarlo(result: dict) -> str:
    """Nominal J and ratio (and the ISO 2631-1 a_w and its ratio), then quantiles, mean and
    worst case of each over the samples."""
    s = result["summary"]
    lines = [f"montecarlo method {result['method']}: {s['samples']} sampled rigs "
             f"({s['failed']} failed), {len(result['seeds'])} seeds each, varying "
             + ", ".join(f"{k} {v[0]:.4g}..{v[1]:.4g}" for k, v in result["vary"].items())]
    nominal = result["nominal"]
    if "error" not in nominal:
        lines.append(f"  nominal: J {nominal['J']:.4g}, ratio to passive "
                     f"{nominal['ratio_to_passive']:.3f}" + (
                         f"; a_w {nominal['a_w']:.4g} m/s^2, ratio to passive "
                         f"{nominal['a_w_ratio_to_passive']:.3f}" if "a_w" in nominal else ""))
    for key, label in (("J", "J"), ("ratio_to_passive", "J / J_passive"),
                       ("a_w", "a_w [m/s^2]"), ("a_w_ratio_to_passive", "a_w / passive")):
        if key not in s:
            continue
        d = s[key]
        q = "  ".join(f"q{float(k) * 100:g} {v:.4g}" for k, v in d["quantiles"].items())
        lines.append(f"  {label:<14} mean {d['mean']:.4g}  {q}  worst {d['worst']:.4g} at "
                     f"{_params(d['worst_params'])}")
    return "\n".join(lines)
