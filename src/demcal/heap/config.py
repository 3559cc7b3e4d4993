"""Heap-test settings (`HeapConfig`) and validation of the four contact parameters."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, fields

import numpy as np

from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS, PHYSICAL_LIMITS

REST_CRITERIA = ("elastic", "potential")
#: Mass m_a in the adhesion limit F_max = Bo g m_a (physics.md): MercuryDPM's CalibrationHeap
#: passes the d50 diameter as a radius, rho (4/3) pi d50^3; the textbook one is rho pi d50^3 / 6.
ADHESION_MASSES = ("mercurydpm", "d50_particle")


@dataclass(frozen=True)
class HeapConfig:
    """How one heap test is built and run (see docs/heap_test.md).

    size_factor      f in R = max(f d_num50, 3 d50, d_max)
    dt_fraction      time step dt = collision_time * dt_fraction
    check_interval   steps between energy checks (rest, limits, log line)
    rest_ratio       at rest when E_kin < rest_ratio * E_ref
    rest_criterion   E_ref: "elastic" (contact energy, the reference code) or "potential"
    solid_fraction   inserted solid volume / (pi R^2 H)
    measure_window   simulated time (s) of repeated AoR measurement after the first rest
    max_sim_time     limit (s) on the simulated time of the whole run -> status timeout
    max_wall_time    limit (s) on the wall time of the whole run -> status timeout
    max_overlap_fraction  overlap / smaller radius beyond which the run is `unstable`
    adhesion_mass    m_a of F_max = Bo g m_a: "mercurydpm" (rho 4/3 pi d50^3, the reference
                     code's, 8x) or "d50_particle" (rho pi d50^3 / 6)
    threads          numba threads of the DEM engine
    snapshot         write a VTK file and a PNG of the final heap
    """

    size_factor: float = 8.0
    dt_fraction: float = 0.05
    check_interval: int = 1000
    rest_ratio: float = 0.01
    rest_criterion: str = "elastic"
    solid_fraction: float = 0.3
    measure_window: float = 0.05
    max_sim_time: float = 5.0
    max_wall_time: float = 3600.0
    max_overlap_fraction: float = 0.5
    adhesion_mass: str = "mercurydpm"
    threads: int = 1
    snapshot: bool = False

    def __post_init__(self) -> None:
        self.validate()

    def validate(
        self, file: object = "<heap config>", key_name: Callable[[str], str] = str
    ) -> None:
        """Raise ConfigError for the first invalid field; key_name maps a field to its key."""

        def bad(name: str, allowed: str):
            raise ConfigError(file, key_name(name), getattr(self, name), allowed)

        def number(name: str, lo: float, hi: float = np.inf, lo_open: bool = True) -> None:
            v = getattr(self, name)
            if (
                not isinstance(v, int | float)
                or isinstance(v, bool)
                or not np.isfinite(v)
                or v < lo
                or v > hi
                or (lo_open and v == lo)
            ):
                op = ">" if lo_open else ">="
                bad(name, f"a number {op} {lo}" + (f" and <= {hi}" if np.isfinite(hi) else ""))

        number("size_factor", 0.0)
        number("dt_fraction", 0.0)
        number("rest_ratio", 0.0)
        number("solid_fraction", 0.0, 0.5)
        number("measure_window", 0.0, lo_open=False)
        number("max_sim_time", 0.0)
        number("max_wall_time", 0.0)
        number("max_overlap_fraction", 0.0, 1.0)
        for name in ("check_interval", "threads"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                bad(name, "an integer >= 1")
        if self.rest_criterion not in REST_CRITERIA:
            bad("rest_criterion", " or ".join(REST_CRITERIA))
        if self.adhesion_mass not in ADHESION_MASSES:
            bad("adhesion_mass", " or ".join(ADHESION_MASSES))
        if not isinstance(self.snapshot, bool):
            bad("snapshot", "true or false")

    @classmethod
    def from_mapping(
        cls, mapping: dict, file: object = "<heap config>", key: str = "heap"
    ) -> HeapConfig:
        """Build from a config mapping (e.g. the workflow's `heap:` section); unknown keys fail."""
        if not isinstance(mapping, dict):
            raise ConfigError(file, key, mapping, "a mapping of heap settings")
        names = [f.name for f in fields(cls)]
        for k, v in mapping.items():
            if k not in names:
                raise ConfigError(file, f"{key}.{k}", v, f"one of {', '.join(names)}")
        defaults = cls()
        values = {n: mapping.get(n, getattr(defaults, n)) for n in names}
        # Validate on an unchecked instance so the error names this file and key.
        obj = object.__new__(cls)
        for n, v in values.items():
            object.__setattr__(obj, n, v)
        obj.validate(file, lambda name: f"{key}.{name}")
        return cls(**values)

    def as_dict(self) -> dict:
        return asdict(self)

    def adhesion_reference_mass(self, density: float, d50: float) -> float:
        """m_a of F_max = Bo g m_a for this config's `adhesion_mass` definition (kg)."""
        radius = d50 if self.adhesion_mass == "mercurydpm" else 0.5 * d50
        return density * 4.0 / 3.0 * np.pi * radius**3


def validate_parameters(
    parameters: dict, file: object = "<parameters>", key_name: Callable[[str], str] = str
) -> dict[str, float]:
    """Check the four contact parameters (e in [0, 1], the others >= 0); return them as floats."""
    if not isinstance(parameters, dict):
        raise ConfigError(file, "parameters", parameters, f"a mapping of {', '.join(PARAMETERS)}")
    for name in parameters:
        if name not in PARAMETERS:
            raise ConfigError(
                file, key_name(name), parameters[name], f"one of {', '.join(PARAMETERS)}"
            )
    out = {}
    for name in PARAMETERS:
        key = key_name(name)
        if name not in parameters:
            raise ConfigError(file, key, None, "a value (it is missing)")
        v = parameters[name]
        lo, hi = PHYSICAL_LIMITS[name]
        allowed = f"a number in [{lo}, {hi}]" if np.isfinite(hi) else f"a number >= {lo}"
        if (
            not isinstance(v, int | float)
            or isinstance(v, bool)
            or not np.isfinite(v)
            or not lo <= v <= hi
        ):
            raise ConfigError(file, key, v, allowed)
        out[name] = float(v)
    return out
