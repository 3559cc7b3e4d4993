"""Replicate validation, the same for every method (GrainLearning, NN, RF, reference scale).

1. **Distinct candidates** (`select_distinct`): of points with an error (|predicted or
   measured AoR - target|) within the tolerance, greedy farthest-point selection in the unit box
   of the material's surrogate ranges, starting from the best point; every new point lies at
   least `min_distance` from the chosen ones (and from `exclude_unit`, points validated
   before). If fewer than K qualify, the tolerance is doubled until K do or every point is in
   the pool; the tolerance used is recorded.
2. **Replicate runs** (`validation_samples`): candidate c, replicate r -> run c * R + r with
   packing seed packing_seed + r.
3. **Verdict** (`validation_table`): a candidate is valid when EVERY replicate finished `ok`
   and the replicate mean is within the tolerance of the target. With a drum target (a heap +
   drum study) every replicate's heap AND drum run must be ok and both replicate means within
   the tolerance of their targets. The summary's keys mean the
   same for every method, so the comparison report can put them side by side.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS

FORMAT = "demcal-validation/1"
CANDIDATE_COLUMNS = ("candidate", *PARAMETERS)


def farthest_point(points: np.ndarray, k: int, min_distance: float = 0.0) -> list[int]:
    """Greedy farthest-point selection from row 0 of `points`; stops early when the next point
    would lie closer than `min_distance` to a chosen one."""
    if len(points) == 0 or k <= 0:
        return []
    chosen = [0]
    nearest = np.linalg.norm(points - points[0], axis=1)
    while len(chosen) < min(k, len(points)):
        j = int(np.argmax(nearest))
        if nearest[j] < min_distance or nearest[j] == 0.0:
            break
        chosen.append(j)
        nearest = np.minimum(nearest, np.linalg.norm(points - points[j], axis=1))
    return chosen


@dataclass(frozen=True)
class DistinctSelection:
    """Rows chosen by `select_distinct` (indices into its inputs) and how they were found."""

    rows: np.ndarray
    tolerance: float
    base_tolerance: float
    widenings: int
    eligible: int  # points within `tolerance` and away from excluded points
    distinct: bool  # False only when K points min_distance apart did not exist


def select_distinct(
    unit: np.ndarray,
    error: np.ndarray,
    k: int,
    tolerance: float,
    *,
    min_distance: float = 0.05,
    exclude_unit: np.ndarray | None = None,
    avoid: np.ndarray | None = None,
    widen_factor: float = 2.0,
    fill: bool = True,
) -> DistinctSelection:
    """K distinct points of `unit` (n, 4) with small `error` (n,), see the module docstring.

    `avoid` (bool per point) marks points that are not eligible (e.g. a likely DEM failure).
    With `fill`, a pool that cannot give K points min_distance apart is filled up in plain
    farthest-point order, so a fan-out of fixed size K keeps its size; without it fewer than K
    rows may come back.
    """
    unit = np.asarray(unit, dtype=float)
    error = np.asarray(error, dtype=float)
    eligible = np.isfinite(error)
    if avoid is not None:
        eligible &= ~np.asarray(avoid, dtype=bool)
    if exclude_unit is not None and len(exclude_unit):
        distance, _ = cKDTree(np.asarray(exclude_unit, dtype=float)).query(unit, k=1)
        eligible &= distance >= min_distance
    order = np.lexsort((np.arange(len(error)), np.where(np.isfinite(error), error, np.inf)))
    widened, widenings = float(tolerance), 0
    largest = float(np.max(error[eligible], initial=0.0))
    while True:
        pool = order[(eligible & (error <= widened))[order]]  # best first
        chosen = farthest_point(unit[pool], k, min_distance)
        if len(chosen) >= k or widened >= largest:
            break
        widened *= widen_factor
        widenings += 1
    distinct = len(chosen) >= k
    if not distinct and fill:
        if len(pool) < k:
            pool = order[np.isfinite(error)[order]]
        chosen = farthest_point(unit[pool], k, 0.0)
    return DistinctSelection(
        np.asarray(pool[chosen], dtype=np.int64),
        widened,
        float(tolerance),
        widenings,
        len(pool),
        distinct,
    )


def validation_samples(
    candidates: pd.DataFrame, replicates: int, packing_seed: int
) -> pd.DataFrame:
    """Sample file of the validation runs: candidate c, replicate r -> run c * R + r with packing
    seed packing_seed + r (K * R rows, a count known before the candidates are)."""
    rows = [
        {
            "run": c * replicates + r,
            **{p: float(candidate[p]) for p in PARAMETERS},
            "seed": packing_seed + r,
        }
        for c, (_, candidate) in enumerate(candidates.iterrows())
        for r in range(replicates)
    ]
    return pd.DataFrame(rows, columns=["run", *PARAMETERS, "seed"])


def read_candidates(path) -> pd.DataFrame:
    """Read a candidates CSV (columns `candidate`, the four parameters, optional others)."""
    try:
        frame = pd.read_csv(path)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise ConfigError(
            path, "candidates", str(path), f"a readable candidates CSV ({exc})"
        ) from exc
    missing = [c for c in CANDIDATE_COLUMNS if c not in frame.columns]
    if missing or len(frame) == 0:
        raise ConfigError(
            path,
            "candidates.columns",
            missing[:1] or "no rows",
            f"a non-empty CSV with columns {', '.join(CANDIDATE_COLUMNS)}",
        )
    return frame


def _finite_or_none(value):
    return None if isinstance(value, float) and not np.isfinite(value) else value


def _replicates(values: pd.Series, statuses: pd.Series, target: float) -> dict:
    """One test's replicates of a candidate: the values (4 decimals, empty where not ok), the
    statuses, ok and failed counts, mean, std (ddof 1, NaN below 2) and |mean - target|."""
    aor = values.to_numpy(dtype=float)
    ok = (statuses == "ok").to_numpy() & np.isfinite(aor)
    mean = float(aor[ok].mean()) if ok.any() else np.nan
    return {
        "replicates": ";".join(
            f"{angle:.4f}" if finished else "" for angle, finished in zip(aor, ok, strict=True)
        ),
        "statuses": ";".join(str(status) for status in statuses),
        "n_ok": int(ok.sum()),
        "n_failed": int((~ok).sum()),
        "mean": mean,
        "std": float(aor[ok].std(ddof=1)) if ok.sum() >= 2 else np.nan,
        "abs_error": abs(mean - target) if ok.any() else np.nan,
    }


def validation_table(
    candidates: pd.DataFrame,
    table: pd.DataFrame,
    target: float,
    tolerance: float,
    method: str,
    table_file: object = "<table>",
    drum_target: float | None = None,
) -> tuple[pd.DataFrame, dict]:
    """Per candidate: DEM AoR per replicate, mean, std, |mean - target|, valid; and a summary.

    `table` is the AoR table of `validation_samples(candidates, R, ...)` (K * R rows). With
    `drum_target` the table must hold the drum runs too: the drum columns (drum_aor_mean,
    drum_abs_error, ...) are added and `valid` needs both tests (the module docstring).
    """
    if drum_target is not None and "drum_status" not in table.columns:
        raise ConfigError(
            table_file,
            "columns",
            "no drum_status column",
            "the table of heap and drum runs when a drum target is given",
        )
    k = len(candidates)
    if len(table) == 0 or len(table) % k:
        raise ConfigError(
            table_file, "rows", len(table), f"a multiple of the {k} candidates (K x replicates)"
        )
    replicates = len(table) // k
    table = table.sort_values("run").reset_index(drop=True)
    owner = table["run"].to_numpy() // replicates
    expected = candidates[list(PARAMETERS)].to_numpy(dtype=float)[owner]
    if not np.allclose(
        table[list(PARAMETERS)].to_numpy(dtype=float), expected, rtol=1e-9, atol=1e-12
    ):
        raise ConfigError(
            table_file,
            "parameters",
            "rows differ from the candidates",
            "the AoR table of the sample file written with these candidates",
        )
    extra = [c for c in candidates.columns if c not in CANDIDATE_COLUMNS]
    rows = []
    for c, (_, candidate) in enumerate(candidates.iterrows()):
        runs = table[owner == c]
        heap = _replicates(runs["aor"], runs["status"], target)
        row = {
            "candidate": int(candidate["candidate"]),
            **{p: float(candidate[p]) for p in PARAMETERS},
            **{
                column: (
                    candidate[column].item()
                    if hasattr(candidate[column], "item")
                    else candidate[column]
                )
                for column in extra
            },
            "seeds": ";".join(str(int(seed)) for seed in runs["seed"]),
            "aor_replicates": heap["replicates"],
            "statuses": heap["statuses"],
            "n_ok": heap["n_ok"],
            "n_failed": heap["n_failed"],
            "dem_aor_mean": heap["mean"],
            "dem_aor_std": heap["std"],
            "abs_error": heap["abs_error"],
        }
        valid = heap["n_failed"] == 0 and heap["abs_error"] <= tolerance
        if drum_target is not None:
            drum = _replicates(runs["drum_aor"], runs["drum_status"], drum_target)
            row |= {
                f"drum_{key}": drum[name]
                for key, name in (
                    ("aor_replicates", "replicates"),
                    ("statuses", "statuses"),
                    ("n_failed", "n_failed"),
                    ("aor_mean", "mean"),
                    ("aor_std", "std"),
                    ("abs_error", "abs_error"),
                )
            }
            valid = valid and drum["n_failed"] == 0 and drum["abs_error"] <= tolerance
        row["valid"] = bool(valid)
        rows.append(row)
    frame = pd.DataFrame(rows)
    # DEM wall time of every run of the table: the heap's, and the drum's in a two-test study
    wall = pd.concat(
        [
            pd.to_numeric(table.get(column, pd.Series(dtype=float)), errors="coerce")
            for column in ("wall_time", "drum_wall_time")
        ]
    )
    complete = frame[frame["n_failed"] == 0]
    if drum_target is not None:
        complete = complete[complete["drum_n_failed"] == 0]
    errors = complete["abs_error"].dropna()
    spread = complete["dem_aor_std"].dropna()
    summary = {
        "format": FORMAT,
        "method": method,
        "target": float(target),
        "tolerance": float(tolerance),
        "n_candidates": k,
        "replicates": replicates,
        "n_valid": int(frame["valid"].sum()),
        "hit_rate": float(frame["valid"].mean()),
        # over candidates whose replicates all finished ok
        "best_abs_error": float(errors.min()) if len(errors) else None,
        "seed_spread": float(spread.mean()) if len(spread) else None,
        "dem_runs": len(table),
        "failed_runs": int(frame["n_failed"].sum()),
        **(
            {}
            if drum_target is None
            else {
                "observables": ["heap_aor", "drum_aor"],
                "drum_target": float(drum_target),
                "drum_failed_runs": int(frame["drum_n_failed"].sum()),
                "best_drum_abs_error": (
                    float(complete["drum_abs_error"].min()) if len(complete) else None
                ),
            }
        ),
        "wall_time_dem": float(wall.sum(skipna=True)),
        "rows": [{key: _finite_or_none(value) for key, value in row.items()} for row in rows],
    }
    return frame, summary
