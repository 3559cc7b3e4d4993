"""Measure helpers every test's AoR uses, the same bits on every CPU.

Every sum is `math.fsum` (correctly rounded, so independent of summation order) and every
angle comes from `math`: numpy's vectorised trigonometry, its power and BLAS (`@`, `polyfit`)
pick CPU-specific code paths that round differently, and the results must be the same bits on
every x86-64-v3 CPU (docs/benchmarks.md, "Portable numerics").
"""

from __future__ import annotations

import math

import numpy as np

#: A surface fit uses the bins with centres in the middle [APEX_CUT, RIM_CUT] of the surface's
#: extent (the heap: of the pedestal radius, away from the rounded apex and the rim; the drum:
#: of the bed's width, away from the drum wall).
APEX_CUT = 0.2
RIM_CUT = 0.8


def weighted_mean(values: np.ndarray, weights: np.ndarray) -> float:
    """sum w x / sum w, both sums correctly rounded."""
    return math.fsum(np.asarray(weights) * np.asarray(values)) / math.fsum(weights)


def atan_degrees(x: float) -> float:
    """atan(x) in degrees (libm, not numpy's CPU-dispatched arctan)."""
    return math.degrees(math.atan(x))


def line_fit(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Least-squares line y = a + b x: (a, b), from correctly rounded sums (no BLAS)."""
    x_mean, y_mean = math.fsum(x) / len(x), math.fsum(y) / len(y)
    dx, dy = np.asarray(x) - x_mean, np.asarray(y) - y_mean
    slope = math.fsum(dx * dy) / math.fsum(dx * dx)
    return y_mean - slope * x_mean, slope


def surface_profile(
    positions: np.ndarray, radii: np.ndarray, radius: float, bin_width: float
) -> tuple[np.ndarray, np.ndarray]:
    """Free surface: per radial bin of width bin_width over [0, R], the highest top z + r.

    Returns (bin centres, heights); empty bins are left out.
    """
    rho = np.sqrt(positions[:, 0] * positions[:, 0] + positions[:, 1] * positions[:, 1])
    n_bins = max(1, int(np.ceil(radius / bin_width)))
    edges = np.linspace(0.0, radius, n_bins + 1)
    index = np.clip(np.digitize(rho, edges) - 1, 0, n_bins - 1)
    top = np.full(n_bins, -np.inf)
    np.maximum.at(top, index, positions[:, 2] + radii)
    centres = 0.5 * (edges[:-1] + edges[1:])
    filled = np.isfinite(top)
    return centres[filled], top[filled]
