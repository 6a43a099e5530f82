"""The study skeleton: every registered study is a subcommand, plans before it runs, and its
typed result gives the document the command writes. Derived from the registry: a newly
registered study gets these tests without editing this file."""

import argparse
import json

import pytest

from onewheel_mj.cli import build_parser, main
from onewheel_mj.experiments.study import Study, StudyResult, get, recognise, studies
from onewheel_mj.jsonio import json_text
from onewheel_mj.params import ParameterError
from onewheel_mj.spec import RunSpec

STUDIES = sorted(studies())


def _spec(name: str) -> RunSpec:
    """A short record (freqresp's Welch segments need 2 s; the 2.5 Hz bins of tune, fit and
    sensitivity 1 s)."""
    duration = {"freqresp": 2.0, "tune": 1.0, "fit": 1.0, "sensitivity": 1.0}.get(name, 0.5)
    return RunSpec(duration=duration, settle=0.0)


# Per study: the smallest plan (one seed, one method beside A, a budget of 1) and a bad
# input its plan refuses, by the name it must give (default: a controller option no method
# takes).
SMALL = {
    "reproduce": {"bandwidths": [5.0], "seeds": [0], "methods": ["A", "B"]},
    "sweep": {"param": "actuator.dead_time", "values": [0.02], "seeds": [0],
              "methods": ["A", "B"]},
    "compare": {"methods": ["A", "B"], "levels": [], "seeds": [0]},
    "freqresp": {"methods": ["A"], "seeds": [0], "sweep": False},
    "tune": {"method": "B", "seeds": [0], "budget": 1, "robustness_bandwidth": None},
    "montecarlo": {"method": "B", "vary": ["body_mass=+-10%"], "samples": 1, "seeds": [0]},
    "fit": {"unknowns": ["actuator.dead_time=5..40ms"], "tables": ["2"], "seeds": [0],
            "budget": 1},
    "sensitivity": {"unknowns": ["actuator.dead_time=5..40ms"], "tables": ["2"],
                    "seeds": [0], "trajectories": 2, "sobol_samples": 0},
}
BAD = {"tune": {"params": ["no_such_option=0..1"]}}
# Studies that need an optional extra, and the module that tells it is installed.
EXTRAS = {"sensitivity": "SALib"}


def _needs_extra(name: str) -> None:
    if name in EXTRAS:
        pytest.importorskip(EXTRAS[name], reason=f"{name} needs an optional extra")


def _subcommands() -> set[str]:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return set(sub.choices)


def test_every_registered_study_is_a_subcommand_and_is_covered_here():
    assert set(STUDIES) <= _subcommands()
    assert set(STUDIES) == set(SMALL)


@pytest.mark.parametrize("name", STUDIES)
def test_a_study_names_its_report_document_and_figures(name):
    study = get(name)
    assert isinstance(study, Study) and study.name == name
    for what in ("report", "document", "figures"):
        if getattr(study, what):
            assert callable(study.presentation(what))


def test_an_unknown_study_is_an_error_naming_the_known_ones():
    with pytest.raises(ParameterError, match="unknown study 'nope'; choose from .*reproduce"):
        get("nope")


@pytest.mark.parametrize("name", STUDIES)
def test_plan_refuses_a_bad_option(name):
    """The option check is the plan's (which runs nothing), not the execution's."""
    _needs_extra(name)
    with pytest.raises(ParameterError, match="no_such_option"):
        get(name).plan(_spec(name), **{**SMALL[name],
                                       **BAD.get(name, {"options": {"no_such_option": 1.0}})})


@pytest.mark.parametrize("name", STUDIES)
def test_execute_gives_a_typed_result_whose_document_is_recognised(name, tmp_path):
    """The document is valid JSON, says its study, and ``onewheel plot`` knows it."""
    _needs_extra(name)
    study = get(name)
    result = study.execute(study.plan(_spec(name), **SMALL[name]), keep_runs=True)
    assert isinstance(result, StudyResult) and result.study is study
    assert result.seeds == [0] and result.report()
    doc = json.loads(json_text(result.to_document()))  # as --json writes it
    assert doc["schema"] == f"onewheel-mj/{name}"
    if study.figures:  # onewheel plot finds the study and draws from the JSON alone
        assert recognise(doc) is study
        path = tmp_path / "doc.json"
        path.write_text(json.dumps(doc))
        assert main(["plot", str(path), "--plots", str(tmp_path / "figures")]) == 0
        assert any((tmp_path / "figures").iterdir())
    for by_method in result.runs.values():  # a recording's groups: every seed of a method
        assert all(len(runs) == len(result.seeds) for runs in by_method.values())


def test_plot_of_a_json_no_study_wrote_is_one_line_naming_the_studies(tmp_path, capsys):
    path = tmp_path / "other.json"
    path.write_text('{"a": 1}')
    assert main(["plot", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and all(name in err for name in ("reproduce", "compare"))
