"""The residual GP of the NN (`demcal.surrogate.residual_gp`): its spread counts the rows
nearby, and its hyperparameters follow the validation residuals."""

from __future__ import annotations

import numpy as np
import pytest

from demcal.surrogate.residual_gp import ResidualGP


def test_the_latent_spread_is_the_gp_posterior_of_n_rows_at_a_point():
    # n rows at one point: latent variance C noise / (n C + noise) there, C far away
    amplitude, noise = 9.0, 0.64
    rng = np.random.default_rng(0)
    crowd = np.full((20, 4), 0.2) + rng.normal(0, 1e-6, (20, 4))
    lone = np.array([[0.8, 0.8, 0.8, 0.8]])
    x = np.vstack([crowd, lone])
    gp = ResidualGP(amplitude, 0.1, noise, x, rng.normal(0.0, 0.8, len(x)))
    _, std = gp.predict(np.array([[0.2] * 4, [0.8] * 4, [0.5, 0.2, 0.8, 0.5]]))
    assert std[0] ** 2 == pytest.approx(amplitude * noise / (20 * amplitude + noise), rel=1e-3)
    assert std[1] ** 2 == pytest.approx(amplitude * noise / (amplitude + noise), rel=1e-3)
    assert std[2] ** 2 == pytest.approx(amplitude, rel=1e-3)
    assert std[0] < 0.2 < 0.7 < std[1] < 0.8 < 2.9 < std[2]


def test_hyperparameters_follow_the_validation_residuals():
    rng = np.random.default_rng(1)
    x, x_val = rng.random((150, 4)), rng.random((40, 4))

    def smooth(u):  # what the NN misses: a few degrees across the box
        return 3.0 * np.sin(np.pi * u[:, 0]) + 2.0 * u[:, 1]

    gp = ResidualGP.fit(x, smooth(x), x_val, smooth(x_val), seed_noise=0.1)
    mean, std = gp.predict(x_val)
    assert np.mean(np.abs(mean - smooth(x_val))) < 0.3  # learns the residual
    assert gp.amplitude > 1.0
    # residuals that are seed noise, unrelated to x: the smallest amplitude, a small spread
    noise = ResidualGP.fit(
        x, rng.normal(0, 0.8, len(x)), x_val, rng.normal(0, 0.8, len(x_val)), seed_noise=0.8
    )
    assert noise.amplitude < 0.1 * 0.8**2  # a tenth of the noise variance at most
    assert np.max(noise.predict(x_val)[1]) < 0.2


def test_saved_and_rebuilt_gp_predict_the_same():
    rng = np.random.default_rng(2)
    x = rng.random((30, 4))
    gp = ResidualGP.fit(x, rng.normal(0, 1, 30), rng.random((10, 4)), rng.normal(0, 1, 10), 0.8)
    again = ResidualGP.from_dict(gp.as_dict())
    points = rng.random((50, 4))
    for got, want in zip(again.predict(points), gp.predict(points), strict=True):
        assert np.array_equal(got, want)
