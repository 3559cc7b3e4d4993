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
   pool point with its variance; the K distinct untried points most likely to land within the
   tolerance of t_ref (`chance_valid`, `choose_combinations`) are rerun at f_ref with R seeds.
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
from scipy.special import ndtr

from demcal.calibrate.tables import observable_matrix, table_observables
from demcal.errors import DemcalError
from demcal.parameters import PARAMETERS, ParameterRanges
from demcal.validation import validation_table

FORMAT = "demcal-reference/1"
#: what the reference stage predicted of a combination before rerunning it
PREDICTION = ("predicted_reference_aor", "predicted_reference_std", "p_valid")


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
) -> pd.DataFrame:
    """The K pool rows most likely to hold at the reference scale (`p_valid`, one per row), best
    first, each at least `min_distance` (unit box of `ranges`) from the chosen ones and from
    `exclude` (combinations already run at the reference scale)."""
    unit = ranges.to_unit(pool[list(PARAMETERS)].to_numpy(dtype=float))
    taken = np.empty((0, len(PARAMETERS)))
    if exclude is not None and len(exclude):
        taken = ranges.to_unit(exclude[list(PARAMETERS)].to_numpy(dtype=float))
    p_valid = np.asarray(p_valid, dtype=float)
    chosen = []
    # stable: ties (e.g. p = 0 far from the target) keep the pool's order
    for i in np.argsort(-np.where(np.isfinite(p_valid), p_valid, -1.0), kind="stable"):
        if len(chosen) == k or not np.isfinite(p_valid[i]):
            break
        near = np.vstack([taken, unit[chosen]])
        if len(near) and np.min(np.linalg.norm(near - unit[i], axis=1)) < min_distance:
            continue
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
