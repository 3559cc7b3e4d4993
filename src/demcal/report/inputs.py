"""Readers of the files the report is built from, each checked for the keys the report needs.

Required keys are checked (a ConfigError names the file and the first missing key); every other
key is read with ``.get`` so older and newer versions of a file both work:

- GrainLearning summary (`summary.json`): GL_KEYS; optional `n_single_seed_hits`,
  `n_distinct_hits`, `runs_by_purpose`, `target`, `measured_aor`, `scale_correction`, `scale`;
  a heap + drum summary's `drum_target` and `failed_by_test` (failed samples per test).
- replicate validation (`demcal.validation.validation_table` summary): VALIDATION_KEYS;
  optional `scale`, `study`, `round` (added by the workflow), `replicates`, `seed_spread`,
  `wall_time_dem`, `table`; a heap + drum validation's `drum_target`, `drum_failed_runs`,
  `best_drum_abs_error` and its rows' drum fields (read where `drum_target` is present).
- reference-scale round (`demcal-reference/1`): REFERENCE_KEYS, `validation` as above,
  each combination COMBINATION_KEYS, `dem_runs` with both scales; optional `wall_time_dem`,
  `converged`, `next_calibration_target`.
- reference-scale posterior (`posterior.json`, `demcal-posterior/1`, `demcal posterior`):
  `demcal.report.posterior.POSTERIOR_KEYS`; its draws (`draws.csv`): a header row with the four
  parameters (other columns are ignored), one draw per row, every value finite.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS

GL_KEYS = (
    "method",
    "study",
    "dem_runs",
    "failed_runs",
    "best_abs_error",
    "n_within_tolerance",
    "wall_time_dem",
)
VALIDATION_KEYS = (
    "method",
    "target",
    "tolerance",
    "n_candidates",
    "n_valid",
    "dem_runs",
    "failed_runs",
    "rows",
)
CLI = "<command line>"
REFERENCE_FORMAT = "demcal-reference/1"
REFERENCE_KEYS = (
    "format",
    "material",
    "round",
    "calibration_scale",
    "reference_scale",
    "measured_aor",
    "calibration_target",
    "correction",
    "tolerance",
    "replicates",
    "validation",
    "combinations",
    "dem_runs",
)
COMBINATION_KEYS = (
    "candidate",
    *PARAMETERS,
    "source",
    "calibration_aor_mean",
    "calibration_aor_std",
    "calibration_replicates",
    "reference_aor_mean",
    "reference_aor_std",
    "reference_replicates",
    "reference_statuses",
    "valid",
)


def read_json(path, key: str) -> dict:
    """A JSON object from `path`; ConfigError naming the command-line option `key` if not."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(path, key, str(path), f"a readable JSON file ({exc})") from exc
    if not isinstance(data, dict):
        raise ConfigError(path, key, type(data).__name__, "a JSON object")
    return data


def _require(data: dict, keys: Iterable[str], path, what: str) -> None:
    missing = [k for k in keys if k not in data]
    if missing:
        raise ConfigError(path, missing[0], None, f"present in {what}")


def read_gl_summary(path) -> dict:
    data = read_json(path, "--gl-summaries")
    _require(data, GL_KEYS, path, "a GrainLearning summary (demcal gl-summary)")
    return data


def check_validation(data: dict, path, what: str = "a validation JSON") -> dict:
    _require(data, VALIDATION_KEYS, path, f"{what} (demcal.validation summary)")
    for i, row in enumerate(data["rows"]):
        _require(row, (*PARAMETERS, "valid"), f"{path} rows[{i}]", what)
    return data


def read_validation(path) -> dict:
    return check_validation(read_json(path, "--validations"), path)


def read_reference(path) -> dict:
    data = read_json(path, "--references")
    _require(data, REFERENCE_KEYS, path, "a reference-scale round")
    if data["format"] != REFERENCE_FORMAT:
        raise ConfigError(path, "format", data["format"], REFERENCE_FORMAT)
    _require(data["correction"], ("method", "value_deg"), f"{path} correction", "the correction")
    _require(
        data["dem_runs"],
        ("calibration_scale", "reference_scale"),
        f"{path} dem_runs",
        "the DEM runs per scale",
    )
    check_validation(data["validation"], f"{path} validation", "the reference validation")
    for i, combo in enumerate(data["combinations"]):
        _require(combo, COMBINATION_KEYS, f"{path} combinations[{i}]", "a reference combination")
    return data


def read_posterior(path) -> dict:
    from demcal.report.posterior import check_posterior

    return check_posterior(read_json(path, "--posterior"), path)


def read_posterior_draws(path) -> np.ndarray:
    """(n, 4) draws in PARAMETERS order from a CSV with a header row."""
    import pandas as pd

    try:
        frame = pd.read_csv(path)
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ConfigError(path, "--posterior-draws", str(path), f"a readable CSV ({exc})") from exc
    missing = [p for p in PARAMETERS if p not in frame.columns]
    if missing:
        raise ConfigError(path, missing[0], None, "a column of the posterior draws")
    try:
        draws = frame[list(PARAMETERS)].to_numpy(dtype=float)
    except ValueError as exc:
        raise ConfigError(path, "--posterior-draws", str(path), f"numbers ({exc})") from exc
    if len(draws) == 0 or not np.all(np.isfinite(draws)):
        raise ConfigError(path, "--posterior-draws", len(draws), "at least one row, all finite")
    return draws


def state_drum_target(state: dict) -> float | None:
    """The drum target a GrainLearning state's filter used (a heap + drum study records it in
    `observables`), else None."""
    obs = state.get("observables") or {}
    names = list(obs.get("names", []))
    return float(obs["targets"][names.index("drum_aor")]) if "drum_aor" in names else None


def parameter_vector(record: dict) -> np.ndarray:
    """The four parameters of a row/combination, in canonical order."""
    values = record["parameters"] if "parameters" in record else record
    return np.array([float(values[p]) for p in PARAMETERS])


def same_parameters(a: np.ndarray, b: np.ndarray) -> bool:
    """One combination: equal to round-off (runs of one point carry the same parameters)."""
    return bool(np.allclose(a, b, rtol=1e-9, atol=1e-12))


def seeds_phrase(n: int | None) -> str:
    """'mean of 3 seeds' (what stands behind one AoR)."""
    if n is None:
        return "seeds unknown"
    return "1 seed (single run)" if n == 1 else f"mean of {n} seeds"


def replicates_of(validation: dict) -> int | None:
    """Replicates per candidate: the summary's key, else the seeds listed in its first row."""
    if "replicates" in validation:
        return int(validation["replicates"])
    rows = validation.get("rows") or []
    if rows and rows[0].get("seeds"):
        return len(str(rows[0]["seeds"]).split(";"))
    return None
