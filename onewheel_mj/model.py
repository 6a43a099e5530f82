"""Build the MuJoCo rig from the MJCF and the parameter dataclasses.

``models/onewheel_rig.xml`` (installed as ``onewheel_mj/models``) holds the
rig's structure; :func:`build_spec` rewrites every physical number from
:class:`~onewheel_mj.params.RigParams` through MjSpec, so the MJCF used at run
time always carries the dataclass's numbers; the friction mode edits the spec itself
(its elements once per process, :meth:`~onewheel_mj.friction.FrictionConfig.edit_structure`,
on a template every build copies; its numbers per build,
:meth:`~onewheel_mj.friction.FrictionConfig.configure_spec`).

What is compiled is a run spec's rig (:class:`~onewheel_mj.params.RigParams`) and model
settings (:class:`~onewheel_mj.spec.ModelSettings`): ``build_model(spec)`` or
``build_model(rig=..., model=...)``. Variants (fields of the model settings):

* ``spring``: ``"callback"`` (default) puts the extra stiffness k1' outside
  +-a in the ``mjcb_passive`` callback; ``"native"`` uses a second fixed
  tendon on z1 - z2 with stiffness k1' and a springlength dead band (-a, a),
  MuJoCo's own equivalent (a cross-check, and no callback is needed for it).
* ``actuator``: ``"callback"`` (default) gives the cylinder its 2nd-order
  valve dynamics via ``mjcb_act_dyn``; ``"bare"`` drops that stage (force =
  77 * delayed voltage, no callback) and is only for the benchmark's limit.
"""

from __future__ import annotations

import functools
import os
import threading
from importlib import resources

import mujoco
import numpy as np

from onewheel_mj.mjcb import python_installed, suspended
from onewheel_mj.params import ParameterError, RigParams
from onewheel_mj.spec import (  # noqa: F401 (CONTROL_DT, MIN/MAX_TIMESTEP: re-exported)
    CONTROL_DT,
    INTEGRATORS,
    MAX_TIMESTEP,
    MIN_TIMESTEP,
    ModelSettings,
    RunSpec,
    validate_timestep,
)

RIG_TAG = "onewheel_rig"
RIG_MAGIC = 20040517.0
TAG_VERSION = 3.0  # 3: the valve and air families (17 entries)
# Layout of the tag numeric (the compiled callbacks read the same indices).
TAG_MAGIC, TAG_VERSION_IDX, TAG_BODY_DOF, TAG_WHEEL_DOF, TAG_K1X, TAG_A = range(6)
TAG_CYL_ACT, TAG_WN, TAG_ZETA, TAG_SPRING_ON, TAG_EXACT_STEP = range(6, 11)
TAG_DEAD_BAND, TAG_NEG_GAIN, TAG_DRIVE_LIMIT = range(11, 14)
TAG_AIR_K, TAG_AIR_C, TAG_AIR_PER_VOLT = range(14, 17)
TAG_SIZE = 17

# Euler and implicitfast: semi-implicit Euler (implicitfast with implicit damping), first
# order; against the ODE, 0.74 % of RMS z1 at 0.5 ms passive and 2.0-2.1 % in closed loop
# (Methods C, D; scripts/convergence_physics.py). RK4: 4th order, also in closed loop: every
# stage reads the delayed valve voltage at the step's start (the callbacks'
# step_start_time; the delayed voltage switches on step boundaries only) and the vibrator
# integrates fe's slope (below), so the stages see both inputs exactly. Under RK4 the
# actuator callback writes the filter's true derivative (its exact-step form is exact only
# for an Euler update of act). The spring's kinks at +-a limit it to about 1e-7 of RMS z1.
INTEGRATOR_ENUMS = {name: getattr(mujoco.mjtIntegrator, "mjINT_" + name.upper())
                    for name in INTEGRATORS}
# Integrators whose vibrator is driven by fe's slope (act = fe; see build_spec).
RAMPED_INTEGRATORS = ("RK4",)
# MuJoCo's enums of the solver options that take names (their names:
# onewheel_mj.spec.SOLVER_CHOICES): option -> (enum, prefix of its members).
SOLVER_ENUMS = {"cone": ("mjtCone", "mjCONE_"), "solver": ("mjtSolver", "mjSOL_")}


# Bump stops' constraint time constant [s] (a stiff rubber stop: 10 steps of 0.5 ms).
STOP_TIMECONST = 0.005


@functools.cache  # the package's files do not move while it runs
def model_path() -> str:
    """Filesystem path of the rig's MJCF (works from a checkout and from an installed wheel)."""
    return str(resources.files("onewheel_mj.models").joinpath("onewheel_rig.xml"))


