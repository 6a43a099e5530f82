"""Bad inputs, tried as an adversarial user would: every one is rejected before any work.

Each case of the command line must end with exit 2 and one line on stderr that names the
bad value (no traceback), leave no file behind, and start no run; each case of the Python
API must raise :class:`~onewheel_mj.params.ParameterError` naming the value, again before
any run. "Before any run" is enforced, not hoped for: the runner's ``simulate``, its
``make_backend`` (which compiles the MuJoCo model) and the studies' worker pool are
replaced by functions that fail the test if they are reached.

The counts of these tables are the "Reliability" numbers of docs/reliability.md
(``python tests/test_bad_inputs.py`` prints them).
"""

from __future__ import annotations

import contextlib
import io
import os

import numpy as np
import pytest

import onewheel_mj
from onewheel_mj import tasks
from onewheel_mj.cli import main
from onewheel_mj.controllers import make_controller
from onewheel_mj.experiments.tune import tune
from onewheel_mj.params import ActuatorParams, ParameterError, RigParams
from onewheel_mj.spec import ModelSettings


class WorkStarted(AssertionError):
    """A bad input reached the work it should have been rejected before."""


def _no_work(*args, **kwargs):
    raise WorkStarted("a run started before the bad input was rejected")


@pytest.fixture(autouse=True)
def _quickly():
    """A rejection takes well under a second; a case that works instead fails after 20 s."""
    import signal

    def expired(signum, frame):
        raise WorkStarted("still busy after 20 s: the bad input was not rejected up front")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.alarm(20)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)


def _import_everything() -> None:
    """Import every module of the package before any patch: a module first imported while
    ``runner.simulate`` is patched (``from onewheel_mj.runner import simulate``) would keep
    the fake for the rest of the session and fail later tests."""
    import importlib
    import pkgutil

    for info in pkgutil.walk_packages(onewheel_mj.__path__, "onewheel_mj."):
        if info.name.endswith("__main__"):  # runs the command line
            continue
        try:
            importlib.import_module(info.name)
        except ImportError:  # an optional extra (Ray, SALib, ...) that is not installed
            pass


_import_everything()


def _forbid_work(monkeypatch) -> None:
    from onewheel_mj import runner
    from onewheel_mj.experiments import batch

    monkeypatch.setattr(runner, "simulate", _no_work)
    monkeypatch.setattr(runner, "make_backend", _no_work)
    monkeypatch.setattr(batch, "worker_pool", _no_work)
    monkeypatch.setattr(batch, "run_specs", _no_work)


