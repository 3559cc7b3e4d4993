"""Random-forest surrogate: sklearn RandomForestRegressor on unit-scaled inputs, seeded.

AoR_hat(x) = trend(x) + (1/T) sum_t tree_t(x): a least-squares polynomial trend (`rf_trend`:
none, linear, or quadratic = all 15 monomials of degree <= 2 of the 4 unit inputs) and a forest
of T regression trees fitted to the residuals y - trend(x). A forest alone is piecewise
constant: where the AoR is steep (sliding friction near 0) it averages runs across the slope and
is biased by several degrees exactly where the target ridge runs; the trend carries the slope,
the forest the rest. A test checks this on a synthetic steep response
(`test_the_trend_removes_the_forest_bias_on_a_steep_response` in
`tests/surrogate/test_surrogate_models.py`); no study in the repository measures it on heap
data. The spread of the trees'
predictions (standard deviation over trees) is the RF's uncertainty: the trees are fitted on
different bootstrap samples, so they agree where many runs pin the AoR down and disagree where
few do. `feature_importances` are permutation importances of the whole model on the test part
(mean increase of the MAE when one parameter's column is shuffled, 5 seeded shuffles), so they
say which parameter moves the AoR even when the trend carries most of it. Optionally max depth
and leaf size are chosen by the MAE on the validation part; the test part is used only for the
reported error.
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
from demcal.surrogate.trend import fit_trend, trend_features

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
    trend: str = "none"
    trend_coef: np.ndarray = field(default_factory=lambda: np.zeros(1))

    def trend_value(self, x: np.ndarray) -> np.ndarray:
        return trend_features(x, self.trend) @ self.trend_coef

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
        x = np.asarray(x_unit, dtype=np.float64).reshape(-1, 4)
        parts = self._split(self.forest.predict, x)
        return np.concatenate(parts).astype(np.float64) + self.trend_value(x)

    screen = predict

    def _tree_moments(self, x: np.ndarray) -> np.ndarray:
        x32 = np.ascontiguousarray(x, dtype=np.float32)
        moments = np.empty((len(x32), 2))
        for start in range(0, len(x32), TREE_BLOCK):
            block = x32[start : start + TREE_BLOCK]
            per_tree = np.stack(
                [tree.predict(block, check_input=False) for tree in self.forest.estimators_]
            ).astype(np.float64)
            moments[start : start + len(block), 0] = per_tree.mean(axis=0)
            moments[start : start + len(block), 1] = per_tree.std(axis=0, ddof=1)
        return moments

    def predict_with_std(self, x_unit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean and standard deviation (ddof 1) of the trees' predictions."""
        x = np.asarray(x_unit, dtype=np.float64).reshape(-1, 4)
        moments = np.concatenate(self._split(self._tree_moments, x))
        return moments[:, 0] + self.trend_value(x), moments[:, 1]

    def set_threads(self, threads: int) -> None:
        self.threads = threads

    def save(self, path, extra: dict | None = None) -> None:
        buffer = io.BytesIO()
        joblib.dump(
            {
                "format": FORMAT,
                "forest": self.forest,
                "support_unit": np.asarray(self.support_unit, dtype=np.float64),
                "trend": self.trend,
                "trend_coef": np.asarray(self.trend_coef, dtype=np.float64),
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
    model = RFSurrogate(
        saved["forest"], 1, saved["support_unit"], saved["trend"], saved["trend_coef"]
    )
    return model, saved


def permutation_importances(model, x: np.ndarray, y: np.ndarray, seed: int, repeats: int = 5):
    """Mean increase of the MAE (deg) when one parameter's column of x is shuffled."""
    if len(y) < 2:
        return dict.fromkeys(PARAMETERS, None)
    rng = np.random.default_rng(seed)
    base = np.mean(np.abs(model.predict(x) - y))
    importances = {}
    for column, name in enumerate(PARAMETERS):
        increase = []
        for _ in range(repeats):
            shuffled = np.array(x, dtype=np.float64, copy=True)
            shuffled[:, column] = rng.permutation(shuffled[:, column])
            increase.append(np.mean(np.abs(model.predict(shuffled) - y)) - base)
        importances[name] = float(np.mean(increase))
    return importances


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
    coef = fit_trend(data.x_train, data.y_train, settings.trend)
    residual = data.y_train - trend_features(data.x_train, settings.trend) @ coef

    def model_of(forest: RandomForestRegressor) -> RFSurrogate:
        support = np.asarray(data.x_train, dtype=np.float64)
        return RFSurrogate(forest, threads, support, settings.trend, coef)

    search_table = None
    forest = None
    if settings.search and len(data.y_val):
        search_table, fitted = [], []
        for depth, min_leaf in itertools.product(*SEARCH_GRID.values()):
            candidate = _forest(settings.n_trees, depth, min_leaf, seed, threads)
            candidate.fit(data.x_train, residual)
            model = model_of(candidate)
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
        forest.fit(data.x_train, residual)
    model = model_of(forest)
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
        "feature_importances": permutation_importances(model, data.x_test, data.y_test, seed),
        "forest_feature_importances": dict(
            zip(PARAMETERS, map(float, forest.feature_importances_), strict=True)
        ),
        "trend_coefficients": coef.tolist(),
        "parity": {"true": data.y_test.tolist(), "predicted": mean.tolist(), "std": std.tolist()},
        "training_time": time.perf_counter() - start,
        "seed": seed,
        "search_table": search_table,
        **settings.as_dict(),
    }
    return model, metrics
