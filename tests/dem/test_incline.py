"""A sphere on an incline (gravity tilted by theta instead of the plane).

Static balance on the plane: F_n = m g cos(theta), F_t = m g sin(theta); the friction torque
about the centre is a F_t with the wall lever arm a = r - delta (the contact point is the
nearest wall point). Sliding stops when F_t <= mu_s F_n: tan(theta) <= mu_s. Rolling stops when
a F_t <= mu_r l F_n with l = r: tan(theta) <= mu_r r / (r - delta), delta = m g cos(theta) / k.
Gravity is tilted slowly (quasi-static) so that no loading overshoot can trip the cap.
"""

import math

import numpy as np
import pytest

from demcal.dem import ContactModel, Plane, Simulation, Walls
from tests.dem.conftest import RHO, T_C, sphere_mass

R = 1e-4
M = sphere_mass(R)
TOLERANCE = 1e-3 * R


def _displacement(theta_deg, mu_s, mu_r):
    model = ContactModel.from_collision(T_C, 0.2, M)
    walls = Walls(planes=(Plane((0, 0, 0), (0, 0, 1), mu_s, mu_r),))
    z0 = R - M * 9.81 / model.stiffness
    sim = Simulation([[0.0, 0.0, z0]], [R], RHO, model, walls, T_C / 20)
    for theta in np.linspace(0.0, math.radians(theta_deg), 40):
        sim.gravity = (9.81 * math.sin(theta), 0.0, -9.81 * math.cos(theta))
        assert sim.run(250).ok
    start = sim.positions[0, 0]
    assert sim.run(3000).ok
    return abs(sim.positions[0, 0]), abs(sim.positions[0, 0] - start), model


def test_sliding_threshold_is_mu_s():
    mu_s = 0.5
    threshold = math.degrees(math.atan(mu_s))
    total, hold, _ = _displacement(threshold - 0.25, mu_s, 5.0)
    assert total < TOLERANCE and hold < 1e-3 * TOLERANCE
    _, hold, _ = _displacement(threshold + 0.25, mu_s, 5.0)
    assert hold > 10 * TOLERANCE


def test_rolling_threshold_is_mu_r_with_the_wall_lever():
    mu_r = 0.1
    model = ContactModel.from_collision(T_C, 0.2, M)
    theta = math.atan(mu_r)
    for _ in range(5):  # fixed point of tan(theta) = mu_r r / (r - m g cos(theta) / k)
        theta = math.atan(mu_r * R / (R - M * 9.81 * math.cos(theta) / model.stiffness))
    threshold = math.degrees(theta)
    total, hold, _ = _displacement(threshold - 0.25, 5.0, mu_r)
    assert total < TOLERANCE and hold < 1e-3 * TOLERANCE
    _, hold, _ = _displacement(threshold + 0.25, 5.0, mu_r)
    assert hold > 10 * TOLERANCE


@pytest.mark.parametrize("mu_s, mu_r", [(0.5, 5.0), (5.0, 0.1)])
def test_nothing_moves_on_a_flat_plane(mu_s, mu_r):
    total, _, _ = _displacement(0.0, mu_s, mu_r)
    assert total == 0.0
