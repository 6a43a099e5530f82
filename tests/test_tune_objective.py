"""``tune --objective``: any metric can be minimised, the others are reported beside it
(issue 23). Short runs (1 s after 0.5 s), two seeds, a budget of four: claims about the
machinery, on the simulator's own numbers, each recomputed here from single runs."""

import json

import numpy as np
import pytest

import onewheel_mj
from onewheel_mj.cli import main
from onewheel_mj.experiments.tune import OBJECTIVES, tune
from onewheel_mj.params import ParameterError
from onewheel_mj.report.fit_tables import format_tune
from onewheel_mj.spec import RunSpec

SHORT = RunSpec(duration=1.0, settle=0.5)
SEEDS = [0, 1]


def _mean_comfort(params: dict, key: str) -> float:
    runs = [onewheel_mj.run(SHORT.replace(method="skyhook", seed=s,
                                          **{f"controller.{k}": v for k, v in params.items()}))
            for s in SEEDS]
    return float(np.mean([r.comfort[key] for r in runs]))


@pytest.fixture(scope="module")
def on_a_w():
    return tune(SHORT, "skyhook", seeds=SEEDS, budget=4, calibrate_amplitude=False,
                robustness_bandwidth=None, objective="a_w")


def test_tuning_on_a_w_lowers_a_w_on_a_tiny_budget(on_a_w):
    paper, best = on_a_w["paper"], on_a_w["best"]
    assert on_a_w["objective"] == "a_w"
    assert best["objective_value"] < paper["objective_value"]
    # the objective is the runs' Wk-weighted a_w, recomputed on single runs of the best
    assert best["objective_value"] == pytest.approx(_mean_comfort(best["params"], "a_w"),
                                                    rel=1e-12)
    assert best["comfort"]["a_w"] == best["objective_value"]
    # the search ranks by a_w: the best is the lowest a_w of the history
    values = [h["objective_value"] for h in on_a_w["history"]]
    assert best["objective_value"] == min(values) and len(values) == 4


def test_the_other_metrics_are_reported_beside_the_objective(on_a_w):
    best = on_a_w["best"]
    assert best["J"] > 0 and {"susp_defl", "force"} <= set(best["rms"])
    assert {"vdv", "tyre_load_ratio", "susp_travel_used"} <= set(best["comfort"])
    text = format_tune(on_a_w)
    assert text.startswith("tune method skyhook for a_w")
    assert "what a_w does not weigh" in text and "    J " in text and "    a_w " not in text


def test_the_json_names_the_objective_and_a_state_file_is_for_one_objective(tmp_path):
    out, state = tmp_path / "tune.json", tmp_path / "tune.state"
    argv = ["tune", "--method", "skyhook", "--seeds", "1", "--budget", "2", "--duration", "1",
            "--settle", "0.5", "--no-calibration", "--robustness-bandwidth", "2.5",
            "--quiet", "--state", str(state), "--json", str(out)]
    assert main([*argv, "--objective", "vdv"]) == 0
    data = json.loads(out.read_text())
    assert data["objective"] == "vdv" and data["best"]["objective_value"] > 0
    assert data["best"]["objective_value"] == data["best"]["comfort"]["vdv"]
    assert data["robustness"]["best"]["objective_value"] > 0
    with pytest.raises(ParameterError, match="differs in: objective"):
        tune(SHORT, "skyhook", seeds=[0], budget=2, calibrate_amplitude=False, state=state,
             robustness_bandwidth=None, objective="a_w")


def test_j_stays_the_default_objective():
    result = tune(SHORT, "skyhook", seeds=[0], budget=1, calibrate_amplitude=False,
                  robustness_bandwidth=None)
    assert result["objective"] == "J" and "objective_value" not in result["best"]
    assert "a_w" in OBJECTIVES and "tyre_load_static" not in OBJECTIVES
