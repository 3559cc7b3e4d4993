"""Rule-level tests: the real workflow on a tiny config, in a temporary working directory."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from demcal.cli import main
from tests.workflow.helpers import (
    REPO,
    prepare_workdir,
    run_snakemake,
    snakemake_cmd,
    subprocess_env,
)

MATERIAL = "limestone"
GL_DIR = Path("results") / MATERIAL / "gl_default"
SUR_DIR = Path("results") / MATERIAL / "surrogate"
REF_DIR = Path("results") / MATERIAL / "reference"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _assert_ok(proc: subprocess.CompletedProcess) -> None:
    assert proc.returncode == 0, f"snakemake failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-8000:]}"


@pytest.fixture
def tiny_run(tiny_reference: Path) -> Path:
    return tiny_reference


def _tables(workdir: Path) -> dict[str, pd.DataFrame]:
    return {
        str(p.relative_to(workdir)): pd.read_csv(p)
        for p in sorted((workdir / "results").glob("**/tables/*.csv"))
    }


def test_every_declared_output_exists_and_is_well_formed(tiny_run: Path) -> None:
    w = tiny_run
    # GrainLearning: 2 iterations of 5 samples, each with its table, state and figures.
    for k in range(2):
        table = pd.read_csv(w / GL_DIR / "tables" / f"iter_{k}.csv")
        assert len(table) == 5
        assert set(table["status"]) <= {"ok", "timeout", "unstable", "error"}
        ok = table[table["status"] == "ok"]
        assert ok["aor"].between(0, 90).all()
        state = json.loads((w / GL_DIR / "state" / f"iter_{k}.json").read_text())
        assert abs(sum(state["weights"]) - 1) < 1e-9
        assert state["sigma"] > 0
    summary = json.loads((w / GL_DIR / "summary.json").read_text())
    assert summary["dem_runs"] == 10
    assert (w / GL_DIR / "summary.md").read_text().strip()
    for name in ("parameters_vs_aor", "sigma_ess", "posterior"):
        assert (w / GL_DIR / "figures" / f"{name}.png").read_bytes()[:8] == PNG_MAGIC
    # GrainLearning's best distinct combinations, rerun with 2 new seeds each.
    validation = json.loads((w / GL_DIR / "validation" / "validation.json").read_text())
    assert validation["method"] == "grainlearning"
    assert (validation["n_candidates"], validation["replicates"]) == (2, 2)
    # Surrogates: training table, two models per round, candidates and their validation.
    assert len(pd.read_csv(w / SUR_DIR / "tables" / "train.csv")) == 12
    for model in ("nn", "rf"):
        for r in range(2):
            metrics = json.loads((w / SUR_DIR / "models" / f"{model}_round{r}.json").read_text())
            assert metrics["mae"] >= 0
            candidates = pd.read_csv(w / SUR_DIR / "candidates" / f"{model}_round{r}.csv")
            assert len(candidates) == 2
            validation = json.loads(
                (w / SUR_DIR / "validation" / f"{model}_round{r}.json").read_text()
            )
            assert (validation["method"], validation["round"]) == (model, r)
            assert validation["replicates"] == 2 and "n_valid" in validation
    for name in ("parity_nn", "parity_rf", "candidates"):
        assert (w / SUR_DIR / "figures" / f"{name}.png").read_bytes()[:8] == PNG_MAGIC
    comparison = pd.read_csv(w / "results" / MATERIAL / "report" / "comparison.csv")
    assert {"grainlearning", "nn", "rf"} <= set(comparison["method"])
    assert (w / "results" / MATERIAL / "report" / "comparison.png").read_bytes()[:8] == PNG_MAGIC


def test_final_combinations_are_rerun_at_the_reference_scale(tiny_run: Path) -> None:
    w = tiny_run
    rounds = sorted((w / REF_DIR).glob("round_*.json"))
    assert rounds, "no reference-scale round ran"
    first = json.loads(rounds[0].read_text())
    assert (first["calibration_scale"], first["reference_scale"]) == (3, 4)
    assert first["correction"]["method"] == "scale-law prior"
    assert first["calibration_target"] > first["measured_aor"]  # a small heap reads high
    runs = sorted((w / REF_DIR / "runs" / "round_0").glob("run_*.json"))
    assert len(runs) == 4  # 2 combinations x 2 seeds
    for path in runs:
        assert json.loads(path.read_text())["heap_config"]["size_factor"] == 4
    # chosen by the multi-fidelity model's chance to hold at the reference scale, best first
    candidates = pd.read_csv(w / REF_DIR / "candidates" / "round_0.csv")
    assert candidates["p_valid"].between(0.0, 1.0).all()
    assert list(candidates["p_valid"]) == sorted(candidates["p_valid"], reverse=True)
    assert np.isfinite(candidates["predicted_reference_std"]).all()
    for combination in first["combinations"]:
        assert "/candidate_" in combination["source"] or "/run_" in combination["source"]
        assert combination["reference_statuses"].count(";") == 1  # 2 seeds
    assert first["dem_runs"]["reference_scale"] == 4
    # the answer shows both scales
    answer = yaml.safe_load((w / "results" / MATERIAL / "calibrated.yaml").read_text())
    text = json.dumps(answer)
    assert "reference" in text and "calibration" in text
    assert (w / "results" / MATERIAL / "figures" / "corner.png").read_bytes()[:8] == PNG_MAGIC


def test_the_best_combination_is_checked_directly_at_the_large_scale(tiny_run: Path) -> None:
    """check_scale (tiny: f = 5, one combination, 2 seeds): the reference stage's best
    combination rerun in the larger heap, reported beside the reference scale's AoR."""
    w = tiny_run
    large = w / "results" / MATERIAL / "large"
    runs = [json.loads(p.read_text()) for p in sorted((large / "runs" / "direct").glob("*.json"))]
    assert len(runs) == 2
    assert {r["heap_config"]["size_factor"] for r in runs} == {5}
    assert {r["heap_config"]["max_wall_time"] for r in runs} == {300}
    assert len({json.dumps(r["parameters"], sort_keys=True) for r in runs}) == 1
    assert len({r["seed"] for r in runs}) == 2
    answer = yaml.safe_load((w / "results" / MATERIAL / "calibrated.yaml").read_text())
    assert answer["scales"]["check"] == 5
    checked = [m for m in answer["family"] if m["check_scale"]]
    assert len(checked) == 1 and checked[0]["reference_scale"] is not None
    # the best at the reference scale: valid first, then the smallest error
    rerun = [m for m in answer["family"] if m["reference_scale"]]
    assert checked[0]["id"] == rerun[0]["id"]
    entry = checked[0]["check_scale"]
    ok = [r["aor"] for r in runs if r["status"] == "ok"]
    assert len(ok) == 2  # two tiny heaps at f = 5: a failure here is a defect
    assert (entry["seeds"], entry["seeds_run"], entry["statuses"]) == (2, 2, "ok;ok")
    assert entry["aor_mean"] == pytest.approx(np.mean(ok), abs=0.005)
    assert entry["minus_measured"] == pytest.approx(np.mean(ok) - 33.0, abs=0.01)
    page = (w / "results" / MATERIAL / "calibrated.md").read_text()
    assert "AoR f = 5 (deg, direct)" in page
    if answer["recommended"]:
        assert answer["recommended"]["check_scale"] == entry
        assert f"Direct heaps at f = 5 give {entry['aor_mean']:.2f}" in page


