"""Compiled (numba) per-sample arithmetic of the fuzzy reasoner, the compensator and the observer.

The controllers are stepped every 10 ms with a handful of numbers per rig; in numpy each
step is some forty small-array calls, and those calls, not the arithmetic, are the cost of a
run. Each kernel here performs, rig by rig, exactly the floating-point operations of the
numpy code it stands in for, in the same order, so it gives the same bits:

* every product and sum is one IEEE double operation, as a numpy ufunc's element is;
  numba compiles without ``fastmath``, so LLVM neither fuses a multiply and an add into
  an FMA nor reassociates sums;
* the row-wise products of :mod:`.rowwise` (``np.add.accumulate`` along the last axis)
  are the sequential sums ``((t0 + t1) + t2) + ...`` written out;
* :func:`interp` is ``np.interp``'s algorithm for finite ``s`` (numpy's
  ``arr_interp``: the same slope ``(fp[j+1] - fp[j]) / (xp[j+1] - xp[j])``, the same
  ``slope (x - xp[j]) + fp[j]`` and the same rules at and beyond the breakpoints).

The numpy code stays the reference (docs/model.md's equations are cited there); the
kernels are used when :data:`ENABLED` (tests/test_kernels.py steps both on the inputs of
real runs and requires equality bit for bit). Compiled on first use and cached on disk
where the rig's callbacks are (onewheel_mj/callbacks/compiled.py), never inside the
package.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from onewheel_mj.callbacks.compiled import cache_in_user_dir

# Set to False to step the controllers with the numpy reference code (tests compare both).
ENABLED = True

cache_in_user_dir(__file__)
_JIT = {"cache": True, "error_model": "numpy", "nogil": True}


@njit(**_JIT)
def interp(x: float, xp: np.ndarray, fp: np.ndarray, size: int) -> float:
    """``np.interp(x, xp[:size], fp[:size])`` for one value, by numpy's own algorithm."""
    if size == 1:  # numpy's one-breakpoint case (no NaN test there)
        return fp[0]
    if math.isnan(x):
        return x
    if x > xp[size - 1]:
        return fp[size - 1]
    if x < xp[0]:
        return fp[0]
    j = 0  # the last breakpoint <= x (numpy's search, for strictly increasing xp)
    while j + 1 < size and x >= xp[j + 1]:
        j += 1
    if j == size - 1 or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    value = slope * (x - xp[j]) + fp[j]
    if math.isnan(value):  # numpy then tries the other end of the interval
        value = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(value) and fp[j] == fp[j + 1]:
            value = fp[j]
    return value


@njit(**_JIT)
def fuzzy_output(s, breakpoints, grades, sizes, coefficients, out):
    """:meth:`.fuzzy.FuzzyReasoner.output` for each element of ``s`` (1-d) into ``out``.

    ``breakpoints``, ``grades`` (rules, widest) hold each rule's table in its first
    ``sizes[r]`` entries; ``coefficients`` (rules, 3) its constant, slope and abs_slope, a
    zero one left out of the sum as the numpy code leaves it out.
    """
    for i in range(s.size):
        x = s[i]
        magnitude = abs(x)
        weighted = 0.0
        total = 0.0
        for r in range(sizes.size):
            grade = interp(x, breakpoints[r], grades[r], sizes[r])
            total = total + grade
            constant, slope, abs_slope = coefficients[r, 0], coefficients[r, 1], coefficients[r, 2]
            have = constant != 0.0
            value = constant
            if slope != 0.0:
                value = value + slope * x if have else slope * x
                have = True
            if abs_slope != 0.0:
                value = value + abs_slope * magnitude if have else abs_slope * magnitude
                have = True
            if have:
                weighted = weighted + grade * value
        out[i] = weighted / total


@njit(**_JIT)
def filter_step(u, state, a, b, c, d, out):
    """:meth:`.compensator.DiscreteFilter.__call__` for each row: ``out = x c + d u`` and the
    state ``x <- x a^T + u b`` in place (``state`` (n, k), ``u`` and ``out`` (n,))."""
    k = b.size
    new = np.empty(k)
    for i in range(u.size):
        x, ui = state[i], u[i]  # (out may be u)
        y = x[0] * c[0]
        for j in range(1, k):
            y = y + x[j] * c[j]
        out[i] = y + d * ui
        for o in range(k):
            acc = x[0] * a[o, 0]
            for j in range(1, k):
                acc = acc + x[j] * a[o, j]
            new[o] = acc + ui * b[o]
        for o in range(k):
            x[o] = new[o]


