"""The design stage in the real tiny workflow: two candidate drum tests run on the
surrogates' training design (tiny drums, through the run cache), `demcal design` writes the
report, and calibrated.md names the most informative candidate. GrainLearning and the
reference stage are off to keep it to a few minutes; the surrogates and the posterior run."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
import yaml

from demcal.parameters import PARAMETERS
from tests.workflow.helpers import prepare_workdir, run_snakemake

MATERIAL = Path("results") / "limestone"
CANDIDATES = [0.2, 0.4]
#: tiny drums (f = 6, ~130 particles, a loose steadiness test, two windows): about a second each
TINY_DRUM = {
    "size_factor": 6,
    "dt_fraction": 0.1,
    "steady_tolerance": 5.0,
    "measure_windows": 2,
    "max_sim_time": 3.0,
}
OVERRIDES = {
    "drum": TINY_DRUM,
    "grainlearning": {"enabled": False},
    "reference": {"enabled": False},
    "check_scale": {"enabled": False},  # it checks the reference stage's combinations
    "surrogate": {"active_learning_rounds": 0},
    # no refinement waves nor predictive check: the tiny workflow tests them
    "posterior": {"points": 8192, "waves": 0, "check_draws": 0},
    "design": {"enabled": True, "candidates": CANDIDATES, "truths": 40},
}


def _assert_ok(proc) -> None:
    assert proc.returncode == 0, f"snakemake failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-8000:]}"


@pytest.fixture(scope="module")
def design_run(tmp_path_factory) -> Path:
    workdir = prepare_workdir(tmp_path_factory.mktemp("design"), OVERRIDES)
    _assert_ok(run_snakemake(workdir, timeout=1800))
    return workdir


def test_each_candidate_runs_the_training_design_at_its_froude_number(design_run) -> None:
    w = design_run
    samples = pd.read_csv(w / MATERIAL / "surrogate" / "samples" / "train.csv")
    for froude in CANDIDATES:
        runs = sorted((w / MATERIAL / "design" / f"drum_fr{froude:g}" / "runs").glob("*.json"))
        assert len(runs) == len(samples) == 12
        for path in runs:
            data = json.loads(path.read_text())
            assert data["drum_config"]["froude"] == froude
            assert data["drum_config"]["size_factor"] == 6
            row = samples.iloc[int(path.stem.removeprefix("run_"))]
            assert data["seed"] == row["seed"]
            assert [data["parameters"][p] for p in PARAMETERS] == pytest.approx(
                row[list(PARAMETERS)].to_numpy(dtype=float).tolist(), rel=1e-12
            )
    # every run went through the run cache (the Froude number is part of the key)
    cached = [json.loads(p.read_text()) for p in (w / MATERIAL / "run_cache").rglob("*.json")]
    drums = [c for c in cached if c.get("format") == "demcal-drum-result/1"]
    assert sorted({c["drum_config"]["froude"] for c in drums}) == CANDIDATES
    assert len(drums) == 24


def test_the_design_report_and_the_calibrated_line(design_run) -> None:
    w = design_run
    doc = yaml.safe_load((w / MATERIAL / "design.yaml").read_text())
    assert doc["format"] == "demcal-design/1" and doc["material"] == "limestone"
    if doc.get("status") == "not computed":  # too few ok tiny drums: recorded, and said so
        pytest.fail(f"design not computed: {doc['reason']}")
    assert sorted(doc["candidates"]) == ["drum_fr0.2", "drum_fr0.4"]
    assert doc["dem_cost"]["runs"] == 24
    assert doc["dem_cost"]["wall_time_s"] > 0
    post = json.loads((w / MATERIAL / "posterior" / "posterior.json").read_text())
    for c in doc["candidates"].values():
        e = c["expected"]
        for p in PARAMETERS:
            # the design's current posterior is the posterior stage's (same runs, settings, seed)
            before = e["width90_fraction"][p]["before"]
            assert before == pytest.approx(post["intervals"][p]["width90_fraction"], abs=1e-9)
            assert 0 < e["width90_fraction"][p]["after"] <= 1
        assert c["dem_cost"]["runs"] == 12
        assert 0 <= e["separation_probability"] <= 1
    best = doc["candidates"][doc["most_informative"]]
    text = (w / MATERIAL / "calibrated.md").read_text()
    assert f"Next measurement: the drum at Froude {best['froude']:g} is expected" in text
    calibrated = yaml.safe_load((w / MATERIAL / "calibrated.yaml").read_text())
    assert calibrated["next_measurement"].startswith("Next measurement: the drum at Froude")
    md = (w / MATERIAL / "design.md").read_text()
    assert "DEM cost of the stage: 24 drum runs" in md
    assert (w / MATERIAL / "figures" / "design.png").read_bytes()[:4] == b"\x89PNG"


def test_design_off_plans_no_design_job(design_run, tmp_path) -> None:
    workdir = prepare_workdir(tmp_path, {**OVERRIDES, "design": {"enabled": False}})
    proc = run_snakemake(workdir, "-n", "--quiet", "rules", timeout=300)
    _assert_ok(proc)
    assert "design" not in proc.stdout.split()


def test_design_without_the_surrogates_stops_before_any_job(tmp_path) -> None:
    overrides = {**OVERRIDES, "surrogate": {"enabled": False}}
    proc = run_snakemake(prepare_workdir(tmp_path, overrides), "-n", timeout=300)
    assert proc.returncode != 0
    assert (
        "key 'design.enabled' has value True; allowed: false while surrogate.enabled is false"
        in (proc.stderr)
    )
