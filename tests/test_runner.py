"""The runner and the `onewheel run` command: outputs, determinism, divergence, bad input."""

import json

import numpy as np
import pytest
from helpers import NanAfter

import onewheel_mj
from onewheel_mj.cli import main
from onewheel_mj.metrics import RESULT_KEYS
from onewheel_mj.params import ParameterError
from onewheel_mj.runner import SERIES

SHORT = dict(duration=1.0, settle=0.2, callbacks_impl="python")


def test_same_seed_gives_bit_identical_series():
    a = onewheel_mj.run(seed=3, **SHORT)
    b = onewheel_mj.run(seed=3, **SHORT)
    for name in SERIES:
        assert np.array_equal(a.series[name], b.series[name], equal_nan=True), name


def test_record_has_one_sample_per_10ms_after_the_settling_time():
    r = onewheel_mj.run(**SHORT)
    t = r.series["t"]
    assert len(t) == 100
    np.testing.assert_allclose(np.diff(t), 0.01, atol=1e-12)  # exact step counting
    assert t[0] == pytest.approx(0.2, abs=1e-12)
    assert set(RESULT_KEYS) <= set(r.rms)


def test_a_diverging_run_stops_says_when_and_why_and_keeps_the_record():
    r = onewheel_mj.run(method=NanAfter(0.7), **SHORT)
    assert r.diverged is not None
    assert "t = 0.700 s" in r.diverged and "valve_voltage" in r.diverged
    assert len(r.series["t"]) == 50  # 0.2..0.69 s recorded
    assert np.all(np.isfinite(r.series["body_acc"]))


def test_cli_run_writes_npz_with_the_named_arrays_and_json_with_the_keys(tmp_path, capsys):
    npz, js = tmp_path / "run.npz", tmp_path / "out.json"
    rc = main(["run", "--duration", "0.5", "--settle", "0", "--callbacks", "python",
               "--save", str(npz), "--json", str(js)])
    assert rc == 0
    data = np.load(npz)
    assert set(SERIES) <= set(data.files)
    assert len(data["t"]) == 50
    out = json.loads(js.read_text())
    assert set(RESULT_KEYS) <= set(out)
    assert "z1''" in capsys.readouterr().out


@pytest.mark.parametrize("argv,needle", [
    (["run", "--method", "nosuch"], "unknown method 'nosuch'"),
    (["run", "--bandwidth", "0"], "bandwidth"),
    (["run", "--bandwidth", "80"], "Nyquist"),
    (["run", "--duration", "0.015"], "multiple of 10 ms"),
    (["run", "--set", "body_mass=-1"], "body_mass"),
    (["run", "--timestep", "0.0007"], "timestep"),
    (["run", "--save", "/nonexistent-dir/x.npz"], "does not exist"),
    (["run", "--backend", "ode", "--friction", "coulomb"], "ideal equations"),
    (["run", "--seed", "-1"], "seed"),
])
def test_cli_bad_input_gives_one_clear_line_and_exit_2(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err


def test_cli_bad_output_path_fails_before_the_run(tmp_path, capsys):
    target = tmp_path / "adir"
    target.mkdir()
    assert main(["run", "--json", str(target)]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_run_api_rejects_unknown_backend():
    with pytest.raises(ParameterError, match="unknown backend 'gpu'"):
        onewheel_mj.run(backend="gpu", **SHORT)


def test_cli_run_that_diverges_exits_3_and_still_writes_what_it_recorded(
        monkeypatch, tmp_path, capsys):
    from onewheel_mj import controllers

    monkeypatch.setitem(controllers.METHODS, "nan", lambda params: NanAfter(0.7))
    npz, js = tmp_path / "run.npz", tmp_path / "out.json"
    rc = main(["run", "--method", "nan", "--duration", "1", "--settle", "0.2", "--callbacks",
               "python", "--save", str(npz), "--json", str(js)])
    assert rc == 3
    assert len(np.load(npz)["t"]) == 50
    assert json.loads(js.read_text())["diverged"].startswith("simulation diverged at t = 0.700")
    assert "kept 50 recorded samples" in capsys.readouterr().err


def test_outputs_are_written_atomically_and_a_failed_write_leaves_the_old_file(
        tmp_path, monkeypatch):
    """A write that dies half way (here: a full disk after 5 bytes) leaves the old file."""
    import errno
    import pathlib

    from onewheel_mj.jsonio import write_json

    target = tmp_path / "out.json"
    write_json(target, {"a": 1})
    real_write = pathlib.Path.write_text

    def full_disk(self, text, *args, **kwargs):
        real_write(self, text[:5], *args, **kwargs)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(pathlib.Path, "write_text", full_disk)
    with pytest.raises(OSError, match="No space"):
        write_json(target, {"a": 2, "b": [1, 2, 3]})
    monkeypatch.undo()
    assert json.loads(target.read_text()) == {"a": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]  # no temporary left
