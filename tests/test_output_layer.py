"""The one output layer: the atomic writer every file goes through, and ``--json -`` /
``--save`` / ``--plots`` handled alike by every subcommand."""

import json
import os
from pathlib import Path

import pytest

from onewheel_mj.cli import main
from onewheel_mj.jsonio import atomic_file


def _names(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_atomic_file_publishes_on_success_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "out.json"
    with atomic_file(target) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".tmp" and tmp.exists()
        tmp.write_text("new")
        assert not target.exists()  # nothing under the name until the block succeeds
    assert target.read_text() == "new" and _names(tmp_path) == ["out.json"]


def test_atomic_file_keeps_the_old_file_when_the_block_fails(tmp_path):
    target = tmp_path / "out.json"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_file(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("disk full")
    assert target.read_text() == "old" and _names(tmp_path) == ["out.json"]


def test_atomic_file_keep_suffix_names_the_temporary_like_the_target(tmp_path):
    with atomic_file(tmp_path / "clip.gif", keep_suffix=True) as tmp:
        assert tmp.suffix == ".gif" and tmp.name.startswith(".clip.gif.")
        tmp.write_bytes(b"GIF89a")
    assert _names(tmp_path) == ["clip.gif"]


def test_atomic_file_verify_refuses_publishing_and_removes_the_temporary(tmp_path):
    target = tmp_path / "runs.rrd"
    target.write_text("old")
    seen = []

    def verify(path: Path) -> None:
        seen.append(path.read_text())
        raise ValueError("incomplete recording")

    with pytest.raises(ValueError, match="incomplete"), \
            atomic_file(target, keep_suffix=True, verify=verify) as tmp:
        tmp.write_text("written")
    assert seen == ["written"]  # verify saw the temporary as the block left it
    assert target.read_text() == "old" and _names(tmp_path) == ["runs.rrd"]


def test_atomic_file_verify_that_passes_publishes(tmp_path):
    target = tmp_path / "out.bin"
    with atomic_file(target, verify=lambda path: path.stat()) as tmp:
        tmp.write_bytes(b"ok")
    assert target.read_bytes() == b"ok"


def test_atomic_file_gives_the_permissions_open_would(tmp_path):
    umask = os.umask(0o022)
    try:
        with atomic_file(tmp_path / "out.txt") as tmp:
            tmp.write_text("x")
    finally:
        os.umask(umask)
    assert (tmp_path / "out.txt").stat().st_mode & 0o777 == 0o644


# ------------------------------------------------------------ '-' in every command

# The cheapest arguments of each subcommand that has --json (a short record, one seed, the
# smallest budget): what the commands share is how they write, not what they compute.
SHORT = ["--duration", "0.2", "--settle", "0"]  # 2.5 Hz bins need about 1 s (fit, tune)
CHEAP_ARGS = {
    "run": SHORT,
    "reproduce": [*SHORT, "--seeds", "1", "--methods", "A", "--bandwidths", "5", "--jobs", "1"],
    "sweep": [*SHORT, "--param", "actuator.dead_time", "--values", "0.02", "--seeds", "1",
              "--methods", "A", "--jobs", "1"],
    "compare": [*SHORT, "--methods", "A", "--friction-levels", "0", "--seeds", "1",
                "--jobs", "1"],
    "freqresp": ["--duration", "2", "--settle", "0", "--methods", "A", "--seeds", "1",
                 "--no-sweep", "--jobs", "1"],
    "fit": ["--duration", "1", "--settle", "0", "--budget", "1", "--seeds", "1", "--jobs",
            "1"],
    "tune": ["--duration", "1", "--settle", "0", "--method", "B", "--budget", "1", "--seeds",
             "1", "--jobs", "1"],
    "montecarlo": [*SHORT, "--method", "B", "--vary", "body_mass=+-10%", "--samples", "1",
                   "--seeds", "1", "--jobs", "1"],
    "sensitivity": ["--duration", "1", "--settle", "0", "--unknowns",
                    "actuator.dead_time=5..40ms", "--seeds", "1", "--trajectories", "2",
                    "--sobol-samples", "0", "--jobs", "1"],
}
# Commands that need an optional extra, and the module that tells it is installed.
EXTRAS = {"sensitivity": "SALib"}


def _commands_with(option: str) -> list[str]:
    """The subcommands whose parser has ``option``, read from the parser itself."""
    import argparse

    from onewheel_mj.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return sorted(name for name, p in sub.choices.items()
                  if any(option in a.option_strings for a in p._actions))


def _json_dash(command: str, state_dir: Path) -> list[str]:
    """``command``'s cheapest arguments with ``--json -`` (and, when it keeps a state file,
    ``--state`` in ``state_dir``: ``--json -`` alone is refused there)."""
    state = (["--state", str(state_dir / f"{command}.state")]
             if command in _commands_with("--state") else [])
    return [command, *CHEAP_ARGS[command], *state, "--json", "-"]


def test_every_command_with_json_is_covered_here():
    """A new subcommand with --json needs its cheap arguments above (else it goes untested)."""
    assert set(_commands_with("--json")) == set(CHEAP_ARGS)


@pytest.mark.parametrize("command", _commands_with("--json"))
def test_json_dash_is_one_document_on_stdout_and_no_file(command, tmp_path, monkeypatch,
                                                         capsys):
    """Exact: stdout is one JSON document and nothing else; the working folder stays empty
    (no file named '-', no '-.state')."""
    if command in EXTRAS:
        pytest.importorskip(EXTRAS[command], reason=f"{command} needs an optional extra")
    cwd, elsewhere = tmp_path / "cwd", tmp_path / "elsewhere"
    cwd.mkdir()
    elsewhere.mkdir()
    monkeypatch.chdir(cwd)
    assert main(_json_dash(command, elsewhere)) == 0
    out, err = capsys.readouterr()
    doc = json.loads(out)  # one document: trailing text would fail here
    assert isinstance(doc, dict) and doc["schema"] == f"onewheel-mj/{command}"
    assert "written to stdout" in err
    assert _names(cwd) == []


def _resumable_studies() -> list[str]:
    """The studies whose state file holds finished runs and is removed once they finish
    (fit and tune keep theirs: it is their evaluation history)."""
    from onewheel_mj.experiments.study import studies

    return sorted(name for name, study in studies().items() if study.resumable)


@pytest.mark.parametrize("command", sorted(set(_commands_with("--state"))
                                           - set(_resumable_studies())))
def test_json_dash_without_state_is_one_line_and_exit_2_before_any_work(command, tmp_path,
                                                                        monkeypatch, capsys):
    """A state file cannot be named after stdout: one line naming both options, no file (a
    resumable study runs without a state file instead: ``--json -`` alone is its pipe)."""
    monkeypatch.chdir(tmp_path)
    assert main([command, *CHEAP_ARGS[command], "--json", "-"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert "--json -" in err and "--state FILE" in err
    assert _names(tmp_path) == []


@pytest.mark.parametrize("command", _commands_with("--state"))
def test_state_defaults_beside_a_real_json(command, tmp_path, monkeypatch, capsys):
    """A real --json puts its state file beside it, not in the working folder (where
    tests/test_resume.py sees a study's, interrupted)."""
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    assert main([command, *CHEAP_ARGS[command], "--quiet", "--json", "out/r.json"]) == 0
    finished = command in _resumable_studies()  # its state is removed once it has finished
    assert _names(out) == (["r.json"] if finished else ["r.json", "r.json.state"])
    assert _names(tmp_path) == ["out"]
    capsys.readouterr()


def test_state_and_json_naming_the_same_file_is_an_error_before_any_work(tmp_path, capsys):
    path = str(tmp_path / "r.json")
    assert main(["fit", *CHEAP_ARGS["fit"], "--json", path, "--state", path]) == 2
    assert "name the same file" in capsys.readouterr().err and _names(tmp_path) == []


@pytest.mark.parametrize("command", sorted(set(_commands_with("--plots")) & set(CHEAP_ARGS)))
def test_plots_that_cannot_be_a_folder_is_an_error_before_any_work(command, tmp_path, capsys):
    """Every command checks --plots alike: a file in the way is exit 2, one line naming it."""
    if command in EXTRAS:
        pytest.importorskip(EXTRAS[command], reason=f"{command} needs an optional extra")
    in_the_way = tmp_path / "figures"
    in_the_way.write_text("")
    assert main([command, *CHEAP_ARGS[command], "--plots", str(in_the_way)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--plots" in err and "not a directory" in err


# ------------------------------------------------------------ --quiet and bad options


def _subcommands() -> list[str]:
    """Every subcommand, read from the parser."""
    import argparse

    from onewheel_mj.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return sorted(sub.choices)


def _no_runs(monkeypatch) -> list:
    """Make every simulation fail loudly (every run, of every backend, is the engine's loop);
    the list collects the attempts."""
    from onewheel_mj import engine

    attempts = []

    def refuse(*args, **kwargs):
        attempts.append(args)
        raise AssertionError("a run started before the bad input was refused")

    monkeypatch.setattr(engine, "simulate_batch", refuse)
    return attempts


@pytest.mark.parametrize("command", sorted(set(_commands_with("--quiet")) & set(CHEAP_ARGS)))
def test_quiet_prints_no_progress_and_no_status(command, tmp_path, monkeypatch, capsys):
    """--quiet: stderr stays empty (no progress line, no 'written to'), the result is written."""
    if command in EXTRAS:
        pytest.importorskip(EXTRAS[command], reason=f"{command} needs an optional extra")
    monkeypatch.chdir(tmp_path)
    assert main([command, *CHEAP_ARGS[command], "--quiet", "--json", "r.json"]) == 0
    assert capsys.readouterr().err == ""
    assert "r.json" in _names(tmp_path)


def test_every_command_with_quiet_is_covered():
    """A new subcommand with --quiet needs cheap arguments above; replay replays a file and
    is tested in test_rerun; train writes a policy file, not --json, needs the rl extra and
    is tested in test_train."""
    assert set(_commands_with("--quiet")) - set(CHEAP_ARGS) <= {"replay", "train"}


@pytest.mark.parametrize("command", _subcommands())
def test_an_unknown_option_exits_2_before_any_run(command, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    attempts = _no_runs(monkeypatch)
    with pytest.raises(SystemExit) as stop:
        main([command, *CHEAP_ARGS.get(command, []), "--no-such-option", "1"])
    assert stop.value.code == 2
    assert "--no-such-option" in capsys.readouterr().err
    assert attempts == [] and _names(tmp_path) == []


@pytest.mark.parametrize("command", _commands_with("--seeds"))
def test_a_bad_value_exits_2_in_one_line_before_any_run(command, tmp_path, monkeypatch,
                                                         capsys):
    """--seeds 0 with otherwise cheap, valid arguments: one line naming it, no run, no file."""
    if command in EXTRAS:
        pytest.importorskip(EXTRAS[command], reason=f"{command} needs an optional extra")
    monkeypatch.chdir(tmp_path)
    attempts = _no_runs(monkeypatch)
    args = list(CHEAP_ARGS[command])
    i = args.index("--seeds")
    args[i + 1] = "0"
    assert main([command, *args, "--json", "r.json"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "seeds" in err, err
    assert attempts == [] and _names(tmp_path) == []
