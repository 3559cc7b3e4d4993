"""The method-neutral replicate validation: distinct selection and the verdict rule."""

import numpy as np
import pandas as pd

from demcal.parameters import PARAMETERS
from demcal.validation import select_distinct, validation_samples, validation_table

TARGET = 33.0


def _candidates(n: int) -> pd.DataFrame:
    rng = np.random.default_rng(3)
    frame = pd.DataFrame(rng.uniform(0.1, 0.9, (n, 4)), columns=list(PARAMETERS))
    frame.insert(0, "candidate", np.arange(n))
    return frame


def _table(samples: pd.DataFrame, aor: list[float | None], statuses: list[str]) -> pd.DataFrame:
    table = samples.copy()
    table["status"] = statuses
    table["reason"] = ""
    table["aor"] = [np.nan if a is None else a for a in aor]
    table["wall_time"] = 1.0
    return table


def test_a_candidate_with_a_failed_replicate_is_not_valid():
    cand = _candidates(3)
    samples = validation_samples(cand, replicates=2, packing_seed=10)
    assert samples["seed"].tolist() == [10, 11] * 3
    table = _table(
        samples,
        [33.2, 32.9, 33.1, None, 35.0, 35.5],
        ["ok", "ok", "ok", "timeout", "ok", "ok"],
    )
    frame, summary = validation_table(cand, table, TARGET, 1.0, method="nn")
    # candidate 1 has one ok replicate on target and a timeout: not valid
    assert frame["valid"].tolist() == [True, False, False]
    assert frame.loc[1, "n_failed"] == 1 and frame.loc[1, "abs_error"] < 1.0
    assert summary["n_valid"] == 1 and summary["failed_runs"] == 1
    assert summary["hit_rate"] == 1 / 3
    # best error and seed spread only count candidates whose replicates all finished
    assert summary["best_abs_error"] == abs(np.mean([33.2, 32.9]) - TARGET)
    expected_spread = np.mean([np.std([33.2, 32.9], ddof=1), np.std([35.0, 35.5], ddof=1)])
    assert np.isclose(summary["seed_spread"], expected_spread)


def test_select_distinct_keeps_min_distance_and_widens():
    rng = np.random.default_rng(0)
    unit = rng.uniform(0, 1, (2000, 4))
    error = np.abs(unit[:, 1] + unit[:, 2] - 1.0)  # a ridge of exact hits
    sel = select_distinct(unit, error, 8, 0.001, min_distance=0.1)
    chosen = unit[sel.rows]
    assert len(sel.rows) == 8 and sel.distinct
    assert sel.widenings > 0 and np.all(error[sel.rows] <= sel.tolerance)
    gaps = np.linalg.norm(chosen[:, None] - chosen[None], axis=2)[np.triu_indices(8, 1)]
    assert gaps.min() >= 0.1
    # the first point is the best one of the pool
    assert error[sel.rows[0]] == error[error <= sel.tolerance].min()


def test_select_distinct_respects_exclusion_and_avoid():
    unit = np.array([[0.0, 0, 0, 0], [0.02, 0, 0, 0], [0.5, 0, 0, 0], [1.0, 0, 0, 0]])
    error = np.array([0.0, 0.1, 0.2, 0.3])
    avoid = [False, False, True, False]
    kwargs = dict(min_distance=0.1, exclude_unit=unit[:1], avoid=avoid)
    # point 0 is excluded, 1 is too close to it, 2 is avoided: only 3 is eligible
    assert select_distinct(unit, error, 2, 1.0, fill=False, **kwargs).rows.tolist() == [3]
    filled = select_distinct(unit, error, 2, 1.0, **kwargs)
    assert len(filled.rows) == 2 and not filled.distinct


def test_the_dem_wall_time_counts_the_drum_runs_too():
    candidates = pd.DataFrame([[0.8, 0.3, 0.2, 0.1]], columns=list(PARAMETERS))
    candidates.insert(0, "candidate", [0])
    samples = validation_samples(candidates, 2, packing_seed=4)
    table = samples.copy()
    table["status"], table["aor"], table["wall_time"] = "ok", [33.0, 33.2], [2.0, 3.0]
    table["drum_status"], table["drum_aor"], table["drum_wall_time"] = "ok", [38.0, 38.4], 10.0
    _, heap = validation_table(candidates, table.drop(columns=["drum_wall_time"]), 33.0, 1.0, "nn")
    _, both = validation_table(candidates, table, 33.0, 1.0, "nn", drum_target=38.5)
    assert heap["wall_time_dem"] == 5.0 and both["wall_time_dem"] == 25.0
