"""OffsetModel: the b prior alone without reference runs, shrinking next to them."""

from __future__ import annotations

import numpy as np

from demcal.posterior import OffsetModel

LO, HI = np.zeros(4), np.ones(4)


def test_prior_alone_and_linearised_std():
    model = OffsetModel(LO, HI, 8.0, 15.0).fit(np.empty((0, 4)), [], [], [])
    g = np.array([30.0, 40.0])
    mean, std = model.predict(np.full((2, 4), 0.5), g)
    d = 1 / 8 - 1 / 15
    expected = g - np.degrees(np.arctan(np.tan(np.radians(g)) - 3.1 * d))
    np.testing.assert_allclose(mean, expected)
    # d offset / d b by central differences, times b_std 0.8
    slope = (model.prior_mean(g, 3.1 + 1e-4) - model.prior_mean(g, 3.1 - 1e-4)) / 2e-4
    np.testing.assert_allclose(std, slope * 0.8, rtol=1e-6)
    assert np.all(std > 1.0)  # b uncertain by 0.8: about 1.5-2 deg at 30-40 deg


def test_shrinks_at_reference_points_and_reverts_far_away():
    rng = np.random.default_rng(0)
    theta = 0.35 + 0.3 * rng.random((5, 4))  # the middle of the box
    g_cal = np.linspace(30.0, 38.0, 5)
    model = OffsetModel(LO, HI, 8.0, 15.0)
    measured = model.prior_mean(g_cal) - 3.0 + rng.normal(0.0, 0.5, 5)  # the prior is 3 deg off
    noise_std = 0.3
    model.fit(theta, g_cal, measured, np.full(5, noise_std**2))
    mean, std = model.predict(theta, g_cal)
    prior_std = model.prior_std(g_cal)
    assert np.all(std < 1.1 * noise_std) and np.all(std < 0.25 * prior_std)
    assert np.all(np.abs(mean - measured) < 2 * noise_std)
    # a corner of the box, far (in length scales) from all five
    far = np.array([[0.0, 1.0, 1.0, 0.0]])
    mean_far, std_far = model.predict(far, np.array([34.0]))
    np.testing.assert_allclose(std_far, model.prior_std(34.0), rtol=0.01)
    np.testing.assert_allclose(mean_far, model.prior_mean(34.0), atol=0.1)
