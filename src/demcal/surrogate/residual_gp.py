"""Gaussian-process correction of the NN's residuals (`nn_uncertainty: residual_gp`).

The NN ensemble's members are trained on the same rows; between and beyond them they can agree
and still be wrong by degrees, and next to a lone training row the row's own seed noise (0.7-0.8
deg at f = 8) is all the evidence there is. A GP on the residuals y - m_NN of the training rows,

    k(x, x') = C exp(-|x - x'|^2 / (2 l^2)) + seed_noise^2 [x = x'],

says both what the NN misses locally (its mean) and how sure that is: its latent variance (the
predictive variance without the noise term) is C far from every row, about seed_noise^2 / n
next to n rows, so it is small only where several rows pin the AoR down.

The training rows' own residuals look like seed noise (the nets fit them), so they cannot tell
how wrong the NN is *between* rows: C and l are chosen on the validation part instead, as the
pair on a log grid (`AMPLITUDES` x var(validation residuals), `LENGTHS`) that maximises the
Gaussian log likelihood of the validation residuals under the GP's predictions (mean and latent
variance + seed_noise^2). The noise is the configured seed noise. scikit-learn's
`GaussianProcessRegressor` with fixed hyperparameters does the algebra.

The NN file stores the fitted hyperparameters, the rows and their residuals; loading rebuilds the
GP without refitting (`optimizer=None`), so the same file gives the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
from threadpoolctl import threadpool_limits

#: Factors of var(validation residuals) tried for C, and the length scales l (unit box).
AMPLITUDES = np.geomspace(0.03, 3.0, 9)
LENGTHS = np.geomspace(0.03, 1.0, 11)
#: The smallest noise variance (deg^2), for a seed noise of 0.
MIN_NOISE = 1e-6


# The matrices are at most a few hundred rows: one BLAS thread (more threads on a loaded 2-core
# machine make the fit of the hyperparameter grid 13x slower, 14 s against 1.1 s).


def _gp(amplitude: float, length: float, noise: float, x, residual) -> GaussianProcessRegressor:
    kernel = ConstantKernel(amplitude, "fixed") * RBF(length, "fixed") + WhiteKernel(noise, "fixed")
    with threadpool_limits(1):
        return GaussianProcessRegressor(kernel, optimizer=None).fit(x, residual)


def _latent(gp: GaussianProcessRegressor, x, noise: float) -> tuple[np.ndarray, np.ndarray]:
    with threadpool_limits(1):
        mean, std = gp.predict(np.asarray(x, dtype=float), return_std=True)
    return mean, np.maximum(std**2 - noise, 0.0)


@dataclass
class ResidualGP:
    """A residual GP: amplitude C (deg^2), length scale l, noise variance and its rows."""

    amplitude: float
    length: float
    noise: float
    x: np.ndarray
    residual: np.ndarray

    def __post_init__(self) -> None:
        self._gp = _gp(self.amplitude, self.length, self.noise, self.x, self.residual)

    @classmethod
    def fit(
        cls,
        x: np.ndarray,
        residual: np.ndarray,
        x_val: np.ndarray,
        residual_val: np.ndarray,
        seed_noise: float,
    ) -> ResidualGP:
        """C and l with the highest validation log likelihood (module docstring)."""
        x, residual = np.asarray(x, dtype=float), np.asarray(residual, dtype=float)
        residual_val = np.asarray(residual_val, dtype=float)
        noise = max(seed_noise**2, MIN_NOISE)
        scale = max(float(np.mean(residual_val**2)), noise)
        best, best_score = None, -np.inf
        for amplitude in AMPLITUDES * scale:
            for length in LENGTHS:
                mean, latent = _latent(_gp(amplitude, length, noise, x, residual), x_val, noise)
                variance = latent + noise
                score = -np.sum(np.log(variance) + (residual_val - mean) ** 2 / variance)
                if score > best_score:  # ties: the first, smallest C and l
                    best, best_score = (float(amplitude), float(length)), score
        return cls(best[0], best[1], noise, x, residual)

    def predict(self, x_unit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean residual and latent standard deviation (without the noise)."""
        mean, latent = _latent(self._gp, x_unit, self.noise)
        return mean, np.sqrt(latent)

    def as_dict(self) -> dict:
        return {
            "amplitude": self.amplitude,
            "length": self.length,
            "noise": self.noise,
            "x": self.x.tolist(),
            "residual": self.residual.tolist(),
        }

    def summary(self) -> dict:
        """The hyperparameters and the number of rows (for the metrics file)."""
        return {
            "amplitude": self.amplitude,
            "length": self.length,
            "noise": self.noise,
            "rows": len(self.residual),
        }

    @classmethod
    def from_dict(cls, saved: dict) -> ResidualGP:
        return cls(
            float(saved["amplitude"]),
            float(saved["length"]),
            float(saved["noise"]),
            np.asarray(saved["x"], dtype=float),
            np.asarray(saved["residual"], dtype=float),
        )
