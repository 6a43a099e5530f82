"""onewheel sensitivity: the Morris screen finds an inert field inert and a strong one
strong, Sobol runs on the survivors only, and the command writes its outputs and refuses
bad input before any run. Short runs (1 s after 0.5 s), two seeds, a synthetic table of A
and B at 5 Hz: the claims are about the screen, on the simulator's own numbers."""

import json
import math

import pytest

from onewheel_mj.cli import main
from onewheel_mj.experiments.fit.targets import TargetTable, targets_to_dict
from onewheel_mj.spec import RunSpec

pytest.importorskip("SALib", reason="the fit extra (pip install 'onewheel-mj[fit]')")

SHORT = RunSpec(duration=1.0, settle=0.5)
CELLS = {"A": {"body_acc": 0.8, "susp_defl": 0.003},
         "B": {"body_acc": 0.6, "susp_defl": 0.003, "force": 20.0}}
TARGETS = {"syn": TargetTable("syn", 5.0, CELLS)}
UNKNOWNS = ["actuator.dead_time=5..40ms", "road_rms=1..2mm", "model.susp_travel=0.2..0.5"]


@pytest.fixture(scope="module")
def screen():
    from onewheel_mj.experiments.sensitivity import sensitivity

    return sensitivity(SHORT, UNKNOWNS, TARGETS, seeds=[0, 1], trajectories=3,
                       sobol_samples=4)


def test_morris_finds_the_far_bump_stop_inert_and_the_amplitude_strong(screen):
    """Exact zeros: bump stops 0.2-0.5 m away are never reached (the travel is
    millimetres), and the passive method A has no actuator, so on common random numbers
    neither moves a cell at all. The amplitude: mu* is the mean slope of log RMS z1'' of A
    per unit of the bounds, so for this monotone response it is close to the end-to-end
    change log(RMS at 2 mm / RMS at 1 mm), run here (about 1.0, more than ln 2: the
    stiffer spring beyond the soft zone makes the rig superlinear); within 20 %, the
    curvature between the grid's levels. The dead time moves B's ratio to A by more than
    the threshold (the sweep of docs/reproducing.md: B/A from 0.71 to 1.11 over 5-35 ms)."""
    from onewheel_mj.experiments.batch import run_seeds

    morris = screen["morris"]
    indices = morris["indices"]
    assert morris["inert"] == ["model.susp_travel"]
    assert morris["survivors"] == ["actuator.dead_time", "road_rms"]
    for output in indices.values():
        assert output["model.susp_travel"]["mu_star"] == 0.0
    for name in ("syn A body_acc", "syn A susp_defl"):
        assert indices[name]["actuator.dead_time"]["mu_star"] == 0.0
    ends = [sum(r.rms["body_acc"] for r in run_seeds(
        SHORT.replace(**{"excitation.road_rms": v}), [0, 1])) for v in (0.001, 0.002)]
    assert indices["syn A body_acc"]["road_rms"]["mu_star"] == pytest.approx(
        math.log(ends[1] / ends[0]), rel=0.2)
    assert indices["syn B/A body_acc"]["actuator.dead_time"]["mu_star"] > 0.1
    assert morris["evaluations"] == 3 * (3 + 1)
    assert {o["name"] for o in screen["outputs"]} >= {"syn B/A body_acc", "misfit"}


def test_the_reach_brackets_what_was_run_and_flags_an_unreached_target(screen):
    """Per cell and ratio: the lowest and highest value over the evaluations and the
    target (B/A's is the ratio of the targets); 'reached' exactly when the target lies
    between them, and the report lists exactly the unreached ones."""
    from onewheel_mj.report.sensitivity_tables import format_sensitivity

    reach = screen["morris"]["reach"]
    assert set(reach) == {o["name"] for o in screen["outputs"] if o["kind"] != "misfit"}
    for entry in reach.values():
        assert entry["low"] <= entry["high"]
        assert entry["reached"] == (entry["low"] <= entry["target"] <= entry["high"])
    assert reach["syn B/A body_acc"]["target"] == pytest.approx(0.6 / 0.8)
    text = format_sensitivity(screen)
    for name, entry in reach.items():
        assert (f"  {name}: " in text) == (not entry["reached"])


def test_sobol_runs_on_the_survivors_only_with_intervals(screen):
    """Saltelli's sampling over the two survivors: samples x (2 + 2) evaluations, the inert
    field held at the middle of its bounds; every index has a half-width >= 0 (four base
    samples give wide ones, which is what the half-width says)."""
    sobol = screen["sobol"]
    assert sobol["unknowns"] == ["actuator.dead_time", "road_rms"]
    assert sobol["evaluations"] == 4 * (2 + 2)
    assert sobol["fixed"] == {"model.susp_travel": 0.35}
    entry = sobol["indices"]["syn A body_acc"]
    assert set(entry) == {"actuator.dead_time", "road_rms"}
    assert all(v["ST_conf"] >= 0 and v["S1_conf"] >= 0 for v in entry.values())
    assert entry["actuator.dead_time"]["ST"] == 0.0  # A does not see the dead time


