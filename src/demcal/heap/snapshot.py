"""The heap's PNG side view of its final state (the VTK file and the drawing are
`bulk.snapshot`'s)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from demcal.bulk.measure import APEX_CUT, RIM_CUT
from demcal.bulk.snapshot import read_vtp, save_png, side_view_axes
from demcal.heap.measure import profile_fit

#: A heap snapshot's spheres are read back with the shared reader.
__all__ = ["read_vtp", "write_side_view"]


def write_side_view(
    path: str | Path,
    positions: np.ndarray,
    radii: np.ndarray,
    radius: float,
    aor: float | None,
    title: str = "",
) -> None:
    """PNG side view (x-z projection, circles to scale) with the AoR cone and the surface fit."""
    fig, ax, scale = side_view_axes(positions, radii, figsize=(7, 3.6))
    x = np.linspace(-radius, radius, 201)
    if aor is not None:
        # The cone of base radius R whose centre of mass matches: height R tan(aor).
        height = radius * np.tan(np.radians(aor))
        ax.plot(
            x * scale,
            (height - np.abs(x) * np.tan(np.radians(aor))) * scale,
            "-",
            color="#1f4e9c",
            lw=1.2,
            label=f"cone from centre of mass: {aor:.1f} deg",
        )
    fit = profile_fit(positions, radii, radius)
    if fit is not None:
        intercept, slope = fit
        inner = np.abs(x) <= RIM_CUT * radius
        middle = inner & (np.abs(x) >= APEX_CUT * radius)
        inner_line = (intercept + slope * np.abs(x[inner])) * scale
        ax.plot(x[inner] * scale, inner_line, ":", color="#b0302a", lw=1.0)
        ax.plot(
            np.where(middle, x, np.nan) * scale,
            (intercept + slope * np.abs(x)) * scale,
            "-",
            color="#b0302a",
            lw=1.6,
            label=f"surface fit: {np.degrees(np.arctan(abs(slope))):.1f} deg",
        )
    ax.fill_between(
        [-radius * scale, radius * scale], -0.15 * radius * scale, 0, color="0.6", label="pedestal"
    )
    top = max(float(np.max(positions[:, 2] + radii)) if len(radii) else 0.0, radius)
    ax.set_xlim(-1.15 * radius * scale, 1.15 * radius * scale)
    ax.set_ylim(-0.15 * radius * scale, 1.1 * top * scale)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("z (mm)")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper right", fontsize=7)
    save_png(fig, path)
