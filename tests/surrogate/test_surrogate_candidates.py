"""Candidate selection on analytic models with known mean, uncertainty and support."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.distance import pdist
from scipy.stats import norm

from demcal.surrogate.candidates import find_candidates, probability_valid, score_points, select
from demcal.surrogate.failures import fit_failure_model
from demcal.surrogate.grid import evaluate_grid
from demcal.surrogate.settings import CandidateSettings
from tests.surrogate.surrogate_helpers import (
    RANGES,
    TARGET,
    AnalyticModel,
    analytic_aor,
    table_frame,
)


def _settings(**values) -> CandidateSettings:
    base = {"grid_points": 16, "k": 8, "keep": 5000, "chunk": 4096, "min_distance": 0.1}
    return CandidateSettings.from_values({**base, **values}, kind="nn")


def _run(model, settings=None, **kwargs):
    return find_candidates(
        model, RANGES, settings or _settings(), TARGET, packing_seed=100, **kwargs
    )


def test_probability_of_a_valid_validation():
    # no spread: an indicator of |offset| <= tolerance
    p = probability_valid(np.array([33.5, 34.5]), np.zeros(2), 33.0, 1.0, 0.0, 2)
    assert p.tolist() == [1.0, 0.0]
    # on target: 2 Phi(tol / sigma) - 1 with sigma^2 = s^2 + noise^2 / R
    sigma = np.sqrt(0.6**2 + 0.8**2 / 2)
    p = probability_valid(np.array([33.0]), np.array([0.6]), 33.0, 1.0, 0.8, 2)
    assert p[0] == pytest.approx(2 * norm.cdf(1.0 / sigma) - 1)
    # symmetric in the offset, smaller with more spread, times (1 - P_fail)^R
    a, b = probability_valid(np.array([32.4, 33.6]), np.array([0.5, 0.5]), 33.0, 1.0, 0.8, 2)
    assert a == pytest.approx(b)
    wide = probability_valid(np.array([33.0]), np.array([2.0]), 33.0, 1.0, 0.8, 2)[0]
    assert wide < probability_valid(np.array([33.0]), np.array([0.2]), 33.0, 1.0, 0.8, 2)[0]
    failing = probability_valid(np.array([33.0]), np.array([0.6]), 33.0, 1.0, 0.8, 2, [0.5])
    assert failing[0] == pytest.approx(0.25 * (2 * norm.cdf(1.0 / sigma) - 1))


def test_k_distinct_candidates_on_the_target_ridge():
    result = _run(AnalyticModel(std=lambda x: np.full(len(x), 0.3)))
    frame = result.candidates
    params = frame[["restitution", "sliding_friction", "rolling_friction", "bond_number"]]
    truth = analytic_aor(params.to_numpy())
    assert len(frame) == 8 and result.summary["distinct"]
    assert np.all(frame["p_valid"] >= 0.5) and result.summary["fallback"] == "none"
    # p >= 0.5 with sigma = sqrt(0.09 + 0.32) = 0.64 deg: |offset| < 1 deg
    assert np.all(np.abs(truth - TARGET) < 1.0)
    unit = RANGES.to_unit(params.to_numpy())
    assert pdist(unit).min() >= 0.1 and pdist(unit).max() > 1.0  # spread along the ridge
    assert list(frame["candidate"]) == list(range(8))
    assert np.allclose(frame["predicted_aor"], truth)
    assert len(result.samples) == 16 and list(result.samples["seed"]) == [100, 101] * 8
    summary = result.summary
    assert summary["predicted_hit_rate"] == pytest.approx(frame["p_valid"].mean())
    assert summary["grid_size"] == 16**4 and summary["selected"] == 8


def test_uncertain_regions_are_avoided():
    # the model is unsure for e_unit > 0.5: candidates come from the other half
    def std(x):
        return np.where(x[:, 0] > 0.5, 3.0, 0.2)

    frame = _run(AnalyticModel(std=std)).candidates
    assert np.all(RANGES.to_unit(frame[["restitution"]].to_numpy().repeat(4, 1))[:, 0] <= 0.5)
    assert np.all(frame["predicted_std"] == 0.2)
    # the tolerance rule ignores the uncertainty and spreads over both halves
    tol = _run(AnalyticModel(std=std), _settings(rule="tolerance", tolerance_fraction=0.01))
    assert (tol.candidates["predicted_std"] == 3.0).any()


def test_candidates_stay_near_the_support():
    # fitted only on mu_r_unit < 0.4: no candidate beyond 0.1 of that
    rng = np.random.default_rng(1)
    support = rng.random((3000, 4))
    support[:, 2] *= 0.4
    model = AnalyticModel(std=lambda x: np.full(len(x), 0.3), support_unit=support)
    result = _run(model, _settings(max_support_distance=0.1))
    unit = RANGES.to_unit(
        result.candidates[
            ["restitution", "sliding_friction", "rolling_friction", "bond_number"]
        ].to_numpy()
    )
    assert unit[:, 2].max() <= 0.5 + 1e-9
    assert result.candidates["support_distance"].max() <= 0.1
    assert result.summary["fallback"] == "none"
    free = _run(model, _settings(max_support_distance=2.0)).candidates
    assert (
        RANGES.to_unit(
            free[["restitution", "sliding_friction", "rolling_friction", "bond_number"]].to_numpy()
        )[:, 2].max()
        > 0.6
    )


def test_threshold_is_lowered_then_support_dropped_then_filled():
    # a large spread everywhere: no point reaches p = 0.5; the threshold is lowered
    wide = _run(AnalyticModel(std=lambda x: np.full(len(x), 1.5)))
    s = wide.summary
    assert s["widenings"] > 0 and s["threshold_used"] < 0.5 and s["fallback"] == "none"
    assert np.all(wide.candidates["p_valid"] >= s["threshold_used"])
    # support only in one corner: the support criterion is dropped
    corner = AnalyticModel(std=lambda x: np.full(len(x), 0.3), support_unit=np.zeros((1, 4)))
    s = _run(corner, _settings(max_support_distance=0.05)).summary
    assert s["fallback"] == "support dropped" and s["selected"] == 8
    # K larger than the distinct points that exist: filled up to K
    s = _run(AnalyticModel(), _settings(k=40, min_distance=1.0)).summary
    assert s["fallback"] == "filled" and s["selected"] == 40 and not s["distinct"]


def test_failure_region_and_validated_points_are_avoided():
    params = RANGES.from_unit(np.random.default_rng(4).random((400, 4)))
    failed = tuple(int(i) for i in np.flatnonzero(params[:, 3] > 0.75))  # high adhesion breaks
    failures = [table_frame(params, failed=failed)]
    model = AnalyticModel(std=lambda x: np.full(len(x), 0.3))
    plain = _run(model)
    safe = _run(model, failure_tables=failures)
    assert plain.candidates["bond_number"].max() > 0.8
    assert safe.candidates["bond_number"].max() <= 0.8
    assert np.all(safe.candidates["failure_probability"] <= 0.5)
    info = safe.summary["failure_model"]
    assert info["failed"] == len(failed) and info["kept_points_avoided"] > 0
    # the next round keeps min_distance from what was validated
    validated = table_frame(
        plain.candidates[
            ["restitution", "sliding_friction", "rolling_friction", "bond_number"]
        ].to_numpy()
    )
    again = _run(model, exclude_tables=[validated])
    cols = ["restitution", "sliding_friction", "rolling_friction", "bond_number"]
    new = RANGES.to_unit(again.candidates[cols].to_numpy())
    old = RANGES.to_unit(plain.candidates[cols].to_numpy())
    assert np.linalg.norm(new[:, None] - old[None], axis=2).min() >= 0.1
    assert again.summary["excluded_points"] == 8


def test_the_target_is_explicit():
    model = AnalyticModel(std=lambda x: np.full(len(x), 0.3))
    frame = find_candidates(model, RANGES, _settings(), 37.0, packing_seed=1).candidates
    cols = ["restitution", "sliding_friction", "rolling_friction", "bond_number"]
    assert np.all(np.abs(analytic_aor(frame[cols].to_numpy()) - 37.0) < 1.0)
    assert np.all(np.abs(frame["predicted_aor"] - 37.0) < 1.0)


def test_selection_is_deterministic():
    model = AnalyticModel(std=lambda x: 0.2 + 0.5 * x[:, 1])
    failures = [
        table_frame(
            RANGES.from_unit(np.random.default_rng(2).random((200, 4))),
            failed=tuple(range(0, 200, 7)),
        )
    ]
    a = _run(model, failure_tables=failures)
    b = _run(model, failure_tables=failures)
    assert a.candidates.equals(b.candidates) and a.samples.equals(b.samples)


def test_scores_are_those_of_the_kept_points():
    settings = _settings()
    model = AnalyticModel(std=lambda x: x[:, 0])
    grid = evaluate_grid(model.screen, 16, TARGET, keep=5000, chunk=4096)
    points = score_points(model, grid, settings, TARGET)
    assert len(points.unit) == 5000 and np.array_equal(points.std, points.unit[:, 0])
    failure = fit_failure_model([table_frame(RANGES.from_unit(points.unit[:50]))], RANGES)
    assert failure.classifier is None
    chosen = select(points, settings, TARGET)
    assert len(chosen.rows) == 8 and chosen.rule == "probability"
