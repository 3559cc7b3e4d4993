"""A sphere on an incline under the Hertz law (gravity tilted by theta instead of the plane), as
tests/dem/test_incline.py does for the linear law.

Static balance on the plane: F_n = m g cos(theta) = 4/3 Y* sqrt(r) delta^(3/2), the friction
force F_t = m g sin(theta) acts at the contact point (lever arm a = r - delta about the centre).
- Sliding stops when F_t <= mu_s |F_n|: tan(theta) <= mu_s (rotation blocked by mu_r = 5, whose
  rolling threshold is tan(theta) = 5).
- epsd2 rolling: the rolling torque M must balance the friction torque, |M| = a F_t, and is
  capped at mu_r R* |F_n| with R* = r for a wall: a m g sin(theta) <= mu_r r m g cos(theta), so
  the sphere stays while tan(theta) <= mu_r r / (r - delta), i.e. tan(theta) = mu_r up to
  delta / r (~1e-4 here). The same threshold as the linear law (lever l = r on a wall); for a
  pair epsd2's lever is R* where the linear law's is 2 R*.

epsd2 has no rolling dashpot and pure rolling about the contact point does not move the contact
point, so the tangential dashpot does not damp it either: a sudden change of load leaves the
sphere rocking. Gravity is therefore tilted slowly and smoothly (over ~50 rocking periods); the
sphere then moves < 1e-8 r during the hold below the thresholds (measured), > 4e-2 r above.
"""

import math

import numpy as np

from demcal.dem import Plane, Simulation, Walls
from demcal.dem.model import HertzModel
from tests.dem.conftest import RHO, sphere_mass

R = 1e-4
M = sphere_mass(R)
G = 9.81
TOLERANCE = 1e-3 * R
MODEL = HertzModel(youngs_modulus=1e7, poisson_ratio=0.25, restitution=0.2)
DT = 2e-6  # ~1/50 of the shortest oscillation period at the static overlap
TILT_STEPS, HOLD_STEPS = 6000, 8000


def static_overlap(theta: float) -> float:
    return (3 * M * G * math.cos(theta) / (4 * MODEL.effective_youngs_modulus * math.sqrt(R))) ** (
        2 / 3
    )


def _displacement(theta_deg, mu_s, mu_r):
    """(total displacement along the slope, displacement during the hold) of a sphere placed at
    its static overlap, gravity tilted from 0 to theta over TILT_STEPS, then held."""
    model = HertzModel(1e7, 0.25, 0.2, sliding_friction=mu_s, rolling_friction=mu_r)
    walls = Walls(planes=(Plane((0, 0, 0), (0, 0, 1), mu_s, mu_r),))
    sim = Simulation([[0.0, 0.0, R - static_overlap(0.0)]], [R], RHO, model, walls, DT)
    chunk = 20
    for k in range(TILT_STEPS // chunk):
        # a smooth ramp (zero rate at both ends), so that no rocking mode is excited
        theta = (
            math.radians(theta_deg) * 0.5 * (1 - math.cos(math.pi * (k + 1) * chunk / TILT_STEPS))
        )
        sim.gravity = (G * math.sin(theta), 0.0, -G * math.cos(theta))
        assert sim.run(chunk).ok
    start = sim.positions[0, 0]
    assert sim.run(HOLD_STEPS).ok
    return abs(sim.positions[0, 0]), abs(sim.positions[0, 0] - start)


def test_sliding_threshold_is_mu_s():
    mu_s = 0.5
    threshold = math.degrees(math.atan(mu_s))
    total, hold = _displacement(threshold - 0.25, mu_s, 5.0)
    assert total < TOLERANCE and hold < 1e-3 * TOLERANCE
    _, hold = _displacement(threshold + 0.25, mu_s, 5.0)
    assert hold > 10 * TOLERANCE


def test_rolling_threshold_is_mu_r_with_r_star_as_lever():
    mu_r = 0.1
    theta = math.atan(mu_r)
    for _ in range(5):  # fixed point of tan(theta) = mu_r r / (r - delta(theta))
        theta = math.atan(mu_r * R / (R - static_overlap(theta)))
    threshold = math.degrees(theta)
    assert abs(math.tan(theta) / mu_r - 1) < 1e-3
    total, hold = _displacement(threshold - 0.25, 5.0, mu_r)
    assert total < TOLERANCE and hold < 1e-3 * TOLERANCE
    _, hold = _displacement(threshold + 0.25, 5.0, mu_r)
    assert hold > 10 * TOLERANCE


def test_nothing_moves_on_a_flat_plane():
    for mu_s, mu_r in ((0.5, 5.0), (5.0, 0.1)):
        total, _ = _displacement(0.0, mu_s, mu_r)
        assert total == 0.0


def test_a_pair_rolls_with_the_lever_r_star():
    """The rolling torque cap of a pair is mu_r R* |F_n| = mu_r (r/2) |F_n| for two equal
    spheres (epsd2), half the linear law's mu_r 2R* |F_n|: on the kernel, one step of a large
    relative spin saturates M at that cap."""
    from demcal.dem.contact import evaluate_hertz_pairs

    mu_r = 0.2
    model = HertzModel(1e7, 0.25, 0.5, rolling_friction=mu_r)  # frictionless: no F_t torque
    delta = 1e-3 * R
    xi, xj = np.array([[0.0, 0.0, 2 * R - delta]]), np.zeros((1, 3))
    zero = np.zeros((1, 3))
    spin = np.array([[1e3, 0.0, 0.0]])  # about x, normal along z: pure rolling
    xt, xr = zero.copy(), zero.copy()
    r = np.array([R])
    m = np.array([M])
    force, t_i, t_j = evaluate_hertz_pairs(xi, xj, zero, zero, spin, zero, r, r, m, m, xt, xr,
                                           model.packed(), 1.0)  # fmt: skip
    f_n = force[0, 2]
    hertz = 4 / 3 * model.effective_youngs_modulus * math.sqrt(R / 2) * delta**1.5
    np.testing.assert_allclose(f_n, hertz, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(t_i), mu_r * R / 2 * f_n, rtol=1e-12)
    np.testing.assert_allclose(t_i, -t_j, rtol=1e-15)
    assert t_i[0, 0] < 0  # opposes w_i - w_j
