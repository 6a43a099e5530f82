"""RunSpec: validation, dotted replace, the versioned dict form, and reruns from a file."""

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

import onewheel_mj
from onewheel_mj.cli import main
from onewheel_mj.params import FrictionConfig, ParameterError, RigParams
from onewheel_mj.spec import (
    SCHEMA_VERSION,
    ControllerSpec,
    ModelSettings,
    RandomExcitation,
    RunSpec,
)

SHORT = RunSpec(settle=0.2, duration=0.5)


def test_replace_reaches_every_part_by_dotted_path_and_short_name():
    spec = RunSpec().replace(**{
        "controller.name": "D", "controller.g_d": 3000.0, "excitation.bandwidth": 2.5,
        "rig.actuator.dead_time": 0.015, "susp_damping": 350.0, "seed": 3,
        "friction_level": 2.0, "model.timestep": 2.5e-4,
    })
    assert spec.controller == ControllerSpec("D", {"g_d": 3000.0})
    assert spec.excitation == RandomExcitation(bandwidth=2.5)
    assert spec.rig == RigParams().replace(**{"actuator.dead_time": 0.015, "susp_damping": 350.0})
    assert spec.model.friction == FrictionConfig.from_level("coulomb", 2.0)
    assert (spec.model.timestep, spec.seed) == (2.5e-4, 3)
    assert RunSpec() == RunSpec() and hash(spec) == hash(RunSpec.from_dict(spec.to_dict()))


def test_replace_applies_all_changes_before_validating():
    """Backend and model changed together: ode with a non-default integrator alone is refused."""
    euler = RunSpec().replace(integrator="implicitfast")  # not the default (RK4)
    assert euler.replace(backend="ode", model=ModelSettings()).backend == "ode"
    with pytest.raises(ParameterError, match="model.integrator applies to the MuJoCo backend"):
        euler.replace(backend="ode")


@pytest.mark.parametrize("changes,needle", [
    ({"colour": 1}, "unknown spec field 'colour'"),
    ({"rig.colour": 1}, "unknown spec field 'rig.colour'"),
    ({"excitation.bandwidth": 60.0}, "Nyquist"),
    ({"seed": -1}, "seed must be an integer >= 0"),
    ({"seed": True}, "seed must be an integer >= 0"),
    ({"duration": 0.005}, "multiple of 10 ms"),
    ({"backend": "gpu"}, "unknown backend 'gpu'"),
    ({"model.timestep": 3e-4}, "must divide"),
    ({"body_mass": -1.0}, "body_mass"),
    ({"model.callbacks": "fast"}, "callback implementation"),
])
def test_bad_values_raise_one_parameter_error_naming_them(changes, needle):
    with pytest.raises(ParameterError, match=needle):
        RunSpec().replace(**changes)


def test_ode_backends_refuse_friction_and_model_options():
    with pytest.raises(ParameterError, match="no friction"):
        RunSpec(backend="ode", model=ModelSettings(friction=FrictionConfig.from_level(
            "coulomb", 1.0)))
    with pytest.raises(ParameterError, match="model.callbacks"):
        RunSpec(backend="ode2", model=ModelSettings(callbacks="python"))


def test_the_dead_time_is_checked_in_whole_timesteps_where_the_rig_is_known():
    """ModelSettings checks the step against the 10 ms control step only; the run spec and
    the model builder, which know the rig, check the dead time: 0.4 ms divides 10 ms (25
    steps) but not 35 ms (87.5), while 35.2 ms is 88 steps."""
    from onewheel_mj.model import build_model

    settings = ModelSettings(timestep=4e-4)  # a model option alone: no rig, no dead time
    needle = r"actuator.dead_time 0.035 s must be a whole number of timesteps \(0.0004 s\)"
    with pytest.raises(ParameterError, match=needle):
        RunSpec(model=settings)
    with pytest.raises(ParameterError, match=needle):
        build_model(model=settings)
    rig = RigParams().replace(**{"actuator.dead_time": 0.0352})
    assert RunSpec(rig=rig, model=settings).model.timestep == 4e-4
    assert round(0.01 / build_model(rig=rig, model=settings).opt.timestep) == 25
    with pytest.raises(ParameterError, match="divide the 10 ms control step"):
        ModelSettings(timestep=3e-4)


