"""Output formats and CLI conventions: --save by extension, '-' as stdout, status on
stderr, progress bars or plain lines, deprecated spellings, --version."""

import csv
import io
import json

import numpy as np
import pytest

from onewheel_mj.cli import main
from onewheel_mj.outputs import SERIES_UNITS
from onewheel_mj.params import ParameterError
from onewheel_mj.progress import Progress, interactive
from onewheel_mj.runner import SERIES

RUN = ["run", "--duration", "0.5", "--settle", "0", "--callbacks", "python"]


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """One run written in every format (the same run: bit-identical series expected)."""
    folder = tmp_path_factory.mktemp("saved")
    for ext in ("npz", "csv", "mat"):
        assert main([*RUN, "--quiet", "--save", str(folder / f"run.{ext}")]) == 0
    return folder


def test_npz_carries_units_and_the_runs_spec(saved):
    data = np.load(saved / "run.npz")
    meta = json.loads(str(data["metadata"]))
    assert meta["schema"] == "onewheel-mj/series" and meta["version"] == 1
    assert meta["units"]["body_acc"] == "m/s^2" and meta["units"]["force"] == "N"
    assert meta["spec"]["seed"] == 0 and set(SERIES) <= set(data.files)


def test_csv_and_mat_hold_the_same_numbers_as_npz(saved):
    """Exact: CSV is written with 17 significant digits, MAT as float64."""
    from scipy.io import loadmat

    npz = np.load(saved / "run.npz")
    text = (saved / "run.csv").read_text()
    comments = [line for line in text.splitlines() if line.startswith("#")]
    assert any("units: t=s, body_acc=m/s^2" in line for line in comments)
    rows = list(csv.DictReader(line for line in io.StringIO(text) if not line.startswith("#")))
    mat = loadmat(saved / "run.mat")
    for name in SERIES:
        np.testing.assert_array_equal([float(r[name]) for r in rows], npz[name])
        np.testing.assert_array_equal(mat[name].ravel(), npz[name])
    assert str(mat["units"]["body_acc"][0, 0][0]) == SERIES_UNITS["body_acc"]


def test_dash_writes_json_to_stdout_and_the_table_to_stderr(capsys):
    assert main([*RUN, "--json", "-"]) == 0
    out, err = capsys.readouterr()
    doc = json.loads(out)  # stdout is the document and nothing else
    assert doc["schema"] == "onewheel-mj/run" and "z1''" in err
    assert "written to stdout" in err


def test_status_lines_go_to_stderr_and_quiet_silences_them(tmp_path, capsys):
    assert main([*RUN, "--json", str(tmp_path / "a.json")]) == 0
    out, err = capsys.readouterr()
    assert "z1''" in out and "written to" not in out and "written to" in err
    assert main([*RUN, "--quiet", "--json", str(tmp_path / "b.json")]) == 0
    assert capsys.readouterr().err == ""


def test_old_spellings_still_work_and_warn(capsys):
    assert main(["reproduce", "--bandwidth", "0", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "--bandwidth is deprecated here; use --bandwidths" in err
    assert main(["compare", "--method", "Z", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "--method is deprecated here; use --methods" in err and "unknown method 'Z'" in err


def test_version_prints_the_package_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0 and capsys.readouterr().out.startswith("onewheel-mj 0.")


def test_wrong_option_and_set_keys_list_the_valid_ones(capsys):
    assert main(["sweep", "--param", "g_d", "--values", "1", "--option", "gd=1"]) == 2
    assert "valid: " in capsys.readouterr().err
    assert main(["run", "--set", "bodymass=40"]) == 2
    assert "known: body_mass" in capsys.readouterr().err


def test_progress_plain_lines_are_rate_limited_and_end_each_batch():
    stream = io.StringIO()
    progress = Progress(stream=stream, bar=False, interval=3600)
    for done in range(1, 17):
        progress.update(done, 16, f"[5 Hz] method B: seed {done - 1}")
    progress("calibration 1: done")
    assert stream.getvalue().splitlines() == ["[5 Hz] method B: seed 15 (16/16)",
                                              "calibration 1: done"]


def test_progress_bar_on_a_terminal_and_plain_under_ci(monkeypatch):
    class Tty(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.delenv("CI", raising=False)
    assert interactive(Tty()) and not interactive(io.StringIO())
    monkeypatch.setenv("CI", "true")
    assert not interactive(Tty())
    stream = Tty()
    progress = Progress(stream=stream, bar=True)
    for done in range(1, 5):
        progress.update(done, 4, "[5 Hz] method D: seed 0")
    assert "4/4" in stream.getvalue() and "[5 Hz] method D" in stream.getvalue()
    quiet = io.StringIO()
    Progress(enabled=False, stream=quiet).update(1, 1, "x: y")
    assert quiet.getvalue() == ""


def test_run_result_save_writes_what_run_save_writes(tmp_path):
    """The Python API's RunResult.save (and save_npz) carry the CLI's metadata: units, RMS
    values, run facts and the spec, and the same series bit for bit, in every format."""
    import json

    import onewheel_mj

    result = onewheel_mj.run(method="D", duration=0.3, settle=0.1)
    path = result.save_npz(tmp_path / "api")  # .npz added
    assert path == tmp_path / "api.npz"
    with np.load(path) as data:
        meta = json.loads(str(data["metadata"]))
        for name, values in result.series.items():
            assert np.array_equal(data[name], values), name
    assert meta["spec"] == json.loads(json.dumps(result.spec.to_dict()))
    assert meta["body_acc"] == pytest.approx(result.rms["body_acc"])
    assert meta["units"]["body_acc"] == "m/s^2"
    csv = result.save(tmp_path / "api.csv")
    assert csv.read_text().startswith("#")
    with pytest.raises(ParameterError, match="unknown extension"):
        result.save(tmp_path / "api.txt")
    with pytest.raises(OSError, match="api.npz"):  # as numpy's own writer raised
        result.save_npz(tmp_path / "missing" / "api.npz")
    assert not (tmp_path / "missing").exists()


def test_measured_on_names_the_code_and_load_of_the_start():
    """A benchmark's ``measured_on`` gives the commit, date and load read at its start
    (:func:`measurement_start`), not at its end: a commit landing during a long run is not
    named as the code that ran."""
    from onewheel_mj.outputs import MeasurementStart, measured_on, measurement_start

    start = measurement_start()
    assert len(start.load) == 3 and start.date.count("-") == 2
    earlier = MeasurementStart((9.0, 8.0, 7.0), "2000-01-01", "f" * 40, False)
    facts = measured_on(earlier)
    assert facts["commit"] == "f" * 40 and facts["date"] == "2000-01-01"
    assert facts["load_average_start"] == [9.0, 8.0, 7.0]
    assert facts["uncommitted_changes"] is False and len(facts["load_average_end"]) == 3
