"""Material files (`config/materials/<name>.yaml`) parsed into a frozen, validated `Material`."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from demcal.errors import ConfigError
from demcal.materials.psd import PSD, LogNormalPSD, TablePSD
from demcal.parameters import ParameterRanges

REQUIRED = (
    "name",
    "density",
    "collision_time",
    "measured_aor",
    "psd",
    "calibration_attempts",
    "surrogate_ranges",
)
OPTIONAL = ("description",)


@dataclass(frozen=True)
class Material:
    """A reference material: bulk data, PSD and the parameter ranges to calibrate in.

    density in kg/m^3, collision_time in s, measured_aor in degrees; `attempts` maps an attempt
    name (e.g. ``default``) to its ranges.
    """

    name: str
    density: float
    collision_time: float
    measured_aor: float
    psd: PSD
    attempts: dict[str, ParameterRanges]
    surrogate_ranges: ParameterRanges
    path: str
    description: str = ""
    psd_spec: dict | None = None  # the file's `psd:` mapping, numbers as floats

    def physics(self) -> dict:
        """What a heap run's numbers depend on from this file (not the name, description,
        target or ranges): density, collision time and the PSD as given."""
        return {
            "density": self.density,
            "collision_time": self.collision_time,
            "psd": self.psd_spec,
        }

    def particle_mass(self, diameter: float) -> float:
        """m = rho pi d^3 / 6 (kg)."""
        return self.density * np.pi * diameter**3 / 6.0


def _number(
    file, key, value, allowed: str, lo: float, hi: float = np.inf, lo_open: bool = False
) -> float:
    if not isinstance(value, int | float) or isinstance(value, bool) or not np.isfinite(value):
        raise ConfigError(file, key, value, allowed)
    if value < lo or value > hi or (lo_open and value == lo):
        raise ConfigError(file, key, value, allowed)
    return float(value)


def _number_list(file, key, value, allowed: str, min_len: int) -> list[float]:
    if (
        not isinstance(value, list)
        or len(value) < min_len
        or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v) for v in value
        )
    ):
        raise ConfigError(file, key, value, allowed)
    return [float(v) for v in value]


def _check_keys(file, prefix: str, mapping: dict, required, optional=()) -> None:
    for key in mapping:
        if key not in required and key not in optional:
            raise ConfigError(
                file,
                f"{prefix}{key}",
                mapping[key],
                f"one of the keys {', '.join((*required, *optional))}",
            )
    for key in required:
        if key not in mapping:
            raise ConfigError(file, f"{prefix}{key}", None, "a value (key is missing)")


def parse_psd(spec: object, file: object = "<config>", key: str = "psd") -> PSD:
    """Validate a `psd:` mapping (kind table or lognormal) and build the PSD."""
    if not isinstance(spec, dict):
        raise ConfigError(file, key, spec, "a mapping with 'kind: table' or 'kind: lognormal'")
    kind = spec.get("kind")
    if kind == "table":
        _check_keys(file, f"{key}.", spec, ("kind", "diameters_um", "cumulative_volume_percent"))
        d = _number_list(
            file,
            f"{key}.diameters_um",
            spec["diameters_um"],
            "a list of >= 2 diameters in micrometres",
            2,
        )
        p = _number_list(
            file,
            f"{key}.cumulative_volume_percent",
            spec["cumulative_volume_percent"],
            "a list of >= 2 percentages in [0, 100]",
            2,
        )
        if len(p) != len(d):
            raise ConfigError(
                file,
                f"{key}.cumulative_volume_percent",
                spec["cumulative_volume_percent"],
                f"as many values as diameters_um ({len(d)})",
            )
        if d[0] <= 0 or any(b <= a for a, b in zip(d, d[1:], strict=False)):
            raise ConfigError(
                file,
                f"{key}.diameters_um",
                spec["diameters_um"],
                "positive diameters, strictly increasing",
            )
        if any(v < 0 or v > 100 for v in p):
            raise ConfigError(
                file,
                f"{key}.cumulative_volume_percent",
                spec["cumulative_volume_percent"],
                "percentages in [0, 100]",
            )
        if any(b < a for a, b in zip(p, p[1:], strict=False)) or p[-1] <= p[0]:
            raise ConfigError(
                file,
                f"{key}.cumulative_volume_percent",
                spec["cumulative_volume_percent"],
                "non-decreasing percentages, last > first",
            )
        if (p[0] > 0 and p[1] == p[0]) or (p[-1] < 100 and p[-1] == p[-2]):
            raise ConfigError(
                file,
                f"{key}.cumulative_volume_percent",
                spec["cumulative_volume_percent"],
                "end segments with a rising percentage (they are extended linearly to 0 and 100 %)",
            )
        return TablePSD.from_table(d, p)
    if kind == "lognormal":
        _check_keys(file, f"{key}.", spec, ("kind", "median_um", "geometric_std", "basis"))
        median = _number(
            file,
            f"{key}.median_um",
            spec["median_um"],
            "a diameter in micrometres > 0",
            0.0,
            lo_open=True,
        )
        gsd = _number(
            file,
            f"{key}.geometric_std",
            spec["geometric_std"],
            "a geometric standard deviation > 1",
            1.0,
            lo_open=True,
        )
        if spec["basis"] not in ("volume", "number"):
            raise ConfigError(file, f"{key}.basis", spec["basis"], "'volume' or 'number'")
        return LogNormalPSD(median * 1e-6, gsd, spec["basis"])
    raise ConfigError(file, f"{key}.kind", kind, "'table' or 'lognormal'")


def load_material(path: str | Path) -> Material:
    """Read and validate a material YAML file; any problem raises one `ConfigError`.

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
    _check_keys(path, "", data, REQUIRED, OPTIONAL)

    name = data["name"]
    if not isinstance(name, str) or not name.strip():
        raise ConfigError(path, "name", name, "a non-empty string")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ConfigError(path, "description", description, "a string")
    density = _number(
        path, "density", data["density"], "a density in kg/m^3 > 0", 0.0, lo_open=True
    )
    collision_time = _number(
        path,
        "collision_time",
        data["collision_time"],
        "a collision time in s > 0",
        0.0,
        lo_open=True,
    )
    measured_aor = _number(
        path,
        "measured_aor",
        data["measured_aor"],
        "an angle in degrees in (0, 90)",
        0.0,
        90.0,
        lo_open=True,
    )
    psd = parse_psd(data["psd"], path)

    attempts_spec = data["calibration_attempts"]
    if not isinstance(attempts_spec, dict) or not attempts_spec:
        raise ConfigError(
            path,
            "calibration_attempts",
            attempts_spec,
            "a non-empty mapping {attempt name: {parameter: [min, max]}}",
        )
    attempts = {}
    for attempt, ranges in attempts_spec.items():
        if not isinstance(attempt, str) or not attempt.isidentifier():
            raise ConfigError(
                path,
                "calibration_attempts",
                attempt,
                "attempt names made of letters, digits and '_'",
            )
        attempts[attempt] = ParameterRanges.from_mapping(
            ranges, path, f"calibration_attempts.{attempt}"
        )
    surrogate_ranges = ParameterRanges.from_mapping(
        data["surrogate_ranges"], path, "surrogate_ranges"
    )
    return Material(
        name=name,
        density=density,
        collision_time=collision_time,
        measured_aor=measured_aor,
        psd=psd,
        attempts=attempts,
        surrogate_ranges=surrogate_ranges,
        path=str(path),
        description=description,
        psd_spec=_canonical(data["psd"]),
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
