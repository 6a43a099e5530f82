"""Which cells of the target tables no evaluated candidate reaches (issue 19's finding).

    python scripts/fit_finding.py FIT.state [--screen SENSITIVITY.json] [--markdown]
                                  [--sigma fixed|median|candidate]
                                  [--rig-out RIG.json --command C]

Reads a fit's state file (every evaluated candidate's per-seed cells) and prints, per
cell of the paper's Tables 2 and 3 (absolute cells; B/A, C/A, D/A of z1'' on the same
seeds; and each method's z1', z1, z1-z2 over its own z1'', which no amplitude moves):
the paper's value, the best candidate's (lowest chi^2 over both tables), and the range
the evaluated candidates reach (lowest and highest mean over seeds). A cell whose
paper value lies outside that range is *not reached* by any candidate evaluated. With
--screen, the two unknowns of largest Morris mu* on that cell (and their signed mu: the
direction of the move over the bounds) from ``onewheel sensitivity --json``.

``--sigma`` chooses the cells' sigmas of the ranking. ``fixed`` (the default) is the fit's
own since ``fit --sigma fixed``: its pilot's, which such a state holds (``--sigma-pilot``:
the pilot's size; 1 for the round-three fit, made when the pilot was the reference alone).
``median`` is the same for every candidate too, sqrt(floor^2 + s^2) with s the median over
the candidates of the cell's relative standard error: for a state made before ``--sigma``
(or with ``--sigma candidate``), whose own chi^2 (``candidate``) weighs each candidate's
cells by its own seed spread, so that a candidate that hunts on one seed of eight (a limit
cycle: a large mean and a larger spread) is forgiven its residuals.

``--rig-out`` writes the best candidate of that ranking as a rig file that ``--rig fitted``
reads (the fit's spec, the candidate's parameters and chi^2, the tables' bandwidths), with
``--command`` the command that made the state.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from onewheel_mj.errors import ParameterError
from onewheel_mj.experiments.fit import objective
from onewheel_mj.experiments.fit.ranges import unknowns_from_bounds
from onewheel_mj.experiments.fit.targets import paper_targets
from onewheel_mj.spec import RunSpec

SIGNALS = ("body_acc", "body_vel", "body_disp", "susp_defl", "force")


def cell_values(record: dict, table: str, method: str, signal: str, ratio) -> float:
    """The mean over seeds of a cell, of its ratio to A's (``ratio`` True), or of its
    ratio to the same method's ``ratio`` signal (a string)."""
    cells = record["cells"][table]
    values = np.asarray(cells[method][signal], dtype=float)
    if ratio is True:
        values = values / np.asarray(cells["A"][signal], dtype=float)
    elif ratio:
        values = values / np.asarray(cells[method][ratio], dtype=float)
    return float(values.mean())


