"""`demcal compare`: the same columns for every method, every run charged once."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from demcal.tables import read_table
from tests.report.world import MATERIAL_FILE, run_report


def compare_args(world, out, references=True, extra_tables=()):
    vals = [world["gl_validation"], *world["validations"].values()]
    args = ["compare", "--material", str(MATERIAL_FILE)]
    args += ["--gl-summaries", str(world["gl"]["summary"])]
    args += ["--surrogate-metrics", *map(str, world["metrics"].values())]
    args += ["--validations", *map(str, vals)]
    args += ["--training-tables", str(world["train"]), *map(str, extra_tables)]
    if references:
        args += ["--references", *map(str, world["references"])]
    return [*args, "--out-dir", str(out)]


def load(path):
    return json.loads(path.read_text())


@pytest.fixture(scope="module")
def compared(world, tmp_path_factory):
    out = tmp_path_factory.mktemp("compare")
    assert run_report(compare_args(world, out)) == 0
    return out, pd.read_csv(out / "comparison.csv").set_index(["method", "study"])


def test_replicate_validated_counts_mean_the_same_for_every_method(world, compared):
    _, table = compared
    gl_val = load(world["gl_validation"])
    vals = {k: load(p) for k, p in world["validations"].items()}
    ref = load(world["references"][0])["validation"]
    expected = {
        ("grainlearning", "gl_default"): [gl_val],
        ("nn", "surrogate"): [vals["nn_round0"], vals["nn_round1"]],
        ("rf", "surrogate"): [vals["rf_round0"]],
        ("reference", "round 0"): [ref],
    }
    for key, sources in expected.items():
        row = table.loc[key]
        assert row["n_valid"] == sum(v["n_valid"] for v in sources)
        assert row["n_tried"] == sum(v["n_candidates"] for v in sources)
        assert row["hit_rate"] == pytest.approx(row["n_valid"] / row["n_tried"])
        assert row["best_abs_error"] == pytest.approx(min(v["best_abs_error"] for v in sources))
        assert row["runs_validation"] == sum(v["dem_runs"] for v in sources)
    # GL's best error is its replicate mean, not the best single-seed run of the summary
    summary = load(world["gl"]["summary"])
    assert table.loc[("grainlearning", "gl_default"), "best_abs_error"] != pytest.approx(
        summary["best_abs_error"]
    )
    assert (
        table.loc[("grainlearning", "gl_default"), "single_seed_hits"]
        == (summary["n_within_tolerance"])
    )
    assert table.loc[("reference", "round 0"), "replicates"] == 3
    assert table.loc[("nn", "surrogate"), "replicates"] == 2


def test_runs_are_charged_once(world, compared, tmp_path):
    _, table = compared
    n = {name: len(read_table(p)) for name, p in _tables(world).items()}
    gl_runs = sum(v for k, v in n.items() if k.startswith("iter_"))
    assert table.loc[("grainlearning", "gl_default"), "runs_calibration"] == gl_runs
    for method in ("nn", "rf"):
        assert table.loc[(method, "surrogate"), "runs_training"] == n["train"]
    # NN read the GL runs and RF's validation runs (reused); its own round-0 runs it paid for
    assert table.loc[("nn", "surrogate"), "runs_reused"] == gl_runs + n["rf_round0"]
    assert table.loc[("rf", "surrogate"), "runs_reused"] == gl_runs
    total = table.loc[("total", "each run once")]
    every_table = sum(n.values())
    assert total["dem_runs"] == every_table + 12
    assert total["runs_reference_scale"] == 12 and total["runs_calibration_scale"] == every_table
    failed = sum(int((read_table(p)["status"] != "ok").sum()) for p in _tables(world).values())
    assert total["failed_runs"] == failed + 1  # one reference seed timed out
    # a table listed twice, or a validation table among the training tables, changes nothing
    again = tmp_path / "again"
    extra = [world["train"], _tables(world)["rf_round0"]]
    assert run_report(compare_args(world, again, extra_tables=extra)) == 0
    pd.testing.assert_frame_equal(pd.read_csv(again / "comparison.csv"), table.reset_index())


def _tables(world) -> dict:
    tables = {p.stem: p for p in world["gl"]["tables"]}
    tables["gl_validation"] = world["gl_validation"].parent.parent / "tables" / "validation.csv"
    tables["train"] = world["train"]
    for name, path in world["validations"].items():
        tables[name] = path.parent.parent / "tables" / f"{name}.csv"
    return tables


def test_page_says_what_was_counted_and_both_scales(compared):
    out, _ = compared
    page = (out / "comparison.md").read_text()
    assert page.startswith("# Method comparison: limestone (measured AoR 33 deg)")
    assert "NN and RF share the 40 training runs" in page
    assert "mean of 2 seeds" in page and "mean of 3 seeds" in page
    assert "## Scales and correction" in page and "scale-law prior, +4.40 deg" in page
    assert "| 0 | 33 | scale-law prior, +4.40 deg | 37.40 | 212 / 12 | 2 / 4 |" in page
    assert "(mean of 2 seeds; 1 of 3 failed)" in page  # the combination with a timed-out seed
    assert (out / "comparison.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_without_reference_rounds_the_page_says_so(world, tmp_path):
    assert run_report(compare_args(world, tmp_path, references=False)) == 0
    table = pd.read_csv(tmp_path / "comparison.csv")
    assert "reference" not in set(table["method"])
    assert table.set_index("method").loc["total", "runs_reference_scale"] == 0
    assert "No reference-scale reruns were given" in (tmp_path / "comparison.md").read_text()


def test_new_summary_keys_are_used_when_present(world, tmp_path):
    summary = load(world["gl"]["summary"]) | {"n_single_seed_hits": 5, "n_distinct_hits": 3}
    path = tmp_path / "summary.json"
    path.write_text(json.dumps(summary))
    args = ["compare", "--gl-summaries", str(path), "--out-dir", str(tmp_path / "out")]
    assert run_report(args) == 0
    row = pd.read_csv(tmp_path / "out" / "comparison.csv").iloc[0]
    assert (row["single_seed_hits"], row["distinct_single_seed_hits"]) == (5, 3)
    assert "| 5 (3 distinct) |" in (tmp_path / "out" / "comparison.md").read_text()


def test_incomplete_reference_is_an_error_and_writes_nothing(world, tmp_path, capsys):
    data = load(world["references"][0])
    del data["combinations"][1]["reference_statuses"]
    bad = tmp_path / "round_0.json"
    bad.write_text(json.dumps(data))
    args = ["compare", "--references", str(bad), "--out-dir", str(tmp_path / "out")]
    assert run_report(args) == 2
    assert "reference_statuses" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_nothing_given_still_writes_a_page(tmp_path):
    assert run_report(["compare", "--out-dir", str(tmp_path)]) == 0
    table = pd.read_csv(tmp_path / "comparison.csv")
    assert list(table["method"]) == ["total"] and table.loc[0, "dem_runs"] == 0
