"""scipy's optimisers on the unit cube of the unknowns, stopped by the evaluation budget.

``de`` is :func:`scipy.optimize.differential_evolution`, vectorised: each generation is one
batch of candidates (one :func:`~onewheel_mj.experiments.batch.run_specs` call, so a
batched engine gets the whole population at once), its first population a Latin hypercube
over the bounds, which also spreads the evaluations for the profiles. ``nelder-mead`` is
:func:`scipy.optimize.minimize`'s bounded Nelder-Mead from a start point, for few unknowns
and a good start (``tune`` starts from the paper's parameters). Both are seeded: the same
call walks the same path (what resuming relies on, :mod:`.search`). ``cma`` is the
``cma`` package's CMA-ES (ask and tell, bounded to the unit cube, seeded): each generation
is one batch, and it needs fewer evaluations than DE for a smooth-ish misfit over several
unknowns (the ``fit`` extra installs it). No gradient-based polish: the objective of a
finite record is piecewise smooth at best.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize
from scipy.stats import qmc

from onewheel_mj.errors import ParameterError
from onewheel_mj.experiments.fit.ranges import Unknown
from onewheel_mj.experiments.fit.search import BudgetExhausted, Search

OPTIMIZERS = ("de", "nelder-mead", "cma")
DEFAULT_CMA_STEP = 0.3  # CMA-ES's initial step in units of the bounds, from the centre
FAILED = 1e12  # what CMA-ES is told for a failed candidate (it ranks, a finite number does)


def _candidates(unknowns: list[Unknown], units: np.ndarray) -> list[dict]:
    return [{u.name: u.value(x) for u, x in zip(unknowns, row, strict=True)} for row in units]


def population_size(n_unknowns: int, budget: int) -> int:
    """DE's population: 10 per unknown, at most a third of the budget, at least 5."""
    return max(5, min(10 * n_unknowns, budget // 3))


def minimise(search: Search, unknowns: list[Unknown], optimizer: str = "de",
             start: dict | None = None, seed: int = 0,
             cma_step: float = DEFAULT_CMA_STEP) -> None:
    """Run ``optimizer`` over ``unknowns`` through ``search`` until its budget is spent (or
    the optimiser converges); the result is ``search.best``. ``start`` (a value for every
    unknown) is CMA-ES's first mean (and its first evaluation, so that the search's best is
    never worse than where it started), Nelder-Mead's first vertex and the first member of
    DE's population; the middle of the bounds without it (DE: a Latin hypercube)."""
    if optimizer not in OPTIMIZERS:
        raise ParameterError(f"--optimizer {optimizer!r}; choose from {', '.join(OPTIMIZERS)}")
    n = len(unknowns)
    try:
        if optimizer == "cma":
            if start:  # CMA-ES samples around its mean, never the mean: run the start first
                search([{u.name: start[u.name] for u in unknowns}])
            _cma(search, unknowns, start, seed, cma_step)
        elif optimizer == "de":
            size = population_size(n, search.budget)
            init = qmc.LatinHypercube(d=n, seed=seed).random(size)
            if start:
                init[0] = [u.unit(start[u.name]) for u in unknowns]

            def batch(x):  # x: (n, S) in the unit cube
                return np.array(search(_candidates(unknowns, np.atleast_2d(x.T))))

            generations = -(-max(search.budget - size, 0) // size)  # ceil
            optimize.differential_evolution(
                batch, [(0.0, 1.0)] * n, init=init, vectorized=True, updating="deferred",
                maxiter=max(generations, 1), polish=False, tol=0.0, atol=0.0, rng=seed)
        else:
            x0 = np.array([u.unit(start[u.name]) if start else 0.5 for u in unknowns])
            simplex = [x0] + [np.where(np.arange(n) == i, x0 + (0.15 if x0[i] < 0.85
                                                                else -0.15), x0)
                              for i in range(n)]

            def one(x):
                return search(_candidates(unknowns, [x]))[0]

            optimize.minimize(one, x0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * n,
                              options={"initial_simplex": np.array(simplex),
                                       "maxfev": 10**6, "xatol": 1e-4, "fatol": 1e-9})
    except BudgetExhausted:
        pass
    except RuntimeError as exc:  # scipy's map wrapper wraps what the function raised
        if not isinstance(exc.__cause__, BudgetExhausted):
            raise


def check_optimizer(optimizer: str) -> None:
    """``optimizer`` is known and its package importable (``cma``: the fit extra), before
    any run: a ParameterError otherwise."""
    if optimizer not in OPTIMIZERS:
        raise ParameterError(f"--optimizer {optimizer!r}; choose from {', '.join(OPTIMIZERS)}")
    if optimizer == "cma":
        try:
            import cma  # noqa: F401
        except ImportError:
            raise ParameterError("--optimizer cma needs the cma package: "
                                 "pip install 'onewheel-mj[fit]'") from None


def cma_population(n_unknowns: int) -> int:
    """CMA-ES's population: its default 4 + 3 ln n, at least 8 (a batch worth running)."""
    return max(8, 4 + int(3 * math.log(max(n_unknowns, 1))))


def _cma(search: Search, unknowns: list[Unknown], start: dict | None, seed: int,
         step: float = DEFAULT_CMA_STEP) -> None:
    """CMA-ES on the unit cube from its centre (or ``start``), initial step ``step``, until
    the budget is spent. cma draws from numpy's global generator: it gets a state of its
    own, swapped in around each ask and tell, so that nothing else drawing from it (or not, when a
    resumed search answers from the memo) moves its path. cma cannot search one
    dimension: a second, ignored coordinate is added."""
    try:
        import cma
    except ImportError:
        raise ParameterError("--optimizer cma needs the cma package: "
                             "pip install 'onewheel-mj[fit]'") from None
    n = len(unknowns)
    x0 = [u.unit(start[u.name]) if start else 0.5 for u in unknowns] + [0.5] * (n == 1)
    options = {"bounds": [0.0, 1.0], "popsize": cma_population(n), "seed": seed + 1,
               "verbose": -9, "tolfun": 0.0, "tolfunhist": 0.0, "tolx": 1e-9,
               "maxfevals": 10**9}  # cma's seed 0 would mean "from the clock"
    own = _GlobalRandom()
    with own:
        es = cma.CMAEvolutionStrategy(x0, step, options)
    while True:
        with own:
            if es.stop():
                break
            xs = es.ask()
        scores = search(_candidates(unknowns, np.asarray(xs)[:, :n]))
        with own:
            es.tell(xs, [s if np.isfinite(s) else FAILED for s in scores])


class _GlobalRandom:
    """A state of numpy's global generator of its own: ``with`` it, the global generator is
    in that state, and leaves it as it was before."""

    def __init__(self) -> None:
        self.state = None
        self.outer = None

    def __enter__(self) -> None:
        self.outer = np.random.get_state()  # noqa: NPY002 (cma uses the global generator)
        if self.state is not None:
            np.random.set_state(self.state)  # noqa: NPY002

    def __exit__(self, *exc) -> None:
        self.state = np.random.get_state()  # noqa: NPY002
        np.random.set_state(self.outer)  # noqa: NPY002
