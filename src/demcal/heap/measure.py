"""Angle-of-repose measures of a heap on a pedestal of radius R (top face at z = 0), from the
portable helpers of `bulk.measure` (the same bits on every CPU)."""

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


def aor_center_of_mass(positions: np.ndarray, masses: np.ndarray, radius: float) -> float:
    """Primary AoR (degrees): atan(4 z_com / R).

    A solid cone of base radius R and height h = R tan(theta) has its centre of mass at h / 4,
    so theta = atan(4 z_com / R) with z_com = sum m_i z_i / sum m_i.
    """
    if len(masses) == 0:
        return 0.0
    z_com = weighted_mean(positions[:, 2], masses)
    return atan_degrees(4.0 * max(z_com, 0.0) / radius)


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
