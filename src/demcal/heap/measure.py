"""Angle-of-repose measures of a heap on a pedestal of radius R (top face at z = 0).

Every sum is `math.fsum` (correctly rounded, so independent of summation order) and every
angle comes from `math`: numpy's vectorised trigonometry, its power and BLAS (`@`, `polyfit`)
pick CPU-specific code paths that round differently, and the results must be the same bits on
every x86-64-v3 CPU (docs/benchmarks.md, "Portable numerics").
"""

from __future__ import annotations

import math

import numpy as np

#: The profile fit uses radial bins with centres in [APEX_CUT R, RIM_CUT R].
APEX_CUT = 0.2
RIM_CUT = 0.8


def aor_center_of_mass(positions: np.ndarray, masses: np.ndarray, radius: float) -> float:
    """Primary AoR (degrees): atan(4 z_com / R).

    A solid cone of base radius R and height h = R tan(theta) has its centre of mass at h / 4,
    so theta = atan(4 z_com / R) with z_com = sum m_i z_i / sum m_i.
    """
    if len(masses) == 0:
        return 0.0
    z_com = weighted_mean(positions[:, 2], masses)
    return atan_degrees(4.0 * max(z_com, 0.0) / radius)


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


def profile_fit(
    positions: np.ndarray, radii: np.ndarray, radius: float, bin_width: float | None = None
) -> tuple[float, float] | None:
    """Straight line z = a + b rho through the free surface: (a, b) in metres, or None.

    Bins of width `bin_width` (default: the mean diameter, at most R / 10 so that small heaps
    still have enough bins); only bins with centres between APEX_CUT R and RIM_CUT R enter the
    least-squares fit, excluding the rounded apex and the rim. None when fewer than three bins
    are left.
    """
    if len(radii) == 0:
        return None
    if bin_width is None:
        bin_width = min(2.0 * math.fsum(radii) / len(radii), radius / 10.0)
    centres, top = surface_profile(positions, radii, radius, bin_width)
    keep = (centres >= APEX_CUT * radius) & (centres <= RIM_CUT * radius)
    if np.count_nonzero(keep) < 3:
        return None
    intercept, slope = line_fit(centres[keep], top[keep])
    return float(intercept), float(slope)


def aor_profile(
    positions: np.ndarray, radii: np.ndarray, radius: float, bin_width: float | None = None
) -> float | None:
    """Secondary AoR (degrees): atan(|b|) of the surface line of `profile_fit`."""
    fit = profile_fit(positions, radii, radius, bin_width)
    return None if fit is None else atan_degrees(abs(fit[1]))
