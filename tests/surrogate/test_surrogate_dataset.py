"""Training sets: failed rows excluded and reported, unit scaling, seeded 3-way split, and
active-learning rows that always train."""

from __future__ import annotations

import numpy as np
import pytest

from demcal.errors import ConfigError
from demcal.surrogate.dataset import load_dataset, regression_metrics, split_counts
from tests.surrogate.surrogate_helpers import RANGES, random_table


def test_failed_rows_are_excluded_and_located(tmp_path):
    table = random_table(tmp_path / "t.csv", 50, seed=1, failed=(3, 17))
    data = load_dataset([tmp_path / "t.csv"], RANGES, seed=0)
    assert data.n_used == 48
    assert data.excluded["count"] == 2
    assert data.excluded["by_status"] == {"unstable": 2}
    where = {row["run"]: row for row in data.excluded["rows"]}
    assert set(where) == {3, 17}
    assert where[17]["rolling_friction"] == pytest.approx(table.loc[17, "rolling_friction"])
    # 70 / 15 / 15 of the 48 ok rows
    assert (len(data.y_train), len(data.y_val), len(data.y_test)) == (34, 7, 7)


def test_inputs_are_unit_scaled_and_split_is_seeded(tmp_path):
    random_table(tmp_path / "a.csv", 40, seed=2)
    random_table(tmp_path / "b.csv", 30, seed=3)
    paths = [tmp_path / "a.csv", tmp_path / "b.csv"]
    one, same, other = (load_dataset(paths, RANGES, seed=s) for s in (5, 5, 6))
    assert one.n_used == 70
    x = np.vstack([one.x_train, one.x_val, one.x_test])
    assert x.min() >= 0.0 and x.max() <= 1.0
    assert len(np.unique(x, axis=0)) == 70  # every row in exactly one part
    assert np.array_equal(one.x_test, same.x_test) and np.array_equal(one.y_train, same.y_train)
    assert np.array_equal(one.x_val, same.x_val)
    assert not np.array_equal(one.x_test, other.x_test)


def test_train_only_rows_always_train_and_leave_the_split_alone(tmp_path):
    random_table(tmp_path / "design.csv", 60, seed=2)
    al = random_table(tmp_path / "al.csv", 12, seed=9, failed=(5,))
    plain = load_dataset([tmp_path / "design.csv"], RANGES, seed=4)
    pooled = load_dataset(
        [tmp_path / "design.csv"], RANGES, seed=4, train_only_tables=[tmp_path / "al.csv"]
    )
    assert np.array_equal(pooled.x_val, plain.x_val)
    assert np.array_equal(pooled.x_test, plain.x_test)
    assert len(pooled.y_train) == len(plain.y_train) + 11
    al_unit = RANGES.to_unit(
        al.drop(index=5)[
            ["restitution", "sliding_friction", "rolling_friction", "bond_number"]
        ].to_numpy()
    )
    train = {tuple(r) for r in np.round(pooled.x_train, 12)}
    assert all(tuple(r) in train for r in np.round(al_unit, 12))
    assert pooled.excluded["count"] == 1
    roles = {s["table"]: s for s in pooled.sources}
    assert roles[str(tmp_path / "al.csv")] == {
        "table": str(tmp_path / "al.csv"),
        "role": "train_only",
        "ok": 11,
        "train": 11,
        "validation": 0,
        "test": 0,
        "rows": 12,
    }
    design = roles[str(tmp_path / "design.csv")]
    assert (design["train"], design["validation"], design["test"]) == (42, 9, 9)


def test_split_counts_leave_a_training_part():
    assert split_counts(100, 0.15, 0.15) == (15, 15)
    assert split_counts(10, 0.15, 0.15) == (2, 2)  # round(1.5) = 2
    assert split_counts(3, 0.4, 0.4) == (1, 1)
    assert split_counts(2, 0.4, 0.4) == (0, 0)


def test_too_few_training_rows_and_missing_tables_are_config_errors(tmp_path):
    random_table(tmp_path / "small.csv", 6, seed=1)
    with pytest.raises(ConfigError, match="--tables"):
        load_dataset([tmp_path / "small.csv"], RANGES, seed=0)
    with pytest.raises(ConfigError, match="missing.csv"):
        load_dataset([tmp_path / "missing.csv"], RANGES, seed=0)
    with pytest.raises(ConfigError, match="--train-only-tables"):
        load_dataset(
            [tmp_path / "small.csv"], RANGES, seed=0, train_only_tables=[tmp_path / "no.csv"]
        )


def test_metrics_are_mae_and_rmse():
    m = regression_metrics(np.array([1.0, 2.0, 3.0]), np.array([1.0, 4.0, 2.0]))
    assert m["mae"] == pytest.approx(1.0)
    assert m["rmse"] == pytest.approx(np.sqrt(5.0 / 3.0))
    assert regression_metrics(np.array([]), np.array([])) == {"mae": None, "rmse": None}
