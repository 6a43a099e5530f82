"""``onewheel compare``: contact and Coulomb friction against the ideal ODE (docs/model.md §13).

Each test states its tolerance and why it is fair in its docstring's first line. The
numbers quoted as "measured" are from the runs these tests make (seed 0 unless said).
"""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest

import onewheel_mj
from onewheel_mj.cli import main
from onewheel_mj.experiments.compare import (
    compare,
    creep,
    guide_friction,
    make_variants,
    public,
)
from onewheel_mj.metrics import RESULT_KEYS
from onewheel_mj.params import FrictionConfig, RigParams
from onewheel_mj.spec import RunSpec

PARAMS = RigParams()
SHORT = dict(duration=3.0, settle=1.0)
SHORT_SPEC = RunSpec(**SHORT)
ENTRY_KEYS = {"name", "method", "backend", "friction", "road_rms", "rms", "J", "diff_vs_ode3",
              "stick_fraction", "wall_time", "ratio_to_A", "holding_fraction", "calibrated"}


@functools.cache
def variants(levels=(0.0, 2.0, 5.0, 10.0)) -> dict:
    return {v.name: v for v in make_variants(levels)}


def rows(*names: str) -> list:
    return [variants()[n] for n in names]


def by_name(result: dict, method: str = "A") -> dict:
    return {e["name"]: e for e in result["variants"] if e["method"] == method}


# ---------------------------------------------------------------- friction zero: rig == ODE


def test_frictionless_rig_and_contact_at_zero_preload_match_the_3dof_ode_at_the_default_step():
    """4e-4 of RMS z1 for the frictionless rig, 2e-4 with the contact bushings at zero
    preload (measured 1.35e-4 under the default RK4 at the auto step, 5/3 ms here, and
    6.0e-5 at contact's auto step, 1 ms): about three times the measured error, which is
    deterministic; the margin is for arithmetic reordered by another numpy or compiler, not
    for noise. At 1 ms the rig measured 7.0e-6, where the spring's kinks at +-a, not the
    step, set the floor (RK4 at 0.5 ms measures 2.1e-6, not 16 times less)."""
    result = compare(RunSpec(), ["A"], variants=rows("ode3", "mujoco none", "mujoco contact 0N"),
                     seeds=[0])
    e = by_name(result)
    print(f"\nz1 difference from the ODE: rig {e['mujoco none']['diff_vs_ode3']['body_disp']:.2e}"
          f", contact 0 N {e['mujoco contact 0N']['diff_vs_ode3']['body_disp']:.2e}")
    assert e["ode3"]["diff_vs_ode3"] == {"body_disp": 0.0, "body_acc": 0.0}
    assert e["mujoco none"]["diff_vs_ode3"]["body_disp"] < 4e-4
    # Bushings touching the poles without preload add almost no friction: with the faded-in
    # excitation, 3 of 1000 samples show a contact force on the body (peak 1.31 N, RMS
    # 0.047 N on seed 0), against 10 N for the lightest study level.
    assert e["mujoco contact 0N"]["diff_vs_ode3"]["body_disp"] < 2e-4
    assert e["mujoco contact 0N"]["friction_peak"]["body"] < 2.0


@pytest.mark.parametrize("setting,bound", [
    (dict(integrator="implicitfast", timestep=5e-4), 0.0085),   # measured 0.741 %
    (dict(integrator="implicitfast", timestep=2.5e-4), 0.0043),  # measured 0.370 %
    (dict(integrator="RK4", timestep=1e-3), 2e-5),               # measured 7.0e-6
    (dict(integrator="RK4", timestep=5e-4), 6e-6),               # measured 2.1e-6
])
def test_frictionless_rig_matches_the_3dof_ode_at_other_integrators_and_steps(setting, bound):
    """About 15 % above the measured RMS z1 difference for semi-implicit Euler (first order:
    0.74 % at 0.5 ms halves to 0.37 % at 0.25 ms, so a wrong order or a lost input shows),
    three times it for RK4 at 0.5 ms (its error is at the kinks' floor)."""
    result = compare(RunSpec().replace(**setting), ["A"], variants=rows("ode3", "mujoco none"),
                     seeds=[0])
    error = by_name(result)["mujoco none"]["diff_vs_ode3"]["body_disp"]
    print(f"\n{setting}: z1 difference from the ODE {error:.3e}")
    assert error < bound


