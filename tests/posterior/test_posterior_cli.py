"""`demcal posterior` on a material file and AoR tables: the files it writes, and bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from demcal.cli import main
from demcal.materials import load_material
from demcal.parameters import PARAMETERS
from demcal.posterior.stage import PREDICTION_COLUMNS

LIMESTONE = Path(__file__).parents[2] / "config" / "materials" / "limestone.yaml"


def _tables(tmp_path: Path) -> tuple[Path, Path]:
    """A cheap-scale table over limestone's prior box and a reference-round table of 3
    combinations, from an analytic AoR (steepest in mu_s) with seed noise."""
    ranges = load_material(LIMESTONE).surrogate_ranges
    lo, hi = ranges.lower_array, ranges.upper_array
    rng = np.random.default_rng(3)

    def table(unit, seeds, shift):
        theta = np.repeat(lo + unit * (hi - lo), seeds, axis=0)
        frame = pd.DataFrame(theta, columns=list(PARAMETERS))
        frame["seed"] = np.tile(np.arange(seeds), len(unit))
        frame["status"] = "ok"
        frame["aor"] = (
            25 + 20 * theta[:, 1] + 5 * theta[:, 3] - shift + rng.normal(0, 0.5, len(theta))
        )
        return frame

    rerun = rng.random((3, 4))  # combinations run at both scales
    cal = table(np.vstack([rng.random((60, 4)), rerun]), 2, 0.0)
    ref = table(rerun, 3, 3.0)
    paths = tmp_path / "cal.csv", tmp_path / "ref.csv"
    cal.to_csv(paths[0], index=False)
    ref.to_csv(paths[1], index=False)
    return paths


def _args(tmp_path, cal, ref, *extra):
    return [
        "posterior", "--material", str(LIMESTONE), "--tables", str(cal),
        "--reference-tables", str(ref), "--calibration-scale", "8", "--reference-scale", "15",
        "--points", "4096", "--draws", "500", "--out", str(tmp_path / "p.json"),
        "--out-draws", str(tmp_path / "d.csv"), *extra,
    ]  # fmt: skip


def test_writes_the_document_and_the_draws(tmp_path, capsys):
    cal, ref = _tables(tmp_path)
    # the toy's 3 deg offset at ~36 deg is the scale law's with b = 1.3
    assert main(_args(tmp_path, cal, ref, "--scale-slope", "1.3")) == 0
    doc = json.loads((tmp_path / "p.json").read_text())
    assert doc["material"] == "limestone" and doc["scales"]["reference"] == 15.0
    assert doc["error_model"]["offset"]["reference_combinations"] == 3
    assert doc["error_model"]["observables"]["heap_aor"]["sigma_meas"] == 0.5  # the default
    draws = pd.read_csv(tmp_path / "d.csv")
    assert list(draws.columns) == [*PARAMETERS, *PREDICTION_COLUMNS] and len(draws) == 500
    # one fresh reference-scale run is predicted no sharper than the emulator and offset allow
    assert (draws["reference_sd"] >= draws["emulator_sd"]).all()
    assert (
        draws["reference_mean"] - (draws["calibration_mean"] - draws["offset_mean"])
    ).abs().max() < 1e-9
    # AoR = 25 + 20 mu_s + 5 Bo - 3 at f = 15 against 33: mu_s is pinned near 0.55 at most
    assert doc["intervals"]["sliding_friction"]["p95"] < 0.7
    assert "ESS" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("option", "value", "key"),
    [("--points", "10", "--points"), ("--measurement-seeds", "0", "--measurement-seeds")],
)
def test_bad_setting_is_one_clear_error_and_writes_nothing(tmp_path, capsys, option, value, key):
    cal, ref = _tables(tmp_path)
    assert main(_args(tmp_path, cal, ref, option, value)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0] and "allowed" in err[0]
    assert not (tmp_path / "p.json").exists() and not (tmp_path / "d.csv").exists()


def test_too_few_runs_is_a_recorded_outcome_the_report_names(tmp_path):
    from demcal.report.calibrated import calibrated_document

    cal, ref = _tables(tmp_path)
    pd.read_csv(cal).head(6).to_csv(cal, index=False)  # 6 runs: too few for an emulator
    assert main(_args(tmp_path, cal, ref)) == 0
    doc = json.loads((tmp_path / "p.json").read_text())
    assert doc["status"] == "not computed" and "only 6 ok runs" in doc["reason"]
    assert (tmp_path / "d.csv").read_text().strip() == ",".join(PARAMETERS)
    calibrated = calibrated_document(load_material(LIMESTONE), [], [], [], [], posterior=doc)
    assert calibrated["posterior"] is None
    assert calibrated["identification"]["parameters"] == {}
    assert "only 6 ok runs" in calibrated["identification"]["statement"]
