"""Test controllers shared by several test modules (imported as ``helpers``: pytest puts this
folder on sys.path)."""

import math


class NanAfter:
    """A controller whose output becomes NaN from ``t_bad`` on: its runs diverge then."""

    name = "nan"
    road_estimate = fuzzy_variable = math.nan

    def __init__(self, t_bad):
        self.t_bad = t_bad

    def reset(self):
        pass

    def step(self, reading):
        return math.nan if reading.time >= self.t_bad else 0.0
