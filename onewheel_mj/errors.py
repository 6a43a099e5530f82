"""Errors that the command line turns into exit codes, importable without loading anything
heavy (``ParameterError``, exit 2, is also importable from :mod:`onewheel_mj.params`), and
the exit codes, and the number checks whose failure is a ParameterError."""

import math
import numbers

EXIT_BAD_INPUT = 2  # ParameterError: one line naming the bad value, before any work
EXIT_WRITE_FAILED = 1  # OutputError: an output could not be written (disk full, I/O error)
EXIT_WORKER_LOST = 1  # WorkerLost: a batch's worker process died on every retry
EXIT_FAILED = 3  # a run diverged or a study failed; what was recorded is still written
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + SIGINT); no partial output is left
EXIT_BROKEN_PIPE = 141  # stdout's reader went away (128 + SIGPIPE, as a shell reports it)


class ParameterError(ValueError):
    """A parameter has an invalid value; the message names it."""


def is_number(value: object) -> bool:
    """A finite real number: int, float or a numpy scalar of either (a bool is not a number
    here, nor numpy's)."""
    return (isinstance(value, numbers.Real) and not isinstance(value, bool)
            and type(value).__name__ != "bool" and math.isfinite(value))


def is_integer(value: object) -> bool:
    """An int or a numpy integer (a bool is not an integer here)."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool) \
        and type(value).__name__ != "bool"


def check_positive(owner: str, name: str, value: float, upper: float | None = None) -> float:
    """``value`` as a float; :class:`ParameterError` naming ``owner.name`` unless it is
    finite and > 0 (and <= ``upper`` if given)."""
    if not (is_number(value) and value > 0):
        raise ParameterError(f"{owner}.{name} must be a finite number > 0, got {value!r}")
    if upper is not None and value > upper:
        raise ParameterError(f"{owner}.{name} must be at most {upper:g}, got {value!r}")
    return float(value)


def check_nonnegative(owner: str, name: str, value: float, upper: float | None = None) -> float:
    """``value`` as a float; :class:`ParameterError` naming ``owner.name`` unless it is
    finite and >= 0 (and <= ``upper`` if given)."""
    if not (is_number(value) and value >= 0):
        raise ParameterError(f"{owner}.{name} must be a finite number >= 0, got {value!r}")
    if upper is not None and value > upper:
        raise ParameterError(f"{owner}.{name} must be at most {upper:g}, got {value!r}")
    return float(value)


def check_count(name: str, value: object, upper: int, why: str = "") -> int:
    """``value`` as an int; :class:`ParameterError` naming ``name`` unless it is an integer
    in [1, upper] (``why`` says where the bound comes from)."""
    if not (is_integer(value) and value >= 1):
        raise ParameterError(f"{name} must be >= 1 and an integer, got {value!r}")
    if value > upper:
        raise ParameterError(f"{name} must be at most {upper}{why}, got {value!r}")
    return int(value)


class RerunUnavailable(RuntimeError):
    """The Rerun viewer or server cannot be reached or started; the message says why."""


class OutputError(RuntimeError):
    """An output file could not be written (disk full, I/O error); the message names the file
    and the reason. The previous file under that name, if any, is left as it was."""


class RecordingIncomplete(OutputError):
    """A Rerun recording could not be written completely (flush failed or timed out, or the
    file does not verify); no file is left under the target's name."""


class WorkerLost(RuntimeError):
    """A study's batch ran on a worker process that died (killed, as by the out-of-memory
    killer) on its first run and on every retry; the message names the batch, and its runs
    once the study knows them (``batch``: its index in the study's batches)."""

    def __init__(self, message: str, batch: int | None = None) -> None:
        super().__init__(message)
        self.batch = batch


class StudyIncomplete(WorkerLost):
    """A study stopped at a batch lost for good (:class:`WorkerLost`); ``document`` is the
    study document of the runs that finished, marked ``"incomplete"`` with the runs that are
    missing (the command writes it to ``--json``, exit 1)."""

    def __init__(self, message: str, document: dict, batch: int | None = None) -> None:
        super().__init__(message, batch)
        self.document = document
