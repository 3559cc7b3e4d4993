"""Binary and wall collisions return the restitution and duration the model was built for.

The dashpot force -gamma v_n is not clipped, so it jumps to zero when the overlap ends inside a
step; the restitution then carries an O(dt) error up to ~2 |ln e| dt / t_c that depends on where
the contact ends within a step. The tests use dt = t_c / 100 and contacts that start at a few
fractions of a step; at the default dt = t_c / 20 the error is below ~1.5 % for e >= 0.3.
"""

import math

import numpy as np
import pytest

from demcal.dem import ContactModel, Plane, Simulation, Walls
from tests.dem.conftest import RHO, T_C, sphere_mass

R = 50e-6
M_REF = sphere_mass(R)


def _contact_history(sim, gap_of, steps):
    """(times, overlaps) of a run, step by step."""
    times, overlaps = [sim.time], [gap_of(sim)]
    for _ in range(steps):
        assert sim.run(1).ok
        times.append(sim.time)
        overlaps.append(gap_of(sim))
    return np.array(times), np.array(overlaps)


def _duration(times, overlaps):
    """Time between the interpolated zero crossings of the overlap (start and end)."""
    start = np.flatnonzero((overlaps[:-1] <= 0) & (overlaps[1:] > 0))[0]
    end = np.flatnonzero((overlaps[:-1] > 0) & (overlaps[1:] <= 0))[0]

    def crossing(k):
        return times[k] - overlaps[k] * (times[k + 1] - times[k]) / (overlaps[k + 1] - overlaps[k])

    return crossing(end) - crossing(start)


@pytest.mark.parametrize("e", [0.05, 0.3, 0.5, 0.9, 1.0])
@pytest.mark.parametrize("phase", [0.3, 0.7])
def test_binary_head_on_collision(e, phase):
    dt, v0 = T_C / 100, 0.1
    model = ContactModel.from_collision(T_C, e, M_REF)
    x = np.array([[0.0, 0.0, 0.0], [2 * R + (2 + phase) * v0 * dt, 0.0, 0.0]])
    sim = Simulation(
        x,
        [R, R],
        RHO,
        model,
        Walls(),
        dt,
        gravity=(0, 0, 0),
        velocities=[[v0 / 2, 0, 0], [-v0 / 2, 0, 0]],
    )
    times, overlaps = _contact_history(
        sim, lambda s: 2 * R - (s.positions[1, 0] - s.positions[0, 0]), 200
    )
    restitution = (sim.velocities[1, 0] - sim.velocities[0, 0]) / v0
    assert restitution == pytest.approx(e, rel=0.01)
    assert _duration(times, overlaps) == pytest.approx(T_C, rel=0.01)


def _pair_restitution(e, dt_fraction, phase):
    """Restitution of a head-on pair at dt = dt_fraction t_c, the contact starting `phase` of a
    step after a step boundary."""
    dt, v0 = T_C * dt_fraction, 0.1
    model = ContactModel.from_collision(T_C, e, M_REF)
    x = np.array([[0.0, 0.0, 0.0], [2 * R + (2 + phase) * v0 * dt, 0.0, 0.0]])
    sim = Simulation(
        x, [R, R], RHO, model, Walls(), dt, gravity=(0, 0, 0),
        velocities=[[v0 / 2, 0, 0], [-v0 / 2, 0, 0]],
    )  # fmt: skip
    assert sim.run(int(3 / dt_fraction) + 10).ok
    return (sim.velocities[1, 0] - sim.velocities[0, 0]) / v0


