"""Result files: the one atomic writer (a temporary file beside the target, then a rename),
so that an interrupted or failed write never leaves a broken file under the target's name;
JSON-ready values (numpy values converted, NaN and infinities as null; written by
:func:`onewheel_mj.outputs.write_json`), and the study document's envelope."""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterator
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


def read_json(path: str | Path):
    """A JSON file, read through gzip when its name ends in ``.gz`` (a fit's state as
    committed)."""
    import gzip

    path = Path(path)
    if path.suffix == ".gz":
        with gzip.open(path, "rt") as f:
            return json.load(f)
    return json.loads(path.read_text())


def json_text(obj) -> str:
    """``obj`` as indented JSON text ending in a newline: numpy values as Python's, NaN and
    infinities as null, anything else unknown as its ``str``."""
    return json.dumps(_clean(obj), indent=2, default=str, allow_nan=False) + "\n"


@contextlib.contextmanager
def atomic_file(path: str | Path, *, keep_suffix: bool = False,
                verify: Callable[[Path], object] | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it is renamed to ``path``, on any
    error (including Ctrl-C and a full disk) it is removed and ``path`` is left as it was.

    The one atomic writer of the package: every file it writes goes through it.

    Parameters
    ----------
    path : str or Path
        The file to publish.
    keep_suffix : bool
        Whether the temporary name ends in ``path``'s suffix (``.tmp`` otherwise): for
        writers that choose their format by the name (a video, a Rerun recording).
    verify : callable, optional
        ``verify(tmp_path)`` is called once the block has written the temporary file and
        before it is renamed; whatever it raises refuses the publishing (the temporary is
        removed, ``path`` is left as it was) and propagates.

    Yields
    ------
    Path
        The temporary file, created empty with the permissions ``open()`` would give it.
    """
    path = Path(path)
    suffix = path.suffix if keep_suffix else ".tmp"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent or ".")
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # as open() would create it, not mkstemp's 0600
    try:
        yield Path(tmp)
        if verify is not None:
            verify(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


# ---------------------------------------------------------------- the study document

SCHEMA_VERSION = 1
SCHEMA_PREFIX = "onewheel-mj/"

# The shared envelope of every command's JSON (docs/study.schema.json is this, written out;
# tests/test_schema.py keeps the two equal). A command adds its own keys beside these.
_NUMBERS = {"type": "object", "additionalProperties": {"type": ["number", "null"]}}
_VALUES = ("the run's RMS values and J (body_acc, body_vel, body_disp, susp_defl, tyre_defl, "
           "force, J), then its ride comfort and road holding (a_w, vdv, crest_factor, mtvv "
           "in m/s^2 and m/s^1.75, ISO 2631-1 Wk; tyre_load_static, tyre_load_dyn_rms in N, "
           "tyre_load_ratio, tyre_liftoff_fraction, susp_travel_used in m, "
           "susp_travel_ratio: docs/comfort.md); null where a value does not exist (the "
           "travel ratio without bump stops)")
STUDY_SCHEMA: dict = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": "https://github.com/onewheel-mj/onewheel-mj/docs/study.schema.json",
    "title": "onewheel-mj study document, version 1",
    "description": "The JSON every onewheel command writes (--json): the shared envelope. "
                   "Values in SI units (RMS body_acc in m/s^2, displacements in m, force in "
                   "N, J as the paper's); NaN and infinities are null. Commands add their own "
                   "keys beside these.",
    "type": "object",
    "required": ["schema", "version", "command", "spec", "seeds", "runs", "summary"],
    "properties": {
        "schema": {"type": "string", "pattern": "^onewheel-mj/[a-z_]+$"},
        "version": {"const": SCHEMA_VERSION},
        "command": {"type": "string"},
        "package_version": {"type": "string"},
        "spec": {"type": ["object", "null"],
                 "description": "the base run spec (RunSpec.to_dict()); runs differ from it "
                                "by their group, method and seed"},
        "seeds": {"type": "array", "items": {"type": "integer"}},
        "runs": {
            "type": "array",
            "description": "one entry per run (per seed): the values to redo any statistic",
            "items": {
                "type": "object",
                "required": ["group", "method", "seed", "values"],
                "properties": {
                    "group": {"type": "object",
                              "description": "what sets this run apart, e.g. "
                                             "{\"bandwidth\": 5.0} or {\"variant\": \"ode3\"}"},
                    "method": {"type": "string"},
                    "seed": {"type": ["integer", "null"]},
                    "values": {**_NUMBERS, "description": _VALUES},
                    "saturated": {"type": ["integer", "null"]},
                },
            },
        },
        "summary": {
            "type": "array",
            "description": "one entry per group and method: mean and sample standard "
                           "deviation over its runs (or its error)",
            "items": {
                "type": "object",
                "required": ["group", "method", "n"],
                "properties": {
                    "group": {"type": "object"},
                    "method": {"type": "string"},
                    "n": {"type": "integer"},
                    "mean": {**_NUMBERS, "description": "per key of the runs' values"},
                    "sd": {**_NUMBERS, "description": "per key of the runs' values"},
                    "error": {"type": "string"},
                },
            },
        },
        "errors": {"type": "array", "items": {"type": "string"}},
    },
}


def _package_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("onewheel-mj")
    except PackageNotFoundError:
        return "unknown"


def study_document(command: str, spec: dict | None, seeds: list[int], runs: list[dict],
                   summary: list[dict], **extra) -> dict:
    """The versioned envelope every command's JSON shares (:data:`STUDY_SCHEMA`).

    Parameters
    ----------
    command : str
        The subcommand (``"run"``, ``"reproduce"``, ``"fit"``...); ``schema`` becomes
        ``"onewheel-mj/<command>"``.
    spec : dict or None
        The base run spec, ``RunSpec.to_dict()``.
    seeds : list of int
        The seeds of the study.
    runs : list of dict
        One ``{"group": {...}, "method": str, "seed": int, "values": {key: number},
        "saturated": int}`` per run.
    summary : list of dict
        One ``{"group": {...}, "method": str, "n": int, "mean": {...}, "sd": {...}}`` (or
        ``"error": message``) per group and method.
    **extra
        The command's own keys, beside the envelope's (they may not replace them).

    Returns
    -------
    dict
        JSON-ready (write it with :func:`onewheel_mj.outputs.write_json`);
        :func:`check_study_document` passes.
    """
    doc = {"schema": SCHEMA_PREFIX + command, "version": SCHEMA_VERSION, "command": command,
           "package_version": _package_version(), "spec": spec, "seeds": [int(s) for s in seeds],
           "runs": runs, "summary": summary}
    clash = set(doc) & set(extra)
    if clash:
        raise ValueError(f"study_document: {sorted(clash)} belong to the envelope")
    doc.update(extra)
    return doc


_TYPES = {"object": dict, "array": list, "string": str, "integer": int,
          "number": (int, float), "null": type(None), "boolean": bool}


def _check(value, schema: dict, where: str, problems: list[str]) -> None:
    """A JSON Schema subset (type, const, required, properties, items,
    additionalProperties, pattern): enough for :data:`STUDY_SCHEMA`."""
    import re

    types = schema.get("type")
    if types is not None:
        names = [types] if isinstance(types, str) else types
        ok = any(isinstance(value, _TYPES[n]) and not (n in ("integer", "number")
                                                       and isinstance(value, bool))
                 for n in names)
        if not ok:
            problems.append(f"{where}: expected {'/'.join(names)}, got {type(value).__name__}")
            return
    if "const" in schema and value != schema["const"]:
        problems.append(f"{where}: expected {schema['const']!r}, got {value!r}")
    if "pattern" in schema and isinstance(value, str) and not re.search(schema["pattern"],
                                                                        value):
        problems.append(f"{where}: {value!r} does not match {schema['pattern']}")
    if isinstance(value, dict):
        for key in schema.get("required", []):
            if key not in value:
                problems.append(f"{where}: missing key {key!r}")
        props = schema.get("properties", {})
        for key, item in value.items():
            if key in props:
                _check(item, props[key], f"{where}.{key}", problems)
            elif isinstance(schema.get("additionalProperties"), dict):
                _check(item, schema["additionalProperties"], f"{where}.{key}", problems)
    if isinstance(value, list) and "items" in schema:
        for i, item in enumerate(value):
            _check(item, schema["items"], f"{where}[{i}]", problems)


def check_study_document(doc) -> None:
    """Raise ValueError listing what in ``doc`` does not follow :data:`STUDY_SCHEMA`."""
    problems: list[str] = []
    _check(doc, STUDY_SCHEMA, "$", problems)
    if problems:
        raise ValueError("not an onewheel-mj study document: " + "; ".join(problems[:5]))