# (argv, a word the one-line message must contain). Every case is run in an empty folder.
CLI_CASES = [
    # -- options the chosen mode does not use ---------------------------------------------
    (["compare", "--option", "foo=1"], "foo"),
    (["reproduce", "--option", "foo=1"], "foo"),
    (["sweep", "--param", "g_d", "--values", "1", "--option", "foo=1"], "foo"),
    (["run", "--option", "foo=1"], "foo"),
    (["reproduce", "--friction-level", "2"], "--friction-level"),
    (["sweep", "--param", "g_d", "--values", "1", "--friction-level", "2"], "--friction-level"),
    (["run", "--friction-level", "2"], "--friction-level"),
    (["run", "--mu", "-1"], "--mu"),
    (["run", "--mu", "0.5"], "--mu"),
    (["run", "--friction", "coulomb", "--friction-level", "2", "--mu", "0.5"], "--mu"),
    (["run", "--order", "-3"], "--order"),
    (["run", "--order", "6"], "--order"),
    (["reproduce", "--order", "2"], "--order"),
    (["run", "--backend", "ode", "--timestep", "0.0003"], "--timestep"),
    (["run", "--backend", "ode", "--timestep", "0.0005"], "--timestep"),
    (["run", "--backend", "ode", "--callbacks", "python"], "--callbacks"),
    (["run", "--backend", "ode", "--integrator", "implicitfast"], "--integrator"),
    # an option typed at its default value is still an option the mode does not use
    (["run", "--backend", "ode", "--timestep", "0.001"], "--timestep"),
    (["run", "--backend", "ode", "--integrator", "RK4"], "--integrator"),
    (["run", "--backend", "ode2", "--callbacks", "compiled"], "--callbacks"),
    (["run", "--backend", "ode", "--susp-travel", "0.01"], "--susp-travel"),
    (["run", "--road", "bump", "--shape", "ideal"], "--shape"),
    (["run", "--road", "step", "--bandwidth", "5"], "--bandwidth"),
    (["run", "--backend", "ode2", "--friction", "coulomb"], "coulomb"),
    (["run", "--voltage", "3"], "--voltage"),
    (["run", "--save", ""], "--save"),
    (["run", "--json", ""], "--json"),
    (["run", "--rerun-save", ""], "--rerun-save"),
    (["reproduce", "--json", ""], "--json"),
    (["compare", "--json", ""], "--json"),
    (["sweep", "--param", "g_d", "--values", "1", "--json", ""], "--json"),
    (["reproduce", "--plots", ""], "--plots"),
    # -- durations, settle, seeds, jobs ---------------------------------------------------
    (["run", "--duration", "1e9"], "duration"),
    (["run", "--settle", "1e9"], "settle"),
    (["run", "--duration", "nan"], "duration"),
    (["run", "--duration", "inf"], "duration"),
    (["run", "--duration", "-1"], "duration"),
    (["run", "--duration", "0"], "duration"),
    (["run", "--duration", "0.005"], "duration"),
    (["run", "--settle", "-0.01"], "settle"),
    (["run", "--settle", "0.015"], "settle"),
    (["reproduce", "--duration", "1e9"], "duration"),
    (["reproduce", "--settle", "1e9"], "settle"),
    (["compare", "--duration", "1e9"], "duration"),
    (["sweep", "--param", "g_d", "--values", "1", "--duration", "1e9"], "duration"),
    (["run", "--seed", "-1"], "seed"),
    (["run", "--seed", str(2**70)], "seed"),
    (["reproduce", "--seeds", "0"], "--seeds"),
    (["reproduce", "--seeds", "-3"], "--seeds"),
    (["reproduce", "--seeds", "100000"], "--seeds"),
    (["sweep", "--param", "g_d", "--values", "1", "--seeds", "0"], "--seeds"),
    (["sweep", "--param", "g_d", "--values", "1", "--seeds", "100000"], "--seeds"),
    (["compare", "--seeds", "0"], "--seeds"),
    (["compare", "--seeds", "100000"], "--seeds"),
    (["reproduce", "--jobs", "0"], "--jobs"),
    (["reproduce", "--jobs", "-2"], "--jobs"),
    (["compare", "--jobs", "0"], "--jobs"),
    (["sweep", "--param", "g_d", "--values", "1", "--jobs", "0"], "--jobs"),
    (["reproduce", "--jobs", "100000"], "--jobs"),
    # -- rig parameters -------------------------------------------------------------------
    (["run", "--set", "actuator=3"], "actuator"),
    (["run", "--set", "body_mass=1e-300"], "body_mass"),
    (["run", "--set", "body_mass=0"], "body_mass"),
    (["run", "--set", "body_mass=-5"], "body_mass"),
    (["run", "--set", "body_mass=nan"], "body_mass"),
    (["run", "--set", "body_mass=x"], "body_mass"),
    (["run", "--set", "wheel_mass=1e-9"], "wheel_mass"),
    (["run", "--set", "actuator.dead_time=2e6"], "dead_time"),
    (["run", "--set", "actuator.dead_time=100"], "dead_time"),
    (["run", "--set", "actuator.dead_time=0.0351"], "dead_time"),
    (["run", "--set", "actuator.max_voltage=inf"], "max_voltage"),
    (["run", "--set", "actuator.foo=1"], "actuator.foo"),
    (["run", "--set", "nonsense=1"], "nonsense"),
    (["run", "--set", "body_mass"], "body_mass"),
    (["run", "--set", "=3"], "=3"),
    # -- model, excitation ----------------------------------------------------------------
    (["run", "--timestep", "0.0003"], "timestep"),
    (["compare", "--timestep", "0.0003"], "timestep"),
    (["reproduce", "--timestep", "0.0003"], "timestep"),
    (["run", "--timestep", "1e-9"], "timestep"),
    (["run", "--timestep", "nan"], "timestep"),
    (["run", "--bandwidth", "0"], "bandwidth"),
    (["run", "--bandwidth", "60"], "bandwidth"),
    (["run", "--bandwidth", "nan"], "bandwidth"),
    (["run", "--bandwidth", "0.01"], "bandwidth"),
    (["reproduce", "--bandwidths", "5", "-1"], "bandwidth"),
    (["run", "--road-rms", "0"], "road_rms"),
    (["run", "--road-rms", "-1"], "road_rms"),
    (["run", "--road-rms", "inf"], "road_rms"),
    (["run", "--friction", "coulomb", "--friction-level", "-1"], "-1"),
    (["run", "--friction", "coulomb", "--friction-level", "nan"], "nan"),
    (["run", "--friction", "contact", "--friction-level", "2", "--mu", "0"], "mu"),
    (["run", "--friction", "contact", "--friction-level", "2", "--mu", "nan"], "mu"),
    (["compare", "--friction-levels", "-1"], "-1"),
    (["compare", "--mu", "0"], "--mu"),
    (["compare", "--preload", "-1"], "--preload"),
    (["compare", "--solver", "impratio=0"], "impratio"),
    (["compare", "--solver", "foo=1"], "foo"),
    (["compare", "--stick-threshold", "-1"], "--stick-threshold"),
    (["compare", "--stick-threshold", "nan"], "--stick-threshold"),
    # -- controllers ----------------------------------------------------------------------
    (["run", "--method", "Z"], "Z"),
    (["run", "--option", "g_d=nan"], "g_d"),
    (["run", "--method", "D", "--option", "observer_sign=3"], "observer_sign"),
    (["run", "--method", "D", "--option", "g_d=x"], "g_d"),
    (["run", "--option", "novalue"], "novalue"),
    (["reproduce", "--option", "g_d=nan"], "g_d"),
    (["reproduce", "--option", "observer_sign=3"], "observer_sign"),
    (["reproduce", "--methods", "A", "Z"], "Z"),
    (["compare", "--methods", "Z"], "Z"),
    (["compare", "--option", "g_d=nan"], "g_d"),
    (["compare", "--option", "observer_sign=3"], "observer_sign"),
    (["sweep", "--param", "g_d", "--values", "nan"], "nan"),
    (["sweep", "--param", "g_d", "--values", "1", "--methods", "Z"], "Z"),
    # -- sweeps ---------------------------------------------------------------------------
    (["sweep", "--param", "friction_level", "--values", "1", "--backend", "ode"], "ODE"),
    (["sweep", "--param", "model.timestep", "--values", "0.0003"], "timestep"),
    (["sweep", "--param", "actuator.dead_time", "--values", "0.035", "-1"], "dead_time"),
    (["sweep", "--param", "actuator.dead_time", "--values", "2e6"], "dead_time"),
    (["sweep", "--param", "body_mass", "--values", "x"], "body_mass"),
    (["sweep", "--param", "nonsense", "--values", "1"], "nonsense"),
    (["sweep", "--param", "excitation.shape", "--values", "square"], "square"),
    (["sweep", "--param", "duration", "--values", "1e9"], "duration"),
    (["sweep", "--param", "seed", "--values", "1"], "seed"),
    # -- more of everything ---------------------------------------------------------------
    (["run", "--friction", "contact", "--friction-level", "2", "--set", "body_mass=0.05"],
     "contact"),
    (["run", "--set", "actuator.dead_time=-0.01"], "dead_time"),
    (["run", "--set", "soft_zone=-1"], "soft_zone"),
    (["run", "--set", "actuator.damping_ratio=0"], "damping_ratio"),
    (["run", "--timestep", "0.002"], "timestep"),  # 35 ms dead time: not whole steps
    (["run", "--timestep", "0.01"], "timestep"),
    (["run", "--timestep", "0.0004"], "dead_time"),
    (["run", "--integrator", "rk4"], "rk4"),
    (["run", "--backend", "bullet"], "bullet"),
    (["run", "--duration", "abc"], "abc"),
    (["run", "--seed", "1.5"], "1.5"),
    (["run", "--shape", "square"], "square"),
    (["run", "--method", "const", "--voltage", "nan"], "voltage"),
    (["run", "--option", "observer_sign=3"], "observer_sign"),
    (["reproduce", "--bandwidths", "60"], "bandwidth"),
    (["reproduce", "--quick", "--seeds", "0"], "--seeds"),
    (["reproduce", "--jobs", "1.5"], "1.5"),
    (["compare", "--friction-levels", "nan"], "nan"),
    (["compare", "--methods", "A", "Z"], "Z"),
    (["compare", "--solver", "cone=round"], "cone"),
    (["compare", "--solver", "iterations=-1"], "iterations"),
    (["compare", "--solver", "iterations=1.5"], "iterations"),
    (["sweep", "--param", "g_d", "--values", "1", "1"], "twice"),
    (["sweep", "--param", "excitation.road_rms", "--values", "1e-3", "--recalibrate"],
     "recalibrate"),
    (["sweep", "--param", "backend", "--values", "ode"], "backend"),
    (["sweep", "--param", "g_d", "--values"], "--values"),
    (["fit", "--rng-seed", "-1"], "-1"),
    (["fit", "--floor", "inf"], "--floor"),
    (["reproduce", "--json", "o", "--plots", "o"], "--plots"),
    (["compare", "--json", "o", "--plots", "o"], "--plots"),
    (["fit", "--option", "bogus=1"], "bogus"),
    (["sensitivity", "--rng-seed", "-1"], "-1"),
    (["montecarlo", "--method", "B", "--vary", "body_mass=+-10%", "--samples", "1000000000"],
     "--samples"),
    (["montecarlo", "--method", "B", "--vary", "g_d=0..100"], "g_d"),
    (["tune", "--method", "skyhook", "--objective", "comfort"], "comfort"),
    # an abbreviation is not an option: --seed is not --seeds, --road is not --road-rms
    (["fit", "--seed", "3"], "--seed"),
    (["freqresp", "--road", "0.002"], "--road"),
    (["reproduce", "--band", "5"], "--band"),
    # -- the audit of issue 22 --------------------------------------------------------------
    (["fit", "--unknowns", "order=1..4"], "butterworth"),  # the shape is ideal
    (["montecarlo", "--method", "B", "--vary", "order=1..4"], "butterworth"),
    (["montecarlo", "--method", "B", "--shape", "butterworth", "--vary", "order=1.5..3"],
     "integer"),
    (["render", "--out", "x.png", "--at-rest", "--method", "D"], "--method"),
    (["render", "--out", "x.png", "--at-rest", "--seed", "3"], "--seed"),
    (["render", "--out", "x.png", "--at-rest", "--scale", "5"], "--scale"),
    (["render", "--out", "x.png", "--fps", "10"], "--fps"),
    # -- files ----------------------------------------------------------------------------
    (["run", "--spec", "missing.json"], "missing.json"),
    (["run", "--save", "no/such/dir/x.npz"], "no/such/dir"),
    (["run", "--json", "no/such/dir/x.json"], "no/such/dir"),
    (["reproduce", "--json", "no/such/dir/x.json"], "no/such/dir"),
]


