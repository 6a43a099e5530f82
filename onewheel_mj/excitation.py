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


def _filtered(white: np.ndarray, gain: np.ndarray) -> np.ndarray:
    """``irfft(rfft(white) * gain)`` of the record's length, by ``scipy.fft``: the same
    pocketfft transforms as ``numpy.fft`` (the same bits, checked by the regression tests),
    about twice as fast for the prime lengths the runs use (12011 samples for the default
    12.01 s), because scipy keeps the transform's plan between calls."""
    import scipy.fft  # loaded with scipy.signal anyway: no start-up cost

    return scipy.fft.irfft(scipy.fft.rfft(white) * gain, n=len(white))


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
    shaped = _filtered(white, gain)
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
    t_start: float = 0.0, sweep_time: float | None = None,
) -> Excitation:
    """A linear sine sweep of the road input from ``f_start`` to ``f_end`` [Hz].

    The sweep starts at ``t_start`` (road zero before) and lasts ``sweep_time`` (default:
    the rest of ``duration``); the frequency keeps rising at the same rate beyond it.
    """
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
    span = duration - t_start if sweep_time is None else sweep_time
    tau = np.maximum(t - t_start, 0.0)
    phase = 2 * math.pi * (f_start * tau + 0.5 * (f_end - f_start) / span * tau**2)
    road = road_amplitude * np.sin(phase)
    return Excitation(road * support_stiffness, sample_dt, support_stiffness,
                      f"chirp {f_start:g}-{f_end:g} Hz, road {road_amplitude * 1e3:g} mm")


def zero_force(duration: float, support_stiffness: float,
               sample_dt: float = DEFAULT_SAMPLE_DT) -> Excitation:
    """No excitation (for open-loop actuator tests)."""
    n = _grid(duration, sample_dt)
    return Excitation(np.zeros(n), sample_dt, support_stiffness, "none")


# ------------------------------------------------------------------------ road profiles

# ISO 8608:2016, Table 1: the geometric mean of the displacement PSD Gd(n0) at the
# reference spatial frequency n0 = 0.1 cycle/m of each road class [m^3]. The classes are a
# factor 4 apart (A 16e-6 ... H 262144e-6); the PSD falls as Gd(n) = Gd(n0) (n / n0)^-2.
ISO8608_N0 = 0.1  # cycle/m
ISO8608_CLASSES = {c: 16e-6 * 4.0**i for i, c in enumerate("ABCDEFGH")}
ISO8608_BAND = (0.011, 2.83)  # cycle/m: the standard's spatial frequency range


def iso8608_rms(road_class: str, n_min: float, n_max: float) -> float:
    """The process RMS [m] of an ISO 8608 road between ``n_min`` and ``n_max`` [cycle/m]:
    sqrt(int Gd(n0) (n/n0)^-2 dn) = sqrt(Gd(n0) n0^2 (1/n_min - 1/n_max))."""
    gd = ISO8608_CLASSES[road_class]
    return math.sqrt(gd * ISO8608_N0**2 * (1.0 / n_min - 1.0 / n_max))


def iso8608_road(
    duration: float, road_class: str, speed: float, seed: int, support_stiffness: float,
    n_min: float = ISO8608_BAND[0], n_max: float = ISO8608_BAND[1],
    max_frequency: float = RECORD_NYQUIST, sample_dt: float = DEFAULT_SAMPLE_DT,
) -> Excitation:
    """A random ISO 8608 road of class ``road_class`` driven at ``speed`` [m/s].

    The vibrator plays w(t) = profile(v t). In time, the road's one-sided PSD is
    Gd(f / v) / v = Gd(n0) n0^2 v / f^2 between f1 = v n_min and
    f2 = min(v n_max, max_frequency). Gaussian white noise (``default_rng(seed)``) is
    shaped in the frequency domain so that each FFT bin carries the PSD's exact
    integral over the bin: the process variance is the formula of :func:`iso8608_rms`
    (with n_max replaced by f2 / v), with no discretisation error.
    """
    if road_class not in ISO8608_CLASSES:
        raise ParameterError(f"unknown ISO 8608 road class {road_class!r}; choose one of "
                             f"{', '.join(ISO8608_CLASSES)}")
    if not (math.isfinite(speed) and speed > 0):
        raise ParameterError(f"vehicle speed must be a finite number > 0 m/s, got {speed!r}")
    n = _grid(duration, sample_dt)
    f1 = speed * n_min
    f2 = min(speed * n_max, max_frequency)
    if not f2 > f1:
        raise ParameterError(
            f"at {speed:g} m/s the road band {f1:.3g}-{speed * n_max:.3g} Hz lies above the "
            f"{max_frequency:g} Hz limit: drive slower or lower n_min"
        )
    freqs = np.fft.rfftfreq(n, d=sample_dt)
    df = freqs[1] - freqs[0]
    lo = np.clip(freqs - 0.5 * df, f1, f2)
    hi = np.clip(freqs + 0.5 * df, f1, f2)
    # int_lo^hi Gd(n0) n0^2 v f^-2 df, zero where the bin lies outside [f1, f2]
    with np.errstate(divide="ignore", invalid="ignore"):
        power = np.where(hi > lo, ISO8608_CLASSES[road_class] * ISO8608_N0**2 * speed
                         * (1.0 / lo - 1.0 / hi), 0.0)
    power[0] = 0.0
    if not np.any(power > 0):
        raise ParameterError(f"a {duration:g} s record has no frequency bin inside the road "
                             f"band {f1:.3g}-{f2:.3g} Hz: make it longer")
    # irfft of unit white noise times g has variance sum(weights g^2) / n (weights 2 inside,
    # 1 at DC and Nyquist): g^2 = n power / weight gives the variance sum(power).
    weights = np.full(len(freqs), 2.0)
    weights[0] = 1.0
    if n % 2 == 0:
        weights[-1] = 1.0
    gain = np.sqrt(n * power / weights)
    white = np.random.default_rng(int(seed)).standard_normal(n)
    road = _filtered(white, gain)
    return Excitation(road * support_stiffness, sample_dt, support_stiffness,
                      f"ISO 8608 class {road_class} at {speed:g} m/s "
                      f"({f1:.3g}-{f2:.3g} Hz), seed {seed}")


