#!/usr/bin/env python
"""A trained policy beside Methods A-D, skyhook and LQR at 5 Hz and, unchanged, at 2.5 Hz.

Every method runs on the same seeds (the default run spec: 2 s settle, 10 s record, the
road RMS of ``runner.DEFAULT_ROAD_RMS``, not recalibrated), on the batched engine. Prints,
per bandwidth and method, the means over the seeds of J, the RMS body acceleration, the
ISO 2631-1 a_w, the RMS cylinder force, the dynamic tyre load's ratio to the static load
and the largest suspension travel, and J's ratio to passive.

Usage::

    python scripts/compare_policy.py policy.zip             # 16 seeds
    python scripts/compare_policy.py policy.zip --seeds 4
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from onewheel_mj.controllers import method_info
from onewheel_mj.params import ParameterError
from onewheel_mj.runner import run_batch
from onewheel_mj.spec import RunSpec

BASELINES = ("A", "B", "C", "D", "skyhook", "lqr")
COLUMNS = (("J", "J"), ("body_acc", "z1'' m/s^2"), ("a_w", "a_w m/s^2"), ("force", "u N"),
           ("tyre_load_ratio", "tyre dyn/static"), ("susp_travel_used", "travel m"))


def measures(method: str, bandwidth: float, seeds: int) -> dict[str, float]:
    specs = [RunSpec().replace(**{"controller.name": method, "seed": seed,
                                  "excitation.bandwidth": bandwidth})
             for seed in range(seeds)]
    results = run_batch(specs)
    rows = [{**r.rms, **r.comfort} for r in results]
    return {key: float(np.mean([row[key] for row in rows])) for key, _ in COLUMNS}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policy", help="the policy file (onewheel train --out)")
    parser.add_argument("--seeds", type=int, default=16)
    args = parser.parse_args(argv)
    method = f"policy:{args.policy}"
    try:
        method_info(method)
    except ParameterError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for bandwidth in (5.0, 2.5):
        print(f"\n{bandwidth:g} Hz, {args.seeds} seeds (means)")
        print(f"{'method':<10}" + "".join(f"{title:>16}" for _, title in COLUMNS)
              + f"{'J / J_A':>10}")
        passive = None
        for name in (*BASELINES, method):
            values = measures(name, bandwidth, args.seeds)
            passive = values["J"] if passive is None else passive
            label = "policy" if name == method else name
            print(f"{label:<10}" + "".join(f"{values[k]:>16.4g}" for k, _ in COLUMNS)
                  + f"{values['J'] / passive:>10.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
