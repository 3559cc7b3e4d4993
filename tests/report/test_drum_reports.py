"""Heap + drum inputs in the reports (calibrated.yaml/.md, the comparison, the GL figure); a
heap-only input gives no drum text at all."""

from __future__ import annotations

import re
import struct

import numpy as np
import pandas as pd
import pytest
import yaml

from demcal.parameters import PARAMETERS
from demcal.report import gl_figures
from demcal.report.family import _drum_entry, ranking_error
from demcal.report.recommendation import recommend
from tests.report.drum_world import DRUM, GL_CANDIDATES, NN_CANDIDATES, T
from tests.report.test_calibrated import calibrated
from tests.report.test_comparison import compare_args
from tests.report.world import MATERIAL, MATERIAL_FILE, posterior_files, run_report


def _calibrated(dw, out, posterior=None):
    args = ["calibrated", "--material", str(MATERIAL_FILE)]
    if posterior:
        args += ["--posterior", str(posterior["posterior"])]
        args += ["--posterior-draws", str(posterior["draws"])]
    args += ["--gl-summaries", str(dw["gl"]["summary"])]
    args += ["--gl-states", *map(str, dw["gl"]["states"])]
    args += ["--validations", str(dw["gl_validation"]), str(dw["nn_validation"])]
    args += ["--out-yaml", str(out / "calibrated.yaml"), "--out-md", str(out / "calibrated.md")]
    args += ["--out-figure", str(out / "corner.png")]
    assert run_report(args) == 0
    return yaml.safe_load((out / "calibrated.yaml").read_text()), (out / "calibrated.md")


@pytest.fixture(scope="module")
def drum_posterior(drum_world, tmp_path_factory):
    """A heap + drum posterior of the drum world (no reference runs: the offset's prior)."""
    measurements = [("heap_aor", 33.0, 0.5), ("drum_aor", DRUM, 0.5)]
    return posterior_files(drum_world, tmp_path_factory.mktemp("drum_posterior"), measurements)


@pytest.fixture(scope="module")
def drum_doc(drum_world, drum_posterior, tmp_path_factory):
    return _calibrated(drum_world, tmp_path_factory.mktemp("drum_calibrated"), drum_posterior)


def _name(dw, member) -> str:
    """The hand-made candidate name (A..E, N0..N2) of a family member."""
    rows = [*dw["gl_validation_data"]["rows"], *dw["nn_validation_data"]["rows"]]
    row = next(
        r
        for r in rows
        if all(np.isclose(r[p], member["parameters"][p], rtol=1e-3) for p in PARAMETERS)
    )
    return row["name"]


def _cells(line: str) -> list[str]:
    """The cells of a Markdown table row (an escaped \\| stays inside its cell)."""
    return [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]


def _seeds(spec):
    heap, drum = spec
    ok = [a for a in drum if a is not None]
    return np.mean(heap), np.mean(ok), np.std(ok, ddof=1), len(ok)


