"""The numba pair kernel against the NumPy reference, and the adhesion law."""

import numpy as np
import pytest

from demcal.dem import ContactModel
from demcal.dem.contact import evaluate_pairs
from tests.dem.reference import pair_reference


def _random_pairs(rng, p, model):
    ri = rng.uniform(40e-6, 100e-6, p)
    rj = rng.uniform(40e-6, 100e-6, p)
    direction = rng.normal(size=(p, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    # Overlaps from the adhesive gap to 5 % of the smaller radius.
    delta = rng.uniform(-1.2 * model.adhesion_range, 0.05 * np.minimum(ri, rj))
    xi = rng.normal(0, 1e-3, (p, 3))
    xj = xi - direction * (ri + rj - delta)[:, None]
    # Speeds and springs from tiny (sticking) to large (slipping); springs off the tangent plane.
    vel = [rng.normal(size=(p, 3)) * 10 ** rng.uniform(-8, -1, (p, 1)) for _ in range(2)]
    spin = [rng.normal(size=(p, 3)) * 10 ** rng.uniform(-4, 3, (p, 1)) for _ in range(2)]
    scale = 10 ** rng.uniform(-13, -6, (p, 1))
    xt = rng.normal(size=(p, 3)) * scale
    xr = rng.normal(size=(p, 3)) * scale
    return xi, xj, *vel, *spin, ri, rj, xt, xr


@pytest.mark.parametrize(
    "mu_s, mu_r, bond", [(0.5, 0.1, 1e-8), (0.0, 0.3, 0.0), (0.8, 0.0, 5e-9), (1e-3, 1e-3, 0.0)]
)
def test_kernel_matches_numpy_reference(mu_s, mu_r, bond):
    rng = np.random.default_rng(7)
    model = ContactModel.from_collision(6.8e-5, 0.4, 3e-9, mu_s, mu_r, adhesion_force=bond)
    xi, xj, vi, vj, wi, wj, ri, rj, xt, xr = _random_pairs(rng, 4000, model)
    xt *= mu_s > 0  # a switched-off law never builds a spring
    xr *= mu_r > 0
    dt = 6.8e-5 / 20
    ref = pair_reference(xi, xj, vi, vj, wi, wj, ri, rj, xt, xr, model, dt)
    kt, kr = xt.copy(), xr.copy()
    force, t_i, t_j = evaluate_pairs(xi, xj, vi, vj, wi, wj, ri, rj, kt, kr, model.packed(), dt)
    for got, want in zip((force, t_i, t_j, kt, kr), ref, strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    # A law that is switched off keeps no history.
    assert (np.abs(kt).max() == 0) == (mu_s == 0) and (np.abs(kr).max() == 0) == (mu_r == 0)
    # Both regimes occurred: some pairs slip (|F_t| at the cap), most stick.
    if mu_s > 0:
        n = (xi - xj) / np.linalg.norm(xi - xj, axis=1)[:, None]
        along = np.einsum("ij,ij->i", force, n)
        f_t = np.linalg.norm(force - along[:, None] * n, axis=1)
        touching = ri + rj - np.linalg.norm(xi - xj, axis=1) > 0
        slipping = f_t >= mu_s * np.abs(along + bond) * (1 - 1e-9)
        assert 100 < np.count_nonzero(slipping & touching) < np.count_nonzero(touching) - 100


def test_adhesion_force_separation_curve():
    k = 2.0
    model = ContactModel(stiffness=k, damping=0.0, adhesion_force=1e-6)
    gap = model.adhesion_range
    delta = np.concatenate([np.linspace(-2 * gap, 3 * gap, 501), [0.0, -gap]])
    p = delta.size
    r = np.full(p, 50e-6)
    xi = np.zeros((p, 3))
    xj = np.zeros((p, 3))
    xj[:, 2] = -(2 * r - delta)
    zero = np.zeros((p, 3))
    force, _, _ = evaluate_pairs(
        xi, xj, zero, zero, zero, zero, r, r, zero.copy(), zero.copy(), model.packed(), 1e-7
    )
    expected = np.where(
        delta >= 0, k * delta - 1e-6, np.where(delta >= -gap, -(1e-6 + k * delta), 0.0)
    )
    np.testing.assert_allclose(force[:, 2], expected, rtol=1e-12, atol=1e-18)
    np.testing.assert_array_equal(force[:, :2], 0.0)
    # The piecewise law is continuous: full pull at contact, zero at the end of the range.
    assert force[-2, 2] == pytest.approx(-1e-6) and force[-1, 2] == pytest.approx(0.0, abs=1e-18)
