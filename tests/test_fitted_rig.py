"""--rig fitted FILE on every study that runs a rig (reproduce, sweep, compare, montecarlo,
tune): the fit's spec fields reach the spec, its controller options the options, a field of
one table only that table's bandwidth, and a fitted amplitude is not calibrated over. The
studies' plans are replaced by a recorder (the CLI's wiring is under test, not the
studies), but for one real reproduce on short records."""

import json

import pytest

from onewheel_mj.cli import main
from onewheel_mj.outputs import write_json

PARAMS = {"actuator.dead_time": 0.012, "controller.output_gain": 1.7, "road_rms": 0.0016,
          "actuator.dead_band@3": 0.04}


@pytest.fixture()
def rig_file(tmp_path):
    path = tmp_path / "rig.json"
    write_json(path, {"schema": "onewheel-mj/fit", "version": 1,
                      "best": {"params": PARAMS, "misfit": 1.0},
                      "tables": {"2": {"bandwidth": 5.0}, "3": {"bandwidth": 2.5}}})
    return str(path)


def _record(monkeypatch, name):
    """Replace the registered study's plan by a recorder of its arguments."""
    from onewheel_mj.experiments.study import get

    calls = []

    def fake(spec, **kwargs):
        calls.append((spec, kwargs))
        raise SystemExit(0)

    monkeypatch.setattr(get(name), "plan", fake)
    return calls


SHORT = ["--seeds", "1", "--duration", "1", "--settle", "0.5", "--quiet"]


@pytest.mark.parametrize("argv, calibrate", [
    (["sweep", "--param", "body_mass", "--values", "40", "46"], None),
    (["compare"], None),
    (["montecarlo", "--method", "B", "--vary", "body_mass=+-5%"], "calibrate_amplitude"),
    (["tune", "--method", "B", "--params", "s_max=1..10"], "calibrate_amplitude"),
])
def test_each_study_runs_the_fitted_rig(argv, calibrate, rig_file, monkeypatch):
    """At 5 Hz: the dead time and the amplitude on the spec, the gain among the options,
    the Table 3 dead band left out, and no calibration over the fitted amplitude."""
    calls = _record(monkeypatch, argv[0])
    with pytest.raises(SystemExit):
        main([*argv, "--rig", "fitted", rig_file, *SHORT])
    spec, kwargs = calls[0]
    assert spec.rig.actuator.dead_time == 0.012 and spec.excitation.road_rms == 0.0016
    assert spec.rig.actuator.dead_band == 0.0  # Table 3's only
    assert kwargs["options"]["output_gain"] == 1.7
    if calibrate is not None:
        assert kwargs[calibrate] is False


def test_reproduce_runs_the_fitted_rig_with_its_own_amplitude(rig_file, tmp_path):
    """A real reproduce of A and B on one short seed: the amplitude is the fit's at both
    bandwidths (protocol "given", no calibration), the dead time on the spec."""
    out = tmp_path / "r.json"
    assert main(["reproduce", "--rig", "fitted", rig_file, "--methods", "A", "B",
                 "--json", str(out), *SHORT, "--jobs", "1"]) == 0
    data = json.loads(out.read_text())
    for bw in ("5.0", "2.5"):
        assert data["calibration"][bw]["given"] is True
        assert data["calibration"][bw]["road_rms"] == 0.0016
    assert data["spec"]["rig"]["actuator"]["dead_time"] == 0.012
    assert data["meta"]["rig"] == ["fitted", rig_file]


def test_a_field_of_one_table_is_set_at_that_tables_bandwidth_only(rig_file):
    from argparse import Namespace

    from onewheel_mj.cli.rig import fitted_rig, rig_at_bandwidths
    from onewheel_mj.spec import RunSpec

    rig = fitted_rig(Namespace(rig=["fitted", rig_file]))
    spec, options, changes_at = rig_at_bandwidths(rig, RunSpec(), {"s_max": 2.0}, [5.0, 2.5])
    assert changes_at == {5.0: {}, 2.5: {"actuator.dead_band": 0.04}}
    assert spec.rig.actuator.dead_time == 0.012 and spec.rig.actuator.dead_band == 0.0
    assert options == {"output_gain": 1.7, "s_max": 2.0}


def test_a_file_that_is_not_a_fit_exits_2(tmp_path, capsys):
    path = tmp_path / "x.json"
    path.write_text('{"schema": "onewheel-mj/study"}')
    assert main(["reproduce", "--rig", "fitted", str(path), *SHORT]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is not the JSON of onewheel fit" in err[0]


def test_the_repositorys_fitted_rig_builds_every_method_at_both_tables():
    """rigs/fitted-2026-12.json: a fit's JSON that every study reads, with its command, and
    every method's spec at both of the paper's bandwidths passes the runner's checks."""
    from argparse import Namespace
    from pathlib import Path

    from onewheel_mj.cli.rig import fitted_rig, rig_at_bandwidths
    from onewheel_mj.experiments.batch import for_method
    from onewheel_mj.runner import check
    from onewheel_mj.spec import RunSpec

    path = Path(__file__).resolve().parents[1] / "rigs" / "fitted-2026-12.json"
    data = json.loads(path.read_text())
    assert data["command"].startswith("onewheel fit ") and "history" not in data
    rig = fitted_rig(Namespace(rig=["fitted", str(path)]))
    spec, options, changes_at = rig_at_bandwidths(rig, RunSpec(), {}, [5.0, 2.5])
    for bw in (5.0, 2.5):
        for method in "ABCD":
            check(for_method(spec.replace(bandwidth=bw, **changes_at[bw]), method, options))


def test_the_fits_shape_and_step_go_with_its_rig(tmp_path):
    """A fit made on a Butterworth spectrum at a 2.5 ms step: its rig runs there too (its
    order per table and its dead time on the 2.5 ms grid would be refused elsewhere)."""
    from argparse import Namespace

    from onewheel_mj.cli.rig import fitted_rig, rig_at_bandwidths
    from onewheel_mj.runner import check
    from onewheel_mj.spec import RunSpec

    fit_spec = RunSpec().replace(shape="butterworth", timestep=0.0025).to_dict()
    path = tmp_path / "rig.json"
    write_json(path, {"schema": "onewheel-mj/fit", "version": 1, "spec": fit_spec,
                      "best": {"params": {"actuator.dead_time": 0.0325, "order@3": 2},
                               "misfit": 1.0},
                      "tables": {"2": {"bandwidth": 5.0}, "3": {"bandwidth": 2.5}}})
    rig = fitted_rig(Namespace(rig=["fitted", str(path)]))
    spec, _, changes_at = rig_at_bandwidths(rig, RunSpec(), {}, [5.0, 2.5])
    assert spec.excitation.shape == "butterworth" and spec.model.timestep == 0.0025
    assert changes_at == {5.0: {}, 2.5: {"order": 2}}
    check(spec.replace(**changes_at[2.5]))  # a valid spec at Table 3
    plain = tmp_path / "plain.json"  # a fit on the defaults carries no settings
    write_json(plain, {"schema": "onewheel-mj/fit", "version": 1, "spec": RunSpec().to_dict(),
                       "best": {"params": {"road_rms": 0.0016}, "misfit": 1.0}, "tables": {}})
    assert fitted_rig(Namespace(rig=["fitted", str(plain)])).params == {"road_rms": 0.0016}
