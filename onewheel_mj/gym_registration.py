"""Gymnasium ids of the one-wheel car tasks, registered when both ``onewheel_mj`` and
``gymnasium`` are imported (in either order) without importing Gymnasium for those who do
not use it: ``import onewheel_mj`` registers at once if Gymnasium is already loaded, else
the first ``import gymnasium`` does (a one-shot import hook). The environment is
:class:`onewheel_mj.tasks.gym_env.OneWheelEnv`, imported by ``gymnasium.make`` only.
"""

from __future__ import annotations

import importlib.util
import sys

# id -> dm-control task name
ENV_IDS = {
    "onewheel/Random5Hz-v0": "random_5hz",
    "onewheel/Random2p5Hz-v0": "random_2p5hz",
    "onewheel/Bump-v0": "bump",
    "onewheel/SineSweep-v0": "sine_sweep",
    "onewheel/Iso8608-v0": "iso8608",
    "onewheel/Road-v0": "road",
}
ENTRY_POINT = "onewheel_mj.tasks.gym_env:OneWheelEnv"
VECTOR_ENTRY_POINT = "onewheel_mj.tasks.gym_vector:make_vector"


def register_envs() -> None:
    """Register :data:`ENV_IDS` with Gymnasium (once; the tasks end their own episodes),
    each with its single environment and its vector environment on the batched engine
    (``gymnasium.make_vec``: :mod:`onewheel_mj.tasks.gym_vector`)."""
    import gymnasium

    for env_id, task in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=ENTRY_POINT,
                               vector_entry_point=VECTOR_ENTRY_POINT, kwargs={"task": task})


# Duck-typed finder and loader (the import system needs only these methods): importing
# importlib.abc would cost more than the rest of `import onewheel_mj`.
class _Loader:
    """Gymnasium's own loader, then :func:`register_envs`."""

    def __init__(self, loader) -> None:
        self.loader = loader

    def create_module(self, spec):
        return self.loader.create_module(spec)

    def exec_module(self, module) -> None:
        self.loader.exec_module(module)
        register_envs()


class _WhenImported:
    """Finds nothing itself; on the first import of gymnasium it wraps the real loader."""

    def find_spec(self, name, path, target=None):
        if name != "gymnasium":
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.loader is not None:
            spec.loader = _Loader(spec.loader)
        return spec


def register_when_imported() -> None:
    """Register now if Gymnasium is loaded, later when it is, never if it is not installed."""
    if "gymnasium" in sys.modules:
        register_envs()
    elif not any(isinstance(f, _WhenImported) for f in sys.meta_path):
        try:
            installed = importlib.util.find_spec("gymnasium") is not None
        except (ImportError, ValueError):
            installed = False
        if installed:
            sys.meta_path.insert(0, _WhenImported())
