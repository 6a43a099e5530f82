"""The warning every command gives when the valve spent much of a record saturated: the
numbers then describe the +-10 V limit more than the controller."""

from __future__ import annotations

import sys

# Above this fraction of recorded samples at the valve's limit, a result gets a warning.
SATURATION_WARNING = 0.05


def warn_saturation(items, stream=None) -> int:
    """One line on stderr per ``(label, fraction)`` above :data:`SATURATION_WARNING`;
    returns how many were warned about."""
    stream = stream or sys.stderr
    count = 0
    for label, fraction in items:
        if fraction is not None and fraction > SATURATION_WARNING:
            where = f" ({label})" if label else ""
            print(f"onewheel: warning: the valve was saturated on {fraction:.0%} of the "
                  f"samples{where}, above {SATURATION_WARNING:.0%}: the result shows the "
                  f"valve's limit more than the controller", file=stream)
            count += 1
    return count