@pytest.mark.parametrize(
    ("dt_fraction", "low", "high"), [(0.05, -0.012, 0.0), (0.1, -0.046, 0.0), (0.15, -0.25, 0.1)]
)
def test_the_restitution_error_grows_with_the_time_step(dt_fraction, low, high):
    """The bounds docs/heap_test.md ("Time step") quotes for e = 0.5-0.91 over ten phases of
    the contact's start within a step: at t_c / 20 and t_c / 10 every collision comes out less
    elastic than the model's e, by at most 1.0 % and 4.4 % (bounds with a margin: 1.2 % and
    4.6 %); at 0.15 t_c the error depends on the phase and reaches beyond 10 % (it is not a
    usable time step)."""
    errors = [
        _pair_restitution(e, dt_fraction, phase) / e - 1
        for e in (0.5, 0.73, 0.91)
        for phase in np.linspace(0.05, 0.95, 10)
    ]
    assert low <= min(errors) and max(errors) <= high
    if dt_fraction > 0.1:
        assert max(abs(error) for error in errors) > 0.1


@pytest.mark.parametrize("e", [0.05, 0.3, 0.5, 0.9, 1.0])
def test_particle_on_a_plane(e):
    """A wall contact has m_eff = m (the wall is infinitely heavy) with the same k and gamma:
    omega = sqrt(k/m - (gamma/2m)^2), t_wall = pi/omega, e_wall = exp(-gamma t_wall / 2m)."""
    dt, v0 = T_C / 100, 0.1
    model = ContactModel.from_collision(T_C, e, M_REF)
    k, gamma = model.stiffness, model.damping
    t_wall = math.pi / math.sqrt(k / M_REF - (gamma / (2 * M_REF)) ** 2)
    e_wall = math.exp(-gamma * t_wall / (2 * M_REF))
    floor = Walls(planes=(Plane(point=(0, 0, 0), normal=(0, 0, 1)),))
    sim = Simulation(
        [[0.0, 0.0, R + 2.4 * v0 * dt]],
        [R],
        RHO,
        model,
        floor,
        dt,
        gravity=(0, 0, 0),
        velocities=[[0, 0, -v0]],
    )
    times, overlaps = _contact_history(sim, lambda s: R - s.positions[0, 2], 300)
    assert sim.velocities[0, 2] / v0 == pytest.approx(e_wall, rel=0.01)
    assert _duration(times, overlaps) == pytest.approx(t_wall, rel=0.01)
    # The wall collision is longer and more elastic than the pair one it was tuned for.
    assert t_wall > T_C and (e_wall > e or e == 1.0)


def test_critical_damping_for_zero_restitution():
    model = ContactModel.from_collision(T_C, 0.0, M_REF)
    m_eff = M_REF / 2
    assert model.stiffness == pytest.approx(m_eff * math.pi**2 / T_C**2, rel=1e-14)
    assert model.damping == pytest.approx(2 * math.sqrt(m_eff * model.stiffness), rel=1e-14)


@pytest.mark.parametrize("e", [0.3, 0.9, 1.0])
def test_a_run_reports_the_peak_overlap_of_a_collision(e):
    """StepOutcome.peak_overlap is the largest overlap / smaller radius of the steps run: for a
    head-on pair, delta(t) = (v0 / omega) exp(-beta t) sin(omega t) with omega = pi / t_c and
    beta = -ln(e) / t_c peaks where tan(omega t) = omega / beta."""
    dt, v0 = T_C / 100, 0.1
    model = ContactModel.from_collision(T_C, e, M_REF)
    x = np.array([[0.0, 0.0, 0.0], [2 * R + 2.5 * v0 * dt, 0.0, 0.0]])
    sim = Simulation(
        x, [R, R], RHO, model, Walls(), dt, gravity=(0, 0, 0),
        velocities=[[v0 / 2, 0, 0], [-v0 / 2, 0, 0]],
    )  # fmt: skip
    omega, beta = math.pi / T_C, -math.log(e) / T_C
    t_peak = math.atan2(omega, beta) / omega
    peak = v0 / omega * math.exp(-beta * t_peak) * math.sin(omega * t_peak)
    approach = sim.run(2)
    assert approach.ok and approach.peak_overlap == 0.0  # not yet in contact
    outcome = sim.run(200)
    assert outcome.ok and outcome.peak_overlap == pytest.approx(peak / R, rel=0.01)
    assert sim.run(50).peak_overlap == 0.0  # apart again: a later run starts from zero
