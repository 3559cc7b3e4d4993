"""Scale transfer: calibrate on cheap heaps, deliver combinations that hold at the reference scale.

The primary AoR of a heap of pedestal radius R = f d_num50 falls with f roughly as
tan(AoR_f) = a + b / f (docs/heap_test.md, scale study), so a combination calibrated at the
cheap scale f_cal reads several degrees low at the reference scale f_ref. The workflow uses
*space mapping* on the target:

1. **Prior**: calibrate at f_cal against t_cal = atan(tan(t_ref) + b (1/f_cal - 1/f_ref)),
   b the scale-law slope measured in the scale study (`prior_calibration_target`).
2. **Round j**: from the pool of cheap-scale combinations whose replicates all finished and
   whose replicate mean is near the current t_cal, pick K distinct ones
   (`choose_combinations`) and rerun each at f_ref with R seeds.
3. **Verdict** (`round_verdict`): valid = every reference seed ok and the R-seed mean within
   the tolerance of t_ref. The measured offsets (calibration mean - reference mean) of all
   rounds so far update the correction: t_cal <- t_ref + mean offset. The study has converged
   when enough distinct combinations are valid at f_ref; otherwise round j + 1 picks new
   combinations for the updated t_cal.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from demcal.parameters import PARAMETERS, ParameterRanges
from demcal.validation import select_distinct, validation_table

FORMAT = "demcal-reference/1"


def prior_calibration_target(
    measured_aor: float, calibration_scale: float, reference_scale: float, slope: float
) -> float:
    """t_cal (deg) with tan(t_cal) = tan(t_ref) + b (1/f_cal - 1/f_ref)."""
    shifted = math.tan(math.radians(measured_aor)) + slope * (
        1.0 / calibration_scale - 1.0 / reference_scale
    )
    return math.degrees(math.atan(shifted))


def calibration_pool(validations: Sequence[dict]) -> pd.DataFrame:
    """The cheap-scale combinations with complete replicates, from validation summaries.

    One row per validated candidate whose replicates all finished `ok`: the four parameters,
    `calibration_aor_mean`, `calibration_aor_std`, `calibration_replicates`, `source`.
    """
    rows = []
    for summary in validations:
        source = summary.get("study", summary["method"])
        if summary.get("round") is not None:
            source = f"{summary['method']}_round{summary['round']}"
        for row in summary["rows"]:
            if row["n_failed"] or row["dem_aor_mean"] is None:
                continue
            rows.append(
                {
                    **{p: float(row[p]) for p in PARAMETERS},
                    "calibration_aor_mean": float(row["dem_aor_mean"]),
                    "calibration_aor_std": row["dem_aor_std"],
                    "calibration_replicates": int(row["n_ok"]),
                    "source": f"{source}/candidate_{row['candidate']}",
                }
            )
    columns = [
        *PARAMETERS,
        "calibration_aor_mean",
        "calibration_aor_std",
        "calibration_replicates",
        "source",
    ]
    return pd.DataFrame(rows, columns=columns)


def choose_combinations(
    pool: pd.DataFrame,
    calibration_target: float,
    k: int,
    tolerance: float,
    ranges: ParameterRanges,
    min_distance: float,
    exclude: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """K distinct pool rows whose calibration mean is nearest `calibration_target`.

    Distances are in the unit box of `ranges`; rows within `min_distance` of `exclude` (the
    combinations already run at the reference scale) are not taken. Fewer than K rows come back
    only when the pool is smaller than K.
    """
    if len(pool) == 0:
        raise ValueError("no cheap-scale combination finished all its replicates")
    unit = ranges.to_unit(pool[list(PARAMETERS)].to_numpy(dtype=float))
    error = np.abs(pool["calibration_aor_mean"].to_numpy(dtype=float) - calibration_target)
    excluded = None
    if exclude is not None and len(exclude):
        excluded = ranges.to_unit(exclude[list(PARAMETERS)].to_numpy(dtype=float))
    selection = select_distinct(
        unit, error, k, tolerance, min_distance=min_distance, exclude_unit=excluded, fill=False
    )
    rows = selection.rows
    if len(rows) < k and excluded is not None:
        # a pool exhausted near the target: take the next best untried rows
        distance = np.min(np.linalg.norm(unit[:, None] - excluded[None], axis=2), axis=1)
        spare = [i for i in np.argsort(error, kind="stable") if distance[i] > 0 and i not in rows]
        rows = np.concatenate([rows, spare[: k - len(rows)]]).astype(int)
    chosen = pool.iloc[rows].reset_index(drop=True)
    chosen.insert(0, "candidate", np.arange(len(chosen)))
    chosen["calibration_target"] = calibration_target
    chosen["selection_tolerance"] = selection.tolerance
    return chosen


def round_verdict(
    candidates: pd.DataFrame,
    table: pd.DataFrame,
    *,
    round_index: int,
    measured_aor: float,
    tolerance: float,
    required: int,
    calibration_scale: float,
    reference_scale: float,
    correction: dict,
    previous: Sequence[dict] = (),
) -> dict:
    """The round file: the reference-scale verdict of each combination, the offsets measured so
    far, whether enough distinct combinations hold at the reference scale, and the calibration
    target of the next round."""
    _, summary = validation_table(candidates, table, measured_aor, tolerance, method="reference")
    combinations = []
    for cand, row in zip(candidates.to_dict("records"), summary["rows"], strict=True):
        combinations.append(
            {
                "candidate": int(cand["candidate"]),
                **{p: float(cand[p]) for p in PARAMETERS},
                "source": cand["source"],
                "calibration_aor_mean": float(cand["calibration_aor_mean"]),
                "calibration_aor_std": _number(cand["calibration_aor_std"]),
                "calibration_replicates": int(cand["calibration_replicates"]),
                "reference_aor_mean": row["dem_aor_mean"],
                "reference_aor_std": row["dem_aor_std"],
                "reference_replicates": row["n_ok"],
                "reference_aor_seeds": row["aor_replicates"],
                "reference_statuses": row["statuses"],
                "offset": None
                if row["n_failed"] or row["dem_aor_mean"] is None
                else float(cand["calibration_aor_mean"]) - row["dem_aor_mean"],
                "valid": bool(row["valid"]),
            }
        )
    everything = [c for r in previous for c in r["combinations"]] + combinations
    offsets = [c["offset"] for c in everything if c["offset"] is not None]
    n_valid = sum(c["valid"] for c in everything)
    converged = n_valid >= required
    measured = float(np.mean(offsets)) if offsets else None
    return {
        "format": FORMAT,
        "round": round_index,
        "calibration_scale": calibration_scale,
        "reference_scale": reference_scale,
        "measured_aor": measured_aor,
        "calibration_target": float(candidates["calibration_target"].iloc[0]),
        "correction": correction,
        "tolerance": tolerance,
        "replicates": summary["replicates"],
        "required": required,
        "validation": summary,
        "combinations": combinations,
        "valid_so_far": n_valid,
        "measured_offset": {
            "mean": measured,
            "std": float(np.std(offsets, ddof=1)) if len(offsets) > 1 else None,
            "pairs": len(offsets),
        },
        "converged": converged,
        "next_calibration_target": None
        if converged or measured is None
        else measured_aor + measured,
    }


def _number(value) -> float | None:
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None
