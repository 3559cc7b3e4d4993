"""One iteration of the GrainLearning-style sequential Monte Carlo filter.

For N samples theta_i with simulated observables x_i (m of them, in demcal.materials.OBSERVABLES
order: heap AoR, drum AoR) and the measured y, with a relative variance sigma and normalised
observation weights W (det W = 1; the `observation_weights` argument is GrainLearning's
inv_obs_weight, 1 / a material file's weight: `Material.observables().inverse_weights`):

    Sigma = sigma W diag(y^2)
    L_i   = exp(-1/2 (y - x_i)^T Sigma^-1 (y - x_i)) = exp(-r_i / (2 sigma)),
    r_i   = sum_j (y_j - x_ij)^2 / (W_j y_j^2)                   (failed runs: r_i = inf, L_i = 0)
    w_i   = L_i / q(theta_i) / sum_k L_k / q(theta_k)             (q = 1 unless corrected)
    ESS   = 1 / (N sum_i w_i^2)                                   (1/N <= ESS <= 1)

sigma solves ESS(sigma) = target by bisection in log(sigma) on [sigma_min, sigma_upper], where
sigma_upper is the previous iteration's solved sigma (sigma_max at iteration 0). Weights are
formed in log space (logsumexp), so a tiny sigma never produces 0/0.

Noise floor: the posterior (weights, mixture, next samples) uses
sigma_used = max(sigma_solved, sigma_floor) with sigma_floor = max_j noise_j^2 / (W_j y_j^2),
the relative variance of the seed-to-seed spread of each observable (noise_j in degrees:
aor_noise for the heap, drum_noise for the drum; 0 = no floor for that observable). One sigma
scales every observable, so the floor is the larger one: no observable is then resolved more
finely than its seed noise. The solved sigma stays the bracket of the next iteration and the
convergence measure.

>>> r = relative_misfit(np.array([[30.0], [33.0], [36.0], [np.nan]]), np.array([33.0]))
>>> w = posterior_weights(r, sigma=0.01)
>>> bool(w[1] > w[0] == w[2] > w[3] == 0.0)
True
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass

import numpy as np
from scipy.special import logsumexp

from demcal import schemas
from demcal.calibrate.mixture import Mixture, draw_inside, fit_mixture
from demcal.errors import ConfigError, DemcalError
from demcal.materials.priors import Prior
from demcal.parameters import PARAMETERS, ParameterRanges

#: Config section whose schema holds the defaults and ranges of FilterSettings.
SECTION = "grainlearning"
_DEFAULTS = schemas.defaults(SECTION)

#: How the posterior weights treat the proposal density the samples were drawn from.
PROPOSAL_CORRECTIONS = tuple(schemas.section(SECTION)["properties"]["proposal_correction"]["enum"])


@dataclass(frozen=True)
class FilterSettings:
    """Knobs of one filter iteration, validated against the config schema on construction.

    The fields up to `aor_noise` are keys of the schema's `grainlearning` section (their defaults
    come from there); the last three are internal numerics.

    >>> FilterSettings().ess_target == schemas.defaults("grainlearning")["ess_target"]
    True
    >>> FilterSettings(aor_noise=0.66).sigma_floor(33.0)  # (0.66 / 33)^2
    0.0004
    >>> FilterSettings(aor_noise=0.66, drum_noise=0.8).sigma_floor([33.0, 40.0])  # the drum's
    0.0004
    """

    ess_target: float = _DEFAULTS["ess_target"]
    sigma_max: float = _DEFAULTS["sigma_max"]
    sigma_min: float = _DEFAULTS["sigma_min"]
    sigma_tol: float = _DEFAULTS["sigma_tol"]
    max_components: int = _DEFAULTS["max_components"]
    proposal_correction: str = _DEFAULTS["proposal_correction"]
    aor_noise: float = _DEFAULTS["aor_noise"]
    drum_noise: float = _DEFAULTS["drum_noise"]
    sigma_rtol: float = 1e-6
    copies_factor: int = 10
    max_draw_rounds: int = 100

    #: The fields that are schema keys.
    SCHEMA_KEYS = (
        "ess_target",
        "sigma_max",
        "sigma_min",
        "sigma_tol",
        "max_components",
        "proposal_correction",
        "aor_noise",
        "drum_noise",
    )

    def __post_init__(self) -> None:
        self.validate("FilterSettings")

    @classmethod
    def from_options(
        cls,
        values: Mapping,
        source: object = "<arguments>",
        key_name: Callable[[str], str] | None = None,
    ) -> FilterSettings:
        """Settings from (some) schema keys; the rest take the schema defaults. Errors are one
        ConfigError(source, key_name(key), value, allowed)."""
        unknown = sorted(set(values) - set(cls.SCHEMA_KEYS))
        if unknown:
            name = key_name or (lambda key: key)
            raise ConfigError(
                source,
                name(unknown[0]),
                values[unknown[0]],
                f"a known key ({', '.join(cls.SCHEMA_KEYS)})",
            )
        merged = {**{k: _DEFAULTS[k] for k in cls.SCHEMA_KEYS}, **values}
        cls._check(merged, source, key_name)
        return cls(**merged)

    def validate(self, source: object, key_name: Callable[[str], str] | None = None) -> None:
        """ConfigError unless every schema key is allowed and sigma_min < sigma_max < inf."""
        self._check({k: getattr(self, k) for k in self.SCHEMA_KEYS}, source, key_name)

    @staticmethod
    def _check(values: dict, source: object, key_name: Callable[[str], str] | None) -> None:
        name = key_name or (lambda key: key)
        for key, value in values.items():
            if isinstance(value, float) and not math.isfinite(value):
                raise ConfigError(source, name(key), value, "a finite number")
        schemas.check_section(SECTION, values, source, key_name)
        if not values["sigma_min"] < values["sigma_max"]:
            raise ConfigError(
                source,
                f"{name('sigma_min')}/{name('sigma_max')}",
                (values["sigma_min"], values["sigma_max"]),
                "0 < sigma_min < sigma_max < inf",
            )

    def sigma_floor(self, targets, observation_weights=None) -> float:
        """max_j (noise_j / y_j)^2 / W_j over the observables (heap, then drum): the seed
        spread as a relative variance (0 = no floor). W are the normalised weights."""
        targets = np.atleast_1d(np.asarray(targets, dtype=float))
        noise = np.array((self.aor_noise, self.drum_noise)[: len(targets)])
        weights = np.ones(len(targets)) if observation_weights is None else observation_weights
        return float(np.max((noise / targets) ** 2 / np.atleast_1d(weights)))

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class SigmaSolution:
    """sigma with its ESS; bracket is 'inside', or 'upper'/'lower' when a bound was taken."""

    sigma: float
    ess: float
    bracket: str
    lower: float
    upper: float


@dataclass(frozen=True)
class IterationResult:
    """Everything one iteration computes (arrays in run order of its table)."""

    weights: np.ndarray  # posterior weights at sigma_used
    sigma: SigmaSolution  # the solved sigma (ESS = target)
    mixture: Mixture
    next_samples: np.ndarray
    correction_applied: bool
    converged: bool
    sigma_floor: float = 0.0
    sigma_used: float = np.nan
    ess_used: float = np.nan
    converged_by: str | None = None  # "sigma_tol", "noise_floor" or None

    @property
    def floor_applied(self) -> bool:
        """True when the floor, not the solved sigma, set the posterior."""
        return bool(self.sigma_used > self.sigma.sigma)


def normalised_observation_weights(weights: np.ndarray) -> np.ndarray:
    """Scale positive observation weights so that their product (det W) is 1."""
    weights = np.asarray(weights, dtype=float)
    return weights / np.exp(np.mean(np.log(weights)))


def relative_misfit(
    x: np.ndarray, y: np.ndarray, observation_weights: np.ndarray | None = None
) -> np.ndarray:
    """r_i = sum_j (y_j - x_ij)^2 / (W_j y_j^2); rows with any non-finite x (failed) get inf."""
    x = np.asarray(x, dtype=float).reshape(len(x), -1)
    y = np.asarray(y, dtype=float).reshape(-1)
    w = normalised_observation_weights(
        np.ones(len(y)) if observation_weights is None else observation_weights
    )
    with np.errstate(invalid="ignore"):
        r = np.sum((y - x) ** 2 / (w * y**2), axis=1)
    return np.where(np.all(np.isfinite(x), axis=1), r, np.inf)


def log_weights(r: np.ndarray, sigma: float, log_q: np.ndarray | None = None) -> np.ndarray:
    """Normalised log posterior weights; DemcalError if no sample has a positive likelihood."""
    log_w = -0.5 * np.asarray(r, dtype=float) / sigma
    if log_q is not None:
        log_w = log_w - log_q
    if not np.any(np.isfinite(log_w)):
        raise DemcalError(
            "every run of this iteration failed (or has zero likelihood): "
            "no posterior can be formed; see the table's status/reason columns"
        )
    return log_w - logsumexp(log_w)


def posterior_weights(r: np.ndarray, sigma: float, log_q: np.ndarray | None = None) -> np.ndarray:
    """w_i = L_i / q_i / sum_k (L_k / q_k), computed in log space."""
    return np.exp(log_weights(r, sigma, log_q))


def effective_sample_size(weights: np.ndarray) -> float:
    """ESS = 1 / (N sum w_i^2) for normalised weights (N counts failed runs too)."""
    weights = np.asarray(weights, dtype=float)
    return float(1.0 / (len(weights) * np.sum(weights**2)))


def solve_sigma(
    r: np.ndarray,
    ess_target: float,
    sigma_min: float,
    sigma_upper: float,
    log_q: np.ndarray | None = None,
    rtol: float = 1e-6,
) -> SigmaSolution:
    """Solve ESS(sigma) = ess_target by bisection in log(sigma) on [sigma_min, sigma_upper].

    ESS grows with sigma. If even sigma_upper gives ESS < target the upper bound is taken
    (bracket 'upper'); if sigma_min already gives ESS >= target, sigma_min (bracket 'lower').
    Otherwise the returned sigma is the upper end of a final bracket narrower than rtol
    (relative), so ESS(sigma) >= target.
    """

    def ess(log_sigma: float) -> float:
        return effective_sample_size(np.exp(log_weights(r, np.exp(log_sigma), log_q)))

    sigma_upper = max(sigma_upper, sigma_min)
    lo, hi = np.log(sigma_min), np.log(sigma_upper)
    ess_hi = ess(hi)
    if ess_hi < ess_target:
        return SigmaSolution(float(sigma_upper), ess_hi, "upper", sigma_min, sigma_upper)
    ess_lo = ess(lo)
    if ess_lo >= ess_target:
        return SigmaSolution(float(sigma_min), ess_lo, "lower", sigma_min, sigma_upper)
    while hi - lo > np.log1p(rtol):
        mid = 0.5 * (lo + hi)
        ess_mid = ess(mid)
        if ess_mid >= ess_target:
            hi, ess_hi = mid, ess_mid
        else:
            lo = mid
    return SigmaSolution(float(np.exp(hi)), ess_hi, "inside", sigma_min, sigma_upper)


def run_iteration(
    theta: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    ranges: ParameterRanges,
    settings: FilterSettings,
    n_next: int,
    seed: int,
    sigma_previous: float | None = None,
    proposal: Mixture | None = None,
    observation_weights: np.ndarray | None = None,
    prior: Prior | None = None,
) -> IterationResult:
    """Weights, sigma and ESS of one table, then the mixture and the next n_next samples.

    theta (N, 4) physical parameters, x (N,) or (N, m) simulated observables (NaN = failed run),
    y the measured observables. `proposal` is the mixture theta was drawn from; it divides the
    likelihood only when settings.proposal_correction == 'gmm'.

    `prior` (the material's priors over the attempt's box; None: uniform): the next samples
    hold its fixed parameters at their values (the mixture is not drawn in them), and with the
    'gmm' correction the weights are L p / q, the prior density p over the proposal's. The
    filter has no other prior term: with the default correction 'none' the weights are the
    likelihood alone and the prior is carried by the samples, iteration 0's drawn from it.
    """
    theta = np.asarray(theta, dtype=float)
    unit = ranges.to_unit(theta)
    r = relative_misfit(x, y, observation_weights)
    if not np.any(np.isfinite(r)):
        raise DemcalError(
            f"all {len(r)} runs of this iteration failed: no posterior can be "
            "formed; see the table's status/reason columns"
        )
    correction = settings.proposal_correction == "gmm" and proposal is not None
    log_q = proposal.logpdf(unit) if correction else None
    if correction and prior is not None and prior.shaped.any():
        log_q = log_q - prior.log_density(theta)  # w = L / (q / p)
    upper = (
        settings.sigma_max if sigma_previous is None else min(sigma_previous, settings.sigma_max)
    )
    solution = solve_sigma(
        r, settings.ess_target, settings.sigma_min, upper, log_q, settings.sigma_rtol
    )
    y = np.asarray(y, dtype=float).reshape(-1)
    normalised_weights = normalised_observation_weights(
        np.ones(len(y)) if observation_weights is None else observation_weights
    )
    floor = settings.sigma_floor(y, normalised_weights)
    sigma_used = max(solution.sigma, floor)
    weights = posterior_weights(r, sigma_used, log_q)
    mixture = fit_mixture(unit, weights, settings.max_components, seed, settings.copies_factor)
    free = ranges.upper_array > ranges.lower_array
    if prior is not None:
        free = free & ~prior.fixed
    next_unit = draw_inside(mixture, n_next, seed, free, settings.max_draw_rounds)
    next_samples = ranges.from_unit(next_unit)
    if prior is not None:
        next_samples = prior.hold_fixed(next_samples)
    converged_by = convergence(solution, settings.sigma_tol, floor)
    return IterationResult(
        weights,
        solution,
        mixture,
        next_samples,
        correction,
        converged_by is not None,
        sigma_floor=floor,
        sigma_used=float(sigma_used),
        ess_used=effective_sample_size(weights),
        converged_by=converged_by,
    )


def convergence(solution: SigmaSolution, sigma_tol: float, sigma_floor: float) -> str | None:
    """Why an iteration counts as converged, or None.

    The solved sigma (not the floored one) is tested: 'sigma_tol' when it is below sigma_tol,
    else 'noise_floor' when a floor is set and the solved sigma is at or below it (the samples
    are then discriminated more finely than the seed noise allows). A 'lower' bracket (the
    observables do not discriminate the samples) never counts.

    >>> s = SigmaSolution(5e-4, 0.3, "inside", 1e-12, 1.0)
    >>> convergence(s, 1e-3, 0.0), convergence(s, 1e-4, 6e-4), convergence(s, 1e-4, 0.0)
    ('sigma_tol', 'noise_floor', None)
    """
    if solution.bracket == "lower":
        return None
    if solution.sigma < sigma_tol:
        return "sigma_tol"
    if sigma_floor > 0.0 and solution.sigma <= sigma_floor:
        return "noise_floor"
    return None


def posterior_moments(theta: np.ndarray, weights: np.ndarray) -> tuple[dict, dict]:
    """Posterior mean and coefficient of variation (std / |mean|, None if mean is 0) by name."""
    mean = weights @ theta
    std = np.sqrt(weights @ (theta - mean) ** 2)
    variation = [float(s / abs(m)) if m != 0 else None for s, m in zip(std, mean, strict=True)]
    return (
        dict(zip(PARAMETERS, mean.tolist(), strict=True)),
        dict(zip(PARAMETERS, variation, strict=True)),
    )
