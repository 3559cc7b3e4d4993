"""Training sets: failed rows excluded and reported, scaling to the unit box, seeded split."""

from __future__ import annotations

import numpy as np
import pytest

from demcal.errors import ConfigError
from demcal.surrogate.dataset import load_dataset, regression_metrics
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
    assert len(data.y_test) == round(0.2 * 48)


def test_inputs_are_unit_scaled_and_split_is_seeded(tmp_path):
    random_table(tmp_path / "a.csv", 40, seed=2)
    random_table(tmp_path / "b.csv", 30, seed=3)
    paths = [tmp_path / "a.csv", tmp_path / "b.csv"]
    one, same, other = (load_dataset(paths, RANGES, seed=s) for s in (5, 5, 6))
    assert one.n_used == 70
    x = np.vstack([one.x_train, one.x_test])
    assert x.min() >= 0.0 and x.max() <= 1.0
    assert np.array_equal(one.x_test, same.x_test) and np.array_equal(one.y_train, same.y_train)
    assert not np.array_equal(one.x_test, other.x_test)


def test_missing_table_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="missing.csv"):
        load_dataset([tmp_path / "missing.csv"], RANGES, seed=0)


def test_metrics_are_mae_and_rmse():
    m = regression_metrics(np.array([1.0, 2.0, 3.0]), np.array([1.0, 4.0, 2.0]))
    assert m["mae"] == pytest.approx(1.0)
    assert m["rmse"] == pytest.approx(np.sqrt(5.0 / 3.0))
