"""Output files of the command line and the API: checked before any work, written atomically.

- :func:`check_output` tries, before any work, to create the file that will really be
  written (a temporary file beside the final name, removed again): a missing or read-only
  folder, a directory in the way, ``/proc`` or a read-only file system fail there, as
  ParameterError (exit 2), also for root (no ``os.access``).
- :func:`open_output` writes through :func:`onewheel_mj.jsonio.atomic_file`: a temporary
  file beside the target, renamed into place on success, so that an interrupted or failed
  write leaves the previous file or none. An existing special file (``/dev/null``,
  ``/dev/full``, a FIFO) is written in place, and ``-`` is stdout. Any OSError (disk full,
  I/O error) becomes :class:`~onewheel_mj.errors.OutputError` (one line, exit 1).
- :func:`write_series` writes a run's series by extension: ``.npz`` (with ``metadata``,
  a JSON string holding the units, the spec and the run's facts), ``.csv`` (``#`` comment
  lines with the same metadata, then a header row) or ``.mat`` (MATLAB, via scipy; the
  units and metadata as variables). :func:`write_json` writes JSON the same way.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import stat
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np

from onewheel_mj.errors import OutputError, ParameterError
from onewheel_mj.jsonio import _clean, atomic_file, json_text

STDOUT = "-"
SERIES_FORMATS = (".npz", ".csv", ".mat")
SERIES_SCHEMA = "onewheel-mj/series"
SERIES_VERSION = 1

# Units of every recorded series (SI; the valve in volts; fuzzy_s is normalised).
SERIES_UNITS = {
    "t": "s", "body_acc": "m/s^2", "body_vel": "m/s", "body_disp": "m", "wheel_disp": "m",
    "table_disp": "m", "susp_defl": "m", "tyre_defl": "m", "road": "m", "force": "N",
    "valve_voltage": "V", "wheel_acc": "m/s^2", "wheel_vel": "m/s", "road_hat": "m",
    "fuzzy_s": "1", "valve_command": "V",
}


def _special(path: Path) -> bool:
    """An existing file that is neither regular nor a directory (a device, a FIFO)."""
    try:
        mode = path.stat().st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def check_output(path: str, what: str, formats: tuple[str, ...] | None = None,
                 stdout: bool = False) -> str:
    """Fail (ParameterError naming ``what``) unless ``path`` can be written; return it.

    ``formats``: the extensions accepted (an unknown one is an error); ``stdout``: whether
    ``-`` (standard output) is accepted. The check creates a temporary file beside
    ``path`` and removes it: nothing is left behind.
    """
    if not isinstance(path, str) or not path.strip():
        raise ParameterError(f"{what} needs a file name, got {path!r}")
    if path == STDOUT:
        if not stdout:
            raise ParameterError(f"{what} cannot write to stdout ('-'); give a file name")
        return path
    target = Path(path)
    if formats is not None and target.suffix.lower() not in formats:
        raise ParameterError(f"{what} {path!r}: unknown extension {target.suffix or '(none)'!r}"
                             f"; use one of {', '.join(formats)}")
    if target.is_dir():
        raise ParameterError(f"{what} {path!r} is a directory, not a file")
    parent = target.parent
    if not parent.is_dir():
        raise ParameterError(f"{what} {path!r}: directory {str(parent)!r} does not exist")
    if _special(target):
        try:  # written in place: can it be opened for writing (without truncating it)?
            os.close(os.open(target, os.O_WRONLY | os.O_NONBLOCK))
        except OSError as exc:
            raise ParameterError(f"{what} {path!r} is not writable: {exc.strerror}") from None
        return path
    if target.exists() and not target.stat().st_mode & 0o222:
        raise ParameterError(f"{what} {path!r} is read-only")
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ParameterError(f"{what} {path!r} is not writable: {exc.strerror}") from None
    return path


def distinct_outputs(outputs: dict[str, str | None]) -> None:
    """Fail if two outputs (``{"--save": path, ...}``) name the same file (or both stdout)."""
    seen: dict[str, str] = {}
    for what, path in outputs.items():
        if not path:
            continue
        key = path if path == STDOUT else os.path.realpath(path)
        if key in seen:
            raise ParameterError(f"{seen[key]} and {what} name the same file {path!r}")
        seen[key] = what


@contextlib.contextmanager
def open_output(path: str | Path, what: str = "output") -> Iterator[BinaryIO]:
    """A binary file to write ``path`` through: atomic for a regular file, in place for a
    special file, stdout for ``-``. Write errors become :class:`OutputError`."""
    path_str = str(path)
    try:
        if path_str == STDOUT:
            sys.stdout.flush()
            yield sys.stdout.buffer
            sys.stdout.buffer.flush()
        elif _special(Path(path_str)):
            with open(path_str, "wb") as f:
                yield f
        else:
            with atomic_file(path_str) as tmp, open(tmp, "wb") as f:
                yield f
                f.flush()
                os.fsync(f.fileno())
    except BrokenPipeError:
        if path_str == STDOUT:  # its reader has gone (| head): the CLI lets it go quietly
            raise
        raise OutputError(f"{what} {path_str!r} could not be written: its reader has "
                          f"gone (broken pipe)") from None
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise OutputError(f"{what} {path_str!r} could not be written: {reason}") from None


def write_json(path: str | Path, obj, what: str = "--json") -> None:
    """``obj`` as indented JSON (:func:`onewheel_mj.jsonio.json_text`) through
    :func:`open_output`: atomically to a file, in place to a special file, ``-`` to stdout.
    The one JSON writer of the package (results, documents, state files)."""
    with open_output(path, what) as f:
        f.write(json_text(obj).encode())


@dataclass(frozen=True)
class MeasurementStart:
    """What :func:`measured_on` must read before a measurement, not after it: the load
    average, the date, and the code's commit and whether it had uncommitted changes (a
    commit landing while a long run goes on must not be named as the code that ran)."""

    load: tuple[float, float, float]
    date: str
    commit: str | None
    uncommitted_changes: bool | None


def measurement_start() -> MeasurementStart:
    """Take :class:`MeasurementStart` now: call it before the first timed or run step."""
    import datetime
    import subprocess

    root = Path(__file__).resolve().parents[1]

    def git(*args: str) -> str | None:
        try:
            out = subprocess.run(["git", "-C", str(root), *args], capture_output=True,
                                 text=True, timeout=10, check=True)
        except (OSError, subprocess.SubprocessError):
            return None
        return out.stdout.strip()

    status = git("status", "--porcelain", "--untracked-files=no", "--", "onewheel_mj", "models",
                 "tasks", "scripts", "pyproject.toml")  # the code, not the docs
    return MeasurementStart(tuple(os.getloadavg()), datetime.date.today().isoformat(),
                            git("rev-parse", "HEAD"),
                            bool(status) if status is not None else None)


def measured_on(start: MeasurementStart) -> dict:
    """Where a benchmark's numbers were measured, for its result file (the docs' performance
    page states it beside them): the command as typed (script path, arguments), the date,
    the code's git commit (and whether its code had uncommitted changes), the cores and the
    load average, all as they were at ``start`` (:func:`measurement_start`); the load
    average at the end; and the versions that set the speed."""
    import platform

    import mujoco

    root = Path(__file__).resolve().parents[1]
    script = Path(sys.argv[0]).resolve()
    name = script.relative_to(root) if script.is_relative_to(root) else Path(sys.argv[0])
    return {"command": " ".join(["python", str(name), *sys.argv[1:]]),
            "date": start.date, "commit": start.commit,
            "uncommitted_changes": start.uncommitted_changes,
            "cores": os.cpu_count(), "load_average_start": list(start.load),
            "load_average_end": list(os.getloadavg()), "python": platform.python_version(),
            "mujoco": mujoco.__version__, "numpy": np.__version__}


def series_metadata(series: dict, info: dict | None = None) -> dict:
    """The metadata written beside the series: schema, units of the series present, and
    ``info`` (a run's summary: RMS values, spec, meta)."""
    return {"schema": SERIES_SCHEMA, "version": SERIES_VERSION,
            "units": {k: SERIES_UNITS.get(k, "") for k in series}, **(info or {})}


def write_series(path: str | Path, series: dict, info: dict | None = None,
                 what: str = "--save") -> None:
    """Write ``series`` (equal-length arrays) by the extension of ``path`` (or CSV to stdout
    for ``-``); ``info`` goes into the metadata (:func:`series_metadata`)."""
    meta = json.dumps(_clean(series_metadata(series, info)), default=str, allow_nan=False)
    suffix = ".csv" if str(path) == STDOUT else Path(path).suffix.lower()
    arrays = {k: np.asarray(v) for k, v in series.items()}
    if suffix == ".npz":
        with open_output(path, what) as f:
            np.savez(f, metadata=np.array(meta), **arrays)
    elif suffix == ".csv":
        with open_output(path, what) as f:
            f.write(_csv(arrays, meta).encode())
    elif suffix == ".mat":
        from scipy.io import savemat

        units = {k: SERIES_UNITS.get(k, "") for k in arrays}
        with open_output(path, what) as f:
            savemat(f, {**{k: v.reshape(-1, 1) for k, v in arrays.items()},
                        "units": units, "metadata": meta}, oned_as="column")
    else:
        raise ParameterError(f"{what} {str(path)!r}: unknown extension {suffix or '(none)'!r}; "
                             f"use one of {', '.join(SERIES_FORMATS)}")


def _csv(arrays: dict[str, np.ndarray], meta: str) -> str:
    names = list(arrays)
    buf = io.StringIO()
    buf.write(f"# {SERIES_SCHEMA} v{SERIES_VERSION}\n")
    buf.write("# units: " + ", ".join(f"{k}={SERIES_UNITS.get(k, '')}" for k in names) + "\n")
    buf.write(f"# metadata: {meta}\n")
    table = np.column_stack([arrays[k].astype(float) for k in names]) if names else np.empty((0, 0))
    np.savetxt(buf, table, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
    return buf.getvalue()
