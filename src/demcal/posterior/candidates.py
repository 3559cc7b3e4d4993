"""Validation candidates spread along the posterior's high-density region, and a family's extent.

A posterior of one AoR is a ridge: the best single point says nothing about how far the
solutions reach. The candidates are taken along its long directions instead: the draws are
standardised by the box, their principal components found, and the range of the projections
on the first component (its 5-95 % part) cut into k equal slices, or, when the second component
carries more than `SECOND_PC` of the variance, into a grid over the first two. Each slice gives
the draw nearest its median (a draw of the posterior, so a plausible combination); a slice
without draws leaves its place to the draw farthest from those already chosen.
"""

from __future__ import annotations

import numpy as np
from sklearn.decomposition import PCA

from demcal.parameters import PARAMETERS

SECOND_PC = 0.30
RANGE = (5.0, 95.0)


def _unit(points, box):
    lo, hi = (np.asarray(b, dtype=float) for b in box)
    return (np.asarray(points, dtype=float) - lo) / np.where(hi > lo, hi - lo, 1.0)


def _cells(z: np.ndarray, n: int) -> np.ndarray:
    """Cell index 0..n-1 of each projection in n equal slices of its 5-95 % range, -1 outside."""
    a, b = np.percentile(z, RANGE)
    cell = np.floor((z - a) / max(b - a, 1e-12) * n).astype(int)
    cell[(z < a) | (z > b)] = -1
    return np.minimum(cell, n - 1)


def spread_candidates(draws, box, k: int, rng_seed: int = 0) -> np.ndarray:
    """k distinct draws (k, d) spread over the draws' long directions; box = (lo, hi)."""
    draws = np.asarray(draws, dtype=float)
    if len(np.unique(draws, axis=0)) <= k:
        return np.unique(draws, axis=0)
    # resampled draws repeat the heavy points, so their medians are weighted medians; the
    # shuffle only makes ties resolve reproducibly
    draws = draws[np.random.default_rng(rng_seed).permutation(len(draws))]
    u = _unit(draws, box)
    pca = PCA(n_components=min(2, u.shape[1]), random_state=rng_seed).fit(u)
    z = pca.transform(u)
    if len(pca.explained_variance_ratio_) > 1 and pca.explained_variance_ratio_[1] > SECOND_PC:
        # a grid of n1 x n2 slices, n1 / n2 as the spreads of the two components
        ratio = np.sqrt(pca.explained_variance_[0] / pca.explained_variance_[1])
        n1 = max(1, int(round(np.sqrt(k * ratio))))
        n2 = int(np.ceil(k / n1))
        c1, c2 = _cells(z[:, 0], n1), _cells(z[:, 1], n2)
        cell = np.where((c1 >= 0) & (c2 >= 0), c1 * n2 + c2, -1)
    else:
        cell = _cells(z[:, 0], k)
    chosen, counts = [], []
    for c in np.unique(cell[cell >= 0]):
        members = np.flatnonzero(cell == c)
        centre = np.median(u[members], axis=0)
        chosen.append(members[np.argmin(((u[members] - centre) ** 2).sum(axis=1))])
        counts.append(len(members))
    # more cells than k (a grid): keep the most populated ones, i.e. the densest
    chosen = [chosen[i] for i in np.argsort(counts, kind="stable")[::-1][:k]]
    if not chosen:  # a few draws, none inside the slices' 5-95 % range: the most central one
        chosen.append(int(np.argmin(((u - np.median(u, axis=0)) ** 2).sum(axis=1))))
    while len(chosen) < k:  # empty slices: the draw farthest from the chosen ones
        d2 = ((u[:, None, :] - u[chosen][None, :, :]) ** 2).sum(-1).min(axis=1)
        chosen.append(int(np.argmax(d2)))
    return draws[np.array(chosen)[np.argsort(z[chosen, 0])]]  # ordered along the ridge


def extent(points, box, names=PARAMETERS) -> dict[str, dict[str, float]]:
    """Per parameter: min, max and (max - min) / box width of `points` (a validated family),
    to set beside the posterior's width90_fraction."""
    points = np.asarray(points, dtype=float)
    lo, hi = (np.asarray(b, dtype=float) for b in box)
    width = np.where(hi > lo, hi - lo, 1.0)
    low, high = points.min(axis=0), points.max(axis=0)
    return {
        n: {
            "min": float(low[j]),
            "max": float(high[j]),
            "fraction": float((high - low)[j] / width[j]),
        }
        for j, n in enumerate(names)
    }
