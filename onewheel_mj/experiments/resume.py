"""A study's finished runs, kept: the state file that makes reproduce, sweep, compare,
montecarlo and freqresp resumable, and what a study keeps when a batch is lost for good.

Every run of a study goes through the one seed loop (:func:`.batch.run_specs`), and a run's
numbers depend on its spec alone (not on its batch, its worker or the executor). A
:class:`Session` (open for the length of one :meth:`.study.Study.execute`) therefore keys
each finished run by its spec: a resumed study runs its plan again from the start, every
run already in the state file is answered from it without running, and the study's
document is the one an uninterrupted run gives, bit for bit. The state is written after
every finished batch (as soon as it is seen, in any order), atomically
(:func:`onewheel_mj.outputs.open_output`), so Ctrl-C or a killed process loses at most the
batches in flight.

The file: a magic line, then length-prefixed frames; the first is the JSON of what the
study is (its name and plan: a state written for another study or plan is refused, exit
2), each further one a run (its key, then the pickled :class:`~onewheel_mj.runner.RunResult`
with its series, which the figures need). A new batch is appended to a copy of the file,
which then replaces it: the runs already saved are never held in memory, only indexed, and
they are read back one by one, through an unpickler that loads this package's and numpy's
classes only.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import io
import json
import pickle
import shutil
import struct
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from onewheel_mj.errors import ParameterError
from onewheel_mj.jsonio import _clean

MAGIC = b"onewheel-mj/study-state 1\n"
KIND = "onewheel-mj/study-state"
_LENGTH = struct.Struct("<Q")
_KEY_BYTES = 64  # a sha256 in hex


def spec_key(spec) -> str:
    """The run's key: the sha256 of its spec's JSON (``RunSpec.to_dict``, keys sorted)."""
    text = json.dumps(_clean(spec.to_dict()), sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def plain(obj):
    """``obj`` as JSON-ready data for a plan's fingerprint: a run spec as its ``to_dict``,
    a dataclass field by field, containers item by item, anything else by ``repr``."""
    if hasattr(obj, "to_dict") and callable(obj.to_dict):
        return _clean(obj.to_dict())
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple | set | frozenset):
        return [plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if obj is None or isinstance(obj, bool | int | float | str | np.generic):
        return _clean(obj)
    return repr(obj)


_NUMPY = ("numpy", "numpy.core.multiarray", "numpy._core.multiarray", "numpy.core.numeric",
          "numpy._core.numeric", "numpy.dtypes")
_BUILTINS = {"dict", "list", "tuple", "set", "frozenset", "float", "int", "complex", "str",
             "bytes", "bytearray", "bool", "slice", "range"}


class _Unpickler(pickle.Unpickler):
    """Loads this package's classes, numpy's arrays and the plain builtins; nothing else
    (a state file is data, not code)."""

    def find_class(self, module: str, name: str):
        if module == "builtins" and name in _BUILTINS:
            return super().find_class(module, name)
        if module in _NUMPY and (name in ("_reconstruct", "scalar", "_frombuffer")
                                 or name.endswith("DType") or name in ("ndarray", "dtype")):
            return super().find_class(module, name)
        if module.startswith("onewheel_mj."):
            found = super().find_class(module, name)
            if isinstance(found, type):
                return found
        raise pickle.UnpicklingError(f"{module}.{name} is not a run's record")


class RunStore:
    """The state file of one study: which runs are saved, and each one on demand.

    Parameters
    ----------
    path : str or Path
        The file (read if it exists and is not empty).
    config : dict
        What the study is (JSON-ready): a file written for another config is refused.
    """

    def __init__(self, path: str | Path, config: dict) -> None:
        self.path = Path(path)
        self.config = _clean(config)
        self.index: dict[str, tuple[int, int]] = {}  # key -> (offset, length) of the pickle
        self._header = MAGIC + _frame(json.dumps(
            {"schema": KIND, "version": 1, "config": self.config}, sort_keys=True).encode())
        if self.path.exists() and not self.path.is_file():
            raise ParameterError(f"--state {str(self.path)!r} is not a regular file")
        if self.path.exists() and self.path.stat().st_size:
            self._load()

    def _load(self) -> None:
        where = f"--state {str(self.path)!r}"
        try:
            with open(self.path, "rb") as f:
                if f.read(len(MAGIC)) != MAGIC:
                    raise ParameterError(f"{where} is not a {KIND} file")
                header = json.loads(_read_frame(f, where))
                saved = header.get("config") if isinstance(header, dict) else None
                if saved != self.config:
                    raise ParameterError(f"{where} was written for another study "
                                         f"({_differences(saved, self.config)}); use another "
                                         f"file or delete it")
                while (key := f.read(_KEY_BYTES)):
                    length = _read_length(f, where)
                    self.index[key.decode("ascii", "replace")] = (f.tell(), length)
                    f.seek(length, io.SEEK_CUR)
                if f.tell() != self.path.stat().st_size:
                    raise ParameterError(f"{where} is truncated")
        except OSError as exc:
            raise ParameterError(f"{where} cannot be read: {exc.strerror or exc}") from None
        except (ValueError, UnicodeDecodeError) as exc:
            if isinstance(exc, ParameterError):
                raise
            raise ParameterError(f"{where} cannot be read: {exc}") from None

    def get(self, key: str):
        """The saved RunResult of ``key``, or None."""
        if key not in self.index:
            return None
        offset, length = self.index[key]
        with open(self.path, "rb") as f:
            f.seek(offset)
            data = f.read(length)
        try:
            return _Unpickler(io.BytesIO(data)).load()
        except Exception as exc:  # a damaged record: a ParameterError naming the file
            raise ParameterError(f"--state {str(self.path)!r}: a saved run cannot be read "
                                 f"({exc}); delete the file") from None

    def add(self, runs: list[tuple[str, object]]) -> None:
        """Save ``(key, RunResult)`` pairs: the file so far with these appended, written
        atomically (a failed write keeps the previous file)."""
        from onewheel_mj.outputs import open_output

        fresh = [(k, pickle.dumps(r, protocol=pickle.HIGHEST_PROTOCOL)) for k, r in runs
                 if k not in self.index]
        if not fresh:
            return
        with open_output(self.path, "--state") as out:
            if self.index:
                with open(self.path, "rb") as old:
                    shutil.copyfileobj(old, out)
            else:
                out.write(self._header)
            position = out.tell()
            added = {}
            for key, data in fresh:
                out.write(key.encode("ascii") + _LENGTH.pack(len(data)))
                position += _KEY_BYTES + _LENGTH.size
                added[key] = (position, len(data))
                out.write(data)
                position += len(data)
        self.index.update(added)


def _frame(data: bytes) -> bytes:
    return _LENGTH.pack(len(data)) + data


def _read_length(f, where: str) -> int:
    raw = f.read(_LENGTH.size)
    if len(raw) != _LENGTH.size:
        raise ParameterError(f"{where} is truncated")
    return _LENGTH.unpack(raw)[0]


def _read_frame(f, where: str) -> bytes:
    length = _read_length(f, where)
    data = f.read(length)
    if len(data) != length:
        raise ParameterError(f"{where} is truncated")
    return data


def _differences(saved, config: dict) -> str:
    """Which of the study's fields differ from those ``saved`` (in a few words)."""
    if not isinstance(saved, dict):
        return "no study recorded"
    if saved.get("study") != config.get("study"):
        return f"the {saved.get('study')} study, not {config.get('study')}"
    old, new = saved.get("plan") or {}, config.get("plan") or {}
    if not (isinstance(old, dict) and isinstance(new, dict)):
        return "a different plan"
    differ = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
    return f"differs in: {', '.join(differ) or 'the plan'}"


