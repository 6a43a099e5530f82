#!/usr/bin/env python
"""What a fit's screening physics step does to its misfit (issue 19: "a coarser physics step
may serve for screening if its effect on the misfit is measured and stated").

    python scripts/fit_step_effect.py FIT.state [--best 8] [--spread 8] [--timestep 0.0005]
                                      [--sigma fixed|candidate]

Reads a fit's state file (its spec, unknowns, seeds and every evaluated candidate's per-seed
cells, computed at the fit's step), re-runs the ``--best`` lowest-chi^2 candidates and
``--spread`` others spread over the misfit's range at ``--timestep`` (default 0.5 ms, which
divides every dead time on a 2.5 ms or 1 ms grid), on the same seeds, and prints for each
candidate chi^2 at both steps, their difference and the largest change of a cell in units of
its sigma, then the Spearman rank correlation of chi^2 over the re-run candidates. Writes a
JSON with ``--json``. chi^2 is the fit's: ``--sigma fixed`` (the default) weighs the cells
with the pilot's sigmas, which the state holds (a fit made with ``fit --sigma
fixed``; ``--sigma-pilot`` its pilot's size, 1 for a fit made before the option, whose pilot
was the reference alone); ``--sigma candidate`` with each candidate's own, as fits before
``--sigma`` did.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr

from onewheel_mj.errors import ParameterError
from onewheel_mj.experiments.fit import objective
from onewheel_mj.experiments.fit.ranges import unknowns_from_bounds
from onewheel_mj.experiments.fit.targets import load_targets
from onewheel_mj.spec import RunSpec

SIGNALS = ("body_acc", "body_vel", "body_disp", "susp_defl", "force")


def _pick(scored: list, best: int, spread: int) -> list:
    finite = sorted((s for s in scored if math.isfinite(s[0])), key=lambda s: s[0])
    chosen = finite[:best]
    rest = finite[best:]
    if spread and rest:
        idx = np.unique(np.linspace(0, len(rest) - 1, spread).round().astype(int))
        chosen += [rest[i] for i in idx]
    return chosen


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("state")
    p.add_argument("--best", type=int, default=8)
    p.add_argument("--spread", type=int, default=8)
    p.add_argument("--timestep", type=float, default=5e-4)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--json", metavar="PATH")
    p.add_argument("--sigma", choices=("fixed", "candidate"), default="fixed")
    p.add_argument("--sigma-pilot", type=int, default=objective.DEFAULT_PILOT, metavar="K",
                   help="the fit's --sigma-pilot (1 for fits made before it existed)")
    args = p.parse_args()
    state = json.load(open(args.state))
    config = state["config"]
    base = RunSpec.from_dict(config["spec"])
    with tempfile.TemporaryDirectory() as tmp:  # the state keeps the targets as a file would
        path = Path(tmp) / "targets.json"
        path.write_text(json.dumps(config["targets"]))
        targets = load_targets(path)
    unknowns = unknowns_from_bounds(config["unknowns"], base)
    seeds = list(config["seeds"])
    chosen = objective.cells(targets, list(config["tables"]), SIGNALS)
    history = [r for r in state["history"] if "cells" in r]
    sigmas = None
    if args.sigma == "fixed":
        try:
            sigmas = objective.saved_pilot_sigmas(history, unknowns, targets, chosen,
                                                  args.sigma_pilot, config.get("rng_seed", 0),
                                                  args.state)
        except ParameterError as exc:
            raise SystemExit(f"{exc}: use --sigma candidate or --sigma-pilot") from None
    scored = [(objective.misfit(r, targets, chosen, sigmas=sigmas), r) for r in history]
    picked = _pick(scored, args.best, args.spread)
    screen_step = base.physics_step  # the state's step ("auto" resolved)
    fine = replace(base, model=replace(base.model, timestep=args.timestep))
    records = objective.run_candidates(fine, targets, unknowns, seeds,
                                       [r["params"] for _, r in picked], None, None, args.jobs)
    rows = []
    for (chi2_coarse, coarse), rec in zip(picked, records, strict=True):
        chi2_fine = objective.misfit(rec, targets, chosen, sigmas=sigmas)
        worst = 0.0
        if "error" not in rec:
            rc = objective.residuals(coarse, targets, chosen, sigmas=sigmas)
            rf = objective.residuals(rec, targets, chosen, sigmas=sigmas)
            worst = max(abs(rc[k][0] - rf[k][0]) / rf[k][1] for k in rf)
        rows.append({"params": coarse["params"], "chi2_screen": chi2_coarse,
                     "chi2_fine": chi2_fine, "largest_cell_shift_sigma": worst})
        print(f"chi2 {chi2_coarse:10.1f} at {screen_step * 1e3:g} ms, "
              f"{chi2_fine:10.1f} at {args.timestep * 1e3:g} ms "
              f"(diff {chi2_fine - chi2_coarse:+8.1f}); largest cell shift {worst:.2f} sigma",
              flush=True)
    ok = [r for r in rows if math.isfinite(r["chi2_fine"])]
    rho = float(spearmanr([r["chi2_screen"] for r in ok], [r["chi2_fine"] for r in ok])[0])
    print(f"Spearman rank correlation of chi^2 over {len(ok)} candidates: {rho:.3f}")
    if args.json:
        from onewheel_mj.jsonio import atomic_file

        with atomic_file(args.json) as tmp:
            tmp.write_text(json.dumps({"state": args.state,
                                       "screen_timestep": screen_step,
                                       "fine_timestep": args.timestep, "sigma": args.sigma,
                                       "rows": rows,
                                       "spearman": rho}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