_FIT = '{"schema": "onewheel-mj/fit", "best": {"params": %s}, "tables": %s}'
_TARGETS = '{"tables": {"2": {"bandwidth": %s, "cells": {"A": {"body_acc": %s}}}}}'
_SEARCH = '{"schema": "onewheel-mj/%s-state", "config": {}, "history": %s}'
_FREQRESP = ('{"schema": "onewheel-mj/freqresp", "version": 1, "methods": {"A": {}}, '
             '"units": {}, "analytic": {}, "meta": {}}')

# (files written in the empty folder first, argv, a word the message must contain): files
# of the right schema and the wrong shape or values.
FILE_CASES = [
    ({"t.json": _TARGETS % ("5.0", "true")}, ["fit", "--targets", "t.json"], "True"),
    ({"t.json": _TARGETS % ("true", "0.87")}, ["fit", "--targets", "t.json"], "bandwidth"),
    ({"f.json": _FIT % ('{"dead_time": 0.02}', "[]")}, ["sweep", "--param", "g_d",
                                                          "--values", "1", "--rig", "fitted",
                                                          "f.json"], "tables"),
    ({"f.json": _FIT % ('{"dead_time": 0.02}', '{"2": {"bandwidth": "fast"}}')},
     ["reproduce", "--rig", "fitted", "f.json"], "bandwidth"),
    ({"f.json": _FIT % ('{"dead_time": [0.02]}', "{}")},
     ["montecarlo", "--method", "B", "--vary", "body_mass=+-1%", "--rig", "fitted",
      "f.json"], "dead_time"),
    ({"s.state": _SEARCH % ("fit", "3")}, ["fit", "--state", "s.state"], "history"),
    ({"s.state": _SEARCH % ("fit", "[[1]]")}, ["fit", "--state", "s.state"], "params"),
    ({"s.state": _SEARCH % ("tune", "[]")}, ["tune", "--method", "B", "--state", "s.state"],
     "another search"),  # refused before the calibration, not after it
    ({"s.state": "{}"}, ["reproduce", "--state", "s.state"], "study-state"),
    ({"r.json": _FREQRESP}, ["plot", "r.json"], "frequency_hz"),
    ({"r.json": '{"schema": "onewheel-mj/sweep", "param": "g_d", "rows": [{"value": 1}]}'},
     ["plot", "r.json"], "whole sweep"),
    ({"r.json": '{"schema": "onewheel-mj/reproduce", "incomplete": {"missing": [{}]}}'},
     ["plot", "r.json"], "incomplete"),
]


