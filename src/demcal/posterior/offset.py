"""`OffsetModel`: the scale-transfer offset(theta) = g_cal(theta) - g_ref(theta) (deg).

Prior mean: the scale law tan(AoR_f) = a + b / f. Given the cheap-scale AoR g_cal,

    g_ref(b) = atan(tan(g_cal) - b D),   D = 1/f_cal - 1/f_ref,
    offset_prior = g_cal - g_ref(b_mean).

b is uncertain (the scale study measured 1.47-4.73 for five parameter sets, docs/heap_test.md):
prior b ~ N(b_mean, b_std^2), defaults 3.1 and 0.8, the middle of that range and about half its
spread. The workflow passes its own instead: the config's reference.scale_slope as b_mean and
posterior.scale_slope_std as b_std (docs/posterior.md). Its std becomes the offset's prior std
by linearisation,

    s_prior(theta) = |d offset / d b| b_std = D / (1 + (tan g_cal - b_mean D)^2) b_std (rad->deg).

What the reference runs add: at the combinations run at both scales the measured offset is
(mean of the cheap runs) - (mean of the reference runs), variance s_cal^2/n_cal + s_ref^2/n_ref.
Their residuals r_k = measured_k - offset_prior(theta_k) are modelled as

    r(theta) = s_prior(theta) h(theta),   h ~ GP(0, Matern_{5/2}(length 0.3)), unit amplitude,

on the emulator's unit-box 'log' features, with fixed hyper-parameters (a dozen offsets cannot
fit them) and per-point noise var_k / s_prior(theta_k)^2. Scaling h by s_prior makes the GP's
amplitude the prior std at the point itself: far from every reference run the offset's std is
exactly the b-prior std, next to one it shrinks towards that run's measurement noise. With no
reference runs the model is the prior alone. scikit-learn's GaussianProcessRegressor (no
optimiser) does the algebra.
"""

from __future__ import annotations

import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import Matern

from demcal.posterior.emulator import features

B_MEAN = 3.1
B_STD = 0.8
LENGTH_SCALE = 0.3


class OffsetModel:
    """Offset (cheap minus reference AoR, deg) as a function of the parameters and g_cal."""

    def __init__(
        self,
        lo,
        hi,
        calibration_scale: float,
        reference_scale: float,
        b_mean: float = B_MEAN,
        b_std: float = B_STD,
        length_scale: float = LENGTH_SCALE,
        inputs: str = "log",
    ):
        self.lo, self.hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        self.d = 1.0 / calibration_scale - 1.0 / reference_scale
        self.b_mean, self.b_std = float(b_mean), float(b_std)
        self.length_scale, self.inputs = float(length_scale), inputs
        self.gp: GaussianProcessRegressor | None = None
        self.n_reference = 0

    def prior_mean(self, g_cal, b: float | None = None) -> np.ndarray:
        """offset_prior = g_cal - atan(tan(g_cal) - b D), deg."""
        b = self.b_mean if b is None else b
        g = np.radians(np.asarray(g_cal, dtype=float))
        return np.degrees(g - np.arctan(np.tan(g) - b * self.d))

    def prior_std(self, g_cal) -> np.ndarray:
        """|d offset / d b| b_std, deg (the b-uncertainty alone)."""
        t = np.tan(np.radians(np.asarray(g_cal, dtype=float))) - self.b_mean * self.d
        return np.degrees(self.d / (1.0 + t**2)) * self.b_std

    def fit(self, theta, g_cal, measured, variance) -> OffsetModel:
        """Condition on measured offsets at combinations theta (m, 4), whose cheap-scale mean
        AoR is g_cal (m,), with measurement variances (m,). m = 0 leaves the prior."""
        theta = np.asarray(theta, dtype=float).reshape(-1, len(self.lo))
        self.n_reference = len(theta)
        if self.n_reference == 0:
            self.gp = None
            return self
        scale = self.prior_std(g_cal)
        residual = (np.asarray(measured, float) - self.prior_mean(g_cal)) / scale
        kernel = Matern(self.length_scale, "fixed", nu=2.5)
        self.gp = GaussianProcessRegressor(
            kernel, alpha=np.asarray(variance, float) / scale**2, optimizer=None
        )
        self.gp.fit(features(theta, self.lo, self.hi, self.inputs), residual)
        return self

    def predict(self, theta, g_cal) -> tuple[np.ndarray, np.ndarray]:
        """Offset mean and std (deg) at parameters theta (n, 4) with cheap-scale AoR g_cal (n,)."""
        mean, scale = self.prior_mean(g_cal), self.prior_std(g_cal)
        if self.gp is None:
            return mean, scale
        h_mean, h_std = self.gp.predict(
            features(theta, self.lo, self.hi, self.inputs), return_std=True
        )
        return mean + scale * h_mean, scale * h_std

    def summary(self) -> dict:
        return {
            "law": "tan(AoR_f) = a + b / f",
            "b_mean": self.b_mean,
            "b_std": self.b_std,
            "length_scale": self.length_scale,
            "reference_combinations": self.n_reference,
        }