def test_guide_friction_recovered_from_the_series_is_zero_without_friction_and_F_with_it():
    """1e-6 N without friction (the residual is rounding), F to 1e-6 N when Coulomb slides
    faster than 30 mm/s: the recovered force is the equation of motion's residual, exact at the
    sample instants. Slower, MuJoCo's soft frictionloss aims at the deceleration b |v|
    (b = 2/(0.95 x 20 ms) = 105 1/s) rather than saturating: measured at 2-10 N, 0.2-0.9 %
    of samples with |v| > 10 mm/s have a friction below F or even along the motion, none
    above 30 mm/s."""
    frictionless = onewheel_mj.run(method="A", seed=0, **SHORT)
    coulomb = onewheel_mj.run(method="A", seed=0, friction="coulomb", friction_level=5.0,
                              **SHORT)
    assert max(np.max(np.abs(f)) for f in guide_friction(frictionless.series, PARAMS).values()) \
        < 1e-6
    body = guide_friction(coulomb.series, PARAMS)["body"]
    sliding = np.abs(coulomb.series["body_vel"]) > 0.03
    assert np.max(np.abs(body)) < 5.0 + 1e-6
    np.testing.assert_allclose(np.abs(body[sliding]), 5.0, atol=1e-6)
    # ...and it opposes the motion.
    assert np.all(np.sign(body[sliding]) == -np.sign(coulomb.series["body_vel"][sliding]))


# ---------------------------------------------------------------- friction has its effect


def test_coulomb_friction_lowers_suspension_travel_and_body_acceleration():
    """At least -10 % in RMS z1-z2 and z1'' at 5 N (measured -21 % and -28 %, 3 s record):
    the friction removes energy; 10 % is far outside the 0.7 % integration error."""
    result = compare(SHORT_SPEC, ["A"], variants=rows("mujoco none", "mujoco coulomb 5N",
                                                      "mujoco contact 5N"), seeds=[0])
    e = by_name(result)
    for name in ("mujoco coulomb 5N", "mujoco contact 5N"):
        for key in ("susp_defl", "body_acc"):
            change = e[name]["rms"][key] / e["mujoco none"]["rms"][key] - 1
            print(f"\n{name} {key}: {change:+.1%}")
            assert change < -0.10, (name, key)


def test_at_low_excitation_friction_makes_the_body_stick_to_its_poles():
    """Body stuck > 90 % of the time at 5 N and 0.2 mm road RMS (measured 98.8 % by speed,
    91 % by force) against < 40 % without friction (28 %: slow motion, no stick)."""
    result = compare(SHORT_SPEC.replace(road_rms=0.2e-3), ["A"],
                     variants=rows("mujoco none", "mujoco coulomb 5N"), seeds=[0])
    e = by_name(result)
    assert e["mujoco none"]["stick_fraction"]["body"] < 0.4
    assert e["mujoco none"]["holding_fraction"] is None
    assert e["mujoco coulomb 5N"]["stick_fraction"]["body"] > 0.9
    assert e["mujoco coulomb 5N"]["holding_fraction"]["body"] > 0.8
    # The body, held, barely accelerates: 10x less than without friction (measured 10.4x).
    assert e["mujoco coulomb 5N"]["rms"]["body_acc"] < 0.2 * e["mujoco none"]["rms"]["body_acc"]


# ---------------------------------------------------------------- steady force below F


def test_without_friction_a_steady_force_deflects_the_suspension_to_u_over_k1():
    """Within 1 % of u / k1 after 3 s (measured 1.000): the reference the creep tests use."""
    frictionless = creep("none", level=10.0)
    assert frictionless["deflection_fraction"]["3"] == pytest.approx(1.0, abs=0.01)


def test_coulomb_frictionloss_holds_a_steady_force_below_F_but_creeps_slowly():
    """d(1 s) < 30 % of u/k1 and creep < 0.2 mm/s at 0.7 F, F = 10 N (measured 22.6 %,
    0.14 mm/s): MuJoCo's frictionloss is a soft constraint (solreffriction 20 ms), so a held
    mass creeps with a ~6 s time constant; ideal Coulomb friction would give 0."""
    held = creep("coulomb", level=10.0, fraction=0.7)
    print(f"\ncoulomb creep: {held['deflection_fraction']}, "
          f"{held['creep_rate'] * 1e3:.3f} mm/s")
    assert 0 < held["deflection_fraction"]["0.5"] < 0.2
    assert held["deflection_fraction"]["1"] < 0.3
    assert 0 < held["creep_rate"] < 0.2e-3


def test_coulomb_frictionloss_holds_exactly_with_the_noslip_solver():
    """|d| < 0.1 % of u/k1 for 3 s (measured 0.000): noslip removes the soft-constraint slip
    of frictionloss, so true stiction is available at ~1.6x the cost."""
    held = creep("coulomb", level=10.0, fraction=0.7, solver={"noslip_iterations": 10})
    assert max(abs(v) for v in held["deflection_fraction"].values()) < 1e-3


