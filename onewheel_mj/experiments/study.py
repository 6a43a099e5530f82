"""The study skeleton: every study is a :class:`Study`, registered once by name.

A study has two steps:

- :meth:`Study.plan` makes every check (methods, options, each controller built once, the
  study's own inputs) and returns a plan, before any run: bad input fails there, as
  ParameterError (exit 2 on the command line).
- :meth:`Study.execute` runs the plan and returns a :class:`StudyResult`: the JSON-ready
  data, every run kept for a recording (``{group: {method: [RunResult per seed]}}``), and
  :meth:`StudyResult.to_document` (the ``--json`` document).

A study with :attr:`Study.resumable` set (reproduce, sweep, compare, montecarlo, freqresp)
takes ``execute(plan, ..., state=PATH)``: its finished runs are saved in that state file
after every batch and a run saved there is read back instead of run again
(:mod:`.resume`), so an interrupted study given the same state gives the same document
bit for bit; and a batch lost for good (its worker died on every retry) stops it with
:class:`~onewheel_mj.errors.StudyIncomplete`, whose document keeps every run that
finished, marked ``"incomplete"`` with the runs missing.

The registry (:func:`register`, :func:`get`, :func:`recognise`) is where the command line,
``onewheel plot`` and the Rerun study recorder find a study: its report, its document and
its figures are named by ``"module:function"`` (they live in :mod:`onewheel_mj.report`,
above this layer, and are imported only when used). A new study is one module here with a
``@register`` class, plus its command.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

from onewheel_mj.errors import StudyIncomplete, WorkerLost
from onewheel_mj.params import ParameterError
from onewheel_mj.spec import RunSpec


@dataclass
class StudyResult:
    """What a study's :meth:`Study.execute` returns.

    Attributes
    ----------
    study : Study
        The study that ran.
    data : dict
        The JSON-ready result (the command's own keys of its document).
    runs : dict
        ``{group: {method: [RunResult per seed]}}`` when the runs were kept (a recording),
        else empty; seeds in the order of :attr:`seeds`.
    seeds : list of int
        The seeds every method ran on.
    extras : dict
        What the figures and the Python API's dict need beyond ``data`` (series, every
        run; not JSON), under ``_``-prefixed keys.
    """

    study: Study
    data: dict
    runs: dict = field(default_factory=dict)
    seeds: list[int] = field(default_factory=list)
    extras: dict = field(default_factory=dict)

    @property
    def errors(self) -> list[str]:
        """The messages of the parts that failed (their runs diverged); the rest is kept."""
        return list(self.data.get("errors", []))

    def as_dict(self) -> dict:
        """``data`` with the ``extras`` beside it: the dict the study functions return."""
        return {**self.data, **self.extras}

    def to_document(self) -> dict:
        """The ``--json`` document (:func:`onewheel_mj.jsonio.study_document`'s envelope)."""
        return self.study.presentation("document")(self.data)

    def report(self) -> str:
        """The printed tables."""
        return self.study.presentation("report")(self.data)


class Study:
    """One kind of study. Subclasses set the class attributes and implement :meth:`plan`
    and :meth:`execute`; :func:`register` makes them known by :attr:`name`.

    Attributes
    ----------
    name : str
        The command and the document's schema suffix (``onewheel-mj/<name>``).
    report, document, figures : str
        ``"module:function"``: ``report(data) -> str``, ``document(data) -> dict``,
        ``figures(directory, data, fmt) -> list`` (from the JSON data alone: ``onewheel
        plot`` redraws them); ``figures`` may be ``""`` (no figures from the JSON).
    marker_keys : tuple of str
        Keys that, all present, mark a document of this study without a ``schema`` field
        (written before documents had one); empty: the schema alone.
    """

    name: ClassVar[str] = ""
    report: ClassVar[str] = ""
    document: ClassVar[str] = ""
    figures: ClassVar[str] = ""
    resumable: ClassVar[bool] = False  # execute(..., state=PATH) keeps its finished runs
    marker_keys: ClassVar[tuple[str, ...]] = ()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """A resumable subclass's own :meth:`execute` is wrapped to take ``state``."""
        super().__init_subclass__(**kwargs)
        if cls.resumable and "execute" in cls.__dict__:
            cls.execute = _resumable(cls.__dict__["execute"])

    def plan(self, spec: RunSpec | None = None, **inputs: Any) -> Any:
        """Every check, before any run; the checked inputs (a frozen dataclass)."""
        raise NotImplementedError

    def execute(self, plan: Any, progress=None, jobs: int = 1,
                keep_runs: bool = False) -> StudyResult:
        """The runs of ``plan``; every run kept in :attr:`StudyResult.runs` if
        ``keep_runs``. A :attr:`resumable` study also takes ``state`` (a path or None):
        the state file of its finished runs (module docstring)."""
        raise NotImplementedError

    def recognises(self, data: dict) -> bool:
        """Whether ``data`` (a ``--json`` output) is this study's."""
        if data.get("schema") == f"onewheel-mj/{self.name}":
            return True
        return bool(self.marker_keys) and all(key in data for key in self.marker_keys)

    def presentation(self, what: str) -> Callable:
        """The function named by :attr:`report`, :attr:`document` or :attr:`figures`."""
        target = getattr(self, what)
        if not target:
            raise ParameterError(f"the {self.name} study has no {what}")
        module, _, function = target.partition(":")
        return getattr(importlib.import_module(module), function)


_REGISTRY: dict[str, Study] = {}


def register(cls: type[Study]) -> type[Study]:
    """Class decorator: make the study known by its ``name`` (once)."""
    if not cls.name or cls.name in _REGISTRY:
        raise ValueError(f"study name {cls.name!r} is empty or registered twice")
    _REGISTRY[cls.name] = cls()
    return cls


def _load() -> None:
    """Import every module of :mod:`onewheel_mj.experiments` (their ``@register`` runs)."""
    import onewheel_mj.experiments as package

    for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
        importlib.import_module(info.name)


def studies() -> dict[str, Study]:
    """Every registered study by name."""
    _load()
    return dict(_REGISTRY)


def get(name: str) -> Study:
    """The study registered as ``name``."""
    if name not in _REGISTRY:
        _load()
    if name not in _REGISTRY:
        raise ParameterError(f"unknown study {name!r}; choose from {', '.join(studies())}")
    return _REGISTRY[name]


def recognise(data: dict) -> Study:
    """The study with figures that wrote ``data``; ParameterError naming them if none did
    (or if ``data`` is an incomplete study's document)."""
    if isinstance(data, dict) and data.get("incomplete"):
        missing = data["incomplete"].get("missing") if isinstance(data["incomplete"],
                                                                 dict) else None
        raise ParameterError(f"the JSON is an incomplete {data.get('command', 'study')} "
                             f"({len(missing) if isinstance(missing, list) else 'some'} "
                             f"run(s) missing): run the study again to finish it")
    drawn = {name: s for name, s in studies().items() if s.figures}
    for study in drawn.values():
        if study.recognises(data):
            return study
    names = list(drawn)
    raise ParameterError(f"the JSON is not a {', '.join(names[:-1])} or {names[-1]} result")


def as_written(data: dict) -> dict:
    """The document of a study whose data carries its own schema and version (fit, tune,
    montecarlo, freqresp): the data as it is."""
    return data


# ------------------------------------------------------------------ resumable studies

def _resumable(execute: Callable) -> Callable:
    """``execute`` inside a :func:`.resume.session` of its ``state`` file: a batch lost for
    good becomes :class:`~onewheel_mj.errors.StudyIncomplete` with the finished runs."""
    import functools

    @functools.wraps(execute)
    def wrapped(self: Study, plan: Any, progress=None, jobs: int = 1,
                keep_runs: bool = False, state=None) -> StudyResult:
        from onewheel_mj.experiments import resume

        with resume.session(state, self.name, plan) as session:
            try:
                return execute(self, plan, progress, jobs, keep_runs)
            except WorkerLost as exc:
                document = incomplete_document(self.name, plan, session, str(exc))
                raise StudyIncomplete(str(exc), document, exc.batch) from None

    return wrapped


def incomplete_document(name: str, plan: Any, session, reason: str) -> dict:
    """The study document of a study stopped by a lost batch: every run that finished (its
    label as the group), no summary, and ``"incomplete"``: why, and the runs missing."""
    from onewheel_mj.jsonio import study_document

    spec = getattr(plan, "spec", None)
    runs = [{"group": {"label": r["label"]}, "method": r["method"], "seed": r["seed"],
             "values": r["values"], "saturated": r["saturated"]} for r in session.finished]
    return study_document(name, spec.to_dict() if spec is not None else None,
                          list(getattr(plan, "seeds", []) or []), runs, [], incomplete={
                              "reason": reason, "finished": len(runs),
                              "missing": list(session.missing),
                              "note": "the study stopped at the lost batch; the runs after it "
                                      "were not started (run the command again: with its "
                                      "state file, only the missing runs run)"})


# ------------------------------------------------------------------ the shared set-up

def check_methods(spec: RunSpec, methods, options: dict | None,
                  reference: str | None = "A", build: bool = True) -> tuple[list[str], dict]:
    """The set-up every study shares, before any run: ``methods`` as a list (``reference``
    first when it is missing), each a registered name, a plug-in or ``module:Class``;
    ``options`` checked against what the methods take; with ``build``, every method's
    controller built once on ``spec``. Returns the methods and the options (``{}`` for
    None)."""
    from onewheel_mj.controllers import check_study_options, method_info
    from onewheel_mj.experiments.batch import for_method
    from onewheel_mj.runner import check

    methods = list(methods)
    if reference is not None and reference not in methods:
        methods = [reference, *methods]
    for m in methods:
        method_info(m)  # an unknown name first, before what the methods take
    options = options or {}
    check_study_options(methods, options)
    for m in methods if build else ():
        check(for_method(spec, m, options))
    return methods, options
