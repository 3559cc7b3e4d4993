"""The sample / aggregate / gl-update / gl-summary / gl-candidates subcommands end to end (toy
model)."""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd
import pytest

from demcal.cli import main
from demcal.tables.samples import read_sample_file
from tests.calibrate.calibrate_toy import TARGET, run_toy

N = 8


def cli(command: str, *paths_and_flags: object) -> int:
    """Run `demcal` with a command string (no spaces in tmp paths) plus extra arguments."""
    return main(command.split() + [str(a) for a in paths_and_flags])


def sample(material, out, *extra):
    args = f"sample --material {material} --method halton --n {N} --seed 1 --packing-seed 100"
    return cli(f"{args} --out {out}", *extra)


def aggregate(samples, results, out):
    return cli(f"aggregate --samples {samples} --out {out} --results", *results)


def update(material, tmp, k, tables, *extra):
    previous = f"--previous-state {tmp / f'state_{k - 1}.json'}" if k > 0 else ""
    return cli(
        f"gl-update --material {material} --attempt default --iteration {k} --n-next {N}"
        f" --seed {10 + k} --packing-seed 200 --out-state {tmp / f'state_{k}.json'}"
        f" --out-samples {tmp / f'samples_{k + 1}.csv'} {previous} --tables",
        *tables,
        *extra,
    )


def study_args(material, states, tables):
    return ["--material", material, "--attempt", "default", "--states", *states,
            "--tables", *tables]  # fmt: skip


def run_study(material, tmp, iterations=3):
    assert sample(material, tmp / "samples_0.csv", "--attempt", "default") == 0
    tables = []
    for k in range(iterations):
        samples = tmp / f"samples_{k}.csv"
        results = run_toy(samples, tmp / f"runs_{k}", fail_runs=(5,) if k == 0 else ())
        tables.append(tmp / f"table_{k}.csv")
        assert aggregate(samples, results, tables[-1]) == 0
        assert update(material, tmp, k, tables) == 0
    return [tmp / f"state_{k}.json" for k in range(iterations)], tables


def test_study_end_to_end(material_file, tmp_path):
    states, tables = run_study(material_file, tmp_path)
    first = read_sample_file(tmp_path / "samples_0.csv")
    assert first.iloc[0, 1:5].tolist() == [0.5, 0.0, 0.0, 0.0]
    assert first["seed"].tolist() == list(range(100, 100 + N))

    s0, s1 = (json.loads(p.read_text()) for p in states[:2])
    assert s0["counts"] == {"runs": N, "failed": 1} and s0["weights"][5] == 0.0
    assert s0["failed"] == [{"run": 5, "status": "unstable", "reason": "overlap > 0.5 d"}]
    assert s1["sigma_bracket"]["upper"] == s0["sigma"] and s1["sigma"] <= s0["sigma"]
    assert s0["proposal"]["mode"] == "uniform" and s0["next_samples"]["n"] == N
    assert set(s1["mixture"]) >= {"weights", "scaled", "physical"}
    assert set(s1) >= {"ess", "posterior", "most_probable", "best", "converged"}
    assert sum(s1["weights"]) == pytest.approx(1.0)

    frames = [pd.read_csv(t) for t in tables]
    out_json, out_md = tmp_path / "summary.json", tmp_path / "summary.md"
    outputs = ["--tolerance", "1.0", "--out-json", out_json, "--out-md", out_md]
    assert cli("gl-summary", *study_args(material_file, states, tables), *outputs) == 0
    summary = json.loads(out_json.read_text())
    errors = np.concatenate([np.abs(f["aor"].dropna().to_numpy() - TARGET) for f in frames])
    assert summary["method"] == "grainlearning" and summary["study"] == "gl_default"
    assert summary["dem_runs"] == 3 * N and summary["failed_runs"] == 1
    assert summary["n_within_tolerance"] == int(np.sum(errors <= 1.0))
    assert summary["best_abs_error"] == pytest.approx(errors.min())
    assert abs(summary["best"]["aor"] - TARGET) == pytest.approx(errors.min())
    listed = [h["abs_error"] for h in summary["within_tolerance"]]
    assert listed == sorted(listed) and all(e <= 1.0 for e in listed)
    assert summary["wall_time_dem"] == pytest.approx(sum(f["wall_time"].sum() for f in frames))
    assert summary["failed_by_reason"] == {"unstable: overlap > 0.5 d": 1}
    markdown = out_md.read_text()
    assert markdown.startswith("# GrainLearning calibration: toy / default")
    assert f"within 1 deg of the target ({summary['n_within_tolerance']};" in markdown


