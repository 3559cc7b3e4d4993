"""Material files (`config/materials/<name>.yaml`) parsed into a frozen, validated `Material`."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from demcal import schemas
from demcal.errors import ConfigError
from demcal.materials.measurements import (
    PRIMARY,
    Measurement,
    Observables,
    observables,
    parse_measurements,
)
from demcal.materials.priors import ParameterPrior, Prior, check_within, parse_priors
from demcal.materials.psd import PSD, LogNormalPSD, TablePSD
from demcal.parameters import ParameterRanges

#: Optional keys of a material file about its contact law (material.schema.yaml), and the
#: schema's defaults of those that have one.
ELASTIC_KEYS = (
    "contact_law",
    "youngs_modulus",
    "poisson_ratio",
    "impact_velocity",
    "wall_friction",
)
ELASTIC_DEFAULTS = {
    key: spec["default"]
    for key, spec in schemas.load("material")["properties"].items()
    if key in ELASTIC_KEYS and "default" in spec
}


@dataclass(frozen=True)
class Material:
    """A reference material: bulk data, PSD and the parameter ranges to calibrate in.

    density in kg/m^3, collision_time in s, measured_aor in degrees (the heap_aor measurement;
    None only for a file loaded with `measured` that does not ask for the heap, e.g. a drum-only
    material such as config/materials/lethe_glass_beads.yaml);
    `measurements` are every measured observable in OBSERVABLES order; `attempts` maps an
    attempt name (e.g. ``default``) to its ranges; `priors` holds the file's `priors:` (only
    the parameters it gives, in PARAMETERS order; the others are uniform on their range).
    """

    name: str
    density: float
    collision_time: float
    measured_aor: float | None
    psd: PSD
    attempts: dict[str, ParameterRanges]
    surrogate_ranges: ParameterRanges
    path: str
    description: str = ""
    psd_spec: dict | None = None  # the file's `psd:` mapping, numbers as floats
    measurements: tuple[Measurement, ...] = ()
    #: The file's optional contact keys (`ELASTIC_KEYS`) as given; absent keys are not stored.
    #: The hertz law's Young's modulus, the file's or the one matched to the collision time, is
    #: `demcal.bulk.contact.youngs_modulus(material)` (contact physics, above this data model).
    elastic: dict = field(default_factory=dict)
    priors: dict[str, ParameterPrior] = field(default_factory=dict)

    def prior(self, ranges: ParameterRanges | None = None, key: str = "surrogate_ranges") -> Prior:
        """The priors over `ranges` (default: the surrogate_ranges), checked to fit it (a
        ConfigError naming this file, the prior's key and the box `key` otherwise)."""
        ranges = self.surrogate_ranges if ranges is None else ranges
        check_within(self.priors, ranges.lower, ranges.upper, self.path, key)
        return Prior.over(ranges.lower_array, ranges.upper_array, self.priors)

    def attempt_prior(self, attempt: str) -> Prior:
        """The priors over the box of GrainLearning attempt `attempt` (checked)."""
        return self.prior(self.attempts[attempt], f"calibration_attempts.{attempt}")

    def priors_as_given(self) -> dict:
        """The file's `priors:` as written ({parameter: {value: x} | {normal: ...} | ...}),
        numbers as floats; {} without priors."""
        return {p: prior.as_given() for p, prior in self.priors.items()}

    def fixed_parameters(self) -> dict[str, float]:
        """{parameter: value} of the parameters the file fixes."""
        return {p: prior.value for p, prior in self.priors.items() if prior.kind == "fixed"}

    def physics(self) -> dict:
        """What a heap run's numbers depend on from this file (not the name, description,
        targets, measurements or ranges): density, collision time and the PSD as given, and the
        contact keys where the file gives any. It is the material's part of the run-cache key,
        so editing a measured value reruns no DEM; a file without contact keys has no
        `elastic` entry, so its key does not depend on the contact keys' defaults."""
        physics = {
            "density": self.density,
            "collision_time": self.collision_time,
            "psd": self.psd_spec,
        }
        return (
            {**physics, "elastic": dict(sorted(self.elastic.items()))} if self.elastic else physics
        )

    @property
    def contact_law(self) -> str | None:
        """The file's contact law, or None (the test config's applies)."""
        return self.elastic.get("contact_law")

    @property
    def poisson_ratio(self) -> float:
        return self.elastic.get("poisson_ratio", ELASTIC_DEFAULTS["poisson_ratio"])

    @property
    def impact_velocity(self) -> float:
        return self.elastic.get("impact_velocity", ELASTIC_DEFAULTS["impact_velocity"])

    @property
    def wall_friction(self) -> tuple[float, float] | None:
        """(sliding, rolling) friction of a lab drum's walls against this material, or None
        (such walls take each combination's own)."""
        given = self.elastic.get("wall_friction")
        return None if given is None else (given["sliding_friction"], given["rolling_friction"])

    def observables(self, names: Sequence[str] | None = None) -> Observables:
        """Names, values and weights of `names` (default: all measured), in OBSERVABLES order."""
        return observables(self.measurements, names, self.path)

    def particle_mass(self, diameter: float) -> float:
        """m = rho pi d^3 / 6 (kg)."""
        return self.density * np.pi * diameter**3 / 6.0


def _check_finite(value: object, file: object, key: str) -> None:
    """JSON schema has no notion of a finite number (.nan and .inf pass `minimum`)."""
    if isinstance(value, dict):
        for k, v in value.items():
            _check_finite(v, file, f"{key}.{k}" if key else str(k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _check_finite(v, file, f"{key}.{i}")
    elif isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(file, key, value, "a finite number")


def parse_psd(spec: object, file: object = "<config>", key: str = "psd") -> PSD:
    """Validate a `psd:` mapping (kind table or lognormal) and build the PSD.

    The material schema's `psd` entry checks keys, types and ranges; then what it cannot
    express: as many percentages as diameters, strictly increasing diameters, non-decreasing
    percentages with the last above the first, and rising end segments (they are extended).
    """
    schemas.check(
        spec,
        schemas.load("material")["properties"]["psd"],
        file,
        lambda path: key if path == "(top level)" else f"{key}.{path}",
    )
    _check_finite(spec, file, key)
    if spec["kind"] == "lognormal":
        return LogNormalPSD(
            float(spec["median_um"]) * 1e-6, float(spec["geometric_std"]), spec["basis"]
        )
    d = [float(v) for v in spec["diameters_um"]]
    p = [float(v) for v in spec["cumulative_volume_percent"]]
    percent_key = f"{key}.cumulative_volume_percent"
    percent = spec["cumulative_volume_percent"]
    if len(p) != len(d):
        raise ConfigError(file, percent_key, percent, f"as many values as diameters_um ({len(d)})")
    if any(b <= a for a, b in zip(d, d[1:], strict=False)):
        raise ConfigError(
            file, f"{key}.diameters_um", spec["diameters_um"], "diameters strictly increasing"
        )
    if any(b < a for a, b in zip(p, p[1:], strict=False)) or p[-1] <= p[0]:
        raise ConfigError(file, percent_key, percent, "non-decreasing percentages, last > first")
    if (p[0] > 0 and p[1] == p[0]) or (p[-1] < 100 and p[-1] == p[-2]):
        raise ConfigError(
            file,
            percent_key,
            percent,
            "end segments with a rising percentage (they are extended linearly to 0 and 100 %)",
        )
    return TablePSD.from_table(d, p)


def load_material(path: str | Path, measured: Sequence[str] = (PRIMARY,)) -> Material:
    """Read and validate a material YAML file; any problem raises one `ConfigError` naming the
    file, the key, the value and what is allowed. `measured`: the observables the caller needs
    measured (the workflow's stages: the heap; a single DEM run: none; a drum-only
    calibration: drum_aor).

    First the material schema (`src/demcal/schemas/material.schema.yaml`: every key, type and
    range), then what a schema cannot express (finite numbers, PSD order, min <= max, a heap
    AoR from measured_aor or measurements, equal when both are given, one form per measurement:
    value, repeats, or mean, std and count; `demcal.materials.measurements`; one kind per
    prior, at most three fixed, each prior fitting the surrogate_ranges:
    `demcal.materials.priors`; an attempt's box is checked when it is used,
    `Material.attempt_prior`).

    >>> load_material("config/materials/limestone.yaml").psd.d50  # doctest: +SKIP
    0.000138
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(path, "<file>", str(path), f"a readable material file ({exc})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        reason = str(exc).replace("\n", " ")
        raise ConfigError(path, "<file>", text[:40], f"valid YAML ({reason})") from None
    if not isinstance(data, dict):
        raise ConfigError(path, "<file>", data, "a YAML mapping of material keys")
    schemas.check(data, schemas.load("material"), path)
    _check_finite(data, path, "")
    if not data["name"].strip():
        raise ConfigError(path, "name", data["name"], "a non-empty string")
    psd = parse_psd(data["psd"], path)
    attempts = {
        attempt: ParameterRanges.from_mapping(ranges, path, f"calibration_attempts.{attempt}")
        for attempt, ranges in data["calibration_attempts"].items()
    }
    surrogate_ranges = ParameterRanges.from_mapping(
        data["surrogate_ranges"], path, "surrogate_ranges"
    )
    measurements = parse_measurements(data, path, heap_required=PRIMARY in measured)
    observables(measurements, measured, path)  # every one asked for is measured
    priors = parse_priors(data, path)
    check_within(priors, surrogate_ranges.lower, surrogate_ranges.upper, path, "surrogate_ranges")
    return Material(
        name=data["name"],
        density=float(data["density"]),
        collision_time=float(data["collision_time"]),
        measured_aor=next((m.value for m in measurements if m.name == PRIMARY), None),
        psd=psd,
        attempts=attempts,
        surrogate_ranges=surrogate_ranges,
        path=str(path),
        description=data.get("description", ""),
        psd_spec=_canonical(data["psd"]),
        measurements=measurements,
        elastic={key: _canonical(data[key]) for key in ELASTIC_KEYS if key in data},
        priors=priors,
    )


def _canonical(value):
    """Numbers as floats (so 2761 and 2761.0 give the same physics key), recursively."""
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in sorted(value.items())}
    if isinstance(value, list):
        return [_canonical(v) for v in value]
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    return value
