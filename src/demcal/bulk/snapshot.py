"""Snapshots of a run's final state: a VTK XML PolyData file (ParaView) of the spheres, and the
pieces of a PNG view (spheres to scale, the title, the atomic write) that a test draws on."""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from demcal.errors import ResultFileError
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


def snapshot_title(result: dict, config_key: str, particles: int) -> str:
    """Title of a snapshot picture: material, parameters, seed, size factor, particles."""
    p = result["parameters"]
    return (
        f"{result['material']['name']}: e={p['restitution']:g}, "
        f"mu_s={p['sliding_friction']:g}, mu_r={p['rolling_friction']:g}, "
        f"Bo={p['bond_number']:g}, seed {result['seed']}, "
        f"f={result[config_key]['size_factor']:g}, {particles} particles"
    )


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
