"""fit, tune and montecarlo: recovery of a known unknown, improvement, resuming, the zero
variation, the target files and input errors. Short runs (1 s recorded after 0.5 s) and two
seeds keep each test to a few seconds; the physics of such short records is not the paper's,
but every claim here is about the machinery, on the simulator's own numbers."""

import json

import pytest

from onewheel_mj.cli import main
from onewheel_mj.experiments.batch import run_seeds
from onewheel_mj.experiments.fit import fit
from onewheel_mj.experiments.fit.ranges import parse_range, parse_unknown, parse_variation
from onewheel_mj.experiments.fit.search import BudgetExhausted, Search
from onewheel_mj.experiments.fit.targets import (
    TargetTable,
    load_targets,
    paper_targets,
    targets_to_dict,
)
from onewheel_mj.experiments.montecarlo import montecarlo
from onewheel_mj.experiments.tune import tune
from onewheel_mj.params import ParameterError
from onewheel_mj.spec import RunSpec

SHORT = RunSpec(duration=1.0, settle=0.5)
TRUE_DEAD_TIME = 0.015


@pytest.fixture(scope="module")
def synthetic():
    """A 5 Hz table of A and B made by the simulator at a 15 ms dead time, on the fit's own
    seeds: with common random numbers the truth is an exact zero of the misfit, so the test
    checks the search, the objective and the stated interval, not the seed noise (1 s records
    on other seeds scatter by ~40%, more than the dead time moves them)."""
    cells = {}
    for method in ("A", "B"):
        spec = SHORT.replace(method=method, **{"actuator.dead_time": TRUE_DEAD_TIME})
        runs = run_seeds(spec, [0, 1])
        cells[method] = {k: sum(r.rms[k] for r in runs) / len(runs)
                         for k in ("body_acc", "body_vel", "body_disp", "susp_defl", "force")}
    return {"syn": TargetTable("syn", 5.0, cells)}


@pytest.fixture(scope="module")
def fitted(synthetic):
    return fit(SHORT, ["actuator.dead_time=5..40ms"], synthetic, seeds=[0, 1], budget=12,
               signals=("body_acc", "body_vel", "susp_defl", "force"))


def test_fit_recovers_a_known_dead_time_within_its_stated_uncertainty(fitted):
    """The true value lies inside the stated profile interval, the best candidate within
    2 ms of it (4 steps of the 0.5 ms grid; 12 evaluations over 35 ms), and the interval
    excludes part of the bounds. Two 1 s records per candidate give a large seed error, so
    the interval is wide here: the slow test below asks for identification."""
    lo, hi = fitted["uncertainty"]["profile"]["unknowns"]["actuator.dead_time"]["interval"]
    assert lo <= TRUE_DEAD_TIME <= hi
    assert hi - lo < 0.040 - 0.005
    assert fitted["best"]["params"]["actuator.dead_time"] == pytest.approx(TRUE_DEAD_TIME,
                                                                           abs=0.002)


@pytest.mark.slow
def test_with_more_data_the_fit_identifies_the_dead_time():
    """4 seeds of 3 s: the profile interval shrinks to at most half the bounds and holds the
    truth, and so does the bootstrap's 16-84 % range (which stays wide: resampling 4 seeds
    of 3 s is a large seed noise)."""
    spec = RunSpec(duration=3.0, settle=1.0)
    cells = {}
    for method in ("A", "B", "C"):
        runs = run_seeds(spec.replace(method=method, **{"actuator.dead_time": TRUE_DEAD_TIME}),
                         [0, 1, 2, 3])
        cells[method] = {k: sum(r.rms[k] for r in runs) / len(runs)
                         for k in ("body_acc", "body_vel", "susp_defl", "force")}
    result = fit(spec, ["actuator.dead_time=5..40ms"], {"syn": TargetTable("syn", 5.0, cells)},
                 seeds=[0, 1, 2, 3], budget=16, signals=("body_acc", "body_vel", "susp_defl",
                                                         "force"), jobs=2)
    entry = result["uncertainty"]["profile"]["unknowns"]["actuator.dead_time"]
    lo, hi = entry["interval"]
    assert lo <= TRUE_DEAD_TIME <= hi
    assert entry["narrow"]  # the profile interval: at most half the bounds
    spread = result["uncertainty"]["bootstrap"]["unknowns"]["actuator.dead_time"]
    assert spread["p16"] <= TRUE_DEAD_TIME <= spread["p84"]


