"""The predictive check and the waves as calibrated.yaml / .md show them (demcal.report.check),
from check documents the refine module computes on known runs."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from demcal.cli import main
from demcal.parameters import PARAMETERS
from demcal.posterior.refine import check, wave_history
from demcal.posterior.stage import PREDICTION_COLUMNS
from demcal.report.check import FORMAT, check_lines, check_summary, refinement_runs


def _predictions(n, mean=33.0, sd=1.0):
    frame = pd.DataFrame({p: np.linspace(0.2, 0.8, n) for p in PARAMETERS})
    for c in PREDICTION_COLUMNS:
        frame[c] = sd
    frame["reference_mean"], frame["calibration_mean"], frame["offset_mean"] = mean, mean + 3, 3.0
    return frame


def _posterior(widths, rows):
    return {
        "intervals": {p: {"width90_fraction": w} for p, w in zip(PARAMETERS, widths, strict=True)},
        "verdicts": {p: {"verdict": "not identified"} for p in PARAMETERS},
        "error_model": {
            "at_draws": {"s_cal_mean": 2.5, "s_off_mean": 1.5},
            "emulators": {"heap_aor": {"rows": rows}},
            "offset": {"reference_combinations": 4},
        },
    }


def test_the_check_reads_k_of_n_the_mean_and_the_spread_against_the_prediction() -> None:
    aor = [32.1, 34.0, 33.5, np.nan, 31.0, 33.2, 35.9, 32.6]
    status = ["ok", "ok", "ok", "timeout", "ok", "ok", "ok", "ok"]
    table = pd.DataFrame({"run": range(8), "status": status, "aor": aor})
    doc = {"format": FORMAT, "status": "computed"}
    doc |= check(_predictions(8), table, 33.0, 1.0, "reference")
    wave1 = check(_predictions(8, 36.0), table, 33.0, 1.0, "calibration")
    after = _posterior([0.8, 0.5, 0.5, 0.4], 170)
    after["error_model"]["offset"]["reference_combinations"] = 7  # the wave ran 3 at f = 15
    doc["waves"] = wave_history([_posterior([0.9, 0.8, 0.7, 0.6], 160), after], [wave1])
    out = check_summary(doc)
    ok = [a for a in aor if np.isfinite(a)]
    assert out["draws"] == 8 and out["ok"] == 7 and out["failed"] == {"timeout": 1}
    assert out["within_tolerance"] == sum(abs(a - 33) <= 1 for a in ok) == 5
    assert out["mean"] == round(np.mean(ok), 2) and out["std"] == round(np.std(ok, ddof=1), 2)
    assert out["inside_90"] == sum(abs(a - 33) <= 1.645 for a in ok) == 5
    assert out["passed"] is False  # 5 of 7 inside is below 80 %
    assert out["statement"].startswith("5 of 7 reruns within the tolerance (1 deg)")
    assert "1 did not finish ok" in out["statement"]
    assert [w["wave"] for w in out["waves"]] == [0, 1]
    assert out["waves"][1]["check_of_previous"]["passed"] is False
    assert out["waves"][1]["width90_fraction"]["sliding_friction"] == 0.5
    text = "\n".join(check_lines(out))
    assert "## Posterior predictive check" in text and out["statement"] in text
    assert "**The check does not hold**" in text
    assert "| 1 | 170 | 7 |" in text  # wave 1's row: emulator runs, reference combinations
    assert refinement_runs(out, "8", "15") == (
        " Besides these: refinement waves 8 at f = 8 and 3 at f = 15; predictive check 8 at f = 15."
    )
    assert refinement_runs(None, "8", "15") == ""


def test_posterior_check_command_writes_the_check_and_the_history(tmp_path) -> None:
    posterior = _posterior([0.5] * 4, 100) | {
        "box": {p: [0.0, 1.0] for p in PARAMETERS},
    }
    posterior["error_model"]["observables"] = {"heap_aor": {"value": 33.0}}
    (tmp_path / "posterior.json").write_text(json.dumps(posterior))
    _predictions(3).to_csv(tmp_path / "predictions.csv", index=False)
    pd.DataFrame({"run": range(3), "status": "ok", "aor": [33.2, 32.9, 33.4]}).to_csv(
        tmp_path / "table.csv", index=False
    )
    out = tmp_path / "check.json"
    post, pred, table = (
        str(tmp_path / f) for f in ("posterior.json", "predictions.csv", "table.csv")
    )
    args = ["posterior-check", "--posterior", post, "--predictions", pred, "--table", table,
            "--scale", "reference", "--wave-posteriors", post, "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    doc = json.loads(out.read_text())
    assert doc["format"] == FORMAT and doc["passed"] is True and doc["ok"] == 3
    assert doc["waves"][0]["wave"] == 0 and "check" not in doc["waves"][0]
