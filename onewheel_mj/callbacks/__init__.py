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
from collections.abc import Iterator

from onewheel_mj import mjcb
from onewheel_mj.params import ParameterError

IMPLEMENTATIONS = ("python", "compiled")
DEFAULT_IMPLEMENTATION = "compiled"

_lock = mjcb.lock
_current = mjcb.current
_get_passive, _get_act_dyn = mjcb.mujoco.get_mjcb_passive, mjcb.mujoco.get_mjcb_act_dyn
_set = mjcb.install
suspended = mjcb.suspended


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


class Hold:
    """One holder's claim on the installed callbacks; :meth:`release` is idempotent."""

    def __init__(self, registry: _Registry, frame: _Frame) -> None:
        self._registry, self._frame, self._released = registry, frame, False

    @property
    def impl(self) -> str:
        """The implementation actually installed ("python" if the compiled one fell back)."""
        return self._frame.impl

    @property
    def released(self) -> bool:
        return self._released

    def release(self) -> None:
        with _lock:
            if not self._released:
                self._released = True
                self._registry._release(self._frame)


class _Frame:
    def __init__(self, impl: str, installed: tuple, previous: tuple) -> None:
        self.impl, self.installed, self.previous, self.holds = impl, installed, previous, 0


class _Registry:
    """One stack of installations shared by ``with installed()`` blocks and long-lived
    holders such as dm-control environments.

    A request for the implementation already on top joins it; another one is pushed on
    top (saving what was installed). A frame whose holders have all released is popped,
    restoring the callbacks it replaced, as soon as nothing above it is still held, so
    holders may release in any order without removing callbacks from under another.
    """

    def __init__(self) -> None:
        self._frames: list[_Frame] = []

    def acquire(self, impl: str = DEFAULT_IMPLEMENTATION) -> Hold:
        passive, act_dyn = get_callbacks(impl)
        actual = "python" if _is_python(passive) else impl
        with _lock:
            top = self._frames[-1] if self._frames else None
            if top is None or top.impl != actual:
                top = _Frame(actual, (passive, act_dyn), _current())
                self._frames.append(top)
            # Also when joining: other code may have replaced what the frame installed.
            _set(*top.installed)
            top.holds += 1
            return Hold(self, top)

    def installed_pair(self) -> tuple | None:
        """The (passive, act_dyn) pair the stack says is installed, or None.

        Read without the lock (it is read every 10 ms sample of a run): taking a list's
        last item is atomic, and a frame pushed or popped just after the read can make the
        answer stale, as it could the moment the lock was let go."""
        try:
            return self._frames[-1].installed
        except IndexError:
            return None

    def _release(self, frame: _Frame) -> None:
        with _lock:
            frame.holds -= 1
            while self._frames and self._frames[-1].holds == 0:
                _set(*self._frames.pop().previous)

    @property
    def _count(self) -> int:
        """Live holds over all frames (for tests)."""
        return sum(frame.holds for frame in self._frames)


shared_installation = _Registry()


@contextlib.contextmanager
def installed(impl: str = DEFAULT_IMPLEMENTATION) -> Iterator[str]:
    """Install the rig's callbacks for the duration of a ``with`` block.

    Yields the implementation actually installed (``"python"`` if the compiled
    one fell back). On exit, even on error, the block's hold is released: the
    previous callbacks come back unless an environment opened inside the block
    still holds them (then they are restored when it closes).
    """
    hold = shared_installation.acquire(impl)
    try:
        yield hold.impl
    finally:
        hold.release()


def require_installed() -> None:
    """Raise unless the rig's callbacks are the ones in MuJoCo's slots (a rig would silently
    lose its valve dynamics and extra spring stiffness without them)."""
    expected = shared_installation.installed_pair()
    if (expected is None or _get_passive() is not expected[0]
            or _get_act_dyn() is not expected[1]):
        why = ("are not installed" if expected is None
               else "were replaced by other code (mujoco.set_mjcb_passive/act_dyn)")
        raise RuntimeError(
            f"the rig's MuJoCo callbacks {why}: step the rig inside "
            "`with onewheel_mj.callbacks.installed():` (onewheel_mj.run does this)"
        )


def _is_python(callback) -> bool:
    from onewheel_mj.callbacks import python_impl

    return callback is python_impl.passive
