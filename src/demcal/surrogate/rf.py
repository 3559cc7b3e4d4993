"""Random-forest surrogate: sklearn RandomForestRegressor on unit-scaled inputs, seeded.

The forest averages `n_trees` regression trees, AoR_hat(x) = (1/T) sum_t tree_t(x); the spread
of the trees' predictions (standard deviation over trees) is the RF's uncertainty: the trees
are fitted on different bootstrap samples, so they agree where many runs pin the AoR down and
disagree where few do. The impurity feature importances say which parameter moves the AoR
most. Optionally max depth and leaf size are chosen by the MAE on the validation part; the
test part is used only for the reported error.
"""

from __future__ import annotations

import io
import itertools
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import joblib
import numpy as np
from sklearn.ensemble import RandomForestRegressor

from demcal.io import write_bytes_atomic
from demcal.parameters import PARAMETERS
from demcal.surrogate.dataset import Dataset, regression_metrics
from demcal.surrogate.settings import RFSettings

FORMAT = "demcal-rf/2"
#: Hyperparameters tried by the optional search on the validation part (0 = unlimited depth).
SEARCH_GRID = {"max_depth": [0, 12, 8], "min_samples_leaf": [1, 2, 4]}
#: Points per block of the per-tree predictions (bounds their memory: trees x block floats).
TREE_BLOCK = 8192


@dataclass
class RFSurrogate:
    """A fitted forest; predictions take unit-scaled inputs (n, 4) and return AoR in degrees."""

    forest: RandomForestRegressor
    threads: int = 1
    support_unit: np.ndarray = field(default_factory=lambda: np.empty((0, 4)))

    def _split(self, function, x: np.ndarray):
        """Apply `function` to point blocks, on `threads` threads (tree traversal releases the
        GIL); every point's result is computed the same way whatever `threads` is."""
        self.forest.set_params(n_jobs=1)
        if self.threads == 1 or len(x) < 1000:
            return [function(x)]
        with ThreadPoolExecutor(self.threads) as pool:
            return list(pool.map(function, np.array_split(x, self.threads)))

    def predict(self, x_unit: np.ndarray) -> np.ndarray:
        """Mean over trees, summed in tree order for every point whatever `threads` is.

        sklearn's own n_jobs > 1 adds the trees' outputs in thread-arrival order, which changes
        the last bits from run to run; splitting the points over threads keeps results exact.
        """
        x = np.asarray(x_unit, dtype=np.float64)
        parts = self._split(self.forest.predict, x)
        return np.concatenate(parts).astype(np.float64)

    screen = predict

    def _tree_moments(self, x: np.ndarray) -> np.ndarray:
        x32 = np.ascontiguousarray(x, dtype=np.float32)
        out = np.empty((len(x32), 2))
        for start in range(0, len(x32), TREE_BLOCK):
            block = x32[start : start + TREE_BLOCK]
            preds = np.stack(
                [t.predict(block, check_input=False) for t in self.forest.estimators_]
            ).astype(np.float64)
            out[start : start + len(block), 0] = preds.mean(axis=0)
            out[start : start + len(block), 1] = preds.std(axis=0, ddof=1)
        return out

    def predict_with_std(self, x_unit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean and standard deviation (ddof 1) of the trees' predictions."""
        x = np.asarray(x_unit, dtype=np.float64).reshape(-1, 4)
        moments = np.concatenate(self._split(self._tree_moments, x))
        return moments[:, 0], moments[:, 1]

    def set_threads(self, threads: int) -> None:
        self.threads = threads

    def save(self, path, extra: dict | None = None) -> None:
        buffer = io.BytesIO()
        joblib.dump(
            {
                "format": FORMAT,
                "forest": self.forest,
                "support_unit": np.asarray(self.support_unit, dtype=np.float64),
                **(extra or {}),
            },
            buffer,
        )
        write_bytes_atomic(path, buffer.getvalue())


def load_rf(path) -> tuple[RFSurrogate, dict]:
    """Load a saved RF surrogate; returns the model and the saved dictionary (bounds etc.)."""
    saved = joblib.load(path)
    if not isinstance(saved, dict) or saved.get("format") != FORMAT:
        raise ValueError(f"{path}: not a {FORMAT} model file")
    return RFSurrogate(saved["forest"], 1, saved["support_unit"]), saved


def _forest(n_trees: int, max_depth: int, min_samples_leaf: int, seed: int, threads: int):
    return RandomForestRegressor(
        n_estimators=n_trees,
        max_depth=max_depth or None,
        min_samples_leaf=min_samples_leaf,
        random_state=seed,
        n_jobs=threads,
    )


def train_rf(
    data: Dataset, settings: RFSettings, *, seed: int = 0, threads: int = 1
) -> tuple[RFSurrogate, dict]:
    """Fit the forest on the training part; metrics on the test part.

    With `settings.search`, max depth and leaf size are the SEARCH_GRID pair with the lowest
    MAE on the validation part (first in grid order on ties).
    """
    start = time.perf_counter()
    max_depth, leaf = settings.max_depth, settings.min_samples_leaf
    search_table = None
    forest = None
    if settings.search and len(data.y_val):
        search_table, fitted = [], []
        for depth, min_leaf in itertools.product(*SEARCH_GRID.values()):
            candidate = _forest(settings.n_trees, depth, min_leaf, seed, threads)
            candidate.fit(data.x_train, data.y_train)
            model = RFSurrogate(candidate, threads)
            score = regression_metrics(data.y_val, model.predict(data.x_val))
            search_table.append(
                {
                    "max_depth": depth,
                    "min_samples_leaf": min_leaf,
                    "validation_mae": score["mae"],
                    "validation_rmse": score["rmse"],
                }
            )
            fitted.append(candidate)
        best = int(np.argmin([row["validation_mae"] for row in search_table]))
        forest = fitted[best]
        max_depth, leaf = search_table[best]["max_depth"], search_table[best]["min_samples_leaf"]
    else:
        forest = _forest(settings.n_trees, max_depth, leaf, seed, threads)
        forest.fit(data.x_train, data.y_train)
    model = RFSurrogate(forest, threads, np.asarray(data.x_train, dtype=np.float64))
    mean, std = model.predict_with_std(data.x_test)
    test = regression_metrics(data.y_test, mean)
    validation = regression_metrics(data.y_val, model.predict(data.x_val))
    metrics = {
        "method": "rf",
        "mae": test["mae"],
        "rmse": test["rmse"],
        "test_mae": test["mae"],
        "test_rmse": test["rmse"],
        "validation_mae": validation["mae"],
        "validation_rmse": validation["rmse"],
        "test_mean_std": float(np.mean(std)) if len(std) else None,
        "max_depth_used": max_depth,
        "min_samples_leaf_used": leaf,
        "feature_importances": dict(
            zip(PARAMETERS, map(float, forest.feature_importances_), strict=True)
        ),
        "parity": {"true": data.y_test.tolist(), "predicted": mean.tolist(), "std": std.tolist()},
        "training_time": time.perf_counter() - start,
        "seed": seed,
        "search_table": search_table,
        **settings.as_dict(),
    }
    return model, metrics
