"""The branches of the current solution set: segments of its ridge, found by clustering.

One AoR leaves a ridge (a surface of equally good parameter sets), and the question a second
test answers is *where on the ridge* the material sits: high sliding and low rolling friction,
or the reverse. The branches are therefore cut along the ridge, not across it:

1. the posterior's points are mapped to the unit box and restricted to the parameters the
   current measurements respond to (`responsive`; an inert parameter is uniform in the
   posterior and would otherwise be the longest direction, splitting the set along something
   no test has seen);
2. the ridge's direction is the first principal component of their weighted covariance;
3. the projections on it are clustered by a weighted 1-D k-means (Lloyd's iterations from the
   weighted (j + 1/2) / k quantiles): two separate modes are cut at the gap between them, a
   continuous ridge into k segments of similar spread.

A point's branch is the cluster of its projection; a branch's mass is the posterior weight on
its points.
"""

from __future__ import annotations

import numpy as np

from demcal.stats import weighted_quantiles

MAX_ITERATIONS = 200


def unit(points, lo, hi) -> np.ndarray:
    """Points mapped to the unit box [lo, hi] (a parameter with hi == lo stays at 0)."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    return (np.asarray(points, dtype=float) - lo) / np.where(hi > lo, hi - lo, 1.0)


def ridge_direction(u: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """The unit eigenvector of the largest eigenvalue of the weighted covariance of u, its
    largest component made positive (so the same points give the same direction)."""
    cov = np.atleast_2d(np.cov(u, rowvar=False, aweights=weights))
    _, vectors = np.linalg.eigh(cov)
    v = vectors[:, -1]
    return v if v[np.argmax(np.abs(v))] > 0 else -v


def kmeans_1d(z: np.ndarray, weights: np.ndarray, k: int) -> np.ndarray:
    """Sorted cluster centres of a weighted 1-D k-means of z (Lloyd, deterministic start)."""
    centres = weighted_quantiles(z, weights, (np.arange(k) + 0.5) / k)
    for _ in range(MAX_ITERATIONS):
        labels = assign(z, centres)
        mass = np.bincount(labels, weights, minlength=k)
        sums = np.bincount(labels, weights * z, minlength=k)
        new = np.where(mass > 0, sums / np.where(mass > 0, mass, 1.0), centres)
        new = np.sort(new)
        if np.allclose(new, centres, rtol=0, atol=1e-12):
            break
        centres = new
    return centres


def assign(z: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """Index of the nearest of the sorted `centres` for each z (cuts at the midpoints)."""
    return np.searchsorted(0.5 * (centres[1:] + centres[:-1]), z).astype(int)


def find_branches(points, weights, lo, hi, responsive, k: int, names) -> tuple[np.ndarray, dict]:
    """Branch label (0..k-1, ordered along the ridge) per point, and a description: the
    parameters used, the ridge direction, the centres and cuts along it, each branch's mass
    and its weighted median per parameter."""
    weights = np.asarray(weights, dtype=float) / np.sum(weights)
    responsive = np.asarray(responsive, dtype=bool)
    if not responsive.any():  # nothing responds: the ridge is the whole box
        responsive = np.ones_like(responsive)
    u = unit(points, lo, hi)
    direction = ridge_direction(u[:, responsive], weights)
    z = u[:, responsive] @ direction
    centres = kmeans_1d(z, weights, k)
    labels = assign(z, centres)
    mass = np.bincount(labels, weights, minlength=k)
    medians = [
        weighted_quantiles(points[labels == b], weights[labels == b], [0.5])[0]
        if mass[b] > 0
        else np.full(points.shape[1], np.nan)
        for b in range(k)
    ]
    used = [n for n, r in zip(names, responsive, strict=True) if r]
    info = {
        "method": "weighted 1-D k-means of the projections on the first principal component "
        "(unit box) of the responsive parameters",
        "parameters": used,
        "direction": {n: float(c) for n, c in zip(used, direction, strict=True)},
        "centres": centres.tolist(),
        "cuts": (0.5 * (centres[1:] + centres[:-1])).tolist(),
        "branches": [
            {
                "mass": float(mass[b]),
                "median": {n: float(v) for n, v in zip(names, medians[b], strict=True)},
            }
            for b in range(k)
        ],
    }
    return labels, info
