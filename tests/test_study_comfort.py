"""Ride comfort and road holding in the studies (issue 23): every study's per-seed comfort
values are the runs' own (RunResult.comfort, recomputed here on single runs of the same
seeds), the means and paired ratios are those of the per-seed values, the JSON carries them
per run and in its summary, and the printed tables show them."""

import json

import numpy as np
import pytest

import onewheel_mj
from onewheel_mj.cli import main
from onewheel_mj.comfort import COMFORT_KEYS
from onewheel_mj.experiments.compare import compare
from onewheel_mj.experiments.montecarlo import montecarlo
from onewheel_mj.experiments.reproduce import reproduce
from onewheel_mj.experiments.ride import RATIO_KEYS, TABLE_KEYS
from onewheel_mj.experiments.sweep import sweep
from onewheel_mj.report.documents import reproduce_document
from onewheel_mj.report.tables import format_sweep, reproduce_report
from onewheel_mj.spec import RunSpec

SHORT = RunSpec(duration=2.0, settle=0.5)
SEEDS = [0, 1]


@pytest.fixture(scope="module")
def reproduced():
    return reproduce(SHORT, [5.0], SEEDS, ["A", "D"], amplitude="given")


@pytest.fixture(scope="module")
def single_runs():
    """Each method's runs one by one (not through the study's batches)."""
    return {m: [onewheel_mj.run(SHORT.replace(method=m, seed=s)).comfort for s in SEEDS]
            for m in ("A", "D")}


def test_reproduce_keeps_each_runs_own_comfort_values_per_seed(reproduced, single_runs):
    """Exact: the same seed gives the same bits, in a batch or alone."""
    for m in ("A", "D"):
        per_seed = reproduced["5.0"][m]["per_seed"]["comfort"]
        assert set(per_seed) == set(COMFORT_KEYS)
        for key in COMFORT_KEYS:
            assert per_seed[key] == [c[key] for c in single_runs[m]], (m, key)
    assert single_runs["D"][0]["a_w"] != single_runs["A"][0]["a_w"]  # they are told apart


def test_reproduce_comfort_means_and_paired_ratios_are_the_per_seed_ones(reproduced,
                                                                          single_runs):
    d = reproduced["5.0"]["D"]["comfort"]
    for key in TABLE_KEYS:
        ours = [c[key] for c in single_runs["D"]]
        assert d["mean"][key] == pytest.approx(np.mean(ours), rel=1e-12)
        assert d["sd"][key] == pytest.approx(np.std(ours, ddof=1), rel=1e-12, abs=1e-300)
    for key in RATIO_KEYS:
        ratios = [c[key] / a[key] for c, a in zip(single_runs["D"], single_runs["A"],
                                                  strict=True)]
        assert d["ratio_to_A"][key]["mean"] == pytest.approx(np.mean(ratios), rel=1e-12)
    a = reproduced["5.0"]["A"]["comfort"]
    assert a["ratio_to_A"]["a_w"] == {"mean": 1.0, "stderr": 0.0}
    assert a["mean"]["susp_travel_ratio"] is None  # no bump stops


def test_the_reproduce_document_has_comfort_per_run_and_in_its_summary(reproduced,
                                                                      single_runs):
    doc = reproduce_document(reproduced)
    runs = [r for r in doc["runs"] if r["method"] == "D"]
    assert [r["values"]["a_w"] for r in runs] == [c["a_w"] for c in single_runs["D"]]
    row = next(r for r in doc["summary"] if r["method"] == "D")
    assert row["mean"]["vdv"] == pytest.approx(np.mean([c["vdv"] for c in single_runs["D"]]),
                                               rel=1e-12)
    assert row["mean"]["susp_travel_ratio"] is None


def test_the_reproduce_table_prints_the_comfort_block(reproduced):
    text = reproduce_report(reproduced)
    block = text[text.index("ride comfort, road holding"):]
    a_w = next(line for line in block.splitlines() if line.startswith("a_w "))
    means = [reproduced["5.0"][m]["comfort"]["mean"]["a_w"] for m in ("A", "D")]
    assert a_w.split()[2:] == [f"{v:.4g}" for v in means]
    ratio = block[block.index("ratio to A"):].splitlines()[1].split()
    assert ratio == ["a_w", "1.000",
                     f"{reproduced['5.0']['D']['comfort']['ratio_to_A']['a_w']['mean']:.3f}"]


