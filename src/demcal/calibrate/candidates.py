"""GrainLearning validation candidates and distinct hits, by the rule every method shares.

Of all ok runs of a study (every iteration), with error = |single-seed AoR - target|, the K best
*distinct* combinations are chosen by `demcal.validation.select_distinct`: greedy farthest-point
selection, best run first, distances in the unit box of the material's `surrogate_ranges` (the
surrogates' box, so "distinct" means the same for every method), the tolerance doubled until K
points `min_distance` apart exist, filled up in plain farthest-point order otherwise. Each
candidate is rerun with new packing seeds P, P+1, ... (`demcal.validation.validation_samples`);
the seed of the run that selected it is never reused, since that replicate would repeat the
selecting result and bias the replicate mean towards the target.

>>> import pandas as pd
>>> from demcal.parameters import ParameterRanges
>>> box = ParameterRanges((0.5, 0.0, 0.0, 0.0), (1.0, 1.0, 1.0, 1.0))
>>> runs = pd.DataFrame({"restitution": [0.6, 0.6, 0.9], "sliding_friction": [0.2, 0.21, 0.8],
...                      "rolling_friction": 0.5, "bond_number": 0.1})
>>> distinct_rows(runs, [0.1, 0.0, 0.5], box, tolerance=1.0, min_distance=0.05).tolist()
[1, 2]
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from demcal.errors import ConfigError, DemcalError
from demcal.parameters import PARAMETERS, ParameterRanges
from demcal.tables import all_ok
from demcal.validation import select_distinct, validation_samples

METHOD = "grainlearning"
CANDIDATES_FORMAT = "demcal-gl-candidates/1"


def study_runs(tables: Sequence[pd.DataFrame], study: str) -> pd.DataFrame:
    """All runs of a study: the tables (in iteration order) stacked, with `iteration` and
    `source` (e.g. "gl_default/iter_2/run_5") columns."""
    runs = pd.concat(
        [table.assign(iteration=k) for k, table in enumerate(tables)], ignore_index=True
    )
    runs["source"] = [
        f"{study}/iter_{int(iteration)}/run_{int(run)}"
        for iteration, run in zip(runs["iteration"], runs["run"], strict=True)
    ]
    return runs


def ranked_ok_runs(
    runs: pd.DataFrame, target: float, drum_target: float | None = None
) -> pd.DataFrame:
    """The ok runs with `abs_error` = |AoR - target|, best first (ties: iteration, run).

    With `drum_target` (a heap + drum study) a run is ok only when both of its tests are, and
    `abs_error` is the larger of |AoR - target| and |drum AoR - drum_target| (so "within the
    tolerance" means every observable is); `drum_abs_error` is the drum's alone."""
    if drum_target is None:
        ok = runs[runs["status"] == "ok"].copy()
        ok["abs_error"] = (ok["aor"] - target).abs()
    else:
        ok = runs[all_ok(runs)].copy()
        ok["drum_abs_error"] = (ok["drum_aor"] - drum_target).abs()
        ok["abs_error"] = np.maximum((ok["aor"] - target).abs(), ok["drum_abs_error"])
    return ok.sort_values(["abs_error", "iteration", "run"], kind="stable").reset_index(drop=True)


def distinct_rows(
    runs: pd.DataFrame,
    error: Sequence[float],
    box: ParameterRanges,
    tolerance: float,
    min_distance: float,
) -> np.ndarray:
    """Rows of `runs` with error <= tolerance that the distinctness rule keeps: greedy
    farthest-point from the best one, each at least `min_distance` (unit box of `box`) from
    those kept. No widening, no filling: the de-duplicated set of hits."""
    error = np.asarray(error, dtype=float)
    hits = np.flatnonzero(error <= tolerance)
    if len(hits) == 0:
        return hits
    unit = box.to_unit(runs[list(PARAMETERS)].to_numpy(dtype=float)[hits])
    selection = select_distinct(
        unit, error[hits], len(hits), tolerance, min_distance=min_distance, fill=False
    )
    return hits[np.sort(selection.rows)]


@dataclass(frozen=True)
class CandidateSelection:
    """The candidates CSV, the validation sample file and the JSON record of one selection."""

    candidates: pd.DataFrame
    samples: pd.DataFrame
    info: dict


def select_candidates(
    runs: pd.DataFrame,
    target: float,
    box: ParameterRanges,
    k: int,
    tolerance: float,
    min_distance: float,
    replicates: int,
    packing_seed: int,
    source: object = "<arguments>",
    seed_key: str = "packing_seed",
    drum_target: float | None = None,
) -> CandidateSelection:
    """K distinct validation candidates from a study's runs (`study_runs`), see the module doc.

    `box` is the material's surrogate_ranges. Raises DemcalError when the study has fewer than
    K ok runs with different parameters, and ConfigError(source, seed_key) when a new seed
    P..P+R-1 equals the seed of a selecting run. With `drum_target` (heap + drum) the error is
    the larger of the two (`ranked_ok_runs`) and the candidates carry `predicted_drum_aor`.
    """
    ranked = ranked_ok_runs(runs, target, drum_target)
    unit = box.to_unit(ranked[list(PARAMETERS)].to_numpy(dtype=float))
    selection = select_distinct(
        unit, ranked["abs_error"].to_numpy(), k, tolerance, min_distance=min_distance, fill=True
    )
    if len(selection.rows) < k:
        raise DemcalError(
            f"the study has {len(ranked)} ok runs ({len(selection.rows)} with different "
            f"parameters) of {len(runs)}: cannot pick {k} validation candidates; "
            "lower the number of candidates (grainlearning.validation_candidates)"
        )
    chosen = ranked.iloc[selection.rows].reset_index(drop=True)
    seeds = list(range(packing_seed, packing_seed + replicates))
    reused = sorted(set(seeds) & set(chosen["seed"].astype(int)))
    if reused:
        raise ConfigError(
            source,
            seed_key,
            packing_seed,
            f"seeds P..P+{replicates - 1} that differ from the seeds of the selecting runs "
            f"(seed {reused[0]} selected a candidate; a replicate with it would repeat that run)",
        )
    candidates = pd.DataFrame(
        {
            "candidate": np.arange(len(chosen)),
            **{p: chosen[p].to_numpy(dtype=float) for p in PARAMETERS},
            "predicted_aor": chosen["aor"].to_numpy(dtype=float),
            **(
                {}
                if drum_target is None
                else {"predicted_drum_aor": chosen["drum_aor"].to_numpy(dtype=float)}
            ),
            "tolerance_used": selection.tolerance,
            "source": chosen["source"].to_numpy(),
            "method": METHOD,
        }
    )
    samples = validation_samples(candidates, replicates, packing_seed)
    info = {
        "format": CANDIDATES_FORMAT,
        "method": METHOD,
        "target": float(target),
        **({} if drum_target is None else {"drum_target": float(drum_target)}),
        "k": int(k),
        "selected": len(candidates),
        "replicates": int(replicates),
        "packing_seed": int(packing_seed),
        "seeds": seeds,
        "min_distance": float(min_distance),
        "distance_box": box.as_dict(),
        "base_tolerance": selection.base_tolerance,
        "tolerance_used": selection.tolerance,
        "widenings": selection.widenings,
        "pool_size": selection.eligible,
        "distinct": selection.distinct,
        "dem_runs": len(runs),
        "ok_runs": len(ranked),
        "candidates": [
            {
                "candidate": int(candidate),
                "source": str(row["source"]),
                "seed": int(row["seed"]),
                "predicted_aor": float(row["aor"]),
                **({} if drum_target is None else {"predicted_drum_aor": float(row["drum_aor"])}),
                "abs_error": float(row["abs_error"]),
            }
            for candidate, row in chosen.iterrows()
        ],
    }
    return CandidateSelection(candidates, samples, info)
