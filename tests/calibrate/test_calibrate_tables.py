"""Joining sample files with their result files into AoR tables."""

from __future__ import annotations

import json

import numpy as np
import pytest

from demcal.calibrate.sampling import draw_samples, write_sample_file
from demcal.errors import ConfigError, ResultFileError
from demcal.tables import TABLE_COLUMNS, aggregate, read_table, write_table
from tests.calibrate.calibrate_toy import DEFAULT_BOX, run_toy, toy_aor


@pytest.fixture
def study(tmp_path):
    samples = tmp_path / "samples.csv"
    write_sample_file(samples, draw_samples(DEFAULT_BOX, "halton", 6), packing_seed=40)
    results = run_toy(samples, tmp_path / "runs", fail_runs=(2,))
    return samples, results


def test_aggregate_joins_in_run_order(study, tmp_path):
    samples, results = study
    table = aggregate(samples, results)
    assert tuple(table.columns) == TABLE_COLUMNS
    assert table["status"].tolist() == ["ok", "ok", "unstable", "ok", "ok", "ok"]
    ok = table["status"] == "ok"
    theta = table.iloc[:, 1:5].to_numpy(dtype=float)
    np.testing.assert_allclose(table.loc[ok, "aor"], toy_aor(theta[ok.to_numpy()]))
    assert table.loc[2, ["aor", "aor_first", "aor_profile"]].isna().all()
    assert table.loc[2, "reason"] == "overlap > 0.5 d"
    assert table["sim_time"].tolist() == [0.17] * 6

    path = tmp_path / "table.csv"
    write_table(path, table)
    back = read_table(path)
    assert back["status"].tolist() == table["status"].tolist()
    np.testing.assert_array_equal(back["aor"].to_numpy(), table["aor"].to_numpy(dtype=float))
    assert back.loc[0, "reason"] == "" and back.loc[2, "reason"] == "overlap > 0.5 d"


def test_truncated_result_named(study):
    samples, results = study
    text = results[3].read_text()
    results[3].write_text(text[: len(text) // 2])
    with pytest.raises(ResultFileError, match=str(results[3])):
        aggregate(samples, results)


def test_parameter_mismatch_named(study):
    samples, results = study
    record = json.loads(results[4].read_text())
    record["parameters"]["rolling_friction"] += 1e-3
    results[4].write_text(json.dumps(record))
    with pytest.raises(ResultFileError, match=f"{results[4]}.*do not match run 4"):
        aggregate(samples, results)


def test_seed_mismatch_named(study):
    samples, results = study
    record = json.loads(results[1].read_text())
    record["seed"] += 1
    results[1].write_text(json.dumps(record))
    with pytest.raises(ResultFileError, match=f"{results[1]}.*seed"):
        aggregate(samples, results)


def test_results_in_wrong_order_detected(study):
    samples, results = study
    with pytest.raises(ResultFileError, match="do not match run 0"):
        aggregate(samples, [results[1], results[0], *results[2:]])


def test_wrong_number_of_results(study):
    samples, results = study
    with pytest.raises(ConfigError, match="exactly one result per sample row"):
        aggregate(samples, results[:-1])
