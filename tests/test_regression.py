"""The headline numbers of ``onewheel reproduce --quick`` (8 seeds, both bandwidths), pinned.

The expected values were re-measured when the default physics became RK4 at 1 ms (issue 13,
"Accuracy at the default settings"; before: implicitfast at 0.5 ms, reachable with
``RunSpec().replace(integrator="implicitfast", timestep=5e-4)``). Tolerance: 1e-9 relative.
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
    "5.0": (0.0014443786664801435, 3, {
        "A": (0.8732253085679101, 7.973244954896723, 0.0021107181227220983, 1.0),
        "B": (0.9719951628530531, 10.027763582828612, 0.001376719836260034, 1.137508513552033),
        "C": (0.9282858359410225, 8.977965709778926, 0.0013419825712530573, 1.086972212330732),
        "D": (0.8581802589638208, 7.6740209670333, 0.001505894757068088, 1.0033676177134496),
    }),
    "2.5": (0.0014443786664801435, None, {
        "A": (0.44965035408134113, 2.1438474316769622, 0.001443600095533347, 1.0),
        "B": (0.22110592167586546, 0.5022841571230016, 0.0009536283180338268, 0.5003695353369406),
        "C": (0.2130888731429239, 0.4662064489632416, 0.0009895834422451147, 0.48254698717098427),
        "D": (0.2543445477283901, 0.6606458527330531, 0.0013127156077306205, 0.5785747859419182),
    }),
}

# The protocol before Table 3: A recalibrated to 0.8732 m/s^2 at 2.5 Hz.
PINNED_PER_BANDWIDTH = {
    "2.5": (0.00270398243396859, 4, {
        "A": (0.8731864597254426, 7.917962507635624, 0.0022327416129143997, 1.0),
        "B": (0.4167844818015556, 1.7770821623567163, 0.0014682884815196723, 0.4816227348862416),
        "C": (0.4060767354541384, 1.6895919466184661, 0.0015752292803006289, 0.4690246947551294),
        "D": (0.4665996570169481, 2.2139944532736573, 0.002040409846789155, 0.5411623086214126),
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
