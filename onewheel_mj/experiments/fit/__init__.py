"""Fitting the model to measured RMS tables (``onewheel fit``), and the pieces ``tune`` and
``montecarlo`` share: declared unknowns (:mod:`.ranges`), target tables (:mod:`.targets`),
the objective (:mod:`.objective`), the budgeted resumable search (:mod:`.search`), scipy's
optimisers on it (:mod:`.optimize`) and the uncertainty (:mod:`.uncertainty`)."""

from onewheel_mj.experiments.fit.study import fit

__all__ = ["fit"]
