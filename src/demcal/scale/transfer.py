"""Scale transfer: calibrate on cheap heaps, deliver combinations that hold at the reference scale.

The primary AoR of a heap of pedestal radius R = f d_num50 falls with f roughly as
tan(AoR_f) = a + b / f (docs/heap_test.md, scale study), so a combination calibrated at the
cheap scale f_cal reads several degrees low at the reference scale f_ref. The workflow uses
*space mapping* on the target:

1. **Prior**: calibrate at f_cal against t_cal = atan(tan(t_ref) + b (1/f_cal - 1/f_ref)),
   b the scale-law slope measured in the scale study (`prior_calibration_target`).
2. **Round j**: from the pool of cheap-scale combinations whose replicates all finished and
   whose replicate mean is near the calibration target (single runs fill up when too few
   replicated ones are near it), pick K distinct untried ones (`choose_combinations`) and
   rerun each at f_ref with R seeds.
3. **Verdict** (`round_verdict`): valid = every reference seed ok and the R-seed mean within
   the tolerance of t_ref. Each rerun combination measures its offset (calibration mean -
   reference mean). The study has converged when enough distinct combinations are valid at
   f_ref; otherwise round j + 1 picks new combinations with the offsets measured so far:
   the expected offset at a pool point is the inverse-square-distance weighted mean of the
   measured ones (`local_offsets`; the scale study shows that the offset depends on the
   parameters, so one global shift cannot serve the whole ridge), and the point is expected to
   hit when its calibration mean minus that offset is near t_ref.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from demcal.calibrate.tables import observable_matrix, table_observables
from demcal.errors import DemcalError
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


POOL_COLUMNS = [
    *PARAMETERS,
    "calibration_aor_mean",
    "calibration_aor_std",
    "calibration_replicates",
    "source",
    "calibration_drum_mean",
]


def calibration_pool(validations: Sequence[dict], tables: Sequence[tuple[str, pd.DataFrame]] = ()):
    """The cheap-scale evidence: validated candidates with complete replicates, then single runs.

    One row per validated candidate whose replicates all finished `ok` (from the validation
    summaries) and one per `ok` run of the AoR `tables` ((name, table) pairs): the four
    parameters, `calibration_aor_mean`, `calibration_aor_std`, `calibration_replicates` (1 for
    a single run), `source`, and `calibration_drum_mean`: the drum AoR (replicate mean or
    single run) where the evidence holds drum runs (the column is left out when none does). In
    a two-test study a row counts only when its drum runs finished ok too.
    """
    rows = []
    for summary in validations:
        source = summary.get("study", summary["method"])
        if summary.get("round") is not None:
            source = f"{summary['method']}_round{summary['round']}"
        for row in summary["rows"]:
            if row["n_failed"] or row["dem_aor_mean"] is None:
                continue
            if row.get("drum_n_failed") or row.get("drum_aor_mean", 0.0) is None:
                continue
            rows.append(
                {
                    **{p: float(row[p]) for p in PARAMETERS},
                    "calibration_aor_mean": float(row["dem_aor_mean"]),
                    "calibration_aor_std": row["dem_aor_std"],
                    "calibration_replicates": int(row["n_ok"]),
                    "source": f"{source}/candidate_{row['candidate']}",
                    "calibration_drum_mean": row.get("drum_aor_mean", np.nan),
                }
            )
    for name, table in tables:
        observables = table_observables(table)
        ok = table[np.all(np.isfinite(observable_matrix(table, observables, name)), axis=1)]
        for _, row in ok.iterrows():
            rows.append(
                {
                    **{p: float(row[p]) for p in PARAMETERS},
                    "calibration_aor_mean": float(row["aor"]),
                    "calibration_aor_std": None,
                    "calibration_replicates": 1,
                    "source": f"{name}/run_{int(row['run'])}",
                    "calibration_drum_mean": float(row.get("drum_aor", np.nan)),
                }
            )
    pool = pd.DataFrame(rows, columns=POOL_COLUMNS)
    if pool["calibration_drum_mean"].isna().all():  # heap-only evidence: no drum column
        pool = pool.drop(columns="calibration_drum_mean")
    return pool


def local_offsets(
    unit: np.ndarray, measured_unit: np.ndarray, offsets: np.ndarray, prior: float
) -> np.ndarray:
    """Expected offset (calibration minus reference AoR, deg) at each point of `unit`: the
    inverse-square-distance weighted mean of the offsets measured at `measured_unit`, or
    `prior` where nothing was measured yet. Points within ~0.05 of a measured one take its
    offset."""
    if len(offsets) == 0:
        return np.full(len(unit), float(prior))
    d2 = ((np.asarray(unit)[:, None, :] - np.asarray(measured_unit)[None, :, :]) ** 2).sum(-1)
    weights = 1.0 / (d2 + 0.05**2)
    return weights @ np.asarray(offsets, dtype=float) / weights.sum(axis=1)


def choose_combinations(
    pool: pd.DataFrame,
    expected_offset: np.ndarray,
    measured_aor: float,
    k: int,
    tolerance: float,
    ranges: ParameterRanges,
    min_distance: float,
    exclude: pd.DataFrame | None = None,
    drum_target: float | None = None,
) -> pd.DataFrame:
    """K distinct pool rows expected to hit `measured_aor` at the reference scale: those whose
    calibration mean minus `expected_offset` (one per row) is nearest it. With `drum_target`
    (a two-test study) a row's error is the larger of that and |drum mean - drum_target|: the
    drum has one scale, so its calibration-scale value is its expected value; rows without a
    drum value are not taken.

    Replicated rows (validated candidates) come first; single runs fill up only when too few
    replicated ones lie within the (widened) tolerance, which happens after the target moved
    in a later round. Distances are in the unit box of `ranges`; rows within `min_distance`
    of `exclude` (combinations already run at the reference scale) or of a chosen row are
    not taken.
    """
    unit = ranges.to_unit(pool[list(PARAMETERS)].to_numpy(dtype=float))
    expected_offset = np.broadcast_to(np.asarray(expected_offset, dtype=float), (len(pool),))
    predicted = pool["calibration_aor_mean"].to_numpy(dtype=float) - expected_offset
    error = np.abs(predicted - measured_aor)
    if drum_target is not None:
        drum = pool.get("calibration_drum_mean", pd.Series(np.nan, index=pool.index))
        drum_error = np.abs(drum.to_numpy(dtype=float) - drum_target)
        error = np.where(np.isfinite(drum_error), np.maximum(error, drum_error), np.inf)
    taken = np.empty((0, len(PARAMETERS)))
    if exclude is not None and len(exclude):
        taken = ranges.to_unit(exclude[list(PARAMETERS)].to_numpy(dtype=float))
    replicated = pool["calibration_replicates"].to_numpy() >= 2
    chosen, tolerances = [], []
    # first only rows within the tolerance (replicated, then single runs); then the tolerance
    # widens over what is left, in the same order
    for widen in (False, True):
        for tier in (replicated, ~replicated):
            need = k - len(chosen)
            index = np.flatnonzero(tier & np.isfinite(error) & (widen | (error <= tolerance)))
            index = index[~np.isin(index, chosen)]
            if need <= 0 or len(index) == 0:
                continue
            blocked = np.vstack([taken, unit[chosen]]) if chosen else taken
            selection = select_distinct(
                unit[index],
                error[index],
                need,
                tolerance,
                min_distance=min_distance,
                exclude_unit=blocked if len(blocked) else None,
                fill=False,
            )
            chosen += index[selection.rows].tolist()
            tolerances.append(selection.tolerance)
    if len(chosen) < k:
        raise DemcalError(
            f"only {len(chosen)} distinct untried cheap-scale combinations for the "
            f"{k} reference-scale reruns of this round; run more calibration-scale samples"
        )
    result = pool.iloc[chosen].reset_index(drop=True)
    result.insert(0, "candidate", np.arange(len(result)))
    result["expected_offset"] = expected_offset[chosen]
    result["calibration_target"] = measured_aor + expected_offset[chosen]
    result["predicted_reference_aor"] = predicted[chosen]
    result["selection_tolerance"] = max(tolerances)
    return result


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
    drum_target: float | None = None,
) -> dict:
    """The round file: the reference-scale verdict of each combination, the offsets measured so
    far, whether enough distinct combinations hold at the reference scale, and the calibration
    target of the next round. With `drum_target` the round's table holds drum reruns too and a
    combination holds only when both tests are within the tolerance (`validation_table`)."""
    _, summary = validation_table(
        candidates, table, measured_aor, tolerance, method="reference", drum_target=drum_target
    )
    combinations = []
    for cand, row in zip(candidates.to_dict("records"), summary["rows"], strict=True):
        drum = {}
        if drum_target is not None:
            drum = {
                "calibration_drum_mean": _number(cand.get("calibration_drum_mean")),
                "drum_aor_mean": row["drum_aor_mean"],
                "drum_aor_std": row["drum_aor_std"],
                "drum_aor_seeds": row["drum_aor_replicates"],
                "drum_statuses": row["drum_statuses"],
            }
        combinations.append(
            {
                "candidate": int(cand["candidate"]),
                **{p: float(cand[p]) for p in PARAMETERS},
                "source": cand["source"],
                "calibration_aor_mean": float(cand["calibration_aor_mean"]),
                "expected_offset": float(cand["expected_offset"]),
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
                **drum,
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
        # one target per combination when the offsets are local: their mean here
        "calibration_target": float(candidates["calibration_target"].mean()),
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
        **({} if drum_target is None else {"drum_target": float(drum_target)}),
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
