#!/usr/bin/env python
"""The physics step on the accuracy-cost frontier (issue 20): RK4 at steps that divide the
10 ms control step and the 35 ms dead time, up to 5 ms.

For each step three measurements, all in one run:

* **error against the ODE**: RMS(z1_mujoco - z1_ode) / RMS(z1_ode) for Methods A-D on the
  un-faded seed-0 road of ``scripts/convergence_physics.py`` (its ``_runs``: 2 s settling,
  10 s record, the ODE by DOP853 at rtol 1e-11), closed loop for B-D;
* **cost**: CPU seconds of a batch of 8 seeds (12 s runs, Methods A and D) through the
  engine, as a ratio to 1 ms; medians of ``--repeats`` interleaved repeats (every repeat
  runs every step once, in a rotated order, so a shared machine shifts all alike);
* **the reproduce tables**: ``reproduce`` (the paper's protocol, ``--seeds`` seeds, the
  amplitude calibrated at each step) against the same at 1 ms: for every cell (z1'', z1',
  z1, z1-z2, u of A-D in Tables 2 and 3) |mean_h - mean_1ms| / stderr_1ms, the largest
  over the cells.

The default may move to a coarser step only if every method stays within 0.1 % of RMS z1
against the ODE and the largest table shift is below a tenth of the seed standard error
(the issue's two criteria); the script prints which steps pass both.

Usage::

    python scripts/frontier_physics.py                     # ~3-8 min on a shared machine
    python scripts/frontier_physics.py --json frontier.json --seeds 16
"""

from __future__ import annotations

import argparse
import resource
import statistics
import sys
from dataclasses import replace
from pathlib import Path

from onewheel_mj.outputs import check_output, measured_on, measurement_start, write_json

# Steps [s] dividing 10 ms and the 35 ms dead time (5 ms / n), fine to coarse.
STEPS = (1e-3, 1.25e-3, 5e-3 / 3, 2.5e-3, 5e-3)
METHODS = ("A", "B", "C", "D")
CELLS = ("body_acc", "body_vel", "body_disp", "susp_defl", "force")
Z1_LIMIT = 1e-3  # 0.1 % of RMS z1 against the ODE
TABLE_LIMIT = 0.1  # a tenth of the seed standard error


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def ode_errors(steps, duration: float) -> dict:
    """{(method, step): relative RMS z1 error against the ODE}."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import convergence_physics

    errors = convergence_physics._runs(METHODS, ("RK4",), steps, duration, 2.0, 1e-11)
    return {(method, h): e for (method, _, h), e in errors.items()}


def costs(steps, repeats: int) -> dict:
    """{(method, step): median CPU seconds of 8 seeded 12 s runs}."""
    from onewheel_mj.runner import run_batch
    from onewheel_mj.spec.builder import spec_from_kwargs

    samples: dict = {}
    for r in range(repeats):
        order = list(steps[r % len(steps):]) + list(steps[:r % len(steps)])
        for h in order:
            for method in ("A", "D"):
                specs = [spec_from_kwargs(method=method, seed=s, timestep=h) for s in range(8)]
                start = _cpu()
                run_batch(specs)
                samples.setdefault((method, h), []).append(_cpu() - start)
    return {key: statistics.median(v) for key, v in samples.items()}


def tables(steps, seeds: int) -> dict:
    """{step: reproduce's result} at each step (the protocol's own calibration)."""
    from onewheel_mj.experiments.reproduce import reproduce
    from onewheel_mj.spec import RunSpec

    out = {}
    for h in steps:
        spec = RunSpec()
        spec = replace(spec, model=replace(spec.model, timestep=h))
        out[h] = reproduce(spec, seeds=seeds)
        print(f"  reproduce at {h * 1e3:.4g} ms done", file=sys.stderr, flush=True)
    return out


def table_shifts(results: dict, reference: float) -> dict:
    """{step: (largest |shift| / stderr, its cell)} against the reference step's tables."""
    ref = results[reference]
    shifts = {}
    for h, result in results.items():
        worst, where = 0.0, ""
        for bw in ("5.0", "2.5"):
            for method in METHODS:
                base, entry = ref[bw][method], result[bw][method]
                for cell in CELLS:
                    se = base["stderr"].get(cell, 0.0)
                    if not se:
                        continue  # A's force: zero, no spread
                    z = abs(entry[cell] - base[cell]) / se
                    if z > worst:
                        worst, where = z, f"{bw} Hz {method} {cell}"
        shifts[h] = (worst, where)
    return shifts


def markdown(steps, errors, cost, shifts) -> str:
    lines = ["| step | " + " | ".join(f"{m} z1 error" for m in METHODS)
             + " | cost A | cost D | table shift / SE | passes |",
             "|---" * (len(METHODS) + 5) + "|"]
    for h in steps:
        errs = [errors[(m, h)] for m in METHODS]
        shift, where = shifts[h]
        ok = max(errs) <= Z1_LIMIT and shift < TABLE_LIMIT
        lines.append(
            f"| {h * 1e3:.4g} ms | " + " | ".join(f"{e * 100:.3f} %" for e in errs)
            + f" | {cost[('A', h)] / cost[('A', steps[0])]:.2f} | "
            f"{cost[('D', h)] / cost[('D', steps[0])]:.2f} | {shift:.3f} ({where}) | "
            f"{'yes' if ok else 'no'} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=16, help="reproduce's seeds (default 16)")
    parser.add_argument("--repeats", type=int, default=5, help="interleaved cost repeats")
    parser.add_argument("--duration", type=float, default=10.0, help="ODE-error record [s]")
    parser.add_argument("--json", metavar="PATH", help="also write the measurements as JSON")
    args = parser.parse_args(argv)
    if args.json:
        check_output(args.json, "--json")  # before the minutes of work
    measuring = measurement_start()
    steps = STEPS
    errors = ode_errors(steps, args.duration)
    cost = costs(steps, args.repeats)
    results = tables(steps, args.seeds)
    shifts = table_shifts(results, steps[0])
    print(markdown(steps, errors, cost, shifts))
    if args.json:
        doc = {"measured_on": measured_on(measuring), "seeds": args.seeds,
               "repeats": args.repeats, "z1_limit": Z1_LIMIT, "table_limit": TABLE_LIMIT,
               "steps": [{"timestep": h,
                          "z1_error": {m: errors[(m, h)] for m in METHODS},
                          "cpu_seconds_8_runs": {m: cost[(m, h)] for m in ("A", "D")},
                          "table_shift_over_stderr": shifts[h][0],
                          "worst_cell": shifts[h][1]} for h in steps]}
        write_json(args.json, doc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
