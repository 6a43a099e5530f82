"""Budgeted, memoised, resumable evaluation of candidates: what ``fit`` and ``tune`` hand to
scipy's optimisers.

The optimisers are deterministic (seeded), and so is every evaluation (common random
numbers: the same seeds for every candidate). An interrupted search therefore resumes by
running the optimiser again from the start with the saved evaluations in the memo: the
optimiser walks the same path, every evaluation already saved is answered from the memo
without a run, and the search continues where it stopped. The state file is written
atomically after every evaluation (a batch of candidates evaluated together is saved after
the batch), so Ctrl-C loses at most the runs in flight.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

from onewheel_mj.errors import ParameterError
from onewheel_mj.jsonio import _clean
from onewheel_mj.outputs import write_json


class BudgetExhausted(Exception):
    """The evaluation budget is spent (the optimiser is stopped by it)."""


def _key(params: dict) -> str:
    return json.dumps(_clean(params), sort_keys=True)


class Search:
    """Evaluate candidates (dicts of unknown name -> value) through ``evaluate``, a function
    of a list of candidates returning one record (a JSON-ready dict) each.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(candidates) -> records``; called with every not-yet-evaluated candidate
        of a batch at once (so a batched engine gets the whole batch).
    score : callable
        ``score(record) -> float`` (lower is better; inf for a failed candidate).
    budget : int
        Total evaluations, saved ones included.
    config : dict
        What the search is (unknowns, seeds, spec...); a state file written for another
        config is refused.
    state : path or None
        The state file (resumed from if it exists).
    progress : callable or None
        Called with one line after each evaluation (with the best score so far).
    """

    def __init__(self, evaluate: Callable[[list[dict]], list[dict]],
                 score: Callable[[dict], float], budget: int, config: dict,
                 state: str | Path | None = None, progress=None, what: str = "misfit",
                 kind: str = "onewheel-mj/search-state", memo: dict | None = None) -> None:
        if not (isinstance(budget, int) and budget >= 1):
            raise ParameterError(f"--budget must be an integer >= 1, got {budget!r}")
        self.evaluate_batch = evaluate
        self.score = score
        self.budget = budget
        self.config = _clean(config)
        self.state = Path(state) if state else None
        self.progress = progress
        self.what = what
        self.kind = kind
        self.history: list[dict] = []
        self.memo: dict[str, dict] = {} if memo is None else memo  # shared by searches
        self.seen: dict[str, dict] = {}  # this search's records by candidate
        self.requests = 0
        self.replayed = 0  # evaluations answered from a saved state (or a shared memo)
        self.evaluated = 0  # evaluations run in this process
        if self.state:
            remember(self.memo, self.state, self.kind, self.config)

    def save(self) -> None:
        if self.state:
            write_json(self.state, {"schema": self.kind, "version": 1, "config": self.config,
                                    "history": list(self.memo.values())}, "--state")

    @property
    def best(self) -> dict | None:
        """The history's record of lowest score (None before any)."""
        finite = [r for r in self.history if math.isfinite(_score(r))]
        return min(finite, key=_score) if finite else None

    def __call__(self, candidates: list[dict]) -> list[float]:
        """The scores of ``candidates``; raises :class:`BudgetExhausted` when the budget is
        spent (the candidates evaluated before are kept).

        The budget counts distinct candidates: one asked for again (Nelder-Mead does) is
        answered from this search's history without a run and without using the budget.
        """
        self.requests += len(candidates)
        if self.requests > 50 * self.budget:  # an optimiser circling evaluated points
            raise BudgetExhausted
        keys = [_key(params) for params in candidates]
        new = list(dict.fromkeys(k for k in keys if k not in self.seen))
        room = self.budget - len(self.history)
        allowed = set(new[:max(room, 0)])
        run_now = [i for i, k in enumerate(keys) if k in allowed and k not in self.memo
                   and keys.index(k) == i]
        if run_now:
            fresh = self.evaluate_batch([candidates[i] for i in run_now])
            for i, record in zip(run_now, fresh, strict=True):
                self.memo[keys[i]] = {"params": candidates[i], **record}
            self.evaluated += len(run_now)
            self.save()
        scores = []
        for i, key in enumerate(keys):
            if key not in self.seen:
                if key not in allowed:
                    raise BudgetExhausted
                record = {**self.memo[key], "score": self.score(self.memo[key])}
                self.seen[key] = record
                self.history.append(record)
                saved = i not in run_now
                self.replayed += saved
                if self.progress:
                    best = self.best
                    self.progress(f"evaluation {len(self.history)}/{self.budget}"
                                  f"{' (saved)' if saved else ''}: {self.what} "
                                  f"{_score(record):.4g}, best so far "
                                  f"{_score(best) if best else math.inf:.4g}")
            scores.append(_score(self.seen[key]))
        return scores


def remember(memo: dict, state: str | Path, kind: str, config: dict) -> None:
    """Put the records of the state file ``state`` (:func:`saved_records`) into ``memo``,
    by candidate."""
    for record in saved_records(state, kind, config):
        memo[_key(record["params"])] = record


def saved_records(state: str | Path, kind: str, config: dict,
                  unknown: tuple[str, ...] = ()) -> list[dict]:
    """The records of the state file ``state`` (none if it does not exist), checked before
    any run: a ParameterError naming the file unless it is readable JSON of ``kind`` with a
    list of records that each have their ``params``, written for ``config`` (its keys in
    ``unknown`` aside: not known yet, checked later)."""
    path, where = Path(state), f"--state {str(state)!r}"
    if not path.exists():
        return []
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{where} cannot be read: {exc}") from None
    if not isinstance(data, dict) or data.get("schema") != kind:
        raise ParameterError(f"{where} is not a {kind} file")
    history = data.get("history", [])
    if not isinstance(history, list):
        raise ParameterError(f"{where}: its history is not a list of evaluations")
    for i, record in enumerate(history, start=1):
        if not (isinstance(record, dict) and isinstance(record.get("params"), dict)):
            raise ParameterError(f"{where}: evaluation {i} has no params (a dict of the "
                                 f"unknowns' values)")
    config = _clean(config)
    saved = data.get("config") if isinstance(data.get("config"), dict) else {}
    differ = sorted(k for k in set(saved) | set(config)
                    if saved.get(k) != config.get(k) and k not in unknown)
    if differ or not isinstance(data.get("config"), dict):
        raise ParameterError(f"{where} was written for another search (differs in: "
                             f"{', '.join(differ)}); use another file")
    return history


def _score(record: dict) -> float:
    """A record's score; a failed candidate's (saved as null) is infinite."""
    score = record.get("score")
    return math.inf if score is None else float(score)
