"""The surrogate subcommands end to end on tiny inputs, defaults from the schema, and input
errors that write nothing."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pandas as pd
import pytest

from demcal.cli import build_parser, main
from demcal.parameters import PARAMETERS
from demcal.schemas import defaults
from demcal.surrogate.settings import CandidateSettings, NNSettings, RFSettings
from tests.surrogate.surrogate_helpers import MATERIAL, TARGET, analytic_aor, random_table


def _train(d, kind, *extra):
    out = d / ("nn.pt" if kind == "nn" else "rf.joblib")
    return main(
        [
            f"train-{kind}",
            "--material",
            str(MATERIAL),
            "--tables",
            str(d / "train.csv"),
            "--train-only-tables",
            str(d / "al.csv"),
            "--seed",
            "1",
            "--threads",
            "1",
            *extra,
            "--out-model",
            str(out),
            "--out-metrics",
            str(d / f"{kind}.json"),
        ]
    )


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    d = tmp_path_factory.mktemp("surrogate")
    random_table(d / "train.csv", 120, seed=3, failed=(4, 9, 50))
    random_table(d / "al.csv", 10, seed=8, failed=(2,))
    assert _train(d, "nn", "--search-size", "3", "--ensemble-size", "2", "--epochs", "20") == 0
    assert _train(d, "rf", "--n-trees", "20", "--search") == 0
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
            "--keep",
            "2000",
            "--replicates",
            "2",
            "--packing-seed",
            "50",
            "--threads",
            "1",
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
        m = json.loads((trained / f"{kind}.json").read_text())
        assert m["method"] == kind
        assert m["excluded"]["count"] == 4  # 3 design rows + 1 active-learning row
        # 117 ok design rows split 70 / 15 / 15; the 9 ok active-learning rows all train
        assert (m["training_rows"], m["validation_rows"], m["test_rows"]) == (81 + 9, 18, 18)
        assert m["heldout_rows"] == m["test_rows"]
        assert m["mae"] == m["test_mae"] > 0 and m["rmse"] == m["test_rmse"]
        assert m["validation_mae"] > 0 and m["training_time"] > 0
        roles = {s["role"]: s for s in m["sources"]}
        assert roles["train_only"]["train"] == 9 and roles["train_only"]["test"] == 0
        assert m["train_only_tables"] == [str(trained / "al.csv")]
    nn = json.loads((trained / "nn.json").read_text())
    assert len(nn["search"]) == 3 and 1 <= len(nn["ensemble"]) <= 2
    rf = json.loads((trained / "rf.json").read_text())
    assert "feature_importances" in rf and len(rf["search_table"]) == 9


def test_candidates_by_probability_and_by_tolerance(trained):
    d = trained
    assert _candidates(d, "rf", "rf") == 0
    grid = json.loads((d / "rf_grid.json").read_text())
    assert grid["grid_size"] == 8**4 and grid["selected"] == 3 and grid["rule"] == "probability"
    assert grid["target"] == TARGET and grid["target_source"] == "measured_aor"
    cand = pd.read_csv(d / "rf_cand.csv")
    assert list(cand.columns) == [
        "candidate",
        *PARAMETERS,
        "predicted_aor",
        "predicted_std",
        "p_valid",
        "failure_probability",
        "support_distance",
        "rule",
        "threshold_used",
        "surrogate",
    ]
    assert (cand["p_valid"] >= grid["threshold_used"]).all()
    samples = pd.read_csv(d / "rf_samples.csv")
    assert len(samples) == 6 and list(samples["seed"]) == [50, 51] * 3

    # an explicit target, the tolerance rule, excluded points and a failure classifier
    extra = ["--target", "36", "--rule", "tolerance", "--tolerance-fraction", "0.01"]
    extra += ["--exclude-tables", str(d / "al.csv"), "--min-distance", "0.2"]
    extra += ["--failure-tables", str(d / "train.csv"), str(d / "al.csv")]
    assert _candidates(d, "nn", "nn", *extra) == 0
    grid = json.loads((d / "nn_grid.json").read_text())
    assert grid["target"] == 36.0 and grid["target_source"] == "--target"
    assert grid["failure_model"]["failed"] == 4 and grid["failure_model"]["rows"] == 130
    nn_cand = pd.read_csv(d / "nn_cand.csv")
    assert (np.abs(nn_cand["predicted_aor"] - 36.0) <= grid["threshold_used"]).all()
    al = pd.read_csv(d / "al.csv")[list(PARAMETERS)].to_numpy()
    width = np.array([0.5, 1, 1, 1])
    gaps = np.linalg.norm(
        (nn_cand[list(PARAMETERS)].to_numpy()[:, None] - al[None]) / width, axis=2
    )
    assert gaps.min() >= 0.2 - 1e-9
    assert np.isfinite(analytic_aor(nn_cand[list(PARAMETERS)].to_numpy())).all()


def test_same_inputs_same_outputs(trained, tmp_path):
    for tag in ("a", "b"):
        (tmp_path / tag).mkdir()
        random_table(tmp_path / tag / "train.csv", 120, seed=3, failed=(4, 9, 50))
        random_table(tmp_path / tag / "al.csv", 10, seed=8, failed=(2,))
        assert _train(tmp_path / tag, "rf", "--n-trees", "10") == 0
        assert _candidates(tmp_path / tag, "rf", "rf") == 0
    a, b = (pd.read_csv(tmp_path / t / "rf_cand.csv") for t in ("a", "b"))
    assert a.equals(b)


def _subparser(name: str) -> argparse.ArgumentParser:
    parser = build_parser(("surrogate",))
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices[name]


@pytest.mark.parametrize(
    ("command", "cls", "context"),
    [
        ("train-nn", NNSettings, {}),
        ("train-rf", RFSettings, {}),
        ("candidates", CandidateSettings, {"kind": "rf"}),
    ],
)
def test_option_defaults_are_the_schema_defaults(command, cls, context):
    schema = defaults("surrogate")
    parser = _subparser(command)
    for field, key in cls.schema_keys(**context).items():
        default = parser.get_default(field)
        if field == "grid_points":
            assert default is None  # the kind's grid size
        else:
            assert default == schema[key], field
    assert parser.get_default("threads") == schema["train_threads"]
    settings = cls.from_values({}, **context)
    assert all(getattr(settings, f) == schema[k] for f, k in cls.schema_keys(**context).items())


@pytest.mark.parametrize(
    "bad",
    [
        ["--search-size", "0"],
        ["--epochs", "-1"],
        ["--ensemble-size", "300"],
        ["--tables", "missing.csv"],
        ["--test-fraction", "1.5"],
        ["--validation-fraction", "0.4", "--test-fraction", "0.3"],
        ["--seed", "-1"],
        ["--threads", "0"],
    ],
)
def test_bad_training_input_writes_nothing(trained, tmp_path, capsys, bad):
    args = [
        "train-nn",
        "--material",
        str(MATERIAL),
        "--tables",
        str(trained / "train.csv"),
        "--seed",
        "0",
        "--out-model",
        str(tmp_path / "m.pt"),
        "--out-metrics",
        str(tmp_path / "m.json"),
        *bad,
    ]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert bad[-2] in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("bad", "named"),
    [
        (["--model", "NN"], "--model"),  # an NN file given as the RF model
        (["--k", "0"], "--k"),
        (["--keep", "2"], "--keep"),
        (["--pool-probability", "0"], "--pool-probability"),
        (["--max-support-distance", "3"], "--max-support-distance"),
        (["--target", "-4"], "--target"),
        (["--failure-tables", "missing.csv"], "missing.csv"),
        (["--drum-target", "30"], "--drum-target"),  # without --drum-model
        (["--drum-model", "RF", "--drum-seed-noise", "-1"], "--drum-seed-noise"),
        (["--drum-model", "RF"], "--drum-model"),  # a heap model given as the drum's
    ],
)
def test_bad_candidates_input_writes_nothing(trained, tmp_path, capsys, bad, named):
    named_files = {"NN": str(trained / "nn.pt"), "RF": str(trained / "rf.joblib")}
    bad = [named_files.get(b, b) for b in bad]
    args = [
        "candidates",
        "--material",
        str(MATERIAL),
        "--kind",
        "rf",
        "--model",
        str(trained / "rf.joblib"),
        "--packing-seed",
        "1",
        "--grid-points",
        "6",
        "--keep",
        "100",
        "--k",
        "3",
        *bad,
        "--out-candidates",
        str(tmp_path / "c.csv"),
        "--out-samples",
        str(tmp_path / "s.csv"),
        "--out-json",
        str(tmp_path / "g.json"),
    ]
    assert main(args) == 2
    assert named in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_the_workflow_options_carry_every_surrogate_key_to_the_cli() -> None:
    """The workflow's option builder (demcal.plan.surrogate_options) renders each settings field
    from the config's surrogate section; the real parser reads them back as the same settings,
    and together the commands cover every surrogate key except the workflow's own (enabled,
    budgets, threads)."""
    import shlex

    from demcal.cli import build_parser
    from demcal.plan.options import surrogate_options
    from demcal.schemas import defaults
    from demcal.surrogate.settings import CandidateSettings, NNSettings, RFSettings

    config = defaults("surrogate")
    # a non-default value for every key a command reads
    config.update(
        nn_search_size=7, nn_ensemble=3, nn_epochs=9, nn_batch_size=16, nn_learning_rate=0.02,
        nn_trend="linear", rf_trees=50, rf_max_depth=6, rf_min_samples_leaf=2, rf_trend="none",
        rf_search=True, validation_fraction=0.2, test_fraction=0.1, rf_grid_points=12,
        candidates=4, candidate_rule="tolerance", pool_probability=0.9, seed_noise=0.5,
        validation_tolerance=0.7, max_support_distance=0.3, max_failure_probability=0.4,
        tolerance_fraction=0.01, min_distance=0.1, replicates=3, grid_keep=1000, grid_chunk=512,
    )  # fmt: skip
    parser = build_parser(("surrogate",))
    common = "--material m.yaml --tables t.csv --seed 1 --out-model a --out-metrics b"
    covered = set()
    for command, cls, context in (
        ("train-nn", NNSettings, {}),
        ("train-rf", RFSettings, {}),
        ("candidates", CandidateSettings, {"kind": "rf"}),
    ):
        base = (
            "candidates --material m.yaml --kind rf --model x --packing-seed 1 "
            "--out-candidates a --out-samples b --out-json c"
            if command == "candidates"
            else f"{command} {common}"
        )
        keys = cls.schema_keys(**context)
        rendered = surrogate_options({"surrogate": config}, keys)
        args = parser.parse_args(shlex.split(f"{base} {rendered}"))
        values = {field: getattr(args, field) for field in keys}
        assert cls.from_values(values, **context) == cls.from_values(
            {field: config[key] for field, key in keys.items()}, **context
        )
        assert all(values[field] == config[key] for field, key in keys.items())
        covered |= set(keys.values())
    workflow_only = {"enabled", "training_samples", "sampler", "train_threads",
                     "active_learning_rounds", "nn_grid_points"}  # fmt: skip
    assert set(config) - covered == workflow_only
