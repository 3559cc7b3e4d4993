"""Proposal mixture: ensemble expansion, fit, truncated drawing, JSON form."""

from __future__ import annotations

import numpy as np
import pytest

from demcal.calibrate.grainlearning import FilterSettings, run_iteration
from demcal.calibrate.mixture import Mixture, draw_inside, expand_ensemble, fit_mixture
from demcal.errors import DemcalError
from demcal.parameters import ParameterRanges
from tests.calibrate.calibrate_toy import DEFAULT_BOX


def test_expand_ensemble_copies():
    points = np.arange(8.0).reshape(4, 2)
    expanded = expand_ensemble(points, np.array([0.5, 0.3, 0.19, 0.01]))
    # floor(10 * 4 * w) = 20, 12, 7, 0 copies
    assert len(expanded) == 39
    np.testing.assert_array_equal(np.unique(expanded[:, 0], return_counts=True)[1], [20, 12, 7])


def piled_ensemble(n: int = 40, seed: int = 1):
    """An ensemble whose weight sits on mu_s ~ 0 (the lower bound) and e ~ 1 (upper bound)."""
    rng = np.random.default_rng(seed)
    unit = rng.random((n, 4))
    unit[:, 0] = 1.0 - 0.01 * rng.random(n)
    unit[:, 1] = 0.01 * rng.random(n)
    weights = np.exp(-unit[:, 1] / 0.003)
    return unit, weights / weights.sum()


def test_draws_strictly_inside_for_posterior_piled_against_bounds():
    unit, weights = piled_ensemble()
    mixture = fit_mixture(unit, weights, max_components=0, seed=3)
    raw = mixture.sample(2000, np.random.default_rng(0))
    # Untruncated, a large part of the mixture lies outside the box ...
    assert np.mean((raw[:, 1] <= 0.0) | (raw[:, 0] >= 1.0)) > 0.1
    # ... but every drawn sample is strictly inside.
    drawn = draw_inside(mixture, 500, seed=4)
    assert drawn.shape == (500, 4)
    assert np.all((drawn > 0.0) & (drawn < 1.0))
    assert np.median(drawn[:, 1]) < 0.05


def test_run_iteration_next_samples_inside_physical_bounds():
    box = ParameterRanges((0.5, 0.0, 0.0, 0.0), (1.0, 0.5, 0.5, 0.5))
    unit, _ = piled_ensemble()
    theta = box.from_unit(unit)
    aor = 30.0 + 100.0 * theta[:, 1]  # target 30 sits on the lower bound of mu_s
    result = run_iteration(theta, aor, np.array([30.0]), box, FilterSettings(), 40, seed=2)
    nxt = result.next_samples
    assert np.all((nxt > box.lower_array) & (nxt < box.upper_array))
    assert np.median(nxt[:, 1]) < 0.02


def test_zero_width_range_is_held_fixed():
    box = ParameterRanges((0.7, 0.0, 0.0, 0.0), (0.7, 1.0, 1.0, 1.0))
    rng = np.random.default_rng(0)
    theta = box.from_unit(rng.random((20, 4)))
    result = run_iteration(
        theta, 20 + 15 * theta[:, 1], np.array([28.0]), box, FilterSettings(), 20, seed=0
    )
    assert np.all(result.next_samples[:, 0] == 0.7)
    assert np.all((result.next_samples[:, 1:] > 0.0) & (result.next_samples[:, 1:] < 1.0))


def test_mixture_outside_the_box_fails_loudly():
    outside = Mixture(np.array([1.0]), np.full((1, 4), -3.0), np.eye(4)[None] * 1e-4)
    with pytest.raises(DemcalError, match="strictly inside the parameter bounds"):
        draw_inside(outside, 10, seed=0, max_rounds=5)


def test_fit_and_draw_deterministic():
    unit, weights = piled_ensemble()
    a = draw_inside(fit_mixture(unit, weights, 3, seed=5), 30, seed=6)
    b = draw_inside(fit_mixture(unit, weights, 3, seed=5), 30, seed=6)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, draw_inside(fit_mixture(unit, weights, 3, seed=5), 30, seed=7))


def test_json_round_trip_and_physical_covariance():
    unit, weights = piled_ensemble()
    mixture = fit_mixture(unit, weights, 2, seed=0)
    data = mixture.to_dict(DEFAULT_BOX)
    assert data["n_components"] == 2
    width = DEFAULT_BOX.upper_array - DEFAULT_BOX.lower_array
    np.testing.assert_allclose(
        np.asarray(data["physical"]["covariances"])[0],
        np.diag(width) @ mixture.covariances[0] @ np.diag(width),
    )
    np.testing.assert_allclose(
        data["physical"]["means"], DEFAULT_BOX.lower_array + width * mixture.means
    )
    back = Mixture.from_dict(data)
    np.testing.assert_array_equal(back.logpdf(unit), mixture.logpdf(unit))
