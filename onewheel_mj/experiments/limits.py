"""How often a study's runs hit the rig's limits: the valve's voltage range and the
suspension's bump stops, pooled over the runs of one method (the keys every study table and
JSON carries beside its RMS values)."""

from __future__ import annotations

from onewheel_mj.runner import RunResult


def limit_counts(results: list[RunResult]) -> dict:
    """``saturated`` (samples), ``saturated_fraction`` (of all recorded samples),
    ``stop_hits`` (bump-stop hits, summed) and ``stop_fraction`` (samples on a stop) over
    ``results``; the fractions are 0.0 for no samples."""
    samples = sum(len(r.series["t"]) for r in results)
    saturated = int(sum(r.saturated for r in results))
    on_stop = sum(r.stop_fraction * len(r.series["t"]) for r in results)
    return {
        "saturated": saturated,
        "saturated_fraction": saturated / samples if samples else 0.0,
        "stop_hits": int(sum(r.stop_hits for r in results)),
        "stop_fraction": on_stop / samples if samples else 0.0,
    }
