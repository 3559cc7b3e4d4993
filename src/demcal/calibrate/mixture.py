"""The proposal of the next iteration: a Bayesian Gaussian mixture fitted to the weighted ensemble.

All mixture arithmetic happens in the scaled space u = (theta - lower) / (upper - lower) in
[0, 1]^d, so that parameters of different magnitude get comparable covariances.

Mixture density q(u) = sum_k pi_k N(u; m_k, C_k).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.special import logsumexp
from scipy.stats import multivariate_normal
from sklearn.exceptions import ConvergenceWarning
from sklearn.mixture import BayesianGaussianMixture

from demcal.errors import DemcalError
from demcal.parameters import PARAMETERS, ParameterRanges


@dataclass(frozen=True)
class Mixture:
    """Gaussian mixture in scaled space: weights (K,), means (K, d), covariances (K, d, d)."""

    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray
    converged: bool = True

    @property
    def n_components(self) -> int:
        return len(self.weights)

    def logpdf(self, unit_points: np.ndarray) -> np.ndarray:
        """log q(u) for points (n, d) of the scaled space."""
        unit_points = np.atleast_2d(np.asarray(unit_points, dtype=float))
        per_component = np.stack(
            [
                np.log(w) + multivariate_normal(m, c, allow_singular=True).logpdf(unit_points)
                for w, m, c in zip(self.weights, self.means, self.covariances, strict=True)
                if w > 0.0
            ]
        )
        return np.atleast_1d(logsumexp(per_component, axis=0))

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n independent points (n, d): a component by its weight, then its Gaussian."""
        component = rng.choice(self.n_components, size=n, p=self.weights / self.weights.sum())
        points = np.empty((n, self.means.shape[1]))
        for k in range(self.n_components):
            chosen = component == k
            if chosen.any():
                points[chosen] = rng.multivariate_normal(
                    self.means[k], self.covariances[k], size=int(chosen.sum()), method="eigh"
                )
        return points

    def to_dict(self, ranges: ParameterRanges) -> dict:
        """JSON form: weights, and means/covariances in scaled and in physical space.

        Physical: m_phys = lower + D m, C_phys = D C D with D = diag(upper - lower).
        """
        width = ranges.upper_array - ranges.lower_array
        return {
            "n_components": self.n_components,
            "converged": bool(self.converged),
            "parameters": list(PARAMETERS),
            "weights": self.weights.tolist(),
            "scaled": {"means": self.means.tolist(), "covariances": self.covariances.tolist()},
            "physical": {
                "means": ranges.from_unit(self.means).tolist(),
                "covariances": (self.covariances * np.outer(width, width)).tolist(),
            },
        }

    @classmethod
    def from_dict(cls, data: dict) -> Mixture:
        return cls(
            weights=np.asarray(data["weights"], dtype=float),
            means=np.asarray(data["scaled"]["means"], dtype=float),
            covariances=np.asarray(data["scaled"]["covariances"], dtype=float),
            converged=bool(data.get("converged", True)),
        )


def expand_ensemble(points: np.ndarray, weights: np.ndarray, factor: int = 10) -> np.ndarray:
    """Repeat sample i floor(factor * N * w_i) times: the weighted ensemble as plain points."""
    copies = np.floor(factor * len(weights) * np.asarray(weights, dtype=float)).astype(np.int64)
    return np.repeat(np.asarray(points, dtype=float), copies, axis=0)


def fit_mixture(
    unit_points: np.ndarray,
    weights: np.ndarray,
    max_components: int,
    seed: int,
    factor: int = 10,
) -> Mixture:
    """Fit ``BayesianGaussianMixture`` (full covariances, weight concentration prior 1/K).

    K = max_components, or round(N/10) (at least 1) when max_components is 0; never more than
    the number of expanded points.
    """
    n = len(weights)
    expanded = expand_ensemble(unit_points, weights, factor)
    if len(expanded) == 0:
        raise DemcalError("no sample has a posterior weight >= 1/(10 N): nothing to fit")
    k = max_components if max_components > 0 else max(1, round(n / 10))
    k = min(k, len(expanded))
    gmm = BayesianGaussianMixture(
        n_components=k,
        covariance_type="full",
        weight_concentration_prior=1.0 / k,
        max_iter=1000,
        random_state=seed,
    )
    with warnings.catch_warnings():
        # Heavily weighted ensembles are many copies of few points; k-means initialisation then
        # warns about duplicate points. Convergence is recorded in the state instead.
        warnings.simplefilter("ignore", ConvergenceWarning)
        gmm.fit(expanded)
    return Mixture(
        gmm.weights_.copy(), gmm.means_.copy(), gmm.covariances_.copy(), bool(gmm.converged_)
    )


def draw_inside(
    mixture: Mixture,
    n: int,
    seed: int,
    free: np.ndarray | None = None,
    max_rounds: int = 100,
) -> np.ndarray:
    """n points of the mixture strictly inside (0, 1) in every free coordinate, in draw order.

    Draws batches until n points fall inside; coordinates that are not free (zero-width ranges)
    are set to 0. After `max_rounds` batches without reaching n a DemcalError is raised: the
    mixture then has almost no mass inside the box, which signals a broken fit.
    """
    d = mixture.means.shape[1]
    free = np.ones(d, dtype=bool) if free is None else np.asarray(free, dtype=bool)
    rng = np.random.default_rng(seed)
    accepted: list[np.ndarray] = []
    have, drawn = 0, 0
    for _ in range(max_rounds):
        batch = mixture.sample(max(2 * (n - have), 64), rng)
        drawn += len(batch)
        inside = np.all((batch[:, free] > 0.0) & (batch[:, free] < 1.0), axis=1)
        accepted.append(batch[inside])
        have += int(inside.sum())
        if have >= n:
            points = np.concatenate(accepted)[:n]
            points[:, ~free] = 0.0
            return points
    raise DemcalError(
        f"the proposal mixture put only {have} of {drawn} draws strictly inside the parameter "
        f"bounds ({max_rounds} batches); cannot draw {n} samples"
    )
