"""The posterior's ridge measure: a weighted rank (Spearman) correlation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import spearmanr

from demcal.posterior.sampling import weighted_correlation, weighted_rank_correlation


def test_a_monotone_curved_ridge_is_a_perfect_rank_correlation():
    x = np.linspace(0.0, 1.0, 200)
    points = np.column_stack([x, np.exp(-6.0 * x)])  # falls, then levels off
    weights = np.ones(len(x))
    assert weighted_rank_correlation(points, weights)[0, 1] == pytest.approx(-1.0, abs=1e-3)
    assert weighted_correlation(points, weights)[0, 1] > -0.9  # Pearson's r sees less


def test_weights_count_as_repeated_points():
    rng = np.random.default_rng(4)
    points = rng.random((60, 3))
    points[:, 2] = points[:, 0] ** 3 + 0.1 * rng.random(60)
    counts = rng.integers(1, 4, 60)
    repeated = np.repeat(points, counts, axis=0)
    weighted = weighted_rank_correlation(points, counts.astype(float))
    plain = spearmanr(repeated).statistic  # ties of the repeats get the mid-rank too
    assert np.allclose(weighted, plain, atol=0.02)
