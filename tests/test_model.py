"""The MJCF and its builder: every variant loads and steps without a MuJoCo warning,
carries the dataclass's numbers, and is written in the project's MJCF style."""

import re
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from onewheel_mj import callbacks, friction
from onewheel_mj.excitation import band_limited_noise
from onewheel_mj.model import build_model, is_rig, model_path
from onewheel_mj.params import FrictionConfig, ParameterError, RigParams
from onewheel_mj.spec import ModelSettings, RunSpec

VARIANTS = {
    "none": ModelSettings(),
    "coulomb": ModelSettings(friction=FrictionConfig.from_level("coulomb", 3.0)),
    "contact": ModelSettings(friction=FrictionConfig.from_level("contact", 3.0)),
    "native spring": ModelSettings(spring="native"),
    "bare": ModelSettings(spring="native", actuator="bare"),
    "rk4 0.25 ms": ModelSettings(integrator="RK4", timestep=2.5e-4),
}


@pytest.mark.parametrize("name", list(VARIANTS))
def test_every_variant_steps_a_random_run_without_any_mujoco_warning(name):
    model = build_model(model=VARIANTS[name])
    data = mujoco.MjData(model)
    exc = band_limited_noise(2.0, 5.0, 1.43e-3, 0, RigParams().support_stiffness)
    steps = int(round(2.0 / model.opt.timestep))
    forces = exc.force_at_midpoints(0.0, model.opt.timestep, steps)
    with callbacks.installed("python"):
        for k in range(steps):
            data.ctrl[0] = 2.0 * np.sin(0.01 * k)  # a moving valve voltage
            data.ctrl[1] = forces[k]
            mujoco.mj_step(model, data)
    assert all(w.number == 0 for w in data.warning), [w.number for w in data.warning]
    assert np.all(np.isfinite(data.qpos)) and np.abs(data.qpos[:3]).max() < 0.05


def test_the_compiled_model_carries_the_dataclass_numbers():
    params = RigParams(body_mass=40.0, susp_damping=321.0, tyre_stiffness=9e4).replace(
        **{"actuator.force_per_volt": 70.0, "actuator.dead_time": 0.02})
    model = build_model(rig=params)
    assert model.body("body").mass[0] == 40.0
    assert model.tendon_damping[model.tendon("suspension").id] == 321.0
    assert model.tendon_stiffness[model.tendon("tyre").id] == 9e4
    assert model.actuator("cylinder").gainprm[0] == 70.0
    # half a step of margin below the dead time: see model.build_spec
    assert model.actuator_delay[model.actuator("cylinder").id] == pytest.approx(
        0.02 - 0.5 * model.opt.timestep)
    assert is_rig(model)


def test_contact_mode_keeps_the_total_masses_and_adds_only_the_bushings():
    model = build_model(model=VARIANTS["contact"])
    bushings = [model.body(n).mass[0] for n in ("body_bushing_left", "body_bushing_right")]
    assert model.body("body").mass[0] + sum(bushings) == pytest.approx(46.16, abs=1e-12)
    assert model.npair == 4 and model.nq == 7
    assert build_model().nq == 3 and build_model().npair == 0


@pytest.mark.parametrize("kwargs,needle", [
    (dict(timestep=7e-4), "timestep"),
    (dict(timestep=6e-3), "timestep"),
    (dict(spring="magic"), "spring"),
    (dict(integrator="Verlet"), "integrator"),
])
def test_bad_model_options_raise_naming_the_value(kwargs, needle):
    with pytest.raises(ParameterError, match=needle):
        ModelSettings(**kwargs)


def test_mjcf_has_a_reference_beside_every_rig_parameter_and_two_cameras():
    text = open(model_path()).read()
    for number in ("46.16", "13.4", "1.28", "6800", "100000", "400", "0.035"):
        lines = [ln for ln in text.splitlines() if f'"{number}' in ln or f" {number}" in ln]
        assert lines and all("Reference:" in ln for ln in lines if "=" in ln), number
    assert len(re.findall(r"<camera ", text)) >= 2 and '<key name="rest"' in text


