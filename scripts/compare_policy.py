#!/usr/bin/env python
"""A trained policy beside Methods A-D, skyhook and LQR at 5 Hz and, unchanged, at 2.5 Hz.

Every method runs on the same seeds (the default run spec: 2 s settle, 10 s record, the
road RMS of ``runner.DEFAULT_ROAD_RMS``, not recalibrated), on the batched engine. Prints,
per bandwidth and method, the means over the seeds of J, the RMS body acceleration, the
ISO 2631-1 a_w, the RMS cylinder force, the dynamic tyre load's ratio to the static load
and the largest suspension travel, and J's ratio to passive.

With ``--json OUT`` it writes the table (means and standard deviations over the seeds),
what the policy was trained on (algorithm, budget, wall time, options) with its training
curve from the policy file, and where it was measured: the docs' learned-baseline section
renders it (docs/results/policy-baseline.json).

Usage::

    python scripts/compare_policy.py policy.zip             # 16 seeds
    python scripts/compare_policy.py policy.zip --seeds 4
    python scripts/compare_policy.py policy.zip --json docs/results/policy-baseline.json
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from onewheel_mj.controllers import method_info
from onewheel_mj.controllers.policy import load_policy
from onewheel_mj.outputs import check_output, measured_on, measurement_start, write_json
from onewheel_mj.params import ParameterError
from onewheel_mj.runner import run_batch
from onewheel_mj.spec import RunSpec

BASELINES = ("A", "B", "C", "D", "skyhook", "lqr")
COLUMNS = (("J", "J"), ("body_acc", "z1'' m/s^2"), ("a_w", "a_w m/s^2"), ("force", "u N"),
           ("tyre_load_ratio", "tyre dyn/static"), ("susp_travel_used", "travel m"))


def measures(method: str, bandwidth: float, seeds: int) -> dict[str, float]:
    """Each column's mean and standard deviation (``KEY_sd``) over the seeds."""
    specs = [RunSpec().replace(**{"controller.name": method, "seed": seed,
                                  "excitation.bandwidth": bandwidth})
             for seed in range(seeds)]
    results = run_batch(specs)
    rows = [{**r.rms, **r.comfort} for r in results]
    out = {}
    for key, _ in COLUMNS:
        values = [row[key] for row in rows]
        out[key], out[f"{key}_sd"] = float(np.mean(values)), float(np.std(values, ddof=1))
    return out


def _finite(value):
    """JSON's null for a NaN (a curve point before the first episode ended)."""
    return None if isinstance(value, float) and not math.isfinite(value) else value


def training(path: str) -> dict:
    """What the policy file says it was trained on, and its training curve."""
    policy = load_policy(path)
    trained = dict(policy.trained_on)
    curve = [{k: _finite(v) for k, v in point.items()} for point in trained.pop("curve", [])]
    trained.pop("rig", None), trained.pop("model", None)  # the spec's defaults: in the file
    return {"file": path, "action_scale": policy.action_scale,
            "action_history": policy.action_history, "trained_on": trained, "curve": curve}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policy", help="the policy file (onewheel train --out)")
    parser.add_argument("--seeds", type=int, default=16)
    parser.add_argument("--json", metavar="OUT", help="write the comparison here")
    args = parser.parse_args(argv)
    method = f"policy:{args.policy}"
    try:
        if args.seeds < 2:
            raise ParameterError(f"--seeds must be >= 2 (a standard deviation), got "
                                 f"{args.seeds}")
        method_info(method)
        if args.json:
            check_output(args.json, "--json")
    except ParameterError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    measuring = measurement_start()
    study = {}
    for bandwidth in (5.0, 2.5):
        print(f"\n{bandwidth:g} Hz, {args.seeds} seeds (means)")
        print(f"{'method':<10}" + "".join(f"{title:>16}" for _, title in COLUMNS)
              + f"{'J / J_A':>10}")
        rows = {}
        for name in (*BASELINES, method):
            values = measures(name, bandwidth, args.seeds)
            label = "policy" if name == method else name
            values["J_ratio"] = values["J"] / rows["A"]["J"] if rows else 1.0
            rows[label] = values
            print(f"{label:<10}" + "".join(f"{values[k]:>16.4g}" for k, _ in COLUMNS)
                  + f"{values['J_ratio']:>10.3f}")
        study[f"{bandwidth:g}"] = rows
    if args.json:
        write_json(args.json, {"measured_on": measured_on(measuring), "seeds": args.seeds,
                               "columns": dict(COLUMNS), "policy": training(args.policy),
                               "bandwidths": study})
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