def test_active_learning_round_trains_on_every_earlier_validation(tiny_run: Path) -> None:
    metrics = json.loads((tiny_run / SUR_DIR / "models" / "nn_round1.json").read_text())
    used = " ".join(map(str, metrics["tables"] + metrics.get("train_only_tables", [])))
    for table in ("nn_round0.csv", "rf_round0.csv", "gl_default/tables/validation.csv"):
        assert table in used, (table, used)
    assert "gl_default/tables/iter_1.csv" in used  # and on the GrainLearning runs


def test_second_invocation_has_nothing_to_do(tiny_run: Path) -> None:
    proc = run_snakemake(tiny_run, "--dry-run")
    _assert_ok(proc)
    assert "Nothing to be done" in proc.stdout + proc.stderr


def test_interrupted_run_resumes_without_recomputing(tiny_run: Path, tmp_path: Path) -> None:
    workdir = prepare_workdir(tmp_path)
    runs = workdir / "results"
    proc = subprocess.Popen(
        snakemake_cmd(workdir),
        cwd=workdir,
        env=subprocess_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.monotonic() + 600
    while len(list(runs.glob("**/runs/**/run_*.json"))) < 4:
        assert proc.poll() is None, "workflow ended before it could be interrupted"
        assert time.monotonic() < deadline
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    # A recomputed run would differ at least in its wall time, so equal bytes = not recomputed.
    done = {p: p.read_bytes() for p in runs.glob("**/runs/**/run_*.json")}
    assert done

    # A killed Snakemake leaves its lock behind; the documented recovery is --unlock, then rerun.
    _assert_ok(run_snakemake(workdir, "--unlock"))
    _assert_ok(run_snakemake(workdir))
    for path, content in done.items():
        assert path.read_bytes() == content, f"{path} was recomputed"
    interrupted, uninterrupted = _tables(workdir), _tables(tiny_run)
    assert interrupted.keys() == uninterrupted.keys()
    drop = ["wall_time"]
    for name, table in interrupted.items():
        pd.testing.assert_frame_equal(
            table.drop(columns=drop), uninterrupted[name].drop(columns=drop), obj=name
        )


def test_forced_failing_run_gets_zero_weight(tmp_path: Path, monkeypatch) -> None:
    workdir = prepare_workdir(tmp_path, {"surrogate": {"enabled": False}})
    samples = GL_DIR / "samples" / "iter_0.csv"
    _assert_ok(run_snakemake(workdir, str(samples)))
    failing = workdir / GL_DIR / "runs" / "iter_0" / "run_2.json"
    # The same run as the workflow would do, but with an absurd simulated-time limit (in this
    # process: `demcal heap` as the entry point runs it).
    monkeypatch.chdir(workdir)
    code = main(
        [
            "heap",
            "--material",
            "config/materials/limestone.yaml",
            "--samples",
            str(samples),
            "--run",
            "2",
            "--size-factor",
            "3",
            "--max-sim-time",
            "1e-4",
            "--out",
            str(failing),
        ]
    )
    assert code == 0
    _assert_ok(run_snakemake(workdir))
    table = pd.read_csv(workdir / GL_DIR / "tables" / "iter_0.csv")
    assert table.loc[2, "status"] == "timeout"
    assert pd.isna(table.loc[2, "aor"])
    state = json.loads((workdir / GL_DIR / "state" / "iter_0.json").read_text())
    assert state["weights"][2] == 0
    assert sum(state["weights"]) == pytest.approx(1)
    summary = json.loads((workdir / GL_DIR / "summary.json").read_text())
    assert summary["failed_runs"] == 1


def test_invalid_config_value_fails_before_any_job(tmp_path: Path) -> None:
    workdir = prepare_workdir(tmp_path, {"heap": {"size_factor": -1}})
    proc = run_snakemake(workdir)
    assert proc.returncode != 0
    assert "size_factor" in proc.stdout + proc.stderr
    assert not (workdir / "results").exists()


def test_a_check_of_more_combinations_than_the_reference_reruns_stops_first(tmp_path) -> None:
    workdir = prepare_workdir(tmp_path, {"check_scale": {"enabled": True, "combinations": 3}})
    proc = run_snakemake(workdir, "-n", timeout=300)
    assert proc.returncode != 0 and not (workdir / "results").exists()
    assert "key 'check_scale.combinations' has value 3; allowed: an integer in [1, 2]" in (
        proc.stderr
    )


def test_lint_and_format_are_clean() -> None:
    lint = subprocess.run(
        snakemake_cmd(REPO, "--lint"),
        cwd=REPO,
        env=subprocess_env(),
        capture_output=True,
        text=True,
    )
    assert lint.returncode == 0, lint.stdout + lint.stderr
    assert "Lints for" not in lint.stdout + lint.stderr, lint.stdout + lint.stderr
    fmt = subprocess.run(
        ["snakefmt", "--check", "Snakefile", "workflow/rules"],
        cwd=REPO,
        env=subprocess_env(),
        capture_output=True,
        text=True,
    )
    assert fmt.returncode == 0, fmt.stdout + fmt.stderr
