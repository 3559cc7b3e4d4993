"""Dynamic angle of repose in a drum turning about +y (axis through the origin of x and z).

Sign convention (MercuryDPM's CalibrationDrum): for omega > 0 the bottom of the drum moves
towards -x, so the bed is carried up on the -x side and its centre of mass lies at x < 0,
z < 0 relative to the axis. The AoR is the angle of the centre of mass from the lowest point,
atan2(-x_com, -z_com), which equals MercuryDPM's atan(x_com / z_com) in that quadrant and is
positive there; a bed lifted the other way (omega < 0) reads negative.

Three measures of one frame: the centre-of-mass angle (`aor_center_of_mass`, primary), the
slope of the bed's top profile (`aor_profile`, the highest particle top per bin of x) and the
slope of the free surface through the drum's centre as a lab's drum measures it
(`aor_surface`: the height where the solid fraction falls to half of the bed's, per column of
x, fitted by a line over a band around the centre). docs/drum_test.md, "Measures".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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


def profile_fit(
    positions: np.ndarray, radii: np.ndarray, drum_radius: float, bin_width: float | None = None
) -> tuple[float, float] | None:
    """Line z = a + b x through the bed's top profile over the middle of the bed: (a, b) in
    metres, or None.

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


def aor_profile(
    positions: np.ndarray, radii: np.ndarray, drum_radius: float, bin_width: float | None = None
) -> float | None:
    """Secondary dynamic AoR (degrees): atan(-b) of the profile line of `profile_fit`, with the
    primary one's sign (positive when the surface falls towards +x, the bed lifted at -x)."""
    fit = profile_fit(positions, radii, drum_radius, bin_width)
    return None if fit is None else atan_degrees(-fit[1])


#: The surface measure's threshold: the interface is where the solid fraction falls to this
#: fraction of the bed's own solid fraction (half: the edge a camera sees between bed and air).
INTERFACE_LEVEL = 0.5
#: A column's interface counts only with at least this many mean diameters of bed below it and
#: of space above it, to the drum wall: a layer of one or two particles has no surface to speak
#: of, and where the bed reaches the wall above, the fraction falls only in the wall's layer.
WALL_CLEARANCE = 2.0


@dataclass(frozen=True)
class SurfaceFit:
    """The free surface of one frame (`aor_surface`): its AoR in degrees (NaN when there is no
    surface, `reason` says why), the fitted line z = intercept + slope x (metres, the axis at
    the origin), how many interface points entered the fit out of the band's columns, and the
    bed's solid fraction the threshold was taken from."""

    angle: float
    intercept: float
    slope: float
    points: int
    columns: int
    bed_fraction: float
    reason: str = ""

    @classmethod
    def none(cls, reason: str, columns: int = 0, bed_fraction: float = math.nan) -> SurfaceFit:
        nan = math.nan
        return cls(nan, nan, nan, 0, columns, bed_fraction, reason)


def _slab_fractions(centre: np.ndarray, radius: np.ndarray, lower: np.ndarray, width: float):
    """Fraction of each sphere's volume between lower + k width and lower + (k + 1) width for
    k = 0 .. K - 1 (N x K): F(u) = (2 + 3u - u^3) / 4 is the volume below u radii of the
    centre, exactly (no power or BLAS: the same bits on every CPU)."""
    k = np.arange(int(math.ceil(2.0 * float(radius.max()) / width)) + 2)
    edges = lower[:, None] + width * k[None, :]
    u = np.clip((edges - centre[:, None]) / radius[:, None], -1.0, 1.0)
    below = 0.25 * (2.0 + u * (3.0 - u * u))
    return below[:, 1:] - below[:, :-1]


def solid_fraction_grid(
    positions: np.ndarray,
    radii: np.ndarray,
    drum_radius: float,
    drum_depth: float,
    bin_width: float,
    bin_height: float,
):
    """Solid fraction of the drum's cross-section (x-z) in cells of bin_width x bin_height over
    the square [-R, R]^2 (columns along x, rows along z; sizes rounded down to fit 2R evenly).

    Each sphere's volume is shared among the cells by the exact fraction of it in each column's
    slab of x times that in each row's slab of z (so the cells hold every sphere's whole volume
    and a sphere cut by a cell edge is split smoothly); fraction = volume / (cell area x drum
    depth). Returns (column edges, row edges, fraction (columns x rows), inside: cells that lie
    wholly inside the drum). Cell sums add in particle order (`np.bincount`: one code path on
    every CPU).
    """
    n_x = max(1, int(math.ceil(2.0 * drum_radius / bin_width)))
    n_z = max(1, int(math.ceil(2.0 * drum_radius / bin_height)))
    w, h = 2.0 * drum_radius / n_x, 2.0 * drum_radius / n_z
    x_edges = -drum_radius + w * np.arange(n_x + 1)
    z_edges = -drum_radius + h * np.arange(n_z + 1)
    corner_x = np.maximum(x_edges[:-1] * x_edges[:-1], x_edges[1:] * x_edges[1:])
    corner_z = np.maximum(z_edges[:-1] * z_edges[:-1], z_edges[1:] * z_edges[1:])
    inside = corner_x[:, None] + corner_z[None, :] <= drum_radius * drum_radius
    volume = np.zeros(n_x * n_z)
    if len(radii):
        x, z = positions[:, 0], positions[:, 2]
        r = np.asarray(radii, dtype=float)
        first_x = np.floor((x - r + drum_radius) / w)
        first_z = np.floor((z - r + drum_radius) / h)
        fx = _slab_fractions(x, r, -drum_radius + w * first_x, w)
        fz = _slab_fractions(z, r, -drum_radius + h * first_z, h)
        column = first_x[:, None] + np.arange(fx.shape[1])[None, :]
        row = first_z[:, None] + np.arange(fz.shape[1])[None, :]
        sphere = (4.0 / 3.0) * math.pi * r * r * r
        share = sphere[:, None, None] * fx[:, :, None] * fz[:, None, :]
        cell = column[:, :, None] * n_z + row[:, None, :]
        valid = (column[:, :, None] >= 0) & (column[:, :, None] < n_x) & (share > 0.0)
        valid &= (row[:, None, :] >= 0) & (row[:, None, :] < n_z)
        volume = np.bincount(
            cell[valid].astype(np.int64), weights=share[valid], minlength=n_x * n_z
        )
    fraction = volume.reshape(n_x, n_z) / (w * h * drum_depth)
    return x_edges, z_edges, fraction, inside