def test_a_sweep_row_carries_comfort_per_method_and_prints_a_line_each():
    result = sweep(SHORT, "susp_damping", [300.0, 500.0], ["A"], SEEDS)
    rows = result["rows"]
    for row in rows:
        per_seed = row["per_seed"]["A"]["comfort"]["a_w"]
        assert row["comfort"]["A"]["mean"]["a_w"] == pytest.approx(np.mean(per_seed),
                                                                   rel=1e-12)
    # the passive rig's weighted acceleration depends on its damping
    assert rows[0]["comfort"]["A"]["mean"]["a_w"] != rows[1]["comfort"]["A"]["mean"]["a_w"]
    lines = format_sweep(result).splitlines()
    block = lines[lines.index(next(x for x in lines if x.startswith("ride comfort"))):]
    assert [line.split()[:3] for line in block[3:]] == [
        ["300", "A", f"{rows[0]['comfort']['A']['mean']['a_w']:.4g}"],
        ["500", "A", f"{rows[1]['comfort']['A']['mean']['a_w']:.4g}"]]


def test_compare_entries_carry_comfort_with_the_paired_ratio_on_the_same_variant():
    result = compare(SHORT, methods=["A", "D"], levels=[], seeds=SEEDS)
    by = {(e["name"], e["method"]): e for e in result["variants"]}
    for (name, _method), entry in by.items():
        ours = entry["per_seed"]["comfort"]["a_w"]
        ref = by[(name, "A")]["per_seed"]["comfort"]["a_w"]
        assert entry["comfort"]["ratio_to_A"]["a_w"]["mean"] == pytest.approx(
            np.mean(np.divide(ours, ref)), rel=1e-12)
    from onewheel_mj.report.compare_tables import format_compare

    assert "ride comfort, road holding" in format_compare(result)


def test_montecarlo_keeps_a_w_per_sample_and_a_zero_variation_is_the_nominal_one(
        single_runs):
    result = montecarlo(SHORT, "D", ["body_mass=+-0%"], samples=2, seeds=SEEDS,
                        calibrate_amplitude=False)
    a_w = np.mean([c["a_w"] for c in single_runs["D"]])
    ratio = a_w / np.mean([c["a_w"] for c in single_runs["A"]])
    assert result["nominal"]["a_w"] == pytest.approx(a_w, rel=1e-12)
    assert [s["a_w_ratio_to_passive"] for s in result["samples"]] == [
        result["nominal"]["a_w_ratio_to_passive"]] * 2
    assert result["nominal"]["a_w_ratio_to_passive"] == pytest.approx(ratio, rel=1e-12)
    assert result["summary"]["a_w"]["worst"] == result["nominal"]["a_w"]


def test_the_run_document_has_the_comfort_values(tmp_path):
    path = tmp_path / "run.json"
    assert main(["run", "--method", "D", "--duration", "2", "--settle", "0.5", "--quiet",
                 "--json", str(path)]) == 0
    doc = json.loads(path.read_text())
    expected = onewheel_mj.run(SHORT.replace(method="D")).comfort
    assert doc["runs"][0]["values"]["a_w"] == expected["a_w"]
    assert doc["summary"][0]["mean"]["tyre_load_ratio"] == expected["tyre_load_ratio"]


def test_the_comfort_block_widens_a_column_to_a_plug_ins_name(reproduced):
    """As the RMS table above it: 'module:Class' does not run into the column before it."""
    from onewheel_mj.report.comfort_tables import comfort_block, comfort_rows

    name = "mycontrol:DeadZoneSkyhook"
    comfort = {"A": reproduced["5.0"]["A"]["comfort"], name: reproduced["5.0"]["D"]["comfort"]}
    lines = comfort_block(["A", name], comfort).splitlines()
    assert lines[1].split() == ["unit", "A", name]
    assert len(lines[2].split()) == 4  # a_w, its unit and two values
    rows = comfort_rows([("5", name, comfort[name])], "bandwidth").splitlines()
    assert rows[1].split()[:2] == ["bandwidth", "method"] and rows[3].split()[1] == name
