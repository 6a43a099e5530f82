"""Text tables of :func:`onewheel_mj.experiments.compare.compare`'s result (the output layer)."""

from __future__ import annotations

from onewheel_mj.experiments.compare import HOLDING_RATIO
from onewheel_mj.paper import (
    LABELS,
    TABLE2_5HZ,
    TARGET_PASSIVE_BODY_ACC,
    UNITS,
    paper_table,
    table_number,
)
from onewheel_mj.report.comfort_tables import comfort_rows


def _fmt(value, digits: int = 4) -> str:
    if value is None:
        return "-"
    return f"{value:.{digits}g}"


def _pct(value) -> str:
    return "-" if value is None else f"{100 * value:.2f}"


_RMS_KEYS = ("body_acc", "body_vel", "body_disp", "susp_defl", "tyre_defl", "force")


def format_compare(result: dict) -> str:
    """The study as text: a table per method (variants as rows), ratios, ranking, paper."""
    meta = result["meta"]
    entries = result["variants"]
    methods = meta["methods"]
    names = list(dict.fromkeys(e["name"] for e in entries))
    w = max([24, *(len(n) + 1 for n in names)])
    by = {(e["name"], e["method"]): e for e in entries}
    lines = _title_lines(meta)
    for m in methods:
        lines += ["", f"Method {m}", *_method_table(by, names, m, w)]
    lines += _against_coulomb_lines(by, names, methods, w)
    if "A" in methods and len(methods) > 1:
        lines += _ratio_lines("body_acc ratio to A (paired mean over seeds)", names, methods,
                              lambda n, m: by[(n, m)]["ratio_to_A"]["body_acc"]["mean"],
                              meta["bandwidth"], w)
    if result.get("ranking"):
        lines += ["", *_ranking_lines(result["ranking"], w)]
    if "A" in methods:
        lines += ["", *_paper_lines(by, names, meta, w)]
    if any(e["calibrated"] for e in entries):
        lines += ["", *_calibrated_lines(by, names, methods, meta, w)]
    comfort = [(n, m, by[(n, m)]["comfort"]) for m in methods for n in names
               if "comfort" in by[(n, m)]]
    if comfort:
        lines += ["", comfort_rows(comfort, "variant")]
    if result.get("limits"):
        lines += ["", format_limits(result["limits"])]
    lines += ["", f"total wall time {meta['wall_time_total']:.1f} s"]
    return "\n".join(lines)


def _title_lines(meta: dict) -> list[str]:
    """The excitation, seeds, mu and solver; what the columns' diff, stick, hold mean."""
    seeds = meta["seeds"]
    return [f"compare: {meta['bandwidth']:g} Hz band-limited excitation, road RMS "
            f"{meta['road_rms'] * 1e3:.4g} mm, {len(seeds)} seeds ({_seed_text(seeds)}), "
            f"mu {meta['mu']:g}" + (f", solver {meta['solver']}" if meta["solver"] else ""),
            f"diff = RMS of the difference from the 3-DOF ODE on the same seed, % of "
            f"its RMS; stick = |velocity| < {meta['stick_threshold'] * 1e3:g} mm/s, % of "
            f"samples (body/wheel); hold = guide friction < {HOLDING_RATIO:g} x sliding "
            f"force, %; wall = s per run"]


