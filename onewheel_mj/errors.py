"""Errors that the command line turns into exit codes, importable without loading anything
heavy (``ParameterError``, exit 2, is also importable from :mod:`onewheel_mj.params`)."""


class ParameterError(ValueError):
    """A parameter has an invalid value; the message names it."""


class RerunUnavailable(RuntimeError):
    """The Rerun viewer or server cannot be reached or started; the message says why."""
