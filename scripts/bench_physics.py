#!/usr/bin/env python
"""Physics throughput of the rig: steps per second of each model/callback variant.

Everything is measured in one process, with the cases interleaved (every
repeat runs each case once, in a rotated order) and the median reported, so a
shared, noisy machine shifts all cases alike. Cases, all at the same timestep
and integrator (default: the rig's, RK4 at the auto step, 5/3 ms; ``--integrator implicitfast
--timestep 0.0005`` for the 1st-order integrator) and driven the way the runner
drives them (valve voltage and vibrator force changed every 10 ms control step):

* ``bare``: ``ModelSettings(spring="native", actuator="bare")``, no callbacks at
  all (native tendon spring, no valve filter): the limit to compare against;
* ``compiled`` / ``python``: the full rig with the compiled (numba) or Python
  callbacks;
* ``native+compiled``: native tendon spring, compiled ``act_dyn`` only;
* ``coulomb`` / ``contact``: the full rig with compiled callbacks and guide
  friction (joint frictionloss; bushing-pole contacts);
* each as a Python loop of ``mujoco.mj_step(m, d)`` and, with ``--nstep``
  (default on), as ``mujoco.mj_step(m, d, 20)`` per control step;
* ``runner``: ``onewheel_mj.run`` (closed loop, Method A, sensors read every
  10 ms) with compiled and Python callbacks, simulated steps per wall second
  of its simulation loop;
* ``step cost``: the cost per simulated second of the (integrator, step)
  pairs in :data:`STEP_CHOICES` (RK4 at 5/3 ms, the default, and at 1 ms, and
  implicitfast at 0.5 ms), as a bare compiled ``mj_step`` loop and through the runner with
  Method D (closed loop), as ratios to implicitfast at 0.5 ms in the same run.

Also reports the cost of importing numba and of the first ``callbacks()``
call (numba compile, or load from its on-disk cache).

Usage::

    python scripts/bench_physics.py            # ~20-40 s
    python scripts/bench_physics.py --quick    # ~5-10 s
"""

from __future__ import annotations

import argparse
import gc
import statistics
import sys
import time

import mujoco
import numpy as np

from onewheel_mj.outputs import measurement_start
from onewheel_mj.spec import ModelSettings

CONTROL_DT = 0.01
DEFAULT_OPTIONS = ModelSettings()
DEFAULT_STEP = DEFAULT_OPTIONS.step(0.035)  # "auto" at the paper's dead time: 5/3 ms
# (integrator, timestep) pairs whose cost per simulated second is compared; the first is the
# reference of the ratios (the 1st-order integrator at half the default step).
STEP_CHOICES = (("implicitfast", 5e-4), ("RK4", DEFAULT_STEP), ("RK4", 1e-3), ("RK4", 5e-4))


def _first_call_costs() -> dict[str, float]:
    """Seconds to import numba + the compiled module, and for the first callbacks() call."""
    already = "numba" in sys.modules
    t0 = time.perf_counter()
    from onewheel_mj.callbacks import compiled

    t1 = time.perf_counter()
    compiled.callbacks()
    t2 = time.perf_counter()
    hits = [c.cache_hits for c in compiled.cfuncs()]
    return {
        "import_compiled_module_s": t1 - t0,
        "numba_was_already_imported": already,
        "first_callbacks_call_s": t2 - t1,
        "loaded_from_numba_cache": all(h > 0 for h in hits),
    }


