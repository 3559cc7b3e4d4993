"""Drum measures on synthetic beds: sign convention, top-profile fit, steadiness test; geometry
(the surface measure: test_drum_surface.py)."""

import math
from pathlib import Path

import numpy as np
import pytest

from demcal.drum.measure import (
    aor_center_of_mass,
    aor_profile,
    profile_fit,
    steady_start,
    window_means,
)
from demcal.drum.protocol import DrumGeometry
from demcal.materials import load_material

LIMESTONE = Path(__file__).resolve().parents[2] / "config/materials/limestone.yaml"
R_DRUM = 1e-2
R = 2e-4


def _bed(theta_deg: float, fill: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    """Spheres on a square lattice (x-z) filling the drum below a flat surface through
    the axis' normal at theta: lifted on the -x side for theta > 0."""
    t = math.radians(theta_deg)
    normal = np.array([-math.sin(t), -math.cos(t)])  # from the axis towards the bed
    g = np.arange(-R_DRUM, R_DRUM, 2 * R) + R
    x, z = (a.ravel() for a in np.meshgrid(g, g))
    depth_of_surface = R_DRUM * (1 - 2 * fill)  # surface line: distance from the axis
    inside = (np.hypot(x, z) < R_DRUM - R) & (x * normal[0] + z * normal[1] > depth_of_surface)
    pos = np.column_stack([x[inside], np.zeros(inside.sum()), z[inside]])
    return pos, np.full(len(pos), R)


@pytest.mark.parametrize("theta", [0.0, 25.0, 40.0, -30.0])
def test_centre_of_mass_angle_and_profile_slope_of_a_tilted_bed(theta):
    pos, radii = _bed(theta)
    masses = np.ones(len(radii))
    assert aor_center_of_mass(pos, masses) == pytest.approx(theta, abs=1.0)
    assert aor_profile(pos, radii, R_DRUM) == pytest.approx(theta, abs=2.5)


def test_sign_is_mercurydpm_atan_x_over_z_in_the_fourth_quadrant():
    pos = np.array([[-0.3, 0.0, -0.5], [-0.1, 0.0, -0.7]])
    masses = np.array([1.0, 3.0])
    com = masses @ pos / masses.sum()
    assert aor_center_of_mass(pos, masses) == pytest.approx(
        math.degrees(math.atan(com[0] / com[2]))
    )
    assert aor_center_of_mass(pos * [-1, 1, 1], masses) < 0  # lifted the other way


def test_profile_fit_needs_a_surface():
    assert profile_fit(np.zeros((0, 3)), np.zeros(0), R_DRUM) is None
    assert aor_profile(np.array([[0.0, 0.0, -0.009]]), np.array([R]), R_DRUM) is None


def test_steadiness_test_on_windows():
    signal = np.concatenate([np.linspace(0, 30, 40), 30 + 0.1 * np.sin(np.arange(60))])
    means = window_means(signal, 10)
    assert len(means) == 10 and steady_start(means, 0.5) == 4
    assert steady_start(np.array([1.0, 3.0, 5.0]), 0.5) is None
    assert len(window_means(np.arange(25.0), 10)) == 2  # incomplete windows are left out


def test_geometry_is_mercurydpm_calibration_drum_at_f_15():
    psd = load_material(LIMESTONE).psd
    g = DrumGeometry.from_psd(psd, 15)
    assert g.radius == pytest.approx(max(15 * psd.d50, 2 * psd.d_max))
    assert g.depth == pytest.approx(max(4.5 * psd.d50, 1.2 * psd.d_max))
    small = DrumGeometry.from_psd(psd, 2)
    assert small.radius == pytest.approx(2 * psd.d_max) and small.depth == pytest.approx(
        1.2 * psd.d_max
    )
    assert g.angular_velocity(0.06) == pytest.approx(0.06 * math.sqrt(9.81 / g.radius))
