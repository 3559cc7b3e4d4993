"""The expected posterior after adding one measurement, by reweighting the current one.

The current posterior is a set of weighted points of the prior box (`posterior.sampling`:
importance sampling of the uniform prior). A candidate test adds one likelihood term,
y ~ N(mu(theta), v(theta)) (a `Term`'s predict: emulator mean, and the total variance of
measurement error, seed noise and emulator uncertainty). Before anyone measures:

1. draw a "true" parameter set theta* from the current posterior (systematic resampling of
   its weights, seeded);
2. simulate the measurement y* ~ N(mu(theta*), v(theta*)): the same error model the
   likelihood assumes, so the average below is the Bayesian expected (preposterior) result;
3. the posterior after adding y* is the current one reweighted, w'_i ~ w_i N(y*; mu_i, v_i):
   the same points, no new sampling; its 90 % interval widths, its volume, its information
   gain and its effective sample size follow from w'.

Repeated for `n_truths` truths, the averages are the expected posterior. Definitions (unit box,
so every parameter counts alike):
- width90: (p95 - p05) / box width per parameter (`demcal.stats.weighted_quantiles`, as
  the posterior document's width90_fraction);
- volume: sqrt(det C), C the weighted covariance of the points in the unit box (a
  generalised standard deviation; unlike the product of widths it shrinks when a test cuts a
  ridge diagonally); volume_reduction = 1 - E[V' / V];
- information gain: E[KL(post' || post)] = E[sum w'_i log(w'_i / w_i)] in bits (the mutual
  information of theta and y), with its Monte Carlo standard error over the truths;
- branch separation: the posterior after puts >= `separated` of its mass on the branch of
  theta* (`branches.find_branches`); its probability is the share of truths for which it does.

ESS of a reweighted set = 1 / sum w'^2: when its median over the truths is below `min_ess`,
the expected widths rest on few points and the result says so (`ess_ok` false).
"""

from __future__ import annotations

import numpy as np
from scipy.special import logsumexp

from demcal.parameters import PARAMETERS
from demcal.posterior.sampling import MIN_ESS, systematic_resample
from demcal.schemas import defaults

DEFAULTS = defaults("design")
ENDS = (0.05, 0.95)


def widths90(u: np.ndarray, weights: np.ndarray, orders: np.ndarray) -> np.ndarray:
    """(p95 - p05) per column of unit-box points, with the columns' sort orders given (the
    quantile definition of demcal.stats.weighted_quantiles, zero weights dropped)."""
    out = np.empty(u.shape[1])
    for j in range(u.shape[1]):
        w = weights[orders[:, j]]
        keep = w > 0
        w = w[keep] / w[keep].sum()
        q = np.interp(ENDS, np.cumsum(w) - 0.5 * w, u[orders[keep, j], j])
        out[j] = q[1] - q[0]
    return out


def volume(u: np.ndarray, weights: np.ndarray, active: np.ndarray) -> float:
    """sqrt(det) of the weighted covariance (weights summing to 1) of unit-box points, over the
    `active` columns (a parameter pinned by its box, hi == lo, has no extent and would make
    every volume 0)."""
    u = u[:, active]
    mean = weights @ u
    d = u - mean
    return float(np.sqrt(max(np.linalg.det((d * weights[:, None]).T @ d), 0.0)))


def expected_posterior(
    points,
    weights,
    predict,
    unit_points,
    labels,
    *,
    n_truths: int = DEFAULTS["truths"],
    separated: float = DEFAULTS["separated_mass"],
    seed: int = 0,
    min_ess: float = MIN_ESS,
    names=PARAMETERS,
) -> dict:
    """What adding the measurement `predict` (theta -> (mean, total variance)) is expected to
    do to the posterior given by `points` (n, d) and `weights`. `unit_points`: the points in
    the unit box; `labels`: each point's branch (`branches.find_branches`)."""
    w = np.asarray(weights, dtype=float)
    # only points of weight 0 are dropped (as weighted_quantiles does): a point of tiny weight
    # is still a node of the quantiles' interpolation, so keeping it keeps today's widths
    # equal to posterior.json's
    keep = w > 0
    points, u, labels = np.asarray(points)[keep], np.asarray(unit_points)[keep], labels[keep]
    w = w[keep] / w[keep].sum()
    log_w = np.log(w)
    k = int(labels.max()) + 1
    mean, var = predict(points)
    orders = np.argsort(u, axis=0, kind="stable")
    active = np.ptp(u, axis=0) > 0
    before = {"widths": widths90(u, w, orders), "volume": volume(u, w, active)}
    mass0 = np.bincount(labels, w, minlength=k)

    rng = np.random.default_rng(seed)
    truths = systematic_resample(w, n_truths, rng)
    noise = rng.standard_normal(n_truths)
    widths, ratios, gains, ess, hit = [], [], [], [], []
    for t, z in zip(truths, noise, strict=True):
        y = mean[t] + np.sqrt(var[t]) * z
        log_new = log_w - 0.5 * ((y - mean) ** 2 / var + np.log(2.0 * np.pi * var))
        log_new -= logsumexp(log_new)
        new = np.exp(log_new)
        widths.append(widths90(u, new, orders))
        ratios.append(volume(u, new, active) / before["volume"])
        gains.append(float(np.sum(new * (log_new - log_w))) / np.log(2.0))
        ess.append(1.0 / float(np.sum(new**2)))
        hit.append(np.bincount(labels, new, minlength=k)[labels[t]] >= separated)
    widths, ess = np.array(widths), np.array(ess)
    return {
        "truths": int(n_truths),
        "points": int(keep.sum()),
        "width90_fraction": {
            n: {
                "before": float(before["widths"][j]),
                "after": float(widths[:, j].mean()),
                "after_p10": float(np.percentile(widths[:, j], 10)),
                "after_p90": float(np.percentile(widths[:, j], 90)),
                "after_se": float(widths[:, j].std(ddof=1) / np.sqrt(n_truths)),
            }
            for j, n in enumerate(names)
        },
        "volume_before": before["volume"],
        "volume_ratio": float(np.mean(ratios)),
        "volume_reduction": float(1.0 - np.mean(ratios)),
        "information_gain_bits": float(np.mean(gains)),
        "information_gain_se": float(np.std(gains, ddof=1) / np.sqrt(n_truths)),
        # per truth, for paired comparisons of candidates on the same truths (not written)
        "information_gain_by_truth": list(gains),
        "separation_probability": float(np.mean(hit)),
        # the same event without the new test: the truth's branch already holds `separated`
        "separation_probability_before": float(np.sum(mass0 * (mass0 >= separated))),
        "ess_before": 1.0 / float(np.sum(w**2)),
        "ess_after": {
            "median": float(np.median(ess)),
            "min": float(ess.min()),
            "share_below_min": float(np.mean(ess < min_ess)),
        },
        "min_ess": float(min_ess),
        "ess_ok": bool(np.median(ess) >= min_ess),
    }
