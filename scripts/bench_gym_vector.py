#!/usr/bin/env python
"""Environment steps per second: one Gymnasium environment against the vector environment.

Cases, measured in one process and interleaved (every repeat runs each case once, the order
rotated), the median reported, so that a shared, noisy machine shifts all cases alike:

* ``single``: one ``gymnasium.make("onewheel/Random5Hz-v0")``, stepped with random actions
  (reset when an episode ends), as one training process steps one environment;
* ``vector N``: ``gymnasium.make_vec(..., num_envs=N, vectorization_mode=
  "vector_entry_point")`` (:class:`onewheel_mj.tasks.gym_vector.OneWheelVectorEnv`, one
  ``mujoco.batch`` rollout per step), autoreset on, N environment steps per call.

Each case takes ``--steps`` environment steps per repeat (the vector case ``steps / N``
calls). Prints env steps/s per case and the ratio vector / single.

Usage::

    python scripts/bench_gym_vector.py                 # ~1 min on 2 cores
    python scripts/bench_gym_vector.py --num-envs 16 64 --repeats 7
    python scripts/bench_gym_vector.py --num-envs 1 64 --json docs/results/bench-gym-vector.json
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import gymnasium
import numpy as np

import onewheel_mj  # noqa: F401 (registers the ids)
from onewheel_mj.outputs import measurement_start

ENV_ID = "onewheel/Random5Hz-v0"


def single_case(steps: int):
    """A function taking ``steps`` steps of one environment."""
    env = gymnasium.make(ENV_ID)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, 1)).astype(np.float32)

    def go() -> None:
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()

    return go, env


def vector_case(steps: int, n: int):
    """A function taking ``steps`` environment steps (``steps // n`` calls) of n envs."""
    env = gymnasium.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    calls = max(1, steps // n)
    actions = np.random.default_rng(0).uniform(-1, 1, (calls, n, 1)).astype(np.float32)

    def go() -> None:
        for action in actions:
            env.step(action)

    return go, env, calls * n


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, nargs="+", default=[1, 64])
    parser.add_argument("--steps", type=int, default=6400, help="env steps per case, repeat")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", metavar="PATH", help="also write the rates as JSON")
    args = parser.parse_args(argv)
    measuring = measurement_start()
    if args.steps < 1 or args.repeats < 1 or min(args.num_envs) < 1:
        print("error: --steps, --repeats and --num-envs must be >= 1", file=sys.stderr)
        return 2
    go, single = single_case(args.steps)
    cases = {"single": (go, args.steps)}
    envs = [single]
    for n in args.num_envs:
        go, env, count = vector_case(args.steps, n)
        cases[f"vector {n}"] = (go, count)
        envs.append(env)
    times: dict[str, list[float]] = {name: [] for name in cases}
    names = list(cases)
    for r in range(args.repeats):
        for name in names[r % len(names):] + names[:r % len(names)]:
            start = time.perf_counter()
            cases[name][0]()
            times[name].append(time.perf_counter() - start)
    rates = {name: cases[name][1] / statistics.median(values) for name, values in times.items()}
    print(f"env steps/s, median of {args.repeats} interleaved repeats of {args.steps} steps")
    for name, rate in rates.items():
        ratio = rate / rates["single"]
        print(f"  {name:<10} {rate:10.0f}   x{ratio:.2f} of single")
    for env in envs:
        env.close()
    if args.json:
        from onewheel_mj.outputs import measured_on, write_json

        write_json(args.json, {
            "measured_on": measured_on(measuring), "steps": args.steps, "repeats": args.repeats,
            "env_steps_per_s": rates,
            "ratio_to_single": {name: rate / rates["single"] for name, rate in rates.items()}})
    return 0


if __name__ == "__main__":
    sys.exit(main())
