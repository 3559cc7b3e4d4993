"""`demcal export`: a calibrated parameter set as MercuryDPM C++ and a LIGGGHTS input fragment.

Both are printed from one `Constants` (demcal's own contact functions); see docs/export.md.

>>> from demcal.export import FORMATS
>>> FORMATS
('mercurydpm', 'liggghts')
"""

from __future__ import annotations

from pathlib import Path

from demcal.errors import ConfigError
from demcal.export.calibrated import Contact, Member, read_member, run_member
from demcal.export.constants import Constants, constants
from demcal.export.liggghts import (
    heap_input,
    liggghts_data,
    liggghts_fragment,
    mesh_wall_fix,
    wall_fix,
)
from demcal.export.mercurydpm import mercurydpm_source

FORMATS = ("mercurydpm", "liggghts")
#: LIGGGHTS' check of coefficientRestitution (global_properties.cpp): 0.05 < e <= 1
LIGGGHTS_MIN_RESTITUTION = 0.05

__all__ = [
    "FORMATS",
    "Constants",
    "Contact",
    "Member",
    "constants",
    "export_texts",
    "heap_input",
    "liggghts_data",
    "liggghts_fragment",
    "mercurydpm_source",
    "mesh_wall_fix",
    "read_member",
    "run_member",
    "wall_fix",
]


def export_texts(member: Member, formats: tuple[str, ...] = FORMATS) -> dict[str, str]:
    """File name -> text of each requested format: `<material>_<member>_mercurydpm.h` and
    `<material>_<member>_liggghts.in`."""
    unknown = [f for f in formats if f not in FORMATS]
    if unknown:
        raise ConfigError("<command line>", "--format", unknown[0], f"one of {', '.join(FORMATS)}")
    e = member.parameters["restitution"]
    if "liggghts" in formats and member.contact.law == "hertz" and e <= LIGGGHTS_MIN_RESTITUTION:
        allowed = f"{LIGGGHTS_MIN_RESTITUTION} < e <= 1 (LIGGGHTS' coefficientRestitution)"
        raise ConfigError(member.path, "parameters.restitution", e, allowed)
    c = constants(member)
    stem = f"{member.material}_{member.id}"
    texts = {}
    if "mercurydpm" in formats:
        texts[f"{stem}_mercurydpm.h"] = mercurydpm_source(c)
    if "liggghts" in formats:
        texts[f"{stem}_liggghts.in"] = liggghts_fragment(c)
    return texts


def write_exports(texts: dict[str, str], out: str | Path) -> list[Path]:
    """Write every text into the folder `out` (created), each file atomically."""
    from demcal.io import write_text_atomic

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in texts.items():
        write_text_atomic(out / name, text)
        paths.append(out / name)
    return paths
