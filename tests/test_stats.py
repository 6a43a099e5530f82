"""The studies' statistics (onewheel_mj.experiments.stats) on synthetic per-seed data with
known answers: paired ratios, the 2-standard-error verdict, the ranking, the report's words.

Each test states its tolerance and why it is fair in its docstring's first line.
"""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

from onewheel_mj.experiments import stats

SEEDS = 8
# A passive run's RMS body acceleration per seed: scattered ~17 % like one 10 s record.
PASSIVE = np.array([0.87, 1.05, 0.71, 0.93, 0.80, 1.12, 0.76, 0.95])
# Per-seed factors that average exactly 1 (symmetric pairs): noise with no effect.
NOISE = np.array([1.04, 0.96, 1.07, 0.93, 1.02, 0.98, 1.05, 0.95])


def test_mean_and_sample_sd_match_a_hand_computation_and_one_value_has_sd_zero():
    """1e-12: [1, 2, 3] has mean 2 and sample sd 1 (ddof 1); one value has no spread."""
    mean, sd = stats.mean_sd({"x": [1.0, 2.0, 3.0], "y": [5.0]})
    assert mean == pytest.approx({"x": 2.0, "y": 5.0}, abs=1e-12)
    assert sd == pytest.approx({"x": 1.0, "y": 0.0}, abs=1e-12)
    assert stats.standard_errors({"x": 1.0}, 4) == {"x": 0.5}


def test_ratio_of_means_is_none_where_the_reference_is_zero():
    """Exact: Method A's valve force is 0, so its ratio is undefined, not a division error."""
    assert stats.ratio_of_means({"a": 3.0, "u": 1.0}, {"a": 2.0, "u": 0.0}, ("a", "u")) == {
        "a": 1.5, "u": None}


def test_paired_ratio_mean_and_stderr_match_a_hand_computation():
    """1e-12: ratios 0.8, 0.9, 1.0, 1.1 have mean 0.95 and sd sqrt(0.05/3), so a standard
    error of sqrt(0.05/3) / 2 = 0.06455."""
    paired = stats.paired_ratio([0.8, 1.8, 3.0, 4.4], [1.0, 2.0, 3.0, 4.0])
    assert paired["mean"] == pytest.approx(0.95, abs=1e-12)
    assert paired["stderr"] == pytest.approx(math.sqrt(0.05 / 3) / 2, abs=1e-12)


def test_paired_ratio_of_one_seed_has_no_standard_error():
    """Exact: one seed gives its ratio and a standard error of 0.0 (not NaN)."""
    assert stats.paired_ratio([1.2], [1.0]) == {"mean": pytest.approx(1.2), "stderr": 0.0}


@pytest.mark.parametrize("values,reference", [([1.0, 2.0], [1.0]), ([], [])])
def test_paired_ratio_needs_the_same_nonempty_seeds(values, reference):
    """A mismatch is an error, never a broadcast."""
    with pytest.raises(ValueError, match="same non-empty list of seeds"):
        stats.paired_ratio(values, reference)


def test_a_method_30_percent_better_on_every_seed_significantly_beats_the_reference():
    """Verdict -1 and "beats": 30 % below on every seed (with 4 % noise on top) is ~20
    standard errors from 1, far beyond 2."""
    paired = stats.paired_ratio(0.7 * PASSIVE * NOISE, PASSIVE)
    assert paired["mean"] == pytest.approx(0.7, abs=1e-12)
    assert stats.verdict(paired) == -1
    assert stats.phrase(paired) == "beats"
    assert stats.compare_paired(PASSIVE, 0.7 * PASSIVE) == 1


def test_a_method_30_percent_worse_on_every_seed_is_worse_than_the_reference():
    """Verdict +1 and "is worse than": the mirror image of the previous test."""
    paired = stats.paired_ratio(1.3 * PASSIVE * NOISE, PASSIVE)
    assert stats.verdict(paired) == 1
    assert stats.phrase(paired) == "is worse than"


