"""Frequency responses: the H1 estimate of the passive rig against the linearised 3-DOF
model's analytic transmissibility, the CLI's JSON, and bad input."""

import json

import numpy as np
import pytest

from onewheel_mj.cli import main
from onewheel_mj.experiments.freqresp import OUTPUTS, analytic_passive, freqresp
from onewheel_mj.params import RigParams
from onewheel_mj.spec import RunSpec

# The rig made exactly linear for the check: no extra stiffness outside the soft zone (the
# analytic model is linearised about zero deflection), no friction, Method A (no actuator).
LINEAR = RigParams().replace(susp_extra_stiffness=0.0)
SPEC = RunSpec().replace(rig=LINEAR, bandwidth=20.0, duration=20.0, settle=1.0)


@pytest.fixture(scope="module")
def passive():
    return freqresp(SPEC, ["A"], seeds=[0, 1], sweep=True)


def test_analytic_model_has_the_static_gains_of_the_equations():
    """At 0 Hz the linear rig follows the road: z1 = z2 = w, so |w -> z1''| -> 0,
    z1 - z2 -> 0 and z2 - w -> 0, and at the body resonance |w -> z1''| peaks above the
    road's own acceleration (2 pi f)^2 (transmissibility > 1): checks of the state space."""
    h = analytic_passive(RigParams(), np.array([1e-4, 1.0]))
    assert abs(h["body_acc"][0]) < 1e-6 and abs(h["susp_defl"][0]) < 1e-6
    assert abs(h["tyre_defl"][0]) < 1e-6
    assert abs(h["body_acc"][1]) > (2 * np.pi) ** 2


def test_random_h1_estimate_of_the_passive_rig_agrees_with_the_analytic_curve(passive):
    """Where the coherence is above 0.95 (0.5-20 Hz, the excitation's band), |H1| is within
    3 normalised random errors (Bendat & Piersol: sqrt(1 - g2) / (|g| sqrt(2 n_d)), n_d the
    non-overlapping segments, a conservative count with 50% overlap) plus 2% (MuJoCo's 1 ms
    implicit step and the 10 ms record's interpolated road) of the analytic value."""
    f = np.asarray(passive["frequency_hz"])
    n_d = 2 * int(SPEC.duration // 5.12)
    checked = 0
    for key in OUTPUTS:
        est = passive["methods"]["A"][key]
        g2 = np.asarray(est["coherence"])
        exact = np.asarray(passive["analytic"][key]["magnitude"])
        ok = (g2 > 0.95) & (f > 0.5) & (f < 20.0)
        assert ok.sum() > 60, key  # most of the band is checked
        rel = np.abs(np.asarray(est["magnitude"])[ok] / exact[ok] - 1)
        bound = 3 * np.sqrt(1 - g2[ok]) / (np.sqrt(g2[ok]) * np.sqrt(2 * n_d)) + 0.02
        assert np.all(rel <= bound), (key, f[ok][rel > bound], rel[rel > bound])
        checked += ok.sum()
    assert checked > 200


def test_sine_sweep_estimate_of_the_passive_rig_agrees_with_the_analytic_curve(passive):
    """The sweep is deterministic and starts and ends at rest, so its whole-record spectra
    hold Y = H W but for the 1 ms step, the 10 ms record of an interpolated road and the
    band average over 0.2 Hz of a curved |H|: within 5% of the analytic value over 1-24 Hz
    where the coherence is above 0.95 (the largest deviations sit at the sweep's slow
    start, where the band holds the fewest cycles)."""
    f = np.asarray(passive["frequency_hz"])
    for key in OUTPUTS:
        est = passive["sweep"]["methods"]["A"][key]
        exact = np.asarray(passive["analytic"][key]["magnitude"])
        ok = (np.asarray(est["coherence"]) > 0.95) & (f > 1.0) & (f < 24.0)
        assert ok.sum() > 100, key
        rel = np.abs(np.asarray(est["magnitude"])[ok] / exact[ok] - 1)
        assert rel.max() < 0.05, (key, f[ok][np.argmax(rel)], rel.max())


def test_freqresp_command_writes_the_schema_and_figures(tmp_path):
    out, plots = tmp_path / "f.json", tmp_path / "plots"
    rc = main(["freqresp", "--methods", "A", "D", "--seeds", "1", "--duration", "10",
               "--settle", "1", "--quiet", "--json", str(out), "--plots", str(plots)])
    assert rc == 0
    data = json.loads(out.read_text())
    assert data["schema"] == "onewheel-mj/freqresp" and data["version"] == 1
    n = len(data["frequency_hz"])
    for m in ("A", "D"):
        for key in OUTPUTS:
            entry = data["methods"][m][key]
            assert len(entry["magnitude"]) == n and len(entry["coherence"]) == n
    assert [p.name for p in sorted(plots.iterdir())] == ["freqresp.png"]


@pytest.mark.parametrize("argv, names", [
    (["freqresp", "--methods", "nope"], "nope"),
    (["freqresp", "--seeds", "0"], "--seeds"),
    (["freqresp", "--format", "svg"], "--plots"),
])
def test_freqresp_bad_input_is_one_line_and_exit_2(argv, names, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and names in err[0]
