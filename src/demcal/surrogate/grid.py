"""Dense regular grids over the unit box, evaluated in chunks with bounded memory.

The grid has n values per parameter, u_i = i / (n - 1), i = 0..n-1, so n^4 points (30 -> 810,000,
38 -> 2,085,136). Point p (flat index, C order over the canonical parameters) is decoded by
index arithmetic per chunk; the full grid is never materialised. Of the predictions only what
candidate selection needs is kept: the `keep` points with the smallest |AoR_hat - target|
(ties broken by flat index, so the result does not depend on the chunk size), exact counts
within a ladder of tolerances, and the range of the predictions.

With several observables (a heap and a drum model) `predict` returns one column per observable
and `target` one value each; a point's error is then its largest deviation,
max_j |AoR_hat_j - target_j|, so the kept points are those nearest to meeting every target.

Parameters a prior fixes (`fixed`: {column: unit value}) are not gridded: the grid runs over the
other parameters (n^3 points with one fixed) and every point holds the fixed ones.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

N_PARAMETERS = 4


def grid_points(n: int, start: int, stop: int, fixed: dict[int, float] | None = None) -> np.ndarray:
    """Unit-box coordinates (stop - start, 4) of flat grid indices start..stop-1 (the grid over
    the columns not in `fixed`, which hold their unit values)."""
    return _decode(n, np.arange(start, stop, dtype=np.int64), fixed)


def _decode(n: int, flat: np.ndarray, fixed: dict[int, float] | None) -> np.ndarray:
    fixed = fixed or {}
    free = [j for j in range(N_PARAMETERS) if j not in fixed]
    digits = np.unravel_index(flat, (n,) * len(free))
    points = np.empty((len(flat), N_PARAMETERS), dtype=np.float64)
    for j, column in zip(free, digits, strict=True):
        points[:, j] = column.astype(np.float64) / (n - 1)
    for j, value in fixed.items():
        points[:, j] = value
    return points


@dataclass(frozen=True)
class GridResult:
    """What survives a grid evaluation: the best `keep` points and summary numbers."""

    n: int
    size: int
    index: np.ndarray  # flat indices of kept points, sorted by (|error|, index)
    predicted: np.ndarray  # their predicted AoR ((keep,), or (keep, m) for m observables)
    target: float | np.ndarray
    tolerances: np.ndarray  # tolerance ladder (degrees) ...
    counts: np.ndarray  # ... and the exact number of grid points within each
    pred_min: float | np.ndarray  # per observable when there are several
    pred_max: float | np.ndarray
    seconds: float
    fixed: dict[int, float] | None = None  # {column: unit value} of the fixed parameters

    @property
    def error(self) -> np.ndarray:
        return deviation(self.predicted, self.target)

    @property
    def complete_below(self) -> float:
        """Every grid point with |error| below this value is among the kept points."""
        return np.inf if len(self.index) == self.size else float(self.error[-1])

    def points(self) -> np.ndarray:
        """Unit-box coordinates of the kept points."""
        return _decode(self.n, self.index, self.fixed)

    def count_within(self, tolerance: float) -> int:
        """Exact count when `tolerance` is on the ladder, else the count among kept points."""
        hit = np.isclose(self.tolerances, tolerance, rtol=1e-12, atol=0.0)
        if hit.any():
            return int(self.counts[np.argmax(hit)])
        return int(np.count_nonzero(self.error <= tolerance))


def deviation(predicted: np.ndarray, target) -> np.ndarray:
    """|AoR_hat - target| per point; the largest over the observables when there are several."""
    error = np.abs(np.asarray(predicted, dtype=np.float64) - np.asarray(target, dtype=np.float64))
    return error if error.ndim == 1 else error.max(axis=1)


def _merge(index: np.ndarray, predicted: np.ndarray, target, keep: int):
    order = np.lexsort((index, deviation(predicted, target)))[:keep]
    return index[order], predicted[order]


def evaluate_grid(
    predict: Callable[[np.ndarray], np.ndarray],
    n: int,
    target: float | Sequence[float],
    *,
    tolerances: Sequence[float] = (),
    keep: int = 20_000,
    chunk: int = 65_536,
    fixed: dict[int, float] | None = None,
) -> GridResult:
    """Evaluate `predict` (unit inputs (p, 4) -> AoR (p,), or (p, m) against m targets) on the
    n^4 grid (n^(4 - k) with k parameters `fixed`: {column: unit value}), chunk by chunk.
    Memory is O(chunk + keep) whatever n is.
    """
    if n < 2:
        raise ValueError("a grid needs at least 2 values per parameter")
    start_time = time.perf_counter()
    fixed = dict(fixed) if fixed else None
    size = n ** (N_PARAMETERS - len(fixed or {}))
    ladder = np.asarray(sorted(tolerances), dtype=np.float64)
    counts = np.zeros(len(ladder), dtype=np.int64)
    observables = np.ndim(target)  # 0: one AoR per point, 1: one column per target
    shape = (0,) if observables == 0 else (0, len(target))
    kept_index = np.empty(0, dtype=np.int64)
    kept_predicted = np.empty(shape, dtype=np.float64)
    pred_min, pred_max = np.full(shape[1:], np.inf), np.full(shape[1:], -np.inf)
    for start in range(0, size, chunk):
        stop = min(start + chunk, size)
        predicted = np.asarray(predict(grid_points(n, start, stop, fixed)), dtype=np.float64)
        error = deviation(predicted, target)
        counts += (error[:, None] <= ladder[None, :]).sum(axis=0)
        pred_min = np.minimum(pred_min, predicted.min(axis=0))
        pred_max = np.maximum(pred_max, predicted.max(axis=0))
        # only points that can enter the kept set are merged
        if len(kept_index) == keep:
            may_enter = error <= deviation(kept_predicted[-1:], target)[0]
        else:
            may_enter = np.ones(len(error), dtype=bool)
        index = np.arange(start, stop, dtype=np.int64)[may_enter]
        kept_index, kept_predicted = _merge(
            np.concatenate([kept_index, index]),
            np.concatenate([kept_predicted, predicted[may_enter]]),
            target,
            keep,
        )
    single = observables == 0
    return GridResult(
        n,
        size,
        kept_index,
        kept_predicted,
        float(target) if single else np.asarray(target, dtype=np.float64),
        ladder,
        counts,
        float(pred_min) if single else pred_min,
        float(pred_max) if single else pred_max,
        time.perf_counter() - start_time,
        fixed,
    )