def test_fit_json_has_the_keys_the_issue_names(fitted):
    assert fitted["schema"] == "onewheel-mj/fit" and fitted["version"] == 1
    assert fitted["unknowns"] == {"actuator.dead_time": [0.005, 0.04]}
    assert fitted["fit_on"] == ["syn"]
    assert set(fitted["best"]) >= {"params", "misfit"}
    table = fitted["tables"]["syn"]
    assert set(table["paper"]["B"]) == set(table["paper"]["A"]) >= {"body_acc", "force"}
    assert set(table["model"]["B"]) >= {"body_acc", "body_vel", "susp_defl", "tyre_defl", "J"}
    assert len(fitted["history"]) == 12
    assert min(h["misfit"] for h in fitted["history"]) == fitted["best"]["misfit"]
    json.dumps(fitted)  # JSON-ready


def test_targets_round_trip_through_json_and_csv(tmp_path):
    tables = paper_targets()
    path = tmp_path / "t.json"
    path.write_text(json.dumps(targets_to_dict(tables)))
    assert load_targets(path) == tables
    csv = tmp_path / "t.csv"
    lines = ["table,bandwidth,method,signal,value"] + [
        f"{t.name},{t.bandwidth},{m},{s},{v}" for t in tables.values()
        for m, cells in t.cells.items() for s, v in cells.items()]
    csv.write_text("\n".join(lines) + "\n")
    assert load_targets(csv) == tables


@pytest.mark.parametrize("text, message", [
    ('{"tables": {"9": {"bandwidth": 5, "cells": {"B": {"body_acc": 1}}}}}', "no method A"),
    ('{"tables": {"9": {"bandwidth": 5, "cells": {"A": {"acc": 1}}}}}', "unknown signal"),
    ('{"tables": {"9": {"bandwidth": 5, "cells": {"A": {"J": -1}}}}}', "not a number >= 0"),
    ('[1]', "expected"),
])
def test_bad_target_files_name_the_bad_value(tmp_path, text, message):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(ParameterError, match=message):
        load_targets(path)


def test_ranges_parse_units_and_refuse_the_ambiguous():
    assert parse_range("20..50ms", "x") == pytest.approx((0.020, 0.050))
    assert parse_range("20ms..50ms", "x") == pytest.approx((0.020, 0.050))
    assert parse_range("1e-3..2e-3", "x") == (1e-3, 2e-3)
    for bad in ("20ms..50", "20ms..50mm", "50..20", "20-50", "a..b", "1..2 parsecs"):
        with pytest.raises(ParameterError):
            parse_range(bad, "x")
    v = parse_variation("body_mass=+-10%", RunSpec())
    assert (v.low, v.high) == pytest.approx((0.9 * 46.16, 1.1 * 46.16))
    u = parse_unknown("actuator.dead_time@3=10..40ms", RunSpec())
    assert u.table == "3" and u.value(1 / 3) == pytest.approx(0.020)
    assert parse_unknown("observer_sign=-1,1", RunSpec()).value(0.9) == 1


def test_tune_on_a_tiny_budget_improves_j_over_the_papers_start():
    result = tune(SHORT, "skyhook", seeds=[0, 1], budget=4, calibrate_amplitude=False,
                  robustness_bandwidth=None)
    assert result["paper"]["params"] == {"sky_damping": 250.0}
    assert result["history"][0]["params"] == result["paper"]["params"]
    assert result["best"]["J"] < result["paper"]["J"]


def test_tune_reports_what_j_does_not_weigh_and_a_best_on_a_bound():
    """The paper's and the best entry carry the mean RMS travel, tyre deflection and force
    and the saturated share of their runs (recomputed here from the same runs); a best on a
    bound of its range is named."""
    import numpy as np

    from onewheel_mj.experiments.batch import run_specs
    from onewheel_mj.experiments.tune import at_bounds
    from onewheel_mj.report.fit_tables import format_tune

    result = tune(SHORT, "skyhook", params=["sky_damping=0..250"], seeds=[0, 1], budget=4,
                  calibrate_amplitude=False, robustness_bandwidth=None)
    runs = run_specs([SHORT.replace(method="skyhook", seed=s) for s in (0, 1)])
    assert result["paper"]["rms"]["susp_defl"] == pytest.approx(
        np.mean([r.rms["susp_defl"] for r in runs]), rel=1e-12)
    assert result["paper"]["rms"]["force"] > 0 and 0 <= result["best"]["saturated_fraction"] <= 1
    assert result["best"]["at_bounds"] == at_bounds(result["best"]["params"], [
        parse_unknown("sky_damping=0..250", SHORT)])
    assert at_bounds({"sky_damping": 250.0}, [parse_unknown("sky_damping=0..250", SHORT)]) == [
        "sky_damping"]
    assert at_bounds({"sky_damping": 100.0}, [parse_unknown("sky_damping=0..250", SHORT)]) == []
    text = format_tune(result)
    assert "z1-z2" in text and "saturated" in text


