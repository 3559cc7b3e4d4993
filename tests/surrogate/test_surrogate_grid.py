"""Chunked grid evaluation: decoding, exactness of counts, independence of the chunk size."""

from __future__ import annotations

import numpy as np

from demcal.surrogate.grid import evaluate_grid, grid_points
from tests.surrogate.surrogate_helpers import TARGET, analytic_unit


def test_grid_points_decode_flat_indices():
    pts = grid_points(3, 0, 81)
    assert pts.shape == (81, 4)
    assert np.array_equal(pts[0], [0, 0, 0, 0]) and np.array_equal(pts[-1], [1, 1, 1, 1])
    assert np.array_equal(pts[1], [0, 0, 0, 0.5])  # last parameter varies fastest
    assert len(np.unique(pts, axis=0)) == 81
    assert np.array_equal(grid_points(3, 10, 20), pts[10:20])


def test_chunks_equal_one_piece_and_counts_are_exact():
    ladder = [0.05, 0.2, 1.0]
    one = evaluate_grid(analytic_unit, 12, TARGET, tolerances=ladder, keep=500, chunk=12**4)
    full_err = np.abs(analytic_unit(grid_points(12, 0, 12**4)) - TARGET)
    for chunk in (1000, 777, 64):
        part = evaluate_grid(analytic_unit, 12, TARGET, tolerances=ladder, keep=500, chunk=chunk)
        assert np.array_equal(part.index, one.index)
        assert np.array_equal(part.predicted, one.predicted)
        assert np.array_equal(part.counts, one.counts)
    assert one.counts.tolist() == [int(np.sum(full_err <= t)) for t in ladder]
    # the kept points are exactly the 500 smallest errors
    assert len(one.index) == 500
    assert np.isclose(one.error.max(), np.sort(full_err)[499])
    assert one.pred_min == analytic_unit(np.array([[1.0, 0, 0, 0]]))[0]
    assert np.allclose(analytic_unit(one.points()), one.predicted)


def test_nn_grid_is_deterministic_and_chunk_size_only_moves_last_bits():
    from demcal.surrogate.nn import train_mlp

    x = np.random.default_rng(0).random((200, 4))
    model = train_mlp(x, analytic_unit(x), 3, 10, epochs=3, seed=0)
    a = evaluate_grid(model.predict, 10, TARGET, keep=300, chunk=1000)
    b = evaluate_grid(model.predict, 10, TARGET, keep=300, chunk=1000)
    assert np.array_equal(a.index, b.index) and np.array_equal(a.predicted, b.predicted)
    # float32 matrix products may round differently per batch shape: equal to ~1e-6 deg
    c = evaluate_grid(model.predict, 10, TARGET, keep=10**4, chunk=10**4)
    assert np.allclose(
        c.predicted[np.argsort(c.index)],
        model.predict(grid_points(10, 0, 10**4)),
        atol=1e-6,
        rtol=0,
    )
    common, ia, ic = np.intersect1d(a.index, c.index, return_indices=True)
    assert len(common) >= 295
    assert np.allclose(a.predicted[ia], c.predicted[ic], atol=1e-6, rtol=0)