def build_spec(rig: RigParams, settings: ModelSettings) -> mujoco.MjSpec:
    """The rig's MjSpec with every number taken from ``rig`` and ``settings``."""
    p = rig
    act = p.actuator
    spec = _template(type(settings.friction))
    h = settings.step(act.dead_time)
    spec.option.timestep = h
    spec.option.integrator = INTEGRATOR_ENUMS[settings.integrator]
    for key, value in settings.solver:
        if key in SOLVER_ENUMS:
            enum, prefix = SOLVER_ENUMS[key]
            value = getattr(getattr(mujoco, enum), prefix + value.upper())
        setattr(spec.option, key, value)

    # Body and wheel masses are set by the friction mode (contact mode's bushings ride on them).
    spec.body("table").mass = p.table_mass

    # MuJoCo 4 stiffness/damping are polynomial coefficients [a, b, c]: linear term only.
    spec.joint("table_z").stiffness = _linear(p.support_stiffness)
    susp = spec.tendon("suspension")
    susp.stiffness = _linear(p.susp_stiffness)
    susp.damping = _linear(p.susp_damping)
    spec.tendon("tyre").stiffness = _linear(p.tyre_stiffness)
    if settings.susp_travel is not None:
        # Bump stops: a limit on the suspension tendon's length z1 - z2, a stiff soft
        # constraint (MuJoCo wants timeconst >= 2 timesteps).
        susp.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        susp.range = np.array([-settings.susp_travel, settings.susp_travel])
        susp.solref_limit = np.array([max(STOP_TIMECONST, 2 * h), 1.0])

    if settings.spring == "native" and p.susp_extra_stiffness > 0:
        extra = spec.add_tendon()
        extra.name = "suspension_extra"
        extra.stiffness = _linear(p.susp_extra_stiffness)
        extra.springlength = np.array([-p.soft_zone, p.soft_zone])
        extra.wrap_joint("body_z", 1.0)
        extra.wrap_joint("wheel_z", -1.0)

    cyl = spec.actuator("cylinder")
    cyl.gainprm[0] = act.force_per_volt
    cyl.ctrlrange = np.array([-act.max_voltage, act.max_voltage])
    # mj_readCtrl's zero-order hold looks up t - delay among timestamps that carry d.time's
    # accumulated rounding; at exactly t - dead_time it picks the sample one step too old about
    # half the time after ~0.5 s (measured: 18964 of 40000 steps). Half a step of margin makes it
    # select the sample pushed exactly dead_time ago, every step.
    cyl.delay = act.dead_time - 0.5 * h if act.dead_time > 0 else 0.0
    cyl.nsample = int(round(act.dead_time / h)) + 2 if act.dead_time > 0 else 0
    if settings.actuator == "bare":
        cyl.dyntype = mujoco.mjtDyn.mjDYN_NONE
        cyl.actdim = 0
    if settings.integrator in RAMPED_INTEGRATORS:
        # RK4 evaluates the force inside the step: a force held at the midpoint value is only
        # second order there. The vibrator's act holds fe, its ctrl is fe's slope over the
        # step (MujocoRig.step), so every stage sees the piecewise-linear fe(t) exactly.
        vib = spec.actuator("vibrator")
        vib.dyntype = mujoco.mjtDyn.mjDYN_INTEGRATOR
        vib.actdim = 1

    settings.friction.configure_spec(spec, p)
    return spec


_templates: dict[tuple, mujoco.MjSpec] = {}
_templates_lock = threading.Lock()


def _template(mode: type) -> mujoco.MjSpec:
    """The MJCF as parsed, with friction mode ``mode``'s elements added or deleted
    (``edit_structure``): kept per mode and per version of the file, so that a build copies
    it (~0.04 ms) instead of parsing the file and deleting elements again (~1.3 ms)."""
    path = model_path()
    key = (mode, path, os.stat(path).st_mtime_ns)
    with _templates_lock:
        template = _templates.get(key)
        if template is None:
            template = mujoco.MjSpec.from_file(path)
            mode.edit_structure(template)
            _templates[key] = template
        return template.copy()


def _linear(coefficient: float) -> np.ndarray:
    return np.array([coefficient, 0.0, 0.0])


