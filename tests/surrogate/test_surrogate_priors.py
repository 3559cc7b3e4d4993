"""The surrogates' grids and candidates under a material's priors: a fixed parameter is not
gridded and every candidate holds it; a normal prior weights the probability rule."""

from __future__ import annotations

import numpy as np
import pytest

from demcal.materials import ParameterPrior, Prior
from demcal.parameters import PARAMETERS
from demcal.surrogate.candidates import find_candidates
from demcal.surrogate.grid import evaluate_grid, grid_points
from demcal.surrogate.settings import CandidateSettings
from tests.surrogate.surrogate_helpers import RANGES, TARGET, AnalyticModel, analytic_unit

FIXED_E = 0.75


def _prior(**priors) -> Prior:
    return Prior.over(RANGES.lower_array, RANGES.upper_array, priors)


def _settings(**values) -> CandidateSettings:
    base = {"grid_points": 16, "k": 8, "keep": 4000, "chunk": 1000, "min_distance": 0.1}
    return CandidateSettings.from_values({**base, **values}, kind="nn")


def _run(prior=None, **values):
    model = AnalyticModel(std=lambda x: np.full(len(x), 0.3))
    return find_candidates(model, RANGES, _settings(**values), TARGET, packing_seed=100,
                           prior=prior)  # fmt: skip


def test_a_fixed_parameter_is_not_gridded():
    """5^3 points, each with e at its unit value 0.25; the kept points and their order are
    those of the full 5^4 grid's slice at e = 0.25 (a grid value of 5)."""
    fixed = {0: 0.25}
    grid = evaluate_grid(analytic_unit, 5, TARGET, keep=50, chunk=7, fixed=fixed)
    assert grid.size == 5**3 and grid.fixed == fixed
    points = grid.points()
    assert (points[:, 0] == 0.25).all()
    # the same as the slice e = 0.25 of the full grid, ranked the same way
    full = evaluate_grid(analytic_unit, 5, TARGET, keep=625, chunk=100)
    slice_ = full.points()[full.points()[:, 0] == 0.25][:50]
    np.testing.assert_array_equal(points, slice_)
    assert grid_points(5, 0, 125, fixed).shape == (125, 4)


def test_candidates_hold_the_fixed_value_exactly():
    result = _run(_prior(restitution=ParameterPrior.fixed(FIXED_E)))
    frame = result.candidates
    assert (frame["restitution"] == FIXED_E).all()
    assert (result.samples["restitution"] == FIXED_E).all()
    assert result.summary["grid_size"] == 16**3 and result.summary["distinct"]
    assert result.summary["prior"]["fixed"] == {"restitution": FIXED_E}
    assert "prior_weight" not in frame  # nothing shaped: p alone ranks
    # a material without priors: no prior block, the 4-D grid
    plain = _run()
    assert "prior" not in plain.summary and plain.summary["grid_size"] == 16**4


def test_a_normal_prior_weights_the_probability_rule():
    """mu_s ~ N(0.3, 0.05^2): the candidates lie where the prior is plausible (|mu_s - 0.3| of
    a few std), while without the prior they spread over mu_s in [0, 1]."""
    prior = _prior(sliding_friction=ParameterPrior.normal(0.3, 0.05))
    frame = _run(prior).candidates
    mu_s = frame["sliding_friction"].to_numpy()
    assert np.all(np.abs(mu_s - 0.3) < 0.16)
    assert (frame["prior_weight"] > 0.01).all()
    assert (frame["p_valid"] > 0.3).all()  # still likely to validate
    plain = _run().candidates["sliding_friction"].to_numpy()
    assert np.ptp(plain) > 0.5
    # the tolerance rule honours only the fixed parameters: it ignores the shaped prior
    tol = _run(prior, rule="tolerance", tolerance_fraction=0.01).candidates
    assert np.ptp(tol["sliding_friction"]) > 0.3


@pytest.mark.parametrize("name", PARAMETERS)
def test_any_parameter_can_be_fixed(name):
    j = PARAMETERS.index(name)
    value = float(RANGES.lower[j] + 0.4 * (RANGES.upper[j] - RANGES.lower[j]))
    frame = _run(_prior(**{name: ParameterPrior.fixed(value)})).candidates
    assert (frame[name] == value).all() and len(frame) == 8
