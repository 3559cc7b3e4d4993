"""Distinct candidates from a grid evaluation, and the validation sample file.

A grid point is a candidate when |AoR_hat - target| <= tol. Of the candidates, K distinct ones
are chosen by greedy farthest-point selection in the unit box: start from the best candidate,
then repeatedly add the one maximising min_j ||u - u_j|| over those already chosen, as long as
that distance is at least `min_distance`. Points closer than `min_distance` to already validated
points (active learning), or flagged by the failure classifier, are not eligible. If fewer
than K can be chosen, the tolerance is
multiplied by `widen_factor` and the selection repeated; the tolerance used is recorded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from demcal.parameters import PARAMETERS, ParameterRanges
from demcal.surrogate.grid import GridResult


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
class Selection:
    """K chosen candidates (unit coordinates, predictions) and how they were found."""

    unit: np.ndarray
    predicted: np.ndarray
    tolerance: float
    base_tolerance: float
    widenings: int
    eligible: int  # kept grid points within `tolerance` and away from excluded points
    distinct: bool  # False only when K points at least min_distance apart did not exist

    def frame(self, ranges: ParameterRanges, method: str) -> pd.DataFrame:
        """The candidates CSV: candidate, the 4 parameters, predicted AoR, tolerance used."""
        values = ranges.from_unit(self.unit)
        frame = pd.DataFrame(values, columns=list(PARAMETERS))
        frame.insert(0, "candidate", np.arange(len(frame)))
        frame["predicted_aor"] = self.predicted
        frame["tolerance_used"] = self.tolerance
        frame["surrogate"] = method
        return frame


def select_candidates(
    grid: GridResult,
    k: int,
    tolerance: float,
    *,
    exclude_unit: np.ndarray | None = None,
    min_distance: float = 0.05,
    widen_factor: float = 2.0,
    avoid: np.ndarray | None = None,
) -> Selection:
    """Choose K distinct candidates within the (widened if needed) tolerance.

    `avoid` (bool per kept grid point, e.g. a likely DEM failure) marks points not eligible.
    """
    points, error = grid.points(), grid.error
    eligible_mask = np.ones(len(points), dtype=bool) if avoid is None else ~np.asarray(avoid)
    if exclude_unit is not None and len(exclude_unit):
        distance, _ = cKDTree(np.asarray(exclude_unit, dtype=float)).query(points, k=1)
        eligible_mask &= distance >= min_distance
    tol, widenings = float(tolerance), 0
    while True:
        pool = np.flatnonzero(eligible_mask & (error <= tol))
        chosen = farthest_point(points[pool], k, min_distance)
        everything = tol >= float(error.max(initial=0.0))
        if len(chosen) >= k or everything:
            break
        tol *= widen_factor
        widenings += 1
    distinct = len(chosen) >= k
    if not distinct:
        # the kept points cannot give K points min_distance apart: fill up by plain
        # farthest-point order (if need be ignoring the exclusion) so the validation
        # fan-out keeps its fixed size K * replicates
        if len(pool) < k:
            pool = np.arange(len(points))
        chosen = farthest_point(points[pool], k, 0.0)
    rows = pool[chosen]
    return Selection(
        points[rows], grid.predicted[rows], tol, float(tolerance), widenings, len(pool), distinct
    )


def validation_samples(
    candidates: pd.DataFrame, replicates: int, packing_seed: int
) -> pd.DataFrame:
    """Sample file of the validation runs: candidate c, replicate r -> run c * R + r with packing
    seed packing_seed + r (K * R rows, a count known before the grid is evaluated)."""
    rows = []
    for c, cand in candidates.iterrows():
        for r in range(replicates):
            rows.append(
                {
                    "run": int(c) * replicates + r,
                    **{p: cand[p] for p in PARAMETERS},
                    "seed": packing_seed + r,
                }
            )
    return pd.DataFrame(rows, columns=["run", *PARAMETERS, "seed"])
