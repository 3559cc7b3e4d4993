"""The posterior rule in the real tiny workflow: it reads every table of the material and the
reference rounds, and the reports show what it found."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import yaml

from demcal.parameters import PARAMETERS

POSTERIOR = Path("results") / "limestone" / "posterior"


def test_posterior_uses_every_run_and_is_at_the_reference_scale(tiny_reference: Path) -> None:
    w = tiny_reference
    doc = json.loads((w / POSTERIOR / "posterior.json").read_text())
    assert doc["format"] == "demcal-posterior/1"
    assert doc["scales"] == {"calibration": 3.0, "reference": 4.0}
    # every ok cheap-scale run of every table feeds the emulator (one row per run)
    tables = [
        pd.read_csv(p)
        for p in (w / "results" / "limestone").glob("*/tables/*.csv")
        if p.parent.parent.name != "reference"
    ]
    ok = sum(int((t["status"] == "ok").sum()) for t in tables)
    assert doc["error_model"]["emulators"]["heap_aor"]["rows"] == ok
    # the reference rounds feed the offset model: one measured offset per rerun combination
    rounds = [json.loads(p.read_text()) for p in (w / "results/limestone/reference").glob("*.json")]
    rerun = sum(len(r["combinations"]) for r in rounds)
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
    assert list(draws.columns) == list(PARAMETERS) and len(draws) == 4000
    calibrated = yaml.safe_load((w / "results/limestone/calibrated.yaml").read_text())
    verdicts = {p: e["verdict"] for p, e in calibrated["identification"]["parameters"].items()}
    assert verdicts == {p: v["verdict"] for p, v in doc["verdicts"].items()}
