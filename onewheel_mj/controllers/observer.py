"""Minimum-order disturbance observer of the road input w (docs/model.md §9.3), exactly discretised.

Built on the reduced linear model (m3 neglected, f(d) ~ k1 d) with state
y = [z1', z1, z2', z2] and w treated as constant:

    y' = A11 y + A12 w + b1 u

With the observer gain row vector T (``observer_gain``; distinct from the
compensator's T1, T2) and w* = w - T y,

    w*hat' = Ahat w*hat + Jhat y + bhat u,   what = T y + w*hat
    Ahat = -T A12 = -T3 k2 / m2,  Jhat = -T (A11 + A12 T),  bhat = -T b1

stable iff T3 > 0. The default T = [0, 0, T3, 0] puts the pole at -100 rad/s.

Exact discretisation
--------------------
The observer is a linear time-invariant ODE driven by y(t) and u(t). Its
10 ms update is computed from the matrix exponential of an augmented system
(observer, actuator model, a polynomial generator for y, and the held
voltage) and is exact, to rounding, under these assumptions about the inputs
between two samples:

* ``observer_interpolation="hermite"`` (default): y(t) is the cubic Hermite
  interpolant of the sampled y and of its sampled derivative
  y' = [z1'', z1', z2'', z2'] (sensors S1-S4 measure all of it), so the
  interpolation error is O(dt^4); ``"linear"`` uses the straight line between
  samples (O(dt^2)), ``"zoh"`` holds the previous sample (O(dt), a half-sample
  lag; the "plain zero-order hold" that docs/model.md §9.3 warns about).
* ``observer_force="estimated"`` (default): u(t) is the controller's own model
  of the actuator, u = 77 p with p'' + 2 zeta wn p' + wn^2 p = wn^2 v(t - 0.035),
  fed with the voltages actually applied (``applied()``). v is a zero-order
  hold, so v(t - 0.035) is piecewise constant with one switch 5 ms into each
  interval; the update is the product of two exponentials, one per piece.
  ``"commanded"`` takes u = 77 v held over the interval (no dead time, no
  filter): the force the valve was asked for, not the one it gives.

Measured on the MuJoCo rig, Method D, seeds 0-4, RMS(what - w) / RMS(w):
0.27 with the estimated force against 0.96 with the commanded force at 5 Hz
(observer_sign +1), 0.11 against 0.18 at 2.5 Hz (observer_sign -1); the default
is therefore "estimated". Most of the remaining 5 Hz error is the observer's own
bandwidth, not the discretisation: with w modelled as constant the error obeys
e' = -100 e + w', i.e. e = s / (s + 100) w, about 0.18 for a flat 0-5 Hz w (the
rig with a linear spring gives 0.17-0.19); the piecewise spring, which the
linear model ignores, adds the rest. On the linear reduced plant the Hermite
update reproduces the continuous observer to about 0.1 % of RMS(w), the
linear one to about 1 %, the zero-order hold only to about 17 %.

The same exact map (:func:`delayed_hold_map`) discretises the actuator model
for the LQR baseline.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from onewheel_mj.backends.base import SensorReading
from onewheel_mj.controllers.rowwise import RowDot, RowMap, kernels
from onewheel_mj.params import ActuatorParams, ParameterError, RigParams
from onewheel_mj.spec import CONTROL_DT

OBSERVER_FORCES = ("estimated", "commanded")
INTERPOLATIONS = ("hermite", "linear", "zoh")
_POLY_TERMS = 4  # cubic: value and three derivatives at the interval's start


@dataclass(frozen=True)
class ObserverParams:
    """The disturbance observer's design (docs/model.md §9.3, eq. (19)-(20)).

    Attributes
    ----------
    observer_gain : tuple of 4 float or None
        T = [T1, T2, T3, T4] acting on y = [z1', z1, z2', z2], units [s, -, s, -] so that
        T y is in metres. None: ``[0, 0, observer_pole m2 / k2, 0]``.
        T3 must be > 0 (the observer's pole is -T3 k2 / m2).
    observer_pole : float
        Rate of the default gain's pole [rad/s] (pole at -observer_pole), docs/model.md §9.3.
    observer_force : {"estimated", "commanded"}
        Which actuator force drives the observer (see the module docstring).
    observer_interpolation : {"hermite", "linear", "zoh"}
        What y(t) is assumed to do between samples (see the module docstring).
    """

    observer_gain: tuple[float, float, float, float] | None = None
    observer_pole: float = 100.0  # rad/s; Reference: docs/model.md §9.3 (our choice)
    observer_force: str = "estimated"
    observer_interpolation: str = "hermite"

    def __post_init__(self) -> None:
        if self.observer_gain is not None:
            gain = tuple(float(g) for g in self.observer_gain)
            if len(gain) != 4 or not all(math.isfinite(g) for g in gain):
                raise ParameterError(
                    f"ObserverParams.observer_gain must be 4 finite numbers, got "
                    f"{self.observer_gain!r}"
                )
            if gain[2] <= 0:
                raise ParameterError(
                    f"ObserverParams.observer_gain T3 = {gain[2]!r} makes the observer unstable "
                    f"(its pole is -T3 k2/m2); T3 must be > 0"
                )
            object.__setattr__(self, "observer_gain", gain)
        if not (
            isinstance(self.observer_pole, int | float)
            and math.isfinite(self.observer_pole)
            and self.observer_pole > 0
        ):
            raise ParameterError(
                f"ObserverParams.observer_pole must be a finite rate > 0 rad/s, got "
                f"{self.observer_pole!r}"
            )
        if self.observer_force not in OBSERVER_FORCES:
            raise ParameterError(
                f"unknown observer_force {self.observer_force!r}; choose one of "
                f"{', '.join(OBSERVER_FORCES)}"
            )
        if self.observer_interpolation not in INTERPOLATIONS:
            raise ParameterError(
                f"unknown observer_interpolation {self.observer_interpolation!r}; choose one of "
                f"{', '.join(INTERPOLATIONS)}"
            )

    def gain(self, rig: RigParams) -> np.ndarray:
        """The gain row vector T for ``rig`` (the default one places the pole at -observer_pole)."""
        if self.observer_gain is not None:
            return np.array(self.observer_gain)
        return np.array([0.0, 0.0, self.observer_pole * rig.wheel_mass / rig.reduced_tyre_stiffness,
                         0.0])


def reduced_linear_model(rig: RigParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A11 (4x4), A12 (4,) and b1 (4,) of the reduced model, y = [z1', z1, z2', z2], u in N."""
    m1, m2 = rig.body_mass, rig.wheel_mass
    c, k1, k2 = rig.susp_damping, rig.susp_stiffness, rig.reduced_tyre_stiffness
    a11 = np.array([
        [-c / m1, -k1 / m1, c / m1, k1 / m1],
        [1.0, 0.0, 0.0, 0.0],
        [c / m2, k1 / m2, -c / m2, -(k1 + k2) / m2],
        [0.0, 0.0, 1.0, 0.0],
    ])
    a12 = np.array([0.0, 0.0, k2 / m2, 0.0])
    b1 = np.array([1.0 / m1, 0.0, -1.0 / m2, 0.0])
    return a11, a12, b1


def observer_matrices(rig: RigParams, gain: np.ndarray) -> tuple[float, np.ndarray, float]:
    """Ahat (scalar), Jhat (4,), bhat (scalar, per newton) for the gain row vector ``gain``."""
    a11, a12, b1 = reduced_linear_model(rig)
    t = np.asarray(gain, dtype=float)
    a_hat = -float(t @ a12)
    j_hat = -(t @ (a11 + np.outer(a12, t)))
    b_hat = -float(t @ b1)
    return a_hat, j_hat, b_hat


def split_delay(delay: float, dt: float) -> tuple[int, float]:
    """``delay = whole * dt + rest`` with ``0 <= rest < dt`` (rest snapped to 0 within 1e-9 s)."""
    whole = int(math.floor(delay / dt + 1e-9))
    rest = delay - whole * dt
    return whole, (0.0 if abs(rest) < 1e-9 else rest)


def delayed_hold_map(
    a: np.ndarray,
    b_voltage: np.ndarray,
    dt: float,
    split: float,
    b_input: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact one-interval map of ``x' = a x + b_input q(t) + b_voltage v(t)``.

    Over one interval [0, dt], v(t) = v_early on [0, split) and v_late on [split, dt)
    (a zero-order-hold voltage delayed by a fraction of the interval) and q(t) is a
    cubic polynomial given by its value and first three derivatives at t = 0.

    Returns
    -------
    phi, g_poly, g_early, g_late
        ``x(dt) = phi x(0) + g_poly [q, q', q'', q'''](0) + g_early v_early + g_late v_late``
        (``g_poly`` has ``4 m`` columns for ``m`` inputs q, the derivatives stacked in order).
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    n = a.shape[0]
    if b_input is None:
        b_input = np.zeros((n, 0))
    b_input = np.asarray(b_input, dtype=float).reshape(n, -1)
    m = b_input.shape[1]
    size = n + _POLY_TERMS * m + 1
    big = np.zeros((size, size))
    big[:n, :n] = a
    big[:n, n:n + m] = b_input
    for j in range(_POLY_TERMS - 1):  # q^(j)' = q^(j+1): a chain of integrators
        rows = slice(n + j * m, n + (j + 1) * m)
        big[rows, n + (j + 1) * m:n + (j + 2) * m] = np.eye(m)
    big[:n, -1] = np.asarray(b_voltage, dtype=float).reshape(n)  # the held voltage: v' = 0
    early = scipy.linalg.expm(big * split)
    late = scipy.linalg.expm(big * (dt - split))
    drop_voltage = np.eye(size)
    drop_voltage[-1, -1] = 0.0  # at t = split the voltage state is replaced by v_late
    full = late @ drop_voltage @ early
    return full[:n, :n], full[:n, n:-1], full[:n, -1], late[:n, -1]


def interpolation_matrix(kind: str, dt: float) -> np.ndarray:
    """(4 x 4): [q, q', q'', q'''](0) from [y0, y0', y1, y1'] for one signal over ``dt``."""
    h = dt
    if kind == "hermite":
        return np.array([
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [-6.0 / h**2, -4.0 / h, 6.0 / h**2, -2.0 / h],
            [12.0 / h**3, 6.0 / h**2, -12.0 / h**3, 6.0 / h**2],
        ])
    if kind == "linear":
        return np.array([
            [1.0, 0.0, 0.0, 0.0],
            [-1.0 / h, 0.0, 1.0 / h, 0.0],
            [0.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0],
        ])
    if kind == "zoh":
        out = np.zeros((4, 4))
        out[0, 0] = 1.0
        return out
    raise ParameterError(
        f"unknown interpolation {kind!r}; choose one of {', '.join(INTERPOLATIONS)}"
    )


def actuator_model(actuator: ActuatorParams) -> tuple[np.ndarray, np.ndarray]:
    """State matrix and voltage input of p'' + 2 zeta wn p' + wn^2 p = wn^2 v, state [p, p']."""
    wn, zeta = actuator.natural_freq, actuator.damping_ratio
    return np.array([[0.0, 1.0], [-wn**2, -2.0 * zeta * wn]]), np.array([0.0, wn**2])


_FLOAT = np.dtype(float)


def _as_array(value: float | np.ndarray) -> np.ndarray:
    return np.asarray(value, dtype=float)


def output_like(value: np.ndarray) -> float | np.ndarray:
    """A 0-d result as a float, a batch as an array."""
    return float(value) if np.ndim(value) == 0 else value


@functools.lru_cache(maxsize=64)
def _discretised(rig: RigParams, params: ObserverParams, dt: float) -> tuple:
    """The observer's gain T, continuous pole Ahat, whole samples of dead time and exact
    update (phi, g_samples, g_early, g_late): the same for every observer of one design, so
    computed once (the matrix exponentials, not the run, are what building one costs)."""
    gain = params.gain(rig)
    a_hat, j_hat, b_hat = observer_matrices(rig, gain)
    force_per_volt = rig.actuator.force_per_volt
    if params.observer_force == "estimated":
        act_a, act_b = actuator_model(rig.actuator)
        a = np.zeros((3, 3))
        a[0, 0], a[0, 1] = a_hat, b_hat * force_per_volt
        a[1:, 1:] = act_a
        b_voltage = np.concatenate([[0.0], act_b])
        delay_samples, split = split_delay(rig.actuator.dead_time, dt)
    else:
        a = np.array([[a_hat]])
        b_voltage = np.array([b_hat * force_per_volt])
        delay_samples, split = 0, 0.0
    b_input = np.zeros((a.shape[0], 4))
    b_input[0] = j_hat
    phi, g_poly, g_early, g_late = delayed_hold_map(a, b_voltage, dt, split, b_input)
    interp = np.kron(interpolation_matrix(params.observer_interpolation, dt), np.eye(4))
    return gain, a_hat, delay_samples, phi, g_poly @ interp, g_early, g_late


class DisturbanceObserver:
    """The minimum-order observer of w, stepped every ``dt`` over one rig or a batch.

    Call :meth:`update` with each reading (returns what [m]) and :meth:`applied` with
    the voltage applied over the following interval; if :meth:`applied` is not called,
    the voltage given to :meth:`provisional` is used.

    Parameters
    ----------
    rig : RigParams
        The rig (reduced model and actuator).
    params : ObserverParams
        Gain, force source, interpolation.
    dt : float
        Sampling interval [s].
    """

    def __init__(
        self, rig: RigParams, params: ObserverParams | None = None, dt: float = CONTROL_DT
    ) -> None:
        self.rig, self.params, self.dt = rig, params or ObserverParams(), dt
        # x[k] = phi x[k-1] + g_samples [y[k-1], y'[k-1], y[k], y'[k]] + g_early v_e + g_late v_l
        gain, a_hat, self.delay_samples, *update = _discretised(rig, self.params, dt)
        self.gain = gain.copy()  # (copies: the cached arrays are shared by every observer)
        self.phi, self.g_samples, self.g_early, self.g_late = (m.copy() for m in update)
        self.pole = a_hat  # continuous pole [rad/s]
        # the products of update(), row by row: the same bits for one rig and a batch
        self._transition, self._inputs = RowMap(self.phi), RowMap(self.g_samples)
        self._gain = RowDot(self.gain)
        # the update's constants side by side for the compiled kernel: [phi | g_samples |
        # g_early | g_late]
        self._update_matrix = np.ascontiguousarray(np.column_stack(
            [self.phi, self.g_samples, self.g_early, self.g_late]))
        self.reset()

    @property
    def discrete_pole(self) -> float:
        """The observer's pole in z (the w*hat entry of the transition matrix)."""
        return float(self.phi[0, 0])

    def reset(self) -> None:
        self.state: np.ndarray | None = None  # (*batch, n): [w*hat] or [w*hat, p, p']
        self._previous: np.ndarray | None = None  # (*batch, 8): [y, y'] at the last sample
        self._history: np.ndarray | None = None  # (*batch, d + 2): applied voltages, newest first
        self._pending: np.ndarray | None = None
        self.estimate: float | np.ndarray = float("nan")

    @staticmethod
    def samples(reading: SensorReading) -> np.ndarray:
        """[y, y'] = [z1', z1, z2', z2, z1'', z1', z2'', z2'] from S1-S6, shape (*batch, 8)."""
        y = [reading.body_vel, reading.body_disp, reading.wheel_vel, reading.wheel_disp]
        dy = [reading.body_acc, reading.body_vel, reading.wheel_acc, reading.wheel_vel]
        return np.stack([_as_array(v) for v in (*y, *dy)], axis=-1)

    def update(self, reading: SensorReading) -> float | np.ndarray:
        """Advance to the reading's instant and return what [m] (float, or array for a batch)."""
        if (kernels().ENABLED and self.state is not None
                and self.state.shape[:-1] == np.shape(reading.body_vel)):
            return self._update_compiled(reading)
        current = self.samples(reading)
        batch = current.shape[:-1]
        if self.state is None or self.state.shape[:-1] != batch:
            self.state = np.zeros((*batch, self.phi.shape[0]))
            self._history = np.zeros((*batch, self.delay_samples + 2))
        else:
            if self._pending is not None:
                self._history = np.concatenate(
                    [self._pending[..., None], self._history[..., :-1]], axis=-1
                )
            d = self.delay_samples
            self.state = (
                self._transition(self.state)  # state @ phi.T
                + self._inputs(self._previous, current)  # [previous, current] @ g_samples.T
                + self._history[..., d + 1, None] * self.g_early
                + self._history[..., d, None] * self.g_late
            )
        self._previous = current
        self._pending = None
        estimate = self._gain(current[..., :4]) + self.state[..., 0]  # y @ T
        self.estimate = output_like(estimate)
        return self.estimate

    def _update_compiled(self, reading: SensorReading) -> float | np.ndarray:
        """:meth:`update` after the first sample, by the compiled kernel (the same operations;
        state and history updated in place)."""
        batch = self.state.shape[:-1]
        signals = [np.asarray(v, dtype=float).reshape(-1) for v in (
            reading.body_vel, reading.body_disp, reading.wheel_vel, reading.wheel_disp,
            reading.body_acc, reading.wheel_acc)]
        current = np.empty((*batch, 8))
        estimate = np.empty(batch)
        shift = self._pending is not None
        kernels().observer_step(
            *signals, current.reshape(-1, 8), self._previous.reshape(-1, 8),
            self.state.reshape(-1, self.phi.shape[0]),
            self._history.reshape(-1, self.delay_samples + 2),
            self._pending.reshape(-1) if shift else estimate.reshape(-1), shift,
            self._update_matrix, self.gain, estimate.reshape(-1))
        self._previous = current
        self._pending = None
        self.estimate = output_like(estimate)
        return self.estimate

    def provisional(self, voltage: float | np.ndarray) -> None:
        """The voltage to assume for the next interval unless :meth:`applied` says otherwise."""
        if not (type(voltage) is np.ndarray and voltage.dtype == _FLOAT):  # (the engine's is)
            voltage = _as_array(voltage)
        batch = self.state.shape[:-1]
        self._pending = (voltage.copy() if voltage.shape == batch
                         else np.broadcast_to(voltage, batch).copy())

    def applied(self, voltage: float | np.ndarray) -> None:
        """The (saturated) valve voltage [V] applied over the interval after the last update."""
        self.provisional(voltage)