def test_noise_only_differences_cannot_be_told_apart():
    """Verdict 0, "~": per-seed factors averaging exactly 1 differ from 1 by 0 standard
    errors, although single seeds differ by up to 7 % and the means by 0.3 %."""
    paired = stats.paired_ratio(PASSIVE * NOISE, PASSIVE)
    assert paired["mean"] == pytest.approx(1.0, abs=1e-12)
    assert stats.verdict(paired) == 0
    assert stats.phrase(paired) == "is not distinguishable from"
    assert stats.rank({"A": PASSIVE, "B": PASSIVE * NOISE})["order"] in ("A ~ B", "B ~ A")


@pytest.mark.parametrize("stderr,expected", [(0.049, 1), (0.051, 0)])
def test_the_verdict_threshold_is_two_standard_errors(stderr, expected):
    """Exact: a 10 % excess is significant with a standard error of 4.9 % (2.04 SE) and not
    with 5.1 % (1.96 SE)."""
    assert stats.SIGNIFICANCE == 2.0
    assert stats.verdict({"mean": 1.1, "stderr": stderr}) == expected
    assert stats.verdict({"mean": 0.9, "stderr": stderr}) == -expected


def test_with_one_seed_any_difference_counts_as_significant():
    """Documented edge case, exact: n = 1 has no standard error (0.0), so a 0.1 % difference
    gives a verdict and '>' in the ranking; one seed is a smoke test, not evidence."""
    assert stats.compare_paired([1.001], [1.0]) == 1
    assert stats.rank({"A": [1.0], "B": [1.001]})["order"] == "B > A"
    assert stats.rank({"A": [1.0], "B": [1.0]})["order"] == "A ~ B"


def test_ranking_of_a_known_order_joins_significant_neighbours_with_gt_and_others_with_tilde():
    """Exact strings: B = 1.5 A, C = B within +-3 % noise (C/B = 0.9975 +- 0.7 %),
    D = 0.6 A, each with 2 % noise; the order is by the paired ratio to the first method."""
    a = PASSIVE[:6]
    b = a * [1.50, 1.52, 1.48, 1.51, 1.49, 1.50]
    c = b * [1.02, 0.97, 1.01, 0.99, 1.00, 0.995]
    d = a * [0.60, 0.62, 0.58, 0.61, 0.59, 0.60]
    ranked = stats.rank({"A": a, "B": b, "C": c, "D": d})
    assert ranked["order"] == "B ~ C > A > D"
    assert ranked["sequence"] == "B > C > A > D"
    assert ranked["pairs"] == {"A-B": -1, "A-C": -1, "A-D": 1, "B-C": 0, "B-D": 1, "C-D": 1}


def test_ordering_is_largest_first_and_keeps_the_given_order_for_ties():
    """Exact strings."""
    assert stats.ordering({"A": 0.87, "B": 0.98, "C": 0.94, "D": 0.80}) == "B > C > A > D"
    assert stats.ordering({"A": 1.0, "B": 1.0}) == "A > B"


def test_first_changes_find_the_first_reorder_and_the_first_significant_reversal():
    """Exact levels: at 2 N the order of two indistinguishable methods flips (a reorder, not a
    reversal); at 5 N a significant pair of the frictionless order is reversed."""
    a = PASSIVE
    base = stats.rank({"A": a, "B": 1.3 * a * NOISE * 1.001, "C": 1.3 * a})
    flipped = stats.rank({"A": a, "B": 1.3 * a, "C": 1.3 * a * NOISE * 1.001})
    reversed_ = stats.rank({"A": a, "B": 0.7 * a * NOISE, "C": 1.3 * a})
    same = stats.rank({"A": a, "B": 1.3 * a * NOISE * 1.002, "C": 1.3 * a})
    assert base["order"] == "B ~ C > A" and flipped["order"] == "C ~ B > A"
    assert base["pairs"] == {"A-B": -1, "A-C": -1, "B-C": 0}
    assert stats.first_changes(base, [(1.0, same), (2.0, flipped), (5.0, reversed_)]) == (2.0,
                                                                                          5.0)
    assert stats.first_changes(base, [(1.0, same), (2.0, flipped)]) == (2.0, None)
    assert stats.first_changes(base, [(1.0, same)]) == (None, None)
    assert stats.first_changes(base, []) == (None, None)


