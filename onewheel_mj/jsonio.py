"""JSON output of results: numpy values converted, NaN and infinities as null (valid JSON)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np


def _clean(obj):
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_json(path: str | Path, obj) -> None:
    """Write ``obj`` as indented JSON; anything else unknown is written as its ``str``."""
    Path(path).write_text(json.dumps(_clean(obj), indent=2, default=str, allow_nan=False) + "\n")
