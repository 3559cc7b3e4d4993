"""Heap-test settings (`HeapConfig`): defaults, allowed ranges, validation."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, fields

from demcal import schemas
from demcal.bulk.contact import adhesion_reference_mass, keyed_settings
from demcal.errors import ConfigError

#: The `heap:` section of the workflow config schema (src/demcal/schemas/config.schema.yaml) is
#: the single source of every default and allowed range of a heap setting; keys that describe
#: the workflow rather than one run (which scale the answer is for, which scale the measurement
#: belongs to) are not HeapConfig fields.
WORKFLOW_KEYS = ("reference_scale", "target_scale")
_SPEC = {
    key: spec
    for key, spec in schemas.section("heap")["properties"].items()
    if key not in WORKFLOW_KEYS
}
_DEFAULTS = {key: spec["default"] for key, spec in _SPEC.items()}
REST_CRITERIA = tuple(_SPEC["rest_criterion"]["enum"])
#: Mass m_a in the adhesion limit F_max = Bo g m_a (physics.md): MercuryDPM's CalibrationHeap
#: passes the d50 diameter as a radius, rho (4/3) pi d50^3; the textbook one is rho pi d50^3 / 6.
ADHESION_MASSES = tuple(_SPEC["adhesion_mass"]["enum"])
#: Left out of `as_dict` while at their defaults (`schemas.LATER_HEAP_SETTINGS`).
LATER_SETTINGS = schemas.LATER_HEAP_SETTINGS
#: Fields that limit how a run is carried out on this machine but not what it computes: they are
#: left out of the run-cache key (docs/heap_test.md).
NOT_PHYSICS = ("max_wall_time", "snapshot")


def _typed(key: str, value):
    """A schema-valid value as the field's Python type (8 and 8.0 are the same setting)."""
    kind = _SPEC[key].get("type")
    if kind == "number":
        return float(value)
    if kind == "integer":
        return int(value)
    return value


