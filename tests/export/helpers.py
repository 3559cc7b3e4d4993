"""Hand-made calibrated.yaml files for the export tests."""

from __future__ import annotations

from pathlib import Path

import yaml

#: the contact block of the lead engineer's example (limestone, docs/export.md)
CONTACT = {
    "adhesion_mass": "mercurydpm",
    "density": 2761.0,
    "d_min": 8.675e-05,
    "d50": 1.38e-04,
    "collision_time": 6.8e-05,
    "youngs_modulus": 57425.2,
    "poisson_ratio": 0.25,
}
MEMBERS = {
    "F1": {
        "restitution": 0.7586,
        "sliding_friction": 0.06897,
        "rolling_friction": 0.6897,
        "bond_number": 0.2069,
    },
    "F2": {
        "restitution": 0.5,
        "sliding_friction": 0.5,
        "rolling_friction": 0.1,
        "bond_number": 0.0,
    },
}


def write_calibrated(path: Path, law: str | None = "linear", recommended: str = "F1") -> Path:
    """A demcal-calibrated/2 file with members F1 (adhesive) and F2 (Bo = 0); `law` None
    leaves out the contact block (an older file)."""
    data = {
        "format": "demcal-calibrated/2",
        "material": "limestone",
        "recommended": {"id": recommended, "parameters": MEMBERS[recommended]},
        "family": [{"id": k, "parameters": v} for k, v in MEMBERS.items()],
    }
    if law is not None:
        data["contact"] = {"law": law, **CONTACT}
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path
