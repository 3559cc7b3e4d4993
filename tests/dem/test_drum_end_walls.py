"""End walls that turn with the drum (`Plane(turns_with_drum=True)`, a lab drum's glass
windows): a sphere pressed onto one by gravity along -y is dragged by its friction.

The wall turns about the drum's axis (y through x = z = 0) at omega: at a point s its velocity
is Omega x s = (omega z, 0, -omega x). A sphere at rest on it at distance rho from the axis is
carried round with it when friction can supply the centripetal force, mu_s g >= omega^2 rho
(rolling locked by a large mu_r): its azimuth atan2(z, x) then falls at exactly omega. Where
mu_s g < omega^2 rho it slides outwards. A wall that does not turn, however frictional, leaves
the sphere where it is.
"""

import math

import numpy as np
import pytest

from demcal.dem import ContactModel, Drum, Plane, Simulation, Walls
from demcal.errors import ConfigError
from tests.dem.conftest import RHO, sphere_mass

R = 1e-3
R_DRUM = 2e-2
T_C = 1e-3
M = sphere_mass(R)
DT = T_C / 20
G = 9.81
RHO0 = 5e-3  # the sphere's distance from the axis


def _on_end_wall(mu_s, omega, turns=True):
    model = ContactModel.from_collision(T_C, 0.2, M, mu_s, 5.0)
    wall = Plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0), mu_s, 5.0, turns_with_drum=turns)
    walls = Walls(planes=(wall,), drum=Drum(R_DRUM, 0.0))
    depth = R - M * G / model.stiffness
    sim = Simulation([[RHO0, depth, 0.0]], [R], RHO, model, walls, DT, gravity=(0.0, -G, 0.0))
    assert sim.run(200).ok  # settle on the wall before it turns
    sim.set_drum_speed(omega)
    return sim


def _track(sim, seconds, every=20):
    out = []
    for _ in range(int(round(seconds / DT / every))):
        assert sim.run(every).ok
        x, _, z = sim.positions[0]
        out.append((math.atan2(z, x), math.hypot(x, z)))
    return np.array(out)


def test_friction_carries_the_sphere_round_with_the_turning_wall():
    omega = 2.0  # omega^2 rho = 0.02 m/s^2, far below mu_s g
    track = _track(_on_end_wall(0.3, omega), 1.0)
    t = np.arange(1, len(track) + 1) * 20 * DT
    azimuth = np.unwrap(track[:, 0])
    rate = np.polyfit(t[t > 0.2], azimuth[t > 0.2], 1)[0]
    assert rate == pytest.approx(-omega, rel=2e-3)
    assert track[-1, 1] == pytest.approx(RHO0, rel=2e-3)  # held at its radius


def test_too_little_friction_lets_the_sphere_slide_outwards():
    omega = 12.0  # omega^2 rho = 0.72 m/s^2 > mu_s g = 0.49 m/s^2
    track = _track(_on_end_wall(0.05, omega), 0.3)
    assert track[-1, 1] > 1.5 * RHO0


def test_a_wall_that_does_not_turn_leaves_the_sphere_in_place():
    sim = _on_end_wall(0.3, 2.0, turns=False)
    start = np.array(sim.positions[0])
    _track(sim, 0.5)
    assert np.abs(np.array(sim.positions[0]) - start).max() < 1e-9


def test_a_turning_end_wall_needs_a_drum_and_a_normal_along_its_axis():
    wall = Plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 0.3, 0.0, turns_with_drum=True)
    with pytest.raises(ConfigError, match="only with a drum"):
        Walls(planes=(wall,))
    tilted = Plane((0.0, 0.0, 0.0), (0.0, 1.0, 1.0), 0.3, 0.0, turns_with_drum=True)
    with pytest.raises(ConfigError, match="normal along y"):
        Walls(planes=(tilted,), drum=Drum(R_DRUM, 0.0))
