"""GL validation candidates and distinct hits: the distinctness rule of every method."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from demcal.calibrate.candidates import distinct_rows, select_candidates, study_runs
from demcal.calibrate.summary import summarize
from demcal.errors import ConfigError, DemcalError
from demcal.parameters import PARAMETERS, ParameterRanges
from demcal.validation import validation_samples

TARGET = 33.0
SURROGATE_BOX = ParameterRanges((0.5, 1e-5, 1e-5, 1e-5), (1.0, 1.0, 1.0, 1.0))


def table(rows: list[tuple], seed0: int) -> pd.DataFrame:
    """An AoR table from (e, mu_s, mu_r, Bo, aor or None) rows; None = a timed-out run."""
    frame = pd.DataFrame([r[:4] for r in rows], columns=list(PARAMETERS))
    frame.insert(0, "run", np.arange(len(rows)))
    frame["seed"] = seed0 + frame["run"]
    frame["status"] = ["ok" if r[4] is not None else "timeout" for r in rows]
    frame["reason"] = ["" if r[4] is not None else "wall time" for r in rows]
    frame["aor"] = [np.nan if r[4] is None else r[4] for r in rows]
    frame["wall_time"] = 2.0
    return frame


# iteration 0: a spread design; iteration 1: three near-copies of the best combination, one
# far hit, and a timed-out run that sits at the best combination
TABLES = [
    table(
        [
            (0.5, 0.0, 0.0, 0.0, 20.0),
            (0.75, 0.5, 0.5, 0.5, 32.6),
            (0.625, 0.25, 0.75, 0.25, 35.1),
            (0.875, 0.75, 0.25, 0.75, 31.0),
        ],
        seed0=100,
    ),
    table(
        [
            (0.9, 0.1, 0.88, 0.6, 33.05),
            (0.9, 0.11, 0.88, 0.6, 33.1),
            (0.905, 0.1, 0.875, 0.6, 32.9),
            (0.6, 0.9, 0.3, 0.2, 33.4),
            (0.9, 0.1, 0.88, 0.61, None),
        ],
        seed0=200,
    ),
]


def runs():
    return study_runs(TABLES, "gl_default")


def test_candidates_are_the_best_distinct_ok_runs():
    sel = select_candidates(runs(), TARGET, SURROGATE_BOX, 3, 1.0, 0.05, 2, packing_seed=7)
    c = sel.candidates
    assert list(c.columns) == [
        "candidate",
        *PARAMETERS,
        "predicted_aor",
        "tolerance_used",
        "source",
        "method",
    ]
    # best first (33.05), then the far hit (33.4) and the 32.6 run; the near-copies of the best
    # (0.01 apart in the unit box) and the timed-out run are never chosen
    assert c["source"].tolist() == ["gl_default/iter_1/run_0", "gl_default/iter_1/run_3",
                                    "gl_default/iter_0/run_1"]  # fmt: skip
    assert c["predicted_aor"].tolist() == [33.05, 33.4, 32.6]
    assert (c["method"] == "grainlearning").all() and c["candidate"].tolist() == [0, 1, 2]
    assert sel.info["distinct"] and sel.info["widenings"] == 0
    assert sel.info["pool_size"] == 5  # the five ok runs within 1 deg
    assert sel.info["tolerance_used"] == 1.0 and sel.info["ok_runs"] == 8
    assert sel.info["dem_runs"] == 9
    # replicates with new seeds 7, 8 (not 200, 203, 101: the seeds that selected them)
    pd.testing.assert_frame_equal(sel.samples, validation_samples(c, 2, 7))
    assert sel.samples["seed"].tolist() == [7, 8] * 3 and sel.info["seeds"] == [7, 8]
    assert [x["seed"] for x in sel.info["candidates"]] == [200, 203, 101]


def test_widening_and_filling_keep_k_candidates():
    sel = select_candidates(runs(), TARGET, SURROGATE_BOX, 5, 0.2, 0.05, 1, packing_seed=0)
    # 0.2 deg holds the 3 near-copies (1 distinct), 0.4 to 1.6 deg 3 distinct; 3.2 deg adds
    # the 31.0 and 35.1 runs: 5 distinct in a pool of 7 (all but the 20 deg corner)
    assert sel.info["widenings"] == 4 and sel.info["tolerance_used"] == pytest.approx(3.2)
    assert sel.info["pool_size"] == 7
    assert len(sel.candidates) == 5 and sel.info["distinct"]
    assert "gl_default/iter_0/run_0" not in sel.candidates["source"].tolist()
    # more candidates (7) than distinct combinations (6): widened to the largest error, then
    # filled up in farthest-point order, so the fan-out keeps K x R rows
    fill = select_candidates(runs(), TARGET, SURROGATE_BOX, 7, 1.0, 0.05, 2, packing_seed=0)
    assert len(fill.candidates) == 7 and not fill.info["distinct"]
    assert len(fill.samples) == 14


def test_distance_in_the_surrogate_box_not_the_attempt_box():
    # two hits 0.04 apart in mu_s: duplicates in the surrogate box [0, 1] (0.04 < 0.05) ...
    frame = table([(0.7, 0.20, 0.3, 0.3, 33.0), (0.7, 0.24, 0.3, 0.3, 33.2)], seed0=0)
    both = study_runs([frame], "gl_narrowed")
    error = np.abs(both["aor"] - TARGET)
    assert distinct_rows(both, error, SURROGATE_BOX, 1.0, 0.05).tolist() == [0]
    # ... but not in a narrowed attempt box [0, 0.5] (0.08 apart)
    narrowed = ParameterRanges((0.5, 0.0, 0.0, 0.0), (1.0, 0.5, 0.5, 0.5))
    assert distinct_rows(both, error, narrowed, 1.0, 0.05).tolist() == [0, 1]


def test_reusing_a_selecting_seed_is_refused():
    with pytest.raises(ConfigError, match="seed 203 selected a candidate"):
        select_candidates(runs(), TARGET, SURROGATE_BOX, 3, 1.0, 0.05, 2, packing_seed=202)


def test_too_few_ok_runs_is_a_clear_error():
    with pytest.raises(DemcalError, match="8 ok runs .* cannot pick 9 validation candidates"):
        select_candidates(runs(), TARGET, SURROGATE_BOX, 9, 1.0, 0.05, 1, packing_seed=0)


def fake_state(k: int, n: int) -> dict:
    return {
        "iteration": k,
        "ranges": SURROGATE_BOX.as_dict(),
        "target": {"aor": TARGET},
        "sigma": 1e-3,
        "ess": 0.3,
        "sigma_bracket": {"flag": "inside"},
        "counts": {"runs": n, "failed": 0},
        "converged": False,
        "posterior": {"mean": {}, "cov": {}},
    }


def test_summary_counts_single_seed_and_distinct_hits():
    states = [fake_state(0, 4), fake_state(1, 5)]
    summary = summarize(
        states,
        TABLES,
        TARGET + 0.5,
        1.0,
        "toy",
        "default",
        measured_aor=TARGET,
        distinct_box=SURROGATE_BOX,
        min_distance=0.05,
    )
    # |AoR - 33.5| <= 1: 33.4, 33.1, 33.05, 32.9, 32.6 -> 5 single-seed hits, 3 distinct:
    # the best (33.4), the farthest of the three near-copies from it (iter 1 run 2, unit
    # distance 1.226 against 1.223 and 1.217), then the 32.6 run; listed by error
    assert summary["n_single_seed_hits"] == summary["n_within_tolerance"] == 5
    assert summary["n_distinct_hits"] == 3
    assert [h["source"] for h in summary["distinct_hits"]] == [
        "gl_default/iter_1/run_3",
        "gl_default/iter_1/run_2",
        "gl_default/iter_0/run_1",
    ]
    assert summary["target"] == summary["target_aor"] == TARGET + 0.5
    assert summary["measured_aor"] == TARGET and summary["scale_correction"] == 0.5
    assert summary["runs_by_purpose"] == {"calibration": 9} and summary["dem_runs"] == 9
    assert summary["distinct_rule"] == {"min_distance": 0.05, "box": SURROGATE_BOX.as_dict()}
    assert summary["best"]["source"] == "gl_default/iter_1/run_3"
    # min_distance 0: every hit is distinct
    loose = summarize(states, TABLES, TARGET + 0.5, 1.0, "toy", "default", min_distance=0.0)
    assert loose["n_distinct_hits"] == 5 and loose["measured_aor"] == TARGET + 0.5
