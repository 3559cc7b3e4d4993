"""Whole-simulation behaviour: conservation laws, adhesion, determinism, blow-up, deletion."""

import numpy as np
import pytest

from demcal.dem import ContactModel, Plane, Simulation, Walls
from demcal.errors import ConfigError
from tests.dem.conftest import RHO, T_C, lattice_packing, sphere_mass

R_MAX = 50e-6


def _box(size, mu_s=0.0, mu_r=0.0):
    """Six planes enclosing [0, size]^3."""
    planes = []
    for axis in range(3):
        for side in (0.0, size):
            normal = np.zeros(3)
            normal[axis] = 1.0 if side == 0.0 else -1.0
            point = np.zeros(3)
            point[axis] = side
            planes.append(Plane(tuple(point), tuple(normal), mu_s, mu_r))
    return Walls(planes=tuple(planes))


def _shaken(rng, n=500, e=1.0, mu_s=0.0, mu_r=0.0, bond=0.0, speed=0.05, **kwargs):
    x, radii, size = lattice_packing(n, R_MAX, rng, spacing=2.0)
    m_ref = sphere_mass(radii.min())
    model = ContactModel.from_collision(T_C, e, m_ref, mu_s, mu_r, bond * 9.81 * m_ref)
    v = rng.normal(0, speed, (n, 3))
    walls = kwargs.pop("walls", _box(size, mu_s, mu_r))
    return Simulation(
        x, radii, RHO, model, walls, kwargs.pop("dt", T_C / 20), velocities=v, **kwargs
    )


def test_energy_is_conserved_without_dissipation(rng):
    """e = 1, no friction: E_kin + E_rot + E_ela + E_pot constant over 10^4 steps (dt = t_c/50:
    velocity Verlet's energy error is O(dt^2) and the contacts' elastic energy oscillates)."""
    sim = _shaken(rng, dt=T_C / 50)
    e0 = sim.energies()
    assert e0.elastic < 1e-4 * e0.total and e0.kinetic > 0 and e0.potential > 0
    history = []
    for _ in range(20):
        assert sim.run(500).ok
        history.append(sim.energies())
    totals = np.array([e.total for e in history])
    assert np.abs(totals / e0.total - 1).max() < 1e-4
    # The test is not vacuous: many contacts were active, energy moved between forms.
    assert max(e.elastic for e in history) > 1e-3 * e0.total
    assert sim.rebuilds > 5 and sim.contacts() > 50


def test_linear_momentum_of_an_isolated_system(rng):
    sim = _shaken(rng, n=300, e=0.4, mu_s=0.5, mu_r=0.1, bond=0.5, gravity=(0, 0, 0), walls=Walls())
    p0 = (sim.masses[:, None] * sim.velocities).sum(0)
    scale = (sim.masses[:, None] * np.abs(sim.velocities)).sum()
    assert sim.run(3000).ok
    p1 = (sim.masses[:, None] * sim.velocities).sum(0)
    assert np.abs(p1 - p0).max() < 1e-12 * scale


def test_dissipation_with_friction(rng):
    sim = _shaken(rng, n=300, e=0.4, mu_s=0.5, mu_r=0.1, gravity=(0, 0, 0), walls=Walls())
    before = sim.energies()
    assert sim.run(3000).ok
    after = sim.energies()
    assert after.kinetic + after.rotational < 0.8 * (before.kinetic + before.rotational)


@pytest.mark.parametrize("fraction, sticks", [(0.97, True), (1.03, False)])
def test_adhesion_holds_below_f_max_and_releases_above(fraction, sticks):
    r = R_MAX
    m = sphere_mass(r)
    f_max = 0.5 * 9.81 * m
    model = ContactModel.from_collision(T_C, 0.3, m, 0.5, 0.1, adhesion_force=f_max)
    pull = fraction * f_max
    sim = Simulation(
        [[0, 0, 0], [2 * r, 0, 0]], [r, r], RHO, model, Walls(), T_C / 20, gravity=(0, 0, 0)
    )
    sim.set_state(external_forces=[[-pull, 0, 0], [pull, 0, 0]])
    assert sim.run(20000).ok
    gap = sim.positions[1, 0] - sim.positions[0, 0] - 2 * r
    if sticks:
        assert gap == pytest.approx(-(f_max - pull) / model.stiffness, rel=1e-3)
    else:
        assert gap > 100 * model.adhesion_range


def test_runs_are_deterministic_and_split_runs_equal_one_run(rng):
    state = rng.bit_generator.state
    a = _shaken(rng, n=200, e=0.5, mu_s=0.5, mu_r=0.1, bond=0.1)
    rng.bit_generator.state = state
    b = _shaken(rng, n=200, e=0.5, mu_s=0.5, mu_r=0.1, bond=0.1)
    assert a.run(2000).ok and b.run(700).ok and b.run(1300).ok
    for name in ("positions", "velocities", "angular_velocities", "ids"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.time == b.time and a.step_count == b.step_count == 2000


def test_threads_agree_with_serial(rng):
    state = rng.bit_generator.state
    serial = _shaken(rng, n=300, e=0.5, mu_s=0.5, mu_r=0.1, bond=0.1)
    rng.bit_generator.state = state
    threaded = _shaken(rng, n=300, e=0.5, mu_s=0.5, mu_r=0.1, bond=0.1, threads=2)
    assert serial.run(1000).ok and threaded.run(1000).ok
    assert serial.rebuilds == threaded.rebuilds > 1
    for name in ("positions", "velocities", "angular_velocities"):
        a, b = getattr(serial, name), getattr(threaded, name)
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-9 * np.abs(a).max())
    np.testing.assert_array_equal(serial.ids, threaded.ids)


def test_blow_up_stops_the_run_with_a_reason(rng):
    sim = _shaken(rng, n=64, e=0.5, speed=5.0, dt=T_C / 2)
    outcome = sim.run(5000)
    assert not outcome.ok and "overlap" in outcome.reason and 0 < outcome.steps_done < 5000
    again = sim.run(10)
    assert not again.ok and again.steps_done == 0


def test_deletion_plane_and_delete_below(rng):
    sim = _shaken(rng, n=125, e=0.5, walls=Walls(), gravity=(0, 0, -9.81), speed=0.0)
    z = sim.positions[:, 2]
    keep = sim.ids[z >= np.median(z)]
    assert sim.delete_below(float(np.median(z))) == 125 - keep.size
    np.testing.assert_array_equal(np.sort(sim.ids), np.sort(keep))
    plane = float(sim.positions[:, 2].min()) - 1e-4
    sim.set_deletion_plane(z=plane)
    assert sim.run(1500).ok  # free fall by 0.13 mm: only the lowest layer passes the plane
    assert 0 < sim.n_particles < keep.size
    assert (sim.positions[:, 2] >= plane).all()
    assert sim.positions.shape == (sim.n_particles, 3) and sim.ids.shape == (sim.n_particles,)


def test_bad_input_raises_config_error():
    model = ContactModel.from_collision(T_C, 0.5, 1e-9)
    with pytest.raises(ConfigError, match="dt"):
        Simulation([[0, 0, 0]], [1e-4], RHO, model, Walls(), -1.0)
    with pytest.raises(ConfigError, match="positions"):
        Simulation([[0, 0, np.nan]], [1e-4], RHO, model, Walls(), 1e-6)
    with pytest.raises(ConfigError, match="restitution"):
        ContactModel.from_collision(T_C, 1.5, 1e-9)
    with pytest.raises(ConfigError, match="threads"):
        Simulation([[0, 0, 0]], [1e-4], RHO, model, Walls(), 1e-6, threads=0)
