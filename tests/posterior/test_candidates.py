"""spread_candidates along a ridge, and a family's extent."""

from __future__ import annotations

import numpy as np
import pytest

from demcal.posterior import extent, spread_candidates

LO, HI = np.array([0.1, 0.1, 0.01, 0.0]), np.array([0.9, 1.0, 0.5, 1.0])


def test_candidates_span_a_line():
    rng = np.random.default_rng(0)
    t = rng.random(4000)
    start, end = np.array([0.2, 0.2, 0.3, 0.1]), np.array([0.8, 0.9, 0.05, 0.9])
    unit = start + t[:, None] * (end - start) + rng.normal(0.0, 0.005, (4000, 4))
    draws = LO + unit * (HI - LO)
    picks = spread_candidates(draws, (LO, HI), 6, rng_seed=1)
    assert picks.shape == (6, 4)
    assert len(np.unique(picks, axis=0)) == 6
    # position along the line of each pick: spread over most of it, in order, evenly
    s = ((picks - LO) / (HI - LO) - start) @ (end - start) / np.sum((end - start) ** 2)
    assert s.max() - s.min() > 0.7
    assert np.all(np.diff(s) > 0.08)


def test_two_long_directions_use_a_grid():
    rng = np.random.default_rng(2)
    unit = np.column_stack(
        [rng.random(3000), rng.random(3000), np.full(3000, 0.5), np.full(3000, 0.5)]
    )
    picks = spread_candidates(LO + unit * (HI - LO), (LO, HI), 4, rng_seed=0)
    u = (picks - LO) / (HI - LO)
    assert len(np.unique(picks, axis=0)) == 4
    assert np.ptp(u[:, 0]) > 0.4 and np.ptp(u[:, 1]) > 0.4  # both directions covered


def test_repeated_draws_stay_distinct():
    draws = np.repeat(LO + np.linspace(0, 1, 10)[:, None] * (HI - LO), 50, axis=0)
    picks = spread_candidates(draws, (LO, HI), 4)
    assert len(np.unique(picks, axis=0)) == 4


def test_extent():
    points = np.array([[0.1, 0.2, 0.01, 0.0], [0.5, 0.65, 0.01, 0.5]])
    got = extent(points, (LO, HI))
    assert got["sliding_friction"] == pytest.approx({"min": 0.2, "max": 0.65, "fraction": 0.5})
    assert got["rolling_friction"]["fraction"] == 0.0


def test_one_candidate_of_a_few_draws_is_the_most_central() -> None:
    # 3 draws on a line: none lies inside the 5-95 % range of a single slice but the middle one
    # may not either; the pick is the most central draw, never an error
    draws = np.array([[0.2, 0.2, 0.05, 0.1], [0.5, 0.5, 0.2, 0.5], [0.8, 0.9, 0.4, 0.9]])
    picks = spread_candidates(draws, (LO, HI), 1, rng_seed=0)
    assert picks.shape == (1, 4)
    np.testing.assert_array_equal(picks[0], draws[1])
