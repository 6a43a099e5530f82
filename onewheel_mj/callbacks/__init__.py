"""The rig's custom MuJoCo callbacks, and their safe installation.

MuJoCo's callbacks are process-global: once installed they run for every model
in the process. Ours are guarded (they act only on models carrying the
``onewheel_rig`` numeric tag) and installed through :func:`installed`, a
context manager that restores whatever was installed before.

Two implementations with identical results:

* ``"python"``: :mod:`onewheel_mj.callbacks.python_impl`, the readable reference;
* ``"compiled"``: :mod:`onewheel_mj.callbacks.compiled`, numba ``@cfunc`` C
  function pointers (no GIL, accepted by ``mujoco.batch.Batch``). If the struct
  layout it relies on does not match the running MuJoCo, it falls back to the
  Python implementation with a warning.

Compile models *before* installing Python callbacks: MuJoCo 4.0 raises
"Python exception raised" when compiling while a Python ``mjcb_passive`` or
``mjcb_act_dyn`` is installed. :func:`onewheel_mj.model.build_model` suspends
installed callbacks around its compile, so it is safe to call inside
:func:`installed`.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator

import mujoco

from onewheel_mj.params import ParameterError

IMPLEMENTATIONS = ("python", "compiled")
DEFAULT_IMPLEMENTATION = "compiled"

_lock = threading.RLock()


def get_callbacks(impl: str) -> tuple:
    """(passive, act_dyn) objects suitable for ``mujoco.set_mjcb_*`` for ``impl``."""
    if impl == "python":
        from onewheel_mj.callbacks import python_impl

        return python_impl.passive, python_impl.act_dyn
    if impl == "compiled":
        from onewheel_mj.callbacks import compiled

        return compiled.callbacks()
    raise ParameterError(
        f"unknown callbacks implementation {impl!r}; choose one of {IMPLEMENTATIONS}"
    )


def _current() -> tuple:
    return mujoco.get_mjcb_passive(), mujoco.get_mjcb_act_dyn()


def _set(passive, act_dyn) -> None:
    mujoco.set_mjcb_passive(passive)
    mujoco.set_mjcb_act_dyn(act_dyn)


@contextlib.contextmanager
def installed(impl: str = DEFAULT_IMPLEMENTATION) -> Iterator[str]:
    """Install the rig's callbacks for the duration of a ``with`` block.

    Yields the implementation actually installed (``"python"`` if the compiled
    one fell back). The previous callbacks are restored on exit, even on error.
    """
    passive, act_dyn = get_callbacks(impl)
    actual = "python" if impl == "compiled" and _is_python(passive) else impl
    with _lock:
        previous = _current()
        _set(passive, act_dyn)
    try:
        yield actual
    finally:
        with _lock:
            _set(*previous)


@contextlib.contextmanager
def suspended() -> Iterator[None]:
    """Temporarily remove any installed passive/act_dyn callbacks (e.g. to compile a model)."""
    with _lock:
        previous = _current()
        _set(None, None)
    try:
        yield
    finally:
        with _lock:
            _set(*previous)


class Installation:
    """A long-lived installation (e.g. for the lifetime of a dm-control environment).

    ``acquire()`` installs on first use; ``release()`` restores the previous
    callbacks when the last holder lets go. Prefer :func:`installed` where a
    ``with`` block fits.
    """

    def __init__(self) -> None:
        self._count = 0
        self._previous: tuple | None = None
        self._impl: str | None = None

    def acquire(self, impl: str = DEFAULT_IMPLEMENTATION) -> str:
        with _lock:
            if self._count == 0:
                passive, act_dyn = get_callbacks(impl)
                self._previous = _current()
                _set(passive, act_dyn)
                self._impl = "python" if _is_python(passive) else impl
            elif impl != self._impl and not (impl == "compiled" and self._impl == "python"):
                raise ParameterError(
                    f"callbacks {self._impl!r} are already installed; cannot also install {impl!r}"
                )
            self._count += 1
            return self._impl

    def release(self) -> None:
        with _lock:
            if self._count == 0:
                return
            self._count -= 1
            if self._count == 0:
                _set(*self._previous)
                self._previous, self._impl = None, None


shared_installation = Installation()


def _is_python(callback) -> bool:
    from onewheel_mj.callbacks import python_impl

    return callback is python_impl.passive
