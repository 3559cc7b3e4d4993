"""sjkr cohesion under the Hertz law: equilibrium overlap and pull-off of a pair.

The normal force on i is F(delta) = 4/3 Y* sqrt(R*) delta^(3/2) - c A(delta) (at rest), with A
the contact circle of the overlap lens at centre distance d = r_i + r_j - delta,
    A = -pi/4 (d - r_i - r_j)(d + r_i - r_j)(d - r_i + r_j)(d + r_i + r_j) / d^2 ~ 2 pi R* delta.
- Under cohesion alone a pair settles where F = 0 (found here by brentq with the exact A).
- Pulled apart quasi-statically, the contact transmits at most max_delta (c A - k_n delta), which
  for A = 2 pi R* delta is at delta* = pi^2 c^2 R* / Y*^2 and equals
  HertzModel.pull_off_force(R*) = (2/3) pi^3 c^3 R*^2 / Y*^2; the exact A lowers it by O(delta*/R*).
c is chosen so that delta*/R* ~ 0.4 % (equilibrium overlap ~1 %).
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from demcal.dem import Simulation, Walls
from demcal.dem.contact import evaluate_hertz_pairs
from demcal.dem.model import HertzModel
from tests.dem.conftest import RHO, sphere_mass

R_I, R_J = 50e-6, 30e-6
M_I, M_J = sphere_mass(R_I), sphere_mass(R_J)
M_EFF, R_EFF = M_I * M_J / (M_I + M_J), R_I * R_J / (R_I + R_J)
Y_EFF = HertzModel(5e9, 0.25, 0.1).effective_youngs_modulus
COHESION = Y_EFF * math.sqrt(0.01 / 2.25) / math.pi  # equilibrium overlap ~ 1 % of R*
MODEL = HertzModel(5e9, 0.25, 0.1, cohesion_energy_density=COHESION)


def area(delta):
    d = R_I + R_J - delta
    return (
        -math.pi / 4 * (d - R_I - R_J) * (d + R_I - R_J) * (d - R_I + R_J) * (d + R_I + R_J) / d**2
    )


def static_force(delta):
    return 4 / 3 * Y_EFF * math.sqrt(R_EFF) * delta**1.5 - COHESION * area(delta)


def equilibrium_overlap():
    return brentq(static_force, 1e-4 * R_EFF, 0.2 * R_EFF, xtol=1e-16 * R_EFF, rtol=1e-14)


def _pair(delta0):
    """The pair at rest with overlap delta0 along x, no gravity, dt = 1/50 of the period of the
    Hertz stiffness S_n at the equilibrium overlap."""
    s_n = 2 * Y_EFF * math.sqrt(R_EFF * equilibrium_overlap())
    dt = 2 * math.pi * math.sqrt(M_EFF / s_n) / 50
    x = [[0.0, 0.0, 0.0], [R_I + R_J - delta0, 0.0, 0.0]]
    return Simulation(x, [R_I, R_J], RHO, MODEL, Walls(), dt, gravity=(0, 0, 0))


def _overlap(sim):
    return R_I + R_J - (sim.positions[1, 0] - sim.positions[0, 0])


def test_the_kernel_force_curve_has_the_pull_off_force():
    delta_star = math.pi**2 * COHESION**2 * R_EFF / Y_EFF**2  # the small-overlap maximum
    deltas = np.linspace(1e-4, 3, 3001) * delta_star
    p = deltas.size
    xi = np.zeros((p, 3))
    xj = np.zeros((p, 3))
    xj[:, 0] = -(R_I + R_J - deltas)
    zero = np.zeros((p, 3))
    force, _, _ = evaluate_hertz_pairs(
        xi, xj, zero, zero, zero, zero, np.full(p, R_I), np.full(p, R_J), np.full(p, M_I),
        np.full(p, M_J), zero.copy(), zero.copy(), MODEL.packed(), 1e-9,
    )  # fmt: skip
    want = np.array([static_force(d) for d in deltas])
    np.testing.assert_allclose(force[:, 0], want, rtol=1e-10, atol=1e-12 * np.abs(want).max())
    assert -force[:, 0].min() == pytest.approx(MODEL.pull_off_force(R_EFF), rel=0.02)


def test_cohesion_alone_settles_at_the_equilibrium_overlap():
    want = equilibrium_overlap()
    assert want / R_EFF == pytest.approx(0.01, rel=0.05)
    sim = _pair(0.05 * want)  # touching lightly: cohesion pulls the pair in
    assert sim.run(3000).ok
    assert _overlap(sim) == pytest.approx(want, rel=1e-3)
    assert np.abs(sim.velocities).max() < 1e-6 * math.sqrt(2 * Y_EFF * math.sqrt(R_EFF) / RHO)


def test_quasi_static_pull_off():
    """Pull the settled pair apart with opposite external forces F, raised in steps of 0.25 %
    of the expected pull-off force near it (500 steps, ~10 periods, at each level): the largest
    F the contact holds is the pull-off force, within 2 %."""
    expected = MODEL.pull_off_force(R_EFF)
    sim = _pair(equilibrium_overlap())
    assert sim.run(500).ok
    levels = np.concatenate([np.linspace(0.1, 0.9, 9), np.arange(0.9025, 1.1, 0.0025)])
    held = 0.0
    for level in levels:
        force = level * expected
        sim.set_state(external_forces=[[-force, 0.0, 0.0], [force, 0.0, 0.0]])
        assert sim.run(500).ok
        if _overlap(sim) <= 0.0:
            break
        held = force
    assert _overlap(sim) < 0.0  # it came apart
    assert held == pytest.approx(expected, rel=0.02)
