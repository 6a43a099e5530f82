#!/usr/bin/env python
"""Cost of the ideal ODE against the MuJoCo rig, and of the default ``onewheel compare``.

Two parts, each a set of ratios measured in this one run (a shared, noisy machine shifts
all cases alike; the ratios are what to read, not the seconds):

* ``runs``: one 12 s closed-loop run (the default 2 s settle + 10 s record) of Methods A
  and D on the MuJoCo rig, the 3-DOF ODE and the 2-DOF ODE, the ODEs both compiled (the
  default) and through the scipy reference stepper (``impl="scipy"``, the path before the
  compiled one). Every repeat runs each case once, in a rotated order; medians reported,
  ratios to the MuJoCo run of the same method.
* ``compare``: the default ``onewheel compare`` (A-D, every variant, ``--jobs`` workers),
  each repeat in a fresh process with the ODE implementation set, alternating the two;
  medians of wall time and their ratio. With ``--baseline REF`` a third arm runs the
  compare of the code at git commit REF (a temporary ``git worktree`` of this checkout,
  imported through PYTHONPATH in this environment), in turn with the others: issue 20's
  "2.5x faster than today's" against the code of the day it was filed (``4dde7a3^``, the
  commit before the compiled ODE), not against today's code with scipy's stepper, which
  has every other speed-up since. Each arm's CPU seconds (the process and its workers)
  are reported beside the wall time: they hardly depend on the machine's load.

Usage::

    python scripts/bench_ode.py                  # runs x5, compare x1 (several minutes)
    python scripts/bench_ode.py --repeats 3 --compare-repeats 0
    python scripts/bench_ode.py --repeats 1 --compare-repeats 3 --baseline '4dde7a3^'
    python scripts/bench_ode.py --repeats 3 --json docs/results/bench-ode.json
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import onewheel_mj
from onewheel_mj.backends import ode
from onewheel_mj.outputs import measurement_start

CASES = (  # (label, backend, ODE implementation or None)
    ("mujoco", "mujoco", None),
    ("ode compiled", "ode", "compiled"),
    ("ode scipy", "ode", "scipy"),
    ("ode2 compiled", "ode2", "compiled"),
    ("ode2 scipy", "ode2", "scipy"),
)
METHODS = ("A", "D")
COMPARE_CHILD = (
    "import sys\n"
    "import onewheel_mj.backends.ode as ode\n"
    "ode.DEFAULT_IMPL = sys.argv[1]\n"
    "from onewheel_mj.cli import main\n"
    "sys.exit(main(sys.argv[2:]))\n"
)


def time_run(method: str, backend: str, impl: str | None) -> float:
    """Wall seconds of one default-length run (the ODE implementation set for it)."""
    if impl is not None:
        ode.DEFAULT_IMPL = impl
    start = time.perf_counter()
    result = onewheel_mj.run(method=method, backend=backend)
    elapsed = time.perf_counter() - start
    ode.DEFAULT_IMPL = "compiled"
    if result.diverged is not None:
        raise SystemExit(f"{method} on {backend} diverged: {result.diverged}")
    return elapsed


def bench_runs(repeats: int) -> dict:
    """Medians of interleaved, rotated repeats; ratios to MuJoCo per method."""
    cases = [(m, *case) for m in METHODS for case in CASES]
    for method, _, backend, impl in cases:  # warm-up: compile / load caches, not timed
        time_run(method, backend, impl)
    times: dict[tuple[str, str], list[float]] = {(m, label): [] for m, label, _, _ in cases}
    for r in range(repeats):
        order = cases[r % len(cases):] + cases[: r % len(cases)]
        for method, label, backend, impl in order:
            times[method, label].append(time_run(method, backend, impl))
    out = {}
    for method in METHODS:
        base = statistics.median(times[method, "mujoco"])
        out[method] = {label: {"median_s": statistics.median(times[method, label]),
                               "ratio_to_mujoco": statistics.median(times[method, label]) / base}
                       for _, label, _, _ in (c for c in cases if c[0] == method)}
    return out


@contextlib.contextmanager
def worktree(ref: str | None):
    """A temporary git worktree of this checkout at ``ref`` (None: nothing), removed after."""
    if ref is None:
        yield None
        return
    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "baseline"
        subprocess.run(["git", "-C", str(root), "worktree", "add", "--detach", "-q", str(path),
                        ref], check=True)
        try:
            yield path
        finally:
            subprocess.run(["git", "-C", str(root), "worktree", "remove", "--force",
                            str(path)], check=False)


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def bench_compare(repeats: int, jobs: int, baseline: str | None = None) -> dict:
    """Wall and CPU seconds of the default compare: compiled and scipy ODE (and the code at
    git commit ``baseline``), each repeat in a rotated order; medians and speed-ups."""
    arms = ["compiled", "scipy"] + (["baseline"] if baseline else [])
    wall: dict[str, list[float]] = {arm: [] for arm in arms}
    cpu: dict[str, list[float]] = {arm: [] for arm in arms}
    with worktree(baseline) as base, tempfile.TemporaryDirectory() as tmp:
        for r in range(repeats):
            for arm in arms[r % len(arms):] + arms[:r % len(arms)]:
                out = Path(tmp) / f"compare_{arm}_{r}.json"
                args = ["compare", "--quiet", "--jobs", str(jobs), "--json", str(out)]
                env = dict(os.environ)
                if arm == "baseline":
                    env["PYTHONPATH"] = str(base)
                    command = [sys.executable, "-c", "import sys\nfrom onewheel_mj.cli import "
                               "main\nsys.exit(main(sys.argv[1:]))\n", *args]
                else:
                    command = [sys.executable, "-c", COMPARE_CHILD, arm, *args]
                start, cpu0 = time.perf_counter(), _children_cpu()
                subprocess.run(command, check=True, stdout=subprocess.DEVNULL, cwd=tmp, env=env)
                wall[arm].append(time.perf_counter() - start)
                cpu[arm].append(_children_cpu() - cpu0)
    medians = {arm: statistics.median(values) for arm, values in wall.items()}
    cpus = {arm: statistics.median(values) for arm, values in cpu.items()}
    out = {"median_s": medians, "median_cpu_s": cpus,
           "speedup": medians["scipy"] / medians["compiled"],
           "cpu_speedup": cpus["scipy"] / cpus["compiled"], "repeats": repeats, "jobs": jobs}
    if baseline:
        out.update(baseline=baseline,
                   speedup_vs_baseline=medians["baseline"] / medians["compiled"],
                   cpu_speedup_vs_baseline=cpus["baseline"] / cpus["compiled"])
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5,
                        help="repeats of each run case (0: skip)")
    parser.add_argument("--compare-repeats", type=int, default=1,
                        help="repeats of each compare (0: skip)")
    parser.add_argument("--jobs", type=int, default=2, help="compare's worker processes")
    parser.add_argument("--baseline", metavar="REF",
                        help="also time the compare of the code at git commit REF (issue 20: "
                             "'4dde7a3^', before the compiled ODE)")
    parser.add_argument("--json", metavar="PATH", help="also write the report as JSON")
    args = parser.parse_args()
    measuring = measurement_start()
    if args.repeats < 0 or args.compare_repeats < 0 or args.jobs < 1:
        raise SystemExit("--jobs must be >= 1, --repeats and --compare-repeats >= 0")
    report = {"runs": bench_runs(args.repeats)} if args.repeats else {"runs": {}}
    for method, rows in report["runs"].items():
        print(f"Method {method} (12 s run, median of {args.repeats}):")
        for label, row in rows.items():
            print(f"  {label:14s} {row['median_s']:7.3f} s  {row['ratio_to_mujoco']:5.2f}x MuJoCo")
    if args.compare_repeats:
        report["compare"] = bench_compare(args.compare_repeats, args.jobs, args.baseline)
        c = report["compare"]
        print(f"compare (default, --jobs {args.jobs}, median of {args.compare_repeats}): "
              f"compiled {c['median_s']['compiled']:.1f} s, scipy {c['median_s']['scipy']:.1f} s, "
              f"{c['speedup']:.2f}x faster (CPU {c['cpu_speedup']:.2f}x)")
        if args.baseline:
            print(f"  against {args.baseline}: {c['median_s']['baseline']:.1f} s, "
                  f"{c['speedup_vs_baseline']:.2f}x faster (CPU "
                  f"{c['median_cpu_s']['baseline']:.1f} s against "
                  f"{c['median_cpu_s']['compiled']:.1f} s, "
                  f"{c['cpu_speedup_vs_baseline']:.2f}x)")
    print(json.dumps(report, indent=1))
    if args.json:
        from onewheel_mj.outputs import measured_on, write_json

        write_json(args.json, {"measured_on": measured_on(measuring), **report})


if __name__ == "__main__":
    main()
