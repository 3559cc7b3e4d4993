"""Analytic walls: the pedestal's top face, rim edge and side; the casing; removal."""

import math

import numpy as np
import pytest

from demcal.dem import Casing, ContactModel, Pedestal, Simulation, Walls
from tests.dem.conftest import RHO, T_C, sphere_mass

R_P = 1e-4
BIG = 2e-3


def _force_on(position, walls):
    model = ContactModel.from_collision(T_C, 0.5, sphere_mass(R_P))
    sim = Simulation([position], [R_P], RHO, model, walls, T_C / 20, gravity=(0, 0, 0))
    sim.run(0)  # evaluates the forces at t = 0
    return sim.forces[0].copy(), model.stiffness


PEDESTAL = Walls(pedestal=Pedestal(radius=BIG, sliding_friction=1.0, rolling_friction=1.0))


@pytest.mark.parametrize("dz", [0.3, 0.0, -0.0 + 1e-9])
def test_beyond_the_rim_the_edge_pushes(dz):
    """Centre beyond the rim and above the top face: force along (centre - rim point)."""
    out = 0.5 * R_P
    force, k = _force_on((BIG + out, 0.0, dz * R_P), PEDESTAL)
    dist = math.hypot(out, dz * R_P)
    expected = k * (R_P - dist) * np.array([out, 0.0, dz * R_P]) / dist
    np.testing.assert_allclose(force, expected, rtol=1e-12, atol=1e-20)
    assert force[0] > 0  # a top-plane contact would push along +z only


def test_rim_contact_at_an_angle_and_side_contact():
    out, phi = 0.4 * R_P, 0.7
    pos = np.array([(BIG + out) * math.cos(phi), (BIG + out) * math.sin(phi), 0.5 * R_P])
    force, k = _force_on(pos, PEDESTAL)
    rim = np.array([BIG * math.cos(phi), BIG * math.sin(phi), 0.0])
    d = np.linalg.norm(pos - rim)
    np.testing.assert_allclose(force, k * (R_P - d) * (pos - rim) / d, rtol=1e-12)
    # Below the top face, beside the cylinder: purely radial.
    force, k = _force_on((BIG + out, 0.0, -0.2 * R_P), PEDESTAL)
    np.testing.assert_allclose(force, [k * (R_P - out), 0, 0], rtol=1e-12, atol=1e-20)


def test_top_face_and_no_contact_far_beyond_the_rim():
    force, k = _force_on((0.5 * BIG, 0.3 * BIG, 0.8 * R_P), PEDESTAL)
    np.testing.assert_allclose(force, [0, 0, k * 0.2 * R_P], rtol=1e-12, atol=1e-20)
    force, _ = _force_on((BIG + 0.8 * R_P, 0.0, 0.8 * R_P), PEDESTAL)
    np.testing.assert_array_equal(force, 0.0)  # rim point at distance > R_P


def test_casing_pushes_inwards_and_can_be_removed():
    walls = Walls(casing=Casing(radius=BIG))
    pos = np.array([0.0, -(BIG - 0.6 * R_P), 0.0])
    force, k = _force_on(pos, walls)
    np.testing.assert_allclose(force, [0, k * 0.4 * R_P, 0], rtol=1e-12, atol=1e-20)
    model = ContactModel.from_collision(T_C, 0.5, sphere_mass(R_P))
    sim = Simulation(
        [pos], [R_P], RHO, model, walls, T_C / 20, gravity=(0, 0, 0), velocities=[[0, -0.01, 0]]
    )
    sim.remove_casing()
    assert sim.run(100).ok
    assert sim.velocities[0, 1] == -0.01  # nothing touched it


def test_casing_is_frictionless_pedestal_is_rough():
    """A spinning sphere pressed against the casing keeps its spin; the pedestal brakes it."""
    model = ContactModel.from_collision(T_C, 0.3, sphere_mass(R_P), 0.5, 0.1)
    spin = [[0.0, 0.0, 300.0]]
    casing = Simulation(
        [[BIG - 0.9 * R_P, 0, 0]],
        [R_P],
        RHO,
        model,
        Walls(casing=Casing(radius=BIG)),
        T_C / 20,
        gravity=(9.81, 0, 0),
        angular_velocities=spin,
    )
    assert casing.run(2000).ok
    assert casing.angular_velocities[0, 2] == 300.0
    pedestal = Simulation(
        [[0, 0, 0.9 * R_P]],
        [R_P],
        RHO,
        model,
        PEDESTAL,
        T_C / 20,
        angular_velocities=[[300.0, 0, 0]],
    )
    assert pedestal.run(4000).ok
    assert abs(pedestal.angular_velocities[0, 0]) < 150.0  # spin turned into rolling, braked
