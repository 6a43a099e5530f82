"""The lead-lag compensator Gc(s) of Methods C, D (docs/model.md §9.2), discretised at 10 ms.

    Gc(s) = (1 + s a T1)(1 + s b T2) / ((1 + s T1)(1 + s T2)),
    a = 4.5, T1 = 0.01 s, b = 0.5, T2 = 0.04 s

DC gain 1, high-frequency gain a b = 2.25; poles at -1/T1 = -100 and -1/T2 = -25
rad/s, zeros at -22.2 and -50 rad/s. It is inserted after the body sensors;
being linear (and starting from rest) it is applied once to the fuzzy input's
numerator ``alpha z1'' + beta z1' + gamma z1``, which equals filtering each of
z1'', z1', z1.

Discretisation: Tustin (bilinear, no prewarping) by ``scipy.signal.cont2discrete``.
Measured against Gc(jw) on 0-10 Hz (where the 5 Hz excitation and the rig's
modes lie) Tustin is within 1.2 % in gain and 0.1 deg in phase; first-order
hold gives 2.2 % / 1.0 deg, matched pole-zero 2.7 % / 1.6 deg, zero-order hold
about 17 % at 5 Hz (a half-sample lag). Up to 20 Hz Tustin stays within 4.4 % /
1.4 deg. The other methods are options (``discretization``) for comparison.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.signal

from onewheel_mj.controllers.rowwise import RowDot, RowMap, kernels
from onewheel_mj.params import ParameterError

DISCRETIZATIONS = {"tustin": "bilinear", "foh": "foh", "zoh": "zoh"}


@dataclass(frozen=True)
class CompensatorParams:
    """Lead-lag compensator Gc(s) (docs/model.md §9.2, eq. (18)).

    Attributes
    ----------
    lead_ratio : float
        a [-], paper: 4.5 (zero at -1/(a T1)).
    lead_time : float
        T1 [s], paper: 0.01 (pole at -1/T1).
    lag_ratio : float
        b [-], paper: 0.5 (zero at -1/(b T2)).
    lag_time : float
        T2 [s], paper: 0.04 (pole at -1/T2).
    discretization : {"tustin", "foh", "zoh"}
        How Gc(s) becomes a 10 ms difference equation (Tustin: the best match, see module).
    """

    lead_ratio: float = 4.5  # Reference: paper, compensator; docs/model.md eq. (18), a
    lead_time: float = 0.01  # s; Reference: paper, compensator; docs/model.md eq. (18), T1
    lag_ratio: float = 0.5  # Reference: paper, compensator; docs/model.md eq. (18), b
    lag_time: float = 0.04  # s; Reference: paper, compensator; docs/model.md eq. (18), T2
    discretization: str = "tustin"

    def __post_init__(self) -> None:
        for name in ("lead_ratio", "lead_time", "lag_ratio", "lag_time"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ParameterError(
                    f"CompensatorParams.{name} must be a finite number > 0, got {value!r}"
                )
        if self.discretization not in DISCRETIZATIONS:
            raise ParameterError(
                f"unknown compensator discretization {self.discretization!r}; choose one of "
                f"{', '.join(DISCRETIZATIONS)}"
            )

    def transfer_function(self) -> tuple[np.ndarray, np.ndarray]:
        """Numerator and denominator of Gc(s), highest power first."""
        lead_zero = [self.lead_ratio * self.lead_time, 1.0]
        lag_zero = [self.lag_ratio * self.lag_time, 1.0]
        num = np.polymul(lead_zero, lag_zero)
        den = np.polymul([self.lead_time, 1.0], [self.lag_time, 1.0])
        return num, den

    def frequency_response(self, omega: np.ndarray) -> np.ndarray:
        """Gc(j omega) for angular frequencies ``omega`` [rad/s]."""
        num, den = self.transfer_function()
        s = 1j * np.asarray(omega, dtype=float)
        return np.polyval(num, s) / np.polyval(den, s)


class DiscreteFilter:
    """A SISO discrete state-space filter stepped over scalars or a batch.

    ``x[k+1] = A x[k] + B u[k]``, ``y[k] = C x[k] + D u[k]``; the state has shape
    ``(*batch, n)``, created at rest on the first call after :meth:`reset`.
    """

    def __init__(self, a: np.ndarray, b: np.ndarray, c: np.ndarray, d: float) -> None:
        self.a = np.atleast_2d(np.asarray(a, dtype=float))
        self.b = np.asarray(b, dtype=float).reshape(-1)
        self.c = np.asarray(c, dtype=float).reshape(-1)
        self.d = float(np.asarray(d, dtype=float).reshape(()))
        self._output, self._transition = RowDot(self.c), RowMap(self.a)
        self.state: np.ndarray | None = None

    def reset(self) -> None:
        self.state = None

    def __call__(self, u: np.ndarray | float) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        if self.state is None or self.state.shape[:-1] != u.shape:
            self.state = np.zeros((*u.shape, self.b.size))
        if kernels().ENABLED:  # the same operations, compiled; the state updated in place
            y = np.empty(u.shape)
            kernels().filter_step(u.reshape(-1), self.state.reshape(-1, self.b.size), self.a,
                                   self.b, self.c, self.d, y.reshape(-1))
            return y[()]
        x = self.state
        y = self._output(x) + self.d * u  # x @ c, the same bits for a rig and a batch
        self.state = self._transition(x) + u[..., None] * self.b  # x @ a.T
        return y

    def frequency_response(self, omega: np.ndarray, dt: float) -> np.ndarray:
        """H(exp(j omega dt)) for angular frequencies ``omega`` [rad/s]."""
        z = np.exp(1j * np.asarray(omega, dtype=float) * dt)
        n = self.b.size
        out = np.empty(z.shape, dtype=complex)
        for i, zi in enumerate(z.ravel()):
            out.flat[i] = self.c @ np.linalg.solve(zi * np.eye(n) - self.a, self.b) + self.d
        return out


def discretize_compensator(params: CompensatorParams, dt: float) -> DiscreteFilter:
    """Gc(s) as a :class:`DiscreteFilter` at sampling interval ``dt`` [s]."""
    return DiscreteFilter(*(np.array(m) for m in _discrete_matrices(params, dt)))


@functools.lru_cache(maxsize=64)
def _discrete_matrices(params: CompensatorParams, dt: float) -> tuple:
    """A, B, C, D of Gc at ``dt``: computed once per design (scipy's calls cost more than a
    run's worth of filter steps)."""
    num, den = params.transfer_function()
    a, b, c, d = scipy.signal.tf2ss(num, den)
    ad, bd, cd, dd, _ = scipy.signal.cont2discrete(
        (a, b, c, d), dt, method=DISCRETIZATIONS[params.discretization]
    )
    return ad, bd, cd, dd
