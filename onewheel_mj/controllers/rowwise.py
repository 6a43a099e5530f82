"""Matrix-vector products row by row, in a fixed order: the same bits for one rig and a batch.

``x @ m.T`` through BLAS rounds differently for a vector, a 1-row and an n-row batch (the
kernel, its blocking and its use of fused multiply-adds depend on the shapes), so a
controller stepped over a batch would not give the numbers of the same rigs stepped one at
a time. :class:`RowMap` and :class:`RowDot` form the products elementwise and add them with
``np.add.accumulate`` along the last axis, which is sequential by definition
(``out[j] = out[j-1] + term[j]``): ``((t0 + t1) + t2) + ...`` for every row, whatever the
batch shape. This keeps BLAS, and its threads, out of the 10 ms loop, in three numpy calls.
"""

from __future__ import annotations

import functools
from types import ModuleType

import numpy as np


@functools.cache
def kernels() -> ModuleType:
    """:mod:`onewheel_mj.controllers.kernels`, the same arithmetic compiled, imported on first
    use (importing the controllers does not load numba)."""
    from onewheel_mj.controllers import kernels as module

    return module


def _joined(parts: tuple[np.ndarray, ...]) -> np.ndarray:
    return parts[0] if len(parts) == 1 else np.concatenate(parts, axis=-1)


class RowMap:
    """``y = x @ matrix.T`` over the last axis of ``x`` (any leading batch shape).

    Called with several arrays, their last axes are taken as one (``x = concatenate(parts,
    axis=-1)``).
    """

    def __init__(self, matrix: np.ndarray) -> None:
        self.matrix = np.atleast_2d(np.asarray(matrix, dtype=float)).copy()
        self.shape = self.matrix.shape

    def __call__(self, *parts: np.ndarray) -> np.ndarray:
        terms = _joined(parts)[..., None, :] * self.matrix  # (..., o, k), each product once
        return np.add.accumulate(terms, axis=-1)[..., -1]


class RowDot:
    """``y = x @ vector`` over the last axis of ``x`` (any leading batch shape); several
    arrays are taken as their concatenation along the last axis, as :class:`RowMap` takes
    them."""

    def __init__(self, vector: np.ndarray) -> None:
        self.vector = np.asarray(vector, dtype=float).reshape(-1).copy()

    def __call__(self, *parts: np.ndarray) -> np.ndarray:
        return np.add.accumulate(_joined(parts) * self.vector, axis=-1)[..., -1]
