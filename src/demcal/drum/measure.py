"""Dynamic angle of repose in a drum turning about +y (axis through the origin of x and z).

Sign convention (MercuryDPM's CalibrationDrum): for omega > 0 the bottom of the drum moves
towards -x, so the bed is carried up on the -x side and its centre of mass lies at x < 0,
z < 0 relative to the axis. The AoR is the angle of the centre of mass from the lowest point,
atan2(-x_com, -z_com), which equals MercuryDPM's atan(x_com / z_com) in that quadrant and is
positive there; a bed lifted the other way (omega < 0) reads negative.
"""

from __future__ import annotations

import math

import numpy as np

from demcal.bulk.measure import (
    APEX_CUT,
    RIM_CUT,
    atan_degrees,
    line_fit,
    surface_profile,
    weighted_mean,
)


def aor_center_of_mass(positions: np.ndarray, masses: np.ndarray) -> float:
    """Primary dynamic AoR (degrees): atan2(-x_com, -z_com) of the mass-weighted centre.

    The centre of mass of a bed with a flat surface tilted by theta lies on the normal of the
    surface through the axis, at theta from the vertical, whatever the fill.

    >>> round(aor_center_of_mass(np.array([[-1.0, 0.0, -1.0]]), np.array([1.0])), 6)
    45.0
    """
    if len(masses) == 0:
        return 0.0
    # Sums and angles from math, not BLAS or numpy (bulk.measure: the same bits on every CPU).
    x_com, z_com = (weighted_mean(positions[:, c], masses) for c in (0, 2))
    return math.degrees(math.atan2(-x_com, -z_com))


def surface_fit(
    positions: np.ndarray, radii: np.ndarray, drum_radius: float, bin_width: float | None = None
) -> tuple[float, float] | None:
    """Line z = a + b x through the free surface over the middle of the bed: (a, b) in metres,
    or None.

    The free surface is the highest top z + r in bins of x (`bulk.measure.surface_profile`
    with x + R as its radial coordinate); only bins with centres within the middle
    [APEX_CUT, RIM_CUT] (20-80 %) of the bed's x extent enter the fit, away from where the
    surface meets the drum wall. Bin width: the mean diameter, at most R / 5.
    """
    if len(radii) == 0:
        return None
    if bin_width is None:
        bin_width = min(2.0 * math.fsum(radii) / len(radii), drum_radius / 5.0)
    shifted = np.column_stack(
        [positions[:, 0] + drum_radius, np.zeros(len(radii)), positions[:, 2]]
    )
    centres, top = surface_profile(shifted, radii, 2.0 * drum_radius, bin_width)
    if len(centres) < 3:
        return None
    lo, hi = centres.min(), centres.max()
    keep = (centres >= lo + APEX_CUT * (hi - lo)) & (centres <= lo + RIM_CUT * (hi - lo))
    if np.count_nonzero(keep) < 3:
        return None
    intercept, slope = line_fit(centres[keep] - drum_radius, top[keep])
    return float(intercept), float(slope)


def aor_surface(
    positions: np.ndarray, radii: np.ndarray, drum_radius: float, bin_width: float | None = None
) -> float | None:
    """Secondary dynamic AoR (degrees): atan(-b) of the surface line of `surface_fit`, with the
    primary one's sign (positive when the surface falls towards +x, the bed lifted at -x)."""
    fit = surface_fit(positions, radii, drum_radius, bin_width)
    return None if fit is None else atan_degrees(-fit[1])


def window_means(values: np.ndarray, size: int) -> np.ndarray:
    """Means of the successive complete windows of `size` samples."""
    n = len(values) // size
    return np.asarray(values[: n * size], dtype=float).reshape(n, size).mean(axis=1)


def steady_start(means: np.ndarray, tolerance: float) -> int | None:
    """First window k of the first pair (k, k + 1) of successive window means that differ by
    less than `tolerance`, or None.

    >>> steady_start(np.array([5.0, 20.0, 31.0, 30.8, 30.9]), 0.5)
    2
    """
    for k in range(len(means) - 1):
        if abs(means[k + 1] - means[k]) < tolerance:
            return k
    return None