def test_calibrated_yaml_gives_the_drum_per_combination(drum_world, drum_doc, drum_posterior):
    doc, _ = drum_doc
    assert doc["observables"] == ["heap_aor", "drum_aor"] and doc["drum_target"] == DRUM
    assert "Heap + drum" in doc["rule"] and "larger of" in doc["rule"]
    assert doc["filter_ensemble"]["studies"][0]["drum_target"] == DRUM
    # the posterior has both likelihood terms, and the verdicts are its own
    post = doc["posterior"]
    assert set(post["error_model"]["observables"]) == {"heap_aor", "drum_aor"}
    assert set(post["sensitivity"]) == {"heap_aor", "drum_aor"}
    assert post["error_model"]["observables"]["drum_aor"]["sigma_seed_scale"] == "calibration"
    assert post["error_model"]["offset"]["reference_combinations"] == 0
    full = drum_posterior["doc"]
    assert doc["identification"]["statement"] == full["statement"]
    for p, v in doc["identification"]["parameters"].items():
        assert v["verdict"] == full["verdicts"][p]["verdict"]
    # only combinations valid in both tests: D (drum off), E (drum timeout), N1, N2 are not
    names = [_name(drum_world, m) for m in doc["family"]]
    assert sorted(names) == ["A", "B", "C", "N0"]
    for m, name in zip(doc["family"], names, strict=True):
        spec = {**GL_CANDIDATES, **NN_CANDIDATES}[name]
        heap_mean, drum_mean, drum_std, n = _seeds(spec)
        cal = m["calibration_scale"]
        drum = cal["drum"]
        assert drum["target"] == DRUM and (drum["seeds"], drum["seeds_run"]) == (n, 2) == (2, 2)
        assert drum["aor_mean"] == pytest.approx(drum_mean, abs=0.005)
        assert drum["aor_std"] == pytest.approx(drum_std, abs=0.005)
        assert drum["abs_error"] == pytest.approx(abs(drum_mean - DRUM), abs=0.005)
        assert cal["abs_error"] == pytest.approx(abs(heap_mean - T), abs=0.005)
        assert cal["ranking_error"] == max(cal["abs_error"], drum["abs_error"])
        assert cal["valid"] is True and cal["seeds"] == 2
    # a drum seed that timed out (E, not in the family) is not behind the drum mean
    val = drum_world["gl_validation_data"]
    e = _drum_entry(val, next(r for r in val["rows"] if r["name"] == "E"))
    assert (e["seeds"], e["seeds_run"], e["statuses"], e["aor_mean"]) == (1, 2, "ok;timeout", DRUM)


def test_ranking_uses_the_larger_of_both_errors(drum_world, drum_doc):
    doc, _ = drum_doc
    names = [_name(drum_world, m) for m in doc["family"]]
    # larger error: N0 0.2, B 0.3, C 0.5, A 0.8; by the heap alone A (0.05) would come first
    assert names == ["N0", "B", "C", "A"]
    assert [m["id"] for m in doc["family"]] == ["F1", "F2", "F3", "F4"]
    heap_first = min(doc["family"], key=lambda m: m["calibration_scale"]["abs_error"])
    assert _name(drum_world, heap_first) == "A"
    # nothing rerun at the reference scale: nothing recommended, the closest by both errors
    assert doc["recommended"] is None
    assert [_name(drum_world, m) for m in doc["closest"]] == ["N0", "B", "C"]


def _member(i, heap, drum):
    ref = {"valid": True, "aor_mean": 33.0, "target": 33.0, "abs_error": heap, "aor_std": 0.1}
    if drum is not None:
        ref["drum"] = {"abs_error": drum}
    return {"id": f"F{i}", "reference_scale": ref}


def test_recommendation_takes_the_larger_error_when_a_drum_is_present():
    members = [_member(1, 0.1, 0.9), _member(2, 0.3, 0.2)]
    assert recommend(members)["id"] == "F2"
    assert ranking_error(members[0]["reference_scale"]) == 0.9
    # a drum without a mean ranks last; without a drum block the heap error alone decides
    unfinished = _member(3, 0.0, 0.0)
    unfinished["reference_scale"]["drum"]["abs_error"] = None
    assert ranking_error(unfinished["reference_scale"]) == float("inf")
    assert recommend([unfinished, *members])["id"] == "F2"
    assert recommend([_member(1, 0.1, None), _member(2, 0.3, None)])["id"] == "F1"


def test_calibrated_page_shows_the_drum_with_its_seeds(drum_world, drum_doc):
    doc, md = drum_doc
    page = md.read_text()
    assert "drum AoR target 38.5 deg" in page
    assert "| drum AoR (deg) | drum target | larger error (deg) |" in page
    assert "valid f = 8 (heap and drum)" in page
    assert "## Posterior at the reference scale" in page
    assert "over heap_aor, drum_aor" in page and "Error model: heap_aor 33 deg" in page
    assert "drum_aor 38.5 deg" in page
    a = next(m for m in doc["family"] if _name(drum_world, m) == "A")
    row = next(line for line in page.splitlines() if line.startswith(f"| {a['id']} |"))
    cells = _cells(row)
    i = 2 + len(PARAMETERS)
    assert cells[i + 2 : i + 5] == ["39.30 +/- 0.14 (mean of 2 seeds)", "38.5", "0.80"]
    # the closest table (nothing recommended) carries the drum too
    closest = page.split("Closest combinations:")[1].split("## Validated")[0]
    assert "(mean of 2 seeds)" in closest and "drum AoR (deg)" in closest


