"""The headline numbers of ``onewheel reproduce --quick`` (8 seeds, both bandwidths), pinned.

The expected values were measured with the code before the run-spec refactoring (issue
"One run, one spec"), which promised not to change one number. Tolerance: 1e-9 relative.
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
    "5.0": (0.001440050237576775, 3, {
        "A": (0.8732085943267033, 7.9714984485605065, 0.0021080550719533965, 1.0),
        "B": (0.9645704036637833, 9.860881919364015, 0.0013763362992466463, 1.127908411718665),
        "C": (0.9236015184554115, 8.885795260468194, 0.0013428721719134945, 1.081605582221464),
        "D": (0.853284524662718, 7.585836455717406, 0.0015062575952318178, 0.9976929413024261),
    }),
    "2.5": (0.001440050237576775, None, {
        "A": (0.4524023507041947, 2.170968526803498, 0.0014477233688956095, 1.0),
        "B": (0.22211938696298322, 0.5069156251901106, 0.0009550933128032056, 0.499705434342956),
        "C": (0.2139890266471688, 0.4701517809935801, 0.0009907649786945868, 0.48174380266468625),
        "D": (0.254937705802725, 0.6637110370264012, 0.0013127232336078878, 0.5765328095307767),
    }),
}

# The protocol before Table 3: A recalibrated to 0.8732 m/s^2 at 2.5 Hz.
PINNED_PER_BANDWIDTH = {
    "2.5": (0.002676239398568955, 4, {
        "A": (0.8731846348359018, 7.919991534774333, 0.002230712807803427, 1.0),
        "B": (0.4153344238091163, 1.7649621378488247, 0.001461236626442393, 0.47997574984625474),
        "C": (0.40433548421544546, 1.6751637572582232, 0.0015665289331742377,
              0.46707249397648054),
        "D": (0.464092084904578, 2.19043224275468, 0.0020277253779312924, 0.5383214456652516),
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
