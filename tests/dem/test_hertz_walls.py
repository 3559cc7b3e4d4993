"""The Hertz wall law with moving and curved walls (as tests/dem/test_rotating_wall.py does for
the linear law): the drum's motion enters as relative velocities, the resting drum is the
static cylinder wall."""

import numpy as np
import pytest

from demcal.dem import Casing, Drum, HertzModel, Simulation, Walls
from tests.dem.conftest import RHO, sphere_mass

R = 1e-3
R_DRUM = 1e-2
M = sphere_mass(R)
T_C = 1e-3
DT = T_C / 20
#: Y such that the sphere hitting a wall at 0.05 m/s stays in contact for T_C.
YOUNG = HertzModel.youngs_modulus_for(T_C, M, R, 0.05, 0.25)


def _model():
    return HertzModel(YOUNG, 0.25, 0.2, sliding_friction=0.5, rolling_friction=0.1)


@pytest.mark.parametrize("omega", [0.5, -2.0])
def test_co_rotating_sphere_feels_no_tangential_force_or_torque(omega):
    """A sphere moving rigidly with the drum (v = Omega x x, w = Omega) pressed on its wall:
    neither the shear nor the rolling torque is loaded; against a resting drum both are."""
    pos = np.array([0.6 * R_DRUM, 0.0, -0.8 * R_DRUM]) * (R_DRUM - 0.999 * R) / R_DRUM
    v = np.cross([0.0, omega, 0.0], pos)
    push = 0.2 * M * 9.81 * pos / np.linalg.norm(pos)

    def tangential_and_spin(wall_omega):
        walls = Walls(drum=Drum(R_DRUM, wall_omega, sliding_friction=0.5, rolling_friction=0.1))
        sim = Simulation(
            [pos], [R], RHO, _model(), walls, DT, gravity=(0, 0, 0), velocities=[v],
            angular_velocities=[[0.0, omega, 0.0]],
        )  # fmt: skip
        sim.set_state(external_forces=[push])
        assert sim.run(5).ok
        n = sim.positions[0] / np.linalg.norm(sim.positions[0])
        f = sim.forces[0] - push
        spin = np.linalg.norm(sim.angular_velocities[0] - [0.0, omega, 0.0])
        return np.linalg.norm(f - np.dot(f, n) * n) / abs(np.dot(f, n)), spin

    ratio, spin = tangential_and_spin(omega)
    ratio_static, spin_static = tangential_and_spin(0.0)
    assert ratio < 1e-3 * ratio_static and ratio_static > 0.05
    assert spin < 1e-3 * spin_static


def test_resting_drum_is_the_static_cylinder_wall():
    """omega = 0: a thrown, spinning sphere follows the same path as in the casing with the
    frame turned (x, y, z) -> (x, -z, y)."""
    turn = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    x0 = np.array([0.2 * R_DRUM, 0.1 * R_DRUM, -0.7 * R_DRUM])
    v0 = np.array([-0.02, 0.01, -0.05])
    w0 = np.array([30.0, -10.0, 20.0])
    g = np.array([0.0, 0.0, -9.81])
    drum = Simulation(
        [x0], [R], RHO, _model(), Walls(drum=Drum(R_DRUM, 0.0, (0.0, 0.0), 0.5, 0.1)), DT,
        gravity=g, velocities=[v0], angular_velocities=[w0],
    )  # fmt: skip
    casing = Simulation(
        [turn @ x0], [R], RHO, _model(), Walls(casing=Casing(R_DRUM, 0.5, 0.1)), DT,
        gravity=turn @ g, velocities=[turn @ v0], angular_velocities=[turn @ w0],
    )  # fmt: skip
    for _ in range(20):
        assert drum.run(200).ok and casing.run(200).ok
        scale = np.abs(casing.positions[0]).max()
        np.testing.assert_allclose(
            turn @ drum.positions[0], casing.positions[0], atol=1e-12 * scale
        )
        np.testing.assert_allclose(
            turn @ drum.angular_velocities[0], casing.angular_velocities[0], rtol=1e-9, atol=1e-9
        )
    assert np.linalg.norm(drum.angular_velocities[0] - w0) > 1.0
