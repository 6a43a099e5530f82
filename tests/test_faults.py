"""Fault injection: Ctrl-C, a full disk, unwritable and existing outputs.

Each fault must end the command with its documented exit code (1 an output could not be
written, 2 bad input before any work, 130 interrupted), one line on stderr and no
traceback, and leave either the previous file or none: never a partial file, never a
temporary file beside it. docs/reliability.md's "Reliability" section counts these cases.
"""

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from onewheel_mj import outputs
from onewheel_mj.cli import main
from onewheel_mj.errors import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_WRITE_FAILED
from onewheel_mj.experiments import resume

RUN = ["run", "--duration", "0.5", "--settle", "0", "--callbacks", "python", "--quiet"]
OLD = b"the previous result\n"


def only(folder: Path, *names: str) -> None:
    """``folder`` holds exactly ``names``: no partial output, no temporary file."""
    assert sorted(p.name for p in folder.iterdir()) == sorted(names)


def one_line(err: str, needle: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in err, err


# ---------------------------------------------------------------- Ctrl-C (SIGINT)

# (command, when to interrupt): at start-up, mid-run, mid-study with workers. "mid-run" and
# "mid-study" are events, not wall times, so a busy machine cannot move them: the studies
# interrupt at their first progress line; a run, which prints no progress, once its process
# has used a second more CPU time than a whole short run takes (imports, compile, run).
INTERRUPTS = {
    # 1000 s: at the RK4 1 ms default the run cannot end before the interrupt
    "run start-up": (["run", "--duration", "1000", "--settle", "0"], "start-up"),
    "run mid-run": (["run", "--duration", "1000", "--settle", "0"], "cpu"),
    "reproduce mid-study": (["reproduce", "--bandwidths", "5", "--seeds", "4", "--methods",
                             "A", "D", "--duration", "30", "--settle", "1", "--jobs", "2"],
                            "progress"),
    "compare mid-study": (["compare", "--methods", "A", "--friction-levels", "2", "--seeds",
                           "2", "--duration", "30", "--settle", "1", "--jobs", "1"],
                          "progress"),
}
FAST_INTERRUPTS = ("run mid-run", "reproduce mid-study")


# The console script a user presses Ctrl-C on (``python -m onewheel_mj.cli`` where the venv
# has none): under ``-m``, runpy makes an interrupt during start-up end the process by
# SIGINT now and then, even after main() caught it and printed its line.
_SCRIPT = Path(sys.executable).with_name("onewheel")
ONEWHEEL = [str(_SCRIPT)] if _SCRIPT.exists() else [sys.executable, "-m", "onewheel_mj.cli"]


def _default_sigint() -> None:
    """In the child: SIGINT back to its default. A test run started in the background of a
    non-interactive shell (as CI may start it) inherits SIGINT ignored, and an ignored
    SIGINT stays ignored across exec: the command would never see the Ctrl-C."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _cpu_seconds(pid: int) -> float:
    """User plus system CPU time of process ``pid`` [s] (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _cpu_of(argv: list[str]) -> float:
    """CPU seconds the command ``argv`` takes to completion in a fresh process."""
    before = os.times()
    subprocess.run(argv, capture_output=True, timeout=300, check=True)
    after = os.times()
    return (after.children_user - before.children_user
            + after.children_system - before.children_system)


def _cpu_threshold(event: str) -> float | None:
    """The CPU time [s] of the command's process that marks ``event`` (None: not a CPU event),
    measured before the command starts so that the measurement does not run beside it.

    "start-up": the command's handler is in place (more CPU than importing the CLI takes)
    and its heavy imports and compile are under way; "cpu": a second past the CPU of a
    whole short run, so mid-run."""
    if event == "start-up":
        return _cpu_of([sys.executable, "-c", "import onewheel_mj.cli"]) + 0.1
    if event == "cpu":
        return _cpu_of([*ONEWHEEL, "run", "--duration", "1", "--settle", "0", "--quiet"]) + 1.0
    return None


def _wait_for(proc: subprocess.Popen, event: str, threshold: float | None) -> list[str]:
    """Block until ``event`` happened in ``proc``; the stderr lines read meanwhile
    ("progress": the first progress line)."""
    if event == "progress":
        line = proc.stderr.readline()
        assert line, "the study ended before its first progress line"
        return [line]
    deadline = time.monotonic() + 300
    while _cpu_seconds(proc.pid) < threshold:
        assert proc.poll() is None and time.monotonic() < deadline, "the run ended early"
        time.sleep(0.01)
    return []


def _interrupt(tmp_path: Path, argv: list[str], event: str, outputs_: list[str]):
    """Start ``onewheel argv`` in its own process group, send SIGINT to the group (as a
    terminal's Ctrl-C does) once ``event`` happened, and wait for it."""
    threshold = _cpu_threshold(event)
    proc = subprocess.Popen([*ONEWHEEL, *argv, *outputs_],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True,
                            preexec_fn=_default_sigint)
    seen = _wait_for(proc, event, threshold)
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    return proc.returncode, out, "".join(seen) + err


@pytest.mark.parametrize("case", [
    pytest.param(name, marks=() if name in FAST_INTERRUPTS else pytest.mark.slow)
    for name in INTERRUPTS])
def test_ctrl_c_exits_130_with_one_line_and_leaves_the_previous_file(tmp_path, case):
    """Exit 130, one line saying so after any progress lines, no traceback, and the previous
    file untouched; a study's state file (whole, of the batches that finished) beside it."""
    argv, event = INTERRUPTS[case]
    (tmp_path / "out.json").write_bytes(OLD)  # a previous result must survive
    rc, _, err = _interrupt(tmp_path, argv, event, ["--json", "out.json"])
    assert rc == EXIT_INTERRUPTED, (rc, err)
    lines = err.strip().splitlines()
    assert "Traceback" not in err and "interrupted" in lines[-1], err
    assert [line for line in lines if line.startswith("onewheel")] == lines[-1:], err
    assert (tmp_path / "out.json").read_bytes() == OLD
    state = tmp_path / "out.json.state"  # a study keeps its finished batches to resume from
    if state.exists():
        assert argv[0] != "run" and state.read_bytes().startswith(resume.MAGIC)
    only(tmp_path, "out.json", *([state.name] if state.exists() else []))


class HalfWritten:
    """A file whose writes put half their bytes on disk and then raise ``fault``."""

    def __init__(self, f, fault: BaseException) -> None:
        self.f, self.fault = f, fault

    def write(self, data) -> int:
        self.f.write(bytes(data)[: len(data) // 2])
        self.f.flush()
        raise self.fault

    def __getattr__(self, attr):
        return getattr(self.f, attr)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return self.f.__exit__(*exc)


def fail_writes(monkeypatch, fault: BaseException) -> None:
    """Every file :mod:`onewheel_mj.outputs` opens fails its first write with ``fault``."""
    real_open = open
    monkeypatch.setattr(outputs, "open", lambda *a, **k: HalfWritten(real_open(*a, **k), fault),
                        raising=False)


@pytest.mark.parametrize("option,target", [("--save", "run.npz"), ("--save", "run.csv"),
                                           ("--json", "out.json")])
def test_ctrl_c_during_the_write_leaves_the_previous_file(tmp_path, monkeypatch, capsys,
                                                         option, target):
    (tmp_path / target).write_bytes(OLD)
    fail_writes(monkeypatch, KeyboardInterrupt())
    assert main([*RUN, option, str(tmp_path / target)]) == EXIT_INTERRUPTED
    one_line(capsys.readouterr().err, "interrupted")
    assert (tmp_path / target).read_bytes() == OLD
    only(tmp_path, target)


# ---------------------------------------------------------------- a full disk

def _enospc(*args, **kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


@pytest.mark.parametrize("where", ["write", "fsync"])
@pytest.mark.parametrize("option,name", [("--save", "run.npz"), ("--save", "run.csv"),
                                         ("--save", "run.mat"), ("--json", "out.json")])
def test_a_full_disk_exits_1_with_one_line_and_leaves_the_previous_file(
        tmp_path, monkeypatch, capsys, option, name, where):
    """ENOSPC when the data is written, or only when it is flushed to the disk."""
    (tmp_path / name).write_bytes(OLD)
    if where == "fsync":
        monkeypatch.setattr(outputs.os, "fsync", _enospc)
    else:
        fail_writes(monkeypatch, OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)))
    assert main([*RUN, option, str(tmp_path / name)]) == EXIT_WRITE_FAILED
    one_line(capsys.readouterr().err, "No space left on device")
    assert (tmp_path / name).read_bytes() == OLD
    only(tmp_path, name)


def test_dev_full_exits_1_with_one_line(capsys):
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full here")
    assert main([*RUN, "--json", "/dev/full"]) == EXIT_WRITE_FAILED
    one_line(capsys.readouterr().err, "No space left on device")


@pytest.fixture
def tiny_tmpfs(tmp_path):
    """A real 16 KiB file system, where this process may mount one (root, in a container
    that allows it); skipped elsewhere."""
    mount = tmp_path / "tiny"
    mount.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16k", "tmpfs", str(mount)],
                          capture_output=True)
    if proc.returncode != 0:
        pytest.skip("cannot mount a tmpfs here: " + proc.stderr.decode().strip())
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], capture_output=True)


