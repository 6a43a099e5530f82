"""The batched engine: many rigs in one mujoco.batch.Batch give the numbers of one-at-a-time
runs bit for bit; a rig that diverges inside a batch is stopped and named, the others finish;
the executor does not change a number."""

import numpy as np
import pytest

import onewheel_mj
from onewheel_mj import runner
from onewheel_mj.controllers.rowwise import RowDot, RowMap
from onewheel_mj.experiments import executors
from onewheel_mj.experiments.batch import StudyFailed, plan_batches, run_specs
from onewheel_mj.params import ParameterError

SHORT = dict(settle=0.3, duration=1.2)


def _same(a, b):
    """Exact: the same MuJoCo calls, and controllers whose arithmetic is row by row."""
    assert set(a.series) == set(b.series)
    for name, values in a.series.items():
        np.testing.assert_array_equal(values, b.series[name], err_msg=name)
    assert a.rms.keys() == b.rms.keys() and a.saturated == b.saturated
    np.testing.assert_array_equal(list(a.rms.values()), list(b.rms.values()))
    assert (a.divergence is None) == (b.divergence is None)
    if a.divergence is not None:  # to_dict: a NaN value compares equal to itself
        assert a.divergence.to_dict() == b.divergence.to_dict()


def test_the_row_by_row_products_give_one_rig_the_bits_of_any_batch():
    """Exact: a row of a 1-, 7- and 300-row batch and the vector give the same bits."""
    rng = np.random.default_rng(4)
    m, v = rng.standard_normal((3, 16)), rng.standard_normal(16)
    rows = rng.standard_normal((300, 16)) * 10.0 ** rng.integers(-6, 6, (300, 1))
    for n in (1, 7, 300):
        np.testing.assert_array_equal(RowMap(m)(rows[:n])[0], RowMap(m)(rows[0]))
        np.testing.assert_array_equal(RowDot(v)(rows[:n])[0], RowDot(v)(rows[0]))
    np.testing.assert_array_equal(RowMap(m)(rows[:, :8], rows[:, 8:]), RowMap(m)(rows))
    np.testing.assert_allclose(RowMap(m)(rows), rows @ m.T, rtol=1e-12, atol=1e-12 * 1e6)


def test_a_batch_of_every_method_seed_friction_and_rig_matches_one_at_a_time_runs():
    """One run_batch call: methods A-D, skyhook, lqr on two seeds, Coulomb friction (its own
    model, its own batch) and a rig of other damping (same layout: Batch.set_models), each
    equal bit for bit to its own mj_step loop with the scalar controller (_run_single)."""
    base = onewheel_mj.RunSpec(**SHORT)
    specs = [runner.spec_from_kwargs(method=m, seed=s, **SHORT)
             for m in ("A", "B", "C", "D", "skyhook", "lqr") for s in (0, 3)]
    specs.append(runner.spec_from_kwargs(method="D", seed=1, friction="coulomb",
                                         friction_level=20.0, **SHORT))
    specs.append(base.replace(method="C", seed=2, susp_damping=300.0))
    batched = runner.run_batch(specs)
    for spec, result in zip(specs, batched, strict=True):
        assert result.spec == spec and result.divergence is None
        _same(result, runner._run_single(spec))


FORMER_DEFAULT = dict(integrator="implicitfast", timestep=5e-4)


def test_both_vibrator_drives_batch_bit_for_bit_the_rk4_default_and_the_former_default():
    """RK4 (the default: the vibrator integrates fe's slope, act reset to fe every sample)
    and implicitfast at 0.5 ms (the former default: fe at the step's midpoint) in one
    run_batch call, so in two batches; every run equal bit for bit to its own mj_step
    loop (_run_single: MujocoRig.step)."""
    from onewheel_mj.backends.mujoco_rig import vibrator_act
    from onewheel_mj.model import build_model
    from onewheel_mj.spec import ModelSettings

    assert vibrator_act(build_model()) is not None  # the default ramps
    assert vibrator_act(build_model(model=ModelSettings(**FORMER_DEFAULT))) is None
    specs = [runner.spec_from_kwargs(method=m, seed=s, **SHORT, **model)
             for model in ({}, FORMER_DEFAULT) for m in ("A", "D") for s in (0, 3)]
    specs.append(runner.spec_from_kwargs(method="C", seed=1, friction="coulomb",
                                         friction_level=20.0, **SHORT, **FORMER_DEFAULT))
    batched = runner.run_batch(specs)
    for spec, result in zip(specs, batched, strict=True):
        assert result.spec == spec and result.divergence is None
        _same(result, runner._run_single(spec))
    # the two drives are different physics (not one scheme twice)
    assert batched[0].rms["body_acc"] != batched[4].rms["body_acc"]


def test_a_run_alone_equals_the_same_run_inside_a_batch():
    specs = [runner.spec_from_kwargs(method="D", seed=s, **SHORT) for s in range(5)]
    batched = runner.run_batch(specs)
    _same(onewheel_mj.run(specs[3]), batched[3])


def _diverging_batch():
    """Seeds 0-2 of Method A, seed 1 with a road 200x too high: its body leaves the rails
    (beyond 1 m) at 0.47 s, in the record."""
    specs = [runner.spec_from_kwargs(method="A", seed=s, **SHORT) for s in range(3)]
    specs[1] = specs[1].replace(road_rms=0.3)
    return specs


