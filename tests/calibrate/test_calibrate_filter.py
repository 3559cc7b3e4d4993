"""The GrainLearning-style filter: formulas against an independent evaluation, and the toy loop."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.stats import multivariate_normal

from demcal.calibrate.grainlearning import (
    FilterSettings,
    effective_sample_size,
    posterior_weights,
    relative_misfit,
    run_iteration,
    solve_sigma,
)
from demcal.calibrate.mixture import Mixture
from demcal.calibrate.sampling import draw_samples
from demcal.errors import DemcalError
from tests.calibrate.calibrate_toy import DEFAULT_BOX, TARGET, toy_aor

# A fixed table with two observables (AoR and a second, e.g. bulk-density-like one) so that the
# observation weights W and the diag(y^2) scaling are both exercised; the last run failed.
Y = np.array([33.0, 2.0])
OBS_WEIGHTS = np.array([1.0, 4.0])
X = np.array(
    [
        [30.1, 2.10],
        [33.4, 1.90],
        [35.0, 2.00],
        [32.2, 2.40],
        [33.0, 1.70],
        [28.0, 2.05],
        [36.5, 1.95],
        [np.nan, np.nan],
    ]
)


def reference_weights(sigma: float) -> np.ndarray:
    """w_i ∝ N(y; x_i, Sigma) with Sigma = sigma W diag(y^2), det W = 1; failed runs weight 0."""
    w_matrix = np.diag(OBS_WEIGHTS) / np.linalg.det(np.diag(OBS_WEIGHTS)) ** (1 / len(Y))
    cov = sigma * w_matrix @ np.diag(Y**2)
    dens = np.array(
        [multivariate_normal(mean=x, cov=cov).pdf(Y) if np.all(np.isfinite(x)) else 0.0 for x in X]
    )
    return dens / dens.sum()


def reference_ess(w: np.ndarray) -> float:
    return 1.0 / (len(w) * np.dot(w, w))


@pytest.mark.parametrize("sigma", [0.002, 0.01, 0.3])
def test_weights_and_ess_match_direct_evaluation(sigma):
    w = posterior_weights(relative_misfit(X, Y, OBS_WEIGHTS), sigma)
    np.testing.assert_allclose(w, reference_weights(sigma), rtol=1e-10, atol=1e-300)
    assert w[-1] == 0.0
    assert effective_sample_size(w) == pytest.approx(
        reference_ess(reference_weights(sigma)), rel=1e-10
    )


def test_sigma_solves_ess_target_like_brentq():
    r = relative_misfit(X, Y, OBS_WEIGHTS)
    solution = solve_sigma(r, 0.3, 1e-12, 1e6, rtol=1e-9)
    expected = np.exp(
        brentq(
            lambda s: reference_ess(reference_weights(np.exp(s))) - 0.3,
            np.log(1e-4),
            np.log(10.0),
            xtol=1e-12,
        )
    )
    assert solution.bracket == "inside"
    assert solution.sigma == pytest.approx(expected, rel=1e-6)
    assert reference_ess(reference_weights(solution.sigma)) == pytest.approx(0.3, abs=1e-6)


def test_sigma_bracket_bounds_flagged():
    r = relative_misfit(X, Y, OBS_WEIGHTS)
    # 7 of 8 runs succeeded, so the ESS can never exceed 7/8: the upper bound is taken.
    upper = solve_sigma(r, 0.9, 1e-12, 1e6)
    assert upper.bracket == "upper" and upper.sigma == 1e6 and upper.ess < 0.9
    # The upper end of the bracket is the previous sigma when that is smaller.
    capped = solve_sigma(r, 0.3, 1e-12, 1e-4)
    assert capped.bracket == "upper" and capped.sigma == 1e-4
    # Identical observables: ESS is the same for every sigma, sigma_min is taken.
    same = relative_misfit(np.full((5, 1), 31.0), np.array([33.0]))
    lower = solve_sigma(same, 0.3, 1e-9, 1e6)
    assert lower.bracket == "lower" and lower.sigma == 1e-9 and lower.ess == pytest.approx(1.0)


def test_tiny_sigma_stays_finite():
    w = posterior_weights(relative_misfit(X, Y, OBS_WEIGHTS), 1e-12)
    assert np.all(np.isfinite(w)) and w.sum() == pytest.approx(1.0)
    # Every likelihood underflows in linear space (the reference gives 0/0); in log space the
    # whole weight goes to the run of smallest Mahalanobis distance.
    with np.errstate(invalid="ignore"):
        assert np.all(np.isnan(reference_weights(1e-12)[:-1]))
    cov = np.diag(OBS_WEIGHTS / np.sqrt(np.prod(OBS_WEIGHTS)) * Y**2)
    distance = [(Y - x) @ np.linalg.solve(cov, Y - x) for x in X[:-1]]
    assert w[int(np.argmin(distance))] == pytest.approx(1.0)


def test_importance_correction_divides_by_proposal_density():
    theta = draw_samples(DEFAULT_BOX, "lhs", 7, seed=4)
    unit = DEFAULT_BOX.to_unit(theta)
    mixture = Mixture(
        np.array([0.3, 0.7]),
        np.array([[0.2] * 4, [0.7] * 4]),
        np.array([np.eye(4) * 0.05, np.eye(4) * 0.1]),
    )
    log_q = mixture.logpdf(unit)
    q_direct = sum(
        p * multivariate_normal(m, c).pdf(unit)
        for p, m, c in zip(mixture.weights, mixture.means, mixture.covariances, strict=True)
    )
    np.testing.assert_allclose(np.exp(log_q), q_direct, rtol=1e-10)
    r = relative_misfit(X[:7], Y, OBS_WEIGHTS)
    expected = reference_weights(0.01)[:7] / q_direct
    np.testing.assert_allclose(
        posterior_weights(r, 0.01, log_q), expected / expected.sum(), rtol=1e-10
    )


def test_failed_runs_get_zero_weight_and_all_failed_raises():
    theta = draw_samples(DEFAULT_BOX, "halton", 10)
    aor = toy_aor(theta)
    aor[[1, 4, 7]] = np.nan
    result = run_iteration(theta, aor, np.array([TARGET]), DEFAULT_BOX, FilterSettings(), 10, 0)
    assert result.sigma_floor > 0.0  # the default floor gives failed runs no weight either
    assert np.all(result.weights[[1, 4, 7]] == 0.0)
    assert result.weights.sum() == pytest.approx(1.0)
    with pytest.raises(DemcalError, match="all 10 runs of this iteration failed"):
        run_iteration(
            theta, np.full(10, np.nan), np.array([TARGET]), DEFAULT_BOX, FilterSettings(), 10, 0
        )


def run_toy_loop(n: int, iterations: int, seed: int = 0, settings: FilterSettings | None = None):
    settings = FilterSettings(aor_noise=0.0) if settings is None else settings
    theta = draw_samples(DEFAULT_BOX, "halton", n)
    sigma, proposal, history = None, None, []
    for k in range(iterations):
        residual = np.abs(toy_aor(theta) - TARGET)
        result = run_iteration(
            theta,
            toy_aor(theta),
            np.array([TARGET]),
            DEFAULT_BOX,
            settings,
            n,
            seed + k,
            sigma,
            proposal,
        )
        history.append((theta, residual, result))
        theta, sigma, proposal = result.next_samples, result.sigma.sigma, result.mixture
    return theta, history


@pytest.mark.parametrize("aor_noise", [0.0, FilterSettings().aor_noise])
def test_toy_model_concentrates_on_the_ridge_within_three_iterations(aor_noise):
    # without (GrainLearning 2.0.5 parity) and with the default seed-noise floor
    settings = FilterSettings(aor_noise=aor_noise)
    theta, history = run_toy_loop(n=40, iterations=3, settings=settings)
    residuals = [h[1] for h in history] + [np.abs(toy_aor(theta) - TARGET)]
    within = [np.mean(r <= 1.0) for r in residuals]
    mean_abs = [r.mean() for r in residuals]
    # Uniform Halton samples: only a thin band of the box is within 1 deg.
    assert within[0] < 0.3 and mean_abs[0] > 3.0
    assert all(b >= a for a, b in zip(within, within[1:], strict=False)) and within[1] > within[0]
    # After three updates nearly every sample is on the ridge: the mean |residual| is below half
    # the 1-degree tolerance (and below a heap test's ~1 deg repeatability).
    assert within[-1] >= 0.9
    assert mean_abs[-1] < 0.5
    # The ridge is a line, not a point: the samples stay spread along it in mu_s and mu_r.
    assert np.ptp(theta[:, 1]) > 0.05 and np.ptp(theta[:, 2]) > 0.03
    sigmas = [h[2].sigma.sigma for h in history]
    assert all(b <= a for a, b in zip(sigmas, sigmas[1:], strict=False))
    assert np.all((theta > DEFAULT_BOX.lower_array) & (theta < DEFAULT_BOX.upper_array))


def test_same_seeds_same_samples():
    a, _ = run_toy_loop(n=20, iterations=2, seed=7)
    b, _ = run_toy_loop(n=20, iterations=2, seed=7)
    c, _ = run_toy_loop(n=20, iterations=2, seed=8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
