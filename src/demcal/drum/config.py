"""Drum-test settings (`DrumConfig`): defaults, allowed ranges, validation.

The drum is not (yet) part of the workflow config schema, so this module is the single source
of its defaults and ranges (`SPEC`); the CLI takes its option defaults from here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, fields

from demcal.errors import ConfigError
from demcal.heap.config import ADHESION_MASSES, REST_CRITERIA, adhesion_reference_mass

#: Setting -> (type, lower bound, upper bound, lower bound inclusive, help). Strings: the
#: choices instead of bounds.
SPEC: dict[str, tuple] = {
    "size_factor": (
        float,
        0.0,
        math.inf,
        False,
        "f: drum radius max(f d50, 4 r_max), depth max(0.3 f d50, 2.4 r_max) "
        "(MercuryDPM's CalibrationDrum at f = 15)",
    ),
    "fill_fraction": (float, 0.0, 0.3, False, "solid volume of the particles / drum volume"),
    "froude": (float, 0.0, 1.0, False, "Froude number Fr: omega = Fr sqrt(g / R_drum)"),
    "dt_fraction": (float, 0.0, 0.2, False, "time step as a fraction of the collision time"),
    "check_interval": (int, 1, math.inf, True, "time steps between samples of the signal"),
    "rest_ratio": (float, 0.0, 1.0, False, "settled when E_kin < X * E_ref"),
    "rest_criterion": (str, REST_CRITERIA, None, None, "E_ref of the settling test"),
    "steady_window": (
        float,
        0.0,
        math.inf,
        False,
        "length of the windows of the steadiness test, in drum revolutions",
    ),
    "steady_tolerance": (
        float,
        0.0,
        math.inf,
        False,
        "steady when the mean AoR of two successive windows differs by less (degrees)",
    ),
    "measure_windows": (
        int,
        2,
        math.inf,
        True,
        "windows averaged into the AoR, the two that passed the steadiness test included",
    ),
    "max_sim_time": (float, 0.0, math.inf, False, "limit on simulated time (s) -> timeout"),
    "max_wall_time": (float, 0.0, math.inf, False, "limit on wall time (s) -> timeout"),
    "max_overlap_fraction": (
        float,
        0.0,
        math.inf,
        False,
        "overlap / smaller radius beyond which the run is unstable",
    ),
    "adhesion_mass": (str, ADHESION_MASSES, None, None, "m_a of F_max = Bo g m_a (as the heap)"),
    "threads": (int, 1, math.inf, True, "numba threads of the DEM engine"),
}
#: Fields that limit how a run is carried out but not what it computes (not in the cache key).
NOT_PHYSICS = ("max_wall_time", "snapshot")


def allowed(name: str) -> str:
    """What a setting accepts, in words."""
    kind, lo, hi, closed, _ = SPEC[name]
    if kind is str:
        return f"one of {', '.join(lo)}"
    what = "an integer" if kind is int else "a number"
    low = f"{what} >= {lo:g}" if closed else f"{what} > {lo:g}"
    return low if math.isinf(hi) else f"{low} and <= {hi:g}"


def _checked(name: str, value, file: object, key_name: Callable[[str], str]):
    kind, lo, hi, closed, _ = SPEC[name]
    if kind is str:
        ok = isinstance(value, str) and value in lo
    elif isinstance(value, bool) or not isinstance(value, int | float):
        ok = False
    else:
        ok = (
            math.isfinite(value)
            and (value >= lo if closed else value > lo)
            and value <= hi
            and (kind is float or float(value).is_integer())
        )
    if not ok:
        raise ConfigError(file, key_name(name), value, allowed(name))
    return kind(value)


@dataclass(frozen=True)
class DrumConfig:
    """How one drum test is built and run (docs/drum_test.md). Ranges: `SPEC`.

    >>> DrumConfig().froude, DrumConfig(size_factor=6).size_factor
    (0.06, 6.0)
    """

    size_factor: float = 15.0
    fill_fraction: float = 0.25
    froude: float = 0.06
    dt_fraction: float = 0.05
    check_interval: int = 1000
    rest_ratio: float = 0.01
    rest_criterion: str = "elastic"
    steady_window: float = 0.1
    steady_tolerance: float = 0.5
    measure_windows: int = 5
    max_sim_time: float = 10.0
    max_wall_time: float = 3600.0
    max_overlap_fraction: float = 0.5
    adhesion_mass: str = "mercurydpm"
    threads: int = 1
    snapshot: bool = False

    def __post_init__(self) -> None:
        for name in SPEC:
            value = _checked(name, getattr(self, name), "<drum config>", str)
            object.__setattr__(self, name, value)
        if not isinstance(self.snapshot, bool):
            raise ConfigError("<drum config>", "snapshot", self.snapshot, "true or false")

    @classmethod
    def from_settings(
        cls,
        values: Mapping,
        file: object = "<drum config>",
        key_name: Callable[[str], str] = str,
    ) -> DrumConfig:
        """Validate settings (any fields; missing ones take the defaults); the first problem
        raises one ConfigError naming file, key_name(key), the value and what is allowed."""
        known = [f.name for f in fields(cls)]
        out = {}
        for name, value in values.items():
            if name not in known:
                raise ConfigError(file, key_name(name), value, f"one of {', '.join(known)}")
            if name == "snapshot":
                if not isinstance(value, bool):
                    raise ConfigError(file, key_name(name), value, "true or false")
                out[name] = value
            else:
                out[name] = _checked(name, value, file, key_name)
        return cls(**out)

    def as_dict(self) -> dict:
        return asdict(self)

    def physics_dict(self) -> dict:
        """The settings that decide what a run computes: the run cache keys on these."""
        return {k: v for k, v in asdict(self).items() if k not in NOT_PHYSICS}

    def adhesion_reference_mass(self, density: float, d50: float) -> float:
        """m_a of F_max = Bo g m_a (kg), as the heap test's (`heap.config`)."""
        return adhesion_reference_mass(self.adhesion_mass, density, d50)


def defaults() -> dict:
    """Default of every DrumConfig field."""
    return DrumConfig().as_dict()