def _method_table(by: dict, names: list[str], method: str, w: int) -> list[str]:
    """Method ``method``'s table: a header of two lines, then one row per variant."""
    lines = [(f"{'variant':<{w}}" + "".join(f"{LABELS[k]:>10}" for k in _RMS_KEYS)
              + f"{'J':>8}{'diff z1':>9}{'diff z1' + chr(39) * 2:>10}"
              + f"{'stick':>12}{'hold':>12}{'wall':>7}{'sat':>8}"),
             (f"{'':<{w}}" + "".join(f"{UNITS[k]:>10}" for k in _RMS_KEYS)
              + f"{'-':>8}{'%':>9}{'%':>10}{'% b/w':>12}{'% b/w':>12}{'s':>7}{'%':>8}")]
    for name in names:
        e = by[(name, method)]
        diff = e["diff_vs_ode3"] or {}
        stick = e["stick_fraction"]
        hold = e["holding_fraction"]
        lines.append(
            f"{name:<{w}}" + "".join(f"{_fmt(e['rms'][k]):>10}" for k in _RMS_KEYS)
            + f"{_fmt(e['J']):>8}{_pct(diff.get('body_disp')):>9}"
            + f"{_pct(diff.get('body_acc')):>10}"
            + f"{_pct(stick['body']) + '/' + _pct(stick['wheel']):>12}"
            + f"{(_pct(hold['body']) + '/' + _pct(hold['wheel'])) if hold else '-':>12}"
            + f"{e['wall_time']:>7.2f}"
            + f"{_pct(e.get('saturated_fraction', 0.0)):>8}")
    return lines


def _against_coulomb_lines(by: dict, names: list[str], methods: list[str], w: int) -> list[str]:
    """Contact against Coulomb at the same sliding force, per variant and method (none
    when no variant has a Coulomb twin)."""
    twins = [n for n in names if by[(n, methods[0])]["diff_vs_coulomb"]]
    if not twins:
        return []
    lines = ["", "contact against Coulomb at the same sliding force, same seed (series "
                 "difference in % of Coulomb's RMS, and in % of the friction's own effect "
                 "RMS(coulomb - none))",
             f"{'variant':<{w}}{'method':>7}{'z1' + chr(39) * 2 + ' RMS':>10}{'diff z1':>9}"
             f"{'diff z1' + chr(39) * 2:>10}{'of effect':>11}{'of effect':>11}",
             f"{'':<{w}}{'':>7}{'ratio':>10}{'%':>9}{'%':>10}{'z1 %':>11}"
             f"{'z1' + chr(39) * 2 + ' %':>11}"]
    for n in twins:
        for m in methods:
            d = by[(n, m)]["diff_vs_coulomb"]
            lines.append(f"{n:<{w}}{m:>7}{d['rms_body_acc_ratio']:>10.3f}"
                         f"{_pct(d['body_disp']):>9}{_pct(d['body_acc']):>10}"
                         f"{_pct(d.get('of_effect_body_disp')):>11}"
                         f"{_pct(d.get('of_effect_body_acc')):>11}")
    return lines


def _ranking_lines(rank: dict, w: int) -> list[str]:
    """The methods' order per variant, in the fixed and the calibrated view."""
    lines = [f"ranking by {rank['by']}:"]
    for view in ("fixed", "calibrated"):
        if view not in rank:
            continue
        r = rank[view]
        lines.append(f"  {view} amplitude: frictionless {r['frictionless']}")
        for what in ("first_reorder", "first_reversal"):
            lines.append(f"    {what.replace('_', ' ')}: " + "; ".join(
                f"{mode} {_level_text(level)}" for mode, level in r[what].items()))
        for name, order in r["order"].items():
            lines.append(f"    {name:<{w}}{order}")
    return lines


def _seed_text(seeds: list[int]) -> str:
    if seeds == list(range(seeds[0], seeds[0] + len(seeds))) and len(seeds) > 2:
        return f"{seeds[0]}-{seeds[-1]}"
    return ", ".join(str(s) for s in seeds)


def _level_text(level) -> str:
    return "none up to the largest level" if level is None else f"at {level:g} N"


def _ratio_lines(title, names, methods, get, bandwidth, w: int = 24) -> list[str]:
    paper = paper_table(bandwidth)
    others = [m for m in methods if m != "A"]
    lines = ["", title, f"{'variant':<{w}}" + "".join(f"{m + '/A':>9}" for m in others)]
    for name in names:
        lines.append(f"{name:<{w}}" + "".join(f"{get(name, m):>9.3f}" for m in others))
    if paper:
        lines.append(f"{'paper, Table ' + table_number(bandwidth):<{w}}" + "".join(
            f"{paper[m]['body_acc'] / paper['A']['body_acc']:>9.3f}" if m in paper else
            f"{'-':>9}" for m in others))
    return lines


