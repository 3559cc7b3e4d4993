"""ResponseGP recovers a smooth response and the seed noise from noisy runs."""

from __future__ import annotations

import numpy as np

from demcal.posterior import ResponseGP

LO, HI = np.array([0.1, 0.1, 0.01, 0.0]), np.array([0.9, 1.0, 0.5, 1.0])
NOISE = 0.5


def truth(theta):
    u = (theta - LO) / (HI - LO)
    return 30.0 + 8.0 * np.sin(2.0 * u[:, 1]) + 5.0 * u[:, 2] ** 2 + 3.0 * u[:, 3]


def runs(n, seed):
    rng = np.random.default_rng(seed)
    theta = LO + rng.random((n, 4)) * (HI - LO)
    return theta, truth(theta) + rng.normal(0.0, NOISE, n)


def test_recovers_function_and_seed_noise():
    theta, y = runs(200, 0)
    gp = ResponseGP(LO, HI, random_state=0).fit(theta, y)
    assert abs(gp.seed_noise - NOISE) < 0.3 * NOISE
    test, _ = runs(500, 1)
    mean, std = gp.predict(test)
    error = mean - truth(test)
    assert np.sqrt(np.mean(error**2)) < 0.4  # below one run's seed noise
    # the latent std is the mean's uncertainty: below the seed noise, and honest about it
    assert np.median(std) < NOISE
    assert np.mean(np.abs(error) < 3 * std) > 0.9
    # restitution is inert: its length scale is far longer than the others
    lengths = gp.hyperparameters()["length_scales"]
    assert lengths[0] > 5 * max(lengths[1:])


def test_deterministic_and_holdout():
    theta, y = runs(120, 2)
    a = ResponseGP(LO, HI, random_state=4).fit(theta, y)
    b = ResponseGP(LO, HI, random_state=4).fit(theta, y)
    np.testing.assert_array_equal(a.predict(theta[:5])[0], b.predict(theta[:5])[0])
    groups = np.arange(len(y)) // 3
    check = a.holdout_mae(theta, y, groups)
    assert check["held_out_combinations"] == 8 and check["held_out_rows"] == 24
    assert check["mae"] < 2 * NOISE