def test_contact_mode_creeps_under_a_steady_force_below_F_at_a_bounded_rate():
    """Contact: d(0.5 s) < 70 % of u/k1, creep < 0.6 mm/s at 0.7 F, F = 10 N (measured
    59.8 %, 0.51 mm/s; reaches u/k1 in ~3 s: no real stiction); impratio 100 makes it
    creep 10x slower (d(1 s) < 6 %, measured 4.1 %)."""
    soft = creep("contact", level=10.0, fraction=0.7)
    stiff = creep("contact", level=10.0, fraction=0.7, solver={"impratio": 100})
    print(f"\ncontact creep: {soft['deflection_fraction']}, {soft['creep_rate'] * 1e3:.3f} mm/s;"
          f" impratio 100: {stiff['deflection_fraction']}, {stiff['creep_rate'] * 1e3:.3f} mm/s")
    assert soft["deflection_fraction"]["0.5"] < 0.7
    assert 0 < soft["creep_rate"] < 0.6e-3
    assert soft["deflection_fraction"]["3"] > 0.95  # documented: it does not hold
    assert stiff["deflection_fraction"]["1"] < 0.06
    assert stiff["creep_rate"] < 0.1 * soft["creep_rate"]


# ---------------------------------------------------------------- contact against Coulomb


def test_contact_and_coulomb_modes_agree_at_the_same_friction_force_on_a_short_run():
    """RMS z1'' within 8 % and the z1 series within 30 % of the friction's own effect
    (measured over seeds 0-2, A and D, 2-10 N: <= 6.2 % and <= 18 %): the contact mode
    reproduces most of the Coulomb effect; the rest is its soft, velocity-smoothed friction
    law and the bushings' normal-force fluctuations."""
    compared = 0
    for seed in (0, 1):
        result = compare(SHORT_SPEC, ["A", "D"], variants=rows(
            "mujoco none", "mujoco coulomb 2N", "mujoco contact 2N", "mujoco coulomb 10N",
            "mujoco contact 10N"), seeds=[seed])
        for e in result["variants"]:
            d = e["diff_vs_coulomb"]
            if d is None:
                continue
            print(f"\nseed {seed} {e['method']} {e['name']}: RMS z1'' ratio "
                  f"{d['rms_body_acc_ratio']:.3f}, z1 difference {d['of_effect_body_disp']:.1%} "
                  f"of the friction effect")
            assert abs(d["rms_body_acc_ratio"] - 1) < 0.08
            assert d["of_effect_body_disp"] < 0.30
            compared += 1
    assert compared == 8  # 2 seeds x (A, D) x contact at 2 and 10 N


def test_solver_options_that_change_nothing_give_the_same_run_bit_for_bit():
    """Exact equality: solver options only change the compiled model's options."""
    friction = FrictionConfig.from_level("contact", 2.0)
    kwargs = dict(method="D", friction=friction, seed=3, duration=1.0, settle=0.5)
    plain = onewheel_mj.run(**kwargs)
    same = onewheel_mj.run(solver={"impratio": 1.0}, **kwargs)  # MuJoCo's default impratio
    for name, values in plain.series.items():
        np.testing.assert_array_equal(same.series[name], values, err_msg=name)


# ---------------------------------------------------------------- command line and JSON


