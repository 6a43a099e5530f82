"""Test controllers and readers shared by several test modules (imported as ``helpers``:
pytest puts this folder on sys.path)."""

import functools
import math

from onewheel_mj.experiments import verification

_agreement_run = functools.cache(verification.agreement_run)


def agreement_run(backend, method, timestep=5e-4, **model_kwargs):
    """:func:`onewheel_mj.experiments.verification.agreement_run`, cached (keyed on its
    arguments however they are passed): the physics tests and the check of the committed
    readings (tests/test_verification_numbers.py) share the runs in one session."""
    return _agreement_run(backend, method, timestep, **dict(sorted(model_kwargs.items())))


class NanAfter:
    """A controller whose output becomes NaN from ``t_bad`` on: its runs diverge then."""

    name = "nan"
    road_estimate = fuzzy_variable = math.nan

    def __init__(self, t_bad):
        self.t_bad = t_bad

    def reset(self):
        pass

    def step(self, reading):
        return math.nan if reading.time >= self.t_bad else 0.0


def read_back(path):
    """(entity paths of a Rerun recording, view queries and view names of its blueprint),
    read with rerun-sdk's RrdReader."""
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    entities = {c.entity_path for c in reader.store().stream()}
    queries, names = [], []
    for chunk in reader.store(store=reader.blueprints()[0]).stream():
        batch = chunk.to_record_batch()
        for column in batch.schema.names:
            if column.endswith("ViewContents:query"):
                queries += batch.column(column).to_pylist()
            if column.endswith("ViewBlueprint:display_name"):
                names += [n[0] for n in batch.column(column).to_pylist()]
    return entities, queries, names
