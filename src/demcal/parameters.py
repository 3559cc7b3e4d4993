"""The four calibrated contact parameters, their canonical order and their ranges."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from demcal.errors import ConfigError

#: Canonical order of the calibrated parameters everywhere (sample files, arrays, models).
PARAMETERS: tuple[str, ...] = ("restitution", "sliding_friction", "rolling_friction", "bond_number")

#: Symbols used in figures and reports.
SYMBOLS = {
    "restitution": "e",
    "sliding_friction": "mu_s",
    "rolling_friction": "mu_r",
    "bond_number": "Bo",
}

#: Physically meaningful limits: (lowest allowed, highest allowed).
PHYSICAL_LIMITS = {
    "restitution": (0.0, 1.0),
    "sliding_friction": (0.0, np.inf),
    "rolling_friction": (0.0, np.inf),
    "bond_number": (0.0, np.inf),
}


@dataclass(frozen=True)
class ParameterRanges:
    """Closed box [lower, upper] per parameter, in the canonical order of PARAMETERS."""

    lower: tuple[float, ...]
    upper: tuple[float, ...]

    @classmethod
    def from_mapping(cls, ranges: dict, file: object = "<config>", key: str = "ranges"):
        """Build from {name: [min, max]}; every parameter must be present, min <= max."""
        if not isinstance(ranges, dict):
            raise ConfigError(file, key, ranges, "a mapping {parameter: [min, max]}")
        unknown = sorted(set(ranges) - set(PARAMETERS))
        if unknown:
            raise ConfigError(
                file,
                f"{key}.{unknown[0]}",
                ranges[unknown[0]],
                f"one of the parameters {', '.join(PARAMETERS)}",
            )
        lower, upper = [], []
        for name in PARAMETERS:
            full_key = f"{key}.{name}"
            if name not in ranges:
                raise ConfigError(file, full_key, None, "a range [min, max] (key is missing)")
            pair = ranges[name]
            if (
                not isinstance(pair, list | tuple)
                or len(pair) != 2
                or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in pair)
            ):
                raise ConfigError(file, full_key, pair, "a list of two numbers [min, max]")
            lo, hi = float(pair[0]), float(pair[1])
            phys_lo, phys_hi = PHYSICAL_LIMITS[name]
            if not (phys_lo <= lo <= hi <= phys_hi):
                raise ConfigError(file, full_key, pair, f"{phys_lo} <= min <= max <= {phys_hi}")
            lower.append(lo)
            upper.append(hi)
        return cls(tuple(lower), tuple(upper))

    @property
    def lower_array(self) -> np.ndarray:
        return np.asarray(self.lower, dtype=float)

    @property
    def upper_array(self) -> np.ndarray:
        return np.asarray(self.upper, dtype=float)

    def to_unit(self, values: np.ndarray) -> np.ndarray:
        """Map parameter values (n, 4) to [0, 1]^4 (a zero-width range maps to 0)."""
        width = np.where(
            self.upper_array > self.lower_array, self.upper_array - self.lower_array, 1.0
        )
        return (np.asarray(values, dtype=float) - self.lower_array) / width

    def from_unit(self, unit: np.ndarray) -> np.ndarray:
        """Map points of [0, 1]^4 (n, 4) onto the box."""
        return self.lower_array + np.asarray(unit, dtype=float) * (
            self.upper_array - self.lower_array
        )

    def as_dict(self) -> dict[str, list[float]]:
        bounds = zip(PARAMETERS, self.lower, self.upper, strict=True)
        return {name: [lo, hi] for name, lo, hi in bounds}