def test_a_real_full_file_system_exits_1_and_keeps_the_previous_file(tiny_tmpfs, capsys):
    """A 5 s record's series (~70 kB) cannot fit in 16 KiB."""
    target = tiny_tmpfs / "run.npz"
    target.write_bytes(OLD)
    argv = ["run", "--duration", "5", "--settle", "0", "--quiet", "--save", str(target)]
    assert main(argv) == EXIT_WRITE_FAILED
    one_line(capsys.readouterr().err, "No space left on device")
    assert target.read_bytes() == OLD
    only(tiny_tmpfs, "run.npz")


# ---------------------------------------------------------------- unwritable outputs

@pytest.mark.parametrize("option,path,needle", [
    ("--json", "/proc/out.json", "is not writable"),  # root too: no os.access
    ("--json", "missing/out.json", "does not exist"),
    ("--save", "run", "unknown extension"),  # numpy would have written run.npz
    ("--save", "run.parquet", "unknown extension"),
    ("--save", "", "must not be empty"),
    ("--json", "", "must not be empty"),
])
def test_an_unwritable_output_exits_2_before_the_run(tmp_path, monkeypatch, capsys, option,
                                                     path, needle):
    monkeypatch.chdir(tmp_path)
    try:
        code = main(["run", option, path])  # the full 100 s run never starts
    except SystemExit as exc:  # argparse's own rejection (an empty name): usage, then the error
        code = exc.code
    assert code == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    if path == "":
        assert needle in err.strip().splitlines()[-1] and "Traceback" not in err, err
    else:
        one_line(err, needle)
    only(tmp_path)


