"""Frequency responses of the rig per method: |w -> z1''|, |w -> z1 - z2|, |w -> z2 - w|.

Two estimates from simulated runs, and one analytic check:

* **random**: the H1 estimator H = Pwy / Pww with the coherence
  |Pwy|^2 / (Pww Pyy), the auto- and cross-spectra summed over the seeds' Welch segments
  (one estimate from all seeds, not a mean of per-seed ratios);
* **sweep**: the same estimator on one run under a linear sine sweep of the road
  (:func:`onewheel_mj.excitation.chirp_road`, ``SWEEP_BAND``), deterministic;
* **analytic**: the linearised passive 3-DOF model (spring k1 about zero deflection, no
  friction, no actuator) as a state space, evaluated by :func:`scipy.signal.freqresp`:
  computed from the equations of motion, not from the simulation, as the passive
  estimate's check.

Magnitudes are |output / w| in SI units: (m/s^2)/m for body_acc, m/m for the deflections.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from onewheel_mj.excitation import chirp_road
from onewheel_mj.experiments.batch import Progress, for_method, run_specs
from onewheel_mj.params import ParameterError, RigParams
from onewheel_mj.spec import CustomExcitation, RunSpec

SCHEMA = "onewheel-mj/freqresp"
VERSION = 1
OUTPUTS = ("body_acc", "susp_defl", "tyre_defl")
UNITS = {"body_acc": "(m/s^2)/m", "susp_defl": "m/m", "tyre_defl": "m/m"}
LABELS = {"body_acc": "w -> z1''", "susp_defl": "w -> z1 - z2", "tyre_defl": "w -> z2 - w"}
SAMPLE_RATE = 100.0  # Hz, the 10 ms record
NPERSEG = 512  # 5.12 s segments: 0.195 Hz resolution, well inside the resonances' widths
SWEEP_BAND = (0.5, 25.0)  # Hz, as the sine_sweep task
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
    """Complex |output / w| of the linearised passive model at ``frequency_hz``, per output."""
    system = passive_state_space(params)
    out = {}
    for i, key in enumerate(OUTPUTS):
        sub = signal.StateSpace(system.A, system.B, system.C[i:i + 1], system.D[i:i + 1])
        _, h = signal.freqresp(sub, w=2 * np.pi * np.asarray(frequency_hz))
        out[key] = h
    return out


def _curves(estimate_per_output: dict) -> dict:
    return {key: {"magnitude": np.abs(e["response"]),
                  "phase_deg": np.degrees(np.angle(e["response"])),
                  "coherence": e["coherence"]} for key, e in estimate_per_output.items()}


def _estimate(results: list, keep: np.ndarray) -> tuple[dict, int]:
    per_output, segments = {}, 0
    for key in OUTPUTS:
        e = h1([(r.series["road"], r.series[key]) for r in results])
        segments = e["segments"]
        per_output[key] = {k: (v[keep] if isinstance(v, np.ndarray) else v)
                           for k, v in e.items()}
    return _curves(per_output), segments


def sweep_spec(spec: RunSpec) -> RunSpec:
    """``spec`` under a linear sine sweep of the road over :data:`SWEEP_BAND` during the
    record (settling time at zero), with the random excitation's process RMS as RMS."""
    amplitude = np.sqrt(2.0) * spec.excitation.road_rms
    chirp = chirp_road(spec.settle + spec.duration, amplitude, *SWEEP_BAND,
                       spec.rig.support_stiffness)
    return spec.replace(excitation=CustomExcitation(chirp))


def freqresp(spec: RunSpec | None = None, methods=("A", "B", "C", "D"), seeds=(0, 1, 2, 3),
             options: dict | None = None, progress: Progress | None = None, jobs: int = 1,
             sweep: bool = True) -> dict:
    """Estimate each method's frequency responses from random runs over ``seeds`` (and a sine
    sweep); the analytic passive curves beside them. JSON-ready.

    Returns
    -------
    dict
        ``{"schema", "version", "frequency_hz", "methods": {m: {output: {"magnitude",
        "phase_deg", "coherence"}}}, "sweep": {"methods": ...}, "analytic": {output:
        {"magnitude", "phase_deg"}}, "units", "meta"}``.
    """
    from onewheel_mj.controllers import METHODS, check_study_options

    spec = spec or RunSpec()
    if not isinstance(spec.excitation, type(RunSpec().excitation)):
        raise ParameterError("freqresp needs the random excitation (its seeds are averaged)")
    methods = list(methods)
    for m in methods:
        if m not in METHODS:
            raise ParameterError(f"unknown method {m!r}; choose from {', '.join(METHODS)}")
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ParameterError("freqresp needs at least one seed")
    options = options or {}
    check_study_options(methods, options)
    specs, labels = [], []
    for m in methods:
        base = for_method(spec, m, options)
        specs += [base.replace(seed=s) for s in seeds]
        labels += ["[random] "] * len(seeds)
    results = run_specs(specs, progress, labels, jobs=jobs)
    f = np.fft.rfftfreq(min(NPERSEG, spec.n_record), 1 / SAMPLE_RATE)
    keep = (f > 0) & (f <= F_MAX)
    out: dict = {"schema": SCHEMA, "version": VERSION, "frequency_hz": f[keep],
                 "units": UNITS, "methods": {}}
    segments = 0
    for i, m in enumerate(methods):
        out["methods"][m], segments = _estimate(results[i * len(seeds):(i + 1) * len(seeds)],
                                                keep)
    if sweep:
        sweep_results = run_specs([sweep_spec(for_method(spec, m, options)) for m in methods],
                                  progress, "[sweep] ", jobs=jobs)
        out["sweep"] = {"band_hz": list(SWEEP_BAND), "methods": {
            m: _estimate([r], keep)[0] for m, r in zip(methods, sweep_results, strict=True)}}
    analytic = analytic_passive(spec.rig, f[keep])
    out["analytic"] = {key: {"magnitude": np.abs(h), "phase_deg": np.degrees(np.angle(h))}
                       for key, h in analytic.items()}
    out["meta"] = {"methods": methods, "seeds": seeds, "options": options,
                   "spec": spec.to_dict(), "segments_per_estimate": segments,
                   "welch": {"fs_hz": SAMPLE_RATE, "nperseg": NPERSEG, "window": "hann",
                             "overlap": 0.5},
                   "estimator": "H1 = Pwy/Pww, spectra summed over seeds' segments"}
    return out
