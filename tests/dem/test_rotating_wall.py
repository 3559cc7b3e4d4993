"""A sphere inside a turning drum (`demcal.dem.Drum`, axis along y, gravity -z).

The drum's surface drags the sphere up its side (the bottom moves towards -x for omega > 0, so
the sphere climbs the -x side; angle theta from the lowest point, theta = atan2(-x, -z)). At
rest relative to the drum the contact carries F_n = m g cos(theta) (+ m omega^2 (R - r), here
2e-4 of it) and F_t = m g sin(theta), with the torque a F_t about the centre (a = r - delta, the
wall lever arm). The sphere stops being carried where the weakest mode gives way:
- sliding: F_t = mu_s F_n, tan(theta) = mu_s;
- rolling (physics.md: largest rolling torque mu_r l F_n, l = r for a wall):
  a F_t = mu_r r F_n, tan(theta) = mu_r r / (r - delta), delta = m g cos(theta) / k.
The sphere then slides (or rolls) in place while the drum turns under it, oscillating about that
angle with an amplitude ~ omega / sqrt(g / R) (under a degree here); the tests compare the
angle averaged over ~10 oscillations with the threshold.
"""

import math

import numpy as np
import pytest

from demcal.dem import Casing, ContactModel, Drum, Simulation, Walls
from tests.dem.conftest import RHO, sphere_mass

R = 1e-3  # sphere radius
R_DRUM = 1e-2
T_C = 1e-3  # collision time: slow enough for seconds of simulated time in few steps
M = sphere_mass(R)
OMEGA = 0.5  # rad/s: quasi-static (omega^2 R << g)
DT = T_C / 20


def _model(mu_s, mu_r):
    return ContactModel.from_collision(T_C, 0.2, M, mu_s, mu_r)


def _resting_in_drum(mu_s, mu_r, omega):
    model = _model(mu_s, mu_r)
    walls = Walls(drum=Drum(R_DRUM, omega, sliding_friction=mu_s, rolling_friction=mu_r))
    depth = R - M * 9.81 / model.stiffness
    return Simulation([[0.0, 0.0, -(R_DRUM - depth)]], [R], RHO, model, walls, DT), model


def _angles(sim, seconds, every=20):
    """Angle theta (rad) of the sphere from the lowest point, sampled every `every` steps."""
    out = []
    for _ in range(int(round(seconds / DT / every))):
        assert sim.run(every).ok
        x, _, z = sim.positions[0]
        out.append(math.atan2(-x, -z))
    return np.array(out)


def _carried_then_held(mu_s, mu_r, threshold):
    """Carried up with the drum (d theta / dt = omega, after a start-up lag of the sphere spun up
    from rest) until `threshold`, then held there on average: (mean, peak-to-peak) in degrees."""
    sim, _ = _resting_in_drum(mu_s, mu_r, OMEGA)
    climb = _angles(sim, 0.8 * threshold / OMEGA)
    t = np.arange(1, climb.size + 1) * 20 * DT
    rate, lag = np.polyfit(t[t > 0.05], climb[t > 0.05], 1)
    assert rate == pytest.approx(OMEGA, rel=3e-3)  # the springs load slowly as theta grows
    assert abs(lag) < 0.01 * threshold
    _angles(sim, 0.5 * threshold / OMEGA + 0.3)  # past the threshold, transient gone
    held = _angles(sim, 2.0)
    return math.degrees(held.mean()), math.degrees(np.ptp(held))


def test_sliding_sphere_is_carried_to_tan_theta_equal_mu_s():
    mu_s = 0.4
    threshold = math.atan(mu_s)
    mean, spread = _carried_then_held(mu_s, 5.0, threshold)  # mu_r large: no rolling
    assert mean == pytest.approx(math.degrees(threshold), abs=0.05)
    assert 0.1 < spread < 3.0  # slides to and fro about the threshold: not stuck, not lost


def test_rolling_sphere_rolls_back_at_the_rolling_threshold():
    mu_r = 0.1
    model = _model(5.0, mu_r)
    theta = math.atan(mu_r)
    for _ in range(5):  # fixed point of tan(theta) = mu_r r / (r - m g cos(theta) / k)
        theta = math.atan(mu_r * R / (R - M * 9.81 * math.cos(theta) / model.stiffness))
    mean, spread = _carried_then_held(5.0, mu_r, theta)  # mu_s large: no sliding
    assert mean == pytest.approx(math.degrees(theta), abs=0.05)
    assert 0.1 < spread < 3.0


@pytest.mark.parametrize("omega", [OMEGA, -2.0])
def test_co_rotating_sphere_feels_no_tangential_force_or_torque(omega):
    """A sphere moving rigidly with the drum (v = Omega x x, w = Omega) pressed on its wall:
    the contact point does not move relative to the wall, so neither spring is loaded. The
    same motion against a resting drum is resisted."""
    pos = np.array([0.6 * R_DRUM, 0.0, -0.8 * R_DRUM]) * (R_DRUM - 0.999 * R) / R_DRUM
    v = np.cross([0.0, omega, 0.0], pos)
    push = 0.2 * M * 9.81 * pos / np.linalg.norm(pos)  # outwards, onto the wall

    def tangential_and_torque(wall_omega):
        model = _model(0.5, 0.1)
        walls = Walls(drum=Drum(R_DRUM, wall_omega, sliding_friction=0.5, rolling_friction=0.1))
        sim = Simulation(
            [pos], [R], RHO, model, walls, DT, gravity=(0, 0, 0), velocities=[v],
            angular_velocities=[[0.0, omega, 0.0]],
        )  # fmt: skip
        sim.set_state(external_forces=[push])
        assert sim.run(5).ok
        n = sim.positions[0] / np.linalg.norm(sim.positions[0])
        f = sim.forces[0] - push
        return np.linalg.norm(f - np.dot(f, n) * n) / abs(np.dot(f, n)), sim

    ratio, sim = tangential_and_torque(omega)
    spin = np.linalg.norm(sim.angular_velocities[0] - [0.0, omega, 0.0])
    ratio_static, static = tangential_and_torque(0.0)
    spin_static = np.linalg.norm(static.angular_velocities[0] - [0.0, omega, 0.0])
    # Left: the tangential dashpot on the second-order drift of a straight path from the circle.
    assert ratio < 1e-3 * ratio_static and ratio_static > 0.05
    assert spin < 1e-3 * spin_static  # no torque either


def test_resting_drum_is_the_static_cylinder_wall():
    """With omega = 0 the drum is a plain frictional cylinder wall: a thrown, spinning sphere
    follows the same path as in the casing (axis z) with the frame turned so that the drum's
    axis y becomes z: (x, y, z) -> (x, -z, y)."""
    turn = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    x0 = np.array([0.2 * R_DRUM, 0.1 * R_DRUM, -0.7 * R_DRUM])
    v0 = np.array([-0.02, 0.01, -0.05])
    w0 = np.array([30.0, -10.0, 20.0])
    g = np.array([0.0, 0.0, -9.81])
    model = _model(0.5, 0.1)
    drum = Simulation(
        [x0], [R], RHO, model, Walls(drum=Drum(R_DRUM, 0.0, (0.0, 0.0), 0.5, 0.1)), DT,
        gravity=g, velocities=[v0], angular_velocities=[w0],
    )  # fmt: skip
    casing = Simulation(
        [turn @ x0], [R], RHO, model, Walls(casing=Casing(R_DRUM, 0.5, 0.1)), DT,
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
    # It touched the wall and was slowed by friction (the comparison is not between free flights).
    assert np.linalg.norm(drum.angular_velocities[0] - w0) > 1.0
