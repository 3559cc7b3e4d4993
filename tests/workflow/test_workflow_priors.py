"""The tiny workflow for a material whose prior fixes the restitution and whose heap AoR is given as
the lab's repeats: every sample file and every heap run holds the fixed value, the posterior has
it as a constant and calibrated.yaml reports it as fixed by the prior; the repeats' mean is the
target and their standard error the posterior's measurement uncertainty; editing the prior
reruns the sampling, a description edit reruns nothing.
Kept small: one GrainLearning iteration, no surrogates, no reference stage, no waves."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from demcal.parameters import PARAMETERS
from tests.workflow.helpers import dry_run_in_process, prepare_workdir, run_snakemake
from tests.workflow.plan_compare import jobs

MATERIAL = "limestone_e"
FIXED_E = 0.8
REPEATS = [32.0, 33.5, 33.5, 32.5, 33.5]  # five lab heaps: mean 33, std 0.5 ** 0.5
OVERRIDES = {
    "materials": [MATERIAL],
    "grainlearning": {"samples_per_iteration": 10, "iterations": 1, "min_iterations": 1},
    "surrogate": {"enabled": False},
    "reference": {"enabled": False},
    "check_scale": {"enabled": False},  # it checks the reference stage's combinations
    "posterior": {"waves": 0, "check_draws": 0},
}


def _ok(proc) -> None:
    assert proc.returncode == 0, f"{proc.stdout[-3000:]}\n{proc.stderr[-6000:]}"


def _write_material(workdir: Path, **changes) -> Path:
    source = workdir / "config" / "materials" / "limestone.yaml"
    data = yaml.safe_load(source.read_text())
    data.pop("measured_aor")
    data.update(
        name=MATERIAL,
        priors={"restitution": {"value": FIXED_E}},
        measurements={"heap_aor": {"repeats": REPEATS}},
        **changes,
    )
    path = workdir / "config" / "materials" / f"{MATERIAL}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _planned_rules(workdir: Path) -> set[str]:
    proc = run_snakemake(workdir, "--dry-run", "--printshellcmds")
    _ok(proc)
    return {line.split(" | ", 1)[0].removeprefix("rule=") for line in jobs(proc.stdout)}


@pytest.fixture(scope="module")
def fixed_run(tmp_path_factory) -> Path:
    workdir = prepare_workdir(tmp_path_factory.mktemp("priors"), OVERRIDES)
    _write_material(workdir)
    _ok(run_snakemake(workdir, cores=1))
    return workdir


def test_every_sample_file_and_run_holds_the_fixed_value(fixed_run: Path) -> None:
    study = fixed_run / "results" / MATERIAL / "gl_default"
    samples = sorted((study / "samples").glob("*.csv"))
    assert {p.name for p in samples} >= {"iter_0.csv", "iter_0.next.csv", "validation.csv"}
    for path in samples:
        frame = pd.read_csv(path)
        assert len(frame) and (frame["restitution"] == FIXED_E).all(), path.name
    runs = sorted((study / "runs").glob("*/run_*.json"))
    assert len(runs) == 10 + 2 * 2
    assert all(json.loads(p.read_text())["parameters"]["restitution"] == FIXED_E for p in runs)
    state = json.loads((study / "state" / "iter_0.json").read_text())
    assert state["priors"] == {"restitution": {"value": FIXED_E}}


def test_the_posterior_and_the_answer_report_it_fixed_by_the_prior(fixed_run: Path) -> None:
    results = fixed_run / "results" / MATERIAL
    doc = json.loads((results / "posterior" / "posterior.json").read_text())
    assert doc.get("status") is None, doc.get("reason")
    assert doc["prior"]["restitution"]["kind"] == "fixed"
    e = doc["intervals"]["restitution"]
    assert [e[k] for k in ("p05", "p25", "p50", "p75", "p95")] == [FIXED_E] * 5
    assert doc["verdicts"]["restitution"]["verdict"] == "fixed by the prior"
    assert doc["sensitivity"]["heap_aor"]["restitution"]["ST"] == 0.0
    draws = pd.read_csv(results / "posterior" / "draws.csv")
    assert (draws["restitution"] == FIXED_E).all()
    for p in PARAMETERS[1:]:  # the three calibrated ones keep their ordinary verdicts
        assert doc["verdicts"][p]["verdict"] != "fixed by the prior"
    answer = yaml.safe_load((results / "calibrated.yaml").read_text())
    assert answer["priors"] == {
        "restitution": {"kind": "fixed", "value": FIXED_E, "range": [0.5, 1.0]}
    }
    verdict = answer["identification"]["parameters"]["restitution"]
    assert verdict["verdict"] == "fixed by the prior"
    assert all(m["parameters"]["restitution"] == FIXED_E for m in answer["family"])
    page = (results / "calibrated.md").read_text()
    assert "Priors from the material file: e fixed at 0.8" in page
    standard_error = float(np.std(REPEATS, ddof=1) / np.sqrt(len(REPEATS)))
    assert doc["error_model"]["observables"]["heap_aor"]["value"] == pytest.approx(33.0)
    assert doc["error_model"]["observables"]["heap_aor"]["sigma_meas"] == pytest.approx(
        standard_error
    )
    assert answer["measured_aor"] == 33.0
    described = "heap_aor 33 deg: mean of 5 repeats, std 0.71 deg, standard error 0.32 deg"
    assert answer["measurements"] == [described]
    assert f"Measurements: {described}." in page
    assert "| fixed by the prior |" in page


def test_editing_the_prior_reruns_the_sampling_and_a_description_nothing(
    fixed_run: Path,
) -> None:
    """The rules carry the priors as a parameter: a new fixed value reruns the initial samples,
    the filter and the answer (and what follows from them); a new description changes no
    rule's parameters."""
    path = fixed_run / "config" / "materials" / f"{MATERIAL}.yaml"
    original = path.read_text()
    try:
        _write_material(fixed_run, description="edited: only the text")
        assert _planned_rules(fixed_run) == set()
        data = yaml.safe_load(original)
        data["priors"] = {"restitution": {"value": 0.7}}
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        planned = _planned_rules(fixed_run)
        # what follows the gl_update checkpoint (the posterior) is planned once it has rerun
        assert {"gl_initial_samples", "gl_update", "calibrated"} <= planned
    finally:
        path.write_text(original)


def test_a_prior_outside_a_calibrated_attempt_stops_before_any_job(tmp_path: Path) -> None:
    """The fixed value fits the surrogate_ranges but not the attempt the config calibrates:
    one line naming the file, the prior and the attempt's range, before any job."""
    overrides = {**OVERRIDES, "grainlearning": {"attempts": ["upper_half"]}}
    workdir = prepare_workdir(tmp_path, overrides)
    path = _write_material(workdir)
    data = yaml.safe_load(path.read_text())
    data["priors"] = {"sliding_friction": {"value": 0.3}}
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    code, printed = dry_run_in_process(workdir)
    assert code == 1
    assert (
        "key 'priors.sliding_friction.value' has value 0.3; allowed: a value inside "
        "calibration_attempts.upper_half.sliding_friction [0.5, 1]" in printed
    )
    assert not (workdir / "results").exists()
