"""Frequency responses of the rig per method: |w -> z1''|, |w -> z1 - z2|, |w -> z2 - w|.

Two estimates from simulated runs, and one analytic check:

* **random**: the H1 estimator H = Pwy / Pww with the coherence
  |Pwy|^2 / (Pww Pyy), the auto- and cross-spectra summed over the seeds' Welch segments
  (one estimate from all seeds, not a mean of per-seed ratios), segments of 1 /
  ``resolution`` seconds (Hann, 50 % overlap), with each bin's normalised random error
  of |H| (Bendat & Piersol, *Random Data*, eq. 9.90: sqrt(1 - g2) / (|g| sqrt(2 n_d)),
  n_d the non-overlapping segments: conservative with 50 % overlap). The segments' length
  sets the bias: a Hann window smooths |H| over about two bins, which lifts the steep
  flank below the body resonance. On the linear passive rig, 5.12 s segments (0.195 Hz)
  read 8-11 % high at 0.8-1 Hz however many seeds are averaged; 0.1 Hz bins over 60 s
  records and 8 seeds stay within 4 % of the exact curve from 0.5 Hz to the band edge
  (measured over three sets of seeds; ``tests/test_freqresp.py`` checks 5 % at the
  defaults);
* **sweep**: one run under a linear sine sweep of the road over the record
  (:func:`onewheel_mj.excitation.chirp_road`, :data:`SWEEP_BAND`), deterministic. A sweep
  is not stationary, so Welch segments would mix transients into the estimate: its
  spectra are taken over the whole record (one FFT, no window) and averaged in bands
  of 0.195 Hz around each frequency of the random estimate, H1 and coherence then formed
  from the band averages;
* **analytic**: the linearised passive 3-DOF model (spring k1 about zero deflection, no
  friction, no actuator) as a state space, H(jw) = C (jw I - A)^-1 B + D solved at each
  frequency: computed from the equations of motion (SPEC section 1), not from the
  simulation, as the passive estimate's check.

Magnitudes are |output / w| in SI units: (m/s^2)/m for body_acc, m/m for the deflections.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from onewheel_mj.excitation import Excitation, chirp_road
from onewheel_mj.experiments.batch import Progress, for_method, run_specs
from onewheel_mj.experiments.study import Study, StudyResult, check_methods, register
from onewheel_mj.params import ParameterError, RigParams
from onewheel_mj.spec import CustomExcitation, RunSpec

SCHEMA = "onewheel-mj/freqresp"
VERSION = 1
OUTPUTS = ("body_acc", "susp_defl", "tyre_defl")
UNITS = {"body_acc": "(m/s^2)/m", "susp_defl": "m/m", "tyre_defl": "m/m"}
LABELS = {"body_acc": "w -> z1''", "susp_defl": "w -> z1 - z2", "tyre_defl": "w -> z2 - w"}
SAMPLE_RATE = 100.0  # Hz, the 10 ms record
NPERSEG = 512  # 5.12 s segments (0.195 Hz): the former default, kept for callers of h1
DEFAULT_RESOLUTION = 0.1  # Hz: 10 s Welch segments (see the module docstring)
DEFAULT_DURATION = 60.0  # s: six segments per seed, eleven with the overlap
DEFAULT_SEEDS = 8
SWEEP_BAND = (0.5, 25.0)  # Hz, as the sine_sweep task
SWEEP_SHARE = 0.8  # of the record swept; the rest at rest, so the response decays in it
F_MAX = 25.0  # Hz kept in the result


def welch_cross(w: np.ndarray, y: np.ndarray, nperseg: int = NPERSEG):
    """Frequencies, Pww, Pyy and Pwy of one record (Hann, 50% overlap)."""
    n = min(nperseg, len(w))
    kw = dict(fs=SAMPLE_RATE, window="hann", nperseg=n, noverlap=n // 2)
    f, pww = signal.welch(w, **kw)
    _, pyy = signal.welch(y, **kw)
    _, pwy = signal.csd(w, y, **kw)
    return f, pww, pyy, pwy


def h1(records: list[tuple[np.ndarray, np.ndarray]], nperseg: int = NPERSEG) -> dict:
    """H1 estimate and coherence from ``(w, y)`` records, the spectra averaged over records.

    Returns
    -------
    dict
        ``{"frequency_hz", "response"}`` (complex H1) ``"coherence"`` and ``"segments"``
        (the number of Welch segments averaged, for the random-error bound).
    """
    sums = None
    segments = 0
    for w, y in records:
        f, pww, pyy, pwy = welch_cross(np.asarray(w), np.asarray(y), nperseg)
        n = min(nperseg, len(w))
        segments += max(1, (len(w) - n) // (n // 2) + 1)
        sums = [pww, pyy, pwy] if sums is None else [a + b for a, b in
                                                     zip(sums, (pww, pyy, pwy), strict=True)]
    pww, pyy, pwy = sums
    with np.errstate(divide="ignore", invalid="ignore"):
        response = pwy / pww
        coherence = np.abs(pwy) ** 2 / (pww * pyy)
    return {"frequency_hz": f, "response": response, "coherence": coherence,
            "segments": segments}


def passive_state_space(params: RigParams) -> signal.StateSpace:
    """The linearised passive 3-DOF rig, input w (fe = K w), outputs z1'', z1 - z2, z2 - w.

    State [z1, z2, z3, z1', z2', z3']; SPEC section 1 with f(d) = k1 d and u = 0.
    """
    m1, m2, m3 = params.body_mass, params.wheel_mass, params.table_mass
    k1, c = params.susp_stiffness, params.susp_damping
    kt, big_k = params.tyre_stiffness, params.support_stiffness
    stiffness = np.array([[k1, -k1, 0.0], [-k1, k1 + kt, -kt], [0.0, -kt, kt + big_k]])
    damping = np.array([[c, -c, 0.0], [-c, c, 0.0], [0.0, 0.0, 0.0]])
    minv = np.diag([1 / m1, 1 / m2, 1 / m3])
    a = np.block([[np.zeros((3, 3)), np.eye(3)], [-minv @ stiffness, -minv @ damping]])
    b = np.concatenate([np.zeros(3), minv @ np.array([0.0, 0.0, big_k])])[:, None]
    c_out = np.vstack([a[3], [1, -1, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0]])
    d_out = np.array([[b[3, 0]], [0.0], [-1.0]])
    return signal.StateSpace(a, b, c_out, d_out)


def analytic_passive(params: RigParams, frequency_hz: np.ndarray) -> dict[str, np.ndarray]:
    """Complex output / w of the linearised passive model at ``frequency_hz``, per output."""
    system = passive_state_space(params)
    a, b, c, d = system.A, system.B, system.C, system.D
    eye = np.eye(a.shape[0])
    h = np.array([c @ np.linalg.solve(2j * np.pi * f * eye - a, b) + d
                  for f in np.asarray(frequency_hz, dtype=float)])[:, :, 0]
    return {key: h[:, i] for i, key in enumerate(OUTPUTS)}


SWEEP_AVERAGE = SAMPLE_RATE / NPERSEG  # Hz: the sweep's band average (0.195 Hz)


def band_averaged(w: np.ndarray, y: np.ndarray, frequency_hz: np.ndarray,
                  width: float = SWEEP_AVERAGE) -> dict:
    """H1 and coherence of one non-stationary record (a sweep): whole-record FFTs (no window:
    a window would weight each frequency by the time the sweep passes it),
    cross- and auto-spectra averaged over the fine bins within ``width`` / 2 of each
    frequency of ``frequency_hz``. The band holds
    a few fine bins at least (a band of 0.1 Hz on a 20 s record holds two, and the sweep's
    estimate scatters by 6 % at its slow start), so it is wider than a fine grid's step:
    the bands then overlap."""
    w, y = np.asarray(w, dtype=float), np.asarray(y, dtype=float)
    wf, yf = np.fft.rfft(w), np.fft.rfft(y)  # no window: the record starts at rest
    fine = np.fft.rfftfreq(len(w), 1 / SAMPLE_RATE)
    response = np.full(len(frequency_hz), np.nan, dtype=complex)
    coherence = np.full(len(frequency_hz), np.nan)
    for k, f in enumerate(frequency_hz):
        band = np.abs(fine - f) <= width / 2
        if not band.any():
            continue
        sww = np.mean(np.abs(wf[band]) ** 2)
        syy = np.mean(np.abs(yf[band]) ** 2)
        swy = np.mean(np.conj(wf[band]) * yf[band])
        if sww > 0 and syy > 0:
            response[k] = swy / sww
            coherence[k] = np.abs(swy) ** 2 / (sww * syy)
    return {"response": response, "coherence": coherence}


def _curves(estimate_per_output: dict) -> dict:
    return {key: {"magnitude": np.abs(e["response"]),
                  "phase_deg": np.degrees(np.angle(e["response"])),
                  "coherence": e["coherence"],
                  **({"random_error": e["random_error"]} if "random_error" in e else {})}
            for key, e in estimate_per_output.items()}


def random_error(coherence: np.ndarray, segments: int) -> np.ndarray:
    """The normalised random error of |H1| per bin (Bendat & Piersol eq. 9.90), with n_d the
    non-overlapping share of ``segments`` (50 % overlap: about half of them)."""
    n_d = max(1, (segments + 1) // 2)
    g2 = np.clip(np.asarray(coherence, dtype=float), 1e-12, 1.0)
    return np.sqrt(1.0 - g2) / (np.sqrt(g2) * np.sqrt(2.0 * n_d))


def _estimate(results: list, keep: np.ndarray, nperseg: int) -> tuple[dict, int]:
    per_output, segments = {}, 0
    for key in OUTPUTS:
        e = h1([(r.series["road"], r.series[key]) for r in results], nperseg)
        segments = e["segments"]
        e["random_error"] = random_error(e["coherence"], segments)
        per_output[key] = {k: (v[keep] if isinstance(v, np.ndarray) else v)
                           for k, v in e.items()}
    return _curves(per_output), segments


def default_segment(n_record: int) -> int:
    """The default segment: :data:`DEFAULT_RESOLUTION`'s, or the whole record if shorter."""
    return min(int(round(SAMPLE_RATE / DEFAULT_RESOLUTION)), n_record)


def segment_length(resolution: float, n_record: int, duration: float) -> int:
    """Welch's samples per segment for a bin width ``resolution`` [Hz] (fs / resolution,
    rounded); a ParameterError unless at least 8 and at most the record's samples."""
    from onewheel_mj.errors import is_number

    if not (is_number(resolution) and resolution > 0):
        raise ParameterError(f"--resolution must be a number > 0 [Hz], got {resolution!r}")
    n = int(round(SAMPLE_RATE / resolution))
    if n < 8:
        raise ParameterError(f"--resolution {resolution:g} Hz: at most "
                             f"{SAMPLE_RATE / 8:g} Hz (8 samples of the 10 ms record)")
    if n > n_record:
        raise ParameterError(f"--resolution {resolution:g} Hz needs segments of "
                             f"{n / SAMPLE_RATE:g} s, longer than the {duration:g} s record: "
                             f"give --duration {n / SAMPLE_RATE:g} or more, or a coarser "
                             f"resolution")
    return n


def sweep_spec(spec: RunSpec) -> RunSpec:
    """``spec`` under a linear sine sweep of the road over :data:`SWEEP_BAND` during the
    record's first :data:`SWEEP_SHARE` (no road input while settling, none after: the
    response dies out inside the record, so that whole-record spectra hold all of it), with
    the random excitation's process RMS as its RMS."""
    amplitude = np.sqrt(2.0) * spec.excitation.road_rms
    sweep_time = SWEEP_SHARE * spec.duration
    chirp = chirp_road(sweep_time, amplitude, *SWEEP_BAND, spec.rig.support_stiffness)
    dt = chirp.sample_dt
    n_lead = int(round(spec.settle / dt))
    n_total = int(round((spec.settle + spec.duration) / dt)) + 1
    force = np.concatenate([np.zeros(n_lead), chirp.force_samples,
                            np.zeros(max(n_total - n_lead - len(chirp.force_samples), 1))])
    sweep = Excitation(force, chirp.sample_dt, chirp.support_stiffness,
                       f"{chirp.description} over {sweep_time:g} s, after {spec.settle:g} s "
                       f"at rest, then at rest")
    return spec.replace(excitation=CustomExcitation(sweep))


def freqresp(spec: RunSpec | None = None, methods=("A", "B", "C", "D"),
             seeds=tuple(range(DEFAULT_SEEDS)),
             options: dict | None = None, progress: Progress | None = None, jobs: int = 1,
             sweep: bool = True, resolution: float | None = None) -> dict:
    """Estimate each method's frequency responses from random runs over ``seeds`` (and a sine
    sweep); the analytic passive curves beside them. JSON-ready (:class:`FreqResp`'s plan
    and execute).

    Returns
    -------
    dict
        ``{"schema", "version", "frequency_hz", "methods": {m: {output: {"magnitude",
        "phase_deg", "coherence"}}}, "sweep": {"methods": ...}, "analytic": {output:
        {"magnitude", "phase_deg"}}, "units", "meta"}``; a random estimate's output also
        has ``"random_error"`` per bin. ``resolution`` is the bin width [Hz]: its segments
        (1 / resolution seconds) must fit in ``spec``'s record; None (the default) is
        :data:`DEFAULT_RESOLUTION`, or one segment of the whole record when the record is
        shorter (coarser bins, and the JSON's ``meta.welch`` says so).
    """
    study = FreqResp()
    plan = study.plan(spec, methods=methods, seeds=seeds, options=options, sweep=sweep,
                      resolution=resolution)
    return study.execute(plan, progress, jobs).data


@dataclass(frozen=True)
class FreqRespPlan:
    """The checked inputs of :class:`FreqResp` (see :func:`freqresp`)."""

    spec: RunSpec
    methods: list[str]
    seeds: list[int]
    options: dict
    sweep: bool
    nperseg: int = NPERSEG

    @property
    def resolution_hz(self) -> float:
        """The random estimate's bin width [Hz]."""
        return SAMPLE_RATE / self.nperseg

    @property
    def coarser_than_default(self) -> bool:
        """True when the record was too short for :data:`DEFAULT_RESOLUTION`'s segment."""
        return self.resolution_hz > DEFAULT_RESOLUTION * (1 + 1e-9)


@register
class FreqResp(Study):
    """Each method's frequency responses (module docstring). Its runs are not recorded:
    ``runs`` stays empty."""

    name = "freqresp"
    resumable = True
    report = "onewheel_mj.report.freqresp_plots:format_freqresp"
    document = "onewheel_mj.experiments.study:as_written"
    figures = "onewheel_mj.report.freqresp_plots:write_figures"

    def plan(self, spec: RunSpec | None = None, methods=("A", "B", "C", "D"),
             seeds=tuple(range(DEFAULT_SEEDS)), options: dict | None = None,
             sweep: bool = True, resolution: float | None = None) -> FreqRespPlan:
        from onewheel_mj.controllers import METHODS

        spec = spec or RunSpec(duration=DEFAULT_DURATION)
        if not isinstance(spec.excitation, type(RunSpec().excitation)):
            raise ParameterError("freqresp needs the random excitation (its seeds are "
                                 "averaged)")
        methods = list(methods)
        for m in methods:
            if m not in METHODS:
                raise ParameterError(f"unknown method {m!r}; choose from {', '.join(METHODS)}")
        seeds = [int(s) for s in seeds]
        if not seeds:
            raise ParameterError("freqresp needs at least one seed")
        nperseg = (default_segment(spec.n_record) if resolution is None else
                   segment_length(resolution, spec.n_record, spec.duration))
        methods, options = check_methods(spec, methods, options, reference=None, build=False)
        return FreqRespPlan(spec, methods, seeds, options, sweep, nperseg)

    def execute(self, plan: FreqRespPlan, progress: Progress | None = None, jobs: int = 1,
                keep_runs: bool = False) -> StudyResult:
        spec, methods, seeds, options = plan.spec, plan.methods, plan.seeds, plan.options
        specs, labels = [], []
        for m in methods:
            base = for_method(spec, m, options)
            specs += [base.replace(seed=s) for s in seeds]
            labels += ["[random] "] * len(seeds)
        results = run_specs(specs, progress, labels, jobs=jobs)
        f = np.fft.rfftfreq(plan.nperseg, 1 / SAMPLE_RATE)
        keep = (f > 0) & (f <= F_MAX)
        out: dict = {"schema": SCHEMA, "version": VERSION, "frequency_hz": f[keep],
                     "units": UNITS, "methods": {}}
        segments = 0
        for i, m in enumerate(methods):
            out["methods"][m], segments = _estimate(
                results[i * len(seeds):(i + 1) * len(seeds)], keep, plan.nperseg)
        if plan.sweep:
            out["sweep"] = _sweep_estimate(plan, f[keep], progress, jobs)
        analytic = analytic_passive(spec.rig, f[keep])
        out["analytic"] = {key: {"magnitude": np.abs(h), "phase_deg": np.degrees(np.angle(h))}
                           for key, h in analytic.items()}
        out["meta"] = {"methods": methods, "seeds": seeds, "options": options,
                       "spec": spec.to_dict(), "segments_per_estimate": segments,
                       "welch": {"fs_hz": SAMPLE_RATE, "nperseg": plan.nperseg,
                                 "resolution_hz": plan.resolution_hz,
                                 "coarser_than_default": plan.coarser_than_default,
                                 "window": "hann", "overlap": 0.5},
                       "estimator": "H1 = Pwy/Pww, spectra summed over seeds' segments"}
        return StudyResult(self, out, {}, seeds)


def _sweep_estimate(plan: FreqRespPlan, f, progress, jobs: int) -> dict:
    """The sine-sweep estimate of every method, band-averaged to the frequencies ``f``."""
    sweep_results = run_specs([sweep_spec(for_method(plan.spec, m, plan.options))
                               for m in plan.methods], progress, "[sweep] ", jobs=jobs)
    return {"band_hz": list(SWEEP_BAND), "average_hz": SWEEP_AVERAGE,
            "estimator": "H1 from whole-record FFTs, averaged over average_hz around each "
                         "of frequency_hz", "methods": {
        m: _curves({key: band_averaged(r.series["road"], r.series[key], f)
                    for key in OUTPUTS})
        for m, r in zip(plan.methods, sweep_results, strict=True)}}
