"""How close the closed loop comes to bare MuJoCo stepping: ratios measured in one run.

    python scripts/bench_studies.py                 # everything, 5 interleaved repeats
    python scripts/bench_studies.py --only single --repeats 9
    python scripts/bench_studies.py --json bench.json
    python scripts/bench_studies.py --only single --cpu-time    # a loaded machine

Every figure is a median over interleaved repeats (each repeat times every case once, in
turn), so that a load that comes and goes on the machine falls on all cases alike; the
ratios compare cases timed in the same run. Sections:

* ``single``: one default run (2 s settle + 10 s record = 12 s) of Methods A and D with
  ``onewheel_mj.run`` against bare ``mujoco.mj_step(model, data, nstep)`` over the same
  physics steps of the same model (the rig's compiled callbacks installed, no Python
  between the steps); D also on the per-run ``mj_step`` loop and with the controllers'
  numpy reference code instead of their compiled kernels (controllers/kernels.py);
* ``rigs``: steps/s of the batched runner (``run_batch``) for N = 1, 16, 64, 256 rigs of
  A and D against one bare ``Batch.rollout`` of the same steps of the same model, on one
  thread; at N = 256 also two Batch threads in one process and two worker processes
  (``run_specs(jobs=2)``), to say which ``--jobs`` should use;
* ``reproduce``: the default ``onewheel reproduce`` (16 seeds, 5 and 2.5 Hz, A-D and the
  calibration) with 1 and 2 jobs against bare batched stepping (one ``Batch.rollout`` on
  one thread, at the study's typical batch of 16 rigs) of all its physics steps.

The machine must be otherwise quiet for the wall times to mean much; the script says how
many cores it saw and the load average. On a loaded machine ``--cpu-time`` times the one-thread
cases by the process's CPU time instead.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import mujoco
import mujoco.batch

import onewheel_mj
from onewheel_mj import callbacks, runner
from onewheel_mj.controllers import kernels
from onewheel_mj.experiments import batch as study_batch
from onewheel_mj.experiments.reproduce import reproduce
from onewheel_mj.model import CONTROL_DT, build_model
from onewheel_mj.outputs import measurement_start

RIGS = (1, 16, 64, 256)
RIG_DURATION = 2.0  # s of record per rig in the steps/s section (plus 0.5 s settle)


# the clock of every figure: wall time, or with --cpu-time this process's CPU time
CLOCK = time.perf_counter


def _timed(fn) -> float:
    start = CLOCK()
    fn()
    return CLOCK() - start


def interleaved(cases: dict, repeats: int) -> dict[str, float]:
    """Median wall time of each case over ``repeats`` rounds, each round every case once."""
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(repeats):
        for name, fn in cases.items():
            times[name].append(_timed(fn))
    return {name: statistics.median(values) for name, values in times.items()}


def _steps(spec) -> int:
    """Physics steps of one run of ``spec``."""
    return (spec.n_settle + spec.n_record) * int(round(CONTROL_DT / spec.physics_step))


def bare_step(spec):
    """mj_step over the run's physics steps, in C, on the same model."""
    model = build_model(spec)
    data = mujoco.MjData(model)
    n = _steps(spec)

    def go():
        mujoco.mj_resetData(model, data)
        mujoco.mj_step(model, data, nstep=n)
    return go


def bare_rollout(spec, n_rigs: int, nthread: int = 1):
    """One Batch.rollout of n_rigs simulations over the run's physics steps."""
    model = build_model(spec)
    batch = mujoco.batch.Batch(model, n_rigs, nthread)
    n = _steps(spec)

    def go():
        batch.reset()
        batch.rollout(n, None, record=())
    return go


# The step the single-run target (D within 1.5x bare mj_step) was set and met at: bare
# stepping does more steps per 10 ms sample there, so the same Python weighs less.
TARGET_STEP = 1e-3


def section_single(repeats: int) -> dict:
    spec_a = onewheel_mj.RunSpec()
    spec_d = spec_a.replace(method="D")
    fine_d = spec_d.replace(**{"model.timestep": TARGET_STEP})
    cases = {"bare mj_step": bare_step(spec_a),
             "bare mj_step, 1 ms": bare_step(fine_d),
             "D run, 1 ms": lambda: onewheel_mj.run(fine_d),
             "A run": lambda: onewheel_mj.run(spec_a),
             "D run": lambda: onewheel_mj.run(spec_d),
             # the per-run loop (MujocoRig, one mj_step call per substep), for comparison
             "D run, mj_step loop": lambda: runner._run_single(spec_d),
             # the controllers' numpy reference code instead of their compiled kernels
             "D run, numpy controllers": lambda: _numpy_controllers(onewheel_mj.run, spec_d)}
    onewheel_mj.run(spec_d.replace(duration=1.0))  # compile the callbacks, warm the caches
    t = interleaved(cases, repeats)
    bare = t["bare mj_step"]
    return {"steps": _steps(spec_a), "seconds": t,
            "ratio A / bare mj_step": t["A run"] / bare,
            "ratio D / bare mj_step": t["D run"] / bare,
            "ratio D mj_step loop / bare mj_step": t["D run, mj_step loop"] / bare,
            "ratio D numpy controllers / bare mj_step": t["D run, numpy controllers"] / bare,
            "steps at 1 ms": _steps(fine_d),
            "ratio D / bare mj_step at 1 ms": t["D run, 1 ms"] / t["bare mj_step, 1 ms"]}


