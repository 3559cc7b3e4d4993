"""The expected posterior after a new measurement, on toys with known answers (docs/design.md).

(a) Linear responses with Gaussian noise on a box wide enough that the posterior is Gaussian:
    adding y = c . theta + N(0, s^2) gives the covariance (S0^-1 + c c^T / s^2)^-1 whatever y
    is, so the expected 90 % widths, the volume ratio and the information gain are known.
(b) A ridge y1 = a + b: a second test of a - b collapses it and separates its branches, a
    second test of a + b does not, a test that responds to nothing changes nothing.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import norm

from demcal.design.branches import find_branches, unit
from demcal.design.expected import expected_posterior, widths90
from demcal.parameters import PARAMETERS
from demcal.posterior.likelihood import Term, log_likelihood
from demcal.posterior.sampling import importance_sample
from demcal.stats import weighted_quantiles

LO, HI = np.zeros(4), np.ones(4)
Z90 = 2 * norm.ppf(0.95)


def linear(c, s: float, value: float = 0.0):
    """The term y = c . theta + N(0, s^2) (a constant variance: no emulator uncertainty)."""
    c = np.asarray(c, dtype=float)

    def predict(theta):
        theta = np.atleast_2d(theta)
        return theta @ c, np.full(len(theta), s**2)

    return Term("toy", value, predict)


def posterior(terms, n_points=2**16, seed=0):
    return importance_sample(lambda t: log_likelihood(terms, t), LO, HI, n_points, seed=seed)


def expected(post, term, labels=None, **kw):
    u = unit(post.points, LO, HI)
    labels = np.zeros(len(u), dtype=int) if labels is None else labels
    return expected_posterior(post.points, post.weights, term.predict, u, labels, **kw)


def test_presorted_widths_equal_the_weighted_quantiles() -> None:
    rng = np.random.default_rng(3)
    u, w = rng.random((500, 4)), rng.random(500)
    w[:20] = 0.0
    w /= w.sum()
    q = weighted_quantiles(u, w, [0.05, 0.95])
    np.testing.assert_allclose(widths90(u, w, np.argsort(u, axis=0)), q[1] - q[0], atol=1e-14)


def test_linear_gaussian_expected_widths_match_the_closed_form() -> None:
    # current: two measurements, theta_1 + theta_2 = 1 and theta_1 - theta_2 = 0 (std 0.12
    # each): a Gaussian in (theta_1, theta_2) about (0.5, 0.5) with std 0.085, its edges 5.9
    # std from the box's; theta_3, theta_4 uniform (and inert for the new test too)
    s0 = 0.12
    terms = [linear([1, 1, 0, 0], s0, 1.0), linear([1, -1, 0, 0], s0, 0.0)]
    post = posterior(terms)
    a = np.array([[1.0, 1.0], [1.0, -1.0]])
    cov0 = np.linalg.inv(a.T @ a / s0**2)
    new_c, new_s = np.array([1.0, 0.0]), 0.06  # measures theta_1 alone, more precisely
    cov1 = np.linalg.inv(np.linalg.inv(cov0) + np.outer(new_c, new_c) / new_s**2)
    out = expected(post, linear([*new_c, 0, 0], new_s), n_truths=200, seed=1)
    w = out["width90_fraction"]
    for j in range(2):
        assert w[PARAMETERS[j]]["before"] == pytest.approx(Z90 * np.sqrt(cov0[j, j]), rel=0.02)
        # the reweighted Gaussian is the same for every y: the truths' spread is ~1e-5 and the
        # importance sampling's error (ESS ~ 7,000) is what is left
        assert w[PARAMETERS[j]]["after"] == pytest.approx(Z90 * np.sqrt(cov1[j, j]), rel=0.01)
    for j in (2, 3):  # uniform and untouched: 0.9 of the box before and after
        assert w[PARAMETERS[j]]["before"] == pytest.approx(0.9, abs=0.01)
        assert w[PARAMETERS[j]]["after"] == pytest.approx(0.9, abs=0.01)
    ratio = np.sqrt(np.linalg.det(cov1) / np.linalg.det(cov0))
    assert out["volume_ratio"] == pytest.approx(ratio, rel=0.01)
    gain = 0.5 * np.log2(1 + new_c @ cov0 @ new_c / new_s**2)
    assert out["information_gain_bits"] == pytest.approx(gain, rel=0.05)
    assert out["ess_ok"] and out["ess_after"]["median"] > 1000


@pytest.fixture(scope="module")
def ridge():
    """One measurement of a + b (e and mu_s here: the first two parameters), the others
    inert; its posterior, its branches (2, along the ridge) and unit points."""
    post = posterior([linear([1, 1, 0, 0], 0.03, 1.0)], n_points=2**16)
    labels, info = find_branches(
        post.points, post.weights, LO, HI, [True, True, False, False], 2, PARAMETERS
    )
    return post, labels, info


def test_the_ridge_branches_are_its_two_halves(ridge) -> None:
    post, labels, info = ridge
    assert info["parameters"] == list(PARAMETERS[:2])
    d = info["direction"]
    assert abs(d[PARAMETERS[0]]) == pytest.approx(np.sqrt(0.5), abs=0.02)
    assert d[PARAMETERS[0]] == pytest.approx(-d[PARAMETERS[1]], abs=0.02)  # along a + b = 1
    for branch in info["branches"]:
        assert branch["mass"] == pytest.approx(0.5, abs=0.03)
    medians = [b["median"][PARAMETERS[0]] for b in info["branches"]]
    assert min(medians) < 0.35 and max(medians) > 0.65  # a low / b high, and the reverse


def test_a_test_of_a_minus_b_collapses_the_ridge(ridge) -> None:
    post, labels, _ = ridge
    out = expected(post, linear([1, -1, 0, 0], 0.03), labels, n_truths=200, seed=2)
    for p in PARAMETERS[:2]:
        w = out["width90_fraction"][p]
        assert w["before"] > 0.7 and w["after"] < 0.15
    for p in PARAMETERS[2:]:
        assert out["width90_fraction"][p]["after"] == pytest.approx(0.9, abs=0.02)
    assert out["volume_reduction"] > 0.8
    assert out["separation_probability"] > 0.9
    assert out["separation_probability_before"] == 0.0


def test_a_second_test_of_a_plus_b_leaves_the_ridge(ridge) -> None:
    post, labels, _ = ridge
    out = expected(post, linear([1, 1, 0, 0], 0.03), labels, n_truths=200, seed=2)
    for p in PARAMETERS[:2]:
        w = out["width90_fraction"][p]
        assert w["after"] == pytest.approx(w["before"], rel=0.05)
    # the band narrows by 1/sqrt 2 across the ridge: the volume by the same factor, no more
    assert out["volume_ratio"] == pytest.approx(np.sqrt(0.5), rel=0.05)
    assert out["separation_probability"] < 0.1


def test_a_test_that_responds_to_nothing_changes_nothing(ridge) -> None:
    post, labels, _ = ridge
    out = expected(post, linear([0, 0, 0, 0], 0.5, 30.0), labels, n_truths=50, seed=2)
    for p in PARAMETERS:
        w = out["width90_fraction"][p]
        assert w["after"] == pytest.approx(w["before"], abs=1e-12)
    assert out["volume_ratio"] == pytest.approx(1.0, abs=1e-12)
    assert out["information_gain_bits"] == pytest.approx(0.0, abs=1e-12)
    assert out["separation_probability"] == 0.0


def test_same_inputs_and_seed_same_numbers(ridge) -> None:
    post, labels, _ = ridge
    runs = [
        expected(post, linear([1, -1, 0, 0], 0.1), labels, n_truths=30, seed=5) for _ in range(2)
    ]
    assert runs[0] == runs[1]


def test_a_parameter_pinned_by_its_box_keeps_the_volume_finite() -> None:
    lo, hi = np.array([0.0, 0.0, 0.0, 0.4]), np.array([1.0, 1.0, 1.0, 0.4])
    terms = [linear([1, 1, 0, 0], 0.05, 1.0)]
    post = importance_sample(lambda t: log_likelihood(terms, t), lo, hi, 2**12, seed=0)
    u = unit(post.points, lo, hi)
    out = expected_posterior(
        post.points, post.weights, linear([1, -1, 0, 0], 0.05).predict, u,
        np.zeros(len(u), dtype=int), n_truths=20, seed=0,
    )  # fmt: skip
    assert out["width90_fraction"]["bond_number"]["before"] == 0.0
    assert 0.0 < out["volume_ratio"] < 0.5
