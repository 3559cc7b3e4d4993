"""Sampling and verdicts on analytic responses whose posteriors are known."""

from __future__ import annotations

import numpy as np
from scipy import stats

from demcal.parameters import PARAMETERS
from demcal.posterior import analyse, one_scale_term

UNIT_LO, UNIT_HI = np.zeros(4), np.ones(4)


def ridge_response(theta):
    """g = 30 + 20 (mu_s + Bo): only the sum matters; e and mu_r are inert."""
    return 30.0 + 20.0 * (theta[:, 1] + theta[:, 3]), np.zeros(len(theta))


def ridge_doc(seed=0):
    term = one_scale_term("heap_aor", 40.0, ridge_response, sigma_meas=0.5, sigma_seed=0.0)
    doc, _ = analyse([term], UNIT_LO, UNIT_HI, n_points=2**15, seed=seed, sobol_base=512)
    return doc


def test_known_ridge_verdicts_and_ridge():
    doc = ridge_doc()
    verdicts = doc["verdicts"]
    # mu_s + Bo = 0.5 +- 0.025: each alone spans [0, 0.5], half the box
    for name in ("sliding_friction", "bond_number"):
        assert verdicts[name]["verdict"] != "identified"
        assert 0.35 < doc["intervals"][name]["width90_fraction"] < 0.6
    for name in ("restitution", "rolling_friction"):
        assert verdicts[name] == {
            "verdict": "not identified",
            "reason": "the test does not respond to it",
        }
        assert abs(doc["sensitivity"]["heap_aor"][name]["ST"]) < 1e-6
    assert doc["sensitivity"]["heap_aor"]["sliding_friction"]["ST"] > 0.4
    top = doc["ridges"][0]
    assert top["parameters"] == ["sliding_friction", "bond_number"]
    assert top["r"] < -0.9  # along the ridge the two trade one for one
    assert "lowering" in top["meaning"]
    assert len(doc["ridges"]) == 1
    assert "ridge" in doc["statement"] and "does not respond" in doc["statement"]
    assert doc["sampling"]["ess"] > 500 and doc["sampling"]["converged"]


def test_verdicts_do_not_depend_on_the_master_seed():
    verdicts = [ridge_doc(seed)["verdicts"] for seed in (0, 1, 2)]
    assert verdicts[0] == verdicts[1] == verdicts[2]


def test_linear_response_gives_the_truncated_normal():
    """g = 20 + 10 theta_1 with sigma 1, y = 28, prior U[0.2, 1.0]: theta_1 | y is N(0.8, 0.1^2)
    truncated to [0.2, 1.0] (2 sigma above the mean); the other three stay uniform."""
    lo, hi = np.array([0.2, 0.0, 0.0, 0.0]), np.array([1.0, 1.0, 2.0, 1.0])

    def response(theta):
        return 20.0 + 10.0 * theta[:, 0], np.zeros(len(theta))

    term = one_scale_term("heap_aor", 28.0, response, sigma_meas=1.0, sigma_seed=0.0)
    doc, post = analyse([term], lo, hi, n_points=2**16, seed=3, sobol_base=256)
    exact = stats.truncnorm((0.2 - 0.8) / 0.1, (1.0 - 0.8) / 0.1, loc=0.8, scale=0.1)
    q = (0.05, 0.25, 0.50, 0.75, 0.95)
    got = [doc["intervals"]["restitution"][f"p{round(100 * p):02d}"] for p in q]
    # ESS ~ 1e5: an iid quantile's standard error is sqrt(p(1-p)/ESS)/pdf < 0.001 here (QMC
    # does better); 0.004 is > 4 of those and still 1/25 of the posterior's width
    assert post.ess > 5e4
    np.testing.assert_allclose(got, exact.ppf(q), atol=0.004)
    for j, name in enumerate(PARAMETERS[1:], start=1):
        iv = doc["intervals"][name]
        width = hi[j] - lo[j]
        assert abs((iv["p05"] - lo[j]) / width - 0.05) < 0.01
        assert abs((iv["p95"] - lo[j]) / width - 0.95) < 0.01
        assert abs(iv["width90_fraction"] - 0.9) < 0.02
    # (p95 - p05) / 0.8 = 0.42 of the box: the rule calls that loosely constrained
    assert doc["verdicts"]["restitution"]["verdict"] == "loosely constrained"
    assert doc["sampling"]["mc_error_fraction"] < 0.01
    assert doc["ridges"] == []


def test_low_ess_doubles_the_points():
    """A needle-sharp likelihood: the sampler doubles the points and says so."""

    def response(theta):
        return 20.0 + 10.0 * theta.sum(axis=1), np.zeros(len(theta))

    term = one_scale_term("heap_aor", 40.0, response, sigma_meas=0.01, sigma_seed=0.0)
    doc, _ = analyse(
        [term], UNIT_LO, UNIT_HI, n_points=2**12, seed=0, max_points=2**14, sobol_base=64
    )
    history = doc["sampling"]["history"]
    assert [h["n_points"] for h in history] == [2**12, 2**13, 2**14]
    assert doc["sampling"]["n_points"] == 2**14
