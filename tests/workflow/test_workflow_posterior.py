"""The posterior rule in the real tiny workflow: it reads every table of the material and the
reference rounds, it is refitted after each refinement wave, its predictive check reruns its
draws at the reference scale, and the reports show what it found."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import yaml

from demcal.parameters import PARAMETERS
from demcal.posterior.stage import PREDICTION_COLUMNS
from demcal.report.check import statement as check_statement

POSTERIOR = Path("results") / "limestone" / "posterior"


def test_posterior_uses_every_run_and_is_at_the_reference_scale(tiny_reference: Path) -> None:
    w = tiny_reference
    doc = json.loads((w / POSTERIOR / "posterior.json").read_text())
    assert doc["format"] == "demcal-posterior/1"
    assert doc["scales"] == {"calibration": 3.0, "reference": 4.0}
    # every ok cheap-scale run of every table feeds the emulator (one row per run); the
    # reference scale's runs feed the offset model, the direct check's (study large) neither
    tables = [
        pd.read_csv(p)
        for p in (w / "results" / "limestone").glob("*/tables/*.csv")
        if p.parent.parent.name not in ("reference", "large")
    ]
    ok = sum(int((t["status"] == "ok").sum()) for t in tables)
    assert doc["error_model"]["emulators"]["heap_aor"]["rows"] == ok
    # the reference rounds and the waves' reference-scale runs feed the offset model: one
    # measured offset per rerun combination
    reference = w / "results" / "limestone" / "reference"
    rounds = [json.loads(p.read_text()) for p in reference.glob("*.json")]
    waves = [
        pd.read_csv(p) for p in (reference / "samples").glob("wave_*.csv") if "." not in p.stem
    ]
    rerun = sum(len(r["combinations"]) for r in rounds) + sum(len(t) for t in waves)
    assert doc["error_model"]["offset"]["reference_combinations"] <= rerun
    assert doc["error_model"]["offset"]["reference_combinations"] >= 1
    for p in PARAMETERS:
        q = doc["intervals"][p]
        assert q["p05"] <= q["p25"] <= q["p50"] <= q["p75"] <= q["p95"]
        assert doc["verdicts"][p]["verdict"] in (
            "identified",
            "loosely constrained",
            "not identified",
        )
    draws = pd.read_csv(w / POSTERIOR / "draws.csv")
    assert list(draws.columns) == [*PARAMETERS, *PREDICTION_COLUMNS] and len(draws) == 4000
    calibrated = yaml.safe_load((w / "results/limestone/calibrated.yaml").read_text())
    verdicts = {p: e["verdict"] for p, e in calibrated["identification"]["parameters"].items()}
    assert verdicts == {p: v["verdict"] for p, v in doc["verdicts"].items()}


def test_refinement_waves_run_where_the_posterior_lives_and_the_check_is_reported(
    tiny_reference: Path,
) -> None:
    w = tiny_reference / "results" / "limestone"
    waves = sorted(int(p.stem.split("_")[1]) for p in (w / "refine").glob("wave_*.json"))
    checks = [json.loads((w / "refine" / f"wave_{k}.json").read_text()) for k in waves]
    # the loop: waves 1.. run until one passes, at most posterior.waves (2 in the tiny config)
    assert waves == list(range(1, len(waves) + 1)) and 1 <= len(waves) <= 2
    assert all(not c["passed"] for c in checks[:-1])
    for k, c in zip(waves, checks, strict=True):
        assert c["scale"] == "calibration" and c["runs"] == 3
        # the wave's points are posterior draws of the posterior before it
        points = pd.read_csv(w / "refine" / "samples" / f"wave_{k}.predictions.csv")
        before = pd.read_csv(w / "posterior" / f"wave_{k - 1}" / "draws.csv")
        keys = {tuple(r) for r in before[list(PARAMETERS)].round(12).to_numpy()}
        assert all(tuple(r) in keys for r in points[list(PARAMETERS)].round(12).to_numpy())
        ref = pd.read_csv(w / "reference" / "tables" / f"wave_{k}.csv")
        assert len(ref) == 1  # wave_reference_draws
    # the answer is the last wave's posterior, fitted on the waves' runs too
    last = json.loads((w / "posterior" / f"wave_{waves[-1]}" / "posterior.json").read_text())
    final = json.loads((w / "posterior" / "posterior.json").read_text())
    assert final == last
    first = json.loads((w / "posterior" / "wave_0" / "posterior.json").read_text())
    added = sum(c["ok"] for c in checks)
    rows = final["error_model"]["emulators"]["heap_aor"]["rows"]
    assert rows == first["error_model"]["emulators"]["heap_aor"]["rows"] + added
    # the predictive check: check_draws random draws of the final posterior, reference scale
    check = json.loads((w / "posterior" / "check.json").read_text())
    assert check["scale"] == "reference" and check["runs"] == 2
    assert [h["wave"] for h in check["waves"]] == [0, *waves]
    table = pd.read_csv(w / "reference" / "tables" / "check.csv")
    for row, (_, run) in zip(check["rows"], table.iterrows(), strict=True):
        assert row["status"] == run["status"]
        if run["status"] == "ok":
            assert row["aor"] == run["aor"]
    calibrated = yaml.safe_load((w / "calibrated.yaml").read_text())
    assert calibrated["predictive_check"]["draws"] == 2
    assert calibrated["predictive_check"]["statement"] == check_statement(check)
    assert "## Posterior predictive check" in (w / "calibrated.md").read_text()
