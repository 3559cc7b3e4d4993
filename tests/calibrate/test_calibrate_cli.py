"""The sample / aggregate / gl-update / gl-summary / gl-plot subcommands end to end (toy model)."""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd
import pytest

from demcal.calibrate.sampling import read_sample_file
from demcal.cli import main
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

    out_dir = tmp_path / "figures"
    assert cli("gl-plot", *study_args(material_file, states, tables), "--out-dir", out_dir) == 0
    for name in ("parameters_vs_aor.png", "sigma_ess.png", "posterior.png"):
        data = (out_dir / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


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
