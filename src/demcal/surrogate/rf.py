"""Random-forest surrogate: sklearn RandomForestRegressor on unit-scaled inputs, seeded.

The forest averages `n_trees` regression trees, AoR_hat(x) = (1/T) sum_t tree_t(x); the impurity
feature importances say which parameter moves the AoR most. Optionally the depth and leaf size
are chosen by k-fold cross-validation on the training split.
"""

from __future__ import annotations

import io
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import joblib
import numpy as np
from sklearn.ensemble import RandomForestRegressor
from sklearn.model_selection import GridSearchCV, KFold

from demcal.io import write_bytes_atomic
from demcal.parameters import PARAMETERS
from demcal.surrogate.dataset import Dataset, regression_metrics

FORMAT = "demcal-rf/1"
#: Hyperparameters tried by the optional cross-validation search.
CV_GRID = {"max_depth": [None, 12, 8], "min_samples_leaf": [1, 2, 4]}


@dataclass
class RFSurrogate:
    """A fitted forest; `predict` takes unit-scaled inputs (n, 4) and returns AoR in degrees."""

    forest: RandomForestRegressor
    threads: int = 1

    def predict(self, x_unit: np.ndarray) -> np.ndarray:
        """Mean over trees, summed in tree order for every point whatever `threads` is.

        sklearn's own n_jobs > 1 adds the trees' outputs in thread-arrival order, which changes
        the last bits from run to run; splitting the points over threads keeps results exact.
        """
        x = np.asarray(x_unit, dtype=np.float64)
        self.forest.set_params(n_jobs=1)
        if self.threads == 1 or len(x) < 1000:
            return self.forest.predict(x).astype(np.float64)
        parts = np.array_split(x, self.threads)
        with ThreadPoolExecutor(self.threads) as pool:  # tree traversal releases the GIL
            return np.concatenate(list(pool.map(self.forest.predict, parts))).astype(np.float64)

    def set_threads(self, threads: int) -> None:
        self.threads = threads

    def save(self, path, extra: dict | None = None) -> None:
        buffer = io.BytesIO()
        joblib.dump({"format": FORMAT, "forest": self.forest, **(extra or {})}, buffer)
        write_bytes_atomic(path, buffer.getvalue())


def load_rf(path) -> tuple[RFSurrogate, dict]:
    """Load a saved RF surrogate; returns the model and the saved dictionary (bounds etc.)."""
    saved = joblib.load(path)
    if not isinstance(saved, dict) or saved.get("format") != FORMAT:
        raise ValueError(f"{path}: not a {FORMAT} model file")
    return RFSurrogate(saved["forest"]), saved


def train_rf(
    data: Dataset,
    *,
    n_trees: int = 200,
    max_depth: int | None = None,
    min_samples_leaf: int = 1,
    seed: int = 0,
    threads: int = 1,
    cv_folds: int = 0,
) -> tuple[RFSurrogate, dict]:
    """Fit the forest on the training split; metrics on the held-out split.

    With `cv_folds` >= 2, max_depth and min_samples_leaf are first chosen by a seeded k-fold
    cross-validation on the training split (lowest mean MAE over CV_GRID); the held-out split
    stays untouched for the reported metrics.
    """
    start = time.perf_counter()
    forest = RandomForestRegressor(
        n_estimators=n_trees,
        max_depth=max_depth,
        min_samples_leaf=min_samples_leaf,
        random_state=seed,
        n_jobs=threads,
    )
    cv_table = None
    if cv_folds >= 2:
        search = GridSearchCV(
            forest,
            CV_GRID,
            scoring="neg_mean_absolute_error",
            cv=KFold(cv_folds, shuffle=True, random_state=seed),
        )
        search.fit(data.x_train, data.y_train)
        forest = search.best_estimator_
        max_depth, min_samples_leaf = forest.max_depth, forest.min_samples_leaf
        cv_table = [
            {**params, "cv_mae": float(-score)}
            for params, score in zip(
                search.cv_results_["params"], search.cv_results_["mean_test_score"], strict=True
            )
        ]
    else:
        forest.fit(data.x_train, data.y_train)
    model = RFSurrogate(forest, threads)
    pred = model.predict(data.x_test)
    metrics = {
        "method": "rf",
        **regression_metrics(data.y_test, pred),
        "n_trees": n_trees,
        "max_depth": max_depth,
        "min_samples_leaf": min_samples_leaf,
        "feature_importances": dict(
            zip(PARAMETERS, map(float, forest.feature_importances_), strict=True)
        ),
        "parity": {"true": data.y_test.tolist(), "predicted": pred.tolist()},
        "training_time": time.perf_counter() - start,
        "seed": seed,
        "cv_folds": cv_folds,
        "cv_search": cv_table,
    }
    return model, metrics
