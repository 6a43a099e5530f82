"""Errors that the command line turns into exit codes, importable without loading anything
heavy (``ParameterError``, exit 2, is also importable from :mod:`onewheel_mj.params`), and
the exit codes, and the number checks whose failure is a ParameterError."""

import math

EXIT_BAD_INPUT = 2  # ParameterError: one line naming the bad value, before any work
EXIT_WRITE_FAILED = 1  # OutputError: an output could not be written (disk full, I/O error)
EXIT_FAILED = 3  # a run diverged or a study failed; what was recorded is still written
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + SIGINT); no partial output is left


class ParameterError(ValueError):
    """A parameter has an invalid value; the message names it."""


def is_number(value: object) -> bool:
    """A finite int or float (a bool is not a number here)."""
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def check_positive(owner: str, name: str, value: float) -> None:
    """Raise :class:`ParameterError` naming ``owner.name`` unless ``value`` is finite and > 0."""
    if not (is_number(value) and value > 0):
        raise ParameterError(f"{owner}.{name} must be a finite number > 0, got {value!r}")


def check_nonnegative(owner: str, name: str, value: float) -> None:
    """Raise :class:`ParameterError` naming ``owner.name`` unless ``value`` is finite and >= 0."""
    if not (is_number(value) and value >= 0):
        raise ParameterError(f"{owner}.{name} must be a finite number >= 0, got {value!r}")


class RerunUnavailable(RuntimeError):
    """The Rerun viewer or server cannot be reached or started; the message says why."""


class OutputError(RuntimeError):
    """An output file could not be written (disk full, I/O error); the message names the file
    and the reason. The previous file under that name, if any, is left as it was."""


class RecordingIncomplete(OutputError):
    """A Rerun recording could not be written completely (flush failed or timed out, or the
    file does not verify); no file is left under the target's name."""