def test_compare_json_has_one_entry_per_method_and_variant_with_the_keys(tmp_path):
    """Structure only: 2 methods x 6 variants, every key present and of the right kind."""
    out = tmp_path / "c.json"
    rc = main(["compare", "--methods", "A", "B", "--friction-levels", "0", "2", "--seeds", "1",
               "--duration", "2", "--settle", "1", "--quiet", "--json", str(out)])
    assert rc == 0
    data = json.loads(out.read_text())
    names = ["ode3", "ode2", "mujoco none", "mujoco coulomb 2N", "mujoco contact 0N",
             "mujoco contact 2N"]
    assert [(e["method"], e["name"]) for e in data["variants"]] == [
        (m, n) for m in ("A", "B") for n in names]
    for e in data["variants"]:
        assert ENTRY_KEYS <= set(e), ENTRY_KEYS - set(e)
        assert set(e["rms"]) == set(RESULT_KEYS) - {"J"}
        assert set(e["diff_vs_ode3"]) == {"body_disp", "body_acc"}
        assert set(e["stick_fraction"]) == {"body", "wheel"}
        assert e["wall_time"] > 0 and np.isfinite(e["J"])
    contact = next(e for e in data["variants"] if e["name"] == "mujoco contact 2N")
    assert contact["friction"] == {"mode": "contact", "level": pytest.approx(2.0), "mu": 0.3,
                                   "preload": pytest.approx(2.0 / 0.6), "bushings_per_mass": 2}
    assert set(data["meta"]) >= {"methods", "seeds", "road_rms", "stick_threshold",
                                 "definitions", "wall_time_total"}
    # The ranking follows the entries' own per-seed numbers. One seed has no standard error,
    # so any difference separates the two methods with '>' (stats.rank, tested in test_stats).
    frictionless = {e["method"]: e["body_acc_per_seed"][0] for e in data["variants"]
                    if e["name"] == "mujoco none"}
    high, low = sorted(frictionless, key=frictionless.get, reverse=True)
    ranking = data["ranking"]["fixed"]
    assert ranking["frictionless"] == ranking["order"]["mujoco none"] == f"{high} > {low}"
    assert set(ranking["order"]) == set(names)
    assert set(ranking["first_reorder"]) == set(ranking["first_reversal"]) == {"coulomb",
                                                                              "contact"}


def test_explicit_preloads_replace_the_matching_contact_rows():
    """Exact: sliding force 2 mu P per mass for each given preload P."""
    names = [v.name for v in make_variants([0, 2], mu=0.5, preloads=[1.0, 4.0])]
    assert names == ["ode3", "ode2", "mujoco none", "mujoco coulomb 2N",
                     "mujoco contact 1N (preload 1N)", "mujoco contact 4N (preload 4N)"]


@pytest.mark.parametrize("argv,needle", [
    (["--friction-levels", "0", "-1"], "friction level"),
    (["--mu", "0"], "--mu must be a finite number > 0"),
    (["--methods", "A", "Z"], "unknown method 'Z'"),
    (["--bandwidth", "0"], "bandwidth"),
    (["--bandwidth", "60"], "Nyquist"),
    (["--preload", "-2"], "--preload"),
    (["--seeds", "0"], "--seeds must be >= 1"),
    (["--solver", "colour=red"], "unknown solver option 'colour'"),
    (["--json", "/proc/nope/c.json"], "--json"),
    (["--plots", "/proc/nope"], "--plots"),
])
def test_compare_bad_input_gives_one_clear_line(argv, needle, capsys):
    """Exit code 2 and one line naming the bad value, before any run."""
    assert main(["compare", *argv, "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err, err


def test_compare_plots_are_written_as_png(tmp_path):
    """Structure only: four kinds of figure, PNG signature, for each method."""
    from onewheel_mj.report.compare_plots import write_figures

    result = compare(SHORT_SPEC, ["A", "D"],
                     variants=rows("ode3", "mujoco none", "mujoco coulomb 2N",
                                   "mujoco contact 2N"), seeds=[0], keep_series=True)
    written = write_figures(tmp_path, result)
    assert sorted(p.name for p in written) == sorted(
        [f"compare_{kind}_{m}.png" for kind in ("timeseries", "psd", "loop") for m in "AD"]
        + ["compare_J_vs_friction.png"])
    for path in written:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "_series" not in public(result)


@pytest.mark.slow
def test_compare_end_to_end_with_calibration_and_limits(tmp_path):
    """The calibrated view reaches the paper's 0.8732 m/s^2 on A within 1 % per variant."""
    out, plots = tmp_path / "c.json", tmp_path / "plots"
    rc = main(["compare", "--seeds", "2", "--friction-levels", "0", "2", "--calibrate",
               "--limits", "--quiet", "--json", str(out), "--plots", str(plots)])
    assert rc == 0
    data = json.loads(out.read_text())
    for e in data["variants"]:
        if e["backend"] == "mujoco":
            assert e["calibrated"]["passive_body_acc"] == pytest.approx(0.8732, rel=0.01)
        else:
            assert e["calibrated"] is None
    assert len(data["limits"]) >= 4
    assert len(list(plots.glob("compare_*.png"))) == 13


def test_the_cli_states_the_studys_defaults():
    """cli/compare.py keeps its own copy of the defaults so that `onewheel --help` does not
    load MuJoCo; the copy must say what the study does."""
    from onewheel_mj.cli import compare as cli_compare
    from onewheel_mj.experiments import compare as study

    for name in ("DEFAULT_METHODS", "DEFAULT_LEVELS", "DEFAULT_SEEDS", "DEFAULT_MU",
                 "STICK_THRESHOLD"):
        assert getattr(cli_compare, name) == getattr(study, name), name