def test_an_interrupted_tuning_resumes_instead_of_restarting(tmp_path):
    state = tmp_path / "tune.state"
    first = tune(SHORT, "skyhook", seeds=[0, 1], budget=3, state=state,
                 calibrate_amplitude=False, robustness_bandwidth=None)
    again = tune(SHORT, "skyhook", seeds=[0, 1], budget=5, state=state,
                 calibrate_amplitude=False, robustness_bandwidth=None)
    assert first["evaluations"] == {"run": 3, "from_state": 0}
    assert again["evaluations"] == {"run": 2, "from_state": 3}
    assert again["history"][:3] == first["history"]
    fresh = tune(SHORT, "skyhook", seeds=[0, 1], budget=5, calibrate_amplitude=False,
                 robustness_bandwidth=None)
    assert fresh["history"] == again["history"]  # the same path as one uninterrupted run


def test_ctrl_c_keeps_every_finished_evaluation(tmp_path):
    state = tmp_path / "s.json"
    calls = []

    def evaluate(candidates):
        if len(calls) == 2:
            raise KeyboardInterrupt
        calls.append(candidates)
        return [{"J": float(c["x"])} for c in candidates]

    search = Search(evaluate, lambda r: r["J"], 10, {"a": 1}, state)
    search([{"x": 1}])
    search([{"x": 2}])
    with pytest.raises(KeyboardInterrupt):
        search([{"x": 3}])
    resumed = Search(evaluate, lambda r: r["J"], 2, {"a": 1}, state)
    assert resumed([{"x": 1}, {"x": 2}]) == [1.0, 2.0]  # answered from the file
    assert resumed.evaluated == 0
    with pytest.raises(BudgetExhausted):
        resumed([{"x": 5}])
    with pytest.raises(ParameterError, match="another search"):
        Search(evaluate, lambda r: r["J"], 2, {"a": 2}, state)


def test_a_zero_variation_is_the_nominal_run():
    """Exact equality: a zero-width range gives the nominal value itself."""
    result = montecarlo(SHORT, "D", ["body_mass=+-0%", "actuator.dead_time=35..35ms"],
                        samples=2, seeds=[0, 1], calibrate_amplitude=False)
    nominal = run_seeds(SHORT.replace(method="D"), [0, 1])
    j = sum(r.rms["J"] for r in nominal) / 2
    assert result["nominal"]["J"] == j
    assert [s["J"] for s in result["samples"]] == [j, j]
    assert result["summary"]["J"]["worst"] == j


