"""Cut a rig file from a fit's JSON: what ``--rig fitted FILE`` reads, without the history.

    python scripts/rig_file.py FIT.json RIG.json --command "onewheel fit ..."

Keeps the schema, the unknowns, the best parameters with their misfit, the tables beside
the paper's (so that the file says how well its rig fits) and the uncertainty summary;
drops the per-candidate history and the posterior's samples. Written atomically.
"""

from __future__ import annotations

import argparse
import json

from onewheel_mj.outputs import write_json

KEEP = ("schema", "version", "unknowns", "fit_on", "best", "tables", "best_by_table",
        "signals", "methods", "floor", "ratios", "seeds", "budget", "optimizer", "spec",
        "options", "evaluations", "sigma", "reference", "start", "cma_step")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("fit")
    p.add_argument("out")
    p.add_argument("--command", required=True, help="the command that made FIT.json")
    args = p.parse_args()
    data = json.load(open(args.fit))
    rig = {k: data[k] for k in KEEP if k in data}
    uncertainty = dict(data.get("uncertainty", {}))
    if "posterior" in uncertainty:
        uncertainty["posterior"] = {k: v for k, v in uncertainty["posterior"].items()
                                    if k != "samples"}
    rig["uncertainty"] = uncertainty
    rig["command"] = args.command
    write_json(args.out, rig)


if __name__ == "__main__":
    main()
