"""PNG view of the drum along its axis (spheres drawn by `bulk.snapshot.side_view_axes`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from demcal.bulk.snapshot import save_png, side_view_axes
from demcal.drum.measure import aor_center_of_mass, aor_surface, profile_fit


def write_drum_view(
    path: str | Path,
    positions: np.ndarray,
    radii: np.ndarray,
    masses: np.ndarray,
    drum_radius: float,
    title: str = "",
    drum_depth: float | None = None,
    surface_band: float = 0.5,
) -> None:
    """x-z view (looking along the axis) with the drum, the line from the axis through the
    centre of mass (the primary AoR is its angle from the vertical), the top-profile fit and,
    given the drum's depth, the surface measure's line over its band."""
    fig, ax, scale = side_view_axes(positions, radii, figsize=(5.2, 5.2))
    phi = np.linspace(0.0, 2.0 * np.pi, 361)
    ax.plot(drum_radius * np.cos(phi) * scale, drum_radius * np.sin(phi) * scale, "k-", lw=1.0)
    if len(radii):
        aor = aor_center_of_mass(positions, masses)
        angle = np.radians(aor)
        ax.plot(
            [0.0, -np.sin(angle) * drum_radius * scale],
            [0.0, -np.cos(angle) * drum_radius * scale],
            "-",
            color="#1f4e9c",
            lw=1.2,
            label=f"axis to centre of mass: {aor:.1f} deg",
        )
    fit = profile_fit(positions, radii, drum_radius)
    if fit is not None:
        intercept, slope = fit
        x = np.linspace(-drum_radius, drum_radius, 201)
        inside = np.hypot(x, intercept + slope * x) <= drum_radius
        ax.plot(
            x[inside] * scale,
            (intercept + slope * x[inside]) * scale,
            "-",
            color="#b0302a",
            lw=1.4,
            label=f"top profile fit: {np.degrees(np.arctan(-slope)):.1f} deg",
        )
    surface = (
        None
        if drum_depth is None
        else aor_surface(positions, radii, drum_radius, drum_depth, surface_band)
    )
    if surface is not None and np.isfinite(surface.angle):
        x = np.linspace(-surface_band * drum_radius, surface_band * drum_radius, 51)
        ax.plot(
            x * scale,
            (surface.intercept + surface.slope * x) * scale,
            "-",
            color="#2a8a3c",
            lw=2.0,
            label=f"surface at half the bed's solid fraction: {surface.angle:.1f} deg",
        )
    half_width = 1.08 * drum_radius * scale
    ax.set_xlim(-half_width, half_width)
    ax.set_ylim(-half_width, half_width)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("z (mm)")
    ax.set_title(title, fontsize=8)
    ax.legend(loc="upper right", fontsize=7)
    save_png(fig, path)
