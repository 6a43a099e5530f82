"""A closed standard output (``onewheel run | head -3``) is let go quietly: no traceback, the
command's files are still written; an output that goes to stdout itself ends the command
with exit 141 (128 + SIGPIPE, as a shell reports it) and no message."""

from __future__ import annotations

import json
import subprocess
import sys

from onewheel_mj.errors import EXIT_BROKEN_PIPE

ONEWHEEL = [sys.executable, "-m", "onewheel_mj.cli"]
SHORT = ["--duration", "0.5", "--settle", "0.1"]


def _with_stdout_closed(args: list[str], cwd) -> tuple[int, str]:
    """Run ``onewheel args`` with its stdout a pipe that is closed at once (as ``head``
    closes it once it has its lines). Returns the exit code and stderr."""
    proc = subprocess.Popen([*ONEWHEEL, *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    return proc.wait(timeout=300), err


def test_a_report_to_a_closed_stdout_leaves_no_traceback_and_the_files_are_written(tmp_path):
    code, err = _with_stdout_closed(["run", *SHORT, "--json", "r.json"], tmp_path)
    assert "Traceback" not in err and "BrokenPipe" not in err
    assert code == 0, err
    assert json.loads((tmp_path / "r.json").read_text())["schema"] == "onewheel-mj/run"


def test_a_study_report_to_a_closed_stdout_keeps_its_json(tmp_path):
    code, err = _with_stdout_closed(["reproduce", "--bandwidths", "5", "--seeds", "1",
                                     "--methods", "A", "--amplitude", "given", *SHORT,
                                     "--quiet", "--json", "r.json"], tmp_path)
    assert code == 0 and err == ""
    assert (tmp_path / "r.json").exists()


def test_series_to_a_closed_pipe_end_with_141_and_no_message(tmp_path):
    """The CSV to a pipe closed before the command writes (a write into a pipe closed while
    the write waits may end without an error, all of it taken: not a case to test)."""
    code, err = _with_stdout_closed(["run", *SHORT, "--save", "-"], tmp_path)
    assert code == EXIT_BROKEN_PIPE
    assert "Traceback" not in err and "roken pipe" not in err and "rror" not in err
    assert "series written" not in err  # the report (on stderr here) is all there is