def test_gl_update_is_deterministic_and_writes_weighted_table(material_file, tmp_path):
    run_study(material_file, tmp_path, iterations=1)
    first = (tmp_path / "samples_1.csv").read_text()
    state = json.loads((tmp_path / "state_0.json").read_text())
    weighted = tmp_path / "weighted.csv"
    assert (
        update(material_file, tmp_path, 0, [tmp_path / "table_0.csv"], "--out-table", weighted) == 0
    )
    assert (tmp_path / "samples_1.csv").read_text() == first
    assert json.loads((tmp_path / "state_0.json").read_text()) == state
    assert pd.read_csv(weighted)["weight"].tolist() == pytest.approx(state["weights"])


def test_summary_rejects_tables_out_of_order(material_file, tmp_path, capsys):
    states, tables = run_study(material_file, tmp_path, iterations=2)
    (tmp_path / "table_1.csv").write_text("".join(tables[1].read_text().splitlines(True)[:-1]))
    out = ["--out-json", tmp_path / "s.json", "--out-md", tmp_path / "s.md"]
    assert cli("gl-summary", *study_args(material_file, states, tables), *out) == 2
    assert "table_1.csv" in capsys.readouterr().err and not (tmp_path / "s.json").exists()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--attempt", "nope"], "calibration_attempts.*'nope'.*default, narrowed"),
        (["--attempt", "default", "--method", "gauss"], "--method.*'gauss'"),
        (["--attempt", "default", "--n", "0"], "--n.*0.*>= 1"),
    ],
)
def test_sample_rejects_bad_input_and_writes_nothing(
    material_file, tmp_path, capsys, extra, message
):
    out = tmp_path / "s.csv"
    assert sample(material_file, out, *extra) == 2
    assert not out.exists()
    assert re.search(message, capsys.readouterr().err)


def test_gl_update_rejects_bad_input_and_writes_nothing(material_file, tmp_path, capsys):
    run_study(material_file, tmp_path, iterations=1)
    (tmp_path / "state_0.json").unlink()
    (tmp_path / "samples_1.csv").unlink()
    table = tmp_path / "table_0.csv"
    assert update(material_file, tmp_path, 0, [table], "--ess-target", "1.5") == 2
    assert "--ess-target" in capsys.readouterr().err
    assert update(material_file, tmp_path, 0, [table], "--ess-target", "0.1") == 2
    assert f"> 1/N = 0.125 for the N = {N} runs" in capsys.readouterr().err
    assert update(material_file, tmp_path, 0, [table, table]) == 2
    assert "iterations 0..0" in capsys.readouterr().err
    assert update(material_file, tmp_path, 1, [table, table]) == 2  # state_0 does not exist
    assert "state_0.json" in capsys.readouterr().err
    assert update(material_file, tmp_path, 0, [table], "--attempt", "narrowed") == 2
    assert "inside the attempt ranges" in capsys.readouterr().err
    assert not (tmp_path / "state_0.json").exists() and not (tmp_path / "samples_1.csv").exists()


