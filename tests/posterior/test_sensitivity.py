"""Sobol indices of known responses (demcal.posterior.sensitivity)."""

from __future__ import annotations

import numpy as np

from demcal.posterior.sensitivity import sobol_indices

LO, HI = np.zeros(3), np.ones(3)
NAMES = ("a", "b", "c")


def _additive(theta: np.ndarray) -> np.ndarray:
    # var(2a) = 4/12, var(b) = 1/12, c inert: S = 0.8, 0.2, 0 with no interaction
    return 2.0 * theta[:, 0] + theta[:, 1]


def test_additive_response_gives_its_variance_shares():
    s = sobol_indices(_additive, LO, HI, n_base=2048, seed=3, names=NAMES)
    assert abs(s["a"]["ST"] - 0.8) < 0.05 and abs(s["b"]["ST"] - 0.2) < 0.05
    assert abs(s["c"]["ST"]) < 0.01
    assert abs(s["a"]["S1"] - s["a"]["ST"]) < 0.05  # additive: no interaction


def test_same_seed_same_indices_and_confidence_widths_also_for_seed_zero():
    for seed in (0, 5):
        first = sobol_indices(_additive, LO, HI, n_base=256, seed=seed, names=NAMES)
        again = sobol_indices(_additive, LO, HI, n_base=256, seed=seed, names=NAMES)
        assert first == again
