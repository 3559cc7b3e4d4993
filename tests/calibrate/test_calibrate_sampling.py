"""Samplers and sample files."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from demcal.calibrate.sampling import (
    METHODS,
    draw_samples,
    regular_grid,
    write_sample_file,
)
from demcal.errors import ConfigError
from demcal.parameters import ParameterRanges
from demcal.tables.samples import SAMPLE_COLUMNS, read_sample_file

BOX = ParameterRanges((0.5, 0.0, 0.2, 1e-5), (1.0, 0.5, 0.7, 1.0))


def test_halton_first_point_is_lower_corner():
    points = draw_samples(BOX, "halton", 8)
    np.testing.assert_array_equal(points[0], BOX.lower_array)
    # Unscrambled Halton: the second point is the base-2/3/5/7 radical inverse of 1.
    np.testing.assert_allclose(BOX.to_unit(points[1:2])[0], [1 / 2, 1 / 3, 1 / 5, 1 / 7])


@pytest.mark.parametrize("method", METHODS)
def test_bounds_respected_and_deterministic(method):
    a = draw_samples(BOX, method, 200, seed=3)
    b = draw_samples(BOX, method, 200, seed=3)
    assert a.shape == (200, 4)
    assert np.all(a >= BOX.lower_array) and np.all(a <= BOX.upper_array)
    np.testing.assert_array_equal(a, b)
    # The points fill the box: every coordinate reaches into both outer tenths.
    unit = BOX.to_unit(a)
    assert np.all(unit.min(axis=0) < 0.1) and np.all(unit.max(axis=0) > 0.9)


@pytest.mark.parametrize("method", ["sobol", "lhs", "random"])
def test_seed_changes_random_samplers(method):
    assert not np.array_equal(
        draw_samples(BOX, method, 16, seed=1), draw_samples(BOX, method, 16, seed=2)
    )


def test_scrambled_halton_depends_on_seed_unscrambled_does_not():
    assert np.array_equal(
        draw_samples(BOX, "halton", 5, seed=1), draw_samples(BOX, "halton", 5, seed=2)
    )
    s1 = draw_samples(BOX, "halton", 5, seed=1, scramble=True)
    assert not np.array_equal(s1, draw_samples(BOX, "halton", 5, seed=2, scramble=True))
    np.testing.assert_array_equal(s1, draw_samples(BOX, "halton", 5, seed=1, scramble=True))


def test_regular_grid_covers_corners():
    grid = regular_grid(BOX, 3)
    assert grid.shape == (81, 4)
    np.testing.assert_array_equal(grid[0], BOX.lower_array)
    np.testing.assert_array_equal(grid[-1], BOX.upper_array)
    assert len(np.unique(grid, axis=0)) == 81
    np.testing.assert_allclose(np.unique(grid[:, 1]), [0.0, 0.25, 0.5])


def test_unknown_method_rejected():
    with pytest.raises(ConfigError, match="gauss"):
        draw_samples(BOX, "gauss", 4)


def test_sample_file_round_trip(tmp_path):
    values = draw_samples(BOX, "lhs", 7, seed=5)
    path = tmp_path / "s.csv"
    write_sample_file(path, values, packing_seed=1000)
    frame = read_sample_file(path)
    assert tuple(frame.columns) == SAMPLE_COLUMNS
    assert frame["run"].tolist() == list(range(7))
    assert frame["seed"].tolist() == list(range(1000, 1007))
    # Floats survive the CSV exactly, so result files can be matched to rows bit for bit.
    np.testing.assert_array_equal(frame.iloc[:, 1:5].to_numpy(), values)


def test_sample_file_with_bad_run_order_rejected(tmp_path):
    path = tmp_path / "s.csv"
    write_sample_file(path, draw_samples(BOX, "halton", 3), packing_seed=0)
    frame = pd.read_csv(path)
    frame.loc[1, "run"] = 5
    frame.to_csv(path, index=False)
    with pytest.raises(ConfigError, match=r"s\.csv.*'run'"):
        read_sample_file(path)
