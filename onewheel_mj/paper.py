"""The published numbers we compare against (never used to compute a result).

Table 2 of the 2004 study, 5 Hz bandwidth, measured on the real rig
(paper, Table 2; docs/model.md §12). ``force`` is the RMS control force [N];
``J`` is the paper's 10 x E[...] form (see :mod:`onewheel_mj.metrics`).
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

UNITS = {"body_acc": "m/s^2", "body_vel": "m/s", "body_disp": "m", "susp_defl": "m",
         "tyre_defl": "m", "force": "N", "J": "-"}
LABELS = {"body_acc": "z1''", "body_vel": "z1'", "body_disp": "z1", "susp_defl": "z1-z2",
          "tyre_defl": "z2-w", "force": "u", "J": "J"}


def paper_table(bandwidth: float) -> dict[str, dict[str, float]] | None:
    """The published table for ``bandwidth`` [Hz], or None (only 5 Hz is published)."""
    return TABLE2_5HZ if abs(bandwidth - 5.0) < 1e-9 else None
