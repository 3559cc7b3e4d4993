"""Rule-level test of the whole two-test workflow: GrainLearning, the surrogates
(one model per observable, candidates that must meet both targets, an active-learning round)
the reference-scale stage and a refinement wave of the posterior, every sample run in the heap
and the drum test, on a tiny heap and a tiny drum."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
import torch

from tests.workflow.helpers import prepare_workdir, run_snakemake
from tests.workflow.test_workflow_drum import MATERIAL, OVERRIDES, _assert_ok

RESULTS = Path("results") / MATERIAL
SURROGATE = RESULTS / "surrogate"
DRUM_TARGET = 38.5
FULL = {
    **OVERRIDES,
    "surrogate": {"enabled": True, "training_samples": 10, "active_learning_rounds": 1},
    "reference": {"enabled": True, "rounds": 1, "combinations": 2, "required": 1},
    # one refinement wave: its points run both tests, and the drum emulator learns from them
    "posterior": {"waves": 1, "wave_draws": 2, "wave_reference_draws": 1, "check_draws": 1},
}


@pytest.fixture(scope="module")
def full_run(tmp_path_factory) -> Path:
    workdir = prepare_workdir(tmp_path_factory.mktemp("heap_and_drum_full"), FULL)
    _assert_ok(run_snakemake(workdir))
    return workdir


def _both_within(row: dict, tolerance: float) -> bool:
    return (
        row["n_failed"] == 0
        and row["drum_n_failed"] == 0
        and row["abs_error"] <= tolerance
        and row["drum_abs_error"] <= tolerance
    )


def test_one_model_per_observable(full_run: Path) -> None:
    train = pd.read_csv(full_run / SURROGATE / "tables" / "train.csv")
    assert len(train) == 10 and "drum_aor" in train.columns  # the design ran both tests
    for model, extension in (("nn", "pt"), ("rf", "joblib")):
        for r in (0, 1):
            heap = json.loads(
                (full_run / SURROGATE / "models" / f"{model}_round{r}.json").read_text()
            )
            drum_dir = full_run / SURROGATE / "models" / "drum_aor"
            drum = json.loads((drum_dir / f"{model}_round{r}.json").read_text())
            assert (drum_dir / f"{model}_round{r}.{extension}").is_file()
            assert (heap["observable"], drum["observable"]) == ("heap_aor", "drum_aor")
            assert drum["tables"] == heap["tables"]  # the same runs, the other column
    nn = torch.load(
        full_run / SURROGATE / "models" / "drum_aor" / "nn_round0.pt", weights_only=False
    )
    assert nn["observable"] == "drum_aor"
    assert nn["residual_gp"]["noise"] == pytest.approx(0.49**2)  # the drum's seed noise


def test_surrogate_candidates_must_meet_both_targets(full_run: Path) -> None:
    for model in ("nn", "rf"):
        for r in (0, 1):
            grid = json.loads(
                (full_run / SURROGATE / "candidates" / f"{model}_round{r}.json").read_text()
            )
            assert grid["observables"] == ["heap_aor", "drum_aor"]
            assert grid["drum_target"] == DRUM_TARGET and grid["drum_seed_noise"] == 0.49
            assert grid["drum_model"].endswith(
                f"models/drum_aor/{model}_round{r}." + ("pt" if model == "nn" else "joblib")
            )
            candidates = pd.read_csv(full_run / SURROGATE / "candidates" / f"{model}_round{r}.csv")
            assert "predicted_drum_aor" in candidates.columns
            validation = json.loads(
                (full_run / SURROGATE / "validation" / f"{model}_round{r}.json").read_text()
            )
            assert validation["drum_target"] == DRUM_TARGET
            for row in validation["rows"]:
                assert row["valid"] == _both_within(row, validation["tolerance"])
    # round 1 learned from round 0's validation runs, drum columns included
    metrics = json.loads(
        (full_run / SURROGATE / "models" / "drum_aor" / "nn_round1.json").read_text()
    )
    assert any("nn_round0.csv" in t for t in metrics["train_only_tables"])


def test_reference_rounds_rerun_both_tests(full_run: Path) -> None:
    table = pd.read_csv(full_run / RESULTS / "reference" / "tables" / "round_0.csv")
    assert "drum_aor" in table.columns and len(table) == 2 * 2
    verdict = json.loads((full_run / RESULTS / "reference" / "round_0.json").read_text())
    assert verdict["drum_target"] == DRUM_TARGET
    for combination, row in zip(
        verdict["combinations"], verdict["validation"]["rows"], strict=True
    ):
        assert len(combination["drum_aor_seeds"].split(";")) == 2
        assert combination["valid"] == _both_within(row, verdict["tolerance"])
    calibrated = (full_run / RESULTS / "calibrated.yaml").read_text()
    assert "drum_target" in calibrated


def test_a_refinement_wave_runs_both_tests_and_both_emulators_learn_from_it(
    full_run: Path,
) -> None:
    wave = pd.read_csv(full_run / RESULTS / "refine" / "tables" / "wave_1.csv")
    assert len(wave) == 2 and "drum_aor" in wave.columns
    first = json.loads((full_run / RESULTS / "posterior" / "wave_0" / "posterior.json").read_text())
    final = json.loads((full_run / RESULTS / "posterior" / "posterior.json").read_text())
    for observable, status in (("heap_aor", "status"), ("drum_aor", "drum_status")):
        added = int((wave[status] == "ok").sum())
        rows = [d["error_model"]["emulators"][observable]["rows"] for d in (first, final)]
        assert rows[1] == rows[0] + added
    assert set(final["error_model"]["observables"]) == {"heap_aor", "drum_aor"}
