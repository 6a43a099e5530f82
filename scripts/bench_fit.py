"""CPU and wall time of fit candidates over both of the paper's tables (issue 19's budget:
1,000 candidates at 8 seeds in 30 minutes on 2 cores).

    python scripts/bench_fit.py [--candidates N] [--seeds S] [--jobs J] [--timestep H]
                                [--friction-level N]

Runs N candidates (the paper's rig, dead times spread over 20-40 ms) through the fit's own
objective (every method of Tables 2 and 3 on S seeds: 8 S runs per candidate) and prints
the wall and CPU seconds per candidate, the load average before and after, and the
extrapolation to 1,000 candidates on 2 cores at the measured CPU cost. CPU time does not
depend on how many other processes share the machine; wall time does.
"""

from __future__ import annotations

import argparse
import os
import resource
import time

from onewheel_mj.outputs import measurement_start


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--candidates", type=int, default=2)
    p.add_argument("--seeds", type=int, default=8)
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--timestep", type=float, default=1e-3,
                   help="physics step [s] (a screening step: 0.0025 or 0.005)")
    p.add_argument("--friction-level", type=float, default=0.0,
                   help="Coulomb guide friction [N] (0: none; friction costs solver time)")
    p.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    args = p.parse_args()
    from onewheel_mj.experiments.fit import objective
    from onewheel_mj.experiments.fit.ranges import parse_unknown
    from onewheel_mj.experiments.fit.targets import paper_targets
    from onewheel_mj.spec import RunSpec

    spec, targets = RunSpec().replace(timestep=args.timestep), paper_targets()
    if args.friction_level:
        spec = spec.replace(friction_level=args.friction_level)
    unknowns = [parse_unknown("actuator.dead_time=20..40ms", spec)]
    u = unknowns[0]
    candidates = [{u.name: u.value(i / max(args.candidates - 1, 1))}
                  for i in range(args.candidates)]
    measuring = measurement_start()
    wall0, cpu0 = time.perf_counter(), _cpu()
    objective.run_candidates(spec, targets, unknowns, list(range(args.seeds)), candidates,
                             None, None, args.jobs)
    wall = time.perf_counter() - wall0
    from onewheel_mj.experiments import executors

    for key in list(executors._pools):  # the kept workers' CPU counts once they are reaped
        executors._pools.pop(key).shutdown(wait=True)
    cpu = _cpu() - cpu0
    n = args.candidates
    print(f"{n} candidates x {args.seeds} seeds x 8 runs at {args.timestep * 1e3:g} ms, "
          f"friction {args.friction_level:g} N, jobs {args.jobs}: wall "
          f"{wall / n:.1f} s, CPU {cpu / n:.1f} s per candidate; load {measuring.load[0]:.1f} -> "
          f"{os.getloadavg()[0]:.1f}")
    print(f"1,000 candidates at this CPU cost on 2 free cores: {1000 * cpu / n / 2 / 60:.0f} "
          f"min; at this wall time: {1000 * wall / n / 60:.0f} min (target 30)")
    if args.json:
        from onewheel_mj.outputs import measured_on, write_json

        write_json(args.json, {
            "measured_on": measured_on(measuring), "candidates": n, "seeds": args.seeds,
            "jobs": args.jobs, "timestep": args.timestep, "friction_level": args.friction_level,
            "wall_s_per_candidate": wall / n, "cpu_s_per_candidate": cpu / n,
            "minutes_1000_candidates_2_cores_at_cpu_cost": 1000 * cpu / n / 2 / 60,
            "minutes_1000_candidates_at_wall_time": 1000 * wall / n / 60})


def _cpu() -> float:
    """CPU seconds of this process and its finished children (forked workers)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


if __name__ == "__main__":
    main()
