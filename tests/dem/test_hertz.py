"""The Hertz-Mindlin law (demcal.dem.hertz, docs/contact_laws.md): binary and wall collisions
against Hertz theory and the damped Hertz ODE, energy conservation.

Collision time. Undamped, a pair (m*, R*) hitting at normal speed v reaches
delta_max = (15 m* v^2 / (16 Y* sqrt(R*)))^(2/5) and stays in contact for
t_c = (4/5) B(2/5, 1/2) delta_max / v (HertzModel.contact_time), i.e. t_c ~ v^(-1/5): three
decades of v span 40 % in t_c. Every case runs at dt = t_c / 50 of its own t_c.

Restitution. With x = delta / delta_max, tau = t v / delta_max the damped law
m* delta'' = -k_n delta - gamma_n delta' becomes
    x'' + 2.5 b x^(1/4) x' + 1.25 x^(3/2) = 0,  x(0) = 0, x'(0) = 1,  b = -beta,
free of v, m*, R* and Y*: e depends on beta alone, the same for pairs and walls and for every
impact speed. With z = x^(5/4) and p = x' the phase-plane equation is p dp/dz + 2 b p + z = 0,
that of the linear oscillator z'' + 2 b z' + z = 0, so e = exp(-pi b / sqrt(1 - b^2)) exactly:
LIGGGHTS' beta(e) returns the input e for Hertz too (only the duration changes). scipy's
solve_ivp of the dimensional ODE confirms it: e_ODE = 0.300000, 0.500000, 0.700000, 0.900000 for
input e = 0.3, 0.5, 0.7, 0.9 (|e_ODE - e| < 1e-10). The engine is compared with e_ODE.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from demcal.dem import Plane, Simulation, Walls
from demcal.dem.model import HertzModel
from tests.dem.conftest import RHO, sphere_mass

R_I, R_J = 50e-6, 30e-6
M_I, M_J = sphere_mass(R_I), sphere_mass(R_J)
M_EFF, R_EFF = M_I * M_J / (M_I + M_J), R_I * R_J / (R_I + R_J)
YOUNG, POISSON = 5e9, 0.25
SPEEDS = [0.01, 0.1, 1.0, 10.0]


def ode_restitution(model: HertzModel, m_eff: float, r_eff: float, speed: float) -> float:
    """e of the damped Hertz ODE m* delta'' = -(k_n delta + gamma_n delta'), integrated by scipy
    until delta returns to 0 (the dashpot unclipped, as in the engine)."""
    y, damp = model.effective_youngs_modulus, model.damping_factor

    def rhs(_, state):
        delta, rate = max(state[0], 0.0), state[1]
        sqrtval = math.sqrt(r_eff * delta)
        gamma_n = damp * math.sqrt(2.0 * y * sqrtval * m_eff)
        return [rate, -(4.0 / 3.0 * y * sqrtval * delta + gamma_n * rate) / m_eff]

    def apart(_, state):
        return state[0]

    apart.terminal, apart.direction = True, -1
    t_c = model.contact_time(m_eff, r_eff, speed)
    scale = speed * t_c
    out = solve_ivp(
        rhs, (0, 20 * t_c), [0.0, speed], method="DOP853", rtol=1e-12, atol=1e-13 * scale,
        events=apart,
    )  # fmt: skip
    return -out.y_events[0][0][1] / speed


def _overlap_crossings(times, overlaps):
    """Interpolated start and end of the (first) contact."""
    start = np.flatnonzero((overlaps[:-1] <= 0) & (overlaps[1:] > 0))[0]
    end = np.flatnonzero((overlaps[:-1] > 0) & (overlaps[1:] <= 0))[0]

    def crossing(k):
        return times[k] - overlaps[k] * (times[k + 1] - times[k]) / (overlaps[k + 1] - overlaps[k])

    return crossing(start), crossing(end)


def binary_collision(model, speed, steps_per_tc=50, energies=False):
    """Head-on collision of the pair (R_I, R_J) at relative speed `speed` (zero momentum);
    returns (contact duration, restitution, total energies per step, the simulation)."""
    t_c = model.contact_time(M_EFF, R_EFF, speed)
    dt = t_c / steps_per_tc
    gap = 2.37 * speed * dt  # contact starts within a step, not at a step boundary
    x = [[0.0, 0.0, 0.0], [R_I + R_J + gap, 0.0, 0.0]]
    v = [[speed * M_J / (M_I + M_J), 0, 0], [-speed * M_I / (M_I + M_J), 0, 0]]
    sim = Simulation(
        x, [R_I, R_J], RHO, model, Walls(), dt, gravity=(0, 0, 0), velocities=v
    )  # fmt: skip
    times, overlaps, totals = [0.0], [-gap], []
    for _ in range(3 * steps_per_tc):
        assert sim.run(1).ok
        times.append(sim.time)
        overlaps.append(R_I + R_J - (sim.positions[1, 0] - sim.positions[0, 0]))
        if energies:
            totals.append(sim.energies().total)
    start, end = _overlap_crossings(np.array(times), np.array(overlaps))
    restitution = (sim.velocities[1, 0] - sim.velocities[0, 0]) / speed
    return end - start, restitution, np.array(totals), sim


@pytest.mark.parametrize("speed", SPEEDS)
def test_undamped_contact_time_is_hertz(speed):
    model = HertzModel(YOUNG, POISSON, 1.0)
    duration, restitution, _, sim = binary_collision(model, speed)
    assert duration == pytest.approx(model.contact_time(M_EFF, R_EFF, speed), rel=0.01)
    assert restitution == pytest.approx(1.0, rel=0.01)
    assert sim.energies().elastic == 0.0  # apart again


@pytest.mark.parametrize("e", [0.3, 0.5, 0.7, 0.9])
def test_restitution_is_speed_independent_and_matches_the_ode(e):
    model = HertzModel(YOUNG, POISSON, e)
    want = ode_restitution(model, M_EFF, R_EFF, 1.0)
    assert want == pytest.approx(e, abs=1e-8)  # the identity of the module docstring
    got = np.array([binary_collision(model, v)[1] for v in SPEEDS])
    assert (got.max() - got.min()) / got.mean() < 0.01
    np.testing.assert_allclose(got, want, rtol=0.01)
    # The ODE itself does not depend on the speed either.
    assert ode_restitution(model, M_EFF, R_EFF, 10.0) == pytest.approx(want, rel=1e-8)


@pytest.mark.parametrize(("steps_per_tc", "low"), [(20, -0.016), (10, -0.048)])
def test_the_restitution_error_at_the_heap_s_time_steps(steps_per_tc, low):
    """The bounds docs/heap_test.md ("Time step") quotes for the Hertz law: at t_c / 20 and
    t_c / 10 of its own contact time, a collision of e = 0.5-0.91 at 0.1 or 1 m/s comes out
    less elastic than e by at most 1.4 % and 4.6 % (bounds with a margin), as the linear law's
    1.0 % and 4.4 %. A heap's t_c is that of the impact_velocity; slower impacts last longer,
    so they take more steps."""
    errors = [
        binary_collision(HertzModel(YOUNG, POISSON, e), speed, steps_per_tc)[1] / e - 1
        for e in (0.5, 0.73, 0.91)
        for speed in (0.1, 1.0)
    ]
    assert low <= min(errors) and max(errors) <= 0.0


@pytest.mark.parametrize("e", [0.5, 1.0])
@pytest.mark.parametrize("speed", [0.01, 10.0])
def test_particle_wall_collision(e, speed):
    """Against a wall R* = r, m* = m: the Hertz time of (m, r) and the same e as pairs."""
    model = HertzModel(YOUNG, POISSON, e)
    t_c = model.contact_time(M_I, R_I, speed)
    dt = t_c / 50
    floor = Walls(planes=(Plane(point=(0, 0, 0), normal=(0, 0, 1)),))
    z0 = R_I + 2.37 * speed * dt
    sim = Simulation(
        [[0.0, 0.0, z0]], [R_I], RHO, model, floor, dt, gravity=(0, 0, 0),
        velocities=[[0, 0, -speed]],
    )  # fmt: skip
    times, overlaps = [0.0], [R_I - z0]
    for _ in range(150):
        assert sim.run(1).ok
        times.append(sim.time)
        overlaps.append(R_I - sim.positions[0, 2])
    start, end = _overlap_crossings(np.array(times), np.array(overlaps))
    if e == 1.0:
        assert end - start == pytest.approx(t_c, rel=0.01)
    want = ode_restitution(model, M_I, R_I, speed)
    assert sim.velocities[0, 2] / speed == pytest.approx(want, rel=0.01)


def test_undamped_frictionless_collision_conserves_energy():
    """Kinetic + elastic (8/15 Y* sqrt(R*) delta^(5/2)) is constant through the contact, to the
    O(dt^2) error of velocity Verlet; an oblique impact, so that the pair also slides past."""
    model = HertzModel(YOUNG, POISSON, 1.0)
    speed = 1.0
    _, _, totals, sim = binary_collision(model, speed, energies=True)
    e0 = 0.5 * M_EFF * speed**2
    assert np.abs(totals / e0 - 1).max() < 1e-3
    assert totals[-1] == pytest.approx(e0, rel=2e-4)  # after the contact: kinetic again
    assert sim.energies().elastic == 0.0

    # Oblique: a tangential relative velocity, frictionless, so no spin and no shear energy.
    t_c = model.contact_time(M_EFF, R_EFF, speed)
    dt = t_c / 50
    gap = 2.37 * speed * dt
    x = [[0.0, 0.0, 0.0], [R_I + R_J + gap, 0.3 * R_J, 0.0]]
    d = np.array(x[1]) / np.linalg.norm(x[1])
    v = [np.zeros(3), -1.5 * speed * d + [0.0, 0.4 * speed, 0.0]]
    sim = Simulation(x, [R_I, R_J], RHO, model, Walls(), dt, gravity=(0, 0, 0), velocities=v)
    first = sim.energies().total
    worst = elastic = 0.0
    for _ in range(200):
        assert sim.run(1).ok
        energy = sim.energies()
        worst = max(worst, abs(energy.total / first - 1))
        elastic = max(elastic, energy.elastic)
        assert energy.rotational == 0.0
    assert worst < 1e-3 and elastic > 0.1 * first and energy.elastic == 0.0
