"""Random sequential insertion of non-overlapping spheres into an upright cylinder.

The heap fills its casing with it; the drum fills a cylinder of its radius and depth and turns
the packing onto its axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

import demcal.dem  # noqa: F401  (sets numba's code-generation target before this module's kernel)
from demcal.materials.psd import PSD

#: Consecutive failed placements of one particle before the fill height is raised by 5 %.
STALL_ATTEMPTS = 100_000


@dataclass(frozen=True)
class Cylinder:
    """The space particles are inserted into: radius R, height H (metres), axis along z from
    z = 0."""

    radius: float
    height: float


@numba.njit(cache=True)
def _insert_kernel(radii, pos, n_placed, R, H, cell, rng, max_attempts):
    """Place radii[n_placed:] one by one at uniform random points inside the cylinder.

    A candidate (x, y, z) with x^2 + y^2 <= (R - r)^2 and r <= z <= H - r is accepted when it
    overlaps no placed sphere (checked in the 27 neighbouring cells of a linked-cell grid of
    cell size >= the largest diameter). Returns the number placed when all are placed or when
    one particle failed `max_attempts` times (the caller then raises H).
    """
    n_total = radii.shape[0]
    nc_xy = max(1, int(2.0 * R / cell))
    nc_z = max(1, int(H / cell))
    cxy = 2.0 * R / nc_xy
    cz = H / nc_z
    head = -np.ones(nc_xy * nc_xy * nc_z, dtype=np.int64)
    nxt = -np.ones(n_total, dtype=np.int64)
    for i in range(n_placed):
        ix = min(nc_xy - 1, max(0, int((pos[i, 0] + R) / cxy)))
        iy = min(nc_xy - 1, max(0, int((pos[i, 1] + R) / cxy)))
        iz = min(nc_z - 1, max(0, int(pos[i, 2] / cz)))
        c = (iz * nc_xy + iy) * nc_xy + ix
        nxt[i] = head[c]
        head[c] = i
    for i in range(n_placed, n_total):
        r = radii[i]
        placed = False
        for _ in range(max_attempts):
            # Uniform in the disc of radius R - r (rejection from the square) and in z.
            x = (2.0 * rng.random() - 1.0) * (R - r)
            y = (2.0 * rng.random() - 1.0) * (R - r)
            z = r + rng.random() * (H - 2.0 * r)
            if x * x + y * y > (R - r) * (R - r):
                continue
            ix = min(nc_xy - 1, max(0, int((x + R) / cxy)))
            iy = min(nc_xy - 1, max(0, int((y + R) / cxy)))
            iz = min(nc_z - 1, max(0, int(z / cz)))
            ok = True
            for jz in range(max(0, iz - 1), min(nc_z, iz + 2)):
                for jy in range(max(0, iy - 1), min(nc_xy, iy + 2)):
                    for jx in range(max(0, ix - 1), min(nc_xy, ix + 2)):
                        j = head[(jz * nc_xy + jy) * nc_xy + jx]
                        while j >= 0:
                            dx = x - pos[j, 0]
                            dy = y - pos[j, 1]
                            dz = z - pos[j, 2]
                            rr = r + radii[j]
                            if dx * dx + dy * dy + dz * dz < rr * rr:
                                ok = False
                                break
                            j = nxt[j]
                        if not ok:
                            break
                    if not ok:
                        break
                if not ok:
                    break
            if ok:
                pos[i, 0] = x
                pos[i, 1] = y
                pos[i, 2] = z
                c = (iz * nc_xy + iy) * nc_xy + ix
                nxt[i] = head[c]
                head[c] = i
                placed = True
                break
        if not placed:
            return i
    return n_total


@dataclass(frozen=True)
class Packing:
    """Inserted spheres: positions (n, 3) and radii (n,) in metres; fill height reached."""

    positions: np.ndarray
    radii: np.ndarray
    height: float


def _cubes(d: np.ndarray) -> np.ndarray:
    # d * d * d, not d**3: numpy's power is CPU-dispatched (AVX-512 rounds differently).
    return d * d * d


def _mean_volume(psd: PSD, seed: int) -> float:
    """The mean particle volume of 4096 diameters drawn from the PSD with `seed`."""
    return np.pi / 6.0 * np.mean(_cubes(psd.sample(4096, np.random.default_rng(seed))))


def expected_count(psd: PSD, solid_volume: float) -> int:
    """About how many particles a solid volume of this PSD holds (before inserting any)."""
    return int(math.ceil(solid_volume / _mean_volume(psd, 0)))


def insert_particles(psd: PSD, geometry: Cylinder, solid_fraction: float, seed: int) -> Packing:
    """Random sequential insertion until the solid volume reaches solid_fraction * pi R^2 H.

    Diameters and positions are drawn from one numpy Generator of `seed` (the kernel consumes
    it inside numba), so a seed fixes the packing. If one particle
    cannot be placed in STALL_ATTEMPTS tries, the fill height is raised by 5 % and insertion
    continues (the target volume stays that of the original H).
    """
    rng = np.random.default_rng(seed)
    R, H = geometry.radius, geometry.height
    target = solid_fraction * np.pi * R**2 * H
    # Draw diameters until their volume reaches the target; the last one crosses it.
    mean_volume = _mean_volume(psd, seed + 1)
    chunks, volume = [], 0.0
    while volume < target:
        d = psd.sample(int(1.1 * (target - volume) / mean_volume) + 16, rng)
        chunks.append(d)
        volume += np.pi / 6.0 * np.sum(_cubes(d))
    diameters = np.concatenate(chunks)
    n = int(np.searchsorted(np.cumsum(np.pi / 6.0 * _cubes(diameters)), target)) + 1
    radii = np.ascontiguousarray(diameters[:n] / 2.0, dtype=np.float64)
    pos = np.zeros((n, 3), dtype=np.float64)
    placed = 0
    cell = 2.0 * float(radii.max())
    while placed < n:
        placed = _insert_kernel(radii, pos, placed, R, H, cell, rng, STALL_ATTEMPTS)
        if placed < n:
            H *= 1.05
    return Packing(positions=pos, radii=radii, height=H)
