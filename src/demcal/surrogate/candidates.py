"""Candidates from a surrogate's grid: where the model expects a validation to succeed.

1. **Grid** (`demcal.surrogate.grid`): the model's cheap prediction (`screen`) on the n^4 grid;
   the `keep` points nearest the target survive.
2. **Scores** of the kept points (`score_points`): mean m and uncertainty s of the model (NN:
   ensemble mean and spread with the residual GP's correction and spread; RF: trend + forest
   mean, spread of the trees), the failure probability P_fail of the classifier
   (`demcal.surrogate.failures`), and the support distance d, the distance in the unit box to
   the nearest successful run the model was fitted on.
3. **Probability of a valid validation** (`probability_valid`): the validation takes R
   replicates at one point and is valid when every replicate finishes ok and their mean lies
   within the validation tolerance tol of the target T. With the true AoR at the point taken as
   N(m, s^2) and the replicate mean scattering around it by seed_noise / sqrt(R),

       p = (1 - P_fail)^R * [Phi((tol - (m - T)) / sigma) - Phi((-tol - (m - T)) / sigma)],
       sigma^2 = s^2 + seed_noise^2 / R.

4. **Selection** (`select`), rule `probability`: eligible are points with d <= the maximum
   support distance and P_fail <= its maximum; the pool first holds the eligible points with
   p >= pool_probability; K distinct points are chosen from it by greedy farthest-point
   selection (`demcal.validation.select_distinct`, the same distinctness rule as every method's
   validation), starting from the point with the highest p, at least `min_distance` from each
   other and from points validated before. While fewer than K can be chosen, the bar is
   lowered (the allowed shortfall 1 - p grows x 1.25 per step), so the candidates come from the
   best pool that holds K distinct points; if even all eligible points do not, the support
   criterion is dropped, and last the pool is filled in plain farthest-point order so the
   validation fan-out keeps its fixed size K x R. Rule `tolerance` (the model's uncertainty
   left out): the pool is |m - T| <= tolerance_fraction * T, doubled until K distinct points
   exist, failure filter only.

Priors (the material's `priors`, `demcal.materials.priors.Prior` over the surrogate box): a
fixed parameter is not gridded, every grid point and candidate holds its value; a normal or
log-normal prior weights the probability rule: the pool and the ranking use
p * w_prior, w_prior the prior density relative to its peak (1 at the prior's mode), so a
candidate must be likely to validate *and* plausible to the prior. The tolerance rule ignores
shaped priors (it ranks by the deviation alone). The training design stays space-filling over
the box (`demcal.calibrate.stages.sample`).

Two observables (heap + drum, `DrumModel`): a second model predicts the drum AoR with its own
target T_d and seed noise. The grid keeps the points of smallest max(|m - T|, |m_d - T_d|)
(`demcal.surrogate.grid.deviation`); a validation is valid only when both replicate means are
within the tolerance, so, taking the two models' errors as independent,
p = (1 - P_fail)^R * inside(heap) * inside(drum), P_fail from the runs where either test
failed; the support distance is the larger of the two models' (a point must lie near runs of
both); the tolerance rule ranks by the larger deviation.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.stats import norm

from demcal.errors import ConfigError
from demcal.materials.priors import Prior
from demcal.parameters import PARAMETERS, ParameterRanges
from demcal.surrogate.grid import GridResult, evaluate_grid
from demcal.surrogate.models import support_distance
from demcal.surrogate.settings import CandidateSettings
from demcal.validation import select_distinct, validation_samples

#: Widening of the allowance 1 - p per step of the probability rule.
PROBABILITY_WIDEN = 1.25
#: Widening of the tolerance per step of the tolerance rule.
TOLERANCE_WIDEN = 2.0


@dataclass(frozen=True)
class DrumModel:
    """The drum AoR's surrogate in a two-test calibration, its target and its seed noise."""

    model: object
    target: float
    seed_noise: float


def probability_valid(
    mean: np.ndarray,
    std: np.ndarray,
    target: float,
    tolerance: float,
    seed_noise: float,
    replicates: int,
    failure: np.ndarray | None = None,
) -> np.ndarray:
    """Probability that R replicates all finish ok and their mean is within tolerance of the
    target (module docstring, step 3)."""
    mean = np.asarray(mean, dtype=float)
    sigma = np.sqrt(np.asarray(std, dtype=float) ** 2 + seed_noise**2 / replicates)
    offset = mean - target
    with np.errstate(divide="ignore", invalid="ignore"):
        inside = np.where(
            sigma > 0,
            norm.cdf((tolerance - offset) / sigma) - norm.cdf((-tolerance - offset) / sigma),
            (np.abs(offset) <= tolerance).astype(float),
        )
    if failure is not None:
        inside = inside * (1.0 - np.asarray(failure, dtype=float)) ** replicates
    return inside