PAPER_SHAPE_KEYS = ("body_vel", "body_disp", "susp_defl", "tyre_defl")


def _paper_lines(by, names, meta, w: int = 24) -> list[str]:
    """Method A's signals against the paper's, scaled to the paper's body acceleration."""
    lines = ["Method A against the paper's Table 2, each signal scaled by "
             "0.8732 / (A's RMS z1'') (amplitude-free shape; +x% = above the paper):",
             f"{'variant':<{w}}" + "".join(f"{LABELS[k]:>10}" for k in PAPER_SHAPE_KEYS)
             + f"{'A z1' + chr(39) * 2:>10}"]
    for name in names:
        e = by[(name, "A")]
        scale = TARGET_PASSIVE_BODY_ACC / e["rms"]["body_acc"]
        cells = "".join(f"{e['rms'][k] * scale / TABLE2_5HZ['A'][k] - 1:>+10.1%}"
                        for k in PAPER_SHAPE_KEYS)
        lines.append(f"{name:<{w}}{cells}{e['rms']['body_acc']:>10.4f}")
    return lines


def _calibrated_lines(by, names, methods, meta, w: int = 24) -> list[str]:
    lines = ["calibrated view: amplitude recalibrated on A with each variant's friction "
             "(A's mean RMS z1'' = 0.8732 m/s^2)",
             f"{'variant':<{w}}{'road mm':>9}" + "".join(f"{LABELS[k]:>9}"
                                                       for k in PAPER_SHAPE_KEYS)
             + "".join(f"{m + '/A':>8}" for m in methods if m != "A")
             + "".join(f"{'J ' + m:>8}" for m in methods)]
    for name in names:
        cal_a = by[(name, "A")]["calibrated"] if "A" in methods else None
        if cal_a is None:
            continue
        vs_paper = "".join(f"{cal_a['rms'][k] / TABLE2_5HZ['A'][k] - 1:>+9.1%}"
                           for k in PAPER_SHAPE_KEYS)
        ratios = "".join(f"{by[(name, m)]['calibrated']['ratio_to_A']['body_acc']['mean']:>8.3f}"
                         for m in methods if m != "A")
        js = "".join(f"{by[(name, m)]['calibrated']['J']:>8.3f}" for m in methods)
        lines.append(f"{name:<{w}}{cal_a['road_rms'] * 1e3:>9.4f}{vs_paper}{ratios}{js}")
    return lines


# --------------------------------------------------------------------------- creep (limits)




def format_limits(rows: list[dict]) -> str:
    first = rows[0]
    last_key = list(first["deflection_fraction"])[-1]
    lines = [f"creep: steady force {first['force']:g} N (0.7 x the {first['level']:g} N "
             f"friction level) between body and wheel, no excitation; suspension deflection "
             f"as a fraction of the frictionless {first['free_deflection'] * 1e3:.3f} mm "
             f"(ideal Coulomb friction: 0)",
             f"{'mode':<9}{'solver':<38}{'0.5 s':>8}{'1 s':>8}{last_key + ' s':>8}"
             f"{'creep mm/s':>12}"]
    for r in rows:
        frac = r["deflection_fraction"]
        solver = ", ".join(f"{k}={v}" for k, v in (r["solver"] or {}).items()) or "default"
        lines.append(f"{r['mode']:<9}{solver:<38}{frac['0.5']:>8.3f}{frac['1']:>8.3f}"
                     f"{frac[last_key]:>8.3f}{r['creep_rate'] * 1e3:>12.4f}")
    return "\n".join(lines)