@njit(**_JIT)
def observer_step(body_vel, body_disp, wheel_vel, wheel_disp, body_acc, wheel_acc, current,
                  previous, state, history, pending, shift, update, gain, out):
    """One :meth:`.observer.DisturbanceObserver.update` after the first, rows in place.

    The sensor signals (n,) now are written into ``current`` (n, 8) as [y, y'] =
    [z1', z1, z2', z2, z1'', z1', z2'', z2'] (``DisturbanceObserver.samples``); ``previous``
    (n, 8) is [y, y'] at the last sample;
    ``state`` (n, m); ``history`` (n, d + 2) the applied voltages, newest first, shifted by
    ``pending`` (n,) first if ``shift``; ``update`` (m, m + 16 + 2) is [phi | g_samples |
    g_early | g_late]; ``out`` (n,) receives what = y T + w*hat.
    """
    for i in range(current.shape[0]):
        y, dy = current[i, :4], current[i, 4:]
        y[0], y[1], y[2], y[3] = body_vel[i], body_disp[i], wheel_vel[i], wheel_disp[i]
        dy[0], dy[1], dy[2], dy[3] = body_acc[i], body_vel[i], wheel_acc[i], wheel_vel[i]
        if shift:
            for j in range(history.shape[1] - 1, 0, -1):
                history[i, j] = history[i, j - 1]
            history[i, 0] = pending[i]
    m = state.shape[1]
    d = history.shape[1] - 2
    width = previous.shape[1]
    phi, g_samples = update[:, :m], update[:, m:m + 2 * width]
    g_early, g_late = update[:, m + 2 * width], update[:, m + 2 * width + 1]
    new = np.empty(m)
    for i in range(state.shape[0]):
        x, before, now = state[i], previous[i], current[i]
        for o in range(m):
            transition = x[0] * phi[o, 0]  # state @ phi.T
            for j in range(1, m):
                transition = transition + x[j] * phi[o, j]
            inputs = before[0] * g_samples[o, 0]  # [previous, current] @ g_samples.T
            for j in range(1, width):
                inputs = inputs + before[j] * g_samples[o, j]
            for j in range(width):
                inputs = inputs + now[j] * g_samples[o, width + j]
            new[o] = (((transition + inputs) + history[i, d + 1] * g_early[o])
                      + history[i, d] * g_late[o])
        for o in range(m):
            x[o] = new[o]
    observer_estimate(current, state, gain, out)


@njit(**_JIT)
def observer_estimate(current, state, gain, out):
    """what = y T + w*hat per row (``y`` the first four columns of ``current``)."""
    for i in range(state.shape[0]):
        y = current[i, 0] * gain[0]
        for j in range(1, gain.size):
            y = y + current[i, j] * gain[j]
        out[i] = y + state[i, 0]


@njit(**_JIT)
def fuzzy_law(body_acc, body_vel, body_disp, filtered, state, weights, a, b, c, d, breakpoints,
              grades, sizes, coefficients, s_out, voltage_out):
    """:meth:`.methods.FuzzyController.step` before the observer: ``s_out`` the normalised
    fuzzy input s, ``voltage_out`` u_f(s).

    ``weights`` = (alpha, beta, gamma, s_max); with ``filtered`` the numerator
    ``(alpha z1'' + beta z1') + gamma z1`` goes through the compensator (:func:`filter_step`
    on ``state``, ``a``, ``b``, ``c``, ``d``) before the division by s_max.
    """
    alpha, beta, gamma, s_max = weights[0], weights[1], weights[2], weights[3]
    for i in range(body_acc.size):
        s_out[i] = alpha * body_acc[i] + beta * body_vel[i] + gamma * body_disp[i]
    if filtered:
        filter_step(s_out, state, a, b, c, d, s_out)
    for i in range(s_out.size):
        s_out[i] = s_out[i] / s_max
    fuzzy_output(s_out, breakpoints, grades, sizes, coefficients, voltage_out)


@njit(**_JIT)
def observer_controller_step(body_acc, body_vel, body_disp, wheel_vel, wheel_disp, wheel_acc,
                             filtered, filter_state, weights, a, b, c, breakpoints, grades,
                             sizes, coefficients, current, previous, state, history, pending,
                             shift, update, gain, s_out, road_out, voltage_out, provisional):
    """Method D's whole :meth:`.methods.FuzzyController.step` after the first sample, in one
    call: :func:`fuzzy_law`, :func:`observer_step`, then per row ``v = u_f + (g what) / 77``
    and its saturation for :meth:`.observer.DisturbanceObserver.provisional` (NaN kept, as
    ``np.minimum(np.maximum(v, -limit), limit)`` keeps it), the same operations in the same
    order as the wrappers perform them.

    ``weights`` = (alpha, beta, gamma, s_max, d, g, force_per_volt, limit): the fuzzy
    weights, the compensator's D, the signed observer feedback gain g [N/m], the volts to
    newtons of the valve and its voltage limit; the rest as for the two kernels.
    """
    fuzzy_law(body_acc, body_vel, body_disp, filtered, filter_state, weights[:4], a, b, c,
              weights[4], breakpoints, grades, sizes, coefficients, s_out, voltage_out)
    observer_step(body_vel, body_disp, wheel_vel, wheel_disp, body_acc, wheel_acc, current,
                  previous, state, history, pending, shift, update, gain, road_out)
    feedback, force_per_volt, limit = weights[5], weights[6], weights[7]
    for i in range(voltage_out.size):
        v = voltage_out[i] + (feedback * road_out[i]) / force_per_volt
        voltage_out[i] = v
        clipped = v
        if clipped < -limit:
            clipped = -limit
        if clipped > limit:
            clipped = limit
        provisional[i] = clipped


@njit(**_JIT)
def observer_controller_rows_step(sensors, filter_state, weights, a, b, c, breakpoints, grades,
                                  sizes, coefficients, update, gain, current, previous, state,
                                  history, pending, out):
    """:func:`observer_controller_step` with a compensator, after a voltage was applied
    (``shift``), for the sensors as the engine reads them: one (7, n) array whose rows are
    SensorReading's fields in order (body_acc, wheel_acc, body_vel, wheel_vel, body_disp,
    wheel_disp, table_disp); its four outputs the rows of ``out`` (4, n): s, what, v, the
    saturated v. Few arguments: each one costs the call as much as a row of arithmetic."""
    observer_controller_step(sensors[0], sensors[2], sensors[4], sensors[3], sensors[5],
                             sensors[1], True, filter_state, weights, a, b, c, breakpoints,
                             grades, sizes, coefficients, current, previous, state, history,
                             pending, True, update, gain, out[0], out[1], out[2], out[3])
