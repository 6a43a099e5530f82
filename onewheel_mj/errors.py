"""Errors that the command line turns into exit codes, importable without loading anything
heavy (``ParameterError``, exit 2, lives in :mod:`onewheel_mj.params`)."""


class RerunUnavailable(RuntimeError):
    """The Rerun viewer or server cannot be reached or started; the message says why."""
