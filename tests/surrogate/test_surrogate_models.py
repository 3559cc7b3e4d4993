"""NN and RF surrogates on an analytic forward model: accuracy, determinism, save/load.

Thresholds: the analytic AoR has a standard deviation of about 5.4 deg over the box, so predicting
the mean gives an MAE of about 4.4 deg. A smooth 4-d linear map is easy for a ReLU MLP: 0.5 deg is
half the 1-deg validation tolerance (measured 0.14-0.28 with 3 models on 300 rows). A forest is
piecewise constant on cells of ~240 training points, so its error is the slope times the cell
width: 1.5 deg is a third of the mean predictor's MAE (measured 0.6-1.0).
"""

from __future__ import annotations

import numpy as np
import pytest

from demcal.surrogate.dataset import Dataset, split_arrays
from demcal.surrogate.nn import load_nn, search_nn, search_plan, train_mlp
from demcal.surrogate.rf import load_rf, train_rf
from tests.surrogate.surrogate_helpers import RANGES, analytic_unit


@pytest.fixture(scope="module")
def data() -> Dataset:
    x = np.random.default_rng(0).random((300, 4))
    return Dataset(*split_arrays(x, analytic_unit(x), seed=0), RANGES, {}, ())


def test_nn_search_reaches_threshold_and_reports(data):
    model, metrics = search_nn(data, 3, epochs=50, seed=0)
    assert metrics["mae"] < 0.5
    assert metrics["mae"] == min(row["mae"] for row in metrics["search"])
    assert len(metrics["search"]) == 3
    assert metrics["rmse"] >= metrics["mae"]
    assert len(metrics["parity"]["true"]) == len(data.y_test)
    assert (model.layers, model.neurons) == (
        metrics["architecture"]["layers"],
        metrics["architecture"]["neurons"],
    )


def test_nn_same_seed_same_model(data):
    a = train_mlp(data.x_train, data.y_train, 3, 8, epochs=3, seed=4)
    b = train_mlp(data.x_train, data.y_train, 3, 8, epochs=3, seed=4)
    c = train_mlp(data.x_train, data.y_train, 3, 8, epochs=3, seed=5)
    assert np.array_equal(a.predict(data.x_test), b.predict(data.x_test))
    assert not np.array_equal(a.predict(data.x_test), c.predict(data.x_test))


def test_search_plan_covers_grid_then_repeats():
    plan = search_plan(250, seed=1)
    arch = [(a, b) for a, b, _ in plan]
    assert len(set(arch[:154])) == 154
    assert all(2 <= a <= 15 and 5 <= b <= 15 for a, b in arch)
    assert len({s for _, _, s in plan}) == 250  # every model its own init seed
    assert search_plan(20, seed=1) == search_plan(20, seed=1)
    assert len(set(search_plan(20, seed=1))) == 20


def test_nn_save_load_roundtrip(data, tmp_path):
    model = train_mlp(data.x_train, data.y_train, 2, 5, epochs=2, seed=0)
    model.save(tmp_path / "nn.pt", {"lower": list(RANGES.lower), "upper": list(RANGES.upper)})
    loaded, saved = load_nn(tmp_path / "nn.pt")
    assert saved["lower"] == list(RANGES.lower)
    assert np.array_equal(loaded.predict(data.x_test), model.predict(data.x_test))


def test_rf_reaches_threshold_importances_and_roundtrip(data, tmp_path):
    model, metrics = train_rf(data, n_trees=50, seed=0)
    assert metrics["mae"] < 1.5
    imp = metrics["feature_importances"]
    # coefficient x range: mu_r 15 > mu_s 10 > Bo 5 > e 1
    assert (
        imp["rolling_friction"] > imp["sliding_friction"] > imp["bond_number"] > imp["restitution"]
    )
    again, _ = train_rf(data, n_trees=50, seed=0)
    assert np.array_equal(again.predict(data.x_test), model.predict(data.x_test))
    model.save(tmp_path / "rf.joblib", {"lower": [0.0] * 4})
    loaded, _ = load_rf(tmp_path / "rf.joblib")
    assert np.array_equal(loaded.predict(data.x_test), model.predict(data.x_test))


def test_rf_threads_do_not_change_predictions(data):
    model, _ = train_rf(data, n_trees=20, seed=1, threads=2)
    x = np.random.default_rng(9).random((5000, 4))
    parallel = model.predict(x)
    model.set_threads(1)
    assert np.array_equal(parallel, model.predict(x))


def test_nn_search_in_worker_processes_equals_serial(data):
    serial, m1 = search_nn(data, 2, epochs=2, seed=3, threads=1)
    parallel, m2 = search_nn(data, 2, epochs=2, seed=3, threads=2)
    assert [r["mae"] for r in m1["search"]] == [r["mae"] for r in m2["search"]]
    assert np.array_equal(serial.predict(data.x_test), parallel.predict(data.x_test))


def test_rf_cross_validation_picks_lowest_cv_error(data):
    model, metrics = train_rf(data, n_trees=20, seed=0, cv_folds=3)
    table = metrics["cv_search"]
    assert len(table) == 9
    best = min(table, key=lambda row: row["cv_mae"])
    assert (metrics["max_depth"], metrics["min_samples_leaf"]) == (
        best["max_depth"],
        best["min_samples_leaf"],
    )
    assert model.forest.max_depth == best["max_depth"]
    assert metrics["mae"] < 1.5
