"""Matrix-vector products row by row, in a fixed order: the same bits for one rig and a batch.

``x @ m.T`` through BLAS rounds differently for a vector, a 1-row and an n-row batch (the
kernel, its blocking and its use of fused multiply-adds depend on the shapes), so a
controller stepped over a batch would not give the numbers of the same rigs stepped one at
a time. :class:`RowMap` and :class:`RowDot` compute the same sums as elementwise numpy
operations, term by term in column order, which round identically whatever the batch
shape (and keep BLAS, and its threads, out of the 10 ms loop).
"""

from __future__ import annotations

import numpy as np


class RowMap:
    """``y = x @ matrix.T`` over the last axis of ``x`` (any leading batch shape).

    Called with several arrays, their last axes are taken as one (``x = concatenate(parts,
    axis=-1)``) without building it.
    """

    def __init__(self, matrix: np.ndarray) -> None:
        m = np.atleast_2d(np.asarray(matrix, dtype=float))
        self.shape = m.shape
        self.columns = [np.ascontiguousarray(m[:, j]) for j in range(m.shape[1])]

    def __call__(self, *parts: np.ndarray) -> np.ndarray:
        columns = iter(self.columns)
        out = None
        for x in parts:
            for j in range(x.shape[-1]):
                term = x[..., j, None] * next(columns)
                out = term if out is None else out + term
        return out


class RowDot:
    """``y = x @ vector`` over the last axis of ``x`` (any leading batch shape); several
    arrays are taken as their concatenation along the last axis, as :class:`RowMap` takes
    them."""

    def __init__(self, vector: np.ndarray) -> None:
        self.vector = [float(v) for v in np.asarray(vector, dtype=float).reshape(-1)]

    def __call__(self, *parts: np.ndarray) -> np.ndarray:
        weights = iter(self.vector)
        out = None
        for x in parts:
            for j in range(x.shape[-1]):
                term = x[..., j] * next(weights)
                out = term if out is None else out + term
        return out
