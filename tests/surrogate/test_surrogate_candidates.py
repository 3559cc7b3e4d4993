"""Candidates on the analytic model: within tolerance, distinct, widening, exclusion, samples."""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import pdist

from demcal.surrogate.candidates import select_candidates, validation_samples
from demcal.surrogate.grid import evaluate_grid
from tests.surrogate.surrogate_helpers import RANGES, TARGET, analytic_aor, analytic_unit


def _grid(n=16):
    return evaluate_grid(analytic_unit, n, TARGET, keep=5000, chunk=4096)


def test_k_distinct_candidates_hit_the_analytic_target():
    tol = 0.01 * TARGET
    sel = select_candidates(_grid(), 10, tol, min_distance=0.1)
    params = RANGES.from_unit(sel.unit)
    assert len(params) == 10 and sel.distinct
    assert np.all(np.abs(analytic_aor(params) - TARGET) <= sel.tolerance + 1e-12)
    assert pdist(sel.unit).min() >= 0.1
    # farthest-point selection spreads along the ridge: far wider than the minimum distance
    assert pdist(sel.unit).max() > 1.0
    frame = sel.frame(RANGES, "nn")
    assert list(frame["candidate"]) == list(range(10))
    assert np.allclose(frame["predicted_aor"], analytic_aor(params))


def test_tolerance_is_widened_and_recorded():
    base = 1e-6 * TARGET
    sel = select_candidates(_grid(), 10, base, min_distance=0.1)
    assert sel.widenings > 0
    assert sel.tolerance == base * 2.0**sel.widenings
    assert np.all(np.abs(sel.predicted - TARGET) <= sel.tolerance)
    narrower = select_candidates(_grid(), 10, base * 2.0 ** (sel.widenings - 1), min_distance=0.1)
    assert narrower.widenings == 1  # one step fewer from one step higher


def test_exclusion_keeps_distance_from_validated_points():
    grid = _grid()
    first = select_candidates(grid, 10, 0.01 * TARGET, min_distance=0.1)
    second = select_candidates(grid, 10, 0.01 * TARGET, exclude_unit=first.unit, min_distance=0.1)
    gaps = np.linalg.norm(second.unit[:, None, :] - first.unit[None, :, :], axis=2)
    assert gaps.min() >= 0.1
    assert second.eligible < first.eligible


def test_validation_samples_fan_out_is_k_times_replicates():
    sel = select_candidates(_grid(), 4, 0.01 * TARGET, min_distance=0.1)
    samples = validation_samples(sel.frame(RANGES, "rf"), replicates=3, packing_seed=100)
    assert list(samples["run"]) == list(range(12))
    assert list(samples["seed"]) == [100, 101, 102] * 4
    assert np.allclose(samples.iloc[3:6, 1:5].to_numpy(), RANGES.from_unit(sel.unit[[1, 1, 1]]))


def test_failure_classifier_keeps_candidates_out_of_failure_region():
    from demcal.surrogate.failures import fit_failure_model
    from tests.surrogate.surrogate_helpers import table_frame

    params = RANGES.from_unit(np.random.default_rng(4).random((400, 4)))
    failed = tuple(int(i) for i in np.flatnonzero(params[:, 3] > 0.75))  # high adhesion breaks
    model = fit_failure_model([table_frame(params, failed=failed)], RANGES, seed=0)
    assert model.n_failed == len(failed) > 50
    grid = _grid()
    avoid = model.probability(grid.points()) > 0.5
    plain = select_candidates(grid, 10, 0.01 * TARGET, min_distance=0.1)
    safe = select_candidates(grid, 10, 0.01 * TARGET, min_distance=0.1, avoid=avoid)
    assert RANGES.from_unit(plain.unit)[:, 3].max() > 0.8
    assert RANGES.from_unit(safe.unit)[:, 3].max() <= 0.8
    assert safe.distinct and len(safe.unit) == 10
    clean = fit_failure_model([table_frame(params)], RANGES)
    assert clean.classifier is None and not clean.probability(grid.points()[:5]).any()
