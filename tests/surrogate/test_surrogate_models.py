"""NN ensemble and RF surrogates on an analytic forward model: accuracy, selection on the
validation part, uncertainty, determinism, save/load.

Thresholds: the analytic AoR has a standard deviation of about 5.4 deg over the box, so predicting
the mean gives an MAE of about 4.4 deg. A smooth 4-d linear map is easy for a ReLU MLP: 0.5 deg is
half the 1-deg validation tolerance (measured 0.14-0.28 with 3 models on 300 rows). A forest is
piecewise constant on cells of ~240 training points, so its error is the slope times the cell
width: 1.5 deg is a third of the mean predictor's MAE (measured 0.6-1.0).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from demcal.surrogate.dataset import Dataset, split_arrays
from demcal.surrogate.features import LOG_OFFSET, input_features
from demcal.surrogate.nn import (
    choose_members,
    load_nn,
    search_nn,
    search_plan,
    train_mlp,
)
from demcal.surrogate.rf import load_rf, train_rf
from demcal.surrogate.settings import NNSettings, RFSettings
from tests.surrogate.surrogate_helpers import RANGES, analytic_unit

torch.set_num_threads(1)


def _dataset(x: np.ndarray, y: np.ndarray, seed: int = 0) -> Dataset:
    return Dataset(*split_arrays(x, y, seed=seed), RANGES, {}, ())


@pytest.fixture(scope="module")
def data() -> Dataset:
    x = np.random.default_rng(0).random((300, 4))
    return _dataset(x, analytic_unit(x))


def _nn(**values) -> NNSettings:
    return NNSettings.from_values({"epochs": 50, **values})


def _half_box_curve(rng: np.random.Generator, n: int) -> Dataset:
    """A curved response sampled on the half box e_unit < 0.5 only."""
    x = rng.random((n, 4))
    x[:, 0] *= 0.5
    y = analytic_unit(x) + 6.0 * np.sin(5.0 * x[:, 0]) + 4.0 * x[:, 1] * x[:, 2]
    return _dataset(x, y)


def test_nn_search_picks_on_validation_and_reports_test_error(data):
    model, metrics = search_nn(data, _nn(search_size=4, ensemble_size=2), seed=0)
    assert metrics["mae"] == metrics["test_mae"] < 0.5
    assert metrics["rmse"] == metrics["test_rmse"] >= metrics["mae"]
    table = metrics["search"]
    ranked = sorted(table, key=lambda row: row["validation_mae"])
    assert [row["rank"] for row in ranked] == [0, 1, 2, 3]
    # the ensemble is the two best by validation MAE, best first
    assert [(m["layers"], m["neurons"]) for m in metrics["ensemble"]] == [
        (row["layers"], row["neurons"]) for row in ranked[:2]
    ]
    assert (model.members[0].layers, model.members[0].neurons) == (
        metrics["architecture"]["layers"],
        metrics["architecture"]["neurons"],
    )
    # the reported error is the ensemble mean's on the test part
    mean = model.predict(data.x_test)
    assert metrics["test_mae"] == pytest.approx(np.mean(np.abs(mean - data.y_test)))
    assert len(metrics["parity"]["true"]) == len(data.y_test) == metrics["parity"]["std"].__len__()
    assert np.array_equal(model.screen(data.x_test), model.members[0].predict(data.x_test))


def test_nn_ensemble_is_unsure_where_it_has_no_data():
    # a curved response, trained on the half box e_unit < 0.5 only: the members extrapolate the
    # curve differently on the other half (a linear map they would all extrapolate alike).
    # Without the trend: a fitted trend is shared by every member, so the spread sees only the
    # nets' part (candidates are kept near the data by max_support_distance instead).
    rng = np.random.default_rng(3)
    model, metrics = search_nn(
        _half_box_curve(rng, 300),
        _nn(search_size=8, ensemble_size=4, trend="none", uncertainty="ensemble", inputs="linear"),
    )
    assert model.residual_gp is None
    assert len(model.members) == 4
    inside, outside = rng.random((500, 4)), rng.random((500, 4))
    inside[:, 0] *= 0.5
    outside[:, 0] = 1.0
    _, std_in = model.predict_with_std(inside)
    _, std_out = model.predict_with_std(outside)
    assert np.median(std_out) > 2 * np.median(std_in)  # measured 1.6 vs 0.54 deg


def test_with_the_residual_gp_the_nn_is_its_members_plus_the_gp():
    rng = np.random.default_rng(3)
    model, metrics = search_nn(
        _half_box_curve(rng, 120), _nn(search_size=4, ensemble_size=3, uncertainty="residual_gp")
    )
    gp = model.residual_gp
    assert metrics["residual_gp"]["amplitude"] == gp.amplitude > 0
    assert gp.noise == pytest.approx(0.8**2)  # the configured seed noise
    points = rng.random((200, 4))
    members_mean, spread = model.members_mean_std(points)
    correction, gp_std = gp.predict(points)
    mean, std = model.predict_with_std(points)
    assert np.allclose(mean, members_mean + correction)
    assert np.allclose(std**2, spread**2 + gp_std**2)
    assert np.array_equal(model.predict(points), mean)


def test_log_inputs_map_the_three_friction_inputs_onto_the_unit_interval():
    x = np.array([[0.3, 0.0, 1.0, 0.1], [0.7, 1.0, 0.0, 0.5]])
    f = input_features(x, "log")
    assert f.dtype == np.float32
    assert np.array_equal(f[:, 0], x[:, 0].astype(np.float32))  # e as it is
    assert f[0, 1] == f[1, 2] == 0.0 and f[0, 2] == f[1, 1] == 1.0
    c = LOG_OFFSET
    assert f[0, 3] == pytest.approx(np.log((0.1 + c) / c) / np.log((1 + c) / c), rel=1e-6)
    assert np.array_equal(input_features(x, "linear"), x.astype(np.float32))


def test_log_inputs_fit_a_response_that_is_steep_near_zero_better():
    # the AoR's shape: steep in mu_s near 0, flat above (as the DEM tables show)
    def steep(u):
        return 30.0 + 4.0 * np.log(u[:, 1] + 0.01) + 3.0 * u[:, 0]

    x = np.random.default_rng(5).random((80, 4))
    data = _dataset(x, steep(x))
    # judged on a dense grid, not on the 12 test rows of 80 (whose MAE swaps the order between
    # training seeds), and for two training seeds
    grid = np.random.default_rng(6).random((4000, 4))
    settings = {"search_size": 3, "ensemble_size": 2, "epochs": 200}
    mae = {"linear": [], "log": []}
    for seed in (1, 2):
        for inputs in mae:
            model, _ = search_nn(data, _nn(**settings, inputs=inputs), seed=seed)
            mae[inputs].append(float(np.mean(np.abs(model.predict(grid) - steep(grid)))))
    assert all(lg < li for lg, li in zip(mae["log"], mae["linear"], strict=True)), mae
    # typical errors: log 0.28, 0.13 against linear 0.29, 0.28 deg
    assert np.mean(mae["log"]) < 0.8 * np.mean(mae["linear"]), mae


def test_members_far_worse_than_the_best_are_left_out():
    mae = [3.0, 1.0, 2.5, 1.9, 9.0, 1.0]
    assert choose_members(mae, 4) == [1, 5, 3]  # 2.5 > 2 x 1.0; ties in plan order
    assert choose_members(mae, 2) == [1, 5]
    assert choose_members([4.0], 5) == [0]
    # a very good best net: members within 0.5 deg of it are kept
    assert choose_members([0.1, 0.55, 0.62], 3) == [0, 1]


def test_a_lone_member_is_joined_by_new_seeds_of_its_architecture(data):
    model, metrics = search_nn(data, _nn(search_size=1, ensemble_size=5), seed=2)
    best = metrics["search"][0]
    assert len(metrics["refill"]) == 3  # 3 wanted - 1 found + 1 spare
    assert all(
        (r["layers"], r["neurons"]) == (best["layers"], best["neurons"]) for r in metrics["refill"]
    )
    assert len({r["init_seed"] for r in metrics["refill"]} | {best["init_seed"]}) == 4
    assert len(model.members) == 3
    assert model.predict_with_std(data.x_test)[1].max() > 0


def test_nn_same_seed_same_ensemble(data):
    settings = _nn(search_size=2, ensemble_size=2, epochs=3)
    a, _ = search_nn(data, settings, seed=4)
    b, _ = search_nn(data, settings, seed=4)
    c, _ = search_nn(data, settings, seed=5)
    for x in (data.x_test,):
        assert np.array_equal(a.predict_with_std(x)[1], b.predict_with_std(x)[1])
        assert not np.array_equal(a.predict(x), c.predict(x))


def test_the_quadratic_trend_lowers_the_mlp_error_on_a_curved_response():
    """The nets model the residual of a least-squares quadratic: on a response the quadratic
    nearly captures, every seed fits far better than the same net on the AoR itself
    (measured: MAE 0.04-0.08 with the trend, 0.31-0.95 deg without)."""
    from tests.surrogate.surrogate_helpers import analytic_unit as base

    rng = np.random.default_rng(3)
    x = rng.random((300, 4))
    y = base(x) + 6.0 * np.sin(2.0 * x[:, 0]) + 4.0 * x[:, 1] * x[:, 2]
    for seed in range(3):
        errors = {
            trend: np.mean(
                np.abs(
                    train_mlp(
                        x, y, 4, 10, epochs=50, seed=seed, learning_rate=0.01, trend=trend
                    ).predict(x)
                    - y
                )
            )
            for trend in ("none", "quadratic")
        }
        assert errors["quadratic"] < 0.5 * errors["none"], errors


def test_train_mlp_is_seeded(data):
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
    model, _ = search_nn(data, _nn(search_size=3, ensemble_size=2, epochs=2))
    model.save(tmp_path / "nn.pt", {"lower": list(RANGES.lower), "upper": list(RANGES.upper)})
    loaded, saved = load_nn(tmp_path / "nn.pt")
    assert saved["lower"] == list(RANGES.lower)
    for got, want in zip(
        loaded.predict_with_std(data.x_test), model.predict_with_std(data.x_test), strict=True
    ):
        assert np.array_equal(got, want)
    assert np.array_equal(loaded.support_unit, data.x_train)
    assert loaded.validation_mae == model.validation_mae
    assert loaded.residual_gp.as_dict() == model.residual_gp.as_dict()


def test_rf_reaches_threshold_importances_and_roundtrip(data, tmp_path):
    settings = RFSettings.from_values({"n_trees": 50})
    model, metrics = train_rf(data, settings, seed=0)
    # the quadratic trend holds the linear map exactly: the forest models zero residuals
    assert metrics["mae"] == metrics["test_mae"] < 0.05
    plain, plain_metrics = train_rf(data, RFSettings.from_values({"n_trees": 50, "trend": "none"}))
    assert 0.05 < plain_metrics["test_mae"] < 1.5
    imp = metrics["feature_importances"]  # permutation importances of the whole model
    # coefficient x range: mu_r 15 > mu_s 10 > Bo 5 > e 1
    assert (
        imp["rolling_friction"] > imp["sliding_friction"] > imp["bond_number"] > imp["restitution"]
    )
    again, _ = train_rf(data, settings, seed=0)
    assert np.array_equal(again.predict(data.x_test), model.predict(data.x_test))
    model.save(tmp_path / "rf.joblib", {"lower": [0.0] * 4})
    loaded, _ = load_rf(tmp_path / "rf.joblib")
    assert np.array_equal(loaded.predict(data.x_test), model.predict(data.x_test))
    assert np.array_equal(loaded.support_unit, data.x_train)


def test_rf_spread_is_the_trees_spread_and_threads_do_not_change_it(data):
    model, _ = train_rf(data, RFSettings.from_values({"n_trees": 20}), seed=1, threads=2)
    x = np.random.default_rng(9).random((5000, 4))
    mean, std = model.predict_with_std(x)
    trees = np.stack([t.predict(x.astype(np.float32)) for t in model.forest.estimators_])
    trend = model.trend_value(x)
    assert np.allclose(mean, trees.mean(axis=0) + trend)
    assert np.allclose(std, trees.std(axis=0, ddof=1))
    assert np.allclose(mean, model.predict(x))
    parallel = model.predict(x)
    model.set_threads(1)
    assert np.array_equal(parallel, model.predict(x))
    assert np.array_equal(std, model.predict_with_std(x)[1])


def test_rf_noise_free_data_give_a_small_spread_near_the_data():
    # a step in mu_s: trees agree far from the step and disagree at it
    rng = np.random.default_rng(2)
    x = rng.random((400, 4))
    y = np.where(x[:, 1] > 0.5, 40.0, 30.0)
    model, _ = train_rf(_dataset(x, y), RFSettings.from_values({"n_trees": 50}), seed=0)
    probe = rng.random((200, 4))
    far, step = probe.copy(), probe.copy()
    far[:, 1], step[:, 1] = 0.1, 0.5
    assert np.median(model.predict_with_std(far)[1]) < 0.5
    assert np.median(model.predict_with_std(step)[1]) > 2.0


def test_the_trend_removes_the_forest_bias_on_a_steep_response():
    # AoR rising steeply with mu_s near 0 (as the heap test's does): a piecewise constant
    # forest averages across the slope there
    rng = np.random.default_rng(4)
    x = rng.random((200, 4))

    def steep(u):
        return 20.0 + 30.0 * (1.0 - np.exp(-u[:, 1] / 0.15)) + 5.0 * u[:, 2]

    data = _dataset(x, steep(x))
    probe = rng.random((2000, 4))
    probe[:, 1] *= 0.2  # the steep part
    errors = {}
    for trend in ("none", "quadratic"):
        model, _ = train_rf(data, RFSettings.from_values({"n_trees": 50, "trend": trend}))
        errors[trend] = np.mean(np.abs(model.predict(probe) - steep(probe)))
    assert errors["quadratic"] < 0.8 * errors["none"]  # measured 1.15 vs 1.65 deg


def test_nn_search_in_worker_processes_equals_serial(data):
    settings = _nn(search_size=2, ensemble_size=2, epochs=2)
    serial, m1 = search_nn(data, settings, seed=3, threads=1)
    parallel, m2 = search_nn(data, settings, seed=3, threads=2)
    assert [r["validation_mae"] for r in m1["search"]] == [
        r["validation_mae"] for r in m2["search"]
    ]
    assert np.array_equal(serial.predict(data.x_test), parallel.predict(data.x_test))


def test_rf_search_picks_lowest_validation_error(data):
    model, metrics = train_rf(data, RFSettings.from_values({"n_trees": 20, "search": True}))
    table = metrics["search_table"]
    assert len(table) == 9
    best = min(table, key=lambda row: row["validation_mae"])
    assert (metrics["max_depth_used"], metrics["min_samples_leaf_used"]) == (
        best["max_depth"],
        best["min_samples_leaf"],
    )
    assert model.forest.min_samples_leaf == best["min_samples_leaf"]
    assert metrics["mae"] < 1.5