@dataclass(frozen=True)
class ScoredPoints:
    """The kept grid points (unit box) with everything the selection needs."""

    unit: np.ndarray
    screen: np.ndarray  # the grid's cheap prediction
    mean: np.ndarray
    std: np.ndarray
    failure: np.ndarray  # P_fail (0 without a classifier)
    support: np.ndarray  # distance to the nearest successful fitting run (inf: none known)
    p_valid: np.ndarray
    seconds: float
    drum_mean: np.ndarray | None = None  # the drum model's (two-test calibrations)
    drum_std: np.ndarray | None = None
    prior_weight: np.ndarray | None = None  # the prior's density / its peak (shaped priors)

    @property
    def score(self) -> np.ndarray:
        """What the probability rule ranks: p, times the prior weight when there is one."""
        return self.p_valid if self.prior_weight is None else self.p_valid * self.prior_weight

    def deviation(self, target: float, drum_target: float | None = None) -> np.ndarray:
        """|m - T|, or max(|m - T|, |m_d - T_d|) with a drum."""
        if self.drum_mean is None:
            return np.abs(self.mean - target)
        return np.maximum(np.abs(self.mean - target), np.abs(self.drum_mean - drum_target))


def score_points(
    model,
    grid: GridResult,
    settings: CandidateSettings,
    target: float,
    failure_model=None,
    drum: DrumModel | None = None,
    prior: Prior | None = None,
    ranges: ParameterRanges | None = None,
) -> ScoredPoints:
    """Mean, uncertainty, failure probability, support and p of the kept grid points (and the
    prior weight when `prior`, over `ranges`, shapes a parameter)."""
    start = time.perf_counter()
    unit = grid.points()
    mean, std = model.predict_with_std(unit)
    failure = failure_model.probability(unit) if failure_model is not None else np.zeros(len(unit))
    support = support_distance(unit, getattr(model, "support_unit", None))
    tolerance, replicates = settings.validation_tolerance, settings.replicates
    p = probability_valid(mean, std, target, tolerance, settings.seed_noise, replicates, failure)
    drum_mean = drum_std = None
    if drum is not None:
        drum_mean, drum_std = drum.model.predict_with_std(unit)
        p = p * probability_valid(
            drum_mean, drum_std, drum.target, tolerance, drum.seed_noise, replicates
        )
        support = np.maximum(
            support, support_distance(unit, getattr(drum.model, "support_unit", None))
        )
    prior_weight = None
    if prior is not None and prior.shaped.any():
        prior_weight = prior.weight(ranges.from_unit(unit))
    return ScoredPoints(
        unit,
        grid.predicted,
        mean,
        std,
        failure,
        support,
        p,
        time.perf_counter() - start,
        drum_mean,
        drum_std,
        prior_weight,
    )


@dataclass(frozen=True)
class Selection:
    """Rows of the scored points chosen, and how."""

    rows: np.ndarray
    rule: str
    threshold: float  # tolerance rule: tolerance (deg); probability rule: min p of the pool
    base_threshold: float
    widenings: int
    pool: int  # points in the final pool
    distinct: bool  # K points min_distance apart were found
    fallback: str  # "none", "support dropped" or "filled"
    eligible: int  # points passing the support and failure criteria