def target_of(targets, table: str, method: str, signal: str, ratio) -> float:
    cells = targets[table].cells
    if ratio is True:
        return cells[method][signal] / cells["A"][signal]
    return cells[method][signal] / (cells[method][ratio] if ratio else 1.0)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("state")
    p.add_argument("--screen")
    p.add_argument("--markdown", action="store_true")
    p.add_argument("--sigma", choices=("fixed", "median", "candidate"), default="fixed",
                   help="cell sigmas: the fit's pilot's (default), the median over the "
                        "candidates, or each candidate's own seed spread")
    p.add_argument("--sigma-pilot", type=int, default=objective.DEFAULT_PILOT, metavar="K",
                   help="with --sigma fixed: the fit's --sigma-pilot (1 for a fit made "
                        "before it existed, whose pilot was the reference alone)")
    p.add_argument("--rig-out", metavar="RIG.json")
    p.add_argument("--command", default="", help="with --rig-out: what made the state")
    args = p.parse_args()
    state = json.load(open(args.state))
    history = [r for r in state["history"] if "cells" in r]
    targets = paper_targets()
    chosen = objective.cells(targets, list(targets), SIGNALS)
    sigmas = None
    if args.sigma == "median":
        sigmas = objective.median_sigmas(history, chosen)
    elif args.sigma == "fixed":
        unknowns = unknowns_from_bounds(state["config"]["unknowns"],
                                        RunSpec.from_dict(state["config"]["spec"]))
        try:
            sigmas = objective.saved_pilot_sigmas(history, unknowns, targets, chosen,
                                                  args.sigma_pilot,
                                                  state["config"].get("rng_seed", 0), args.state)
        except ParameterError as exc:
            raise SystemExit(f"{exc}: use --sigma median or --sigma-pilot") from None
    scored = [(objective.misfit(r, targets, chosen, sigmas=sigmas), r) for r in history]
    chi2, best = min(scored, key=lambda pair: pair[0])
    unknowns = unknowns_from_bounds(state["config"]["unknowns"],
                                    RunSpec.from_dict(state["config"]["spec"]))
    dof = objective.dof(len(chosen), unknowns)
    screen = json.load(open(args.screen))["morris"]["indices"] if args.screen else {}
    print(f"{len(history)} candidates; best chi^2 ({args.sigma} sigmas) {chi2:.1f} over "
          f"{len(chosen)} cells "
          f"(chi^2/dof {chi2 / max(dof, 1):.2f}) at {best['params']}")
    rows = [(t, m, s, False) for t, m, s in chosen]
    rows += [(t, m, "body_acc", True) for t in targets for m in ("B", "C", "D")]
    rows += [(t, m, s, "body_acc") for t in targets for m in targets[t].cells
             for s in ("body_vel", "body_disp", "susp_defl")]
    if args.markdown:
        print("| table | cell | paper | best | reached (min-max) | reached? | moved most by "
              "(Morris mu*, mu) |\n|---|---|---|---|---|---|---|")
    for t, m, s, ratio in rows:
        paper = target_of(targets, t, m, s, ratio)
        values = [cell_values(r, t, m, s, ratio) for r in history]
        low, high = min(values), max(values)
        name = {True: f"{m}/A {s}", False: f"{m} {s}"}.get(ratio, f"{m} {s}/{ratio}")
        key = {True: f"{t} {m}/A {s}", False: f"{t} {m} {s}"}.get(ratio, "")
        movers = ""
        if screen.get(key):
            top = sorted(screen[key].items(), key=lambda kv: -kv[1]["mu_star"])[:2]
            movers = ", ".join(f"{n} {v['mu_star']:.2f} ({v['mu']:+.2f})" for n, v in top)
        ok = low <= paper <= high
        cells = [t, name, f"{paper:.4g}", f"{cell_values(best, t, m, s, ratio):.4g}",
                 f"{low:.4g}-{high:.4g}", "yes" if ok else "NO", movers]
        print(("| " + " | ".join(cells) + " |") if args.markdown else "  ".join(cells))
    if not math.isfinite(chi2):
        raise SystemExit("no finite candidate")
    if args.rig_out:
        write_rig(args.rig_out, state, best, chi2, args.sigma, len(chosen), args.command)


def write_rig(path: str, state: dict, best: dict, chi2: float, sigma: str, n_cells: int,
              command: str) -> None:
    """The best candidate as a rig file (what ``--rig fitted`` reads), written atomically."""
    from onewheel_mj.outputs import write_json

    config = state["config"]
    write_json(path, {
        "schema": "onewheel-mj/fit", "version": 1, "spec": config["spec"],
        "unknowns": config["unknowns"], "seeds": config["seeds"], "fit_on": config["tables"],
        "best": {"params": best["params"], "misfit": chi2, "sigma": sigma, "cells": n_cells,
                 "cell_means": {t: {m: {k: float(np.mean(v)) for k, v in c.items()}
                                    for m, c in ms.items()}
                                for t, ms in best["cells"].items()}},
        "tables": {name: {"bandwidth": t["bandwidth"]}
                   for name, t in config["targets"]["tables"].items()},
        "evaluations": len(state["history"]), "command": command,
        "chosen_by": f"scripts/fit_finding.py --sigma {sigma}"})


if __name__ == "__main__":
    main()
