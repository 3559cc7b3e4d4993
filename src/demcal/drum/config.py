"""Drum-test settings (`DrumConfig`): defaults, allowed ranges, validation.

The drum has its own schema, `src/demcal/schemas/drum.schema.yaml`, the single source of its
defaults and ranges (the workflow config's `drum:` section takes its keys, and the CLI its
options), checked by the same `demcal.schemas` code as the heap's.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass

from demcal import schemas
from demcal.bulk.contact import adhesion_reference_mass, keyed_settings
from demcal.errors import ConfigError

#: Setting -> its JSON-schema property (type, range, default, description).
SPEC: dict[str, dict] = schemas.load("drum")["properties"]
_TYPES = {"number": float, "integer": int, "string": str}
#: Fields that limit how a run is carried out but not what it computes (not in the cache key).
NOT_PHYSICS = ("max_wall_time", "snapshot", "max_particles")
#: Settings added after runs were recorded: left out of `as_dict` (so of a result's drum_config,
#: its run-cache key and the workflow's drum options) while they hold their defaults, so that a
#: default run is recorded, keyed and commanded exactly as before they existed.
LATER_SETTINGS = (
    "aor_measure",
    "surface_band",
    "build",
    "radius_mm",
    "depth_mm",
    "rpm",
    "fill_mass_g",
    "end_walls",
    "drum_wall",
    "max_particles",
)


def allowed(name: str) -> str:
    """What a setting accepts, in words."""
    return schemas.allowed(SPEC[name])


def python_type(name: str) -> type:
    """The Python type of a setting (float, int or str)."""
    return _TYPES[SPEC[name]["type"]]


def _checked(values: Mapping, file: object, key_name: Callable[[str], str]) -> dict:
    """Schema-checked settings (snapshot aside), completed with the defaults, as field types."""
    values = dict(values)
    snapshot = values.pop("snapshot", False)
    if not isinstance(snapshot, bool):
        raise ConfigError(file, key_name("snapshot"), snapshot, "true or false")
    checked = schemas.check_properties(SPEC, values, file, key_name)
    return {**{k: python_type(k)(v) for k, v in checked.items()}, "snapshot": snapshot}


@dataclass(frozen=True)
class DrumConfig:
    """How one drum test is built and run (docs/drum_test.md). Ranges: `SPEC`.

    >>> DrumConfig().froude, DrumConfig(size_factor=6).size_factor
    (0.06, 6.0)
    """

    size_factor: float = SPEC["size_factor"]["default"]
    fill_fraction: float = SPEC["fill_fraction"]["default"]
    build: str = SPEC["build"]["default"]
    radius_mm: float = SPEC["radius_mm"]["default"]
    depth_mm: float = SPEC["depth_mm"]["default"]
    rpm: float = SPEC["rpm"]["default"]
    fill_mass_g: float = SPEC["fill_mass_g"]["default"]
    end_walls: str = SPEC["end_walls"]["default"]
    drum_wall: str = SPEC["drum_wall"]["default"]
    max_particles: int = SPEC["max_particles"]["default"]
    froude: float = SPEC["froude"]["default"]
    dt_fraction: float = SPEC["dt_fraction"]["default"]
    check_interval: int = SPEC["check_interval"]["default"]
    rest_ratio: float = SPEC["rest_ratio"]["default"]
    rest_criterion: str = SPEC["rest_criterion"]["default"]
    steady_window: float = SPEC["steady_window"]["default"]
    steady_tolerance: float = SPEC["steady_tolerance"]["default"]
    measure_windows: int = SPEC["measure_windows"]["default"]
    aor_measure: str = SPEC["aor_measure"]["default"]
    surface_band: float = SPEC["surface_band"]["default"]
    max_sim_time: float = SPEC["max_sim_time"]["default"]
    max_wall_time: float = SPEC["max_wall_time"]["default"]
    max_overlap_fraction: float = SPEC["max_overlap_fraction"]["default"]
    contact_law: str = SPEC["contact_law"]["default"]
    adhesion_mass: str = SPEC["adhesion_mass"]["default"]
    threads: int = SPEC["threads"]["default"]
    snapshot: bool = False

    def __post_init__(self) -> None:
        checked = _checked(asdict(self), "<drum config>", str)
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @classmethod
    def from_settings(
        cls,
        values: Mapping,
        file: object = "<drum config>",
        key_name: Callable[[str], str] = str,
    ) -> DrumConfig:
        """Validate settings (any fields; missing ones take the defaults); the first problem
        raises one ConfigError naming file, key_name(key), the value and what is allowed."""
        return cls(**_checked(values, file, key_name))

    def as_dict(self) -> dict:
        """Every setting, except those of LATER_SETTINGS that hold their defaults."""
        return {
            k: v
            for k, v in asdict(self).items()
            if not (k in LATER_SETTINGS and v == SPEC[k]["default"])
        }

    def physics_dict(self) -> dict:
        """The settings that decide what a run computes: the run cache keys on these
        (`bulk.contact.keyed_settings` of `as_dict`, so LATER_SETTINGS only when changed)."""
        return keyed_settings({k: v for k, v in self.as_dict().items() if k not in NOT_PHYSICS})

    def adhesion_reference_mass(self, density: float, d50: float) -> float:
        """m_a of F_max = Bo g m_a (kg) of this config's `adhesion_mass` (`bulk.contact`)."""
        return adhesion_reference_mass(self.adhesion_mass, density, d50)


def defaults() -> dict:
    """Default of every DrumConfig field."""
    return asdict(DrumConfig())