def _numpy_controllers(fn, *args):
    """``fn(*args)`` with the controllers stepped by their numpy reference code."""
    kernels.ENABLED = False
    try:
        return fn(*args)
    finally:
        kernels.ENABLED = True


def section_rigs(repeats: int) -> dict:
    base = onewheel_mj.RunSpec(settle=0.5, duration=RIG_DURATION)
    steps = _steps(base)
    out = {}
    for method in ("A", "D"):
        for n in RIGS:
            specs = [base.replace(method=method, seed=s) for s in range(n)]
            cases = {"bare rollout": bare_rollout(base, n),
                     "batched runner": lambda specs=specs: runner.run_batch(specs)}
            if n == RIGS[-1]:
                cases["runner, 2 Batch threads"] = (
                    lambda specs=specs: runner.run_batch(specs, nthread=2))
                cases["runner, 2 processes"] = (
                    lambda specs=specs: study_batch.run_specs(specs, jobs=2))
            t = interleaved(cases, repeats)
            row = {name: n * steps / seconds for name, seconds in t.items()}
            row["ratio runner / bare"] = t["batched runner"] / t["bare rollout"]
            out[f"{method} N={n}"] = row
            print(f"  {method} N={n}: " + ", ".join(
                f"{k} {v:,.0f} steps/s" if "ratio" not in k else f"{k} {v:.2f}"
                for k, v in row.items()), file=sys.stderr)
    return out


def section_reproduce(repeats: int) -> dict:
    counted: list = []
    plain = study_batch._run_all  # every study run passes here (run_specs, run_groups)

    def counting(specs, *args, **kwargs):
        counted.extend(specs)
        return plain(specs, *args, **kwargs)

    study_batch._run_all = counting
    try:
        reproduce(onewheel_mj.RunSpec(), [5.0, 2.5], 16, jobs=1)  # counts the runs
    finally:
        study_batch._run_all = plain
    total_steps = sum(_steps(spec) for spec in counted)
    per_rig = _steps(counted[0])
    rigs_equivalent = total_steps / per_rig
    bare = bare_rollout(counted[0], 16)
    cases = {
        "bare batched stepping (16 rigs)": bare,
        "reproduce jobs=1": lambda: reproduce(onewheel_mj.RunSpec(), [5.0, 2.5], 16, jobs=1),
        "reproduce jobs=2": lambda: reproduce(onewheel_mj.RunSpec(), [5.0, 2.5], 16, jobs=2),
    }
    t = interleaved(cases, repeats)
    bare_total = t["bare batched stepping (16 rigs)"] * rigs_equivalent / 16
    return {"runs": len(counted), "physics steps": total_steps, "seconds": t,
            "bare batched stepping of all steps [s]": bare_total,
            "ratio jobs=1 / bare batched": t["reproduce jobs=1"] / bare_total,
            "speed-up jobs=2 over jobs=1": t["reproduce jobs=1"] / t["reproduce jobs=2"]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5, help="interleaved repeats (5)")
    parser.add_argument("--only", choices=("single", "rigs", "reproduce"), action="append",
                        help="run only these sections (repeatable)")
    parser.add_argument("--json", type=Path, help="write the figures as JSON")
    parser.add_argument("--cpu-time", action="store_true",
                        help="time by this process's CPU time (time.process_time), not wall "
                             "time: on a loaded machine what the run costs, not its waits; "
                             "meaningful for one-thread cases only (the single section)")
    args = parser.parse_args(argv)
    global CLOCK
    CLOCK = time.process_time if args.cpu_time else time.perf_counter
    sections = args.only or ["single", "rigs", "reproduce"]
    measuring = measurement_start()
    report = {"cores": os.cpu_count(), "load average": measuring.load,
              "mujoco": mujoco.__version__, "repeats": args.repeats,
              "clock": "process CPU time" if args.cpu_time else "wall time"}
    with callbacks.installed("compiled"):
        for name, fn in (("single", section_single), ("rigs", section_rigs),
                         ("reproduce", section_reproduce)):
            if name in sections:
                print(f"{name} ...", file=sys.stderr)
                report[name] = fn(args.repeats)
    text = json.dumps(report, indent=2, default=float)
    print(text)
    if args.json:
        from onewheel_mj.outputs import measured_on, write_json

        write_json(args.json, {"measured_on": measured_on(measuring),
                               **json.loads(text)})
    return 0


if __name__ == "__main__":
    sys.exit(main())
