"""Importance sampling of the posterior over the whole prior box.

The proposal is the prior itself: scrambled Sobol points of the unit cube mapped through each
parameter's inverse CDF (`demcal.materials.priors.Prior.from_unit`: uniform on the box [lo, hi]
unless the material gives a prior; a fixed parameter is a constant column, a normal or
log-normal is truncated to its range), so the points are prior draws and each point's weight
is its likelihood. Why not MCMC (emcee): the posterior of one AoR is a
ridge that spans the box, often with several branches; a chain has to find and cross between
them, and its R-hat says little about a branch it never found. Points over the whole box cover
every branch at once, and the emulator is cheap (2^17 points in about a second).

Diagnostics: the effective sample size ESS = (sum w)^2 / sum w^2; and a second, independent
scramble of the same size: the largest difference of any interval end (5, 25, 75, 95 %) between
the two, as a fraction of the box width (`mc_error_fraction`). The reported numbers pool both
scrambles (a Sobol set is balanced only at powers of 2, and each scramble is one). When the ESS
is below `min_ess` both sequences are continued to twice the points, up to `max_points` each.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from scipy.special import logsumexp
from scipy.stats import qmc

from demcal.materials.priors import ParameterPrior, Prior
from demcal.stats import weighted_quantiles

QUANTILES = (0.05, 0.25, 0.50, 0.75, 0.95)
#: interval ends compared between the two scrambles
ENDS = (0.05, 0.25, 0.75, 0.95)
MIN_ESS = 500
MAX_POINTS = 2**20
N_DRAWS = 4000


@dataclass
class Posterior:
    """Weighted points of the box and what follows from them (arrays in PARAMETERS order)."""

    points: np.ndarray  # (n, d)
    weights: np.ndarray  # (n,), sum 1
    log_likelihood: np.ndarray  # (n,)
    quantiles: np.ndarray  # (len(QUANTILES), d)
    correlation: np.ndarray  # (d, d)
    draws: np.ndarray  # (N_DRAWS, d), resampled
    ess: float
    n_points: int  # per scramble
    mc_error_fraction: float
    seconds: float
    history: list = field(default_factory=list)


def normalised_weights(log_w: np.ndarray) -> np.ndarray:
    """exp(log_w) / sum, computed stably (a likelihood of -1e4 everywhere is fine)."""
    return np.exp(log_w - logsumexp(log_w))


def ess(weights: np.ndarray) -> float:
    return float(weights.sum() ** 2 / np.sum(weights**2))


def weighted_ranks(points: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Each column mapped to its weighted mid-rank in (0, 1): the weighted marginal CDF at the
    point, less half the point's own weight. A constant column (a fixed parameter) has every
    rank 0.5, so it correlates with nothing."""
    points = np.asarray(points, dtype=float)
    w = np.asarray(weights, dtype=float) / np.sum(weights)
    ranks = np.empty_like(points)
    for j in range(points.shape[1]):
        if np.ptp(points[:, j]) == 0.0:
            ranks[:, j] = 0.5
            continue
        order = np.argsort(points[:, j], kind="stable")
        ranks[order, j] = np.cumsum(w[order]) - 0.5 * w[order]
    return ranks


def weighted_rank_correlation(points: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Weighted Spearman correlation: the weighted Pearson correlation of the weighted ranks.
    A monotone but curved ridge (mu_s falling as Bo rises, then levelling off) shows in it
    as strongly as a straight one; Pearson's r saw -0.38 to -0.49 of limestone's -0.60 to -0.83."""
    return weighted_correlation(weighted_ranks(points, weights), weights)


def weighted_correlation(points: np.ndarray, weights: np.ndarray) -> np.ndarray:
    cov = np.cov(points, rowvar=False, aweights=weights)
    sd = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.nan_to_num(cov / np.outer(sd, sd))
    # a parameter pinned to one value (a zero-width range, a fixed prior) has no correlation,
    # even where rounding leaves its variance a hair above 0
    constant = np.ptp(points, axis=0) == 0.0
    r[constant, :] = 0.0
    r[:, constant] = 0.0
    return r


def systematic_resample(weights: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of n draws: one uniform offset, n evenly spaced positions on the weights' CDF."""
    positions = (rng.random() + np.arange(n)) / n
    cdf = np.cumsum(weights)
    return np.minimum(np.searchsorted(cdf, positions * cdf[-1]), len(weights) - 1)


def importance_sample(
    log_likelihood: Callable[[np.ndarray], np.ndarray],
    lo,
    hi,
    n_points: int = 2**17,
    seed: int = 0,
    n_draws: int = N_DRAWS,
    min_ess: float = MIN_ESS,
    max_points: int = MAX_POINTS,
    priors: Mapping[str, ParameterPrior] | None = None,
) -> Posterior:
    """Posterior of the prior on [lo, hi] times exp(log_likelihood(theta (n, d))); the prior is
    uniform, or the material's `priors` (parameter -> ParameterPrior) truncated to the box."""
    start = time.perf_counter()
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    width = np.where(hi > lo, hi - lo, 1.0)
    prior = Prior.over(lo, hi, priors) if priors else None

    def to_box(u: np.ndarray) -> np.ndarray:
        return lo + u * (hi - lo) if prior is None else prior.from_unit(u)

    m = int(np.ceil(np.log2(n_points)))
    seeds = np.random.SeedSequence(seed).spawn(3)
    engines = [qmc.Sobol(len(lo), scramble=True, rng=np.random.default_rng(s)) for s in seeds[:2]]
    sets = [[np.empty((0, len(lo))), np.empty(0)] for _ in engines]
    history = []
    while True:
        for engine, held in zip(engines, sets, strict=True):
            # first 2^m points, then each pass as many again: the set doubles and stays a
            # power of 2, where a Sobol sequence is balanced
            k = m if len(held[1]) == 0 else int(np.log2(len(held[1])))
            new = to_box(engine.random_base2(k))
            held[0] = np.vstack([held[0], new])
            held[1] = np.concatenate([held[1], log_likelihood(new)])
        points = np.vstack([s[0] for s in sets])
        log_w = np.concatenate([s[1] for s in sets])
        weights = normalised_weights(log_w)
        n_each = len(sets[0][1])
        history.append({"n_points": n_each, "ess": ess(weights)})
        if history[-1]["ess"] >= min_ess or 2 * n_each > max_points:
            break
    ends = [weighted_quantiles(p, normalised_weights(lw), ENDS) for p, lw in sets]
    mc_error = float(np.max(np.abs(ends[0] - ends[1]) / width))
    rng = np.random.default_rng(seeds[2])
    draws = points[systematic_resample(weights, n_draws, rng)]
    return Posterior(
        points=points,
        weights=weights,
        log_likelihood=log_w,
        quantiles=weighted_quantiles(points, weights, QUANTILES),
        correlation=weighted_rank_correlation(points, weights),
        draws=draws,
        ess=history[-1]["ess"],
        n_points=n_each,
        mc_error_fraction=mc_error,
        seconds=time.perf_counter() - start,
        history=history,
    )
