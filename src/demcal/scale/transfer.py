"""Scale transfer: calibrate on cheap heaps, deliver combinations that hold at the reference scale.

The primary AoR of a heap of pedestal radius R = f d_num50 falls with f roughly as
tan(AoR_f) = a + b / f (docs/heap_test.md, scale study), so a combination calibrated at the
cheap scale f_cal reads several degrees low at the reference scale f_ref. The workflow uses
*space mapping* on the target:

1. **Prior**: calibrate at f_cal against t_cal = atan(tan(t_ref) + b (1/f_cal - 1/f_ref)),
   b the scale-law slope (`prior_calibration_target`; the default 2.1 is the mean measured by
   24 combinations of three default runs, docs/scale_transfer.md).
2. **Round j**: the pool is every cheap-scale combination whose runs finished (validated
   candidates and single runs). The multi-fidelity model of the posterior (a GP emulator of the
   cheap-scale AoR on every cheap run, minus the offset model: the scale law as prior mean, a
   GP on the offsets measured by rounds < j) predicts the reference-scale R-seed mean at each
   pool point with its variance, hence its chance to land within the tolerance of t_ref
   (`chance_valid`); K distinct untried points, spread over those nearly as likely as the best
   (`choose_combinations`), are rerun at f_ref with R seeds.
   The offset depends on the parameters (the scale study; -0.77 correlation with e over the
   default runs' reruns), so the offsets measured in one round move the next round's choice
   only near where they were measured.
3. **Verdict** (`round_verdict`): valid = every reference seed ok and the R-seed mean within
   the tolerance of t_ref. Each rerun combination measures its offset (calibration mean -
   reference mean). The study has converged when enough distinct combinations are valid at
   f_ref; otherwise round j + 1 chooses again with the offsets measured so far.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree
from scipy.special import ndtr

from demcal.errors import DemcalError
from demcal.parameters import PARAMETERS, ParameterRanges
from demcal.tables import observable_matrix, table_observables
from demcal.validation import farthest_point, validation_table

FORMAT = "demcal-reference/1"
#: what the reference stage predicted of a combination before rerunning it
PREDICTION = (
    "predicted_reference_aor", "predicted_reference_std", "predicted_target_aor",
    "predicted_target_std", "p_valid",
)  # fmt: skip
#: rows at least this fraction as likely to hold as the best one are spread over first
SPREAD_FRACTION = 0.8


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


def chance_valid(mean, variance, measured: float, tolerance: float) -> np.ndarray:
    """P(|reference mean - measured| <= tolerance) for a reference mean ~ N(mean, variance)."""
    sd = np.sqrt(np.asarray(variance, dtype=float))
    miss = np.asarray(mean, dtype=float) - measured
    return ndtr((tolerance - miss) / sd) - ndtr((-tolerance - miss) / sd)


def choose_combinations(
    pool: pd.DataFrame,
    p_valid: np.ndarray,
    k: int,
    ranges: ParameterRanges,
    min_distance: float,
    exclude: pd.DataFrame | None = None,
    near_target: np.ndarray | None = None,
) -> pd.DataFrame:
    """K distinct pool rows likely to hold at the reference scale, spread over where they are
    likely. Of the rows whose `p_valid` is at least SPREAD_FRACTION of the best one's (and
    `near_target`, when given: a bool per row), greedy farthest-point selection from the best
    (`farthest_point`), so that the rerun combinations reach along the solution set instead of
    crowding one patch; when these give fewer than K, the most likely of the rest fill up.
    `near_target` matters while the offset is known only from the scale law: its uncertainty is
    then shared by every row and makes `p_valid` nearly flat, so the spread must keep to rows
    whose predicted mean is near the target. Distances are in the unit box of `ranges`; no row is
    taken within `min_distance` of `exclude` (combinations already run at the reference scale)
    or of a chosen row, nor one without a prediction."""
    unit = ranges.to_unit(pool[list(PARAMETERS)].to_numpy(dtype=float))
    p_valid = np.asarray(p_valid, dtype=float)
    allowed = np.isfinite(p_valid)
    if exclude is not None and len(exclude):
        taken = ranges.to_unit(exclude[list(PARAMETERS)].to_numpy(dtype=float))
        distance, _ = cKDTree(taken).query(unit, k=1)
        allowed &= distance >= min_distance
    order = np.flatnonzero(allowed)[np.argsort(-p_valid[allowed], kind="stable")]  # best first
    likely = order[p_valid[order] >= SPREAD_FRACTION * p_valid[order[0]]] if len(order) else order
    if near_target is not None:
        likely = likely[np.asarray(near_target, dtype=bool)[likely]]
    chosen = likely[farthest_point(unit[likely], k, min_distance)].tolist()
    for i in order:  # fill up with the most likely of the rest
        if len(chosen) == k:
            break
        distance = np.linalg.norm(unit[chosen] - unit[i], axis=1) if chosen else [np.inf]
        if i not in chosen and np.min(distance) >= min_distance:
            chosen.append(int(i))
    if len(chosen) < k:
        raise DemcalError(
            f"only {len(chosen)} distinct untried cheap-scale combinations for the "
            f"{k} reference-scale reruns of this round; run more calibration-scale samples"
        )
    result = pool.iloc[chosen].reset_index(drop=True)
    result.insert(0, "candidate", np.arange(len(result)))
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
    target=None,
) -> dict:
    """The round file: the reference-scale verdict of each combination, the offsets measured so
    far, whether enough distinct combinations hold at the reference scale, and the calibration
    target of the next round. With `drum_target` the round's table holds drum reruns too and a
    combination holds only when both tests are within the tolerance (`validation_table`).
    With a `target` (a TargetScale: the measurement belongs to a larger heap) a combination
    holds when its AoR there, continued from its seed means at both scales
    (`TargetScale.from_means`), is within the tolerance of the measurement."""
    _, summary = validation_table(
        candidates, table, measured_aor, tolerance, method="reference", drum_target=drum_target
    )
    if target is not None:
        judge_at_target(candidates, summary, target, measured_aor, tolerance)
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
                # the multi-fidelity model's prediction when it chose the combination
                **{k: _number(cand[k]) for k in PREDICTION if k in cand},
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
                **{k: row[k] for k in TARGET_FIELDS if k in row},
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
        **({} if target is None else {"target_scale": target.summary()}),
        "converged": converged,
        "next_calibration_target": None
        if converged or measured is None
        else measured_aor + measured,
    }


#: what a round adds per combination when it judges at a target scale
TARGET_FIELDS = ("target_aor_mean", "target_aor_sd", "target_abs_error")


def judge_at_target(candidates: pd.DataFrame, summary: dict, target, measured: float,
                    tolerance: float) -> None:  # fmt: skip
    """Re-judge a reference round's summary rows at the target scale (in place): each complete
    row's target AoR from its calibration- and reference-scale seed means and their seed
    errors, and `valid` when that lies within the tolerance (and the drum still holds, when
    the round reran it); n_valid and hit_rate follow."""
    for cand, row in zip(candidates.to_dict("records"), summary["rows"], strict=True):
        if row["n_failed"] or row["dem_aor_mean"] is None:
            row.update(dict.fromkeys(TARGET_FIELDS), valid=False)
            continue
        se_cal = _seed_error(cand["calibration_aor_std"], cand["calibration_replicates"])
        se_ref = _seed_error(row["dem_aor_std"], row["n_ok"])
        mean, sd = target.from_means(
            float(cand["calibration_aor_mean"]), se_cal, row["dem_aor_mean"], se_ref
        )
        error = abs(float(mean) - measured)
        drum_ok = "drum_abs_error" not in row or (
            not row["drum_n_failed"] and (row["drum_abs_error"] or math.inf) <= tolerance
        )
        row.update(target_aor_mean=float(mean), target_aor_sd=float(sd), target_abs_error=error)
        row["valid"] = bool(error <= tolerance and drum_ok)
    summary["n_valid"] = sum(row["valid"] for row in summary["rows"])
    summary["hit_rate"] = summary["n_valid"] / len(summary["rows"])
    summary["judged_at"] = target.summary()["target_scale"]


def _seed_error(std, n) -> float:
    """std / sqrt(n) of a seed mean; 0 when unknown (one seed)."""
    std = _number(std)
    return 0.0 if std is None or not n or int(n) < 2 else std / math.sqrt(int(n))


def _number(value) -> float | None:
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None
