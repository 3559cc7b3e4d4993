"""Rule-level test of the two-test workflow: GrainLearning on the heap AND the drum
AoR, each sample run in both tests, on a tiny heap and a tiny drum (surrogates and the
reference scale off here; tests/workflow/test_workflow_drum_full.py runs them too)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from demcal.cli import main
from tests.workflow.helpers import prepare_workdir, run_snakemake

MATERIAL = "limestone_drum"
GL_DIR = Path("results") / MATERIAL / "gl_default"
DRUM_WEIGHT = 2.0  # the drum counts twice: W = 1 / weight = (1, 1/2)
FAILED_DRUM = 2  # the drum run of this sample times out (its heap run is fine)
#: A tiny, fast drum (f = 6, ~130 particles, a fast turn, a loose steadiness test, two windows):
#: about a second per run; its AoR is noisy, which does not matter for the plumbing.
TINY_DRUM = {
    "size_factor": 6,
    "froude": 0.2,
    "dt_fraction": 0.1,
    "steady_tolerance": 5.0,
    "measure_windows": 2,
    "max_sim_time": 2.0,
}
OVERRIDES = {
    "materials": [MATERIAL],
    "observables": ["heap_aor", "drum_aor"],
    "drum": TINY_DRUM,
    "grainlearning": {
        "samples_per_iteration": 4,
        "iterations": 1,
        "min_iterations": 1,
        "validation_candidates": 1,
        "validation_replicates": 2,
    },
    "surrogate": {"enabled": False},
    "reference": {"enabled": False},
    "check_scale": {"enabled": False},  # it checks the reference stage's combinations
    # no refinement waves nor predictive check here (test_workflow_drum_full.py runs one wave)
    "posterior": {"waves": 0, "check_draws": 0},
}


def _assert_ok(proc) -> None:
    assert proc.returncode == 0, f"snakemake failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-8000:]}"


@pytest.fixture(scope="module")
def two_test_run(tmp_path_factory) -> Path:
    workdir = prepare_workdir(tmp_path_factory.mktemp("heap_and_drum"), OVERRIDES)
    path = workdir / "config" / "materials" / f"{MATERIAL}.yaml"
    material = yaml.safe_load(path.read_text())
    material["measurements"]["drum_aor"]["weight"] = DRUM_WEIGHT
    path.write_text(yaml.safe_dump(material, sort_keys=False))
    samples = GL_DIR / "samples" / "iter_0.csv"
    _assert_ok(run_snakemake(workdir, str(samples)))
    # The workflow's drum run of one sample, but with an absurd simulated-time limit: a timeout
    # (in this process: `demcal drum` as the entry point runs it).
    options = [f"--{key.replace('_', '-')}={value}" for key, value in TINY_DRUM.items()]
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(workdir)
        code = main(
            ["drum", "--material", str(path), "--samples", str(samples)]
            + ["--run", str(FAILED_DRUM), *options, "--max-sim-time=1e-4", "--quiet"]
            + ["--out", str(GL_DIR / "drum_runs" / "iter_0" / f"run_{FAILED_DRUM}.json")]
        )
    assert code == 0
    _assert_ok(run_snakemake(workdir))
    return workdir


def test_tables_carry_one_column_per_observable(two_test_run: Path) -> None:
    w = two_test_run
    table = pd.read_csv(w / GL_DIR / "tables" / "iter_0.csv")
    assert len(table) == 4
    assert {"status", "aor", "drum_status", "drum_aor"} <= set(table.columns)
    ok = table[table["drum_status"] == "ok"]
    assert len(ok) and ok["drum_aor"].between(0, 90).all()
    # one drum run per sample with the sample's parameters and seed, beside its heap run
    samples = pd.read_csv(w / GL_DIR / "samples" / "iter_0.csv")
    for run in range(4):
        heap = json.loads((w / GL_DIR / "runs" / "iter_0" / f"run_{run}.json").read_text())
        drum = json.loads((w / GL_DIR / "drum_runs" / "iter_0" / f"run_{run}.json").read_text())
        assert drum["format"].startswith("demcal-drum-result")
        assert drum["seed"] == heap["seed"] == int(samples.loc[run, "seed"])
        assert drum["parameters"] == heap["parameters"]
        assert drum["drum_config"]["size_factor"] == TINY_DRUM["size_factor"]
    validation = pd.read_csv(w / GL_DIR / "tables" / "validation.csv")
    assert len(validation) == 2 and "drum_aor" in validation.columns


def test_a_failed_drum_run_fails_its_sample(two_test_run: Path) -> None:
    w = two_test_run
    table = pd.read_csv(w / GL_DIR / "tables" / "iter_0.csv")
    row = table.loc[FAILED_DRUM]
    assert (row["status"], row["drum_status"]) == ("ok", "timeout")
    assert np.isfinite(row["aor"]) and pd.isna(row["drum_aor"])  # the heap AoR is kept
    state = json.loads((w / GL_DIR / "state" / "iter_0.json").read_text())
    assert state["weights"][FAILED_DRUM] == 0
    assert sum(state["weights"]) == pytest.approx(1)
    assert state["counts"]["failed"] == 1
    assert state["failed"][0]["run"] == FAILED_DRUM
    assert state["failed"][0]["status"] == "drum timeout"
    summary = json.loads((w / GL_DIR / "summary.json").read_text())
    assert summary["failed_runs"] == 1 and summary["failed_by_status"] == {"drum timeout": 1}
    assert summary["drum_target"] == 38.5
    hits = [h["source"] for h in summary["within_tolerance"]]
    assert f"gl_default/iter_0/run_{FAILED_DRUM}" not in hits


def test_filter_used_both_observables_with_the_material_weights(two_test_run: Path) -> None:
    w = two_test_run
    state = json.loads((w / GL_DIR / "state" / "iter_0.json").read_text())
    obs = state["observables"]
    assert obs["names"] == ["heap_aor", "drum_aor"]
    assert obs["targets"] == [33.0, 38.5]
    assert obs["weights"] == [1.0, DRUM_WEIGHT]
    assert obs["observation_weights"] == [1.0, 1.0 / DRUM_WEIGHT]
    # the posterior weights are the two-observable likelihood at the sigma used (hand formula,
    # W normalised to det W = 1); a sample with any failed test has weight 0
    table = pd.read_csv(w / GL_DIR / "tables" / "iter_0.csv")
    y = np.array([33.0, 38.5])
    big_w = np.array([1.0, 1.0 / DRUM_WEIGHT]) / math.sqrt(1.0 / DRUM_WEIGHT)
    log_l = []
    for _, row in table.iterrows():
        if row["status"] != "ok" or row["drum_status"] != "ok":
            log_l.append(-math.inf)
            continue
        x = np.array([row["aor"], row["drum_aor"]])
        log_l.append(-0.5 * float(np.sum((y - x) ** 2 / (big_w * y**2))) / state["sigma_used"])
    log_l = np.array(log_l)
    expected = np.exp(log_l - np.max(log_l))
    np.testing.assert_allclose(state["weights"], expected / expected.sum(), rtol=1e-9, atol=1e-300)
    # a heap-only filter would weigh them otherwise (the drum column matters)
    heap_only = np.array(
        [
            -0.5 * (33.0 - a) ** 2 / 33.0**2 / state["sigma_used"] if np.isfinite(a) else -np.inf
            for a in table["aor"]
        ]
    )
    if np.isfinite(log_l).sum() >= 2:
        assert not np.allclose(
            np.exp(heap_only - heap_only.max()) / np.exp(heap_only - heap_only.max()).sum(),
            state["weights"],
        )


def test_validation_needs_both_tests_within_tolerance(two_test_run: Path) -> None:
    w = two_test_run
    summary = json.loads((w / GL_DIR / "validation" / "validation.json").read_text())
    assert summary["observables"] == ["heap_aor", "drum_aor"]
    assert summary["drum_target"] == 38.5
    candidates = pd.read_csv(w / GL_DIR / "candidates" / "validation.csv")
    assert "predicted_drum_aor" in candidates.columns
    for row in summary["rows"]:
        both_ok = row["n_failed"] == 0 and row["drum_n_failed"] == 0
        within = (
            both_ok
            and row["abs_error"] <= summary["tolerance"]
            and row["drum_abs_error"] <= summary["tolerance"]
        )
        assert row["valid"] == within
    assert (w / "results" / MATERIAL / "calibrated.yaml").is_file()