def test_the_dead_time_check_is_given_the_rig_s_dead_time_never_the_control_step(monkeypatch):
    """Every call of validate_timestep while a spec is made carries the rig's dead time
    (20 ms here). ModelSettings used to call it with the 10 ms control step as the dead time,
    a check that could not name the real dead time (calls were [0.01, 0.02])."""
    from onewheel_mj.spec import model as spec_model
    from onewheel_mj.spec import run as spec_run

    dead_times = []

    def spy(timestep, dead_time, max_step=None):
        dead_times.append(dead_time)
        return real(timestep, dead_time, max_step)

    real = spec_model.validate_timestep
    monkeypatch.setattr(spec_model, "validate_timestep", spy)
    monkeypatch.setattr(spec_run, "validate_timestep", spy)
    rig = RigParams().replace(**{"actuator.dead_time": 0.02})
    RunSpec(rig=rig, model=ModelSettings(timestep=5e-4))
    assert dead_times == [0.02]


def test_run_keywords_and_the_command_line_share_one_builder():
    """The same options give the same spec (equal, field for field) through run()'s
    keywords and the command line's options (one builder, spec_from_kwargs)."""
    from onewheel_mj import runner, spec
    from onewheel_mj.cli import build_parser
    from onewheel_mj.cli.args import spec_from_args

    assert runner.spec_from_kwargs is spec.spec_from_kwargs
    args = build_parser().parse_args(
        ["run", "--method", "D", "--friction", "coulomb", "--friction-level", "2",
         "--timestep", "5e-4", "--integrator", "implicitfast", "--susp-travel", "0.02",
         "--set", "body_mass=50", "--seed", "3", "--bandwidth", "2.5", "--callbacks",
         "python"])
    kwargs = dict(method="D", friction="coulomb", friction_level=2.0, timestep=5e-4,
                  integrator="implicitfast", susp_travel=0.02, seed=3, bandwidth=2.5,
                  params=RigParams(body_mass=50.0), callbacks_impl="python")
    assert spec_from_args(args) == spec.spec_from_kwargs(**kwargs)
    with pytest.raises(ParameterError, match="a FrictionConfig carries its own forces"):
        spec.spec_from_kwargs(friction=FrictionConfig.from_level("coulomb", 1.0),
                              friction_level=2.0)


def test_rig_keywords_give_the_builder_back_a_spec_s_rig_and_model():
    """``rig_keywords`` is the builder's inverse for the rig and model: every model field
    off its default comes back equal (a dropped field would come back at its default)."""
    from onewheel_mj.spec import ModelSettings, rig_keywords, spec_from_kwargs

    model = ModelSettings(friction=FrictionConfig.from_level("contact", 3.0), timestep=5e-4,
                          integrator="implicitfast", solver={"solver": "cg", "iterations": 40},
                          spring="native", actuator="bare", susp_travel=0.03,
                          callbacks="python")
    assert all(getattr(model, f.name) != getattr(ModelSettings(), f.name)
               for f in dataclasses.fields(ModelSettings))  # a new field: set it above
    rig = RigParams(body_mass=50.0)
    built = spec_from_kwargs(**rig_keywords(rig, model))
    assert (built.rig, built.model) == (rig, model)


def test_dict_form_round_trips_through_json_with_schema_and_version():
    spec = SHORT.replace(method="skyhook", **{"controller.sky_damping": 100.0,
                                              "excitation.shape": "butterworth", "order": 6})
    data = json.loads(json.dumps(spec.to_dict()))
    assert data["version"] == SCHEMA_VERSION and data["schema"] == "onewheel-mj/run-spec"
    assert RunSpec.from_dict(data) == spec
    assert RunSpec.from_dict({"controller": {"name": "B"}}) == RunSpec(
        controller=ControllerSpec("B"))  # missing fields take their defaults


@pytest.mark.parametrize("data,needle", [
    ({"version": 99}, "version 99"),
    ({"schema": "other"}, "not a run spec"),
    ({"sead": 1}, "unknown run spec field 'sead'"),
    ({"rig": {"mass": 1}}, "unknown field rig.mass"),
    ({"excitation": {"kind": "pothole"}}, "unknown excitation kind 'pothole'"),
    ({"controller": {"name": "x", "object": "Mine"}}, "register it"),
])
def test_from_dict_names_what_it_cannot_read(data, needle):
    with pytest.raises(ParameterError, match=needle):
        RunSpec.from_dict(data)


def test_every_result_carries_its_spec_and_reruns_bit_for_bit():
    spec = SHORT.replace(method="D", seed=4, bandwidth=2.5)
    first = onewheel_mj.run(spec)
    again = onewheel_mj.run(RunSpec.from_dict(json.loads(json.dumps(first.spec.to_dict()))))
    assert first.spec == spec
    for name, values in first.series.items():
        assert np.array_equal(values, again.series[name], equal_nan=True), name


