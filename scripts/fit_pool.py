"""Which cells no declared model reaches together: the residuals of the best candidates of
several fits, pooled (issue 19's finding).

    python scripts/fit_pool.py STATE [STATE ...] [--top N] [--screen SENSITIVITY.json]
                               [--json OUT.json] [--markdown]

Reads the state files of fits over the same unknowns and targets (gzipped or not), pools
their evaluations (a candidate evaluated by two fits counts once), and weighs every cell
with the same sigma: sqrt(floor^2 + s^2), s the median over the pooled candidates of the
cell's relative standard error over the seeds (``fit_finding.py --sigma median``). It ranks
the pooled candidates by chi^2 over both tables' cells and prints, per cell, the residual
(log model - log paper over sigma) of the best candidate and its range over the ``--top``
best: a cell whose residual keeps one sign and at least 2 sigmas over all of them is
*missed by every good candidate*, even where some other candidate reaches it
(``fit_finding.py`` gives the reach of each cell alone). With ``--screen``, the unknowns of
largest Sobol total index on that cell (and of largest Morris mu* when the screen has no
Sobol part), from ``onewheel sensitivity --json``.

The chi^2 of a cell is its share of the best's misfit; "persistent" means the good
candidates trade that cell against others, not that the search did not try.

Then the ratios between the active methods on the same seeds (C/B: what the compensator
adds; D/C: what the observer adds), per signal: the paper's, and the 5-95 % range over
all pooled candidates and over the best ``--top``, with the share of all candidates at
or beyond the paper's value. A ratio the paper has outside both ranges is a difference
between methods that the declared model does not make.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from onewheel_mj.experiments.fit import objective
from onewheel_mj.experiments.fit.ranges import unknowns_from_bounds
from onewheel_mj.experiments.fit.search import _key
from onewheel_mj.experiments.fit.targets import paper_targets
from onewheel_mj.jsonio import read_json
from onewheel_mj.spec import RunSpec

SIGNALS = ("body_acc", "body_vel", "body_disp", "susp_defl", "force")
PAIRS = (("C", "B"), ("D", "B"), ("D", "C"))
PERSISTENT = 2.0  # sigmas


LABELS = {"body_acc": "z1''", "body_vel": "z1'", "body_disp": "z1", "susp_defl": "z1 - z2",
          "force": "u"}


def markdown_cells(data: dict) -> str:
    """The pooled cells as a markdown table (this script's ``--json``): the paper's value,
    the best's, its residual and the range of the residual over the best ``top``."""
    lines = [f"| table | cell | paper | best | residual of the best [sigma] | over the best "
             f"{data['top']} [sigma] | share of the best's chi^2 |",
             "|---|---|---|---|---|---|---|"]
    for row in data["cells"]:
        mark = " **missed by all**" if row["persistent"] else ""
        lines.append(f"| {row['table']} | {row['method']} {LABELS[row['signal']]} | "
                     f"{row['paper']:.4g} | {row['best']:.4g} | {row['z_best']:+.1f}{mark} | "
                     f"{row['z_min']:+.1f} to {row['z_max']:+.1f} | "
                     f"{100 * row['chi2_share']:.0f} % |")
    return "\n".join(lines)


def markdown_ratios(data: dict) -> str:
    """The ratios between methods as a markdown table (this script's ``--json``)."""
    lines = [f"| table | ratio | paper | 5-95 % of all {data['pooled']:,} | 5-95 % of the best "
             f"{data['top']} | share of all at or beyond the paper's |",
             "|---|---|---|---|---|---|"]
    for row in data["method_ratios"]:
        lines.append(f"| {row['table']} | {row['pair']} {LABELS[row['signal']]} | "
                     f"{row['paper']:.3f} | {row['all'][0]:.3f}-{row['all'][1]:.3f} | "
                     f"{row['top'][0]:.3f}-{row['top'][1]:.3f} | {100 * row['beyond']:.1f} % |")
    return "\n".join(lines)


def pooled(paths: list[str]) -> tuple[list[dict], list[int], dict]:
    """The finished evaluations of the states, each candidate once; each state's count; and
    the unknowns the states declare, by name."""
    seen, out, counts, unknowns = set(), [], [], {}
    for path in paths:
        state = read_json(path)
        config = state["config"]
        unknowns.update((u.name, u) for u in unknowns_from_bounds(
            config["unknowns"], RunSpec.from_dict(config["spec"])))
        n = 0
        for record in state["history"]:
            if "cells" not in record:
                continue
            n += 1
            key = _key(record["params"])
            if key not in seen:
                seen.add(key)
                out.append(record)
        counts.append(n)
    return out, counts, unknowns


def largest_st(indices: dict, n: int) -> list[tuple[str, dict]]:
    """One output's ``n`` unknowns of largest total Sobol index, largest first, as
    ``(unknown, {"ST": ..., "ST_conf": ...})`` (a screen's ``sobol.indices`` entry)."""
    return sorted(indices.items(), key=lambda kv: -kv[1]["ST"])[:n]


def movers(screen: dict | None, table: str, method: str, signal: str, n: int = 3) -> str:
    """The unknowns that move a cell most: Sobol ST with its half-width, else Morris mu*."""
    if not screen:
        return ""
    key = f"{table} {method} {signal}"
    sobol = (screen.get("sobol") or {}).get("indices", {}).get(key)
    if sobol:
        return ", ".join(f"{k} {v['ST']:.2f}+-{v['ST_conf']:.2f}" for k, v in
                         largest_st(sobol, n))
    morris = screen.get("morris", {}).get("indices", {}).get(key)
    if morris:
        top = sorted(morris.items(), key=lambda kv: -kv[1]["mu_star"])[:n]
        return ", ".join(f"{k} mu* {v['mu_star']:.2f}" for k, v in top)
    return ""


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("states", nargs="+")
    p.add_argument("--top", type=int, default=20)
    p.add_argument("--screen")
    p.add_argument("--json", metavar="OUT.json")
    p.add_argument("--markdown", action="store_true")
    p.add_argument("--rank", nargs="+", default=[], metavar="RIG.json",
                   help="also give the pooled chi^2 and rank of these rig files' best "
                        "parameters (each must be among the pooled evaluations)")
    args = p.parse_args()
    if args.top < 1:
        raise SystemExit(f"--top must be >= 1, got {args.top}")
    history, counts, unknowns = pooled(args.states)
    targets = paper_targets()
    chosen = objective.cells(targets, list(targets), SIGNALS)
    sigmas = objective.median_sigmas(history, chosen)
    scored = sorted(((objective.misfit(r, targets, chosen, sigmas=sigmas), i)
                     for i, r in enumerate(history)), key=lambda pair: pair[0])
    top = [history[i] for chi2, i in scored[:args.top] if math.isfinite(chi2)]
    best_chi2 = scored[0][0]
    dof = objective.dof(len(chosen), [unknowns[name] for name in top[0]["params"]])
    screen = read_json(args.screen) if args.screen else None
    res = [objective.residuals(r, targets, chosen, sigmas=sigmas) for r in top]
    print(f"{len(history)} pooled candidates ({' + '.join(map(str, counts))} in the states); "
          f"best chi^2 {best_chi2:.1f} over {len(chosen)} cells, chi^2/dof "
          f"{best_chi2 / max(dof, 1):.2f}; the {len(top)} best up to chi^2 "
          f"{scored[len(top) - 1][0]:.1f}")
    rows = []
    for cell in chosen:
        z = [r[cell][0] / r[cell][1] for r in res]
        persistent = min(z) >= PERSISTENT or max(z) <= -PERSISTENT
        values, paper = objective.cell_values(top[0], targets, cell)
        rows.append({"table": cell[0], "method": cell[1], "signal": cell[2],
                     "paper": paper, "best": float(np.mean(values)),
                     "sigma": sigmas[cell], "z_best": z[0], "z_min": min(z), "z_max": max(z),
                     "chi2_share": z[0] ** 2 / best_chi2, "persistent": persistent,
                     "movers": movers(screen, *cell)})
    data = {"states": args.states, "evaluations": counts, "pooled": len(history),
            "top": len(top), "best": {"params": top[0]["params"], "chi2": best_chi2,
                                      "dof": dof},
            "top_chi2": [float(c) for c, _ in scored[:len(top)]],
            "cells": rows, "persistent_at": PERSISTENT,
            "method_ratios": method_ratios(history, top, targets)}
    ranks = {_key(history[i]["params"]): (n, float(chi2))
             for n, (chi2, i) in enumerate(scored, start=1)}
    data["ranked"] = {}
    for path in args.rank:
        params = read_json(path)["best"]["params"]
        if _key(params) not in ranks:
            raise SystemExit(f"--rank {path}: its best is not among the pooled evaluations")
        rank, chi2 = ranks[_key(params)]
        data["ranked"][path] = {"chi2": chi2, "rank": rank}
        print(f"{path}: chi^2 {chi2:.1f}, rank {rank} of {len(history)}")
    # the same rows by name ("2 B body_disp", "2 C/B body_disp"), for the docs' placeholders
    data["by_name"] = {
        "cells": {f"{r['table']} {r['method']} {r['signal']}": r for r in rows},
        "ratios": {f"{r['table']} {r['pair']} {r['signal']}": r for r in data["method_ratios"]}}
    if args.markdown:
        print(markdown_cells(data) + "\n\n" + markdown_ratios(data))
    else:
        for row in rows:
            mark = " **missed**" if row["persistent"] else ""
            print("  ".join([row["table"], f"{row['method']} {row['signal']}",
                             f"{row['paper']:.4g}", f"{row['best']:.4g}",
                             f"{row['z_best']:+.1f}{mark}",
                             f"{row['z_min']:+.1f}..{row['z_max']:+.1f}",
                             f"{100 * row['chi2_share']:.0f} %", row["movers"]]))
        print("\nratios between methods on the same seeds: paper; 5-95 % over all "
              f"candidates; over the best {len(top)}; share of all at or beyond the paper's")
        for row in data["method_ratios"]:
            print(f"  {row['table']} {row['pair']} {row['signal']}: {row['paper']:.3f}; "
                  f"{row['all'][0]:.3f}-{row['all'][1]:.3f}; {row['top'][0]:.3f}-"
                  f"{row['top'][1]:.3f}; {100 * row['beyond']:.1f} %")
    if args.json:
        from onewheel_mj.outputs import write_json

        write_json(args.json, data)


def method_ratios(history: list[dict], top: list[dict], targets) -> list[dict]:
    """Per table, pair of methods (:data:`PAIRS`) and signal: the paper's ratio, the 5-95 %
    range of the mean over seeds of the per-seed ratio over ``history`` and over ``top``,
    and the share of ``history`` at or beyond the paper's value (on its side of 1)."""
    def ratios(records, table, num, den, signal):
        out = []
        for r in records:
            a = np.asarray(r["cells"][table][num][signal], dtype=float)
            b = np.asarray(r["cells"][table][den][signal], dtype=float)
            if np.all(b > 0):
                out.append(float(np.mean(a / b)))
        return np.asarray(out)

    rows = []
    for table, target in targets.items():
        for num, den in PAIRS:
            if num not in target.cells or den not in target.cells:
                continue
            for signal in SIGNALS:
                if not (target.cells[num].get(signal) and target.cells[den].get(signal)):
                    continue
                paper = target.cells[num][signal] / target.cells[den][signal]
                every, best = (ratios(history, table, num, den, signal),
                               ratios(top, table, num, den, signal))
                beyond = np.mean(every >= paper) if paper >= 1 else np.mean(every <= paper)
                rows.append({"table": table, "pair": f"{num}/{den}", "signal": signal,
                             "paper": paper,
                             "all": [float(np.percentile(every, 5)),
                                     float(np.percentile(every, 95))],
                             "top": [float(np.percentile(best, 5)),
                                     float(np.percentile(best, 95))],
                             "beyond": float(beyond)})
    return rows


if __name__ == "__main__":
    main()
