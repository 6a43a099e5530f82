"""The headline numbers of ``onewheel reproduce --quick`` (8 seeds, both bandwidths), pinned.

The expected values were re-measured when the default step became ``auto`` (issue 20: RK4
at 5/3 ms for the paper's 35 ms dead time; they moved by at most 2e-4 relative from RK4 at
1 ms, ``RunSpec().replace(timestep=1e-3)``, the default of issue 13 before it).
Tolerance: 1e-9 relative.
On one machine the runs are bit-for-bit deterministic (0 would pass there); 1e-9 allows for
another CPU's or BLAS's last-bit rounding, while any change of the model, the controllers, the
excitation or the calibration moves these numbers by far more (a 1 % parameter change moves
body_acc by ~1e-3 relative). If a deliberate change of the physics moves them, re-measure them
and say so in the commit.

The 2.5 Hz numbers follow the paper's protocol for its Table 3 (the 5 Hz amplitude kept, the
default since Table 3 was added); the numbers of the earlier protocol (A recalibrated at
2.5 Hz, ``amplitude="per-bandwidth"``) stay pinned in a slow test.
"""

import pytest

from onewheel_mj.experiments.reproduce import reproduce
from onewheel_mj.spec import RunSpec

REL = 1e-9

# bandwidth -> calibrated road RMS [m], calibration iterations, and per method the mean over
# seeds 0-7 of RMS body_acc [m/s^2], of J and of susp_defl [m], and the paired body_acc ratio.
PINNED = {
    "5.0": (0.0014445168743724378, 3, {
        "A": (0.8732237012018688, 7.973238902884077, 0.0021107221985736343, 1.0),
        "B": (0.9719231598217949, 10.026235114367399, 0.0013766897320092596, 1.1374281709499523),
        "C": (0.9282063758178667, 8.976395392902564, 0.0013419668718161032, 1.0868863820900658),
        "D": (0.858116844327654, 7.672845045192716, 0.0015058967328619621, 1.003299805840105),
    }),
    "2.5": (0.0014445168743724378, None, {
        "A": (0.44967879988530646, 2.144109443291649, 0.001443658423713981, 1.0),
        "B": (0.2211191352260098, 0.5023440065252435, 0.0009536672263811669, 0.5003666947352503),
        "C": (0.2131016434986574, 0.46626197705252054, 0.000989626866332029, 0.48254444285512305),
        "D": (0.25436061247310804, 0.6607282215266002, 0.0013127738512897472, 0.5785740402803747),
    }),
}

# The protocol before Table 3: A recalibrated to 0.8732 m/s^2 at 2.5 Hz.
PINNED_PER_BANDWIDTH = {
    "2.5": (0.0027041031417095597, 4, {
        "A": (0.873185874925545, 7.917948662084028, 0.0022327401990783744, 1.0),
        "B": (0.4167865421313368, 1.7770985133210908, 0.0014683021098572742, 0.48162543712942296),
        "C": (0.4060796837918737, 1.689615010900209, 0.0015752462547827329, 0.4690284891833189),
        "D": (0.4666043139831735, 2.2140370253181594, 0.0020404387397363107, 0.5411682054613522),
    }),
}


@pytest.fixture(scope="module")
def quick():
    return reproduce(RunSpec(), [5.0, 2.5], 8, jobs=2)


@pytest.mark.parametrize("bandwidth", sorted(PINNED))
def test_reproduce_quick_headline_numbers_are_unchanged(quick, bandwidth):
    _check(quick, bandwidth, PINNED[bandwidth])


@pytest.mark.slow
def test_the_per_bandwidth_protocol_keeps_its_numbers():
    result = reproduce(RunSpec(), [2.5], 8, jobs=2, amplitude="per-bandwidth")
    _check(result, "2.5", PINNED_PER_BANDWIDTH["2.5"])


def _check(result, bandwidth, pinned):
    quick = result
    road_rms, iterations, methods = pinned
    assert quick["calibration"][bandwidth]["road_rms"] == pytest.approx(road_rms, rel=REL)
    assert quick["calibration"][bandwidth].get("iterations") == iterations
    for method, (body_acc, j, susp_defl, paired) in methods.items():
        entry = quick[bandwidth][method]
        assert entry["body_acc"] == pytest.approx(body_acc, rel=REL), method
        assert entry["J"] == pytest.approx(j, rel=REL), method
        assert entry["susp_defl"] == pytest.approx(susp_defl, rel=REL), method
        assert entry["paired_body_acc_ratio"]["mean"] == pytest.approx(paired, rel=REL), method
