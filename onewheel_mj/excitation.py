"""The vibrator's exciting force fe(t) on the table m3 (docs/model.md §7).

An :class:`Excitation` is a force sampled on a fine uniform grid (1 ms by
default) and linearly interpolated in between, so that the MuJoCo rig and the
ODE see exactly the same continuous input. The equivalent road input of the
reduced model is ``w = fe / K`` (support stiffness).

Random inputs are Gaussian noise shaped in the frequency domain: ideal band
limit (flat from 0 to the bandwidth, nothing above; the default) or a
Butterworth magnitude of order n. The amplitude is the *process* RMS of the
road input ``w`` in metres (the expected RMS; a single record scatters around
it), reproducible from a seed with ``numpy.random.default_rng``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from onewheel_mj.errors import is_number
from onewheel_mj.params import ParameterError

SHAPES = ("ideal", "butterworth")
DEFAULT_SAMPLE_DT = 1e-3  # s, excitation grid
# The rig starts at rest; a random force switched on at full strength is a force step
# (fe(0) up to a few hundred newtons) that rings the lightly damped table mode (63 Hz,
# decay time ~2.7 s) through the whole 2 s settling run. A raised-cosine fade-in over the
# first 0.5 s removes it (measured by the comparison study: the MuJoCo-ODE body_acc
# difference of a 4 s record fell from 8 % to 0.75 %).
DEFAULT_FADE_IN = 0.5  # s
RECORD_NYQUIST = 50.0  # Hz, of the 10 ms record


@dataclass(frozen=True)
class Excitation:
    """A force on a uniform time grid, linearly interpolated.

    Attributes
    ----------
    force_samples : ndarray
        fe at ``t = k * sample_dt`` [N], k = 0..n-1. Held at the last value beyond.
    sample_dt : float
        Grid spacing [s].
    support_stiffness : float
        K [N/m], to convert to the road input ``w = fe / K``.
    description : str
        Human-readable summary (kind, bandwidth, amplitude, seed).
    """

    force_samples: np.ndarray
    sample_dt: float
    support_stiffness: float
    description: str = ""

    def force(self, t: float | np.ndarray) -> float | np.ndarray:
        """fe(t) [N], linear interpolation between samples."""
        samples = self.force_samples
        position = np.clip(np.asarray(t, dtype=float) / self.sample_dt, 0.0, len(samples) - 1)
        index = np.minimum(position.astype(np.int64), len(samples) - 2)
        frac = position - index
        value = samples[index] * (1.0 - frac) + samples[index + 1] * frac
        return float(value) if np.ndim(value) == 0 else value

    def road(self, t: float | np.ndarray) -> float | np.ndarray:
        """Equivalent road input w(t) = fe(t) / K [m]."""
        return self.force(t) / self.support_stiffness

    def force_at_midpoints(self, t0: float, step: float, n: int) -> np.ndarray:
        """fe at the midpoints of n consecutive steps from t0: the exact step average of a
        piecewise-linear input when no grid point falls inside a step."""
        return np.asarray(self.force(t0 + (np.arange(n) + 0.5) * step))


def _grid(duration: float, sample_dt: float) -> int:
    if not (math.isfinite(duration) and duration > 0):
        raise ParameterError(f"duration must be a finite number > 0 s, got {duration!r}")
    if not (math.isfinite(sample_dt) and sample_dt > 0):
        raise ParameterError(f"sample_dt must be > 0 s, got {sample_dt!r}")
    return int(math.ceil(duration / sample_dt - 1e-9)) + 1


def band_limited_noise(
    duration: float,
    bandwidth: float,
    road_rms: float,
    seed: int,
    support_stiffness: float,
    shape: str = "ideal",
    order: int = 4,
    sample_dt: float = DEFAULT_SAMPLE_DT,
    nyquist_limit: float | None = None,
) -> Excitation:
    """Gaussian random force, band-limited to ``bandwidth`` [Hz].

    Parameters
    ----------
    duration : float
        Length [s] (settling plus record).
    bandwidth : float
        Band limit [Hz]; must be > 0 and below ``nyquist_limit`` (default: the grid's Nyquist).
    road_rms : float
        Process RMS of the road input w = fe / K [m]. The force RMS is ``K * road_rms``.
    seed : int
        Seed for ``numpy.random.default_rng``; the same seed gives the same samples.
    shape : {"ideal", "butterworth"}
        Spectrum magnitude: flat up to the bandwidth and zero above, or Butterworth of ``order``.
    """
    n = _grid(duration, sample_dt)
    nyquist = 0.5 / sample_dt if nyquist_limit is None else nyquist_limit
    if not (math.isfinite(bandwidth) and 0 < bandwidth < nyquist):
        raise ParameterError(
            f"bandwidth must be > 0 and below the Nyquist frequency {nyquist:g} Hz, "
            f"got {bandwidth!r}"
        )
    if not (math.isfinite(road_rms) and road_rms >= 0):
        raise ParameterError(f"road_rms must be a finite number >= 0 m, got {road_rms!r}")
    if shape not in SHAPES:
        raise ParameterError(
            f"unknown excitation shape {shape!r}; choose one of {', '.join(SHAPES)}"
        )
    if not (isinstance(seed, int | np.integer) and seed >= 0):
        raise ParameterError(f"seed must be an integer >= 0, got {seed!r}")
    rng = np.random.default_rng(int(seed))
    white = rng.standard_normal(n)
    freqs = np.fft.rfftfreq(n, d=sample_dt)
    if shape == "ideal":
        gain = (freqs <= bandwidth).astype(float)
    else:
        if not (isinstance(order, int) and order >= 1):
            raise ParameterError(f"Butterworth order must be an integer >= 1, got {order!r}")
        gain = 1.0 / np.sqrt(1.0 + (freqs / bandwidth) ** (2 * order))
    gain[0] = 0.0  # zero-mean force
    shaped = np.fft.irfft(np.fft.rfft(white) * gain, n=n)
    # Expected variance of the shaped unit-variance white noise: sum of |gain|^2 over the
    # full (two-sided) spectrum divided by n. Scaling by it fixes the *process* RMS.
    weights = np.full(len(freqs), 2.0)
    weights[0] = 1.0
    if n % 2 == 0:
        weights[-1] = 1.0
    expected_var = float(np.sum(weights * gain**2) / n)
    if expected_var <= 0.0:
        raise ParameterError(
            f"bandwidth {bandwidth:g} Hz: a {duration:g} s record has no frequency bin inside "
            f"the band (resolution {1.0 / (n * sample_dt):.3g} Hz): make it longer"
        )
    force = shaped / math.sqrt(expected_var) * road_rms * support_stiffness
    return Excitation(
        force,
        sample_dt,
        support_stiffness,
        f"random {shape} {bandwidth:g} Hz, road RMS {road_rms * 1e3:.4g} mm, seed {seed}",
    )


def fade_in(excitation: Excitation, seconds: float = DEFAULT_FADE_IN) -> Excitation:
    """The excitation multiplied by a raised-cosine ramp from 0 to 1 over ``seconds``."""
    if not (math.isfinite(seconds) and seconds >= 0):
        raise ParameterError(f"fade-in must be a finite number of seconds >= 0, got {seconds!r}")
    t = np.arange(len(excitation.force_samples)) * excitation.sample_dt
    ramp = 0.5 * (1.0 - np.cos(np.pi * np.clip(t / seconds, 0.0, 1.0))) if seconds > 0 else 1.0
    return Excitation(excitation.force_samples * ramp, excitation.sample_dt,
                      excitation.support_stiffness,
                      f"{excitation.description}, faded in over {seconds:g} s")


def fade_for(settle: float) -> float:
    """The fade-in for a record that starts after ``settle`` seconds: 0.5 s, or the whole
    settling time if shorter, so that the recorded part never holds a faded force."""
    return min(DEFAULT_FADE_IN, max(float(settle), 0.0))


def random_road(
    duration: float, bandwidth: float, road_rms: float, seed: int, support_stiffness: float,
    shape: str = "ideal", order: int = 4, fade: float = DEFAULT_FADE_IN,
) -> Excitation:
    """The experiments' random excitation: :func:`band_limited_noise` on the 1 ms grid,
    bandwidth below the 10 ms record's Nyquist frequency, faded in over ``fade`` seconds.

    The one place the runner, the dm-control tasks and the studies build it, so that they
    see the same force for the same seed.
    """
    noise = band_limited_noise(duration, bandwidth, road_rms, seed, support_stiffness,
                               shape=shape, order=order, sample_dt=DEFAULT_SAMPLE_DT,
                               nyquist_limit=RECORD_NYQUIST)
    return fade_in(noise, fade)


def step_force(
    duration: float, amplitude: float, t_step: float, support_stiffness: float,
    sample_dt: float = DEFAULT_SAMPLE_DT,
) -> Excitation:
    """A force step of ``amplitude`` [N] at ``t_step`` (rises over one grid interval)."""
    n = _grid(duration, sample_dt)
    t = np.arange(n) * sample_dt
    force = np.where(t >= t_step, float(amplitude), 0.0)
    return Excitation(force, sample_dt, support_stiffness, f"force step {amplitude:g} N")


def sine_force(
    duration: float, amplitude: float, frequency: float, support_stiffness: float,
    sample_dt: float = DEFAULT_SAMPLE_DT,
) -> Excitation:
    """A sinusoidal force ``amplitude sin(2 pi f t)`` [N]."""
    if not (math.isfinite(frequency) and frequency > 0):
        raise ParameterError(f"sine frequency must be > 0 Hz, got {frequency!r}")
    n = _grid(duration, sample_dt)
    t = np.arange(n) * sample_dt
    force = amplitude * np.sin(2 * math.pi * frequency * t)
    return Excitation(force, sample_dt, support_stiffness, f"sine {amplitude:g} N {frequency:g} Hz")


def road_bump(
    duration: float, height: float, length: float, t_start: float, support_stiffness: float,
    sample_dt: float = DEFAULT_SAMPLE_DT,
) -> Excitation:
    """A single raised-cosine road bump of ``height`` [m] lasting ``length`` [s]."""
    if not (math.isfinite(length) and length > 0):
        raise ParameterError(f"bump length must be > 0 s, got {length!r}")
    n = _grid(duration, sample_dt)
    t = np.arange(n) * sample_dt
    phase = np.clip((t - t_start) / length, 0.0, 1.0)
    road = 0.5 * height * (1 - np.cos(2 * math.pi * phase))
    return Excitation(road * support_stiffness, sample_dt, support_stiffness,
                      f"bump {height * 1e3:g} mm over {length:g} s")


def chirp_road(
    duration: float, road_amplitude: float, f_start: float, f_end: float,
    support_stiffness: float, sample_dt: float = DEFAULT_SAMPLE_DT,
) -> Excitation:
    """A linear sine sweep of the road input from ``f_start`` to ``f_end`` [Hz]."""
    for name, value in (("f_start", f_start), ("f_end", f_end)):
        # Below the 10 ms record's Nyquist frequency: a faster road is not what is observed.
        if not (is_number(value) and 0 < value < RECORD_NYQUIST):
            raise ParameterError(f"chirp {name} must be > 0 Hz and below the record's Nyquist "
                                 f"frequency {RECORD_NYQUIST:g} Hz, got {value!r}")
    if not is_number(road_amplitude):
        raise ParameterError(f"chirp amplitude must be a finite number [m], got "
                             f"{road_amplitude!r}")
    n = _grid(duration, sample_dt)
    t = np.arange(n) * sample_dt
    phase = 2 * math.pi * (f_start * t + 0.5 * (f_end - f_start) / duration * t**2)
    road = road_amplitude * np.sin(phase)
    return Excitation(road * support_stiffness, sample_dt, support_stiffness,
                      f"chirp {f_start:g}-{f_end:g} Hz, road {road_amplitude * 1e3:g} mm")


def zero_force(duration: float, support_stiffness: float,
               sample_dt: float = DEFAULT_SAMPLE_DT) -> Excitation:
    """No excitation (for open-loop actuator tests)."""
    n = _grid(duration, sample_dt)
    return Excitation(np.zeros(n), sample_dt, support_stiffness, "none")