def test_all_failed_iteration_stops_with_clear_error(material_file, tmp_path, capsys):
    samples, table = tmp_path / "samples_0.csv", tmp_path / "table_0.csv"
    assert sample(material_file, samples, "--attempt", "default") == 0
    results = run_toy(samples, tmp_path / "runs", fail_runs=tuple(range(N)))
    assert aggregate(samples, results, table) == 0
    assert update(material_file, tmp_path, 0, [table]) == 2
    assert f"all {N} runs of this iteration failed" in capsys.readouterr().err
    assert not (tmp_path / "state_0.json").exists() and not (tmp_path / "samples_1.csv").exists()


def test_aggregate_names_truncated_file(material_file, tmp_path, capsys):
    samples, out = tmp_path / "s.csv", tmp_path / "t.csv"
    assert sample(material_file, samples, "--surrogate-ranges") == 0
    results = run_toy(samples, tmp_path / "runs")
    results[2].write_text(results[2].read_text()[:40])
    assert aggregate(samples, results, out) == 2
    assert str(results[2]) in capsys.readouterr().err and not out.exists()


def test_gl_update_target_and_scale_correction(material_file, tmp_path):
    run_study(material_file, tmp_path, iterations=1)
    table = tmp_path / "table_0.csv"
    shifted = []
    for name, extra in (("target", ["--target", "35"]), ("corr", ["--scale-correction", "2"])):
        out = tmp_path / name
        out.mkdir()
        assert update(material_file, out, 0, [table], *extra) == 0
        shifted.append(json.loads((out / "state_0.json").read_text()))
        shifted[-1]["next_samples"].pop("path")
    assert shifted[0] == shifted[1]
    state = shifted[0]
    assert state["target"] == {"aor": 35.0, "measured_aor": 33.0, "scale_correction": 2.0}
    assert state["sigma_floor"] == pytest.approx((0.8 / 35.0) ** 2)
    plain = json.loads((tmp_path / "state_0.json").read_text())
    assert plain["target"] == {"aor": 33.0, "measured_aor": 33.0, "scale_correction": 0.0}
    assert state["weights"] != plain["weights"]  # the misfit is measured from 35 deg


def test_target_options_are_checked(material_file, tmp_path, capsys):
    run_study(material_file, tmp_path, iterations=1)
    table = tmp_path / "table_0.csv"
    (tmp_path / "state_0.json").unlink()
    assert update(material_file, tmp_path, 0, [table], "--target", "95") == 2
    assert "key '--target' has value 95.0" in capsys.readouterr().err
    assert update(material_file, tmp_path, 0, [table], "--scale-correction", "-40") == 2
    assert "key '--scale-correction' has value -40.0" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # argparse: not both
        update(material_file, tmp_path, 0, [table], "--target", "35", "--scale-correction", "2")
    assert not (tmp_path / "state_0.json").exists()


def test_gl_summary_records_target_and_distinct_hits(material_file, tmp_path):
    states, tables = run_study(material_file, tmp_path)
    out_json, out_md = tmp_path / "summary.json", tmp_path / "summary.md"
    outputs = ["--target", "34", "--out-json", out_json, "--out-md", out_md]
    assert cli("gl-summary", *study_args(material_file, states, tables), *outputs) == 0
    summary = json.loads(out_json.read_text())
    assert (summary["target"], summary["measured_aor"], summary["scale_correction"]) == (
        34.0,
        33.0,
        1.0,
    )
    assert summary["tolerance"] == 1.0  # the schema default
    assert summary["distinct_rule"]["min_distance"] == 0.05
    assert summary["runs_by_purpose"] == {"calibration": 3 * N}
    assert 1 <= summary["n_distinct_hits"] <= summary["n_single_seed_hits"]
    assert summary["n_single_seed_hits"] == len(summary["within_tolerance"])
    assert all(abs(h["aor"] - 34.0) <= 1.0 for h in summary["within_tolerance"])
    assert "measured 33 deg, scale correction +1 deg" in out_md.read_text()


def candidates_args(material, tables, tmp, *extra):
    return [
        "gl-candidates", "--material", material, "--attempt", "default", "--tables", *tables,
        "--packing-seed", "9000", "--out-candidates", tmp / "c.csv",
        "--out-samples", tmp / "s.csv", "--out-json", tmp / "c.json", *extra,
    ]  # fmt: skip


