"""Analytic walls: planes, the solid pedestal cylinder, the casing (inside of a cylinder) and the
rotating drum (inside of a cylinder with a horizontal axis, turning about it)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from demcal.errors import ConfigError

PLANE, PEDESTAL, CASING, DRUM = 0, 1, 2, 3


def _nonneg(owner: str, key: str, value: float) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
        raise ConfigError(f"<{owner}>", key, value, "a number >= 0")


@dataclass(frozen=True)
class Plane:
    """Half-space wall through `point`; particles live on the side `normal` points to.

    `turns_with_drum`: the plane is an end wall of the drum of the same `Walls` (its normal
    along the drum's axis y) and turns with it as one rigid body, like a lab drum's glass
    window: its velocity at a point s is Omega x (s - axis), which its friction acts against
    (the drum's frame, as for `Drum`)."""

    point: tuple[float, float, float]
    normal: tuple[float, float, float]
    sliding_friction: float = 0.0
    rolling_friction: float = 0.0
    turns_with_drum: bool = False

    def __post_init__(self) -> None:
        n = np.asarray(self.normal, dtype=float)
        if n.shape != (3,) or not np.isfinite(n).all() or np.linalg.norm(n) == 0:
            raise ConfigError("<Plane>", "normal", self.normal, "a non-zero 3-vector")
        if np.asarray(self.point, dtype=float).shape != (3,):
            raise ConfigError("<Plane>", "point", self.point, "a 3-vector")
        _nonneg("Plane", "sliding_friction", self.sliding_friction)
        _nonneg("Plane", "rolling_friction", self.rolling_friction)


@dataclass(frozen=True)
class Pedestal:
    """Solid cylinder of `radius` about the z axis, top face z = 0, reaching down forever.

    Its contact point is the nearest point of the solid, so the rim acts as an edge.
    """

    radius: float
    sliding_friction: float
    rolling_friction: float

    def __post_init__(self) -> None:
        if not (isinstance(self.radius, int | float) and self.radius > 0):
            raise ConfigError("<Pedestal>", "radius", self.radius, "a number > 0")
        _nonneg("Pedestal", "sliding_friction", self.sliding_friction)
        _nonneg("Pedestal", "rolling_friction", self.rolling_friction)


@dataclass(frozen=True)
class Casing:
    """Inside of a cylinder of `radius` about the z axis, infinitely tall; frictionless."""

    radius: float
    sliding_friction: float = 0.0
    rolling_friction: float = 0.0

    def __post_init__(self) -> None:
        if not (isinstance(self.radius, int | float) and self.radius > 0):
            raise ConfigError("<Casing>", "radius", self.radius, "a number > 0")
        _nonneg("Casing", "sliding_friction", self.sliding_friction)
        _nonneg("Casing", "rolling_friction", self.rolling_friction)


@dataclass(frozen=True)
class Drum:
    """Inside of a cylinder of `radius` whose axis is parallel to y through (x, z) = `centre`,
    infinitely long, turning about +y at `angular_velocity` omega (rad/s; omega > 0 turns x
    towards -z, i.e. the bottom of the drum moves towards -x).

    The wall is a rigid body: its velocity at a point s is Omega x (s - axis), Omega = (0,
    omega, 0), and its angular velocity Omega enters the rolling velocity. The contact law sees
    the particle's velocities relative to that motion (v - Omega x (x_i - axis), w - Omega),
    which gives exactly the relative velocity at the contact point (physics.md) for sliding,
    rolling and the dashpots. With omega = 0 it is a plain static wall.
    """

    radius: float
    angular_velocity: float = 0.0
    centre: tuple[float, float] = (0.0, 0.0)
    sliding_friction: float = 0.0
    rolling_friction: float = 0.0

    def __post_init__(self) -> None:
        if not (isinstance(self.radius, int | float) and self.radius > 0):
            raise ConfigError("<Drum>", "radius", self.radius, "a number > 0")
        omega = self.angular_velocity
        if not (isinstance(omega, int | float) and math.isfinite(omega)):
            raise ConfigError("<Drum>", "angular_velocity", omega, "a finite number (rad/s)")
        centre = np.asarray(self.centre, dtype=float)
        if centre.shape != (2,) or not np.isfinite(centre).all():
            raise ConfigError("<Drum>", "centre", self.centre, "a finite (x, z) pair")
        _nonneg("Drum", "sliding_friction", self.sliding_friction)
        _nonneg("Drum", "rolling_friction", self.rolling_friction)


@dataclass(frozen=True)
class Walls:
    """All walls of a simulation. Each wall has its own friction and contact history."""

    planes: tuple[Plane, ...] = ()
    pedestal: Pedestal | None = None
    casing: Casing | None = None
    drum: Drum | None = None

    def __post_init__(self) -> None:
        for plane in self.planes:
            if not plane.turns_with_drum:
                continue
            if self.drum is None:
                raise ConfigError("<Walls>", "planes", plane, "turns_with_drum only with a drum")
            n = np.asarray(plane.normal, dtype=float)
            if n[0] != 0.0 or n[2] != 0.0:
                raise ConfigError(
                    "<Walls>", "planes", plane, "an end wall of the drum: a normal along y"
                )

    def all(self) -> list[Plane | Pedestal | Casing | Drum]:
        """Walls in kernel order: planes, then the pedestal, the casing and the drum."""
        return [
            *self.planes,
            *([self.pedestal] if self.pedestal else []),
            *([self.casing] if self.casing else []),
            *([self.drum] if self.drum else []),
        ]


def pack_walls(
    walls: list[Plane | Pedestal | Casing | Drum],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kernel arrays: kind (int64[W]), geometry (float64[W, 9]), friction (float64[W, 2]).

    Geometry: plane = (point, unit normal); pedestal and casing = (radius, 0, ...); drum =
    (radius, centre x, centre z, omega, 0, 0). Columns 6-8 of every wall: its rigid rotation
    about an axis parallel to y, (omega, axis x, axis z), zero for a wall at rest; the drum's
    and that of the planes that turn with it.
    """
    kind = np.zeros(len(walls), dtype=np.int64)
    geo = np.zeros((len(walls), 9), dtype=np.float64)
    mu = np.zeros((len(walls), 2), dtype=np.float64)
    drum = next((wall for wall in walls if isinstance(wall, Drum)), None)
    spin = (0.0, 0.0, 0.0) if drum is None else (drum.angular_velocity, *drum.centre)
    for row, wall in enumerate(walls):
        if isinstance(wall, Drum) or (isinstance(wall, Plane) and wall.turns_with_drum):
            geo[row, 6:] = spin
        mu[row] = wall.sliding_friction, wall.rolling_friction
        if isinstance(wall, Plane):
            n = np.asarray(wall.normal, dtype=float)
            # math, not np.linalg.norm (BLAS: its rounding depends on the CPU's kernel)
            unit_normal = n / math.sqrt(math.fsum(n * n))
            kind[row], geo[row, :3], geo[row, 3:6] = PLANE, wall.point, unit_normal
        elif isinstance(wall, Drum):
            kind[row] = DRUM
            geo[row, :4] = wall.radius, wall.centre[0], wall.centre[1], wall.angular_velocity
        else:
            kind[row] = PEDESTAL if isinstance(wall, Pedestal) else CASING
            geo[row, 0] = wall.radius
    return kind, geo, mu
