"""The paper's performance index and the RMS table (docs/model.md §8, eq. (13)-(14))."""

from __future__ import annotations

import numpy as np

RMS_KEYS = ("body_acc", "body_vel", "body_disp", "susp_defl", "tyre_defl", "force")
RESULT_KEYS = (*RMS_KEYS, "J")

# J = E[l1 z1''^2 + l2 (z1 - z2)^2 + l3 (z2 - w)^2 + rho u^2], u in volts (valve voltage).
LAMBDA_BODY_ACC = 1.0
LAMBDA_SUSP = 0.1
LAMBDA_TYRE = 0.1
RHO_VOLTAGE = 3e-4
# The paper's J column is 10 x E[...] in SI units (it equals 10 RMS(z1'')^2 to 0.1%).
J_SCALE = 10.0


def rms(x: np.ndarray) -> float:
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else float("nan")


def performance_index(
    body_acc: np.ndarray, susp_defl: np.ndarray, tyre_defl: np.ndarray, valve_voltage: np.ndarray
) -> float:
    """The paper's J in its table's form: 10 E[...] with SI units and u the valve voltage [V]."""
    terms = (
        LAMBDA_BODY_ACC * np.square(body_acc)
        + LAMBDA_SUSP * np.square(susp_defl)
        + LAMBDA_TYRE * np.square(tyre_defl)
        + RHO_VOLTAGE * np.square(valve_voltage)
    )
    return J_SCALE * float(np.mean(terms)) if np.size(terms) else float("nan")


def stop_hits(susp_defl: np.ndarray, travel: float | None) -> tuple[int, int]:
    """``(hits, samples)``: how often the suspension deflection reaches a bump stop at
    +-``travel`` (entries into |z1 - z2| > travel, a record starting at a stop counting as
    one) and on how many samples it is there. (0, 0) without stops (``travel`` None)."""
    if travel is None:
        return 0, 0
    at = np.abs(np.asarray(susp_defl, dtype=float)) > travel
    if not at.size:
        return 0, 0
    return int(at[0]) + int(np.count_nonzero(at[1:] & ~at[:-1])), int(np.count_nonzero(at))


def summarize(series: dict[str, np.ndarray]) -> dict[str, float]:
    """RMS of each signal of the paper's table, and J, under :data:`RESULT_KEYS`."""
    out = {key: rms(series[key]) for key in RMS_KEYS}
    out["J"] = performance_index(
        series["body_acc"], series["susp_defl"], series["tyre_defl"], series["valve_voltage"]
    )
    return out