@pytest.mark.parametrize("argv, message", [
    (["fit", "--unknowns", "actuator.dead_time=40..5ms"], "LOW above HIGH"),
    (["fit", "--unknowns", "dead=1..2"], "dead"),
    (["fit", "--fit-on", "4"], "no such target table"),
    (["fit", "--unknowns", "g_d@7=0..1"], "no target table '7'"),
    (["fit", "--signals", "speed"], "--signals"),
    (["fit", "--targets", "/nonexistent.json"], "--targets"),
    (["fit", "--json", "/proc/nope/x.json"], "--json"),
    (["fit", "--road-rms", "0.001"], "--road-rms is unused"),
    (["tune", "--method", "B", "--params", "foo=1..2"], "no option 'foo'"),
    (["tune", "--method", "skyhook", "--params", "sky_damping=-5..5"], "sky_damping"),
    (["tune", "--method", "B", "--rig", "fitted", "/nonexistent.json"], "--rig fitted"),
    (["tune", "--method", "B", "--road-rms", "0.001"], "--no-calibration"),
    (["montecarlo", "--method", "D", "--vary", "body_mass=10%"], "LOW..HIGH"),
    (["montecarlo", "--method", "D", "--vary", "body_mass=-10..50"], "body_mass"),
    (["montecarlo", "--method", "Z", "--vary", "body_mass=+-1%"], "'Z'"),
])
def test_bad_input_exits_2_before_any_run(monkeypatch, capsys, argv, message):
    from onewheel_mj.experiments import batch

    def no_run(specs):
        raise AssertionError("a run started before the input was checked")

    monkeypatch.setattr(batch, "run_batch_of", no_run)  # what every study's batch runs
    assert main([*argv, "--quiet", "--jobs", "1"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_tune_runs_on_the_rig_a_fit_wrote(tmp_path, fitted, capsys):
    from onewheel_mj.outputs import write_json

    fit_json, out = tmp_path / "fit.json", tmp_path / "tune.json"
    write_json(fit_json, fitted)
    rc = main(["tune", "--method", "skyhook", "--rig", "fitted", str(fit_json), "--seeds", "1",
               "--budget", "2", "--duration", "1", "--settle", "0.5", "--quiet", "--jobs", "1",
               "--robustness-bandwidth", "2.5", "--json", str(out)])
    assert rc == 0
    data = json.loads(out.read_text())
    dead_time = fitted["best"]["params"]["actuator.dead_time"]
    assert data["spec"]["rig"]["actuator"]["dead_time"] == dead_time
    assert data["rig"] == ["fitted", str(fit_json)] and (tmp_path / "tune.json.state").exists()
    assert set(data["robustness"]) == {"bandwidth", "A", "paper", "best"}


def test_the_command_line_states_the_studies_defaults():
    from onewheel_mj.cli import fit as fit_cli
    from onewheel_mj.cli import fitting
    from onewheel_mj.cli import montecarlo as mc_cli
    from onewheel_mj.cli import tune as tune_cli
    from onewheel_mj.experiments import montecarlo as mc_study
    from onewheel_mj.experiments import tune as tune_study
    from onewheel_mj.experiments.fit import objective, study

    assert fitting.DEFAULT_UNKNOWNS == study.DEFAULT_UNKNOWNS
    assert fitting.DEFAULT_SIGNALS == objective.DEFAULT_SIGNALS
    assert (fit_cli.DEFAULT_SEEDS, fit_cli.DEFAULT_BUDGET, fitting.DEFAULT_FLOOR,
            fit_cli.DEFAULT_PILOT) == (study.DEFAULT_SEEDS, study.DEFAULT_BUDGET,
                                       objective.DEFAULT_FLOOR, objective.DEFAULT_PILOT)
    assert (tune_cli.DEFAULT_SEEDS, tune_cli.DEFAULT_BUDGET) == (
        tune_study.DEFAULT_SEEDS, tune_study.DEFAULT_BUDGET)
    assert (mc_cli.DEFAULT_SAMPLES, mc_cli.DEFAULT_SEEDS) == (
        mc_study.DEFAULT_SAMPLES, mc_study.DEFAULT_SEEDS)


def test_the_ratio_misfit_pairs_each_method_with_a_on_the_same_seeds():
    """Exact: B is half of A on every seed, so its paired ratio is 0.5 with no seed error."""
    import math

    from onewheel_mj.experiments.fit import objective

    targets = {"t": TargetTable("t", 5.0, {"A": {"body_acc": 1.0}, "B": {"body_acc": 0.8}})}
    record = {"cells": {"t": {"A": {"body_acc": [1.0, 2.0]}, "B": {"body_acc": [0.5, 1.0]}}}}
    cells = objective.cells(targets, ["t"], ("body_acc",))
    paired = objective.residuals(record, targets, cells, floor=0.1, ratios=True)
    assert paired[("t", "B", "body_acc")] == (math.log(0.5 / 0.8), 0.1)
    absolute = objective.residuals(record, targets, cells, floor=0.1)
    assert absolute[("t", "B", "body_acc")][0] == math.log(0.75 / 0.8)
    assert paired[("t", "A", "body_acc")] == absolute[("t", "A", "body_acc")]


def test_the_commands_run_with_their_default_jobs_and_write_every_output(tmp_path, capsys):
    """Without --jobs (the default worker count), the JSON on stdout with '-', the figures
    in the chosen format, status lines on stderr: as the other studies."""
    import json

    argv = ["--seeds", "1", "--duration", "1", "--settle", "0.5", "--json", "-"]
    assert main(["tune", "--method", "B", "--budget", "1", *argv,
                 "--state", str(tmp_path / "tune.state"),
                 "--plots", str(tmp_path / "tune"), "--format", "svg"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["schema"] == "onewheel-mj/tune"
    assert "figures written" in err and (tmp_path / "tune" / "tune_history.svg").stat().st_size
    assert main(["montecarlo", "--method", "A", "--vary", "body_mass=+-5%", "--samples", "1",
                 *argv, "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["schema"] == "onewheel-mj/montecarlo"
    assert "written" not in err  # --quiet: no status line (the report is on stderr: --json -)


def test_fixed_sigmas_do_not_forgive_a_candidate_that_hunts_on_one_seed():
    """Eight seeds: a steady candidate (values within 2 % of the target) and one that hunts
    on one seed (a value 20 times the others). With its own seed spread the hunting cell's
    relative sigma is 0.70 and its chi^2 3.0 (log ratio 1.21); with the reference's robust
    sigmas (one outlier of eight does not move a median) its chi^2 is over 1,000. The
    steady candidate's stays under 1."""
    import math

    from onewheel_mj.experiments.fit import objective

    targets = {"t": TargetTable("t", 5.0, {"A": {"body_acc": 1.0}})}
    cells = objective.cells(targets, ["t"], ("body_acc",))
    steady = [1.0, 1.01, 0.99, 1.02, 0.98, 1.0, 1.01, 0.99]
    hunting = steady[:7] + [20.0]

    def record(values):
        return {"cells": {"t": {"A": {"body_acc": values}}}}

    assert objective.robust_relative_se(hunting) == pytest.approx(
        objective.robust_relative_se(steady), rel=0.6)  # MAD: the outlier hardly counts
    sigmas = objective.fixed_sigmas(record(steady), targets, cells)
    assert sigmas[cells[0]] == pytest.approx(
        math.hypot(0.02, objective.robust_relative_se(steady)))
    own = objective.misfit(record(hunting), targets, cells)
    fixed = objective.misfit(record(hunting), targets, cells, sigmas=sigmas)
    assert own < 5.0 < 1000.0 < fixed
    assert objective.misfit(record(steady), targets, cells, sigmas=sigmas) < 1.0


def test_fit_with_fixed_sigmas_runs_its_pilot_once_and_resumes_without_it(
        synthetic, tmp_path):
    """--sigma fixed (the default): the document names the pilot (the reference, the middle
    of the bounds, first) and each cell's sigma (at least the floor); the state holds the
    pilot; a second fit on the same state runs nothing, the pilot included, and gives the
    same sigmas and history."""
    kwargs = dict(seeds=[0, 1], signals=("body_acc", "susp_defl"), budget=4, sigma_pilot=3,
                  state=tmp_path / "fit.state")
    first = fit(SHORT, ["actuator.dead_time=5..40ms"], synthetic, **kwargs)
    assert first["sigma"] == "fixed" and first["reference"]["pilot_size"] == 3
    reference = first["reference"]["params"]
    assert reference["actuator.dead_time"] == pytest.approx(0.0225, abs=0.002)  # on the grid
    assert first["reference"]["pilot"][0] == reference
    assert len(first["reference"]["pilot"]) == 3
    sigmas = first["reference"]["sigmas"]["syn"]
    assert set(sigmas) == {"A", "B"} and all(
        s >= 0.02 for m in sigmas.values() for s in m.values())
    saved = [r["params"] for r in json.loads((tmp_path / "fit.state").read_text())["history"]]
    assert all(p in saved for p in first["reference"]["pilot"])
    again = fit(SHORT, ["actuator.dead_time=5..40ms"], synthetic, **kwargs)
    assert again["evaluations"]["run"] == 0
    assert again["reference"] == first["reference"] and again["history"] == first["history"]


def test_the_pilot_s_median_spread_outvotes_one_noisy_candidate():
    """Three pilot records of one cell: relative spreads ~0.01, ~0.01 and 0.35 (a noisy
    candidate): the median is the quiet ones', so the sigma stays near the floor's
    sqrt(0.02^2 + 0.01^2), where the noisy one alone would give 0.35."""
    import math

    from onewheel_mj.experiments.fit import objective

    targets = {"t": TargetTable("t", 5.0, {"A": {"body_acc": 1.0}})}
    cells = objective.cells(targets, ["t"], ("body_acc",))

    def record(values):
        return {"cells": {"t": {"A": {"body_acc": values}}}}

    quiet = record([1.0, 1.03, 0.97, 1.02, 0.98, 1.0, 1.03, 0.97])
    noisy = record([1.0, 2.0, 0.3, 1.7, 0.4, 1.0, 2.0, 0.3])
    s_quiet = objective.robust_relative_se(quiet["cells"]["t"]["A"]["body_acc"])
    median = objective.fixed_sigmas([quiet, quiet, noisy], targets, cells)[cells[0]]
    alone = objective.fixed_sigmas(noisy, targets, cells)[cells[0]]
    assert median == pytest.approx(math.hypot(0.02, s_quiet))
    assert alone > 10 * median


def test_fit_refuses_an_unknown_sigma_and_a_pilot_it_would_not_use():
    with pytest.raises(ParameterError, match="--sigma 'own'"):
        fit(SHORT, ["actuator.dead_time=5..40ms"], sigma="own")
    with pytest.raises(ParameterError, match="--sigma-pilot must be an integer"):
        fit(SHORT, ["actuator.dead_time=5..40ms"], sigma_pilot=0)
    with pytest.raises(ParameterError, match="--sigma-pilot is used by --sigma fixed only"):
        fit(SHORT, ["actuator.dead_time=5..40ms"], sigma="candidate", sigma_pilot=4)


def test_cma_resumes_from_the_state_file_on_the_path_of_an_uninterrupted_run(
        synthetic, tmp_path):
    """CMA-ES (one unknown: cma's padded second coordinate) stopped at 8 evaluations and
    given 16 with the same state file walks the path of one 16-evaluation run, exactly:
    the saved 8 are answered from the file, and the optimiser's own random state does not
    depend on which evaluations ran."""
    pytest.importorskip("cma", reason="the fit extra (pip install 'onewheel-mj[fit]')")
    kwargs = dict(seeds=[0, 1], signals=("body_acc", "susp_defl"), optimizer="cma",
                  sigma="candidate")  # no reference candidate in the state (tested below)
    state = tmp_path / "cma.state"
    first = fit(SHORT, ["actuator.dead_time=5..40ms"], synthetic, budget=8, state=state,
                **kwargs)
    again = fit(SHORT, ["actuator.dead_time=5..40ms"], synthetic, budget=16, state=state,
                **kwargs)
    fresh = fit(SHORT, ["actuator.dead_time=5..40ms"], synthetic, budget=16, **kwargs)
    assert again["evaluations"] == {"run": 8, "from_state": 8}
    assert again["history"][:8] == first["history"]
    assert fresh["history"] == again["history"]
    assert fresh["best"]["misfit"] <= first["best"]["misfit"]


def test_cma_starts_at_the_start_point_with_its_step(synthetic):
    """--start with a small --cma-step: CMA-ES's first generation lies around the start (a
    30 ms dead time; the middle of the bounds is 22.5 ms), within a few steps of it, and
    the result names where it started."""
    pytest.importorskip("cma", reason="the fit extra (pip install 'onewheel-mj[fit]')")
    result = fit(SHORT, ["actuator.dead_time=5..40ms"], synthetic, seeds=[0], budget=8,
                 signals=("body_acc",), optimizer="cma", sigma="candidate",
                 start={"actuator.dead_time": 0.030}, cma_step=0.02)
    dead_times = [r["params"]["actuator.dead_time"] for r in result["history"]]
    assert dead_times[0] == 0.030  # the start itself first: CMA-ES never samples its mean
    assert all(abs(d - 0.030) <= 4 * 0.02 * 0.035 + 0.002 for d in dead_times), dead_times
    assert result["start"] == {"actuator.dead_time": 0.030} and result["cma_step"] == 0.02


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"start": {}, "unknowns": ["actuator.dead_time=5..20ms"]},
     "--start has no value for the unknown actuator.dead_time, and its nominal 0.035 is "
     "outside"),
    ({"start": {"actuator.dead_time": 0.05}}, r"--start actuator.dead_time=0.05 is outside"),
    ({"start": {"actuator.dead_time": 0.02, "road_rms": 0.0015}},
     "--start sets road_rms, not among the --unknowns"),
    ({"cma_step": 0.1}, "--cma-step is used by --optimizer cma only"),
    ({"cma_step": 0.0, "optimizer": "cma"}, r"--cma-step must be a number in \(0, 1\]"),
])
def test_a_bad_start_or_step_is_refused_before_any_run(kwargs, message):
    unknowns = kwargs.pop("unknowns", ["actuator.dead_time=5..40ms"])
    with pytest.raises(ParameterError, match=message):
        fit(SHORT, unknowns, **kwargs)


def test_an_unknown_the_start_does_not_name_starts_at_its_nominal(synthetic):
    """A restart that adds an unknown: Nelder-Mead's first vertex is the start's dead time
    and the road RMS of the spec (the calibrated 1.43 mm)."""
    result = fit(SHORT, ["actuator.dead_time=5..40ms", "road_rms=1..2mm"], synthetic,
                 seeds=[0], budget=1, signals=("body_acc",), optimizer="nelder-mead",
                 sigma="candidate", start={"actuator.dead_time": 0.020})
    assert result["start"] == {"actuator.dead_time": 0.020,
                               "road_rms": SHORT.excitation.road_rms}
    assert result["history"][0]["params"] == result["start"]


def test_fit_starts_from_a_fit_s_json_on_the_command_line(tmp_path, fitted, capsys):
    """--start FIT.json takes the earlier fit's best parameters; a file that is not a fit's
    JSON exits 2 in one line naming it."""
    earlier = tmp_path / "earlier.json"
    earlier.write_text(json.dumps(fitted))
    out = tmp_path / "again.json"
    code = main(["fit", "--unknowns", "actuator.dead_time=5..40ms", "--optimizer",
                 "nelder-mead", "--budget", "2", "--seeds", "1", "--duration", "1",
                 "--settle", "0.5", "--signals", "body_acc", "--sigma", "candidate",
                 "--start", str(earlier), "--json", str(out), "--quiet"])
    assert code == 0
    result = json.loads(out.read_text())
    assert result["start"] == {"actuator.dead_time": fitted["best"]["params"][
        "actuator.dead_time"]}
    assert result["history"][0]["params"] == result["start"]  # Nelder-Mead's first vertex
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    code = main(["fit", "--start", str(bad), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--start" in err[0] and "bad.json" in err[0]


def test_the_minimised_profile_of_one_unknown_holds_the_truth(synthetic):
    """--profile-budget with one unknown: each of the 12 bin centres is run once (nothing to
    minimise), the profile says so, and its interpolated interval holds the true dead time
    with its parabolic minimum within one bin (35 ms / 12) of it."""
    result = fit(SHORT, ["actuator.dead_time=5..40ms"], synthetic, seeds=[0, 1], budget=4,
                 signals=("body_acc", "body_vel", "susp_defl", "force"), profile_budget=1)
    entry = result["uncertainty"]["profile"]["unknowns"]["actuator.dead_time"]
    assert entry["by"] == "minimisation" and entry["evaluations"] == [1] * 12
    lo, hi = entry["interval"]
    assert lo <= TRUE_DEAD_TIME <= hi
    assert entry["minimum"] == pytest.approx(TRUE_DEAD_TIME, abs=0.035 / 12)


def test_a_profile_budget_too_small_for_the_other_unknowns_exits_2_before_any_run(capsys):
    code = main(["fit", "--unknowns", "actuator.dead_time=5..40ms", "road_rms=1..2mm",
                 "--profile-budget", "2", "--seeds", "1", "--duration", "1", "--quiet"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--profile-budget 2: at least 4" in err[0]


def test_fit_posterior_reports_an_interval_and_draws_a_corner_plot(synthetic, tmp_path,
                                                                  capsys):
    """--posterior on 12 evaluations of one unknown: the posterior's 2.5-97.5 % range holds
    the true dead time, the report has its line and --plots writes the corner plot."""
    pytest.importorskip("emcee", reason="the fit extra (pip install 'onewheel-mj[fit]')")
    result = fit(SHORT, ["actuator.dead_time=5..40ms"], synthetic, seeds=[0, 1], budget=12,
                 signals=("body_acc", "body_vel", "susp_defl", "force"), posterior=True)
    q = result["uncertainty"]["posterior"]["unknowns"]["actuator.dead_time"]
    assert q["p2.5"] <= TRUE_DEAD_TIME <= q["p97.5"]
    from onewheel_mj.report import fit_plots
    from onewheel_mj.report.fit_tables import format_fit

    points = result["uncertainty"]["posterior"]["surrogate"]["points"]
    assert 10 <= points <= 12  # the finite evaluations with chi^2 > 0 (the truth's is 0)
    assert (f"posterior (emcee on a Gaussian-process surrogate of {points} evaluations"
            in format_fit(result))
    written = fit_plots.fit_figures(tmp_path, result)
    assert (tmp_path / "fit_posterior.png") in written
    assert (tmp_path / "fit_posterior.png").stat().st_size > 0


@pytest.mark.parametrize("module, argv", [
    ("cma", ["fit", "--optimizer", "cma"]),
    ("emcee", ["fit", "--posterior"]),
    ("sklearn", ["fit", "--posterior"]),
    ("SALib", ["sensitivity"]),
])
def test_a_missing_fit_extra_exits_2_in_one_line_naming_the_extra(module, argv, monkeypatch,
                                                                   capsys):
    """Each command that needs the fit extra, with its package hidden: exit 2 and one line
    that says which extra to install, before any run."""
    import sys

    from onewheel_mj.experiments.fit import objective

    for name in [m for m in sys.modules if m == module or m.startswith(module + ".")] + [
            module]:  # 'import module' and 'from module.sub import x' raise ImportError
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.setattr(objective, "run_groups", lambda *a, **k: pytest.fail("a run started"))
    code = main([*argv, "--unknowns", "actuator.dead_time=5..40ms", "--seeds", "1",
                 "--duration", "1", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and "pip install 'onewheel-mj[fit]'" in err[0]


def test_an_integer_range_unknown_is_checked_at_the_integers_it_runs():
    """``order@2=1..8`` holds an integer: its bounds are checked as the integers 1 and 8
    (they were checked as 1.0 and 8.0, which the Butterworth shape refuses)."""
    from onewheel_mj.experiments.fit.study import check_unknowns
    from onewheel_mj.spec.builder import spec_from_kwargs

    spec = spec_from_kwargs(shape="butterworth")
    unknowns = check_unknowns(["order@2=1..8"], spec, paper_targets())
    assert unknowns[0].integer and unknowns[0].value(0.0) == 1 and unknowns[0].value(1.0) == 8
    assert isinstance(unknowns[0].value(0.3), int)


def test_a_diverging_candidate_costs_only_its_own_runs(monkeypatch):
    """One call for the whole batch: a candidate whose run diverges gets its error and the
    others keep their cells, the same as run alone; no run is repeated (the batch was rerun
    candidate by candidate before)."""
    from dataclasses import replace as dc_replace

    from onewheel_mj.backends.base import Divergence
    from onewheel_mj.experiments import batch
    from onewheel_mj.experiments.fit import objective

    spec = RunSpec(duration=0.5, settle=0.2)
    targets = {"2": paper_targets()["2"]}
    unknowns = [parse_unknown("actuator.dead_time=10..40ms", spec)]
    bad, good = {unknowns[0].name: 0.030}, {unknowns[0].name: 0.020}
    real, ran = batch.run_batch_of, []

    def marking(specs):
        ran.extend(specs)
        out = real(specs)
        return [dc_replace(r, divergence=Divergence(0.1, "z1", 1e9, "test"))
                if s.rig.actuator.dead_time == 0.030 and s.method == "C" else r
                for s, r in zip(specs, out, strict=True)]

    monkeypatch.setattr(batch, "run_batch_of", marking)
    records = objective.run_candidates(spec, targets, unknowns, [0, 1], [bad, good])
    assert len(ran) == 2 * 4 * 2  # two candidates, four methods, two seeds: once each
    assert "error" in records[0] and "method C" in records[0]["error"]
    alone = objective.run_candidates(spec, targets, unknowns, [0, 1], [good])[0]
    assert records[1] == alone
    with pytest.raises(batch.StudyFailed):
        objective.run_candidates(spec, targets, unknowns, [0, 1], [bad])


def test_median_sigmas_take_the_median_relative_spread_over_the_candidates():
    """Three candidates' per-seed cells: the sigma is sqrt(floor^2 + median(se/mean)^2),
    the median over the candidates (a candidate of zero mean is left out)."""
    import math

    from onewheel_mj.experiments.fit import objective

    cell = ("t", "B", "body_acc")
    records = [{"cells": {"t": {"B": {"body_acc": v}}}}
               for v in ([1.0, 1.0], [1.0, 3.0], [2.0, 4.0], [0.0, 0.0])]
    rel = sorted([0.0, 1.0 / 2.0, 1.0 / 3.0])  # se/mean: 0, 1/2, 1/3 (ddof 1, 2 seeds)
    sigma = objective.median_sigmas(records, [cell], floor=0.02)[cell]
    assert sigma == pytest.approx(math.sqrt(0.02 ** 2 + rel[1] ** 2))


def test_unknowns_round_trip_through_their_bounds_two_integer_choices_included():
    """A state's ``unknowns`` parse back to the same unknowns: ``observer_sign=-1,1`` (two
    integer choices, written ``[-1, 1]``) stays two choices, not the range -1..1 whose
    middle is 0 (a fit's pilot was then not found again in its own state)."""
    from onewheel_mj.experiments.fit.ranges import parse_unknown, unknowns_from_bounds

    spec = RunSpec().replace(shape="butterworth")
    texts = ["order@2=1..8", "controller.observer_sign=-1,1", "order=1,2",
             "controller.consequents=abs,signed", "road_rms=1..2mm"]
    unknowns = [parse_unknown(t, spec) for t in texts]
    back = unknowns_from_bounds({u.name: u.bounds() for u in unknowns}, spec)
    assert [(u.name, u.choices, u.low, u.high) for u in back] == [
        (u.name, u.choices, u.low, u.high) for u in unknowns]
    assert back[1].value(0.5) == 1  # a sign, never 0


def test_dof_counts_numeric_unknowns_integer_ranges_included():
    """chi^2/dof divides by the cells less the numeric unknowns: a filter's order (an
    integer range) is fitted like a float and counts; a choice among named values does
    not. The fit, fit_finding.py and fit_pool.py all use this one count (the scripts once
    counted the float values only, so their chi^2/dof was lower than the fit's)."""
    from onewheel_mj.experiments.fit import objective
    from onewheel_mj.experiments.fit.ranges import parse_unknown
    from onewheel_mj.spec import RunSpec

    spec = RunSpec()
    unknowns = [parse_unknown(text, spec) for text in (
        "actuator.dead_time=5..40ms", "order@2=1..8", "controller.consequents=paper,constant")]
    assert [u.numeric for u in unknowns] == [True, True, False]
    assert objective.dof(38, unknowns) == 36