def test_a_rig_that_diverges_inside_a_batch_is_stopped_and_named_and_the_others_finish():
    specs = _diverging_batch()
    results = runner.run_batch(specs)
    bad = results[1].divergence
    assert bad is not None and SHORT["settle"] < bad.time < SHORT["settle"] + SHORT["duration"]
    assert bad.quantity.endswith("_disp") and "beyond" in bad.reason
    assert 0 < len(results[1].series["t"]) < len(results[0].series["t"])
    _same(results[1], runner._run_single(specs[1]))  # the same record, time and quantity
    for i in (0, 2):
        assert results[i].divergence is None
        _same(results[i], runner._run_single(specs[i]))
    with pytest.raises(StudyFailed, match=r"method A, seed 1: simulation diverged") as info:
        run_specs(specs)
    assert info.value.seed == 1 and info.value.divergence.to_dict() == bad.to_dict()


def test_a_rig_mujoco_raises_for_inside_a_batch_is_stopped_and_named(monkeypatch):
    """mujoco.batch raises SimulationError naming the simulations whose call failed (they
    keep their state; the others ran): those rigs stop with a "MuJoCo error" record at the
    end of that sample, the others finish with their one-at-a-time numbers. MuJoCo itself
    cannot be made to fail on this rig, so the rollout of sample 40 says rig 1 failed."""
    import mujoco.batch

    from onewheel_mj.backends.batched import BatchedRig

    rollout = BatchedRig._rollout_all

    def failing(self, control):
        rollout(self, control)
        if self.sample == 40:
            raise mujoco.batch.SimulationError(np.array([1]), "made up", self.n)

    monkeypatch.setattr(BatchedRig, "_rollout_all", failing)
    specs = [runner.spec_from_kwargs(method="D", seed=s, **SHORT) for s in range(3)]
    results = runner.run_batch(specs)
    bad = results[1].divergence
    assert bad.quantity == "MuJoCo" and bad.reason.startswith("MuJoCo error")
    assert bad.time == pytest.approx(0.41)  # the end of sample 40
    # the record (from 0.3 s) keeps samples 30-40, read before the failing rollout
    np.testing.assert_allclose(results[1].series["t"], np.arange(30, 41) * 0.01)
    for i in (0, 2):
        assert results[i].divergence is None
        _same(results[i], runner._run_single(specs[i]))


def test_a_controller_output_that_is_not_finite_stops_only_its_rig(monkeypatch):
    """A registered controller NaN where |z1''| > 20 m/s^2: only the rig on the strong road
    (35x the RMS: 56 m/s^2 at its peak, the others 2.9 at most) gets there; the others run
    to the end with their one-at-a-time numbers."""
    from onewheel_mj import controllers
    from onewheel_mj.controllers.base import Passive

    class NanWhenShaken(Passive):
        name = "shaken"

        def step(self, reading):
            return np.where(np.abs(reading.body_acc) > 20.0, np.nan, 0.0)

    monkeypatch.setitem(controllers.METHODS, "shaken", lambda params: NanWhenShaken())
    specs = [runner.spec_from_kwargs(method="shaken", seed=s, **SHORT) for s in range(3)]
    specs[2] = specs[2].replace(road_rms=0.05)
    results = runner.run_batch(specs)
    assert results[2].divergence.quantity == "valve_voltage"
    for i in (0, 1):
        assert results[i].divergence is None
    for spec, result in zip(specs, results, strict=True):
        _same(result, runner._run_single(spec))


def test_batches_are_contiguous_at_most_the_cap_and_at_least_one_per_job():
    specs = list(range(600))
    assert [len(b) for b in plan_batches(specs, 1)] == [200, 200, 200]
    assert [len(b) for b in plan_batches(specs[:10], 4)] == [3, 3, 2, 2]
    assert [len(b) for b in plan_batches(specs[:513], 2)] == [129, 128, 128, 128]  # 2 rounds
    assert [len(b) for b in plan_batches(specs[:600], 2)] == [150] * 4
    assert sum(plan_batches(specs[:10], 4), []) == list(range(10))
    assert plan_batches(specs[:1], 8) == [[0]]


def test_the_executor_is_chosen_by_name_and_an_unused_address_is_an_error():
    assert executors.make("local").name == "local"
    with pytest.raises(ParameterError, match="--address is for --executor ray"):
        executors.make("local", address="auto")
    with pytest.raises(ParameterError, match="unknown executor 'spark'"):
        executors.make("spark")


@pytest.mark.slow
def test_the_ray_executor_gives_the_local_numbers_bit_for_bit():
    """A local Ray instance (started here, stopped after): the same results as the local
    executor, 2 batches over Ray's workers."""
    ray = pytest.importorskip("ray")
    specs = [runner.spec_from_kwargs(method=m, seed=s, **SHORT) for m in ("A", "D")
             for s in range(3)]
    local = run_specs(specs, jobs=2)
    try:
        with executors.using(executors.make("ray")):
            remote = run_specs(specs, jobs=2)
    finally:
        ray.shutdown()
    for a, b in zip(local, remote, strict=True):
        _same(a, b)


@pytest.mark.slow
def test_a_batch_of_256_rigs_gives_each_rig_its_single_run_bits():
    """The largest batch a study plans (MAX_BATCH = 256): A-D on 64 seeds, with the body
    mass spread over the batch (every rig its own model) and Coulomb friction on a quarter
    of them: each of the 256 results equals the rig run alone, bit for bit."""
    from onewheel_mj.experiments.batch import MAX_BATCH
    from onewheel_mj.spec import RunSpec

    base = RunSpec(settle=0.2, duration=0.8)
    specs = [base.replace(**{"controller.name": "ABCD"[i % 4], "seed": i // 4,
                             "body_mass": 18.0 + 0.01 * i,
                             "friction_level": 2.0 if i % 4 == 1 else 0.0})
             for i in range(MAX_BATCH)]
    batched = runner.run_batch(specs)
    assert len(batched) == 256
    for spec, result in zip(specs, batched, strict=True):
        _same(result, runner.run(spec))
