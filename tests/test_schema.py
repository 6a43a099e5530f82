"""Every command's JSON is a study document (docs/study.schema.json): the shared, versioned
envelope with per-seed values from which the summary can be recomputed."""

import json
from pathlib import Path

import numpy as np
import pytest

from onewheel_mj.cli import main
from onewheel_mj.comfort import COMFORT_KEYS
from onewheel_mj.jsonio import STUDY_SCHEMA, check_study_document, study_document
from onewheel_mj.metrics import RESULT_KEYS

ROOT = Path(__file__).resolve().parents[1]
SHORT = ["--duration", "3", "--settle", "1", "--quiet", "--jobs", "1"]

COMMANDS = {
    "run": ["run", "--method", "D", "--duration", "1", "--settle", "0.2", "--quiet"],
    "reproduce": ["reproduce", "--bandwidths", "5", "--seeds", "2", "--methods", "A", "D",
                  *SHORT],
    "sweep": ["sweep", "--param", "susp_damping", "--values", "300", "400", "--methods", "A",
              "--seeds", "2", *SHORT],
    "compare": ["compare", "--methods", "A", "--friction-levels", "2", "--seeds", "2",
                "--duration", "2", "--settle", "1", "--quiet", "--jobs", "1"],
}


def test_the_schema_file_is_the_schema_the_code_checks():
    """docs/study.schema.json is STUDY_SCHEMA written out (one source of truth)."""
    assert json.loads((ROOT / "docs" / "study.schema.json").read_text()) == STUDY_SCHEMA


@pytest.fixture(scope="module")
def documents(tmp_path_factory):
    out = {}
    for command, argv in COMMANDS.items():
        path = tmp_path_factory.mktemp(command) / "out.json"
        assert main([*argv, "--json", str(path)]) == 0, command
        out[command] = json.loads(path.read_text())
    return out


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_each_commands_json_follows_the_study_schema(documents, command):
    doc = documents[command]
    check_study_document(doc)
    assert doc["schema"] == f"onewheel-mj/{command}" and doc["version"] == 1
    assert doc["command"] == command


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_the_summary_is_recomputed_from_the_per_seed_runs(documents, command):
    """Exact to 1e-12 relative: the summary is the mean and sample SD of the runs' values,
    the RMS keys and J and the ride comfort and road holding keys (None where a run has
    None: the travel ratio without bump stops)."""
    doc = documents[command]
    assert doc["runs"] and doc["summary"]
    for row in doc["summary"]:
        runs = [r for r in doc["runs"] if r["group"] == row["group"]
                and r["method"] == row["method"]]
        assert len(runs) == row["n"] and sorted(r["seed"] for r in runs) == doc["seeds"]
        assert set(row["mean"]) == set(runs[0]["values"]) == {*RESULT_KEYS, *COMFORT_KEYS}
        for key in row["mean"]:
            if any(r["values"][key] is None for r in runs):
                assert row["mean"][key] is None and row["sd"][key] is None, key
                continue
            values = np.array([r["values"][key] for r in runs])
            assert row["mean"][key] == pytest.approx(values.mean(), rel=1e-12)
            sd = values.std(ddof=1) if len(values) > 1 else 0.0
            assert row["sd"][key] == pytest.approx(sd, rel=1e-12, abs=1e-300)


def test_the_commands_keep_their_own_keys_beside_the_envelope(documents):
    """Version 1 keeps what readers used before the envelope."""
    assert {"5.0", "calibration", "meta"} <= set(documents["reproduce"])
    assert {"param", "rows"} <= set(documents["sweep"])
    assert {"variants", "ranking", "meta"} <= set(documents["compare"])
    assert set(RESULT_KEYS) <= set(documents["run"]) and "spec" in documents["run"]
    # the per-seed values agree with the study's own mean (reproduce: Method D at 5 Hz)
    entry = documents["reproduce"]["5.0"]["D"]
    d_runs = [r["values"]["body_acc"] for r in documents["reproduce"]["runs"]
              if r["method"] == "D"]
    assert entry["body_acc"] == pytest.approx(np.mean(d_runs), rel=1e-12)


def test_a_document_that_breaks_the_schema_is_named():
    doc = study_document("fit", None, [0], [], [])
    check_study_document(doc)  # another command's document (fit, tune...) passes too
    doc["runs"] = [{"group": {}, "method": "A", "seed": "zero", "values": {}}]
    with pytest.raises(ValueError, match=r"runs\[0\]\.seed"):
        check_study_document(doc)
    with pytest.raises(ValueError, match="belong to the envelope"):
        study_document("fit", None, [0], [], [], version=2)
