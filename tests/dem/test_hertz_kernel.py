"""The Hertz lane kernel against the NumPy reference (tests/dem/reference.py), every regime."""

import numpy as np
import pytest

from demcal.dem.contact import evaluate_hertz_pairs
from demcal.dem.model import HertzModel
from tests.dem.conftest import sphere_mass
from tests.dem.reference import hertz_pair_reference


@pytest.mark.parametrize(
    "mu_s, mu_r, cohesion", [(0.5, 0.1, 3e6), (0.0, 0.3, 0.0), (0.8, 0.0, 1e6), (1e-3, 1e-3, 0.0)]
)
def test_hertz_kernel_matches_numpy_reference(mu_s, mu_r, cohesion):
    rng = np.random.default_rng(11)
    model = HertzModel(5e8, 0.3, 0.4, mu_s, mu_r, cohesion)
    p = 4000
    ri, rj = rng.uniform(40e-6, 100e-6, p), rng.uniform(40e-6, 100e-6, p)
    mi, mj = sphere_mass(ri), sphere_mass(rj)
    direction = rng.normal(size=(p, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    delta = rng.uniform(1e-6, 0.05, p) * np.minimum(ri, rj)
    xi = rng.normal(0, 1e-3, (p, 3))
    xj = xi - direction * (ri + rj - delta)[:, None]
    vel = [rng.normal(size=(p, 3)) * 10 ** rng.uniform(-8, -1, (p, 1)) for _ in range(2)]
    spin = [rng.normal(size=(p, 3)) * 10 ** rng.uniform(-4, 3, (p, 1)) for _ in range(2)]
    # Shear histories off the tangent plane (the kernel projects them), rolling torques of
    # every size (M is not projected: LIGGGHTS keeps it as it is).
    xt = rng.normal(size=(p, 3)) * 10 ** rng.uniform(-13, -6, (p, 1)) * (mu_s > 0)
    xr = rng.normal(size=(p, 3)) * 10 ** rng.uniform(-15, -6, (p, 1)) * (mu_r > 0)
    dt = 1e-7
    ref, (slip, rolled) = hertz_pair_reference(
        xi, xj, *vel, *spin, ri, rj, mi, mj, xt, xr, model, dt
    )
    kt, kr = xt.copy(), xr.copy()
    out = evaluate_hertz_pairs(xi, xj, *vel, *spin, ri, rj, mi, mj, kt, kr, model.packed(), dt)
    for got, want in zip((*out, kt, kr), ref, strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12 * np.abs(want).max())
    # A law that is switched off keeps no history.
    assert (np.abs(kt).max() == 0) == (mu_s == 0) and (np.abs(kr).max() == 0) == (mu_r == 0)
    # Both regimes occurred: some pairs slide, many stick; some rolling torques are capped.
    if mu_s > 0:
        assert 100 < np.count_nonzero(slip) < p - 100
    if mu_r > 0:
        assert 100 < np.count_nonzero(rolled) < p - 100