@dataclasses.dataclass
class Session:
    """One study's execution: the state file (or None), every finished run seen (for an
    incomplete document) and the runs lost with a dead batch.

    Attributes
    ----------
    store : RunStore or None
        The state file.
    finished : list of dict
        ``{"label", "method", "seed", "values", "saturated"}`` per finished run, in the
        order they were seen.
    missing : list of dict
        ``{"label", "method", "seed"}`` per run that a lost batch held.
    replayed, ran : int
        Runs answered from the state file, and runs run in this process.
    """

    store: RunStore | None = None
    finished: list = dataclasses.field(default_factory=list)
    missing: list = dataclasses.field(default_factory=list)
    replayed: int = 0
    ran: int = 0

    def saved(self, specs: list) -> list:
        """The saved RunResult of each spec, or None where it is not saved."""
        if self.store is None:
            return [None] * len(specs)
        out = [self.store.get(spec_key(s)) for s in specs]
        for spec, result, in zip(specs, out, strict=True):
            if result is not None:
                result.spec = spec
        return out

    def batch_done(self, specs: list, labels: list[str], results: list,
                   replayed: bool = False) -> None:
        """A batch's runs finished (or were read back): note them, and save them."""
        for spec, label, result in zip(specs, labels, results, strict=True):
            self.finished.append({"label": label.strip(), "method": spec.method,
                                  "seed": spec.seed, "values": dict(result.rms),
                                  "saturated": result.saturated})
        if replayed:
            self.replayed += len(results)
            return
        self.ran += len(results)
        if self.store is not None:
            self.store.add([(spec_key(s), r) for s, r in zip(specs, results, strict=True)])

    def lost(self, specs: list, labels: list[str]) -> None:
        """The runs of a batch lost for good."""
        self.missing.extend({"label": label.strip(), "method": s.method, "seed": s.seed}
                            for s, label in zip(specs, labels, strict=True))


_current: list[Session] = []


def current() -> Session | None:
    """The session of the study executing now (None outside one)."""
    return _current[-1] if _current else None


@contextlib.contextmanager
def session(state: str | Path | None, study: str, plan) -> Iterator[Session]:
    """A :class:`Session` for the block: ``state`` (a path, or None for none) opened and
    checked against the study and its plan before any run."""
    store = None if state is None else RunStore(state, {"study": study, "plan": plain(plan)})
    active = Session(store)
    _current.append(active)
    try:
        yield active
    finally:
        _current.pop()
