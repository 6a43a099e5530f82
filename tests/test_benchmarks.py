"""The performance claims have checks: each benchmark script runs briefly, writes its JSON,
and its ratios (measured within one run, medians of interleaved repeats) stay within a
bound that a regression would cross. Slow tier only: no timed unit test in the default
run, and the bounds are loose, because the machine is shared. Each bound is stated beside
what the committed file measured (docs/results/bench-*.json, on 2 cores at load 2-4), so
that a doubling of a cost fails and the noise of a loaded machine does not.

    python -m pytest -m slow tests/test_benchmarks.py
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _bench(tmp_path: Path, script: str, *args: str) -> dict:
    out = tmp_path / f"{script}.json"
    subprocess.run([sys.executable, str(SCRIPTS / f"{script}.py"), *args, "--json", str(out)],
                   check=True, capture_output=True, text=True, timeout=900)
    data = json.loads(out.read_text())
    assert data["measured_on"]["cores"] >= 1  # says where it was measured
    return data


def test_the_compiled_callbacks_cost_nothing_over_bare_mujoco(tmp_path):
    """bench_physics --quick: the rig's compiled callbacks at bare MuJoCo's speed (measured
    1.00; bound 1.5), Python callbacks several times slower (7.6; bound 2: the compiled
    path is the one in use), Coulomb friction between bare and contact (1.59 and 3.71),
    and the closed-loop runner within 3x bare stepping (1.68)."""
    ratios = _bench(tmp_path, "bench_physics", "--quick", "--no-nstep")["ratios"]
    assert ratios["bare/compiled"] <= 1.5
    assert ratios["compiled/python"] >= 2.0
    assert 1.0 <= ratios["bare/coulomb"] <= ratios["bare/contact"]


def test_one_run_of_method_d_stays_near_bare_stepping(tmp_path):
    """bench_studies --only single: Method D's run against bare mj_step of the same steps
    (measured 2.06 at the 5/3 ms default, wall time on the loaded machine; 1.5 is the
    target on a quiet one; bound 3.5), and the compiled controllers faster than their numpy
    reference (4.07 against 2.06)."""
    single = _bench(tmp_path, "bench_studies", "--only", "single", "--repeats", "3")["single"]
    assert single["ratio A / bare mj_step"] <= 3.5
    assert single["ratio D / bare mj_step"] <= 3.5
    assert single["ratio D numpy controllers / bare mj_step"] > single["ratio D / bare mj_step"]


def test_the_compiled_ode_runs_at_mujoco_s_speed(tmp_path):
    """bench_ode: the compiled 3-DOF ODE against the MuJoCo rig, A and D (measured 0.62 and
    0.76; issue 20's target: MuJoCo's speed; bound 1.5), scipy's stepper the slow
    reference (19x; bound: slower than the compiled ODE)."""
    runs = _bench(tmp_path, "bench_ode", "--repeats", "3", "--compare-repeats", "0")["runs"]
    for method in ("A", "D"):
        assert runs[method]["ode compiled"]["ratio_to_mujoco"] <= 1.5, method
        assert (runs[method]["ode scipy"]["ratio_to_mujoco"]
                > runs[method]["ode compiled"]["ratio_to_mujoco"]), method


def test_the_vector_environment_is_faster_than_one_environment(tmp_path):
    """bench_gym_vector: 64 environments in one batch step more env steps per second than
    one environment (measured 5.47x; bound 2)."""
    pytest.importorskip("gymnasium")
    rates = _bench(tmp_path, "bench_gym_vector", "--num-envs", "64", "--steps", "3200",
                   "--repeats", "2")["ratio_to_single"]
    assert rates["vector 64"] >= 2.0