def profile_road(
    duration: float, abscissa: np.ndarray, displacement: np.ndarray, support_stiffness: float,
    speed: float | None = None, description: str = "profile",
    sample_dt: float = DEFAULT_SAMPLE_DT,
) -> Excitation:
    """A measured road: ``displacement`` [m] at ``abscissa`` (times [s], or distances [m]
    driven at ``speed`` [m/s]), linearly interpolated onto the excitation grid.

    The abscissa must be finite and strictly increasing and must cover ``[0, duration]``
    (after division by the speed); a shorter profile is an error, not a silent hold.
    """
    x = np.asarray(abscissa, dtype=float)
    w = np.asarray(displacement, dtype=float)
    times = x if speed is None else x / speed
    n = _grid(duration, sample_dt)
    t = np.arange(n) * sample_dt
    if times[0] > 1e-12 or times[-1] < t[-1] - 1e-9:
        span = "s" if speed is None else f"s at {speed:g} m/s"
        raise ParameterError(
            f"{description} covers {times[0]:g}-{times[-1]:g} {span}; the run needs "
            f"0-{t[-1]:g} s (settle + duration)"
        )
    return Excitation(np.interp(t, times, w) * support_stiffness, sample_dt,
                      support_stiffness, description)


PROFILE_COLUMNS = {"time": ("time", "t"), "distance": ("distance", "x")}


def read_profile(path: str, speed: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The two columns of a measured road file: ``(abscissa, displacement)``.

    A CSV file (comma-separated; ``#`` starts a comment line) of two columns: time [s] or
    distance [m], and the road displacement [m]. An optional header names the first
    column ``time`` (or ``t``) or ``distance`` (or ``x``), units in brackets allowed
    (``time [s]``); without one, the first column is a time unless a ``speed`` is given.
    A distance profile needs a speed, a time profile takes none. Every bad file raises one
    :class:`ParameterError` naming the file, the line and what is wrong.
    """
    try:
        with open(path, encoding="utf-8") as handle:
            lines = handle.read().splitlines()
    except OSError as exc:
        raise ParameterError(f"road file {path!r}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise ParameterError(f"road file {path!r} is not a text (CSV) file") from None
    rows, kind, first = [], None, True
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        cells = [c.strip() for c in text.split(",")]
        if len(cells) != 2:
            raise ParameterError(f"road file {path!r} line {number}: expected 2 columns "
                                 f"(time or distance, displacement), got {len(cells)}")
        try:
            values = [float(c) for c in cells]
        except ValueError:
            if not first:
                raise ParameterError(f"road file {path!r} line {number}: not a number: "
                                     f"{text!r}") from None
            name = cells[0].split("[")[0].split("(")[0].strip().lower()
            kind = next((k for k, names in PROFILE_COLUMNS.items() if name in names), None)
            if kind is None:
                raise ParameterError(f"road file {path!r}: the first column must be named "
                                     f"time or distance, got {cells[0]!r}") from None
            first = False
            continue
        first = False
        if not all(math.isfinite(v) for v in values):
            raise ParameterError(f"road file {path!r} line {number}: values must be finite, "
                                 f"got {text!r}")
        rows.append(values)
    kind = kind or ("time" if speed is None else "distance")
    if kind == "distance" and speed is None:
        raise ParameterError(f"road file {path!r} is a distance profile: give the vehicle "
                             f"speed (--road-speed)")
    if kind == "time" and speed is not None:
        raise ParameterError(f"road file {path!r} is a time profile: a speed does not apply")
    if len(rows) < 2:
        raise ParameterError(f"road file {path!r} has {len(rows)} data row(s); it needs at "
                             f"least 2")
    data = np.asarray(rows)
    if not np.all(np.diff(data[:, 0]) > 0):
        bad = int(np.argmin(np.diff(data[:, 0]) > 0)) + 1
        raise ParameterError(f"road file {path!r}: the {kind} column must increase strictly "
                             f"(data row {bad + 1}: {data[bad, 0]!r} after "
                             f"{data[bad - 1, 0]!r})")
    return data[:, 0], data[:, 1]