def test_gl_candidates_end_to_end(material_file, tmp_path):
    _, tables = run_study(material_file, tmp_path)
    assert main([str(a) for a in candidates_args(material_file, tables, tmp_path, "--k", 3)]) == 0
    candidates = pd.read_csv(tmp_path / "c.csv")
    assert list(candidates.columns) == [
        "candidate", "restitution", "sliding_friction", "rolling_friction", "bond_number",
        "predicted_aor", "tolerance_used", "source", "method",
    ]  # fmt: skip
    assert len(candidates) == 3 and (candidates["method"] == "grainlearning").all()
    frames = {f"gl_default/iter_{k}/run_{r}": row for k, t in enumerate(tables)
              for r, row in pd.read_csv(t).iterrows()}  # fmt: skip
    for _, c in candidates.iterrows():
        row = frames[c["source"]]
        assert row["status"] == "ok" and c["predicted_aor"] == row["aor"]
        assert c["restitution"] == row["restitution"]
    samples = read_sample_file(tmp_path / "s.csv")  # a valid sample file for the heap runs
    assert len(samples) == 3 * 2 and samples["seed"].tolist() == [9000, 9001] * 3
    info = json.loads((tmp_path / "c.json").read_text())
    assert info["k"] == 3 and info["replicates"] == 2 and info["method"] == "grainlearning"
    assert info["study"] == "gl_default" and info["measured_aor"] == 33.0
    assert {"tolerance_used", "widenings", "pool_size", "distinct"} <= set(info)
    first = (tmp_path / "c.csv").read_text()
    assert main([str(a) for a in candidates_args(material_file, tables, tmp_path, "--k", 3)]) == 0
    assert (tmp_path / "c.csv").read_text() == first


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--k", "0"], "key '--k' has value 0; allowed: an integer >= 1"),
        (["--replicates", "0"], "key '--replicates' has value 0"),
        (["--min-distance", "-1"], "key '--min-distance' has value -1.0"),
        (["--tolerance", "0"], "key '--tolerance' has value 0.0"),
        (["--attempt", "narrowed"], "inside the attempt ranges"),
    ],
)
def test_gl_candidates_rejects_bad_input(material_file, tmp_path, capsys, extra, message):
    _, tables = run_study(material_file, tmp_path, iterations=1)
    assert main([str(a) for a in candidates_args(material_file, tables, tmp_path, *extra)]) == 2
    assert message in capsys.readouterr().err
    assert not any((tmp_path / f).exists() for f in ("c.csv", "s.csv", "c.json"))


def test_cli_defaults_are_the_schema_defaults(material_file):
    from demcal import schemas
    from demcal.cli import build_parser

    gl, sur = schemas.defaults("grainlearning"), schemas.defaults("surrogate")
    parser = build_parser(("calibrate",))
    update_args = parser.parse_args(
        "gl-update --material m --attempt a --iteration 0 --tables t --n-next 4 --seed 1"
        " --packing-seed 2 --out-state s --out-samples x".split()
    )
    for key in ("ess_target", "sigma_max", "sigma_min", "sigma_tol", "max_components",
                "proposal_correction", "aor_noise", "drum_noise"):  # fmt: skip
        assert getattr(update_args, key) == gl[key], key
    cand = parser.parse_args(
        "gl-candidates --material m --attempt a --tables t --packing-seed 1"
        " --out-candidates c --out-samples s --out-json j".split()
    )
    assert (cand.k, cand.replicates, cand.tolerance, cand.min_distance) == (
        gl["validation_candidates"],
        gl["validation_replicates"],
        gl["tolerance"],
        sur["min_distance"],
    )
    summary = parser.parse_args(
        "gl-summary --material m --attempt a --states s --tables t --out-json j --out-md m".split()
    )
    assert (summary.tolerance, summary.min_distance) == (gl["tolerance"], sur["min_distance"])
