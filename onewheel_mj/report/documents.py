"""Each command's JSON as a study document (:func:`onewheel_mj.jsonio.study_document`): the
shared envelope (schema, version, spec, seeds, per-seed ``runs``, ``summary``) with the
command's own keys beside it, at the document's top level (version 1)."""

from __future__ import annotations

from onewheel_mj.experiments import ride
from onewheel_mj.jsonio import study_document
from onewheel_mj.metrics import RESULT_KEYS


def _columns(per_seed: dict) -> dict[str, list]:
    """A ``per_seed`` record's values by key: the RMS keys and J, then the ride comfort and
    road holding keys (a record written before them has none)."""
    return {**{k: per_seed[k] for k in RESULT_KEYS}, **per_seed.get("comfort", {})}


def _runs(group: dict, method: str, per_seed: dict) -> list[dict]:
    """One ``runs`` entry per seed of a study's ``per_seed`` record."""
    out = []
    columns = _columns(per_seed)
    for i, seed in enumerate(per_seed["seed"]):
        out.append({"group": group, "method": method, "seed": seed,
                    "values": {k: v[i] for k, v in columns.items()},
                    "saturated": per_seed["saturated"][i]})
    return out


def _summary(group: dict, method: str, per_seed: dict | None, error: str | None = None) -> dict:
    """Mean and sample standard deviation (ddof 1; 0 for one run) of each key over the seeds
    (None for a key that is None on a run: the travel ratio without bump stops)."""
    if per_seed is None:
        return {"group": group, "method": method, "n": 0, "error": error or "no runs"}
    mean, sd = ride.mean_sd(_columns(per_seed))
    return {"group": group, "method": method, "n": len(per_seed["seed"]), "mean": mean,
            "sd": sd}


def run_document(summary: dict) -> dict:
    """``onewheel run --json``: one run; its summary's keys (RMS values, spec, meta) kept."""
    seed = (summary.get("spec") or {}).get("seed", summary.get("meta", {}).get("seed"))
    per_seed = {"seed": [seed], "saturated": [summary.get("saturated")],
                **{k: [summary[k]] for k in RESULT_KEYS},
                "comfort": {k: [v] for k, v in (summary.get("comfort") or {}).items()}}
    method = str(summary.get("meta", {}).get("method", ""))
    extra = {k: v for k, v in summary.items() if k != "spec"}
    return study_document("run", summary.get("spec"), [seed] if seed is not None else [],
                          _runs({}, method, per_seed), [_summary({}, method, per_seed)],
                          **extra)


def reproduce_document(result: dict) -> dict:
    """``onewheel reproduce --json``: groups are ``{"bandwidth": Hz}``; the tables per
    bandwidth ("5.0", "2.5"), "calibration" and "meta" kept."""
    meta = result["meta"]
    runs, summary = [], []
    for key in result.get("calibration", {}):
        group = {"bandwidth": float(key)}
        for method, entry in result.get(key, {}).items():
            if "per_seed" in entry:
                runs += _runs(group, method, entry["per_seed"])
                summary.append(_summary(group, method, entry["per_seed"]))
            else:
                summary.append(_summary(group, method, None, entry.get("error")))
    return study_document("reproduce", meta.get("spec"), meta["seeds"], runs, summary,
                          **{k: v for k, v in result.items() if not k.startswith("_")})


def sweep_document(result: dict) -> dict:
    """``onewheel sweep --json``: groups are ``{"param": value}``; the sweep's keys kept."""
    runs, summary = [], []
    for row in result["rows"]:
        group = {result["param"]: row["value"]}
        if "error" in row:
            summary += [_summary(group, m, None, row["error"]) for m in result["methods"]]
            continue
        for method, per_seed in row["per_seed"].items():
            runs += _runs(group, method, per_seed)
            summary.append(_summary(group, method, per_seed))
    extra = {k: v for k, v in result.items()
             if k not in ("spec", "seeds") and not k.startswith("_")}  # "_all_runs": no JSON
    return study_document("sweep", result["spec"], result["seeds"], runs, summary, **extra)


def compare_document(result: dict, spec: dict | None = None) -> dict:
    """``onewheel compare --json``: groups are ``{"variant": name}`` (and ``"view":
    "calibrated"`` for the calibrated view); "variants", "ranking", "meta" (and "limits")
    kept. ``spec``: the study's base spec (default: the one in ``result["meta"]``)."""
    if spec is None:
        spec = result.get("meta", {}).get("spec")
    runs, summary = [], []
    for entry in result["variants"]:
        for view, cell in (("fixed", entry), ("calibrated", entry.get("calibrated"))):
            if not cell or "per_seed" not in cell:
                continue
            group = {"variant": entry["name"], **({"view": view} if view != "fixed" else {})}
            runs += _runs(group, entry["method"], cell["per_seed"])
            summary.append(_summary(group, entry["method"], cell["per_seed"]))
    seeds = result.get("meta", {}).get("seeds", [])
    return study_document("compare", spec, seeds, runs, summary,
                          **{k: v for k, v in result.items() if not k.startswith("_")})
