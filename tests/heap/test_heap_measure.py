"""AoR measures on synthetic heaps of known angle."""

import numpy as np
import pytest

from demcal.heap.measure import aor_center_of_mass, aor_profile

R = 1.0e-3  # pedestal radius (m)
r = 1.0e-5  # sphere radius (m): 50 sphere diameters across the pedestal radius


def lattice(height_of_surface) -> tuple[np.ndarray, np.ndarray]:
    """Equal spheres on a cubic lattice filling 0 < z + r < surface(rho) over the pedestal."""
    step = 2.0 * r
    g = np.arange(-R + r, R, step)
    z = np.arange(r, R * 2.0, step)
    x, y, zz = np.meshgrid(g, g, z, indexing="ij")
    pts = np.column_stack([x.ravel(), y.ravel(), zz.ravel()])
    rho = np.hypot(pts[:, 0], pts[:, 1])
    inside = (rho <= R) & (pts[:, 2] + r <= height_of_surface(rho))
    pts = pts[inside]
    return pts, np.full(len(pts), r)


@pytest.mark.parametrize("angle", [20.0, 33.0, 40.0])
def test_perfect_cone_gives_its_angle(angle):
    slope = np.tan(np.radians(angle))
    pts, radii = lattice(lambda rho: (R - rho) * slope)
    masses = radii**3
    # The discrete cone's mass centre sits a fraction of a diameter off the continuum value.
    assert aor_center_of_mass(pts, masses, R) == pytest.approx(angle, abs=1.0)
    assert aor_profile(pts, radii, R) == pytest.approx(angle, abs=1.0)


def test_flat_layer_is_nearly_zero():
    pts, radii = lattice(lambda rho: np.full_like(rho, 4 * r))
    masses = radii**3
    # Two layers: z_com = 2 r, atan(8 r / R) = 4.6 deg; the fitted surface is flat.
    assert aor_center_of_mass(pts, masses, R) == pytest.approx(
        np.degrees(np.arctan(4 * 2 * r / R)), abs=0.1
    )
    assert aor_profile(pts, radii, R) < 0.5


def test_mass_weighting_matters():
    pts = np.array([[0.0, 0.0, 1e-4], [0.5e-3, 0.0, 3e-4]])
    light_top = aor_center_of_mass(pts, np.array([10.0, 1.0]), R)
    heavy_top = aor_center_of_mass(pts, np.array([1.0, 10.0]), R)
    z_com = (10 * 1e-4 + 3e-4) / 11
    assert light_top == pytest.approx(np.degrees(np.arctan(4 * z_com / R)))
    assert heavy_top > light_top


def test_profile_needs_enough_bins():
    pts = np.array([[0.0, 0.0, r]])
    assert aor_profile(pts, np.array([r]), R) is None
