"""The published numbers we compare against (never used to compute a result).

Tables 2 and 3 of the 2004 study, measured on the real rig: Table 2 at 5 Hz bandwidth
(docs/model.md §12), Table 3 at 2.5 Hz, the robustness test ("the parameters characterizing
the active control in Method D are not varied": controllers unchanged, and the vibrator's
amplitude kept, so A's RMS z1'' is not the 5 Hz 0.8732). ``force`` is the RMS control
force [N]; ``J`` is the paper's 10 x E[...] form (see :mod:`onewheel_mj.metrics`).
"""

from __future__ import annotations

TARGET_PASSIVE_BODY_ACC = 0.8732  # m/s^2, Method A, the calibration target

TABLE2_5HZ: dict[str, dict[str, float]] = {
    "A": {"body_acc": 0.8732, "body_vel": 3.748e-2, "body_disp": 2.262e-3,
          "susp_defl": 1.713e-3, "tyre_defl": 3.734e-3, "force": 0.0, "J": 7.633},
    "B": {"body_acc": 0.6343, "body_vel": 2.208e-2, "body_disp": 1.225e-3,
          "susp_defl": 1.256e-3, "tyre_defl": 2.968e-3, "force": 25.8, "J": 4.025},
    "C": {"body_acc": 0.6126, "body_vel": 2.296e-2, "body_disp": 1.571e-3,
          "susp_defl": 1.513e-3, "tyre_defl": 2.957e-3, "force": 27.3, "J": 3.755},
    "D": {"body_acc": 0.6078, "body_vel": 2.245e-2, "body_disp": 1.580e-3,
          "susp_defl": 1.585e-3, "tyre_defl": 2.861e-3, "force": 25.6, "J": 3.696},
}

TABLE3_2_5HZ: dict[str, dict[str, float]] = {
    "A": {"body_acc": 0.5166, "body_vel": 3.143e-2, "body_disp": 2.730e-3,
          "susp_defl": 1.372e-3, "tyre_defl": 2.505e-3, "force": 0.0, "J": 2.674},
    "B": {"body_acc": 0.3270, "body_vel": 1.800e-2, "body_disp": 2.020e-3,
          "susp_defl": 1.351e-3, "tyre_defl": 1.469e-3, "force": 19.8, "J": 1.071},
    "C": {"body_acc": 0.3219, "body_vel": 1.803e-2, "body_disp": 2.216e-3,
          "susp_defl": 1.443e-3, "tyre_defl": 1.593e-3, "force": 24.9, "J": 1.038},
    "D": {"body_acc": 0.3150, "body_vel": 1.859e-2, "body_disp": 2.159e-3,
          "susp_defl": 1.378e-3, "tyre_defl": 1.463e-3, "force": 25.2, "J": 0.994},
}

# The paper's tables by number: (bandwidth [Hz], cells).
TABLES: dict[str, tuple[float, dict[str, dict[str, float]]]] = {
    "2": (5.0, TABLE2_5HZ),
    "3": (2.5, TABLE3_2_5HZ),
}

UNITS = {"body_acc": "m/s^2", "body_vel": "m/s", "body_disp": "m", "susp_defl": "m",
         "tyre_defl": "m", "force": "N", "J": "-"}
LABELS = {"body_acc": "z1''", "body_vel": "z1'", "body_disp": "z1", "susp_defl": "z1-z2",
          "tyre_defl": "z2-w", "force": "u", "J": "J"}


def table_number(bandwidth: float) -> str | None:
    """The number of the paper's table at ``bandwidth`` [Hz] ("2" at 5 Hz, "3" at 2.5 Hz), or
    None."""
    return next((n for n, (bw, _) in TABLES.items() if abs(bandwidth - bw) < 1e-9), None)


def paper_table(bandwidth: float) -> dict[str, dict[str, float]] | None:
    """The published table for ``bandwidth`` [Hz] (Table 2 at 5 Hz, Table 3 at 2.5 Hz), or
    None."""
    number = table_number(bandwidth)
    return TABLES[number][1] if number else None
