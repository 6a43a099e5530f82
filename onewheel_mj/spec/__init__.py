"""One run, as data: :class:`RunSpec`, the frozen and typed specification of a run.

Everything that decides a run's numbers is in its spec: the backend, the rig's
parameters, the MuJoCo model's options, the excitation, the controller, the
settling and recorded times and the seed. A spec's values are validated when it is
made (one error naming the bad value; the controller's name and options, which need
the controllers, when :func:`onewheel_mj.runner.check` or the run builds it), is
hashable, turns into a plain dict with a schema version and back, and travels with
every result (``RunResult.spec``), so that any result file can be run again::

    from onewheel_mj import RunSpec, run
    spec = RunSpec().replace(**{"controller.name": "D", "excitation.bandwidth": 2.5,
                                "rig.actuator.dead_time": 0.015, "seed": 3})
    result = run(spec)
    again = run(RunSpec.from_dict(result.spec.to_dict()))     # the same numbers, bit for bit

:meth:`RunSpec.replace` takes dotted paths to any field. Short names are
accepted where they are unambiguous (see :data:`ALIASES`): a rig parameter
name alone (``actuator.dead_time``, ``susp_damping``), ``road_rms``,
``bandwidth``, ``timestep``, ``friction_level``, ``method``.

The package imports neither MuJoCo nor scipy, nor any layer above the excitation: a
spec is data. Its modules: :mod:`.common` (constants, validators), :mod:`.model`
(:class:`ModelSettings`), :mod:`.excitations` (the kinds, :data:`EXCITATIONS`),
:mod:`.controller` (:class:`ControllerSpec`), :mod:`.run` (:class:`RunSpec`) and
:mod:`.builder` (:func:`spec_from_kwargs`, the keyword form of a spec that
``onewheel_mj.run(**fields)``, the command line and the dm-control tasks share).
What runs a spec (the controller built from its name, the compiled model) is built
by :mod:`onewheel_mj.runner` (``build_controller``, ``check``) and
:func:`onewheel_mj.model.build_model` (``build_model(spec)``).
"""

from onewheel_mj.spec.builder import (
    MODEL_FIELDS,
    RIG_KEYWORDS,
    friction_config,
    rig_keywords,
    spec_from_kwargs,
)
from onewheel_mj.spec.common import (
    BACKENDS,
    CONTROL_DT,
    DEFAULT_DURATION,
    DEFAULT_ROAD_RMS,
    DEFAULT_SETTLE,
    MAX_RUN_SECONDS,
    MAX_SEED,
    check_run_length,
    check_seed,
    samples,
)
from onewheel_mj.spec.controller import (
    ControllerSpec,
    ObjectController,
    as_controller,
    controller_from_dict,
)
from onewheel_mj.spec.excitations import (
    EXCITATIONS,
    BumpExcitation,
    ChirpExcitation,
    CustomExcitation,
    FileExcitation,
    Iso8608Excitation,
    RandomExcitation,
    SineExcitation,
    StepExcitation,
    excitation_from_dict,
)
from onewheel_mj.spec.model import (
    ACTUATORS,
    CALLBACK_IMPLEMENTATIONS,
    INTEGRATORS,
    MAX_TIMESTEP,
    MIN_TIMESTEP,
    SOLVER_CHOICES,
    SOLVER_OPTIONS,
    SPRINGS,
    ModelSettings,
    check_solver,
    check_timestep,
    friction_from_dict,
    model_from_dict,
    validate_timestep,
)
from onewheel_mj.spec.run import (
    ALIASES,
    SCHEMA,
    SCHEMA_VERSION,
    RunSpec,
    resolve,
    rig_from_dict,
)

__all__ = [
    "ACTUATORS", "ALIASES", "BACKENDS", "CALLBACK_IMPLEMENTATIONS", "CONTROL_DT",
    "DEFAULT_DURATION", "DEFAULT_ROAD_RMS", "DEFAULT_SETTLE", "EXCITATIONS", "INTEGRATORS",
    "MAX_RUN_SECONDS", "MAX_SEED", "MAX_TIMESTEP", "MIN_TIMESTEP", "MODEL_FIELDS",
    "RIG_KEYWORDS", "SCHEMA", "SCHEMA_VERSION", "SOLVER_CHOICES",
    "SOLVER_OPTIONS", "SPRINGS", "ControllerSpec", "CustomExcitation", "ModelSettings",
    "ObjectController", "RandomExcitation", "RunSpec", "as_controller", "check_run_length",
    "check_seed", "check_solver", "check_timestep",
    "controller_from_dict", "excitation_from_dict", "friction_from_dict", "model_from_dict",
    "friction_config", "resolve", "rig_from_dict", "rig_keywords", "samples", "spec_from_kwargs",
    "validate_timestep",
    "BumpExcitation", "ChirpExcitation", "FileExcitation", "Iso8608Excitation",
    "SineExcitation", "StepExcitation",
]