def build_model(spec: RunSpec | None = None, /, *, rig: RigParams | None = None,
                model: ModelSettings | None = None) -> mujoco.MjModel:
    """Compile the rig of a run spec (``build_model(spec)``), or of its two parts
    (``build_model(rig=..., model=...)``, each by default the paper's), and write the
    callback tag.

    Compile *before* installing Python callbacks (compiling with a Python
    ``mjcb_passive``/``mjcb_act_dyn`` installed raises in MuJoCo 4.0).
    """
    if spec is not None:
        if rig is not None or model is not None:
            raise TypeError("pass either a run spec or rig= and model=, not both")
        rig, model = spec.rig, spec.model
    rig = RigParams() if rig is None else rig
    model = ModelSettings() if model is None else model
    if not isinstance(rig, RigParams) or not isinstance(model, ModelSettings):
        raise TypeError(f"build_model takes a RunSpec, or a RigParams and a ModelSettings; got "
                        f"{type(rig).__name__} and {type(model).__name__}")
    validate_timestep(model.timestep, rig.actuator.dead_time, model.friction.max_auto_step)
    mj_spec = build_spec(rig, model)
    if python_installed():
        with suspended():
            compiled = mj_spec.compile()
    else:
        compiled = mj_spec.compile()
    if compiled.npair == 0 and not (compiled.geom_contype | compiled.geom_conaffinity).any():
        # Nothing can collide (every friction mode but contact: its bushings and pairs are
        # gone): MuJoCo's collision stage finds no contact in every RK4 stage of every step.
        # Skipping it gives the same numbers, bit for bit, 8 % sooner (bare mj_step at 5 ms
        # with Coulomb friction: 14.3 against 13.1 us).
        compiled.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    write_tag(compiled, rig, model)
    return compiled


def write_tag(model: mujoco.MjModel, rig: RigParams, settings: ModelSettings) -> None:
    """Fill the ``onewheel_rig`` numeric read by the callbacks."""
    p = rig
    tag_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, RIG_TAG)
    adr = model.numeric_adr[tag_id]
    if model.numeric_size[tag_id] != TAG_SIZE:
        raise RuntimeError(f"rig tag has {model.numeric_size[tag_id]} entries, expected {TAG_SIZE}")
    tag = model.numeric_data[adr : adr + TAG_SIZE]
    tag[TAG_MAGIC] = RIG_MAGIC
    tag[TAG_VERSION_IDX] = TAG_VERSION
    # Slide joints only: a joint's dof address is also its qpos address, and the
    # callbacks index both qpos and qvel with it.
    tag[TAG_BODY_DOF] = model.jnt_dofadr[model.joint("body_z").id]
    tag[TAG_WHEEL_DOF] = model.jnt_dofadr[model.joint("wheel_z").id]
    tag[TAG_K1X] = p.susp_extra_stiffness
    tag[TAG_A] = p.soft_zone
    tag[TAG_CYL_ACT] = model.actuator("cylinder").id
    tag[TAG_WN] = p.actuator.natural_freq
    tag[TAG_ZETA] = p.actuator.damping_ratio
    tag[TAG_SPRING_ON] = 1.0 if settings.spring == "callback" else 0.0
    # 1: act is advanced by one Euler update per step (Euler, implicit, implicitfast), so
    # act_dot can encode the filter's exact step; 0: RK4 needs the true derivative.
    tag[TAG_EXACT_STEP] = 0.0 if settings.integrator == "RK4" else 1.0
    # the valve and air families (docs/model.md §5.1-§5.3); 0, 1, 0 and zeros are off
    act = p.actuator
    tag[TAG_DEAD_BAND], tag[TAG_NEG_GAIN] = act.dead_band, act.negative_gain
    tag[TAG_DRIVE_LIMIT] = 0.0 if act.force_rate_limit == 0.0 else act.drive_limit
    tag[TAG_AIR_K], tag[TAG_AIR_C] = act.air_stiffness, act.air_damping
    tag[TAG_AIR_PER_VOLT] = act.air_per_volt


def is_rig(model: mujoco.MjModel) -> bool:
    """True for a model built by :func:`build_model` (the callbacks' guard, in Python)."""
    if model.nnumeric == 0:
        return False
    return model.numeric_data[model.numeric_adr[0]] == RIG_MAGIC


def check_tag(model: mujoco.MjModel) -> None:
    """Raise if the rig tag does not fit the model as it is now: another tag version, or
    ``model.opt.integrator`` changed after :func:`build_model` (the valve callback's form
    depends on it; rebuild with ``ModelSettings(integrator=...)``)."""
    adr, size = model.numeric_adr[0], model.numeric_size[0]
    tag = model.numeric_data[adr : adr + size]
    if size != TAG_SIZE or tag[TAG_VERSION_IDX] != TAG_VERSION:
        raise ParameterError(f"rig tag version {tag[TAG_VERSION_IDX]:g} with {size} entries; "
                             f"this onewheel_mj writes version {TAG_VERSION:g}: rebuild the model")
    rk4 = model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    if rk4 != (tag[TAG_EXACT_STEP] == 0.0):
        raise ParameterError(
            "model.opt.integrator was changed after build_model; rebuild with "
            "ModelSettings(integrator=...) so that the valve callback matches it"
        )

