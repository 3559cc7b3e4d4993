"""Final-heap snapshots: a VTK XML PolyData file (ParaView) and a PNG side view."""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from demcal.errors import ResultFileError
from demcal.heap.measure import APEX_CUT, RIM_CUT, profile_fit
from demcal.io import write_bytes_atomic, write_text_atomic


def _data_array(name: str, values: np.ndarray, components: int) -> str:
    text = " ".join(repr(float(v)) for v in np.asarray(values, dtype=np.float64).ravel())
    return (
        f'<DataArray type="Float64" Name="{name}" NumberOfComponents="{components}" '
        f'format="ascii">{text}</DataArray>'
    )


def write_vtp(
    path: str | Path, positions: np.ndarray, radii: np.ndarray, velocities: np.ndarray
) -> None:
    """Write spheres as VTK XML PolyData (ASCII): points, one vertex each, radius, velocity.

    In ParaView: open the .vtp, apply a Glyph filter (sphere, scale by `radius`, factor 2).
    """
    n = len(radii)
    ids = " ".join(str(i) for i in range(n))
    offsets = " ".join(str(i + 1) for i in range(n))
    text = (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">\n'
        f'<PolyData><Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" '
        'NumberOfStrips="0" NumberOfPolys="0">\n'
        f"<Points>{_data_array('positions', positions, 3)}</Points>\n"
        "<Verts>"
        f'<DataArray type="Int64" Name="connectivity" format="ascii">{ids}</DataArray>'
        f'<DataArray type="Int64" Name="offsets" format="ascii">{offsets}</DataArray>'
        "</Verts>\n"
        f'<PointData Scalars="radius" Vectors="velocity">{_data_array("radius", radii, 1)}'
        f"{_data_array('velocity', velocities, 3)}</PointData>\n"
        "</Piece></PolyData>\n</VTKFile>\n"
    )
    write_text_atomic(path, text)


def read_vtp(path: str | Path) -> dict[str, np.ndarray]:
    """Read a file written by `write_vtp`: {'positions' (n,3), 'radius' (n,), 'velocity' (n,3)}."""
    try:
        root = ET.parse(path).getroot()
        piece = root.find("PolyData/Piece")
        n = int(piece.get("NumberOfPoints"))
        out = {}
        for array in root.iter("DataArray"):
            comps = int(array.get("NumberOfComponents", "1"))
            values = np.array((array.text or "").split(), dtype=np.float64)
            name = array.get("Name")
            if name in ("positions", "radius", "velocity"):
                out[name] = values.reshape(n, comps) if comps > 1 else values
    except (OSError, ET.ParseError, AttributeError, TypeError, ValueError) as exc:
        raise ResultFileError(f"{path}: not a readable VTK PolyData snapshot ({exc})") from None
    if set(out) != {"positions", "radius", "velocity"} or len(out["radius"]) != n:
        raise ResultFileError(f"{path}: VTK snapshot lacks positions, radius or velocity")
    return out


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
        h = radius * np.tan(np.radians(aor))
        ax.plot(
            x * scale,
            (h - np.abs(x) * np.tan(np.radians(aor))) * scale,
            "-",
            color="#1f4e9c",
            lw=1.2,
            label=f"cone from centre of mass: {aor:.1f} deg",
        )
    fit = profile_fit(positions, radii, radius)
    if fit is not None:
        a, b = fit
        inner = np.abs(x) <= RIM_CUT * radius
        middle = inner & (np.abs(x) >= APEX_CUT * radius)
        ax.plot(x[inner] * scale, (a + b * np.abs(x[inner])) * scale, ":", color="#b0302a", lw=1.0)
        ax.plot(
            np.where(middle, x, np.nan) * scale,
            (a + b * np.abs(x)) * scale,
            "-",
            color="#b0302a",
            lw=1.6,
            label=f"surface fit: {np.degrees(np.arctan(abs(b))):.1f} deg",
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


def side_view_axes(positions: np.ndarray, radii: np.ndarray, figsize: tuple[float, float]):
    """A matplotlib figure with the spheres drawn to scale in the x-z plane (millimetres, back
    to front along y): (figure, axes, scale from metres to the axes' units)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection

    fig, ax = plt.subplots(figsize=figsize, dpi=130)
    scale = 1e3  # millimetres on the axes
    order = np.argsort(positions[:, 1])  # draw back to front
    d = 2.0 * radii[order] * scale
    ax.add_collection(
        EllipseCollection(
            d,
            d,
            np.zeros_like(d),
            units="xy",
            offsets=positions[order][:, [0, 2]] * scale,
            offset_transform=ax.transData,
            facecolors="#c9a66b",
            edgecolors="#6b4f2a",
            linewidths=0.2,
        )
    )
    return fig, ax, scale


def save_png(fig, path: str | Path) -> None:
    """Write a figure as PNG atomically and close it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    write_bytes_atomic(path, buffer.getvalue())