def test_a_directory_named_like_the_output_exits_2_before_the_run(tmp_path, capsys):
    (tmp_path / "out.npz").mkdir()
    assert main(["run", "--save", str(tmp_path / "out.npz")]) == EXIT_BAD_INPUT
    one_line(capsys.readouterr().err, "is a directory")


def test_a_read_only_existing_file_is_refused_and_kept(tmp_path, capsys):
    target = tmp_path / "out.json"
    target.write_bytes(OLD)
    target.chmod(0o444)
    assert main(["run", "--json", str(target)]) == EXIT_BAD_INPUT
    one_line(capsys.readouterr().err, "is read-only")
    assert target.read_bytes() == OLD


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_a_read_only_folder_is_refused(tmp_path, capsys):
    folder = tmp_path / "ro"
    folder.mkdir(mode=0o555)
    assert main(["run", "--json", str(folder / "out.json")]) == EXIT_BAD_INPUT
    one_line(capsys.readouterr().err, "is not writable")


@pytest.mark.parametrize("argv", [
    ["--save", "same.npz", "--json", "same.npz"],
    ["--json", "same.rrd", "--rerun-save", "same.rrd"],
    ["--json", "-", "--save", "-"],
])
def test_two_outputs_on_one_path_exit_2(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(tmp_path)
    assert main(["run", *argv]) == EXIT_BAD_INPUT
    one_line(capsys.readouterr().err, "name the same file")
    only(tmp_path)


def test_plots_folder_is_not_created_when_another_option_is_rejected(tmp_path, capsys):
    plots = tmp_path / "plots"
    assert main(["reproduce", "--plots", str(plots), "--seeds", "0", "--quiet"]) == 2
    assert main(["compare", "--plots", str(plots), "--json", "/proc/x.json", "--quiet"]) == 2
    assert not plots.exists()


# ---------------------------------------------------------------- existing outputs

def test_an_existing_output_is_replaced_whole(tmp_path, capsys):
    """An existing file is replaced by a rename (a new inode), never rewritten in place."""
    npz, js = tmp_path / "run.npz", tmp_path / "out.json"
    npz.write_bytes(OLD)
    js.write_bytes(OLD)
    inode = js.stat().st_ino
    assert main([*RUN, "--save", str(npz), "--json", str(js)]) == 0
    assert len(np.load(npz)["t"]) == 50
    assert json.loads(js.read_text())["schema"] == "onewheel-mj/run"
    assert js.stat().st_ino != inode
    only(tmp_path, "run.npz", "out.json")