def test_comparison_gives_the_drum_next_to_the_heap(drum_world, tmp_path):
    dw = drum_world
    args = ["compare", "--material", str(MATERIAL_FILE)]
    args += ["--gl-summaries", str(dw["gl"]["summary"])]
    args += ["--validations", str(dw["gl_validation"]), str(dw["nn_validation"])]
    assert run_report([*args, "--out-dir", str(tmp_path)]) == 0
    frame = pd.read_csv(tmp_path / "comparison.csv")
    cols = list(frame.columns)
    for drum, heap in (
        ("drum_target", "target"),
        ("drum_failed_runs", "failed_runs"),
        ("best_drum_abs_error", "best_abs_error"),
    ):
        assert cols.index(drum) == cols.index(heap) + 1
    table = frame.set_index("method")
    gl, nn = table.loc["grainlearning"], table.loc["nn"]
    gl_val, nn_val = dw["gl_validation_data"], dw["nn_validation_data"]
    # GL iterations: heap timeouts in runs 5 (it. 0) and 3 (it. 1), drum timeouts in 7 and 3
    assert gl["failed_runs"] == 2 + gl_val["failed_runs"] == 2
    assert gl["drum_failed_runs"] == 2 + gl_val["drum_failed_runs"] == 3
    assert (nn["failed_runs"], nn["drum_failed_runs"]) == (1, 2)
    assert table.loc["total", "drum_failed_runs"] == 5
    assert gl["best_drum_abs_error"] == pytest.approx(0.1) == gl_val["best_drum_abs_error"]
    assert nn["best_drum_abs_error"] == pytest.approx(0.2) == nn_val["best_drum_abs_error"]
    assert gl["best_abs_error"] == pytest.approx(0.05)
    assert (gl["drum_target"], nn["drum_target"]) == (DRUM, DRUM)
    page = (tmp_path / "comparison.md").read_text()
    head = next(line for line in page.splitlines() if line.startswith("| method |"))
    names = _cells(head)
    assert names[names.index("failed") + 1] == "drum failed"
    best = names.index("best \\|mean - target\\| (deg)")
    assert names[best + 1] == "best drum \\|mean - drum target\\| (deg)"
    row = next(line for line in page.splitlines() if line.startswith("| nn |"))
    cells = _cells(row)
    assert (cells[names.index("failed")], cells[names.index("drum failed")]) == ("1", "2")
    assert cells[best : best + 2] == ["0.100", "0.200"]
    assert "drum target 38.50 deg, validation AoR = mean of 2 seeds" in page
    assert "failed = failed heap runs, drum failed = failed drum runs" in page
    assert (tmp_path / "comparison.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_gl_figure_has_a_drum_row(drum_world):
    tables = drum_world["gl"]["tables_data"]
    ranges = MATERIAL.attempts["default"]
    fig = gl_figures.parameters_vs_observables(tables, T, ranges, "t", DRUM)
    axes = np.array(fig.axes).reshape(2, len(PARAMETERS))
    for row, label, target, column, status in (
        (0, "heap AoR", T, "aor", "status"),
        (1, "drum AoR", DRUM, "drum_aor", "drum_status"),
    ):
        ok = sum(int((t[status] == "ok").sum()) for t in tables)
        for ax in axes[row]:
            assert ax.get_ylabel() == f"{label} (deg, 1 seed per point)"
            assert sum(len(c.get_offsets()) for c in ax.collections) == ok
            assert [ln.get_ydata()[0] for ln in ax.lines] == [target]
            values = np.concatenate([c.get_offsets()[:, 1] for c in ax.collections])
            expected = np.concatenate([t.loc[t[status] == "ok", column] for t in tables])
            np.testing.assert_allclose(np.sort(values), np.sort(expected))
    gl_figures.plt.close(fig)


def _png_size(path):
    return struct.unpack(">II", path.read_bytes()[16:24])


def test_gl_plot_passes_the_state_drum_target(drum_world, world, tmp_path, monkeypatch):
    seen = []
    real = gl_figures.parameters_vs_observables

    def spy(tables, target, ranges, title="", drum_target=None):
        seen.append(drum_target)
        return real(tables, target, ranges, title, drum_target)

    monkeypatch.setattr(gl_figures, "parameters_vs_observables", spy)
    for name, study in (("drum", drum_world["gl"]), ("heap", world["gl"])):
        args = ["gl-plot", "--material", str(MATERIAL_FILE), "--attempt", "default"]
        args += ["--states", *map(str, study["states"]), "--tables", *map(str, study["tables"])]
        assert run_report([*args, "--out-dir", str(tmp_path / name)]) == 0
    assert seen == [DRUM]  # the heap-only study never reaches the drum figure
    assert _png_size(tmp_path / "drum" / "parameters_vs_aor.png") == (1920, 840)
    assert _png_size(tmp_path / "heap" / "parameters_vs_aor.png") == (1080, 840)


def test_heap_only_inputs_give_no_drum_text(world, tmp_path):
    doc = calibrated(world, tmp_path / "cal")
    assert "observables" not in doc and "drum_target" not in doc
    for m in doc["family"]:
        assert set(m["calibration_scale"]) == {
            "scale", "target", "aor_mean", "aor_std", "seeds", "seeds_run", "statuses", "valid"
        }  # fmt: skip
    assert run_report(compare_args(world, tmp_path / "cmp")) == 0
    for path in (
        tmp_path / "cal" / "calibrated.yaml",
        tmp_path / "cal" / "calibrated.md",
        tmp_path / "cmp" / "comparison.csv",
        tmp_path / "cmp" / "comparison.md",
    ):
        assert "drum" not in path.read_text().lower(), path.name


def test_reference_reruns_of_both_tests_decide_validity_and_rank():
    """A heap + drum reference round (the fields `scale.transfer.round_verdict` writes): a
    combination holds only when its drum reruns meet the drum target too, and it is ranked by
    the larger error."""
    from demcal.report.family import reference_entry

    ref = {
        "reference_scale": 15,
        "round": 0,
        "measured_aor": 33.0,
        "tolerance": 1.0,
        "replicates": 3,
        "drum_target": 38.5,
    }

    def combo(heap, drum, drum_statuses="ok;ok;ok"):
        return {
            "reference_statuses": "ok;ok;ok",
            "reference_aor_mean": heap,
            "reference_aor_std": 0.2,
            "reference_replicates": 3,
            "drum_aor_mean": drum,
            "drum_aor_std": 0.3,
            "drum_statuses": drum_statuses,
        }

    both = reference_entry(ref, combo(33.2, 38.9))
    assert both["valid"] and both["ranking_error"] == 0.4
    assert both["drum"] == {
        "target": 38.5,
        "aor_mean": 38.9,
        "aor_std": 0.3,
        "seeds": 3,
        "seeds_run": 3,
        "statuses": "ok;ok;ok",
        "abs_error": 0.4,
    }
    assert not reference_entry(ref, combo(33.2, 40.0))["valid"]  # the drum misses by 1.5
    failed = reference_entry(ref, combo(33.2, 38.6, "ok;timeout;ok"))
    assert not failed["valid"] and failed["drum"]["seeds"] == 2
    heap_only = reference_entry(
        {k: v for k, v in ref.items() if k != "drum_target"}, combo(33.2, 40.0)
    )
    assert heap_only["valid"] and "drum" not in heap_only


def test_candidates_figure_shows_every_seed_and_the_drum(drum_world, world):
    """Every ok seed of every candidate is a point (a failed seed is none), in the heap panel
    and, with a drum, in the drum panel below it."""
    from demcal.report.surrogate_figures import (
        OBSERVABLE_FIELDS,
        candidate_points,
        candidates_figure,
    )

    val = drum_world["nn_validation_data"]
    heap = candidate_points([val], OBSERVABLE_FIELDS[0])
    drum = candidate_points([val], OBSERVABLE_FIELDS[1])
    heap_seeds = sum(v is not None for spec in NN_CANDIDATES.values() for v in spec[0])
    drum_seeds = sum(v is not None for spec in NN_CANDIDATES.values() for v in spec[1])
    assert len(heap["DEM replicate (1 seed)"]) == heap_seeds == 5
    assert len(drum["DEM replicate (1 seed)"]) == drum_seeds == 4
    assert len(drum["DEM mean, valid"]) + len(drum["DEM mean, invalid"]) == 2  # N2 has none
    heap_only = next(iter(world["validation_data"].values()))
    assert len(candidate_points([heap_only])["DEM replicate (1 seed)"]) > 0
    two_rows = struct.unpack(">II", candidates_figure([val])[16:24])
    one_row = struct.unpack(">II", candidates_figure([heap_only])[16:24])
    assert two_rows[1] > one_row[1]  # the drum row makes the figure taller


def test_family_table_shows_the_drum_of_reference_reruns_alone():
    """Combinations rerun at the reference scale without a drum-validated calibration entry (a
    round that had to fill up with single runs) still show their drum reruns."""
    from demcal.report.calibrated_page import _family_table
    from demcal.report.family import reference_entry

    ref = {"reference_scale": 15, "round": 0, "measured_aor": 33.0, "tolerance": 1.0}
    ref |= {"replicates": 3, "drum_target": 38.5}
    combo = {
        "reference_statuses": "ok;ok;ok",
        "reference_aor_mean": 33.4,
        "reference_aor_std": 0.2,
        "reference_replicates": 3,
        "drum_aor_mean": 36.4,
        "drum_aor_std": 0.37,
        "drum_statuses": "ok;ok;ok",
    }
    member = {
        "id": "F1",
        "source": "rf_round1/candidate_0",
        "parameters": dict.fromkeys(PARAMETERS, 0.5),
        "calibration_scale": {
            "aor_mean": 37.9,
            "aor_std": 0.3,
            "seeds": 2,
            "target": 36.6,
            "valid": False,
        },
        "reference_scale": reference_entry(ref, combo),
    }
    header, _, row = _family_table([member], {"calibration": 8, "reference": 15})
    assert "drum AoR, reference reruns (deg)" in header
    assert "36.40 +/- 0.37 (mean of 3 seeds)" in row and row.endswith("| no | - |")


def test_failures_and_single_seed_hits_are_counted_per_test(drum_world, tmp_path):
    """The GL summary counts failed samples per test (iteration 0: a heap and a drum timeout,
    iteration 1: one run that failed both), and a two-test table's single-seed hit needs both
    targets: the heap-only count would take the run that misses the drum."""
    from demcal.report.comparison import table_stats
    from demcal.tables import write_table
    from tests.report.drum_world import drum_table

    summary = drum_world["gl"]["summary_data"]
    assert summary["failed_by_test"] == {"heap_aor": 2, "drum_aor": 2}
    assert summary["failed_runs"] == 3  # samples with any failed test
    theta = np.full((4, 4), 0.5)
    heap = [T + 0.2, T + 0.3, T - 0.5, T + 3.0]
    drum = [DRUM + 0.1, DRUM + 2.0, None, DRUM]  # a drum miss, a drum timeout
    write_table(tmp_path / "t.csv", drum_table(theta, range(4), heap, drum))
    both = table_stats([tmp_path / "t.csv"], T, 1.0, DRUM)
    heap_only = table_stats([tmp_path / "t.csv"], T, 1.0)
    assert (both["hits"], heap_only["hits"]) == (1, 3)
    assert (both["failed"], both["drum_failed"]) == (0, 1)
