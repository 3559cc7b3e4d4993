"""Statistics of weighted samples shared by every method: quantiles of a GrainLearning
ensemble, of the reference-scale posterior's draws and of the design's expected posteriors are
the same definition, so their intervals compare."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def weighted_quantiles(
    values: np.ndarray, weights: np.ndarray | None, quantiles: Sequence[float]
) -> np.ndarray:
    """Quantiles of weighted samples: (len(quantiles),) for 1-d values, else (len(q), d).

    Points with zero weight are dropped; the sorted points sit at the cumulative-weight
    midpoints (c_i - w_i / 2) / sum(w) and the quantile is interpolated linearly between them
    (clamped to the smallest/largest point). With equal weights this is the Hazen quantile.

    >>> weighted_quantiles(np.array([1.0, 2.0, 3.0, 4.0]), None, [0.5, 0.125, 0.0]).tolist()
    [2.5, 1.0, 1.0]
    >>> weighted_quantiles(np.array([1.0, 2.0, 3.0]), np.array([0.0, 1.0, 3.0]), [0.5]).tolist()
    [2.75]
    """
    values = np.asarray(values, dtype=float)
    flat = values.ndim == 1
    values = values.reshape(len(values), -1)
    weights = np.ones(len(values)) if weights is None else np.asarray(weights, dtype=float)
    q = np.asarray(quantiles, dtype=float)
    if weights.shape != (len(values),) or np.any(weights < 0) or not np.any(weights > 0):
        raise ValueError("weights: one non-negative weight per value, not all zero")
    if np.any((q < 0) | (q > 1)):
        raise ValueError("quantiles must lie in [0, 1]")
    keep = weights > 0
    values, weights = values[keep], weights[keep] / weights[keep].sum()
    out = np.empty((len(q), values.shape[1]))
    for j in range(values.shape[1]):
        order = np.argsort(values[:, j], kind="stable")
        v, w = values[order, j], weights[order]
        out[:, j] = np.interp(q, np.cumsum(w) - 0.5 * w, v)
    return out[:, 0] if flat else out
