"""The tiny workflow with a measurement that belongs to a larger heap (heap.target_scale = 5,
beyond the reference scale 4): the posterior, the reference rounds, the predictive check and
calibrated.yaml/.md all judge at the target scale, and the direct check at f = 5 reruns the best
combination at the target itself. One refinement wave, else the tiny config."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
import yaml

from demcal.posterior.stage import TARGET_COLUMNS
from tests.workflow.helpers import finished_run, prepare_workdir, run_snakemake

TARGET = 5.0
OVERRIDES = {"heap": {"target_scale": TARGET}, "posterior": {"waves": 1}}
RESULTS = Path("results") / "limestone"


@pytest.fixture(scope="module")
def target_run(tmp_path_factory) -> Path:
    return finished_run(tmp_path_factory, "target", OVERRIDES)


def test_every_stage_judges_at_the_target_scale(target_run: Path) -> None:
    w = target_run / RESULTS
    posterior = json.loads((w / "posterior" / "posterior.json").read_text())
    assert posterior["scales"] == {"calibration": 3.0, "reference": 4.0, "target": TARGET}
    assert posterior["error_model"]["target"]["ratio"] > 0
    draws = pd.read_csv(w / "posterior" / "draws.csv")
    assert set(TARGET_COLUMNS) <= set(draws.columns)
    # the continuation from f = 4 to 5 lowers the AoR of every draw with a positive offset
    lower = draws["offset_mean"] > 0
    assert (draws.loc[lower, "target_mean"] < draws.loc[lower, "reference_mean"]).all()

    rounds = [json.loads(p.read_text()) for p in sorted((w / "reference").glob("round_*.json"))]
    assert rounds and all(r["target_scale"]["target_scale"] == TARGET for r in rounds)
    measured = rounds[0]["measured_aor"]
    for combo in (c for r in rounds for c in r["combinations"]):
        if combo["target_aor_mean"] is None:  # a failed seed: not valid
            assert not combo["valid"]
            continue
        held = abs(combo["target_aor_mean"] - measured) <= rounds[0]["tolerance"]
        assert combo["valid"] == held
    check = json.loads((w / "posterior" / "check.json").read_text())
    assert check["implied_at"] == "target"

    calibrated = yaml.safe_load((w / "calibrated.yaml").read_text())
    assert calibrated["scales"]["target"] == TARGET
    rerun = [m for m in calibrated["family"] if m["reference_scale"]]
    assert rerun
    for member in rerun:
        at_target = member["reference_scale"]["target_scale"]
        assert at_target["scale"] == TARGET
        if at_target["aor_mean"] is not None:
            assert member["reference_scale"]["abs_error"] == at_target["abs_error"]
    page = (w / "calibrated.md").read_text()
    assert f"Target scale (the answer, the measurement's) f = {TARGET:g}" in page
    assert f"judged at f = {TARGET:g}" in page


def test_the_direct_check_reruns_the_best_combination_at_the_target(target_run: Path) -> None:
    calibrated = yaml.safe_load((target_run / RESULTS / "calibrated.yaml").read_text())
    assert calibrated["scales"]["check"] == TARGET
    checked = [m for m in calibrated["family"] if m.get("check_scale")]
    assert len(checked) == 1  # check_scale.combinations of the tiny config
    block = checked[0]["check_scale"]
    assert block["scale"] == TARGET and block["seeds_run"] == 2
    # the checked one is the best at the target scale among the reference reruns
    rerun = [m for m in calibrated["family"] if m["reference_scale"]]
    best = min(
        rerun,
        key=lambda m: (
            not m["reference_scale"]["valid"],
            m["reference_scale"]["abs_error"]
            if m["reference_scale"]["abs_error"] is not None
            else float("inf"),
        ),
    )
    assert checked[0]["parameters"] == best["parameters"]


@pytest.mark.parametrize(
    "value, allowed",
    [
        ("3", "a size factor >= the reference scale 4"),  # below the tiny reference scale
        ("0.2mm", "a size factor >= the reference scale 4"),  # f = 1.8 at limestone's d_num50
        ("huge", "a string matching"),
    ],
)
def test_a_target_scale_below_the_reference_or_unknown_stops_first(tmp_path, value, allowed):
    workdir = prepare_workdir(tmp_path)
    proc = run_snakemake(workdir, "-n", "--config", f"heap={{target_scale: {value}}}", timeout=300)
    assert proc.returncode != 0 and not (workdir / "results").exists()
    lines = [line for line in proc.stderr.splitlines() if "demcal workflow: error" in line]
    assert len(lines) == 1, proc.stderr
    assert "key 'heap.target_scale'" in lines[0] and allowed in lines[0]
    assert "Traceback" not in proc.stderr
