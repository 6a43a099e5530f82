"""Calibrate the excitation amplitude on Method A (docs/model.md §11).

The paper does not give the exciting force's amplitude. We find the process
RMS of the road input w = fe/K for which Method A's *mean* RMS body
acceleration over the given seeds equals the paper's 0.8732 m/s^2. The
response is nearly proportional to the amplitude (the piecewise spring makes
it slightly less than proportional), so a proportional first step followed by
secant steps on log(amplitude) converges in 2-4 iterations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from onewheel_mj.experiments.batch import Progress, StudyFailed, run_seeds, statistics
from onewheel_mj.paper import TARGET_PASSIVE_BODY_ACC
from onewheel_mj.runner import RunResult
from onewheel_mj.spec import RunSpec


@dataclass
class Calibration:
    """Result of :func:`calibrate`: the amplitude found and how it was reached."""

    road_rms: float  # m, process RMS of w = fe / K
    force_rms: float  # N, process RMS of fe
    body_acc: float  # m/s^2 reached (mean over seeds)
    target: float
    iterations: int
    history: list[tuple[float, float]]  # (road_rms, mean body_acc) per iteration
    passive_results: list[RunResult]

    def as_dict(self) -> dict:
        return {
            "road_rms": self.road_rms, "force_rms": self.force_rms, "body_acc": self.body_acc,
            "target": self.target, "relative_error": self.body_acc / self.target - 1.0,
            "iterations": self.iterations,
            "history": [{"road_rms": r, "body_acc": a} for r, a in self.history],
            "method": "Method A mean RMS body acceleration over the seeds; proportional step "
                      "then secant on log(road_rms)",
        }


def calibrate(
    spec: RunSpec,
    seeds: list[int],
    target: float = TARGET_PASSIVE_BODY_ACC,
    tolerance: float = 1e-3,
    max_iterations: int = 10,
    progress: Progress | None = None,
    label: str = "",
    jobs: int = 1,
) -> Calibration:
    """Road RMS [m] for which the mean RMS body acceleration of ``spec`` (Method A's, as the
    paper's protocol has it) over ``seeds`` is ``target``.

    Starts from ``spec.excitation.road_rms``; stops when the relative error is below
    ``tolerance`` (default 0.1%).
    """
    history: list[tuple[float, float]] = []
    amplitude = spec.excitation.road_rms
    results: list[RunResult] = []
    for iteration in range(1, max_iterations + 1):
        results = run_seeds(spec.replace(road_rms=amplitude), seeds, progress,
                            f"{label}calibration {iteration} ", jobs=jobs)
        achieved = statistics(results)[0]["body_acc"]
        history.append((amplitude, achieved))
        if progress:
            progress(f"{label}calibration {iteration}: road RMS {amplitude * 1e3:.4f} mm -> "
                     f"mean body_acc {achieved:.4f} m/s^2 (target {target})")
        if abs(achieved / target - 1.0) < tolerance:
            break
        if len(history) == 1:
            amplitude *= target / achieved
        else:
            (r0, a0), (r1, a1) = history[-2], history[-1]
            slope = (math.log(a1) - math.log(a0)) / (math.log(r1) - math.log(r0))
            slope = slope if 0.3 < slope < 3.0 else 1.0
            amplitude = r1 * math.exp((math.log(target) - math.log(a1)) / slope)
    else:
        raise StudyFailed(
            f"{label}calibration did not reach {target} within {tolerance:.1%} in "
            f"{max_iterations} iterations (last: {history[-1][1]:.4f} at "
            f"{history[-1][0] * 1e3:.4f} mm)"
        )
    return Calibration(amplitude, amplitude * spec.rig.support_stiffness, achieved, target,
                       iteration, history, results)