class Case:
    """One model + callback variant, stepped by a bare mj_step loop."""

    def __init__(self, name: str, impl: str | None, timestep: float, nstep: bool, **options):
        from onewheel_mj.model import build_model

        self.name, self.impl, self.nstep = name, impl, nstep
        self.model = build_model(model=ModelSettings(timestep=timestep, **options))
        self.data = mujoco.MjData(self.model)
        self.substeps = int(round(CONTROL_DT / timestep))
        rng = np.random.default_rng(0)
        m = self.model
        self._cyl, self._vib = m.actuator("cylinder").id, m.actuator("vibrator").id
        # 10 s of random valve voltages and vibrator forces, one per control step, reused cyclically
        self._valve = rng.normal(0.0, 3.0, 1000)
        self._force = rng.normal(0.0, 150.0, 1000)
        self._k = 0

    def run(self, nsteps: int) -> float:
        """Seconds of wall time for ``nsteps`` physics steps (a whole number of control steps)."""
        from onewheel_mj import callbacks

        m, d, sub = self.model, self.data, self.substeps
        guard = callbacks.installed(self.impl) if self.impl else callbacks.suspended()
        nchunk = max(1, nsteps // sub)
        valve = np.resize(np.roll(self._valve, -self._k), nchunk)
        force = np.resize(np.roll(self._force, -self._k), nchunk)
        self._k = (self._k + nchunk) % len(self._valve)
        ctrl = d.ctrl
        cyl, vib = self._cyl, self._vib
        step = mujoco.mj_step
        with guard:
            gc.disable()
            start = time.perf_counter()
            if self.nstep:
                for j in range(nchunk):
                    ctrl[cyl] = valve[j]
                    ctrl[vib] = force[j]
                    step(m, d, sub)
            else:
                for j in range(nchunk):
                    ctrl[cyl] = valve[j]
                    ctrl[vib] = force[j]
                    for _ in range(sub):
                        step(m, d)
            elapsed = time.perf_counter() - start
            gc.enable()
        if not np.all(np.isfinite(d.qpos)):
            raise RuntimeError(f"{self.name}: simulation diverged")
        return elapsed, nchunk * sub


class RunnerCase:
    """onewheel_mj.run (closed loop), simulated physics steps per second of its loop."""

    def __init__(self, name: str, impl: str, timestep: float, method: str = "A",
                 integrator: str | None = None):
        self.name, self.impl, self.timestep = name, impl, timestep
        self.method, self.integrator = method, integrator

    def run(self, nsteps: int) -> tuple[float, int]:
        import onewheel_mj

        # at least 1 s: the excitation generator needs a record longer than 1/bandwidth
        duration = max(1.0, round(nsteps * self.timestep / CONTROL_DT) * CONTROL_DT)
        extra = {"integrator": self.integrator} if self.integrator else {}
        result = onewheel_mj.run(
            self.method, duration=duration, settle=0.0, seed=1, timestep=self.timestep,
            callbacks_impl=self.impl, **extra,
        )
        return result.wall_time, int(round(duration / self.timestep))


def build_cases(timestep: float, nstep: bool, friction_level: float,
                integrator: str = DEFAULT_OPTIONS.integrator) -> list:
    from onewheel_mj.params import FrictionConfig

    coulomb = FrictionConfig.from_level("coulomb", friction_level)
    contact = FrictionConfig.from_level("contact", friction_level)
    variants = [
        ("bare", None, {"spring": "native", "actuator": "bare"}),
        ("compiled", "compiled", {}),
        ("python", "python", {}),
        ("native+compiled", "compiled", {"spring": "native"}),
        ("coulomb compiled", "compiled", {"friction": coulomb}),
        ("contact compiled", "compiled", {"friction": contact}),
    ]
    cases = []
    for loop_nstep in (False, True) if nstep else (False,):
        suffix = " [mj_step n=20]" if loop_nstep else ""
        for name, impl, options in variants:
            cases.append(Case(name + suffix, impl, timestep, loop_nstep,
                              integrator=integrator, **options))
    cases.append(RunnerCase("runner compiled", "compiled", timestep, integrator=integrator))
    cases.append(RunnerCase("runner python", "python", timestep, integrator=integrator))
    for integrator, step in STEP_CHOICES:
        label = _choice_label(integrator, step)
        case = Case(f"step cost loop {label}", "compiled", step, False, integrator=integrator)
        case.timestep = step
        cases.append(case)
        cases.append(RunnerCase(f"step cost runner D {label}", "compiled", step, "D", integrator))
    return cases


def _choice_label(integrator: str, step: float) -> str:
    return f"{integrator} {step * 1e3:g} ms"


def measure(cases: list, nsteps: int, repeats: int, python_fraction: float) -> dict[str, list]:
    """steps/s of every case, ``repeats`` times, interleaved in a rotated order."""
    rates: dict[str, list] = {case.name: [] for case in cases}
    for case in cases:  # warm-up: first-call costs, caches, branch predictors
        case.run(_steps_for(case, nsteps // 10, python_fraction))
    for rep in range(repeats):
        shift = rep % len(cases)
        for case in cases[shift:] + cases[:shift]:
            elapsed, done = case.run(_steps_for(case, nsteps, python_fraction))
            rates[case.name].append(done / elapsed)
        print(f"  repeat {rep + 1}/{repeats} done", file=sys.stderr, flush=True)
    return rates


def _steps_for(case, nsteps: int, python_fraction: float) -> int:
    slow = getattr(case, "impl", None) == "python"
    if case.name.startswith("step cost"):  # the same simulated time at every step
        return max(20, int(round(nsteps * 5e-4 / case.timestep)))
    return max(20, int(nsteps * python_fraction) if slow else nsteps)


def report(rates: dict[str, list], costs: dict, args) -> dict:
    med = {name: statistics.median(r) for name, r in rates.items()}
    print()
    print(f"Physics throughput, {args.integrator}, timestep {args.timestep * 1e3:g} ms, "
          f"{args.repeats} interleaved repeats, {args.steps} steps each (median; min-max)")
    print(f"{'case':34s} {'steps/s':>12s} {'min':>10s} {'max':>10s} {'x bare':>8s}")
    for name, r in rates.items():
        base = med["bare [mj_step n=20]"] if "n=20" in name else med["bare"]
        print(f"{name:34s} {med[name]:12,.0f} {min(r):10,.0f} {max(r):10,.0f} "
              f"{base / med[name]:8.2f}")
    print()
    ratios = {}
    for suffix in ("", " [mj_step n=20]"):
        if f"bare{suffix}" not in med:
            continue
        bare, comp, py = (med[f"{n}{suffix}"] for n in ("bare", "compiled", "python"))
        ratios[f"bare/compiled{suffix}"] = bare / comp
        ratios[f"compiled/python{suffix}"] = comp / py
        ratios[f"bare/coulomb{suffix}"] = bare / med[f"coulomb compiled{suffix}"]
        ratios[f"bare/contact{suffix}"] = bare / med[f"contact compiled{suffix}"]
        verdict = "OK" if bare / comp <= 1.3 else "MISSED"
        print(f"bare/compiled{suffix}: {bare / comp:.2f}x (target <= 1.3x: {verdict}); "
              f"compiled is {comp / py:.1f}x faster than python")
    print("Cost per simulated second (wall time per simulated second, ratio to the first pair):")
    for kind in ("loop", "runner D"):
        (ref_int, ref_h), *_ = STEP_CHOICES
        ref = 1.0 / (med[f"step cost {kind} {_choice_label(ref_int, ref_h)}"] * ref_h)
        for integrator, step in STEP_CHOICES:
            label = _choice_label(integrator, step)
            cost = 1.0 / (med[f"step cost {kind} {label}"] * step)
            ratios[f"cost {kind} {label} / {_choice_label(ref_int, ref_h)}"] = cost / ref
            print(f"  {kind:8s} {label:18s} {cost * 1e3:8.2f} ms per simulated s  "
                  f"{cost / ref:5.2f}x")
    print()
    ratios["runner compiled/python"] = med["runner compiled"] / med["runner python"]
    ratios["loop compiled/runner compiled"] = med["compiled"] / med["runner compiled"]
    print(f"runner: compiled {med['runner compiled']:,.0f} steps/s, "
          f"{ratios['runner compiled/python']:.1f}x python; the bare loop of the same model is "
          f"{ratios['loop compiled/runner compiled']:.2f}x the runner")
    print()
    print(f"numba + compiled module import: {costs['import_compiled_module_s']:.2f} s"
          f"{' (numba already imported)' if costs['numba_was_already_imported'] else ''}; "
          f"first callbacks() call: {costs['first_callbacks_call_s']:.2f} s "
          f"({'loaded from numba cache' if costs['loaded_from_numba_cache'] else 'compiled'})")
    return {"median_steps_per_s": med, "ratios": ratios, "first_call": costs,
            "raw_steps_per_s": rates, "timestep": args.timestep, "integrator": args.integrator}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="Steps per second of the rig's MuJoCo variants (bare model, compiled and "
        "Python callbacks, friction modes, the closed-loop runner), interleaved, medians.",
    )
    parser.add_argument("--quick", action="store_true",
                        help="fewer steps and repeats (a rough number in ~5-10 s)")
    parser.add_argument("--steps", type=int, default=None,
                        help="physics steps per measurement (default 40000; quick 10000)")
    parser.add_argument("--repeats", type=int, default=None,
                        help="interleaved repeats per case (default 7; quick 3)")
    parser.add_argument("--timestep", type=float, default=DEFAULT_STEP,
                        help=f"physics timestep [s] (default {DEFAULT_STEP:.6g}, the "
                             f"rig's default)")
    parser.add_argument("--integrator", default=DEFAULT_OPTIONS.integrator,
                        help=f"MuJoCo integrator of the cases (default "
                             f"{DEFAULT_OPTIONS.integrator}, the rig's default)")
    parser.add_argument("--python-fraction", type=float, default=0.25,
                        help="fraction of the steps given to the slow Python-callback cases")
    parser.add_argument("--friction-level", type=float, default=5.0,
                        help="sliding friction force [N] of the coulomb and contact cases")
    parser.add_argument("--no-nstep", dest="nstep", action="store_false",
                        help="skip the mj_step(m, d, 20) variants")
    parser.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    args = parser.parse_args(argv)
    args.steps = args.steps or (10_000 if args.quick else 40_000)
    args.repeats = args.repeats or (3 if args.quick else 7)
    measuring = measurement_start()

    costs = _first_call_costs()
    cases = build_cases(args.timestep, args.nstep, args.friction_level, args.integrator)
    print(f"MuJoCo {mujoco.__version__}; {len(cases)} cases x {args.repeats} repeats",
          file=sys.stderr)
    rates = measure(cases, args.steps, args.repeats, args.python_fraction)
    results = report(rates, costs, args)
    if args.json:
        from onewheel_mj.outputs import measured_on, write_json

        write_json(args.json, {"measured_on": measured_on(measuring), **results})
    return 0


if __name__ == "__main__":
    sys.exit(main())
