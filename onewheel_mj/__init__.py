"""onewheel-mj: a MuJoCo model of a pneumatic active-suspension quarter-car rig.

Layers, top-down (lower layers never import higher ones):
params -> excitation -> model (MJCF) -> callbacks -> backends (MuJoCo, ODE)
-> controllers -> runner / experiments -> outputs (CLI, tables, plots, Rerun).
"""

from onewheel_mj.params import ActuatorParams, FrictionConfig, ParameterError, RigParams
from onewheel_mj.runner import RunResult, run

__all__ = ["ActuatorParams", "FrictionConfig", "ParameterError", "RigParams", "RunResult", "run"]
__version__ = "0.1.0"
