"""The error model: a Gaussian likelihood per measured observable, the terms' log-likelihoods add.

Heap (measured at the reference scale f_ref, emulated at the cheap scale f_cal; a measurement
made at a larger target scale replaces g_ref and the model stds by the target's, target.py):

    y ~ N(g_ref(theta), sigma_meas^2 + sigma_seed_ref^2 / n_meas + s_cal(theta)^2 + s_off(theta)^2)
    g_ref(theta) = mu_cal(theta) - offset_mean(theta, mu_cal(theta))

- sigma_meas: the measurement's own uncertainty (material key measurements.heap_aor.uncertainty,
  default 0.5 deg);
- sigma_seed_ref: the packing-seed noise at the reference scale: the model's value is a random
  variable over packings and y is compared with its mean; divided by n_meas, the number of
  packings y is a mean of (1 for a real measurement, 3 in twin experiments);
- s_cal: the cheap-scale emulator's latent std (its own uncertainty, no seed noise);
- s_off: the offset model's std (b prior, shrunk near the reference runs).

A one-scale observable (the drum) has no offset: y ~ N(mu, sigma_meas^2 + sigma_seed^2 / n_meas
+ s^2). Every term is a `Term(name, value, predict)` with predict(theta) -> (mean, total
variance), so an analytic response serves as well as a GP (the toys in the tests).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from demcal.parameters import PARAMETERS

Predict = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Term:
    """One measured observable: name, measured value (deg), theta -> (mean, total variance)."""

    name: str
    value: float
    predict: Predict
    #: the constant variance parts, for the document (sigma_meas, sigma_seed, n_meas, ...)
    info: dict | None = None

    def mean(self, theta) -> np.ndarray:
        return self.predict(theta)[0]


def log_likelihood(terms: list[Term], theta) -> np.ndarray:
    """Sum over the terms of the Gaussian log density of each measured value, per point."""
    theta = np.atleast_2d(theta)
    total = np.zeros(len(theta))
    for term in terms:
        mean, var = term.predict(theta)
        total += -0.5 * ((term.value - mean) ** 2 / var + np.log(2.0 * np.pi * var))
    return total


def one_scale_term(
    name: str, value: float, response: Predict, sigma_meas: float, sigma_seed: float, n_meas=1
) -> Term:
    """An observable measured at the scale its response is for; `response` gives (mean, std)."""
    fixed = sigma_meas**2 + sigma_seed**2 / n_meas

    def predict(theta):
        mean, std = response(theta)
        return mean, fixed + std**2

    info = {"sigma_meas": sigma_meas, "sigma_seed": sigma_seed, "n_meas": n_meas}
    return Term(name, float(value), predict, info)


def heap_term(
    name: str,
    value: float,
    response: Predict,
    offset,
    sigma_meas: float,
    sigma_seed_ref: float,
    n_meas: int = 1,
    target=None,
) -> Term:
    """The heap at the reference scale: cheap-scale `response` (mean, std) minus the offset
    (`offset.predict(theta, g_cal) -> (mean, std)`, an OffsetModel); with a `target` (a
    TargetScale) at its scale instead, the reference seed noise standing for the target's."""
    fixed = sigma_meas**2 + sigma_seed_ref**2 / n_meas

    def predict(theta):
        mu_cal, s_cal = response(theta)
        off, s_off = offset.predict(theta, mu_cal)
        if target is None:
            return mu_cal - off, fixed + s_cal**2 + s_off**2
        g_t, s_t = target.predict(mu_cal, s_cal, mu_cal - off, s_off)
        return g_t, fixed + s_t**2

    info = {"sigma_meas": sigma_meas, "sigma_seed_ref": sigma_seed_ref, "n_meas": n_meas}
    return Term(name, float(value), predict, info)


def combination_keys(frame: pd.DataFrame) -> pd.Series:
    """A label per row naming its combination: the 4 parameters to 10 significant digits."""
    values = frame[list(PARAMETERS)].to_numpy(dtype=float)
    return pd.Series(
        ["|".join(f"{v:.10g}" for v in row) for row in values], index=frame.index, dtype=object
    )


def pooled_seed_std(frame: pd.DataFrame, column: str = "aor") -> tuple[float | None, int]:
    """The pooled within-combination std of `column` over combinations with >= 2 values,
    sqrt(sum (n_i - 1) s_i^2 / sum (n_i - 1)), and how many combinations it pools. None when
    fewer than 2 combinations have replicates (one combination's std is too rough to use)."""
    if len(frame) == 0:
        return None, 0
    groups = frame.groupby(combination_keys(frame))[column]
    n, var = groups.count(), groups.var(ddof=1)
    used = n >= 2
    if used.sum() < 2:
        return None, int(used.sum())
    dof = (n[used] - 1).sum()
    return float(np.sqrt(((n[used] - 1) * var[used]).sum() / dof)), int(used.sum())
