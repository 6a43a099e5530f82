"""The committed readings of docs/verification.md (docs/results/verification.json, written by
scripts/verification_numbers.py) are what the code computes today, so the page cannot go
stale silently: each section is computed afresh and compared with the file.

Tolerances: 1e-6 relative for a reading of the physics (each computation is deterministic:
1e-6 leaves room for another platform's rounding, 1e-16 a step grown over the runs' 1e4-1e5
steps, and catches any change the page's 2-4 digits could show); a reading at rounding level
(the valve's eigenvalues, implicitfast's step response, the two springs) may differ
between platforms, so only its growth beyond 100x the file's is an error, since then the
page's "rounding" would be stale; the last instant of zero force exactly.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers import agreement_run

from onewheel_mj.experiments import verification
from onewheel_mj.params import RigParams

FILE = Path(__file__).resolve().parents[1] / "docs" / "results" / "verification.json"
ROUNDING = {("modes", "max_relative_valve_eigenvalue_error"),
            ("actuator_step", "implicitfast 0.0005", "max_error_N"),
            ("spring_dead_band", "max_state_difference_m")}
EXACT = {"last_zero_s", "dead_time"}


def _leaves(value, path=()):
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _leaves(item, (*path, key))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from _leaves(item, (*path, i))
    else:
        yield path, value


def _compare(committed: dict, fresh: dict) -> list[str]:
    assert set(dict(_leaves(committed))) == set(dict(_leaves(fresh)))  # the same readings
    stale = []
    for path, want in _leaves(committed):
        got = dict(_leaves(fresh))[path]
        if path[-1] in EXACT:
            ok = got == want
        elif any(path[:len(r)] == r for r in ROUNDING):
            ok = got <= 100 * want
        else:
            ok = got == pytest.approx(want, rel=1e-6)
        if not ok:
            stale.append(f"{'/'.join(map(str, path))}: file {want!r}, now {got!r}")
    return stale


def test_the_committed_file_has_every_section_and_says_where_it_was_made():
    committed = json.loads(FILE.read_text())
    assert set(committed) == {"measured_on", *verification.SECTIONS}
    assert committed["measured_on"]["command"].startswith("python scripts/verification_numbers.py")


@pytest.mark.parametrize("section", sorted(verification.SECTIONS))
def test_the_committed_readings_are_todays(section):
    """About 1 s a section, the ODE's runs shared with tests/test_physics_agreement.py."""
    kwargs = {"run": agreement_run} if section == "ode" else {}
    fresh = json.loads(json.dumps(verification.SECTIONS[section](RigParams(), **kwargs)))
    committed = json.loads(FILE.read_text())[section]
    stale = _compare(committed, fresh)
    assert not stale, ("re-run python scripts/verification_numbers.py --json "
                       "docs/results/verification.json: " + "; ".join(stale))
