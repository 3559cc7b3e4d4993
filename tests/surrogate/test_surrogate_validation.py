"""Validation table: valid, invalid, a failed replicate, all replicates failed."""

from __future__ import annotations

import numpy as np
import pytest

from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS
from demcal.surrogate.validation import validation_table
from tests.surrogate.surrogate_helpers import TARGET, table_frame


def _candidates():
    import pandas as pd

    params = np.array(
        [[0.6, 0.5, 0.4, 0.2], [0.7, 0.3, 0.5, 0.3], [0.8, 0.6, 0.2, 0.1], [0.9, 0.4, 0.4, 0.4]]
    )
    frame = pd.DataFrame(params, columns=list(PARAMETERS))
    frame.insert(0, "candidate", range(4))
    frame["predicted_aor"] = 33.0
    frame["surrogate"] = "nn"
    return frame


def test_valid_invalid_and_failed_replicates():
    cand = _candidates()
    params = np.repeat(cand[list(PARAMETERS)].to_numpy(), 2, axis=0)
    #            cand 0 valid  | cand 1 invalid | cand 2: one ok  | cand 3: none ok
    aor = np.array([33.5, 32.9, 35.0, 34.5, 33.8, np.nan, np.nan, np.nan])
    table = table_frame(params, seeds=[7, 8] * 4, failed=(5, 6, 7), aor=aor)
    frame, summary = validation_table(cand, table, TARGET, 1.0)
    assert frame["valid"].tolist() == [True, False, True, False]
    assert frame["dem_aor_mean"][0] == pytest.approx(33.2)
    assert frame["aor_seed_8"][0] == pytest.approx(32.9)
    assert frame["dem_aor_mean"][2] == pytest.approx(33.8)  # the ok replicate only
    assert frame["n_failed"].tolist() == [0, 0, 1, 2]
    assert frame["status"][3] == "unstable;unstable" and np.isnan(frame["dem_aor_mean"][3])
    assert summary["n_valid"] == 2 and summary["hit_rate"] == 0.5
    assert summary["best_abs_error"] == pytest.approx(0.2)
    assert summary["dem_runs"] == 8 and summary["failed_runs"] == 3
    assert summary["method"] == "nn" and summary["rows"][3]["dem_aor_mean"] is None
    assert summary["wall_time_dem"] == pytest.approx(16.0)


def test_table_of_other_candidates_is_rejected():
    cand = _candidates()
    params = np.repeat(cand[list(PARAMETERS)].to_numpy(), 2, axis=0) + 0.01
    with pytest.raises(ConfigError, match="parameters"):
        validation_table(cand, table_frame(params), TARGET, 1.0)
    with pytest.raises(ConfigError, match="rows"):
        validation_table(cand, table_frame(params[:7]), TARGET, 1.0)