@pytest.mark.parametrize("sub", ["run", "reproduce", "sweep", "compare", "replay"])
def test_every_subcommand_has_help(sub):
    proc = subprocess.run([sys.executable, "-m", "onewheel_mj.cli", sub, "--help"],
                          capture_output=True, text=True)
    assert proc.returncode == 0 and "usage: onewheel" in proc.stdout, proc.stderr


def test_changing_the_integrator_after_building_is_refused_when_stepping():
    from onewheel_mj.backends.mujoco_rig import MujocoRig
    from onewheel_mj.excitation import zero_force

    rig = MujocoRig(zero_force(1.0, 1e5), settings=ModelSettings(integrator="implicitfast"))
    rig.model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    with callbacks.installed("python"), pytest.raises(ParameterError, match="integrator"):
        rig.advance(1.0)


def _model_arrays(model: mujoco.MjModel) -> dict:
    return {name: np.array(getattr(model, name)) for name in dir(model)
            if not name.startswith("_") and isinstance(getattr(model, name), np.ndarray)}


def test_a_build_from_the_kept_template_equals_one_from_the_file():
    """build_model copies a per-mode template (the MJCF parsed once, the friction mode's
    elements deleted once): a build must not edit the template for the next one, and a
    model from the template must equal one from a freshly parsed file, array for array."""
    import onewheel_mj.model as model_module

    contact = friction.ContactFriction(mu=0.3, preload=5.0)
    coulomb = friction.CoulombFriction(body_force=2.0, wheel_force=1.0)
    variants = [RunSpec(), RunSpec(model=ModelSettings(friction=contact)),
                RunSpec(model=ModelSettings(friction=coulomb)),
                RunSpec(rig=RigParams(body_mass=300.0), model=ModelSettings(susp_travel=0.01))]
    model_module._templates.clear()  # every first build below parses the file
    fresh = []
    for spec in variants:
        model_module._templates.clear()
        fresh.append(_model_arrays(build_model(spec)))
    for spec, first in zip(variants * 2, fresh * 2, strict=True):  # templates kept now
        again = _model_arrays(build_model(spec))
        assert again.keys() == first.keys()
        for name, values in first.items():
            assert np.array_equal(values, again[name], equal_nan=True), name
    assert len(model_module._templates) == 3  # one per friction mode


def test_a_friction_mode_of_ones_own_keeps_the_bushings_unless_it_calls_the_base(monkeypatch):
    """A registered mode that overrides configure_spec without calling it (and has no
    edit_structure of its own) keeps the bushings and their contact pairs; one that calls
    the base's configure_spec loses them."""
    from dataclasses import dataclass
    from typing import ClassVar

    @dataclass(frozen=True)
    class Plain(friction.FrictionConfig):
        mode: ClassVar[str] = "plain"

        @property
        def sliding_force(self) -> float:
            return 0.0

    @dataclass(frozen=True)
    class PairsOnly(Plain):
        mode: ClassVar[str] = "pairs_only"

        def configure_spec(self, spec, params) -> None:
            friction._set_masses(spec, params, 2 * friction.BUSHING_MASS)
            for name in (n for names in friction.BUSHINGS.values() for n in names):
                spec.body(name).mass = friction.BUSHING_MASS

    contact = build_model(model=ModelSettings(friction=friction.ContactFriction(preload=1.0)))
    kept = build_model(model=ModelSettings(friction=PairsOnly()))
    assert (kept.npair, kept.nbody) == (contact.npair, contact.nbody) and kept.npair == 4
    plain, none = build_model(model=ModelSettings(friction=Plain())), build_model()
    assert (plain.npair, plain.nbody) == (none.npair, none.nbody) == (0, none.nbody)
