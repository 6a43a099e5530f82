"""onewheel-mj: a MuJoCo model of a pneumatic active-suspension quarter-car rig.

Layers, top-down (lower layers never import higher ones):
params, friction -> excitation -> model (MJCF) -> callbacks -> backends (MuJoCo, ODE)
-> controllers -> runner / experiments -> outputs (CLI, tables, plots, Rerun).

``run`` and ``RunResult`` are loaded on first use, so that the parameter modules
(``params``, ``friction``) import without MuJoCo.
"""

from onewheel_mj.friction import FrictionConfig
from onewheel_mj.params import ActuatorParams, ParameterError, RigParams

__all__ = ["ActuatorParams", "FrictionConfig", "ParameterError", "RigParams", "RunResult", "run"]
__version__ = "0.1.0"


def __getattr__(name: str):
    if name in ("run", "RunResult"):
        from onewheel_mj import runner

        return getattr(runner, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
