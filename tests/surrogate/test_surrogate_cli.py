"""The surrogate subcommands end to end on tiny inputs, and input errors that write nothing."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from demcal.calibrate.tables import write_table
from demcal.cli import main
from demcal.parameters import PARAMETERS
from tests.surrogate.surrogate_helpers import (
    MATERIAL,
    TARGET,
    analytic_aor,
    random_table,
    table_frame,
)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    d = tmp_path_factory.mktemp("surrogate")
    random_table(d / "train.csv", 120, seed=3, failed=(4, 9, 50))
    common = ["--material", str(MATERIAL), "--tables", str(d / "train.csv"), "--seed", "1"]
    assert (
        main(
            [
                "train-nn",
                *common,
                "--search-size",
                "2",
                "--epochs",
                "5",
                "--out-model",
                str(d / "nn.pt"),
                "--out-metrics",
                str(d / "nn.json"),
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "train-rf",
                *common,
                "--n-trees",
                "10",
                "--max-depth",
                "0",
                "--cv-folds",
                "2",
                "--out-model",
                str(d / "rf.joblib"),
                "--out-metrics",
                str(d / "rf.json"),
            ]
        )
        == 0
    )
    return d


def _candidates(d, kind, tag, *extra):
    return main(
        [
            "candidates",
            "--material",
            str(MATERIAL),
            "--kind",
            kind,
            "--model",
            str(d / ("nn.pt" if kind == "nn" else "rf.joblib")),
            "--grid-points",
            "8",
            "--k",
            "3",
            "--replicates",
            "2",
            "--packing-seed",
            "50",
            "--tolerance-fraction",
            "0.01",
            *extra,
            "--out-candidates",
            str(d / f"{tag}_cand.csv"),
            "--out-samples",
            str(d / f"{tag}_samples.csv"),
            "--out-json",
            str(d / f"{tag}_grid.json"),
        ]
    )


def test_training_metrics(trained):
    for kind in ("nn", "rf"):
        metrics = json.loads((trained / f"{kind}.json").read_text())
        assert metrics["method"] == kind
        assert metrics["excluded"]["count"] == 3
        assert metrics["training_rows"] + metrics["heldout_rows"] == 117
        assert metrics["mae"] > 0 and metrics["training_time"] > 0
    assert len(json.loads((trained / "nn.json").read_text())["search"]) == 2
    rf = json.loads((trained / "rf.json").read_text())
    assert "feature_importances" in rf and len(rf["cv_search"]) == 9


def test_candidates_validation_compare_and_plots(trained):
    d = trained
    assert _candidates(d, "rf", "rf") == 0
    grid = json.loads((d / "rf_grid.json").read_text())
    assert grid["grid_size"] == 8**4 and grid["selected"] == 3
    cand = pd.read_csv(d / "rf_cand.csv")
    assert (np.abs(cand["predicted_aor"] - TARGET) <= grid["tolerance_used"]).all()
    samples = pd.read_csv(d / "rf_samples.csv")
    assert len(samples) == 6 and list(samples["seed"]) == [50, 51] * 3

    # 'run' the validation samples with the analytic model; one replicate fails
    params = samples[list(PARAMETERS)].to_numpy()
    write_table(
        d / "rf_val_table.csv", table_frame(params, seeds=samples["seed"].to_numpy(), failed=(1,))
    )
    assert (
        main(
            [
                "validation-table",
                "--material",
                str(MATERIAL),
                "--candidates",
                str(d / "rf_cand.csv"),
                "--table",
                str(d / "rf_val_table.csv"),
                "--tolerance",
                "1.0",
                "--out-csv",
                str(d / "rf_val.csv"),
                "--out-json",
                str(d / "rf_val.json"),
            ]
        )
        == 0
    )
    val = json.loads((d / "rf_val.json").read_text())
    truth = np.abs(analytic_aor(cand[list(PARAMETERS)].to_numpy()) - TARGET) <= 1.0
    assert [r["valid"] for r in val["rows"]] == truth.tolist()
    assert val["failed_runs"] == 1 and val["method"] == "rf"

    # next round: the NN avoids what was validated (and where training runs failed)
    extra = ["--exclude-tables", str(d / "rf_val_table.csv"), "--min-distance", "0.2"]
    extra += ["--failure-tables", str(d / "train.csv")]
    assert _candidates(d, "nn", "nn", *extra) == 0
    failure_model = json.loads((d / "nn_grid.json").read_text())["failure_model"]
    assert failure_model["failed"] == 3 and failure_model["rows"] == 120
    nn_cand = pd.read_csv(d / "nn_cand.csv")
    gaps = np.linalg.norm(
        (nn_cand[list(PARAMETERS)].to_numpy()[:, None] - params[None]) / np.array([0.5, 1, 1, 1]),
        axis=2,
    )
    assert gaps.min() >= 0.2 - 1e-9

    gl = {
        "method": "grainlearning",
        "study": "gl_default",
        "dem_runs": 40,
        "failed_runs": 2,
        "best_abs_error": 0.3,
        "n_within_tolerance": 5,
        "wall_time_dem": 80.0,
    }
    (d / "gl.json").write_text(json.dumps(gl))
    assert (
        main(
            [
                "compare",
                "--gl-summaries",
                str(d / "gl.json"),
                "--surrogate-metrics",
                str(d / "nn.json"),
                str(d / "rf.json"),
                "--validations",
                str(d / "rf_val.json"),
                "--training-tables",
                str(d / "train.csv"),
                str(d / "rf_val_table.csv"),  # pooled later: still counted once, as validation
                "--material",
                str(MATERIAL),
                "--out-dir",
                str(d / "cmp"),
            ]
        )
        == 0
    )
    table = pd.read_csv(d / "cmp" / "comparison.csv").set_index("method")
    assert table.loc["grainlearning", "dem_runs"] == 40
    assert table.loc["rf", "dem_runs"] == 126 and table.loc["rf", "failed_runs"] == 4
    assert table.loc["rf", "n_valid"] == val["n_valid"]
    rf_time = json.loads((d / "rf.json").read_text())["training_time"]
    assert table.loc["rf", "wall_time"] == pytest.approx(120 * 2.0 + 6 * 2.0 + rf_time)
    assert table.loc["nn", "validation_runs"] == 0
    markdown = (d / "cmp" / "comparison.md").read_text()
    assert "| rf | surrogate | 126 (120 + 6) | 4 |" in markdown
    assert markdown.startswith("# Method comparison: limestone (target AoR 33 deg)")
    assert (d / "cmp" / "comparison.png").read_bytes()[:4] == b"\x89PNG"

    assert (
        main(
            [
                "surrogate-plot",
                "--metrics",
                str(d / "nn.json"),
                str(d / "rf.json"),
                "--validations",
                str(d / "rf_val.json"),
                "--out-dir",
                str(d / "fig"),
            ]
        )
        == 0
    )
    for name in ("parity_nn.png", "parity_rf.png", "candidates.png"):
        assert (d / "fig" / name).read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    "bad",
    [
        ["--search-size", "0"],
        ["--epochs", "-1"],
        ["--tables", "missing.csv"],
        ["--test-fraction", "1.5"],
    ],
)
def test_bad_training_input_writes_nothing(trained, tmp_path, capsys, bad):
    args = [
        "train-nn",
        "--material",
        str(MATERIAL),
        "--tables",
        str(trained / "train.csv"),
        "--out-model",
        str(tmp_path / "m.pt"),
        "--out-metrics",
        str(tmp_path / "m.json"),
        *bad,
    ]
    assert main(args) == 2
    assert bad[0] in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_bad_candidates_input_writes_nothing(trained, tmp_path, capsys):
    args = [
        "candidates",
        "--material",
        str(MATERIAL),
        "--kind",
        "rf",
        "--model",
        str(trained / "nn.pt"),
        "--out-candidates",
        str(tmp_path / "c.csv"),
        "--out-samples",
        str(tmp_path / "s.csv"),
        "--out-json",
        str(tmp_path / "g.json"),
    ]
    assert main(args) == 2  # an NN file given as the RF model
    assert "--model" in capsys.readouterr().err
    assert main([*args[:-6], "--k", "0", *args[-6:]]) == 2
    assert list(tmp_path.iterdir()) == []


def test_compare_rejects_foreign_json_and_writes_nothing(tmp_path, capsys):
    (tmp_path / "val.json").write_text(json.dumps({"method": "nn", "dem_runs": 4}))
    out = tmp_path / "cmp"
    code = main(["compare", "--validations", str(tmp_path / "val.json"), "--out-dir", str(out)])
    assert code == 2
    assert "failed_runs" in capsys.readouterr().err
    assert not out.exists()
