"""Validation table: selected candidates joined with the DEM heap runs rerun on them.

Run r of the validation sample file belongs to candidate r // R (R replicates per candidate).
A candidate's DEM AoR is the mean over its ok replicates; it is valid when
|mean - target| <= tolerance. With no ok replicate it is invalid and its statuses are recorded.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS

CANDIDATE_COLUMNS = ("candidate", *PARAMETERS, "predicted_aor")


def read_candidates(path) -> pd.DataFrame:
    """Read a candidates CSV written by `demcal candidates`."""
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


def validation_table(
    candidates: pd.DataFrame,
    table: pd.DataFrame,
    target: float,
    tolerance: float,
    table_file: object = "<table>",
) -> tuple[pd.DataFrame, dict]:
    """Per-candidate DEM AoR per seed, mean, |mean - target|, valid; and a summary dict."""
    k = len(candidates)
    if len(table) == 0 or len(table) % k:
        raise ConfigError(
            table_file,
            "rows",
            len(table),
            f"a multiple of the {k} candidates (K x replicates rows)",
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
    seeds = sorted(table["seed"].unique())
    rows = []
    for c, cand in candidates.reset_index(drop=True).iterrows():
        runs = table[owner == c]
        ok = runs[(runs["status"] == "ok") & np.isfinite(runs["aor"].to_numpy(dtype=float))]
        mean = float(ok["aor"].mean()) if len(ok) else np.nan
        error = abs(mean - target) if len(ok) else np.nan
        row = {
            "candidate": int(cand["candidate"]),
            **{p: float(cand[p]) for p in PARAMETERS},
            "predicted_aor": float(cand["predicted_aor"]),
        }
        for seed in seeds:
            hit = runs[runs["seed"] == seed]
            row[f"aor_seed_{seed}"] = float(hit["aor"].iloc[0]) if len(hit) else np.nan
        row |= {
            "n_ok": len(ok),
            "n_failed": len(runs) - len(ok),
            "dem_aor_mean": mean,
            "abs_error": error,
            "valid": bool(len(ok) and error <= tolerance),
            "status": "ok"
            if len(ok) == len(runs)
            else ";".join(f"{s}" for s in runs["status"]) or "missing",
        }
        rows.append(row)
    frame = pd.DataFrame(rows)
    wall = pd.to_numeric(table.get("wall_time", pd.Series(dtype=float)), errors="coerce")
    errors = frame["abs_error"].dropna()
    methods = candidates["surrogate"].unique() if "surrogate" in candidates else []
    summary = {
        "method": str(methods[0]) if len(methods) == 1 else "unknown",
        "target": float(target),
        "tolerance": float(tolerance),
        "n_candidates": k,
        "replicates": replicates,
        "n_valid": int(frame["valid"].sum()),
        "hit_rate": float(frame["valid"].mean()),
        "best_abs_error": float(errors.min()) if len(errors) else None,
        "dem_runs": len(table),
        "failed_runs": int(sum(r["n_failed"] for r in rows)),
        "wall_time_dem": float(wall.sum(skipna=True)),
        "rows": [
            {
                key: (None if isinstance(v, float) and not np.isfinite(v) else v)
                for key, v in r.items()
            }
            for r in rows
        ],
    }
    return frame, summary