def interface_heights(
    fraction: np.ndarray, inside: np.ndarray, z_edges: np.ndarray, threshold: float
) -> np.ndarray:
    """Per column, the height where the solid fraction falls through `threshold` for the last
    time: between the highest cell inside the drum at or above the threshold and the cell above
    it, interpolated linearly between their centres; NaN where a column has no such cell or it
    is the column's top cell inside the drum (empty, or dense up to the drum wall)."""
    centres = 0.5 * (z_edges[:-1] + z_edges[1:])
    out = np.full(fraction.shape[0], np.nan)
    dense = (fraction >= threshold) & inside
    for j in np.flatnonzero(dense.any(axis=1)):
        k = int(np.flatnonzero(dense[j])[-1])
        if k + 1 >= fraction.shape[1] or not inside[j, k + 1]:
            continue
        below, above = float(fraction[j, k]), float(fraction[j, k + 1])
        step = (below - threshold) / (below - above)
        out[j] = float(centres[k]) + step * float(centres[k + 1] - centres[k])
    return out


def surface_interface(
    positions: np.ndarray,
    radii: np.ndarray,
    drum_radius: float,
    drum_depth: float,
    bin_width: float | None = None,
):
    """The free surface of one frame as interface points: (column centres x, interface heights
    z with NaN where a column has none, the bed's solid fraction, the column width).

    Grid: columns of the mean diameter (at most R / 5, the profile measure's bins) and rows of
    half that (`solid_fraction_grid`). The bed's solid fraction is the median over the cells
    inside the drum that hold any solid; the threshold is INTERFACE_LEVEL (half) of it
    (`interface_heights`). A column's point is dropped when it lies within WALL_CLEARANCE mean
    diameters of the drum wall below or above it.
    """
    mean_diameter = 2.0 * math.fsum(radii) / len(radii)
    if bin_width is None:
        bin_width = min(mean_diameter, drum_radius / 5.0)
    x_edges, z_edges, fraction, inside = solid_fraction_grid(
        positions, radii, drum_radius, drum_depth, bin_width, 0.5 * bin_width
    )
    x = 0.5 * (x_edges[:-1] + x_edges[1:])
    held = fraction[inside & (fraction > 0.0)]
    if len(held) == 0:
        return x, np.full(len(x), np.nan), math.nan, float(x_edges[1] - x_edges[0])
    bed = float(np.median(held))
    z = interface_heights(fraction, inside, z_edges, INTERFACE_LEVEL * bed)
    wall = np.sqrt(np.maximum(drum_radius * drum_radius - x * x, 0.0))
    z[np.minimum(z + wall, wall - z) < WALL_CLEARANCE * mean_diameter] = np.nan
    return x, z, bed, float(x_edges[1] - x_edges[0])


def aor_surface(
    positions: np.ndarray,
    radii: np.ndarray,
    drum_radius: float,
    drum_depth: float,
    band: float = 0.5,
    bin_width: float | None = None,
) -> SurfaceFit:
    """Dynamic AoR of the free surface through the drum's centre, as a lab's drum measures it
    (GranuTools' GranuDrum: the slope of the bed-air interface at the centre).

    The interface points of `surface_interface` in the columns whose centres lie within the
    band |x| <= band x R (band: the fraction of the drum diameter, centred on the axis), a
    least-squares line z = a + b x through them (`bulk.measure.line_fit`), AoR = atan(-b) with
    the primary measure's sign. No surface (NaN, with the reason): an empty drum, a band of
    fewer than 3 columns, or interface points in fewer than max(3, half) of the band's columns.
    """
    if len(radii) == 0:
        return SurfaceFit.none("empty drum: no particles")
    x, z, bed, width = surface_interface(positions, radii, drum_radius, drum_depth, bin_width)
    in_band = np.abs(x) <= band * drum_radius + 1e-12 * drum_radius
    columns = int(np.count_nonzero(in_band))
    if columns < 3:
        return SurfaceFit.none(
            f"the band |x| <= {band:g} R holds {columns} columns of {width:.3g} m (3 needed)",
            columns,
            bed,
        )
    found = in_band & np.isfinite(z)
    points = int(np.count_nonzero(found))
    needed = max(3, math.ceil(columns / 2))
    if points < needed:
        return SurfaceFit.none(
            f"no free surface in the band |x| <= {band:g} R: an interface in {points} of its "
            f"{columns} columns ({needed} needed)",
            columns,
            bed,
        )
    intercept, slope = line_fit(x[found], z[found])
    return SurfaceFit(atan_degrees(-slope), intercept, slope, points, columns, bed)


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