def test_the_command_writes_json_and_heat_maps(tmp_path, capsys):
    targets = tmp_path / "t.json"
    targets.write_text(json.dumps(targets_to_dict(TARGETS)))
    out = tmp_path / "s.json"
    rc = main(["sensitivity", "--targets", str(targets), "--unknowns",
               "actuator.dead_time=5..40ms", "model.susp_travel=0.2..0.5", "--seeds", "1",
               "--duration", "1", "--settle", "0.5", "--trajectories", "2",
               "--sobol-samples", "2", "--quiet", "--jobs", "1", "--json", str(out),
               "--plots", str(tmp_path / "plots")])
    assert rc == 0
    data = json.loads(out.read_text())
    assert data["schema"] == "onewheel-mj/sensitivity"
    assert data["morris"]["inert"] == ["model.susp_travel"]
    assert (tmp_path / "plots" / "sensitivity_morris.png").stat().st_size
    assert (tmp_path / "plots" / "sensitivity_sobol.png").stat().st_size
    assert "inert: model.susp_travel" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["--sobol-samples", "3"], "power of 2"),
    (["--levels", "3"], "--levels"),
    (["--trajectories", "1"], "--trajectories"),
    (["--unknowns", "dead=1..2"], "dead"),
    (["--tables", "9"], "no such target table"),
    (["--option", "no_such_option=1"], "no_such_option"),  # was taken and ignored
])
def test_bad_input_exits_2_before_any_run(monkeypatch, capsys, argv, message):
    from onewheel_mj.experiments import batch

    def no_run(specs):
        raise AssertionError("a run started before the input was checked")

    monkeypatch.setattr(batch, "run_batch_of", no_run)
    assert main(["sensitivity", *argv, "--quiet", "--jobs", "1"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_the_command_line_states_the_studys_defaults():
    from onewheel_mj.cli import sensitivity as cli
    from onewheel_mj.experiments import sensitivity as study

    assert (cli.DEFAULT_SEEDS, cli.DEFAULT_TRAJECTORIES, cli.DEFAULT_LEVELS,
            cli.DEFAULT_SOBOL_SAMPLES, cli.DEFAULT_THRESHOLD) == (
        study.DEFAULT_SEEDS, study.DEFAULT_TRAJECTORIES, study.DEFAULT_LEVELS,
        study.DEFAULT_SOBOL_SAMPLES, study.DEFAULT_THRESHOLD)


def test_a_valve_that_never_opens_is_floored_not_dropped():
    """A dead band wider than every command (up to 10 V, the valve's limit) gives B no
    force at all: the force cell's log is that of ZERO_FLOOR times its target, the
    evaluations so floored are counted, and the force keeps its indices (the dead band
    moves it), where before a single zero left the cell without any."""
    from onewheel_mj.experiments.sensitivity import ZERO_FLOOR, output_values, sensitivity

    screen = sensitivity(SHORT, ["actuator.dead_band=0..20"], TARGETS, seeds=[0],
                         trajectories=2, sobol_samples=0)
    morris = screen["morris"]
    assert morris["floored"].get("syn B force", 0) >= 1
    assert morris["indices"]["syn B force"]["actuator.dead_band"]["mu_star"] > 1.0
    outputs = [o for o in screen["outputs"] if o["name"] == "syn B force"]
    record = {"cells": {"syn": {"B": {"force": [0.0]}}}}
    floored: list = []
    value, = output_values(record, outputs, TARGETS, [], 0.02, False, floored)
    assert value == pytest.approx(math.log(ZERO_FLOOR * 20.0)) and floored == ["syn B force"]


def test_the_ratios_between_methods_are_outputs_and_the_compensator_moves_only_c_over_b():
    """C/B and D/C of each signal are outputs (what the compensator and the observer add):
    the compensator's lead ratio moves C/B of z1'' and leaves B/A exactly unmoved (B has no
    compensator), on common random numbers."""
    from onewheel_mj.experiments.sensitivity import sensitivity

    cells = {m: {"body_acc": v, "force": f} for m, v, f in
             (("A", 0.8, 0.0), ("B", 0.6, 20.0), ("C", 0.6, 22.0), ("D", 0.6, 24.0))}
    targets = {"syn": TargetTable("syn", 5.0, {m: {k: v for k, v in c.items() if v}
                                               for m, c in cells.items()})}
    screen = sensitivity(SHORT, ["controller.lead_ratio=1..10"], targets, seeds=[0],
                         trajectories=2, sobol_samples=0)
    names = {o["name"] for o in screen["outputs"]}
    assert {"syn C/B body_acc", "syn C/B force", "syn D/C body_acc", "syn D/C force"} <= names
    indices = screen["morris"]["indices"]
    assert indices["syn C/B body_acc"]["controller.lead_ratio"]["mu_star"] > 0.02
    assert indices["syn B/A body_acc"]["controller.lead_ratio"]["mu_star"] == 0.0