def test_keyword_shorthand_builds_the_same_spec_and_refuses_what_it_would_ignore():
    result = onewheel_mj.run(method="C", seed=2, settle=0.2, duration=0.5)
    assert result.spec == SHORT.replace(method="C", seed=2)
    with pytest.raises(ParameterError, match="friction_level 5 needs friction coulomb or contact"):
        onewheel_mj.run(friction="none", friction_level=5.0)
    with pytest.raises(ParameterError, match="mu 0.5 belongs to friction contact"):
        onewheel_mj.run(friction="coulomb", mu=0.5)
    with pytest.raises(ParameterError, match="not to a controller object"):
        onewheel_mj.run(onewheel_mj.controllers.base.Passive(), method_options={"x": 1})
    with pytest.raises(TypeError, match="takes no run fields"):
        onewheel_mj.run(SHORT, seed=3)


def test_cli_run_spec_reruns_a_result_file_bit_for_bit(tmp_path, capsys):
    first, second = tmp_path / "first.json", tmp_path / "second.json"
    assert main(["run", "--method", "D", "--seed", "5", "--duration", "0.5", "--settle", "0.2",
                 "--set", "actuator.dead_time=0.02", "--json", str(first)]) == 0
    assert main(["run", "--spec", str(first), "--json", str(second)]) == 0
    a, b = json.loads(first.read_text()), json.loads(second.read_text())
    assert a["spec"] == b["spec"] and a["spec"]["rig"]["actuator"]["dead_time"] == 0.02
    keys = ("body_acc", "body_vel", "body_disp", "susp_defl", "tyre_defl", "force", "J")
    assert [a[k] for k in keys] == [b[k] for k in keys]


def test_cli_run_spec_refuses_run_options_beside_it(tmp_path, capsys):
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(SHORT.to_dict()))
    assert main(["run", "--spec", str(path), "--seed", "2"]) == 2
    assert "--seed cannot be combined with --spec" in capsys.readouterr().err


def test_params_and_spec_import_neither_mujoco_nor_scipy():
    code = ("import sys, onewheel_mj.params, onewheel_mj.spec; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'mujoco', 'scipy', "
            "'dm_control', 'numba', 'rerun'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


@pytest.mark.parametrize("text,needle", [
    ('{"controller": 5}', "controller must be a JSON object"),
    ('{"excitation": [1]}', "excitation must be a JSON object"),
    ('{"model": {"friction": {"mode": [1]}}}', "model.friction"),
    ('{"model": {"solver": 5}}', "model.solver must be a JSON object"),
    ('{"rig": {"actuator": 4}}', "rig.actuator must be a JSON object"),
    ('{"controller": {"options": 5}}', "controller options must be NAME=VALUE pairs"),
    ("[1, 2]", "a run spec is a JSON object"),
    ("{", "is not JSON"),
])
def test_cli_run_spec_names_what_is_wrong_in_a_malformed_file(tmp_path, capsys, text, needle):
    path = tmp_path / "spec.json"
    path.write_text(text)
    assert main(["run", "--spec", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err


def test_cli_run_spec_refuses_a_run_option_even_at_its_default_value(tmp_path, capsys):
    """--seed 0 beside a file that says seed 5 would be silently ignored otherwise."""
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(SHORT.replace(seed=5).to_dict()))
    for extra in (["--seed", "0"], ["--duration=10"], ["--method", "A"]):
        assert main(["run", "--spec", str(path), *extra]) == 2
        assert "cannot be combined with --spec" in capsys.readouterr().err


def test_an_options_dataclass_given_as_a_controller_option_runs_and_reruns_from_a_file():
    from onewheel_mj.controllers.observer import ObserverParams

    first = onewheel_mj.run(method="D", method_options={"observer": ObserverParams()},
                            settle=0.2, duration=0.5)
    data = json.loads(json.dumps(first.spec.to_dict()))
    assert isinstance(data["controller"]["options"]["observer"], dict)
    again = onewheel_mj.run(RunSpec.from_dict(data))
    assert np.array_equal(first.series["body_acc"], again.series["body_acc"])


def test_friction_by_mode_name_keeps_the_level_and_a_level_alone_picks_coulomb():
    coulomb = RunSpec().replace(friction_level=2.0).model.friction
    assert coulomb == FrictionConfig.from_level("coulomb", 2.0)
    contact = RunSpec().replace(friction_level=2.0, **{"model.friction": "contact"})
    assert contact.model.friction.sliding_force == pytest.approx(2.0)
    assert contact.model.friction.mode == "contact"
