"""The identification rule on draws and families whose correlations are known."""

from __future__ import annotations

import numpy as np

from demcal.parameters import PARAMETERS
from demcal.report.identification import identification
from tests.report.world import MATERIAL

STATE = {"ranges": {p: [0.0, 1.0] for p in PARAMETERS}}


def draws(ridge: bool, n: int = 2000) -> np.ndarray:
    rng = np.random.default_rng(3)
    x = np.column_stack(
        [0.5 + 0.4 * rng.random(n), rng.random(n), rng.random(n), 0.45 + 0.1 * rng.random(n)]
    )
    if ridge:
        x[:, 2] = np.clip(0.9 - 0.8 * x[:, 1] + 0.03 * rng.normal(size=n), 0, 1)
    return x


def family(points) -> list[dict]:
    return [
        {
            "parameters": dict(zip(PARAMETERS, map(float, x), strict=True)),
            "calibration_scale": {"valid": True},
            "reference_scale": None,
        }
        for x in points
    ]


def test_correlated_draws_flag_the_pair():
    out = identification(MATERIAL, [STATE], [draws(ridge=True)], [])
    assert out["ridge_pairs"] == [["sliding_friction", "rolling_friction"]]
    assert "mu_s and mu_r lie along a ridge" in out["statement"]
    assert "raising one while lowering the other" in out["statement"]
    assert out["parameters"]["bond_number"]["verdict"] == "identified"  # 10 % of its range
    assert out["parameters"]["sliding_friction"]["verdict"] == "not identified"


def test_independent_draws_flag_nothing():
    out = identification(MATERIAL, [STATE], [draws(ridge=False)], [])
    assert out["ridge_pairs"] == []
    assert "No pair of parameters is correlated" in out["statement"]


def test_a_family_that_contradicts_the_draws_vetoes_the_ridge():
    spread = draws(ridge=False, n=8)  # validated combinations without the draws' correlation
    out = identification(MATERIAL, [STATE], [draws(ridge=True)], family(spread))
    pair = next(c for c in out["correlations"] if c["pair"] == list(PARAMETERS[1:3]))
    assert pair["posterior_r"] <= -0.9 and abs(pair["family_r"]) < 0.6
    assert out["ridge_pairs"] == []
    # a wide family makes a narrow posterior count as not identified
    assert out["parameters"]["bond_number"]["family_range_fraction"] is not None


def test_a_family_alone_can_show_the_ridge():
    line = np.column_stack(
        [np.full(6, 0.8), np.linspace(0.1, 0.7, 6), np.zeros(6), np.full(6, 0.3)]
    )
    line[:, 2] = 0.9 - 0.8 * line[:, 1]
    out = identification(MATERIAL, [], [], family(line))
    assert ["sliding_friction", "rolling_friction"] in out["ridge_pairs"]
    assert out["parameters"]["sliding_friction"]["posterior_width_fraction"] is None
