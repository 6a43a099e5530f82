"""The compiled controller kernels (controllers/kernels.py) give the numpy reference code's
numbers bit for bit: on whole closed-loop runs (one rig and a batch, every fuzzy method and
observer variant) and, for np.interp's stand-in, on the fuzzy inputs of a run plus the
edge cases (breakpoints hit exactly, beyond the table, infinities, NaN, signed zeros)."""

import numpy as np
import pytest

import onewheel_mj
from onewheel_mj import runner
from onewheel_mj.controllers import kernels
from onewheel_mj.controllers.compensator import CompensatorParams, discretize_compensator
from onewheel_mj.controllers.fuzzy import FuzzyParams, FuzzyReasoner, FuzzyRule
from onewheel_mj.controllers.rowwise import kernels as load_kernels

SHORT = dict(settle=0.3, duration=1.0)


def _bits(values) -> np.ndarray:
    return np.ascontiguousarray(values, dtype=float).view(np.int64)


def _both(monkeypatch, fn):
    """``fn()`` with the numpy reference code, then with the kernels."""
    monkeypatch.setattr(kernels, "ENABLED", False)
    reference = fn()
    monkeypatch.setattr(kernels, "ENABLED", True)
    return reference, fn()


def test_the_accessor_is_the_kernels_module():
    assert load_kernels() is kernels


@pytest.mark.parametrize("method, options, model", [
    ("B", {}, {}),
    ("C", {}, {}),
    ("D", {}, {}),
    ("D", {"observer_sign": -1}, {"bandwidth": 2.5}),
    ("D", {"observer_force": "commanded", "observer_interpolation": "linear"}, {}),
    ("D", {"observer_interpolation": "zoh", "lead_ratio": 3.0}, {}),
])
def test_a_run_with_the_kernels_is_the_numpy_run_bit_for_bit(monkeypatch, method, options,
                                                             model):
    specs = [runner.spec_from_kwargs(method=method, method_options=options, seed=s, **SHORT,
                                     **model) for s in (0, 1)]
    reference, compiled = _both(monkeypatch, lambda: (runner.run_batch(specs),
                                                      [onewheel_mj.run(specs[0])]))
    for ref, new in zip([*reference[0], *reference[1]], [*compiled[0], *compiled[1]],
                        strict=True):
        assert set(ref.series) == set(new.series)
        for name, values in ref.series.items():
            np.testing.assert_array_equal(_bits(new.series[name]), _bits(values), err_msg=name)


def test_the_scalar_call_of_each_component_matches_numpy(monkeypatch):
    """Floats in, as the dm-control task steps a controller: the same numbers both ways."""
    rng = np.random.default_rng(2)
    u = rng.standard_normal(50) * 5.0

    def filtered():
        gc = discretize_compensator(CompensatorParams(), 0.01)
        return [float(gc(float(x))) for x in u]

    def fuzzy():
        return [float(FuzzyReasoner().output(float(x))) for x in u]

    for fn in (filtered, fuzzy):
        reference, compiled = _both(monkeypatch, fn)
        np.testing.assert_array_equal(_bits(compiled), _bits(reference))


def _tables(rules):
    return FuzzyReasoner(FuzzyParams(rules=tuple(rules))).tables


def test_interp_is_np_interp_on_a_runs_inputs_and_the_edge_cases(monkeypatch):
    monkeypatch.setattr(kernels, "ENABLED", True)
    run = onewheel_mj.run(runner.spec_from_kwargs(method="D", **SHORT))
    s = np.asarray(run.series["fuzzy_s"])
    rng = np.random.default_rng(0)
    edges = np.array([-np.inf, np.inf, np.nan, 0.0, -0.0, -1.0, 1.0, 0.5, -0.5, 1e300, -1e-300,
                      np.nextafter(1.0, 2.0), np.nextafter(-1.0, -2.0), np.nextafter(0.0, -1.0)])
    x = np.concatenate([s, edges, rng.standard_normal(2000) * 2.0,
                        rng.uniform(-1.0, 1.0, 2000)])
    tables = [((-1.0, 0.0), (1.0, 0.0)), ((-1.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
              ((0.0, 1.0), (0.0, 1.0)), ((0.3,), (0.7,)),
              ((-2.0, -0.7, -0.1, 0.0, 0.4, 1.3), (0.1, 0.9, 0.2, 1.0, 0.0, 0.6))]
    for xp, fp in tables:
        reference = np.interp(x, xp, fp)
        compiled = np.array([kernels.interp(v, np.array(xp), np.array(fp), len(xp)) for v in x])
        np.testing.assert_array_equal(_bits(compiled), _bits(reference), err_msg=str(xp))


def test_the_fuzzy_output_of_other_rule_bases_matches_numpy(monkeypatch):
    """Rules with constants, slopes and |s| terms (zero ones left out, as numpy leaves them)."""
    rules = [FuzzyRule("N", (-1.5, -0.2), (1.0, 0.0), constant=0.3, slope=-0.2),
             FuzzyRule("Z", (-1.0, 0.0, 0.7), (0.0, 1.0, 0.0), slope=0.1, abs_slope=-0.05),
             FuzzyRule("P", (-0.1, 0.4, 1.2, 2.0), (0.0, 0.5, 1.0, 1.0), constant=-0.4,
                       abs_slope=0.6)]
    s = np.random.default_rng(1).standard_normal((3, 400)) * 1.5
    reference, compiled = _both(
        monkeypatch, lambda: FuzzyReasoner(FuzzyParams(rules=tuple(rules))).output(s))
    assert compiled.shape == s.shape
    np.testing.assert_array_equal(_bits(compiled), _bits(reference))
