"""MuJoCo's process-global callback slots used by the rig (mjcb_passive, mjcb_act_dyn).

The lowest layer that touches them: :mod:`onewheel_mj.model` uses :func:`suspended`
around its compile, :mod:`onewheel_mj.callbacks` installs the rig's callbacks. One
lock serialises every change of the slots.
"""

from __future__ import annotations

import contextlib
import ctypes
import threading
from collections.abc import Iterator

import mujoco

lock = threading.RLock()


def current() -> tuple:
    """The installed (passive, act_dyn) pair."""
    return mujoco.get_mjcb_passive(), mujoco.get_mjcb_act_dyn()


def install(passive, act_dyn) -> None:
    """Put ``passive`` and ``act_dyn`` (callables, ctypes pointers or None) in the slots."""
    mujoco.set_mjcb_passive(passive)
    mujoco.set_mjcb_act_dyn(act_dyn)


def python_installed() -> bool:
    """True if a slot holds a Python callable (compiled C callbacks do not stop a compile)."""
    return any(cb is not None and not isinstance(cb, ctypes._CFuncPtr) for cb in current())


@contextlib.contextmanager
def suspended() -> Iterator[None]:
    """Empty both slots for the duration of the block, holding the lock throughout (MuJoCo
    4.0 cannot compile a model while a Python mjcb_passive or mjcb_act_dyn is installed).

    Another thread stepping a rig with Python callbacks during the block would step
    without them: build models before stepping in other threads, or use the compiled
    callbacks (with them installed, :func:`onewheel_mj.model.build_model` does not suspend).
    """
    with lock:
        previous = current()
        install(None, None)
        try:
            yield
        finally:
            install(*previous)
