#!/usr/bin/env python
"""The readings of docs/verification.md's table that no other result file holds: the rig's
mode frequencies and linearised eigenvalue errors, the valve's 1 V step response against
scipy.signal, the 2 V step against the 3-DOF ODE, the velocity sensors, the 2-DOF model
against the 3-DOF one and the callback spring against MuJoCo's tendon dead band.

Each is computed by :mod:`onewheel_mj.experiments.verification`, the code the tests assert
their tolerances on (tests/test_physics_agreement.py, tests/test_callbacks.py); the
committed file is checked against a fresh computation by tests/test_verification_numbers.py.

Usage::

    python scripts/verification_numbers.py --json docs/results/verification.json  # ~15 s
"""

from __future__ import annotations

import argparse
import json
import sys

from onewheel_mj.outputs import measurement_start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", metavar="PATH", help="also write the readings as JSON")
    args = parser.parse_args(argv)
    measuring = measurement_start()

    from onewheel_mj.experiments.verification import readings

    values = readings()
    if args.json:
        from onewheel_mj.outputs import measured_on, write_json

        write_json(args.json, {"measured_on": measured_on(measuring), **values})
    print(json.dumps(values, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
