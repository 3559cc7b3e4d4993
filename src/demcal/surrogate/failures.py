"""Failure classifier: where in the parameter box do heap runs fail (timeout, unstable, error)?
In a two-test study a sample counts as failed when either its heap or its drum run failed.

A seeded random-forest classifier on unit-scaled inputs estimates P(fail | x) as the fraction of
trees voting "failed"; candidate selection skips grid points with P(fail) above a threshold, so
validation runs are not spent in regions where the DEM breaks down.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from sklearn.ensemble import RandomForestClassifier

from demcal.parameters import PARAMETERS, ParameterRanges
from demcal.tables import observable_matrix, table_observables


@dataclass(frozen=True)
class FailureModel:
    """P(fail | x) over unit inputs; `None` classifier when the tables hold one class only."""

    classifier: RandomForestClassifier | None
    n_rows: int
    n_failed: int

    def probability(self, x_unit: np.ndarray) -> np.ndarray:
        if self.classifier is None:
            return np.full(len(x_unit), 1.0 if self.n_failed else 0.0)
        column = list(self.classifier.classes_).index(1)
        return self.classifier.predict_proba(np.asarray(x_unit, dtype=float))[:, column]


def fit_failure_model(
    tables: list[pd.DataFrame], ranges: ParameterRanges, seed: int = 0, n_trees: int = 100
) -> FailureModel:
    """Fit on every row of the AoR tables: label 1 for a non-ok status or a missing AoR, of
    the heap or (in a two-test table) of the drum."""
    rows = pd.concat(tables, ignore_index=True)
    x = ranges.to_unit(rows[list(PARAMETERS)].to_numpy(dtype=float))
    failed = ~np.all(np.isfinite(observable_matrix(rows, table_observables(rows))), axis=1)
    labels = failed.astype(np.int64)
    if labels.min() == labels.max():
        return FailureModel(None, len(labels), int(labels.sum()))
    # balanced: failures are rare, and an unweighted forest would rarely vote for them
    classifier = RandomForestClassifier(
        n_estimators=n_trees, min_samples_leaf=2, class_weight="balanced", random_state=seed
    )
    classifier.fit(x, labels)
    return FailureModel(classifier, len(labels), int(labels.sum()))
