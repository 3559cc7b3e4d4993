"""Shared helpers for the DEM engine tests."""

import math

import numpy as np
import pytest

RHO = 2761.0
T_C = 6.8e-5


def sphere_mass(radius: float, density: float = RHO) -> float:
    return density * 4.0 / 3.0 * math.pi * radius**3


def lattice_packing(n: int, r_max: float, rng: np.random.Generator, spacing: float = 2.02):
    """n polydisperse spheres (radii 0.7-1.0 r_max) on a jittered cubic lattice, no overlaps."""
    side = math.ceil(n ** (1 / 3))
    grid = np.stack(np.meshgrid(*[np.arange(side)] * 3, indexing="ij"), -1).reshape(-1, 3)[:n]
    radii = rng.uniform(0.7, 1.0, n) * r_max
    jitter = rng.uniform(-0.01, 0.01, (n, 3)) * r_max
    return (grid + 0.5) * spacing * r_max + jitter, radii, side * spacing * r_max


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
