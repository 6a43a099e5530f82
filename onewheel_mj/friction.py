"""Guide friction modes (docs/model.md §13): one class per mode, by name in ``FRICTION_MODES``.

============  ============================================  =====================  ===========
mode          what rubs                                     parameters             backends
============  ============================================  =====================  ===========
``none``      nothing: ideal guides                         -                      all
``coulomb``   joint ``frictionloss`` on the body and        ``body_force``,        mujoco
              wheel slide joints (a Coulomb force [N])      ``wheel_force``
``contact``   two bushing geoms per mass pressed against    ``mu``, ``preload``    mujoco
              the pole geoms by a normal ``preload`` [N]
              each: real MuJoCo contacts, sliding friction
              ``2 mu preload`` per mass
============  ============================================  =====================  ===========

Every mode is a frozen dataclass derived from :class:`FrictionConfig` with

* ``mode`` (its name), ``sliding_force`` (the nominal sliding friction on each of body
  and wheel [N]) and ``backends`` (the backends that can simulate it; ``supports``);
* ``from_level(level, mu=...)``: the mode giving sliding friction ``level`` [N];
* ``edit_structure(spec)`` (a classmethod: elements added or deleted, applied once per
  process to a template every build copies) and ``configure_spec(spec, params)`` (its
  numbers, per build): its edit of the rig's MjSpec (called by
  :func:`onewheel_mj.model.build_spec`; the spec is passed in, so this module needs
  neither mujoco nor scipy);
* ``to_dict()`` / :meth:`FrictionConfig.from_dict`, ``describe()`` (the numbers a study
  reports) and ``summary()`` (a run's metadata).

:func:`friction_mode` (``friction_mode("contact", mu=0.3, preload=5)``) and
``FrictionConfig.from_level("coulomb", 2.0)`` build the mode by name; a mode class builds
itself (``ContactFriction(mu=0.3, preload=5)``, ``NoFriction()``).

A new mode is a subclass decorated with :func:`register_mode`.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np

from onewheel_mj.errors import ParameterError, check_nonnegative, check_positive

BACKENDS = ("mujoco", "ode", "ode2")
BUSHING_MASS = 0.05  # kg per bushing (taken out of the body/wheel mass in contact mode)
BUSHING_STIFFNESS = 1000.0  # N/m, horizontal preload spring of a bushing
BUSHINGS = {
    "body": ("body_bushing_left", "body_bushing_right"),
    "wheel": ("wheel_bushing_left", "wheel_bushing_right"),
}
DEFAULT_MU = 0.3
# Every mode's parameters at their neutral values. Run-spec files of version 1 may hold all
# of them on every mode: FrictionConfig.from_dict drops another mode's parameter at this value.
_NEUTRAL = {"body_force": 0.0, "wheel_force": 0.0, "mu": DEFAULT_MU, "preload": 0.0}

FRICTION_MODES: dict[str, type[FrictionConfig]] = {}


def friction_mode(mode: str = "none", **parameters: float) -> FrictionConfig:
    """The registered mode named ``mode`` with ``parameters`` (``friction_mode("coulomb",
    body_force=2.0)``); an unknown mode or a parameter the mode does not take raises
    :class:`ParameterError` naming it."""
    mode_cls = _mode_class(mode)
    mode_cls.check_parameters(parameters)
    return mode_cls(**parameters)


def _mode_class(mode: str) -> type[FrictionConfig]:
    mode_cls = FRICTION_MODES.get(mode)
    if mode_cls is None:
        raise ParameterError(f"unknown friction mode {mode!r}; choose one of "
                             f"{', '.join(FRICTION_MODES)}")
    return mode_cls


class FrictionConfig:
    """How the masses rub on the guide poles: the base of the mode classes (docs/model.md §13).

    Not built itself: build a mode class, or a mode by name with :func:`friction_mode`.
    """

    mode: ClassVar[str]
    backends: ClassVar[tuple[str, ...]] = ("mujoco",)
    # The coarsest physics step the ``auto`` timestep may take in this mode (None: no limit
    # of the mode's own; onewheel_mj.spec.model.physics_step).
    max_auto_step: ClassVar[float | None] = None

    def __new__(cls, *args, **kwargs):
        if cls is FrictionConfig:
            raise TypeError("FrictionConfig is the base of the friction modes: build a mode "
                            "class (NoFriction(), ...) or friction_mode(name, ...)")
        return super().__new__(cls)

    @classmethod
    def check_parameters(cls, parameters: dict) -> None:
        own = [f.name for f in fields(cls)]
        unknown = sorted(k for k in parameters if k not in own)
        if unknown:
            takes = f"takes {', '.join(own)}" if own else "takes no parameters"
            raise ParameterError(
                f"friction mode {cls.mode!r} {takes}; got {unknown[0]!r}"
            )

    @classmethod
    def from_level(cls, mode: str, level: float = 0.0, mu: float = DEFAULT_MU) -> FrictionConfig:
        """Mode ``mode`` with the same sliding friction force ``level`` [N] on body and wheel.

        A mode class has its own ``from_level(level, mu=...)`` without the name
        (``ContactFriction.from_level(3.0, mu=0.3)``).
        """
        return _mode_class(mode).from_level(level, mu=mu)

    @classmethod
    def from_dict(cls, data: dict) -> FrictionConfig:
        """The inverse of :meth:`to_dict`: ``{"mode": name, **parameters}``.

        A parameter of another mode at its neutral value (``"mu": 0.3``, ``"preload": 0.0``,
        ...) is dropped, since run-spec files of version 1 may hold every mode's parameters
        (``{"mode": "none", "body_force": 0.0, ..., "mu": 0.3, "preload": 0.0}``); at any
        other value it is refused, naming it.
        """
        if not isinstance(data, dict):
            raise ParameterError(f"a friction mode must be a dict with 'mode', got {data!r}")
        data = dict(data)
        mode = data.pop("mode", "none")
        mode_cls = FRICTION_MODES.get(mode)
        if mode_cls is not None:
            own = {f.name for f in fields(mode_cls)}
            data = {k: v for k, v in data.items()
                    if k in own or _NEUTRAL.get(k, object()) != v}
        return friction_mode(mode, **data)

    @property
    def sliding_force(self) -> float:
        """Nominal sliding friction force on each of body and wheel [N]."""
        raise NotImplementedError

    def check_params(self, params) -> None:
        """Raise :class:`ParameterError` if the mode cannot be built on the rig of
        ``params`` (a :class:`~onewheel_mj.params.RigParams`); checked by the run spec before
        any work."""

    def supports(self, backend: str) -> bool:
        """Whether ``backend`` can simulate this friction."""
        return backend in self.backends

    def to_dict(self) -> dict[str, Any]:
        """``{"mode": name, **parameters}``, JSON-ready."""
        return {"mode": self.mode, **{f.name: getattr(self, f.name) for f in fields(self)}}

    def describe(self) -> dict[str, Any]:
        """The mode, its sliding friction ``level`` [N] and its parameters (a study's row)."""
        return {"mode": self.mode, "level": self.sliding_force,
                **{f.name: getattr(self, f.name) for f in fields(self)}}

    def summary(self) -> dict[str, Any]:
        """A run's metadata: mode, sliding force and ``mu`` (None where there are no contacts)."""
        return {"mode": self.mode, "sliding_force": self.sliding_force, "mu": None}

    @classmethod
    def edit_structure(cls, spec) -> None:
        """Add or delete elements of the rig's MjSpec (``mujoco.MjSpec``) for this mode: what
        depends on the mode alone, never on its numbers (the model keeps the result as a
        template per mode, copied for each build). Here: nothing, the MJCF as it is.

        The MJCF holds the bushing bodies and the bushing-pole contact pairs; the built-in
        modes without contacts delete them here, once.
        """

    def configure_spec(self, spec, params) -> None:
        """Set this mode's numbers, masses included, on a spec that
        :meth:`edit_structure` has edited; the bushings, if its ``edit_structure`` kept
        them, are deleted here. A mode of one's own without an ``edit_structure`` of its
        own therefore loses the bushings when it calls this method and keeps them (and
        their contact pairs) when it overrides it without calling it."""
        _set_masses(spec, params, 0.0)
        if spec.body(BUSHINGS["body"][0]) is not None:
            _delete_bushings(spec)


def from_options(mode: str, level: float | None = None, mu: float | None = None,
                 names: tuple[str, str, str] = ("friction", "friction_level", "mu"),
                 ) -> FrictionConfig:
    """The mode named ``mode`` with sliding friction ``level`` [N] and, for modes with
    contacts, coefficient ``mu``: what ``--friction``, ``--friction-level`` and ``--mu`` (or
    the runner's keywords, named by ``names``) describe. A level for a mode that has no
    friction, or ``mu`` for a mode without it, is an error: an option the mode does not use.
    """
    mode_cls = _mode_class(mode)
    with_friction = [m for m, c in FRICTION_MODES.items() if _has_friction(c)]
    if level and not _has_friction(mode_cls):
        raise ParameterError(f"{names[1]} {level:g} needs {names[0]} "
                             f"{' or '.join(with_friction)}, not {mode!r}")
    takes_mu = [m for m, c in FRICTION_MODES.items() if "mu" in {f.name for f in fields(c)}]
    if mu is not None and mode not in takes_mu:
        raise ParameterError(f"{names[2]} {mu:g} belongs to {names[0]} "
                             f"{' or '.join(takes_mu)}, not to {mode!r}")
    return mode_cls.from_level(level or 0.0, mu=DEFAULT_MU if mu is None else mu)


# The mode a sliding friction level alone selects on a rig without friction (a sweep of
# ``friction_level`` from the frictionless spec).
LEVEL_MODE = "coulomb"


def _has_friction(mode_cls: type[FrictionConfig]) -> bool:
    return bool(mode_cls.from_level(1.0).sliding_force)


def with_level(friction: FrictionConfig, level: float) -> FrictionConfig:
    """``friction``'s mode at sliding friction ``level`` [N] (its ``mu`` kept); a mode without
    friction becomes :data:`LEVEL_MODE`."""
    mode = friction.mode if _has_friction(type(friction)) else LEVEL_MODE
    return FrictionConfig.from_level(mode, level, mu=_mu(friction))


def with_mode(friction: FrictionConfig, mode: str) -> FrictionConfig:
    """Mode ``mode`` at ``friction``'s sliding friction level and ``mu`` (a sweep of
    ``model.friction`` over mode names compares them at the same force)."""
    return FrictionConfig.from_level(mode, friction.sliding_force, mu=_mu(friction))


def _mu(friction: FrictionConfig) -> float:
    """``friction``'s contact coefficient, :data:`DEFAULT_MU` for a mode without one."""
    return getattr(friction, "mu", DEFAULT_MU)


def register_mode(cls: type[FrictionConfig]) -> type[FrictionConfig]:
    """Add a mode class to ``FRICTION_MODES`` under its ``mode`` name."""
    FRICTION_MODES[cls.mode] = cls
    return cls


@register_mode
@dataclass(frozen=True)
class NoFriction(FrictionConfig):
    """Ideal guides: the only mode the ideal ODE backends share with the rig."""

    mode: ClassVar[str] = "none"
    backends: ClassVar[tuple[str, ...]] = BACKENDS

    @classmethod
    def from_level(cls, level: float = 0.0, mu: float = DEFAULT_MU) -> NoFriction:
        check_nonnegative("FrictionConfig", "level", level)
        return cls()

    @property
    def sliding_force(self) -> float:
        return 0.0

    @classmethod
    def edit_structure(cls, spec) -> None:
        """No contacts: the bushings and their pairs go, once per process."""
        _delete_bushings(spec)


@register_mode
@dataclass(frozen=True)
class CoulombFriction(FrictionConfig):
    """Joint ``frictionloss`` on the body and wheel slide joints: Coulomb forces [N]."""

    mode: ClassVar[str] = "coulomb"
    body_force: float = 0.0  # N, Coulomb friction of the body on its guides
    wheel_force: float = 0.0  # N, Coulomb friction of the wheel on its guides

    def __post_init__(self) -> None:
        for name in ("body_force", "wheel_force"):
            check_nonnegative("FrictionConfig", name, getattr(self, name))

    @classmethod
    def from_level(cls, level: float = 0.0, mu: float = DEFAULT_MU) -> CoulombFriction:
        return cls(body_force=level, wheel_force=level)

    @property
    def sliding_force(self) -> float:
        return max(self.body_force, self.wheel_force)

    @classmethod
    def edit_structure(cls, spec) -> None:
        """No contacts (the friction is the joints' own): the bushings go, once."""
        _delete_bushings(spec)

    def configure_spec(self, spec, params) -> None:
        super().configure_spec(spec, params)
        spec.joint("body_z").frictionloss = self.body_force
        spec.joint("wheel_z").frictionloss = self.wheel_force


@register_mode
@dataclass(frozen=True)
class ContactFriction(FrictionConfig):
    """Bushings pressed against the poles by ``preload`` [N each, two per mass], friction
    coefficient ``mu``: real MuJoCo contacts, sliding friction ``2 mu preload`` per mass."""

    mode: ClassVar[str] = "contact"
    # The pairs' solref time constant (2 ms, the MJCF) must be at least two steps, or
    # MuJoCo raises it to two steps and the contacts soften with the step: 1 ms at most.
    max_auto_step: ClassVar[float | None] = 1e-3
    mu: float = DEFAULT_MU  # bushing-pole friction coefficient
    preload: float = 0.0  # N, normal force per bushing

    def __post_init__(self) -> None:
        check_nonnegative("FrictionConfig", "preload", self.preload)
        check_positive("FrictionConfig", "mu", self.mu)

    @classmethod
    def from_level(cls, level: float = 0.0, mu: float = DEFAULT_MU) -> ContactFriction:
        check_nonnegative("FrictionConfig", "level", level)
        check_positive("FrictionConfig", "mu", mu)
        return cls(mu=mu, preload=level / (2.0 * mu))

    @property
    def sliding_force(self) -> float:
        return 2.0 * self.mu * self.preload

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "bushings_per_mass": 2}

    def summary(self) -> dict[str, Any]:
        return {**super().summary(), "mu": self.mu}

    def check_params(self, params) -> None:
        bushing_total = 2 * BUSHING_MASS
        if min(params.body_mass, params.wheel_mass) <= bushing_total:
            raise ParameterError(
                f"friction mode 'contact' needs body_mass and wheel_mass above the bushings' "
                f"{bushing_total} kg, got {params.body_mass:g} and {params.wheel_mass:g} kg"
            )

    def configure_spec(self, spec, params) -> None:
        self.check_params(params)
        bushing_total = 2 * BUSHING_MASS
        _set_masses(spec, params, bushing_total)
        for mass, names in BUSHINGS.items():
            for name in names:
                side = -1.0 if name.endswith("left") else 1.0
                joint = spec.joint(f"{name}_x")
                joint.stiffness = np.array([BUSHING_STIFFNESS, 0.0, 0.0])
                # The spring's rest point lies beyond the pole, so at contact it presses
                # with `preload` newtons towards the pole.
                joint.springref = side * self.preload / BUSHING_STIFFNESS
                spec.body(name).mass = BUSHING_MASS
            for pair in spec.pairs:
                if pair.name.startswith(mass):
                    pair.friction = np.array([self.mu, self.mu, 0.005, 1e-4, 1e-4])


def _set_masses(spec, params, bushing_total: float) -> None:
    """Body and wheel masses, less the bushings that ride on them [kg]."""
    spec.body("body").mass = params.body_mass - bushing_total
    spec.body("wheel").mass = params.wheel_mass - bushing_total


def _delete_bushings(spec) -> None:
    for names in BUSHINGS.values():
        for name in names:
            spec.delete(spec.body(name))
    for pair in list(spec.pairs):
        spec.delete(pair)
