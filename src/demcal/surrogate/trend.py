"""A least-squares polynomial trend in the unit-scaled parameters, shared by both surrogates.

Both models fit the residuals y - trend(x) instead of the AoR itself: the trend carries the
broad slope of the response (the AoR rises steeply with Bo and mu_r), so that the forest (piecewise
constant) and the MLP (which extrapolates freely between sparse rows) only model what the
polynomial misses. 'quadratic' has 15 terms, 'linear' 5, 'none' only the intercept.
"""

from __future__ import annotations

import numpy as np


def trend_features(x_unit: np.ndarray, trend: str) -> np.ndarray:
    """Design matrix of the trend: 1, x_i (linear), and x_i x_j for i <= j (quadratic)."""
    x = np.asarray(x_unit, dtype=np.float64).reshape(-1, 4)
    columns = [np.ones(len(x))]
    if trend in ("linear", "quadratic"):
        columns += [x[:, i] for i in range(4)]
    if trend == "quadratic":
        columns += [x[:, i] * x[:, j] for i in range(4) for j in range(i, 4)]
    return np.stack(columns, axis=1)


def fit_trend(x_unit: np.ndarray, y: np.ndarray, trend: str) -> np.ndarray:
    """Least-squares coefficients of the trend (a tiny ridge keeps them defined when the
    training part is smaller than the number of terms)."""
    design = trend_features(x_unit, trend)
    ridge = 1e-6 * len(y) * np.eye(design.shape[1])
    ridge[0, 0] = 0.0  # the intercept is not shrunk
    return np.linalg.solve(design.T @ design + ridge, design.T @ np.asarray(y, dtype=float))


def trend_value(x_unit: np.ndarray, trend: str, coef: np.ndarray) -> np.ndarray:
    """The fitted trend at unit-scaled points."""
    return trend_features(x_unit, trend) @ np.asarray(coef, dtype=np.float64)
