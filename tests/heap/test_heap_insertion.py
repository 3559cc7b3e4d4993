"""Geometry and random sequential insertion into the casing."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from demcal.bulk.insertion import insert_particles
from demcal.heap.geometry import HeapGeometry
from demcal.materials import TablePSD

PSD = TablePSD.from_table([97, 138, 194], [10, 50, 90])


def test_pedestal_radius_rule():
    assert HeapGeometry.from_psd(PSD, 15).radius == pytest.approx(15 * PSD.d_num50)
    # Small f: three volume-median diameters win.
    g = HeapGeometry.from_psd(PSD, 1.0)
    assert g.radius == pytest.approx(3 * PSD.d50) and g.height == pytest.approx(3 * g.radius)
    wide = TablePSD.from_table([10, 20, 300], [10, 90, 95])  # a few coarse grains
    assert HeapGeometry.from_psd(wide, 0.5).radius == pytest.approx(wide.d_max)


@pytest.mark.parametrize("f", [3.0, 6.0])
def test_insertion_reaches_target_without_overlaps(f):
    geometry = HeapGeometry.from_psd(PSD, f)
    packing = insert_particles(PSD, geometry, 0.3, seed=4)
    pos, radii = packing.positions, packing.radii
    solid = np.sum(4 / 3 * np.pi * radii**3)
    target = 0.3 * np.pi * geometry.radius**2 * geometry.height
    # The last particle crosses the target volume.
    assert target <= solid < target + 4 / 3 * np.pi * radii.max() ** 3
    # Inside the casing and above the pedestal, within the (possibly raised) fill height.
    assert np.all(np.hypot(pos[:, 0], pos[:, 1]) + radii <= geometry.radius * (1 + 1e-12))
    assert np.all(pos[:, 2] - radii >= 0)
    assert np.all(pos[:, 2] + radii <= packing.height * (1 + 1e-12))
    assert geometry.height <= packing.height
    # No two spheres overlap.
    pairs = cKDTree(pos).query_pairs(2 * radii.max(), output_type="ndarray")
    dist = np.linalg.norm(pos[pairs[:, 0]] - pos[pairs[:, 1]], axis=1)
    assert np.all(dist >= radii[pairs[:, 0]] + radii[pairs[:, 1]])


def test_insertion_is_seeded():
    geometry = HeapGeometry.from_psd(PSD, 3.0)
    a = insert_particles(PSD, geometry, 0.3, seed=1)
    b = insert_particles(PSD, geometry, 0.3, seed=1)
    c = insert_particles(PSD, geometry, 0.3, seed=2)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.radii, b.radii)
    assert not np.array_equal(a.radii[:10], c.radii[:10])


def test_stalled_insertion_raises_the_fill_height():
    geometry = HeapGeometry.from_psd(PSD, 3.0)
    # 45 % solid cannot be reached by random sequential insertion in H: H must grow.
    packing = insert_particles(PSD, geometry, 0.45, seed=3)
    assert packing.height > geometry.height
    solid = np.sum(4 / 3 * np.pi * packing.radii**3)
    assert solid >= 0.45 * np.pi * geometry.radius**2 * geometry.height