def select(
    points: ScoredPoints,
    settings: CandidateSettings,
    target: float,
    exclude_unit: np.ndarray | None = None,
    drum_target: float | None = None,
) -> Selection:
    """K distinct candidates by the settings' rule (module docstring, step 4)."""
    failing = points.failure > settings.max_failure_probability
    unsupported = points.support > settings.max_support_distance
    k, gap = settings.k, settings.min_distance
    if settings.rule == "tolerance":
        base = settings.tolerance_fraction * target
        chosen = select_distinct(
            points.unit,
            points.deviation(target, drum_target),
            k,
            base,
            min_distance=gap,
            exclude_unit=exclude_unit,
            avoid=failing,
            widen_factor=TOLERANCE_WIDEN,
        )
        fallback = "none" if chosen.distinct else "filled"
        return Selection(
            chosen.rows,
            "tolerance",
            chosen.tolerance,
            base,
            chosen.widenings,
            chosen.eligible,
            chosen.distinct,
            fallback,
            int((~failing).sum()),
        )
    allowance = 1.0 - settings.pool_probability
    shortfall = 1.0 - points.score

    def attempt(avoid: np.ndarray, fill: bool):
        return select_distinct(
            points.unit,
            shortfall,
            k,
            allowance,
            min_distance=gap,
            exclude_unit=exclude_unit,
            avoid=avoid,
            widen_factor=PROBABILITY_WIDEN,
            fill=fill,
        )

    fallback, chosen = "none", attempt(failing | unsupported, False)
    if not chosen.distinct:
        fallback, chosen = "support dropped", attempt(failing, False)
    if not chosen.distinct:
        fallback, chosen = "filled", attempt(failing, True)
    return Selection(
        chosen.rows,
        "probability",
        max(0.0, 1.0 - chosen.tolerance),
        settings.pool_probability,
        chosen.widenings,
        chosen.eligible,
        chosen.distinct,
        fallback,
        int((~(failing | unsupported)).sum()),
    )


def candidates_frame(
    points: ScoredPoints,
    selection: Selection,
    ranges: ParameterRanges,
    method: str,
    prior: Prior | None = None,
) -> pd.DataFrame:
    """The candidates CSV: candidate, the 4 parameters (fixed ones exactly at their values),
    prediction, uncertainty, p, P_fail, support distance, the rule and the threshold it used,
    the surrogate; `prior_weight` after p when a shaped prior weighted the choice."""
    rows = selection.rows
    values = ranges.from_unit(points.unit[rows])
    if prior is not None:
        values = prior.hold_fixed(values)
    frame = pd.DataFrame(values, columns=list(PARAMETERS))
    frame.insert(0, "candidate", np.arange(len(frame)))
    frame["predicted_aor"] = points.mean[rows]
    frame["predicted_std"] = points.std[rows]
    if points.drum_mean is not None:
        frame["predicted_drum_aor"] = points.drum_mean[rows]
        frame["predicted_drum_std"] = points.drum_std[rows]
    frame["p_valid"] = points.p_valid[rows]
    if points.prior_weight is not None:
        frame["prior_weight"] = points.prior_weight[rows]
    frame["failure_probability"] = points.failure[rows]
    frame["support_distance"] = points.support[rows]
    frame["rule"] = selection.rule
    frame["threshold_used"] = selection.threshold
    frame["surrogate"] = method
    return frame


@dataclass(frozen=True)
class CandidateResult:
    """What `demcal candidates` writes: candidates CSV, validation sample file, summary JSON."""

    candidates: pd.DataFrame
    samples: pd.DataFrame
    summary: dict


def _unit_rows(tables: list[pd.DataFrame], ranges: ParameterRanges) -> np.ndarray | None:
    if not tables:
        return None
    return ranges.to_unit(pd.concat(tables)[list(PARAMETERS)].to_numpy(dtype=float))


