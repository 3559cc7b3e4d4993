"""Whole simulations under the Hertz law: energy, momentum, angular momentum, threads."""

import numpy as np
import pytest

from demcal.dem import Simulation, Walls
from demcal.dem.model import HERTZ, LINEAR, ContactModel, HertzModel
from demcal.errors import ConfigError
from tests.dem.conftest import RHO, T_C, lattice_packing, sphere_mass
from tests.dem.test_simulation import _box

R_MAX = 50e-6
SPEED = 0.05


def _shaken(rng, n=300, e=1.0, mu_s=0.0, mu_r=0.0, cohesion=0.0, walls=None, **kwargs):
    """n spheres on a jittered lattice with random velocities; Y such that the smallest pair
    hitting at 2 SPEED stays in contact for T_C; the cohesion energy density in units of Y*
    (0.02 Y*: an equilibrium overlap of ~1 % of R*)."""
    x, radii, size = lattice_packing(n, R_MAX, rng, spacing=2.0)
    r_min = radii.min()
    m_min = sphere_mass(r_min)
    youngs = HertzModel.youngs_modulus_for(T_C, m_min / 2, r_min / 2, 2 * SPEED, 0.25)
    y_eff = HertzModel(youngs, 0.25, e).effective_youngs_modulus
    model = HertzModel(youngs, 0.25, e, mu_s, mu_r, cohesion * y_eff)
    v = rng.normal(0, SPEED, (n, 3))
    walls = _box(size, mu_s, mu_r) if walls is None else walls
    dt = kwargs.pop("dt", T_C / 20)
    return Simulation(x, radii, RHO, model, walls, dt, velocities=v, **kwargs)


def test_energy_is_conserved_without_dissipation(rng):
    """e = 1, frictionless, in a box of planes under gravity (pair and wall contacts): the total
    energy with the Hertz elastic energy 8/15 Y* sqrt(R*) delta^(5/2) stays constant."""
    sim = _shaken(rng, dt=T_C / 50)
    e0 = sim.energies()
    history = []
    for _ in range(10):
        assert sim.run(500).ok
        history.append(sim.energies())
    totals = np.array([e.total for e in history])
    assert np.abs(totals / e0.total - 1).max() < 1e-4
    assert max(e.elastic for e in history) > 1e-3 * e0.total
    assert sim.contacts() > 20


def test_momentum_and_angular_momentum_of_an_isolated_system(rng):
    """Friction, rolling and cohesion, no walls, no gravity: the pair forces are opposite and
    their torques balance the moment of the tangential forces (a_i + a_j = d), rolling torques
    come in +M/-M couples, so linear and angular momentum (orbital + spin) are conserved."""
    sim = _shaken(
        rng, e=0.4, mu_s=0.5, mu_r=0.1, cohesion=0.02, walls=Walls(), gravity=(0, 0, 0)
    )  # fmt: skip

    def momenta():  # masses read each time: rebuilds sort the particles
        m = sim.masses[:, None]
        inertia = 0.4 * m * sim.radii[:, None] ** 2
        p = (m * sim.velocities).sum(0)
        spin = (inertia * sim.angular_velocities).sum(0)
        return p, np.cross(sim.positions, m * sim.velocities).sum(0) + spin

    p0, l0 = momenta()
    scale_p = (sim.masses[:, None] * np.abs(sim.velocities)).sum()
    scale_l = np.abs(sim.positions).max() * scale_p
    before = sim.energies()
    assert sim.run(3000).ok
    p1, l1 = momenta()
    assert np.abs(p1 - p0).max() < 1e-12 * scale_p
    assert np.abs(l1 - l0).max() < 1e-10 * scale_l
    after = sim.energies()
    assert np.abs(sim.angular_velocities).max() > 0  # friction and rolling acted
    assert after.kinetic + after.rotational < 0.8 * (before.kinetic + before.rotational)


def test_threads_agree_with_serial(rng):
    state = rng.bit_generator.state
    serial = _shaken(rng, e=0.5, mu_s=0.5, mu_r=0.1, cohesion=0.02)
    rng.bit_generator.state = state
    threaded = _shaken(rng, e=0.5, mu_s=0.5, mu_r=0.1, cohesion=0.02, threads=2)
    assert serial.run(1000).ok and threaded.run(1000).ok
    assert serial.rebuilds == threaded.rebuilds > 1
    for name in ("positions", "velocities", "angular_velocities"):
        a, b = getattr(serial, name), getattr(threaded, name)
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-9 * np.abs(a).max())
    np.testing.assert_array_equal(serial.ids, threaded.ids)


def test_the_model_picks_the_law():
    assert HertzModel(1e7, 0.25, 0.5).law == HERTZ and ContactModel(1.0, 0.0).law == LINEAR
    assert HertzModel(1e7, 0.25, 0.5).adhesion_range == 0.0  # sjkr: contact detection gap 0
    with pytest.raises(ConfigError, match="HertzModel"):
        Simulation([[0, 0, 0]], [1e-4], RHO, object(), Walls(), 1e-6)