@dataclass(frozen=True)
class HeapConfig:
    """How one heap test is built and run (see docs/heap_test.md).

    Defaults and allowed ranges are those of the config schema's `heap:` section.

    size_factor      f in R = max(f d_num50, 3 d50, d_max)
    dt_fraction      time step dt = collision_time * dt_fraction
    check_interval   steps between energy checks (rest, limits, log line)
    rest_ratio       at rest when E_kin < rest_ratio * E_ref
    rest_criterion   E_ref: "elastic" (contact energy, the reference code) or "potential"
    fill_height      casing fill height H in pedestal radii (the reference protocol's 3)
    solid_fraction   inserted solid volume / (pi R^2 H)
    measure_window   simulated time (s) of repeated AoR measurement after the first rest
    max_sim_time     limit (s) on the simulated time of the whole run -> status timeout
    max_wall_time    limit (s) on the wall time of the whole run -> status timeout
    max_overlap_fraction  overlap / smaller radius beyond which the run is `unstable`
    contact_law      "linear" or "hertz" (docs/contact_laws.md; a material's own law wins)
    adhesion_mass    m_a of F_max = Bo g m_a: "mercurydpm" (rho 4/3 pi d50^3, the reference
                     code's, 8x) or "d50_particle" (rho pi d50^3 / 6)
    threads          numba threads of the DEM engine
    snapshot         write a VTK file and a PNG of the final heap

    >>> HeapConfig(size_factor=3).size_factor, HeapConfig().max_sim_time
    (3.0, 1.0)
    """

    size_factor: float = float(_DEFAULTS["size_factor"])
    dt_fraction: float = float(_DEFAULTS["dt_fraction"])
    check_interval: int = int(_DEFAULTS["check_interval"])
    rest_ratio: float = float(_DEFAULTS["rest_ratio"])
    rest_criterion: str = _DEFAULTS["rest_criterion"]
    fill_height: float = float(_DEFAULTS["fill_height"])
    solid_fraction: float = float(_DEFAULTS["solid_fraction"])
    measure_window: float = float(_DEFAULTS["measure_window"])
    max_sim_time: float = float(_DEFAULTS["max_sim_time"])
    max_wall_time: float = float(_DEFAULTS["max_wall_time"])
    max_overlap_fraction: float = float(_DEFAULTS["max_overlap_fraction"])
    contact_law: str = _DEFAULTS["contact_law"]
    adhesion_mass: str = _DEFAULTS["adhesion_mass"]
    threads: int = int(_DEFAULTS["threads"])
    snapshot: bool = False

    def __post_init__(self) -> None:
        self.validate()
        for setting in fields(self):
            if setting.name in _SPEC:
                value = _typed(setting.name, getattr(self, setting.name))
                object.__setattr__(self, setting.name, value)

    def validate(
        self, file: object = "<heap config>", key_name: Callable[[str], str] = str
    ) -> None:
        """Raise ConfigError for the first invalid field; key_name maps a field to its key."""
        values = {setting.name: getattr(self, setting.name) for setting in fields(self)}
        check_settings(values, file, key_name)

    @classmethod
    def from_mapping(
        cls, mapping: Mapping, file: object = "<heap config>", key: str = "heap"
    ) -> HeapConfig:
        """Build from a config mapping (e.g. the workflow's `heap:` section): unknown keys and
        bad values fail naming `file` and `key.<name>`; workflow-level keys (reference_scale)
        are checked and then ignored; missing keys take the schema's defaults."""
        if not isinstance(mapping, Mapping):
            raise ConfigError(file, key, mapping, "a mapping of heap settings")
        values = check_settings(mapping, file, lambda name: f"{key}.{name}")
        return cls(**{k: v for k, v in values.items() if k not in WORKFLOW_KEYS})

    def as_dict(self) -> dict:
        """Every setting, except those of LATER_SETTINGS that hold their defaults."""
        return {
            k: v for k, v in asdict(self).items() if not (k in LATER_SETTINGS and v == _DEFAULTS[k])
        }

    def physics_dict(self) -> dict:
        """The settings that decide what a run computes (all but NOT_PHYSICS): the run cache
        keys on these (`bulk.contact.keyed_settings` of `as_dict`)."""
        return keyed_settings({k: v for k, v in self.as_dict().items() if k not in NOT_PHYSICS})

    def adhesion_reference_mass(self, density: float, d50: float) -> float:
        """m_a of F_max = Bo g m_a for this config's `adhesion_mass` definition (kg).

        >>> m = HeapConfig(adhesion_mass="mercurydpm").adhesion_reference_mass(1.0, 1.0)
        >>> m / HeapConfig(adhesion_mass="d50_particle").adhesion_reference_mass(1.0, 1.0)
        8.0
        """
        return adhesion_reference_mass(self.adhesion_mass, density, d50)


def defaults() -> dict:
    """Default of every HeapConfig field (the schema's, plus snapshot = False)."""
    return asdict(HeapConfig())


def check_settings(
    values: Mapping, file: object = "<heap config>", key_name: Callable[[str], str] = str
) -> dict:
    """Validate heap settings (any of the schema's `heap:` keys, plus `snapshot`) with the config
    schema and return them completed with the defaults, as the fields' types. The first problem
    raises one ConfigError naming file, key_name(key), the value and what is allowed."""
    values = dict(values)
    snapshot = values.pop("snapshot", False)
    schemas.check_section("heap", values, file, key_name)
    # JSON schema has no notion of a finite number: nan > 0 is not an error there.
    for name, value in values.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(file, key_name(name), value, schemas.allowed(_SPEC[name]))
    if not isinstance(snapshot, bool):
        raise ConfigError(file, key_name("snapshot"), snapshot, "true or false")
    merged = {**_DEFAULTS, **values}
    return {
        **{k: _typed(k, v) if k in _SPEC else v for k, v in merged.items()},
        "snapshot": snapshot,
    }
