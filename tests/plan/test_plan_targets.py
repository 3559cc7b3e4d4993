"""demcal.plan.targets: the rules' input files and the workflow's final outputs."""

from __future__ import annotations

from demcal.plan import targets

M = "limestone"


def one_iteration(attempt):
    return [0]


def test_final_outputs_of_the_default_and_the_design_config(default_config, design_config):
    default = [
        "results/limestone/gl_default/summary.md",
        "results/limestone/gl_default/figures/parameters_vs_aor.png",
        "results/limestone/surrogate/figures/candidates.png",
        "results/limestone/report/comparison.md",
        "results/limestone/calibrated.yaml",
    ]
    assert targets.final_outputs(default_config) == default
    assert targets.final_outputs(design_config) == [*default, "results/limestone/design.md"]


def test_final_outputs_of_a_hand_made_config() -> None:
    config = {
        "materials": ["a", "b"],
        "grainlearning": {"enabled": True, "attempts": ["x", "y"]},
        "surrogate": {"enabled": False},
        "design": {"enabled": False},
    }
    outputs = targets.final_outputs(config)
    assert len(outputs) == 2 * (2 * 2 + 2)
    assert outputs[:2] == [
        "results/a/gl_x/summary.md",
        "results/a/gl_x/figures/parameters_vs_aor.png",
    ]
    assert "results/b/surrogate/figures/candidates.png" not in outputs


def test_sample_files_and_run_results(default_config, heap_drum_config) -> None:
    assert targets.sample_file(M, "gl_default", "iter_0") == (
        "results/limestone/gl_default/samples/iter_0.csv"
    )
    assert targets.sample_file(M, "gl_default", "iter_2") == (
        "results/limestone/gl_default/samples/iter_1.next.csv"
    )
    assert targets.sample_file(M, "reference", "round_1") == (
        "results/limestone/reference/samples/round_1.csv"
    )
    heap = targets.run_results(default_config, M, "surrogate", "train", 64)
    assert len(heap) == 64 and heap[-1] == "results/limestone/surrogate/runs/train/run_63.json"
    both = targets.run_results(heap_drum_config, M, "surrogate", "train", 3)
    assert both[3:] == [
        f"results/limestone/surrogate/drum_runs/train/run_{i}.json" for i in range(3)
    ]


def test_calibration_tables_of_the_default_config(default_config) -> None:
    assert targets.calibration_tables(default_config, M, one_iteration) == [
        "results/limestone/gl_default/tables/iter_0.csv",
        "results/limestone/gl_default/tables/validation.csv",
        "results/limestone/surrogate/tables/train.csv",
        "results/limestone/surrogate/tables/nn_round0.csv",
        "results/limestone/surrogate/tables/nn_round1.csv",
        "results/limestone/surrogate/tables/rf_round0.csv",
        "results/limestone/surrogate/tables/rf_round1.csv",
    ]
    default_config["grainlearning"]["enabled"] = False

    def no_iterations(attempt):
        raise AssertionError("GrainLearning is disabled: no checkpoint to ask")

    assert targets.calibration_tables(default_config, M, no_iterations)[0] == (
        "results/limestone/surrogate/tables/train.csv"
    )


def test_surrogate_inputs(default_config, heap_drum_config) -> None:
    assert targets.sur_train_only_tables(default_config, M, 1) == [
        "results/limestone/gl_default/tables/validation.csv",
        "results/limestone/surrogate/tables/nn_round0.csv",
        "results/limestone/surrogate/tables/rf_round0.csv",
    ]
    assert targets.sur_metrics(default_config, M) == [
        f"results/limestone/surrogate/models/{m}_round{r}.json"
        for m in ("nn", "rf")
        for r in (0, 1)
    ]
    assert targets.model_file(M, "rf", 1) == "results/limestone/surrogate/models/rf_round1.joblib"
    assert targets.drum_model_files(default_config, M, "nn", 0) == []
    assert targets.drum_model_files(heap_drum_config, M, "nn", 0) == [
        "results/limestone/surrogate/models/drum_aor/nn_round0.pt"
    ]
    assert targets.observable_dirs(default_config) == "()"
    assert targets.observable_dirs(heap_drum_config) == "(drum_aor/)?"


def test_report_inputs_and_design_runs(design_config) -> None:
    inputs = targets.report_inputs(design_config, M, lambda a: [0, 1], lambda: [0])
    assert inputs["states"] == ["results/limestone/gl_default/state/iter_1.json"]
    assert inputs["references"] == ["results/limestone/reference/round_0.json"]
    assert inputs["training"] == ["results/limestone/surrogate/tables/train.csv"]
    assert inputs["posterior_draws"] == ["results/limestone/posterior/draws.csv"]
    assert inputs["design"] == ["results/limestone/design.yaml"]
    assert len(inputs["validations"]) == 1 + 4
    runs = targets.design_drum_runs(design_config, M)
    assert len(runs) == 4 * 64
    assert runs[64] == "results/limestone/design/drum_fr0.03/runs/run_0.json"
    assert targets.ref_previous(M, 2) == [
        "results/limestone/reference/round_0.json",
        "results/limestone/reference/round_1.json",
    ]
