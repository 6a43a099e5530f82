"""Spectra of a study's runs in a JSON-ready form: the project's Welch settings, the mean
PSD over seeds with its spread, and the observer's record, so that a study's JSON holds
what its figures need (``onewheel plot RESULT.json`` redraws them from it)."""

from __future__ import annotations

import numpy as np
from scipy import signal

SAMPLE_RATE = 100.0  # Hz: the 10 ms record
WELCH_NPERSEG = 256  # samples per segment: 2.56 s, 0.39 Hz resolution
WELCH_WINDOW = "hann"
WELCH_OVERLAP = 0.5  # of a segment
WELCH_NOTE = (f"Welch: {WELCH_WINDOW} window, {WELCH_NPERSEG} samples "
              f"({WELCH_NPERSEG / SAMPLE_RATE:g} s), {WELCH_OVERLAP:.0%} overlap")
OBSERVER_SECONDS = 4.0  # of the record kept for the observer figure


def welch_settings() -> dict:
    """The Welch settings as a JSON-ready dict (stated beside every PSD written)."""
    return {"fs_hz": SAMPLE_RATE, "nperseg": WELCH_NPERSEG, "window": WELCH_WINDOW,
            "overlap": WELCH_OVERLAP}


def welch_psd(x, fs: float = SAMPLE_RATE) -> tuple[np.ndarray, np.ndarray]:
    """One-sided PSD of ``x`` with the project's Welch settings ([unit^2/Hz])."""
    x = np.asarray(x, dtype=float)
    nperseg = min(WELCH_NPERSEG, len(x))
    return signal.welch(x, fs=fs, window=WELCH_WINDOW, nperseg=nperseg,
                        noverlap=int(nperseg * WELCH_OVERLAP))


def psd_over_seeds(results: list, key: str = "body_acc") -> dict:
    """Mean PSD of ``key`` over the runs and its spread (the lowest and highest run's PSD in
    each bin), JSON-ready.

    Returns
    -------
    dict
        ``{"frequency_hz", "mean", "low", "high", "seeds", "welch"}`` ([unit^2/Hz]).
    """
    psds = []
    f = np.zeros(0)
    for r in results:
        f, pxx = welch_psd(r.series[key])
        psds.append(pxx)
    stack = np.array(psds)
    return {"frequency_hz": f, "mean": stack.mean(axis=0), "low": stack.min(axis=0),
            "high": stack.max(axis=0), "seeds": [r.spec.seed for r in results],
            "welch": welch_settings()}


def observer_record(result, seconds: float = OBSERVER_SECONDS) -> dict:
    """The road input w and the observer's w_hat over the first ``seconds`` of one run, and
    RMS(w_hat - w) / RMS(w) over its whole record, JSON-ready."""
    t, road, road_hat = (np.asarray(result.series[k]) for k in ("t", "road", "road_hat"))
    ok = np.isfinite(road_hat)
    ratio = (float(np.sqrt(np.mean((road_hat[ok] - road[ok]) ** 2))
                   / np.sqrt(np.mean(road[ok] ** 2))) if ok.any() else None)
    keep = t <= t[0] + seconds
    return {"seed": result.spec.seed, "t": t[keep], "road": road[keep],
            "road_hat": road_hat[keep], "error_ratio": ratio}


def study_figures(results: dict[str, list]) -> dict:
    """What a study's per-method figures need, from ``{method: [RunResult per seed]}``: the
    mean body-acceleration PSD over seeds per method and, when Method D ran, the observer
    record of its first seed."""
    out: dict = {"psd": {m: psd_over_seeds(runs) for m, runs in results.items() if runs}}
    if results.get("D"):
        out["observer"] = observer_record(results["D"][0])
    return out