def test_report_findings_use_the_verdicts_and_the_ordering_line():
    """Exact phrases: the report's findings say what stats.verdict says, per method."""
    from onewheel_mj.metrics import RESULT_KEYS
    from onewheel_mj.report.tables import format_findings

    paper = {m: {**dict.fromkeys(RESULT_KEYS, 1.0), "body_acc": v} for m, v in
             {"A": 0.8732, "B": 0.634, "C": 0.613, "D": 0.608}.items()}
    mean = {m: {**dict.fromkeys(RESULT_KEYS, 1.0), "body_acc": v} for m, v in
            {"A": 0.8732, "B": 0.98, "C": 0.61, "D": 0.87}.items()}
    paired = {"B": stats.paired_ratio(1.3 * PASSIVE, PASSIVE),
              "C": stats.paired_ratio(0.7 * PASSIVE * NOISE, PASSIVE),
              "D": stats.paired_ratio(PASSIVE * NOISE, PASSIVE)}
    text = format_findings(["A", "B", "C", "D"], mean, paper, paired)
    assert "body_acc ordering: ours B > A > D > C; paper A > B > C > D" in text
    assert "B is worse than passive: body_acc +30.0% +-0.0%" in text
    assert "C beats passive: body_acc -30.0%" in text
    assert "D is not distinguishable from passive: body_acc " in text
    unpaired = format_findings(["A", "B", "C"], mean, paper)
    assert "B does not beat passive" in unpaired and "C beats passive" in unpaired


def test_the_friction_studys_ranking_reports_the_first_reorder_and_reversal_per_mode():
    """Exact levels on synthetic entries: Coulomb swaps two indistinguishable methods at 2 N
    and reverses a significant pair at 5 N; contact changes nothing (None)."""
    from onewheel_mj.experiments.compare import make_variants, ranking

    rows = [v for v in make_variants([0, 2, 5]) if v.backend == "mujoco"]
    a = list(PASSIVE)
    per_variant = {
        "mujoco none": {"A": a, "B": 1.3 * PASSIVE * NOISE * 1.001, "C": 1.3 * PASSIVE},
        "mujoco coulomb 2N": {"A": a, "B": 1.3 * PASSIVE, "C": 1.3 * PASSIVE * NOISE * 1.001},
        "mujoco coulomb 5N": {"A": a, "B": 0.7 * PASSIVE * NOISE, "C": 1.3 * PASSIVE},
    }
    entries = [{"name": v.name, "method": m, "calibrated": None,
                "body_acc_per_seed": list(per_variant.get(v.name, per_variant["mujoco none"])[m])}
               for m in "ABC" for v in rows]
    result = ranking(entries, ["A", "B", "C"], rows)
    fixed = result["fixed"]
    assert fixed["frictionless"] == "B ~ C > A"
    assert fixed["order"]["mujoco coulomb 2N"] == "C ~ B > A"
    assert fixed["order"]["mujoco coulomb 5N"] == "C > A > B"
    assert fixed["first_reorder"] == {"coulomb": 2.0, "contact": None}
    assert fixed["first_reversal"] == {"coulomb": 5.0, "contact": None}
    assert "calibrated" not in result  # no variant was recalibrated
    assert ranking(entries, ["A"], rows) is None


def test_stats_imports_nothing_but_numpy_and_the_standard_library():
    """Exact: the statistics stay a leaf that any layer may use."""
    tree = ast.parse(Path(stats.__file__).read_text())
    imported = {alias.name.split(".")[0] for node in ast.walk(tree)
                if isinstance(node, ast.Import) for alias in node.names}
    imported |= {node.module.split(".")[0] for node in ast.walk(tree)
                 if isinstance(node, ast.ImportFrom) and node.module}
    assert imported <= {"__future__", "math", "collections", "numpy"}, imported
