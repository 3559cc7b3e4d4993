"""`ResponseGP`: a Gaussian-process emulator of one observable (an AoR, deg) at one scale.

It is fitted on individual DEM runs, one row per seed, so that the GP's white-noise term
estimates the packing-seed noise from the scatter of replicates and of nearby runs:

    k(x, x') = C * Matern_{5/2}(x, x'; one length scale per input) + s^2 [x = x']

with x the run's parameters mapped to the unit box of the prior and then through the surrogate
nets' 'log' feature map (`demcal.surrogate.features.input_features`), so that the small
frictions and Bond numbers, where the AoR changes fastest, are spread out as they are for the
nets. y is normalised (scikit-learn's `normalize_y`); `seed_noise` is s in degrees.

The GP models the residuals of a least-squares trend in those features (`TREND`, the
surrogates' `demcal.surrogate.trend`): the runs of a calibration cluster at the target, so a
constant prior mean would be the target itself, and every unexplored corner of the box would
then look like a solution with a large std. With the trend, far from the runs the emulator
reverts to the trend's slope (the AoR rises with mu_s, mu_r and Bo) and the residual GP's
amplitude, not to "about the target".

`predict` returns the *latent* predictive std: the uncertainty of the mean response that the
runs leave, without the seed noise. The likelihood adds the seed noise of the scale the
measurement is for as a separate term, so counting it here too would count it twice.
"""

from __future__ import annotations

import warnings

import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel
from threadpoolctl import threadpool_limits

from demcal.surrogate.features import input_features
from demcal.surrogate.trend import fit_trend, trend_value

#: Bounds of the fitted hyper-parameters, in normalised-y units and in feature (unit box) units.
#: A length scale up to 100 box widths lets an inert parameter be recognised as flat.
AMPLITUDE_BOUNDS = (1e-2, 1e2)
LENGTH_BOUNDS = (0.03, 100.0)
NOISE_BOUNDS = (1e-6, 1.0)
#: Prior mean of the GP: a least-squares trend in the features ('linear': 5 terms).
TREND = "linear"
#: Points per predict call: sklearn's predictive std builds an (n_train, n) matrix.
CHUNK = 8192


def features(theta: np.ndarray, lo: np.ndarray, hi: np.ndarray, inputs: str = "log"):
    """Parameters (n, 4) -> the GP's inputs: unit box of [lo, hi], then the nets' feature map."""
    width = np.where(hi > lo, hi - lo, 1.0)
    unit = (np.atleast_2d(np.asarray(theta, dtype=float)) - lo) / width
    return input_features(unit, inputs).astype(np.float64)


class ResponseGP:
    """GP emulator of one observable on the prior box [lo, hi] (arrays of 4)."""

    def __init__(
        self,
        lo,
        hi,
        inputs: str = "log",
        n_restarts: int = 1,
        random_state: int = 0,
        trend: str = TREND,
    ):
        self.lo = np.asarray(lo, dtype=float)
        self.hi = np.asarray(hi, dtype=float)
        self.inputs = inputs
        self.n_restarts = n_restarts
        self.random_state = random_state
        self.trend = trend
        self.coef: np.ndarray | None = None
        self.gp: GaussianProcessRegressor | None = None

    def _kernel(self):
        d = len(self.lo)
        return ConstantKernel(1.0, AMPLITUDE_BOUNDS) * Matern(
            np.full(d, 0.5), LENGTH_BOUNDS, nu=2.5
        ) + WhiteKernel(0.05, NOISE_BOUNDS)

    def fit(self, theta, y, kernel=None) -> ResponseGP:
        """Fit on runs (n, 4) -> y (n,). With `kernel` (a fitted `kernel_`), keep it fixed."""
        x = features(theta, self.lo, self.hi, self.inputs)
        y = np.asarray(y, dtype=float)
        self.coef = fit_trend(x, y, self.trend)
        gp = GaussianProcessRegressor(
            self._kernel() if kernel is None else kernel,
            normalize_y=True,
            n_restarts_optimizer=self.n_restarts,
            optimizer="fmin_l_bfgs_b" if kernel is None else None,
            random_state=self.random_state,
        )
        # a few hundred rows: one BLAS thread is fastest on the shared 2-core machine
        with threadpool_limits(1), warnings.catch_warnings():
            # a length scale at its upper bound is the expected answer for an inert parameter
            warnings.filterwarnings("ignore", "The optimal value found for dimension")
            self.gp = gp.fit(x, y - trend_value(x, self.trend, self.coef))
        return self

    @property
    def _scale(self) -> float:
        return float(np.ravel(self.gp._y_train_std)[0])

    @property
    def _white(self) -> float:
        return float(self.gp.kernel_.k2.noise_level)  # normalised units

    @property
    def seed_noise(self) -> float:
        """The fitted white-noise std (deg): the packing-seed noise of one run."""
        return float(np.sqrt(self._white) * self._scale)

    def hyperparameters(self) -> dict:
        """A summary for the posterior document: amplitude (deg), length scales, seed noise."""
        k = self.gp.kernel_
        return {
            "kernel": "C * Matern(nu=2.5, ARD) + White, on unit-box 'log' features, y normalised",
            "trend": self.trend,
            "amplitude": float(np.sqrt(k.k1.k1.constant_value) * self._scale),
            "length_scales": np.atleast_1d(k.k1.k2.length_scale).astype(float).tolist(),
            "seed_noise": self.seed_noise,
            "rows": int(self.gp.X_train_.shape[0]),
            "log_marginal_likelihood": float(self.gp.log_marginal_likelihood_value_),
        }

    def predict(self, theta) -> tuple[np.ndarray, np.ndarray]:
        """Mean (deg) and latent std (deg, the emulator's own uncertainty, no seed noise)."""
        x = features(theta, self.lo, self.hi, self.inputs)
        noise = self._white * self._scale**2
        means, stds = [], []
        with threadpool_limits(1):
            for start in range(0, len(x), CHUNK):
                m, s = self.gp.predict(x[start : start + CHUNK], return_std=True)
                means.append(m + trend_value(x[start : start + CHUNK], self.trend, self.coef))
                stds.append(np.sqrt(np.maximum(s**2 - noise, 0.0)))
        return np.concatenate(means), np.concatenate(stds)

    def holdout_mae(self, theta, y, groups, fraction: float = 0.2, seed: int = 0) -> dict:
        """MAE (deg) on a hold-out of `fraction` of the combinations (`groups`: a label per row,
        so that no seed of a held-out combination is in the fit). The fitted kernel is kept
        fixed (the hyper-parameters saw every row; the mean did not see the held-out ones).
        The MAE includes the held-out runs' own seed noise (about 0.8 seed_noise)."""
        theta, y, groups = np.asarray(theta, float), np.asarray(y, float), np.asarray(groups)
        labels = np.unique(groups)
        rng = np.random.default_rng(seed)
        n_out = max(1, int(round(fraction * len(labels))))
        if len(labels) < 5:
            return {"mae": None, "held_out_combinations": 0, "held_out_rows": 0}
        out = np.isin(groups, rng.choice(labels, n_out, replace=False))
        check = ResponseGP(
            self.lo, self.hi, self.inputs, random_state=self.random_state, trend=self.trend
        )
        check.fit(theta[~out], y[~out], kernel=self.gp.kernel_)
        mean, _ = check.predict(theta[out])
        return {
            "mae": float(np.mean(np.abs(mean - y[out]))),
            "held_out_combinations": n_out,
            "held_out_rows": int(out.sum()),
        }
