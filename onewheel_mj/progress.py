"""Progress of a study on stderr: a bar with an ETA on a terminal, plain lines otherwise.

A :class:`Progress` is what the studies take as ``progress``. It has two calls:

- ``progress.update(done, total, message)`` after each finished run of a batch
  (:func:`onewheel_mj.experiments.batch.run_specs` calls it); ``message`` reads
  ``"what: detail"``, e.g. ``"[5 Hz] method B: seed 3 body_acc 0.9645 m/s^2, 1.20 s"``.
  The part before the first ``": "`` names the batch (the bar's title), the rest is shown
  beside it. A batch starts again at ``done == 1``.
- ``progress(message)``: a status line (a calibration step, "[limits] creep at 10 N").

A study also accepts any callable taking one message (e.g. ``list.append``):
:func:`advance` gives it one line per finished run.

On a terminal (stderr is a TTY and the ``CI`` environment variable is unset) each batch is a
``tqdm`` bar with rate and ETA. Piped, redirected or under ``CI``, the same facts are plain
lines: one when a batch finishes and at most one every :attr:`Progress.interval` seconds
while it runs, each with the count and an ETA. ``Progress(enabled=False)`` (``--quiet``)
prints nothing.
"""

from __future__ import annotations

import os
import sys
import time
from typing import TextIO

PLAIN_INTERVAL = 10.0  # s between plain progress lines of one batch


def advance(progress, done: int, total: int, message: str) -> None:
    """Tell ``progress`` that run ``done`` of ``total`` finished: its ``update`` if it has
    one (a :class:`Progress`), else one line ``"message (done/total)"``."""
    update = getattr(progress, "update", None)
    if update is not None:
        update(done, total, message)
    else:
        progress(f"{message} ({done}/{total})")


def interactive(stream: TextIO) -> bool:
    """Whether ``stream`` gets bars: a terminal with a width, and not under CI (``CI`` unset
    or false)."""
    ci = os.environ.get("CI", "").strip().lower()
    if ci and ci not in ("0", "false", "no"):
        return False
    isatty = getattr(stream, "isatty", None)
    if not (isatty and isatty()):
        return False
    try:  # a terminal that reports no width (a bare pty) would show empty bars
        return os.get_terminal_size(stream.fileno()).columns >= 20
    except (AttributeError, OSError, ValueError):
        return True


def _eta(elapsed: float, done: int, total: int) -> str:
    if done <= 0 or done >= total:
        return ""
    seconds = elapsed / done * (total - done)
    minutes, secs = divmod(round(seconds), 60)
    return f", ETA {minutes}:{secs:02d}" if minutes else f", ETA {secs} s"


class Progress:
    """Study progress on ``stream`` (default: stderr); see the module docstring.

    Parameters
    ----------
    enabled : bool
        False prints nothing (``--quiet``).
    stream : text stream, optional
        Where to write; default :data:`sys.stderr` at the time of each call.
    bar : bool or None
        True: tqdm bars; False: plain lines; None (default): bars on an interactive
        terminal only (:func:`interactive`).
    interval : float
        Seconds between plain lines of one batch (the last run of a batch is always shown).
    """

    def __init__(self, enabled: bool = True, stream: TextIO | None = None,
                 bar: bool | None = None, interval: float = PLAIN_INTERVAL) -> None:
        self.enabled = enabled
        self._stream = stream
        self._bar_wanted = bar
        self.interval = interval
        self._bar = None
        self._start = 0.0
        self._last_line = 0.0

    @property
    def stream(self) -> TextIO:
        return self._stream or sys.stderr

    def _bars(self) -> bool:
        return interactive(self.stream) if self._bar_wanted is None else self._bar_wanted

    def __call__(self, message: str) -> None:
        """A status line (above the bar on a terminal)."""
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.write(message, file=self.stream)
        else:
            print(message, file=self.stream, flush=True)

    def update(self, done: int, total: int, message: str = "") -> None:
        """Run ``done`` of ``total`` of the current batch finished; ``message`` describes it."""
        if not self.enabled:
            return
        title, _, detail = message.partition(": ")
        now = time.monotonic()
        if done <= 1 or (self._bar is not None and self._bar.total != total):
            self.close()
            self._start = self._last_line = now
        if self._bars():
            if self._bar is None:
                from tqdm import tqdm

                self._bar = tqdm(total=total, desc=title, file=self.stream, leave=True,
                                 dynamic_ncols=True, unit="run")
            self._bar.set_description_str(title, refresh=False)
            self._bar.set_postfix_str(detail, refresh=False)
            self._bar.update(done - self._bar.n)
            if done >= total:
                self.close()
            return
        if done >= total or now - self._last_line >= self.interval:
            self._last_line = now
            print(f"{message} ({done}/{total}{_eta(now - self._start, done, total)})",
                  file=self.stream, flush=True)

    def close(self) -> None:
        """End the current bar, if any (it stays on screen)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
