"""studies.twin_rerun: a study file grows by a few twins at a time."""

import json

from studies.twin_rerun import merged_rows, store_protocol

SUMMARY = {"store": "dr_2026/results/limestone", "scale": 30, "tolerance": 1.0}


def _row(truth, holds):
    return {"truth": truth, "recommended_holds": holds}


def test_new_twins_join_the_earlier_rows_and_a_rerun_twin_replaces_its_row():
    earlier = {"summary": {**SUMMARY, "twins": 3}, "twins": [_row(0, True), _row(1, True),
                                                              _row(4, False)]}  # fmt: skip
    rows = merged_rows(earlier, SUMMARY, [_row(4, True), _row(2, False)])
    assert [(r["truth"], r["recommended_holds"]) for r in rows] == [
        (0, True), (1, True), (2, False), (4, True)
    ]  # fmt: skip


def test_rows_of_another_store_scale_or_tolerance_are_not_kept():
    for key, other in (("store", "dr_7/results/limestone"), ("scale", 40), ("tolerance", 0.5)):
        earlier = {"summary": {**SUMMARY, key: other}, "twins": [_row(0, True)]}
        assert merged_rows(earlier, SUMMARY, [_row(5, False)]) == [_row(5, False)]
    assert merged_rows(None, SUMMARY, [_row(5, False)]) == [_row(5, False)]


def test_the_twins_step_as_the_store_s_runs_did(tmp_path):
    store = tmp_path / "results" / "limestone"
    for iteration, dt in ((0, 0.05), (1, 0.1)):  # the first iteration's first run decides
        run = store / "gl_default" / "runs" / f"iter_{iteration}" / "run_0.json"
        run.parent.mkdir(parents=True)
        settings = {"dt_fraction": dt, "check_interval": int(50 / dt), "size_factor": 8}
        run.write_text(json.dumps({"heap_config": settings}))
    assert store_protocol(store) == {"dt_fraction": 0.05, "check_interval": 1000}
