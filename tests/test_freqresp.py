"""Frequency responses: the H1 estimate of the passive rig against the linearised 3-DOF
model's analytic transmissibility, the CLI's JSON, and bad input."""

import json

import numpy as np
import pytest

from onewheel_mj.cli import main
from onewheel_mj.experiments import freqresp as study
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
    3 of its stated normalised random errors (Bendat & Piersol eq. 9.90, in the JSON) plus
    2 % (the physics step and the 10 ms record's interpolated road) of the analytic value,
    on 20 s records of two seeds with 0.1 Hz bins."""
    f = np.asarray(passive["frequency_hz"])
    assert passive["meta"]["welch"]["resolution_hz"] == pytest.approx(0.1)
    checked = 0
    for key in OUTPUTS:
        est = passive["methods"]["A"][key]
        g2 = np.asarray(est["coherence"])
        exact = np.asarray(passive["analytic"][key]["magnitude"])
        ok = (g2 > 0.95) & (f > 0.5) & (f < 20.0)
        assert ok.sum() > 120, key  # most of the band is checked
        rel = np.abs(np.asarray(est["magnitude"])[ok] / exact[ok] - 1)
        bound = 3 * np.asarray(est["random_error"])[ok] + 0.02
        assert np.all(rel <= bound), (key, f[ok][rel > bound], rel[rel > bound])
        checked += ok.sum()
    assert checked > 400


def test_the_default_resolution_keeps_the_estimate_within_5_percent_where_coherent():
    """The study's defaults (60 s records, 8 seeds, 0.1 Hz bins) on the linear passive rig
    over a 20 Hz band: |H1| within 5 % of the exact transmissibility wherever the coherence
    is at least 0.9, from 0.5 Hz to the band edge (measured 3.1 % at worst on these seeds,
    2.2-3.8 % over three sets of seeds). The former 5.12 s segments read 10.9 % high at
    1 Hz on 10 s records: bias of the window, not noise (8.4 % with 32 seeds), which the
    second estimate here, on the same runs, shows is still there."""
    spec = RunSpec(duration=study.DEFAULT_DURATION).replace(rig=LINEAR, bandwidth=20.0)
    result = freqresp(spec, ["A"], sweep=False, jobs=2)
    f = np.asarray(result["frequency_hz"])
    assert result["meta"]["seeds"] == list(range(8))
    for key in OUTPUTS:
        est = result["methods"]["A"][key]
        ok = (np.asarray(est["coherence"]) >= 0.9) & (f >= 0.5) & (f <= 20.0)
        assert ok.sum() >= 0.95 * ((f >= 0.5) & (f <= 20.0)).sum(), key
        exact = np.asarray(result["analytic"][key]["magnitude"])
        rel = np.abs(np.asarray(est["magnitude"])[ok] / exact[ok] - 1)
        assert rel.max() <= 0.05, (key, f[ok][np.argmax(rel)], rel.max())


def test_coarse_bins_read_the_flank_below_the_body_resonance_high():
    """The reason for the default: 5.12 s segments (0.195 Hz) over 40 s records read the
    0.5-1.2 Hz flank more than 5 % high somewhere, where 0.1 Hz bins of the same runs do
    not (the bias of the window's smoothing, measured 8.1 % at 0.78 Hz with 4 seeds)."""
    spec = RunSpec(duration=40.0).replace(rig=LINEAR, bandwidth=20.0)
    errors = {}
    for resolution in (100 / 512, 0.1):
        result = freqresp(spec, ["A"], seeds=[0, 1, 2, 3], sweep=False, jobs=2,
                          resolution=resolution)
        f = np.asarray(result["frequency_hz"])
        band = (f >= 0.5) & (f <= 1.2)
        est = result["methods"]["A"]["body_acc"]
        exact = np.asarray(result["analytic"]["body_acc"]["magnitude"])
        errors[resolution] = np.max(np.asarray(est["magnitude"])[band] / exact[band] - 1)
    assert errors[100 / 512] > 0.05 > errors[0.1], errors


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
    (["freqresp", "--resolution", "0.05", "--duration", "10"],
     "--resolution 0.05 Hz needs segments of 20 s"),
    (["freqresp", "--resolution", "0"], "--resolution must be a number > 0"),
    (["freqresp", "--resolution", "20"], "--resolution 20 Hz: at most 12.5 Hz"),
])
def test_freqresp_bad_input_is_one_line_and_exit_2(argv, names, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and names in err[0]


def test_the_command_line_states_the_study_s_defaults():
    from onewheel_mj.cli import freqresp as cli

    assert (cli.DEFAULT_SEEDS, cli.DEFAULT_DURATION, cli.DEFAULT_RESOLUTION) == (
        study.DEFAULT_SEEDS, study.DEFAULT_DURATION, study.DEFAULT_RESOLUTION)


def test_a_record_shorter_than_the_default_segment_takes_one_segment_and_says_so(capsys):
    """No --resolution and a 4 s record: one 4 s segment (0.25 Hz bins), a note on stderr,
    and the JSON's meta says the bins are coarser than the default."""
    from onewheel_mj.experiments.freqresp import freqresp as run

    result = run(RunSpec(duration=4.0, settle=0.5), ["A"], seeds=[0], sweep=False)
    assert result["meta"]["welch"]["resolution_hz"] == pytest.approx(0.25)
    assert result["meta"]["welch"]["coarser_than_default"] is True
    assert main(["freqresp", "--methods", "A", "--seeds", "1", "--duration", "4",
                 "--settle", "0.5", "--no-sweep"]) == 0
    assert "bins of 0.25 Hz, coarser than the default 0.1 Hz" in capsys.readouterr().err
