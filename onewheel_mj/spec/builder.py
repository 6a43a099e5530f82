"""One way to build a run spec from keywords: :func:`spec_from_kwargs`.

``onewheel_mj.run(**fields)``, the command line's options
(:func:`onewheel_mj.cli.args.spec_from_args`) and the dm-control tasks
(:mod:`onewheel_mj.tasks`) all make their :class:`~onewheel_mj.spec.RunSpec` here, so
that a keyword means the same everywhere and is checked once. Every field of
:class:`~onewheel_mj.spec.ModelSettings` is a keyword (:data:`MODEL_FIELDS`), besides the
friction mode and the callback implementation, which take their own keywords.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from onewheel_mj import friction as friction_modes
from onewheel_mj.friction import FrictionConfig
from onewheel_mj.params import ParameterError, RigParams
from onewheel_mj.spec.common import DEFAULT_DURATION, DEFAULT_ROAD_RMS, DEFAULT_SETTLE
from onewheel_mj.spec.controller import as_controller
from onewheel_mj.spec.excitations import CustomExcitation, RandomExcitation
from onewheel_mj.spec.model import ModelSettings
from onewheel_mj.spec.run import RunSpec

# ModelSettings fields given by their own name (friction and callbacks have keywords of
# their own: friction with friction_level and mu, callbacks_impl).
MODEL_FIELDS = tuple(f.name for f in dataclasses.fields(ModelSettings)
                     if f.name not in ("friction", "callbacks"))
# The keywords that describe the rig and its MuJoCo model (what a dm-control task takes).
RIG_KEYWORDS = ("params", "friction", "friction_level", "mu", "callbacks_impl", *MODEL_FIELDS)


def friction_config(friction: str | FrictionConfig = "none", friction_level: float | None = None,
                    mu: float | None = None) -> FrictionConfig:
    """The friction mode of the keywords: a mode name with ``friction_level`` [N] (and
    ``mu`` for the contact mode), or a FrictionConfig, which carries its own forces."""
    if isinstance(friction, FrictionConfig):
        if friction_level is not None or mu is not None:
            raise ParameterError("friction_level and mu describe a friction mode by name; "
                                 "a FrictionConfig carries its own forces")
        return friction
    return friction_modes.from_options(friction, friction_level, mu)


def rig_keywords(rig: RigParams, model: ModelSettings) -> dict[str, Any]:
    """The keywords (:data:`RIG_KEYWORDS`) that give :func:`spec_from_kwargs` this rig and
    model: ``spec_from_kwargs(**rig_keywords(spec.rig, spec.model))`` has ``spec``'s rig
    and model (a dm-control episode's spec is built so, from its Physics)."""
    return {"params": rig, "friction": model.friction, "callbacks_impl": model.callbacks,
            **{name: getattr(model, name) for name in MODEL_FIELDS}}


def spec_from_kwargs(
    method: Any = "A",
    backend: str = "mujoco",
    friction: str | FrictionConfig = "none",
    friction_level: float | None = None,
    bandwidth: float = 5.0,
    duration: float = DEFAULT_DURATION,
    seed: int = 0,
    *,
    road_rms: float = DEFAULT_ROAD_RMS,
    settle: float = DEFAULT_SETTLE,
    shape: str = "ideal",
    order: int = 4,
    params: RigParams | None = None,
    callbacks_impl: str = ModelSettings.callbacks,
    excitation: Any = None,
    method_options: dict | None = None,
    mu: float | None = None,
    **model_fields: Any,
) -> RunSpec:
    """The :class:`RunSpec` the keywords describe.

    ``method`` is a registered method name (``onewheel_mj.controllers.METHODS``) or a
    controller object; ``method_options`` its options (by name only). ``friction`` is a mode
    name with ``friction_level`` [N] of sliding friction on body and wheel (and ``mu`` for
    the contact mode), or a FrictionConfig. ``excitation`` replaces the random road of
    ``bandwidth``, ``road_rms``, ``shape`` and ``order``: a run-spec excitation
    (``onewheel_mj.spec.EXCITATIONS``), or an :class:`~onewheel_mj.excitation.Excitation`
    object (such a spec cannot be written to a file and rebuilt). ``callbacks_impl`` and
    the :data:`MODEL_FIELDS` (``timestep``, ``integrator``, ``solver``, ``spring``,
    ``actuator``, ``susp_travel``) are the MuJoCo model's options
    (:class:`~onewheel_mj.spec.ModelSettings`).
    """
    unknown = sorted(set(model_fields) - set(MODEL_FIELDS))
    if unknown:
        raise TypeError(f"run() got an unexpected keyword argument {unknown[0]!r}")
    friction = friction_config(friction, friction_level, mu)
    if params is not None and not isinstance(params, RigParams):
        raise ParameterError(f"params must be a RigParams, got {params!r}")
    controller = as_controller(method, method_options)
    model = ModelSettings(friction=friction, callbacks=callbacks_impl, **model_fields)
    if excitation is None:
        excitation = RandomExcitation(bandwidth, road_rms, shape, order)
    elif not hasattr(excitation, "build"):
        excitation = CustomExcitation(excitation)
    return RunSpec(backend=backend, rig=params or RigParams(), model=model,
                   excitation=excitation, controller=controller, settle=settle,
                   duration=duration, seed=seed)
