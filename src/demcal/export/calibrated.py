"""Reading `calibrated.yaml` for export: one member's four parameters and the contact constants.

The `contact:` block (law, adhesion_mass, density, d_min, d50, collision_time, and for `hertz`
youngs_modulus, poisson_ratio) says which law and material constants the calibration used. For
a file without the block the material file must be given (`--material`), and the law is `linear`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import yaml

from demcal.bulk.contact import ADHESION_MASSES, CONTACT_LAWS, hertz_collision_time
from demcal.errors import ConfigError
from demcal.materials.config import ELASTIC_DEFAULTS

PARAMETERS = ("restitution", "sliding_friction", "rolling_friction", "bond_number")
#: allowed range of each parameter: (test, text for the error)
PARAMETER_RANGES = {
    "restitution": (lambda v: 0.0 < v <= 1.0, "0 < e <= 1"),
    "sliding_friction": (lambda v: v >= 0.0, "a number >= 0"),
    "rolling_friction": (lambda v: v >= 0.0, "a number >= 0"),
    "bond_number": (lambda v: v >= 0.0, "a number >= 0"),
}
CONTACT_NUMBERS = ("density", "d_min", "d50", "collision_time")
HERTZ_NUMBERS = ("youngs_modulus", "poisson_ratio")


@dataclass(frozen=True)
class Contact:
    """The law and material constants behind a calibration (SI units)."""

    law: str
    adhesion_mass: str
    density: float
    d_min: float
    d50: float
    collision_time: float
    youngs_modulus: float | None = None
    poisson_ratio: float | None = None
    impact_velocity: float | None = None
    dt_fraction: float | None = None  # the calibration's time step / step_collision_time
    source: str = ""  # where these numbers were read: the calibrated file or the material file

    @property
    def step_collision_time(self) -> float:
        """The collision time demcal's time step is a fraction of: the linear law's t_c; for
        hertz the Hertz contact time of two d_min grains at the impact velocity (equal to
        t_c only for the matched Young's modulus)."""
        if self.law == "linear":
            return self.collision_time
        return hertz_collision_time(
            self.density, self.d_min, self.youngs_modulus, self.poisson_ratio,
            self.impact_velocity,
        )  # fmt: skip


@dataclass(frozen=True)
class Member:
    """One family member of a calibrated.yaml, with the constants of its contact law."""

    path: str
    material: str
    id: str
    parameters: dict
    contact: Contact


def _number(file, key: str, value, ok, allowed: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(file, key, value, allowed)
    if not (math.isfinite(value) and ok(float(value))):
        raise ConfigError(file, key, value, allowed)
    return float(value)


def _contact_block(file, block) -> Contact:
    if not isinstance(block, dict):
        raise ConfigError(file, "contact", block, "a mapping (law, density, d_min, ...)")
    law = block.get("law")
    if law not in CONTACT_LAWS:
        raise ConfigError(file, "contact.law", law, f"one of {', '.join(CONTACT_LAWS)}")
    adhesion_mass = block.get("adhesion_mass", "mercurydpm")
    if adhesion_mass not in ADHESION_MASSES:
        allowed = f"one of {', '.join(ADHESION_MASSES)}"
        raise ConfigError(file, "contact.adhesion_mass", adhesion_mass, allowed)
    numbers = {
        key: _number(file, f"contact.{key}", block.get(key), lambda v: v > 0, "a number > 0")
        for key in CONTACT_NUMBERS
    }
    if numbers["d50"] < numbers["d_min"]:
        allowed = f"a number >= contact.d_min ({numbers['d_min']!r})"
        raise ConfigError(file, "contact.d50", block["d50"], allowed)
    if law == "hertz":
        numbers["youngs_modulus"] = _number(
            file, "contact.youngs_modulus", block.get("youngs_modulus"), lambda v: v > 0,
            "a number > 0 (law hertz)",
        )  # fmt: skip
        numbers["poisson_ratio"] = _number(
            file, "contact.poisson_ratio", block.get("poisson_ratio"), lambda v: 0 <= v < 0.5,
            "0 <= nu < 0.5 (law hertz; LIGGGHTS requires nu >= 0)",
        )  # fmt: skip
        numbers["impact_velocity"] = _number(
            file, "contact.impact_velocity",
            block.get("impact_velocity", ELASTIC_DEFAULTS["impact_velocity"]), lambda v: v > 0,
            "a number > 0 (law hertz)",
        )  # fmt: skip
    if "dt_fraction" in block:  # calibrated.yaml files before 2026-12-25 do not name it
        numbers["dt_fraction"] = _number(
            file, "contact.dt_fraction", block["dt_fraction"], lambda v: 0 < v <= 1,
            "0 < dt_fraction <= 1",
        )  # fmt: skip
    return Contact(law=law, adhesion_mass=adhesion_mass, source=str(file), **numbers)


def _contact_from_material(material_path, adhesion_mass: str | None, name: str) -> Contact:
    from demcal.materials import load_material

    material = load_material(material_path)
    if material.name != name:
        raise ConfigError(material_path, "name", material.name, f"the calibrated material {name!r}")
    adhesion_mass = adhesion_mass or "mercurydpm"
    if adhesion_mass not in ADHESION_MASSES:
        allowed = f"one of {', '.join(ADHESION_MASSES)}"
        raise ConfigError("<command line>", "--adhesion-mass", adhesion_mass, allowed)
    return Contact(
        law="linear",
        adhesion_mass=adhesion_mass,
        density=material.density,
        d_min=material.psd.d_min,
        d50=material.psd.d50,
        collision_time=material.collision_time,
        source=str(material_path),
    )


def _parameters(file, key: str, parameters) -> dict:
    if not isinstance(parameters, dict):
        raise ConfigError(file, key, parameters, f"a mapping of {', '.join(PARAMETERS)}")
    checked = {}
    for name in PARAMETERS:
        ok, allowed = PARAMETER_RANGES[name]
        checked[name] = _number(file, f"{key}.{name}", parameters.get(name), ok, allowed)
    return checked


def read_member(
    path: str | Path,
    member: str | None = None,
    material: str | Path | None = None,
    adhesion_mass: str | None = None,
) -> Member:
    """The member `member` (default: the recommended one) of the calibrated.yaml at `path`.

    Its `contact:` block gives the law and constants; without one, `material` (a material YAML
    file) must be given: law linear, adhesion_mass `adhesion_mass` (default mercurydpm).
    """
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        allowed = f"a readable calibrated.yaml ({exc})"
        raise ConfigError(path, "<file>", str(path), allowed) from None
    except yaml.YAMLError as exc:
        reason = str(exc).replace("\n", " ")
        raise ConfigError(path, "<file>", str(path), f"valid YAML ({reason})") from None
    if not isinstance(data, dict) or not str(data.get("format", "")).startswith(
        "demcal-calibrated/"
    ):
        value = data.get("format") if isinstance(data, dict) else data
        raise ConfigError(path, "format", value, "demcal-calibrated/<version>")
    name = data.get("material")
    if not isinstance(name, str) or not name:
        raise ConfigError(path, "material", name, "the material's name")
    family = [m for m in data.get("family") or [] if isinstance(m, dict)]
    ids = [str(m.get("id")) for m in family]
    if member is None:
        recommended = data.get("recommended")
        if not isinstance(recommended, dict):
            allowed = f"a recommended member, or --member one of {', '.join(ids) or '(none)'}"
            raise ConfigError(path, "recommended", recommended, allowed)
        chosen, key = recommended, "recommended"
    else:
        if member not in ids:
            raise ConfigError(path, "family.id", member, f"one of {', '.join(ids) or '(none)'}")
        index = ids.index(member)
        chosen, key = family[index], f"family.{index}"
    if "contact" in data:
        contact = _contact_block(path, data["contact"])
    elif material is None:
        raise ConfigError(
            path, "contact", None,
            "a contact block (law, density, d_min, d50, collision_time); for a file without one "
            f"pass --material config/materials/{name}.yaml",
        )  # fmt: skip
    else:
        contact = _contact_from_material(material, adhesion_mass, name)
    return Member(
        path=str(path),
        material=name,
        id=str(chosen.get("id")),
        parameters=_parameters(path, f"{key}.parameters", chosen.get("parameters")),
        contact=contact,
    )


def run_member(material, parameters: dict, config, member_id: str = "run") -> Member:
    """The `Member` of `parameters` as a bulk test of `material` under the test config `config`
    runs them (its contact law, adhesion mass and the constants of `bulk.contact`): what a
    calibration on those runs would export."""
    from demcal.bulk.contact import contact_record

    contact = Contact(**contact_record(material, config), source=str(material.path))
    return Member(
        path=str(material.path),
        material=material.name,
        id=member_id,
        parameters={name: float(parameters[name]) for name in PARAMETERS},
        contact=contact,
    )