def _finite(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def find_candidates(
    model,
    ranges: ParameterRanges,
    settings: CandidateSettings,
    target: float,
    *,
    packing_seed: int,
    exclude_tables: list[pd.DataFrame] = (),
    failure_tables: list[pd.DataFrame] = (),
    failure_seed: int = 0,
    drum: DrumModel | None = None,
    prior: Prior | None = None,
) -> CandidateResult:
    """The candidates stage: grid, scores, selection, validation samples and the summary.

    `exclude_tables`: AoR tables of points validated before (kept min_distance away);
    `failure_tables`: AoR tables (ok and failed rows) the failure classifier is fitted on;
    `drum`: the drum model and target of a two-test calibration; `prior`: the material's priors
    over `ranges` (None: uniform; module docstring).
    """
    prior = None if prior is None or prior.is_uniform else prior
    from demcal.surrogate.failures import fit_failure_model

    if not np.isfinite(target) or not 0.0 < target < 90.0:
        raise ConfigError("<command line>", "--target", target, "an angle in (0, 90) degrees")
    if drum is not None and not (np.isfinite(drum.target) and 0.0 < drum.target < 90.0):
        raise ConfigError(
            "<command line>", "--drum-target", drum.target, "an angle in (0, 90) degrees"
        )
    if settings.rule == "tolerance":
        base = settings.tolerance_fraction * target
        ladder = base * TOLERANCE_WIDEN ** np.arange(16)
    else:
        ladder = settings.validation_tolerance * np.array([0.25, 0.5, 1.0, 2.0])
    screen, targets = model.screen, target
    if drum is not None:

        def screen(x):
            return np.column_stack([model.screen(x), drum.model.screen(x)])

        targets = [target, drum.target]
    grid = evaluate_grid(
        screen,
        settings.grid_points,
        targets,
        tolerances=ladder,
        keep=settings.keep,
        chunk=settings.chunk,
        fixed=None if prior is None else prior.fixed_unit(),
    )
    failure_model, failure_info = None, None
    if failure_tables:
        failure_model = fit_failure_model(list(failure_tables), ranges, seed=failure_seed)
    points = score_points(model, grid, settings, target, failure_model, drum, prior, ranges)
    if failure_model is not None:
        failure_info = {
            "rows": failure_model.n_rows,
            "failed": failure_model.n_failed,
            "max_failure_probability": settings.max_failure_probability,
            "kept_points_avoided": int((points.failure > settings.max_failure_probability).sum()),
        }
    exclude_unit = _unit_rows(list(exclude_tables), ranges)
    drum_target = None if drum is None else drum.target
    selection = select(points, settings, target, exclude_unit, drum_target)
    kind = settings.kind
    frame = candidates_frame(points, selection, ranges, kind, prior)
    samples = validation_samples(frame, settings.replicates, packing_seed)
    within = points.deviation(target, drum_target) <= settings.validation_tolerance
    rows = selection.rows
    summary = {
        "method": kind,
        "target": float(target),
        "rule": selection.rule,
        "grid_points_per_parameter": settings.grid_points,
        "grid_size": grid.size,
        "grid_time": grid.seconds,
        "scoring_time": points.seconds,
        "chunk": settings.chunk,
        "kept": len(grid.index),
        "screen": "best ensemble member" if kind == "nn" else "forest mean",
        "prediction_range": [_number_or_list(grid.pred_min), _number_or_list(grid.pred_max)],
        # the kept set holds every grid point whose screen prediction is this close
        "kept_complete_below": _finite(grid.complete_below),
        "screen_counts": {
            f"{tolerance:g}": int(count)
            for tolerance, count in zip(grid.tolerances, grid.counts, strict=True)
        },
        "kept_mean_within_validation_tolerance": int(within.sum()),
        "kept_std_median": float(np.median(points.std)) if len(points.std) else None,
        "kept_p_valid_max": float(points.p_valid.max(initial=0.0)),
        "kept_supported": int((points.support <= settings.max_support_distance).sum()),
        "eligible": selection.eligible,
        "pool": selection.pool,
        "base_threshold": selection.base_threshold,
        "threshold_used": selection.threshold,
        "widenings": selection.widenings,
        "fallback": selection.fallback,
        "distinct": selection.distinct,
        "excluded_points": 0 if exclude_unit is None else len(exclude_unit),
        "k": settings.k,
        "selected": len(frame),
        # the expected validation hit rate if the model's uncertainty is right
        "predicted_hit_rate": float(points.p_valid[rows].mean()) if len(rows) else None,
        "selected_std_mean": float(points.std[rows].mean()) if len(rows) else None,
        "selected_support_max": _finite(points.support[rows].max()) if len(rows) else None,
        "packing_seed": packing_seed,
        "failure_model": failure_info,
        "settings": settings.as_dict(),
    }
    if prior is not None:
        summary["prior"] = {
            "fixed": {PARAMETERS[j]: v for j, v in prior.fixed_values().items()},
            "weighted": bool(points.prior_weight is not None and selection.rule == "probability"),
            "rule": "fixed parameters are not gridded (every point holds them); the probability "
            "rule ranks p times the prior's density relative to its peak",
            "selected_prior_weight": None
            if points.prior_weight is None
            else [float(w) for w in points.prior_weight[rows]],
        }
    if drum is not None:
        summary |= {
            "observables": ["heap_aor", "drum_aor"],
            "drum_target": float(drum.target),
            "drum_seed_noise": float(drum.seed_noise),
            "screen": f"{summary['screen']}s of the heap and drum models, max deviation",
        }
    return CandidateResult(frame, samples, summary)


def _number_or_list(value):
    """A grid's prediction bound: one number, or one per observable."""
    return float(value) if np.ndim(value) == 0 else [float(v) for v in value]