@pytest.mark.parametrize(("files", "argv", "named"), FILE_CASES,
                         ids=[" ".join(c[1]) + f" ({i})" for i, c in enumerate(FILE_CASES)])
def test_a_file_of_the_wrong_shape_exits_2_with_one_line_before_any_work(files, argv, named,
                                                                        tmp_path,
                                                                        monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    _forbid_work(monkeypatch)
    code, out, err = _run_cli(argv)
    lines = err.strip().splitlines()
    assert code == 2, (code, err)
    assert "Traceback" not in err
    assert named in lines[-1], lines
    assert len([line for line in lines if line.startswith("onewheel")]) == 1, lines
    assert sorted(os.listdir(tmp_path)) == sorted(files)  # no figure, no state left


def test_valid_inputs_the_audit_found_refused_are_accepted(tmp_path):
    """A CSV with a UTF-8 byte-order mark (as Excel saves it) and the README's bare
    ``observer_sign=-1,1``; an integer field varied by montecarlo samples its integers."""
    from onewheel_mj.experiments.fit.ranges import parse_unknown, parse_variation
    from onewheel_mj.experiments.fit.targets import load_targets
    from onewheel_mj.spec import RunSpec

    csv = tmp_path / "t.csv"
    csv.write_bytes(b"\xef\xbb\xbftable,bandwidth,method,signal,value\n2,5.0,A,body_acc,0.87\n")
    assert load_targets(csv)["2"].cells == {"A": {"body_acc": 0.87}}
    sign = parse_unknown("observer_sign=-1,1", RunSpec())
    assert sign.path == "controller.observer_sign" and sign.choices == (-1, 1)
    order = parse_variation("order=1..4", RunSpec().replace(shape="butterworth"))
    drawn = {order.sample(u) for u in np.linspace(0, 1, 400, endpoint=False)}
    assert drawn == {1, 2, 3, 4}
    quarter = [sum(order.sample(u) == k for u in np.linspace(0, 1, 400, endpoint=False))
               for k in (1, 2, 3, 4)]
    assert quarter == [100, 100, 100, 100]  # each integer equally likely, the ends too


def _run_cli(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's own usage errors
            code = exc.code
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize(("argv", "named"), CLI_CASES, ids=[" ".join(c[0]) for c in CLI_CASES])
def test_bad_command_line_exits_2_with_one_line_before_any_work(argv, named, tmp_path,
                                                                 monkeypatch):
    monkeypatch.chdir(tmp_path)
    _forbid_work(monkeypatch)
    code, out, err = _run_cli(argv)
    lines = err.strip().splitlines()
    assert code == 2, (code, err)
    assert "Traceback" not in err
    assert named in lines[-1], lines
    assert len([line for line in lines if line.startswith("onewheel")]) == 1, lines
    assert os.listdir(tmp_path) == []


# Generated from the parser: every option of every subcommand that takes a typed value or a
# choice, given a value of the wrong kind ("x", or a choice that is not one), and every float
# option given "nan", which argparse takes and the command must refuse. Each command line
# has the options its subcommand requires, so the bad value is what is refused.
REQUIRED = {"sweep": ["--param", "g_d", "--values", "1"], "render": ["--out", "r.png"],
            "tune": ["--method", "B"], "montecarlo": ["--method", "B", "--vary",
                                                      "body_mass=+-5%"],
            "replay": ["r.rrd"], "plot": ["r.json"]}
NAN_FREE = ("replay", "plot")  # their file is read first (and missing here)


def _generated_cases() -> list[tuple[list[str], str]]:
    import argparse

    from onewheel_mj.cli import build_parser

    parser = build_parser()
    subcommands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    cases = []
    for name, sub in subcommands.choices.items():
        base = REQUIRED.get(name, [])
        for action in sub._actions:
            if not action.option_strings or action.nargs == 0:
                continue
            option = max(action.option_strings, key=len)
            if action.choices is not None:
                cases.append(([name, option, "bogus-choice", *base], option))
                continue
            if action.type is None:
                continue
            try:
                action.type("x")
            except Exception:  # noqa: BLE001 (what argparse turns into its usage error)
                cases.append(([name, option, "x", *base], option))
            if action.type is float and name not in NAN_FREE:
                cases.append(([name, option, "nan", *base], option))
    return cases


GENERATED_CASES = _generated_cases()


def test_the_reliability_page_states_the_generated_table_s_size():
    """docs/reliability.md gives the number of generated command lines: it is this table's
    (a new option adds cases, and the page must follow)."""
    import re
    from pathlib import Path

    page = (Path(__file__).resolve().parents[1] / "docs" / "reliability.md").read_text()
    stated = re.search(r"generated from the parser\*\* \((\d[\d,]*) command lines", page)
    assert stated, "the page no longer states the generated table's size"
    assert int(stated.group(1).replace(",", "")) == len(GENERATED_CASES)


def test_the_reliability_page_states_the_typed_table_s_size():
    """docs/reliability.md gives the typed table's size, in all and per kind (command
    lines, files, API calls): they are this file's lists (a case added moves the page)."""
    import re
    from pathlib import Path

    page = (Path(__file__).resolve().parents[1] / "docs" / "reliability.md").read_text()
    page = " ".join(page.split())
    stated = re.search(r"tries \*\*(\d+) bad inputs\*\* \((\d+) command lines .*?; (\d+) "
                       r"files .*?; (\d+) calls of the Python API.*?\*\*All (\d+) are rejected",
                       page)
    assert stated, "the page no longer states the typed table's size"
    total, cli, files, api, rejected = map(int, stated.groups())
    assert (cli, files, api) == (len(CLI_CASES), len(FILE_CASES), len(API_CASES))
    assert total == rejected == cli + files + api


@pytest.mark.parametrize(("argv", "option"), GENERATED_CASES,
                         ids=[" ".join(c[0][:3]) for c in GENERATED_CASES])
def test_every_typed_option_refuses_a_value_of_the_wrong_kind(argv, option, tmp_path,
                                                              monkeypatch):
    """Exit 2, no traceback, one error line that names the option (as --name or name; a
    deprecated alias's warning may come before it), nothing written and no work started."""
    monkeypatch.chdir(tmp_path)
    _forbid_work(monkeypatch)
    code, out, err = _run_cli(argv)
    lines = [line for line in err.strip().splitlines() if "warning:" not in line]
    assert code == 2, (code, err)
    assert "Traceback" not in err
    key = option.lstrip("-")
    assert key in lines[-1] or key.replace("-", "_") in lines[-1], lines
    assert len([line for line in lines if line.startswith("onewheel")]) == 1, lines
    assert os.listdir(tmp_path) == []


def test_the_generated_table_covers_every_subcommand():
    """Every subcommand but replay (a path and flags, no typed value) has generated cases,
    and the generated table is larger than the hand-written one."""
    import argparse

    from onewheel_mj.cli import build_parser

    parser = build_parser()
    subcommands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    covered = {argv[0] for argv, _ in GENERATED_CASES}
    assert covered == set(subcommands.choices) - {"replay"}
    assert len(GENERATED_CASES) > len(CLI_CASES)


def _tiny(**kwargs):
    return onewheel_mj.run(duration=0.1, settle=0.0, **kwargs)


def _load(name, task_kwargs):
    env = tasks.load(name, task_kwargs)
    env.close()  # reached only if the bad input was accepted


# (what is called, a word the message must contain)
API_CASES = [
    ("run(friction='none', friction_level=5)", lambda: _tiny(friction="none", friction_level=5),
     "friction_level"),
    ("run(friction='coulomb', friction_level=2, mu=0.5)",
     lambda: _tiny(friction="coulomb", friction_level=2, mu=0.5), "mu"),
    ("run(seed=True)", lambda: _tiny(seed=True), "seed"),
    ("run(seed=1.5)", lambda: _tiny(seed=1.5), "seed"),
    ("run(seed=np.int64(-1))", lambda: _tiny(seed=np.int64(-1)), "seed"),
    ("run(method=None)", lambda: _tiny(method=None), "None"),
    ("run(method=3)", lambda: _tiny(method=3), "3"),
    ("run(params='x')", lambda: _tiny(params="x"), "params"),
    ("run(friction=3)", lambda: _tiny(friction=3), "friction"),
    ("run(bandwidth='5')", lambda: _tiny(bandwidth="5"), "bandwidth"),
    ("run(road_rms=None)", lambda: _tiny(road_rms=None), "road_rms"),
    ("run(duration='1')", lambda: onewheel_mj.run(duration="1"), "duration"),
    ("run(duration=1e9)", lambda: onewheel_mj.run(duration=1e9), "duration"),
    ("run(settle=1e9)", lambda: onewheel_mj.run(settle=1e9), "settle"),
    ("run(timestep=3e-4)", lambda: _tiny(timestep=3e-4), "timestep"),
    ("run(backend='ode', timestep=5e-4)", lambda: _tiny(backend="ode", timestep=5e-4),
     "timestep"),
    ("run(backend='ode', callbacks_impl='python')",
     lambda: _tiny(backend="ode", callbacks_impl="python"), "callbacks"),
    ("run(order=2) without shape='butterworth'", lambda: _tiny(order=2), "order"),
    ("run(controller object, method_options)",
     lambda: _tiny(method=make_controller("A"),
                   method_options={"g_d": 1}), "method_options"),
    ("run(method='A', method_options={'foo': 1})",
     lambda: _tiny(method="A", method_options={"foo": 1}), "foo"),
    ("run(method='D', method_options=[1])", lambda: _tiny(method="D", method_options=[1]),
     "method_options"),
    ("RigParams(body_mass='46')", lambda: RigParams(body_mass="46"), "body_mass"),
    ("RigParams(body_mass=1e-300)", lambda: RigParams(body_mass=1e-300), "body_mass"),
    ("RigParams(body_mass=True)", lambda: RigParams(body_mass=True), "body_mass"),
    ("RigParams(actuator=3)", lambda: RigParams(actuator=3), "actuator"),
    ("RigParams().replace(actuator=3)", lambda: RigParams().replace(actuator=3), "actuator"),
    ("ActuatorParams(dead_time=2e6)", lambda: ActuatorParams(dead_time=2e6), "dead_time"),
    ("ActuatorParams(max_voltage=np.float64('nan'))",
     lambda: ActuatorParams(max_voltage=np.float64("nan")), "max_voltage"),
    ("tasks.load('random_5hz', {'friction_level': 3})",
     lambda: _load("random_5hz", {"friction_level": 3}), "friction_level"),
    ("tasks.load('random_5hz', {'mu': 0.5})", lambda: _load("random_5hz", {"mu": 0.5}), "mu"),
    ("tasks.load('bump', {'height': 'x'})", lambda: _load("bump", {"height": "x"}), "height"),
    ("tasks.load('bump', {'length': None})", lambda: _load("bump", {"length": None}), "length"),
    ("tasks.load('random_5hz', [1, 2])", lambda: _load("random_5hz", [1, 2]), "task_kwargs"),
    ("tasks.load('random_5hz', {'nonsense': 1})", lambda: _load("random_5hz", {"nonsense": 1}),
     "nonsense"),
    ("tasks.load('random_5hz', {'time_limit': 1e9})",
     lambda: _load("random_5hz", {"time_limit": 1e9}), "time_limit"),
    ("tasks.load('random_5hz', {'seed': True})", lambda: _load("random_5hz", {"seed": True}),
     "seed"),
    ("tasks.load('random_5hz', {'road_rms': 'x'})",
     lambda: _load("random_5hz", {"road_rms": "x"}), "road_rms"),
    ("tasks.load('random_5hz', {'order': 2})", lambda: _load("random_5hz", {"order": 2}),
     "order"),
    ("tasks.load('sine_sweep', {'f_end': 1e6})", lambda: _load("sine_sweep", {"f_end": 1e6}),
     "f_end"),
    ("tasks.load('sine_sweep', {'f_start': 60})", lambda: _load("sine_sweep", {"f_start": 60}),
     "f_start"),
    ("tasks.load('sine_sweep', {'amplitude': 'x'})",
     lambda: _load("sine_sweep", {"amplitude": "x"}), "amplitude"),
    ("tasks.load('random_5hz', {'callbacks_impl': 'x'})",
     lambda: _load("random_5hz", {"callbacks_impl": "x"}), "x"),
    ("tasks.load('random_5hz', {'params': 'x'})", lambda: _load("random_5hz", {"params": "x"}),
     "params"),
    ("RunSpec(backend='bullet')", lambda: onewheel_mj.RunSpec(backend="bullet"), "bullet"),
    ("RunSpec(rig=3)", lambda: onewheel_mj.RunSpec(rig=3), "rig"),
    ("RunSpec(duration=-1)", lambda: onewheel_mj.RunSpec(duration=-1), "duration"),
    ("RunSpec(seed=2**64)", lambda: onewheel_mj.RunSpec(seed=2**64), "seed"),
    ("RunSpec.from_dict({'schema': 'x'})", lambda: onewheel_mj.RunSpec.from_dict({"schema": "x"}),
     "schema"),
    ("RunSpec.from_dict([])", lambda: onewheel_mj.RunSpec.from_dict([]), "list"),
    ("RunSpec().replace(nonsense=1)", lambda: onewheel_mj.RunSpec().replace(nonsense=1),
     "nonsense"),
    ("RunSpec().replace(rig.body_mass='x')",
     lambda: onewheel_mj.RunSpec().replace(**{"rig.body_mass": "x"}), "body_mass"),
    ("RunSpec().replace(controller=3)", lambda: onewheel_mj.RunSpec().replace(controller=3),
     "3"),
    ("run(backend='ode', friction='coulomb', friction_level=2)",
     lambda: _tiny(backend="ode", friction="coulomb", friction_level=2), "coulomb"),
    ("run(excitation=3)", lambda: _tiny(excitation=3), "excitation"),
    ("run(friction='contact', friction_level=2, params=RigParams(body_mass=0.05))",
     lambda: _tiny(friction="contact", friction_level=2, params=RigParams(body_mass=0.05)),
     "contact"),
    ("tasks.load('random_5hz', {'timestep': 3e-4})",
     lambda: _load("random_5hz", {"timestep": 3e-4}), "timestep"),
    ("tasks.load('random_5hz', {'reward_scale': 0})",
     lambda: _load("random_5hz", {"reward_scale": 0}), "reward_scale"),
    ("tasks.load('random_5hz', environment_kwargs={'control_timestep': 0.02})",
     lambda: tasks.load("random_5hz", environment_kwargs={"control_timestep": 0.02}),
     "control_timestep"),
    ("tasks.load('random_5hz', environment_kwargs=[1])",
     lambda: tasks.load("random_5hz", environment_kwargs=[1]), "environment_kwargs"),
    ("tasks.load('nonsense')", lambda: tasks.load("nonsense"), "nonsense"),
    ("ModelSettings(integrator='euler')",
     lambda: ModelSettings(integrator="euler"), "euler"),
    ("ModelSettings(solver={'foo': 1})",
     lambda: ModelSettings(solver={"foo": 1}), "foo"),
    ("friction_mode('coulomb', body_force=-1)",
     lambda: onewheel_mj.friction_mode("coulomb", body_force=-1), "body_force"),
    ("make_controller('D', g_d=nan)",
     lambda: make_controller("D", g_d=float("nan")), "g_d"),
    ("tune(method='skyhook', objective='tyre_load_static')",
     lambda: tune(method="skyhook", objective="tyre_load_static"), "tyre_load_static"),
]


@pytest.mark.parametrize(("call", "named"), [(c[1], c[2]) for c in API_CASES],
                         ids=[c[0] for c in API_CASES])
def test_bad_api_argument_is_a_parameter_error_naming_it(call, named, monkeypatch):
    _forbid_work(monkeypatch)
    monkeypatch.setattr("onewheel_mj.tasks.physics.Physics.from_spec", _no_work)
    with pytest.raises(ParameterError) as info:
        call()
    assert named in str(info.value)
    assert "\n" not in str(info.value)


def test_numpy_scalars_of_valid_values_are_accepted():
    params = RigParams(body_mass=np.int64(46), actuator=ActuatorParams(dead_time=np.float32(0.035)))
    assert params.body_mass == 46 and isinstance(params.body_mass, float)
    spec = onewheel_mj.RunSpec(seed=np.int64(3), duration=np.float64(1.0))
    assert spec.seed == 3 and type(spec.seed) is int
    assert onewheel_mj.RunSpec.from_dict(spec.to_dict()) == spec


def test_a_closed_environment_says_so_on_step_and_reset():
    env = tasks.load("random_5hz", {"time_limit": 0.5, "settle": 0.0})
    env.reset()
    env.close()
    for call in (env.reset, lambda: env.step(np.zeros(1))):
        with pytest.raises(RuntimeError, match="closed"):
            call()


if __name__ == "__main__":  # docs/reliability.md's counts
    print(f"{len(CLI_CASES)} command lines, {len(FILE_CASES)} files and {len(API_CASES)} API "
          f"calls; {len(GENERATED_CASES)} command lines generated from the parser")


def test_jobs_above_the_cores_are_cut_to_them_with_one_line(capsys):
    import argparse

    from onewheel_mj.cli.args import check_study_args

    args = argparse.Namespace(jobs=(os.cpu_count() or 1) + 30, json=None, plots=None)
    assert check_study_args(args, 2) == 2
    assert args.jobs == (os.cpu_count() or 1)
    assert "--jobs" in capsys.readouterr().err


def test_a_namespace_built_in_code_falls_back_to_comparing_values():
    """Without args.given (argparse called directly, not through the CLI's parse), an
    option counts as named when its value differs from the default: an empty --solver list
    and the default timestep are not errors for the ODE backend, a changed timestep is."""
    from onewheel_mj.cli import build_parser
    from onewheel_mj.cli.args import spec_from_args

    args = build_parser().parse_args(["run", "--backend", "ode"])
    assert not hasattr(args, "given")
    args.solver = []
    assert spec_from_args(args).backend == "ode"
    args.timestep = 0.0005
    with pytest.raises(ParameterError, match="--timestep"):
        spec_from_args(args)
