"""The reference-scale posterior from a run store: one function, plain inputs, a JSON document.

`reference_posterior` fits the emulators and the offset model on the runs, builds the error
model's terms (likelihood.py), samples the posterior from the prior (uniform on the box unless
the material gives priors), and reports intervals,
correlations, Sobol indices, verdicts, ridges, a statement and (optionally) spread candidates.
`analyse` does everything after the terms, so an analytic response can stand in for the GPs.
"""

from __future__ import annotations

import time
from collections.abc import Mapping

import numpy as np
import pandas as pd

from demcal.materials.measurements import PRIMARY, Measurement
from demcal.materials.priors import ParameterPrior, Prior
from demcal.parameters import PARAMETERS
from demcal.posterior.candidates import spread_candidates
from demcal.posterior.emulator import ResponseGP
from demcal.posterior.likelihood import (
    Term,
    combination_keys,
    heap_term,
    log_likelihood,
    one_scale_term,
    pooled_seed_std,
)
from demcal.posterior.offset import B_MEAN, B_STD, OffsetModel
from demcal.posterior.sampling import (
    MAX_POINTS,
    MIN_ESS,
    N_DRAWS,
    QUANTILES,
    Posterior,
    importance_sample,
)
from demcal.posterior.sensitivity import N_BASE, sobol_indices
from demcal.posterior.target import P_MEAN, P_STD, TargetScale
from demcal.posterior.verdicts import RULE, ridges, statement, verdicts
from demcal.tables import OBSERVABLE_COLUMNS

FORMAT = "demcal-posterior/1"
#: ok runs an emulator needs; with fewer the posterior is not computed (`NotEnoughRuns`)
MIN_RUNS = 10
#: `status` of the document written instead when the runs are too few
NOT_COMPUTED = "not computed"


class NotEnoughRuns(ValueError):
    """Too few ok runs for an emulator: a recorded outcome of the stage, not a defect."""


#: measurements.<observable>.uncertainty when none is given (deg): the material schema's default
DEFAULT_UNCERTAINTY = Measurement(PRIMARY, 0.0).uncertainty
#: interval ends of two scrambles may differ by this fraction of the box and still count
MC_TOLERANCE = 0.02
#: observable -> (value column, status column) of the run tables
COLUMNS = OBSERVABLE_COLUMNS


def analyse(
    terms: list[Term],
    lo,
    hi,
    *,
    n_points: int = 2**17,
    seed: int = 0,
    min_ess: float = MIN_ESS,
    max_points: int = MAX_POINTS,
    n_draws: int = N_DRAWS,
    sobol_base: int = N_BASE,
    names=PARAMETERS,
    priors: Mapping[str, ParameterPrior] | None = None,
) -> tuple[dict, Posterior]:
    """Sample the prior times exp(sum of the terms' log-likelihoods) on the box and summarise
    it. `priors` (a material's `priors`: parameter -> ParameterPrior; None: uniform on the box)
    is the prior the points are drawn from (`importance_sample`); the document's `prior` block
    states it per parameter with its own 90 % width. A fixed parameter is a constant: its
    interval is its value (width 0), its Sobol indices are not computed (0) and its verdict is
    'fixed by the prior'. Interval widths stay fractions of the box."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    width = np.where(hi > lo, hi - lo, 1.0)
    prior = Prior.over(lo, hi, priors)
    post = importance_sample(
        lambda theta: log_likelihood(terms, theta),
        lo,
        hi,
        n_points=n_points,
        seed=seed,
        n_draws=n_draws,
        min_ess=min_ess,
        max_points=max_points,
        priors=priors,
    )
    q = post.quantiles
    intervals = {}
    for j, name in enumerate(names):
        intervals[name] = {
            f"p{round(100 * p):02d}": float(q[i, j]) for i, p in enumerate(QUANTILES)
        }
        intervals[name]["width90_fraction"] = float((q[4, j] - q[0, j]) / width[j])
        intervals[name]["width50_fraction"] = float((q[3, j] - q[1, j]) / width[j])
    fixed = prior.fixed_values()
    sensitivity = {
        t.name: sobol_indices(
            t.mean, lo, hi, n_base=sobol_base, seed=seed, names=names, fixed=fixed
        )
        for t in terms
    }
    stated = prior.document()
    judged = verdicts(intervals, sensitivity, stated)
    found = ridges(post.correlation, names)
    method = (
        "importance sampling of a uniform prior on the box"
        if prior.is_uniform
        else "importance sampling of the material's prior (inverse CDF of each parameter's "
        "truncated prior; fixed parameters constant)"
    )
    doc = {
        "prior": stated,
        "sampling": {
            "method": f"{method}: 2 independent scrambled Sobol sequences (scipy.stats.qmc), "
            "pooled",
            "n_points": post.n_points,
            "n_evaluated": 2 * post.n_points,
            "ess": post.ess,
            "min_ess": min_ess,
            "mc_error_fraction": post.mc_error_fraction,
            "converged": bool(post.ess >= min_ess and post.mc_error_fraction <= MC_TOLERANCE),
            "history": post.history,
            "seconds": post.seconds,
        },
        "intervals": intervals,
        "correlations": {
            a: {b: float(post.correlation[i, j]) for j, b in enumerate(names)}
            for i, a in enumerate(names)
        },
        "sensitivity": sensitivity,
        "rule": RULE,
        "verdicts": {
            n: {"verdict": v["verdict"], "reason": v["reason"]} for n, v in judged.items()
        },
        "ridges": found,
        "statement": statement(judged, found, intervals),
    }
    return doc, post


def ok_runs(runs: pd.DataFrame, observable: str) -> pd.DataFrame:
    """The ok rows of `runs` with a finite value of `observable`: parameters, seed, value."""
    value, status = COLUMNS[observable]
    if runs is None or len(runs) == 0 or value not in runs.columns:
        return pd.DataFrame(columns=[*PARAMETERS, "seed", value])
    y = pd.to_numeric(runs[value], errors="coerce")
    keep = (runs[status] == "ok") & np.isfinite(y)
    frame = runs.loc[keep, [*PARAMETERS, "seed"]].astype(float).reset_index(drop=True)
    frame[value] = y[keep].to_numpy(dtype=float)
    return frame


def cheap_emulator(
    runs: pd.DataFrame, column: str, lo, hi, seed: int, holdout: bool = True
) -> tuple[ResponseGP, dict]:
    """The emulator of `column` fitted on ok runs (`ok_runs`), and its summary (with a hold-out
    check unless `holdout` is False); `NotEnoughRuns` below MIN_RUNS."""
    if len(runs) < MIN_RUNS:
        raise NotEnoughRuns(
            f"only {len(runs)} ok runs with a finite {column}; the emulator needs {MIN_RUNS}"
        )
    theta, y = runs[list(PARAMETERS)].to_numpy(), runs[column].to_numpy()
    gp = ResponseGP(lo, hi, random_state=seed).fit(theta, y)
    if not holdout:
        return gp, gp.hyperparameters()
    check = gp.holdout_mae(theta, y, combination_keys(runs).to_numpy(), seed=seed)
    return gp, {**gp.hyperparameters(), "holdout": check}


def _measured_offsets(cal: pd.DataFrame, ref: pd.DataFrame, s_cal: float, s_ref: float):
    """Per combination run at both scales: theta, cheap mean, offset and its variance."""
    stats = {}
    for name, frame in (("cal", cal), ("ref", ref)):
        groups = frame.groupby(combination_keys(frame))
        stats[name] = pd.DataFrame({"mean": groups["aor"].mean(), "n": groups["aor"].count()}).join(
            groups[list(PARAMETERS)].first()
        )
    both = stats["ref"].merge(
        stats["cal"][["mean", "n"]], left_index=True, right_index=True, suffixes=("", "_cal")
    )
    unmatched = len(stats["ref"]) - len(both)
    offset = (both["mean_cal"] - both["mean"]).to_numpy()
    variance = s_cal**2 / both["n_cal"].to_numpy() + s_ref**2 / both["n"].to_numpy()
    return (
        both[list(PARAMETERS)].to_numpy(),
        both["mean_cal"].to_numpy(),
        offset,
        variance,
        unmatched,
    )


def reference_model(cal, ref, gp, lo, hi, scales, b_prior):
    """What the reference-scale runs teach: the offset model fitted on every combination run at
    both scales, the reference seed noise s_ref, and a description of both. `cal` / `ref`: ok
    heap runs (`ok_runs`) at the cheap and the reference scale; `gp` the cheap-scale emulator;
    scales = (f_cal, f_ref); b_prior = (b_mean, b_std)."""
    s_ref, pooled = pooled_seed_std(ref, "aor")
    source = f"pooled within-combination std of {pooled} reference combinations"
    if s_ref is None:  # the cheap-scale noise is the larger one: a cautious stand-in
        s_ref = gp.seed_noise
        source = (
            "the cheap-scale emulator's seed noise (fewer than 2 reference "
            "combinations with >= 2 ok seeds)"
        )
    theta_k, g_k, off_k, var_k, unmatched = _measured_offsets(cal, ref, gp.seed_noise, s_ref)
    offset = OffsetModel(lo, hi, *scales, *b_prior).fit(theta_k, g_k, off_k, var_k)
    info = {
        **offset.summary(),
        "unmatched_reference_combinations": int(unmatched),
        "measured": [
            {
                **dict(zip(PARAMETERS, map(float, t), strict=True)),
                "calibration_mean": float(g),
                "offset": float(o),
                "std": float(np.sqrt(v)),
            }
            for t, g, o, v in zip(theta_k, g_k, off_k, var_k, strict=True)
        ],
    }
    return offset, s_ref, source, info


def _heap_term(cal, ref, value, sigma_meas, n_meas, gp, lo, hi, scales, b_prior, target=None):
    """The heap term (reference scale, or `target`'s) and what the document says of its parts."""
    offset, s_ref, source, offset_info = reference_model(cal, ref, gp, lo, hi, scales, b_prior)
    term = heap_term("heap_aor", value, gp.predict, offset, sigma_meas, s_ref, n_meas, target)
    info = {**term.info, "value": float(value), "sigma_seed_ref_source": source}
    # at g_cal ~ y + offset_prior(y): the b-prior std near the measured AoR
    offset_info["prior_std_at_measured"] = float(offset.prior_std(value + offset.prior_mean(value)))
    return term, info, offset_info, offset


def likelihood_terms(cal_runs, ref_runs, lo, hi, scales, measurements, n_meas, b_prior, seed,
                     holdout: bool = True, target=None):  # fmt: skip
    """The likelihood's terms, one per measurement ((name, value, uncertainty) or a
    `Measurement`): the emulator of its column on the ok cheap runs and, for the heap, the
    offset model of the reference runs (and the `target` scale's map, a TargetScale, when the
    heap was measured beyond the reference scale). Returns (terms, the error model's
    observables / emulators / offset parts, (heap emulator, offset) or None). `holdout`:
    whether the emulators' summaries carry a hold-out check."""
    parts = {"observables": {}, "emulators": {}}
    terms, heap_parts = [], None
    for item in measurements:
        if isinstance(item, Measurement):
            item = (item.name, item.value, item.uncertainty)
        name, value, uncertainty = item
        if name not in COLUMNS:
            raise ValueError(f"unknown observable {name!r}: one of {', '.join(COLUMNS)}")
        sigma_meas = DEFAULT_UNCERTAINTY if uncertainty is None else float(uncertainty)
        cal = ok_runs(cal_runs, name)
        gp, parts["emulators"][name] = cheap_emulator(
            cal, COLUMNS[name][0], lo, hi, seed, holdout=holdout
        )
        if name == PRIMARY:
            term, info, parts["offset"], offset = _heap_term(
                cal, ok_runs(ref_runs, name), value, sigma_meas, n_meas, gp, lo, hi, scales,
                b_prior, target,
            )  # fmt: skip
            heap_parts = (gp, offset)
        else:  # the drum: one scale, no offset
            term = one_scale_term(name, value, gp.predict, sigma_meas, gp.seed_noise, n_meas)
            info = {
                **term.info,
                "value": float(value),
                "sigma_seed_source": "the drum emulator's fitted seed noise",
            }
        terms.append(term)
        parts["observables"][name] = info
    return terms, parts, heap_parts


#: the further columns of `draw_predictions` when the heap was measured at a target scale
TARGET_COLUMNS = ("target_mean", "target_sd")
#: the columns of `draw_predictions`, in order
PREDICTION_COLUMNS = (
    "calibration_mean", "calibration_sd", "emulator_sd", "offset_mean", "offset_sd",
    "reference_mean", "reference_sd", "total_sd",
)  # fmt: skip


def draw_predictions(gp, offset, theta, sigma_seed_ref, total_sd, target=None) -> pd.DataFrame:
    """What the error model predicts at parameters `theta` (n, 4), per point (deg):

    - calibration_mean / calibration_sd: one fresh heap run at the calibration scale (the
      emulator's mean; its latent std and the fitted seed noise in quadrature);
    - emulator_sd, offset_mean, offset_sd: the emulator's latent std and the offset model;
    - reference_mean / reference_sd: one fresh heap run at the reference scale (mean minus
      offset; emulator, offset and reference seed noise in quadrature);
    - total_sd: the heap term's likelihood std (with the measurement's own uncertainty), the
      denominator of the implausibility |measured - reference_mean| / total_sd;
    - with a `target` (a TargetScale) also target_mean / target_sd: one fresh heap run at the
      target scale (the reference seed noise standing for the target's), and the
      implausibility uses target_mean.
    """
    mu, s_cal = gp.predict(theta)
    off, s_off = offset.predict(theta, mu)
    values = (
        mu, np.sqrt(s_cal**2 + gp.seed_noise**2), s_cal, off, s_off, mu - off,
        np.sqrt(s_cal**2 + s_off**2 + sigma_seed_ref**2), np.asarray(total_sd, dtype=float),
    )  # fmt: skip
    frame = pd.DataFrame(dict(zip(PREDICTION_COLUMNS, values, strict=True)))
    if target is not None:
        g_t, s_t = target.predict(mu, s_cal, mu - off, s_off)
        frame[TARGET_COLUMNS[0]] = g_t
        frame[TARGET_COLUMNS[1]] = np.sqrt(s_t**2 + sigma_seed_ref**2)
    return frame


def reference_posterior(
    cal_runs: pd.DataFrame,
    ref_runs: pd.DataFrame | None,
    box_lo,
    box_hi,
    calibration_scale: float,
    reference_scale: float,
    measurements,
    n_meas: int = 1,
    n_points: int = 2**17,
    seed: int = 0,
    n_candidates: int = 0,
    b_mean: float = B_MEAN,
    b_std: float = B_STD,
    min_ess: float = MIN_ESS,
    max_points: int = MAX_POINTS,
    n_draws: int = N_DRAWS,
    sobol_base: int = N_BASE,
    priors: Mapping[str, ParameterPrior] | None = None,
    target_scale: float | None = None,
    exponent: tuple[float, float] = (P_MEAN, P_STD),
) -> tuple[dict, np.ndarray, pd.DataFrame]:
    """The posterior document, its resampled draws (n_draws, 4) and the error model's
    predictions at the draws (`draw_predictions`, one row per draw; None without a heap
    measurement). `priors`: the prior (`analyse`; None: uniform on the box).
    `target_scale`: the scale f the heap measurement was made at when larger than the
    reference scale (math.inf: the large-heap limit), with the scale law's `exponent`
    (mean, std) of target.py; None: the reference scale.

    `measurements`: (name, value, uncertainty) per observable (or `Measurement` objects),
    name 'heap_aor' (at the reference scale) or 'drum_aor' (one scale); uncertainty None means
    DEFAULT_UNCERTAINTY. `cal_runs` / `ref_runs`: one row per run with the 4 parameters, seed,
    status, aor (and drum_status, drum_aor); only ok rows with a finite value are used.
    Combinations are matched between the scales by their parameters to 10 significant digits.
    """
    start = time.perf_counter()
    lo, hi = np.asarray(box_lo, dtype=float), np.asarray(box_hi, dtype=float)
    error_model = {
        "likelihood": "y ~ N(g_ref, sigma_meas^2 + sigma_seed_ref^2/n_meas + s_cal^2 + s_off^2), "
        "g_ref = mu_cal - offset_mean; one-scale observables: N(mu, sigma_meas^2 + "
        "sigma_seed^2/n_meas + s^2); the terms' log-likelihoods add",
        "n_meas": n_meas,
    }
    target = None
    if target_scale is not None and target_scale != reference_scale:
        target = TargetScale(calibration_scale, reference_scale, target_scale, *exponent)
        error_model["likelihood"] += (
            "; the heap measured at the target scale: g_ref and the model stds mapped there by "
            "the scale law's continuation (target.py)"
        )
        error_model["target"] = target.summary()
    terms, parts, heap_parts = likelihood_terms(
        cal_runs, ref_runs, lo, hi, (calibration_scale, reference_scale), measurements,
        n_meas, (b_mean, b_std), seed, target=target,
    )  # fmt: skip
    error_model.update(parts)
    if not terms:
        raise ValueError("no measurements: give at least heap_aor")

    doc, post = analyse(
        terms,
        lo,
        hi,
        n_points=n_points,
        seed=seed,
        min_ess=min_ess,
        max_points=max_points,
        n_draws=n_draws,
        sobol_base=sobol_base,
        priors=priors,
    )
    predictions = None
    if heap_parts is not None:  # which uncertainty dominates where the posterior lives
        gp, offset = heap_parts
        heap = next(t for t in terms if t.name == PRIMARY)
        predictions = draw_predictions(
            gp, offset, post.draws, parts["observables"][PRIMARY]["sigma_seed_ref"],
            np.sqrt(heap.predict(post.draws)[1]), target,
        )  # fmt: skip
        error_model["at_draws"] = {
            "s_cal_mean": float(predictions["emulator_sd"].mean()),
            "s_off_mean": float(predictions["offset_sd"].mean()),
            "total_sd_mean": float(predictions["total_sd"].mean()),
        }
        if target is not None:  # what the posterior says of a fresh heap at the target scale
            error_model["at_draws"]["target_sd_mean"] = float(predictions["target_sd"].mean())
            error_model["at_draws"]["target_mean"] = float(predictions["target_mean"].mean())
    document = {
        "format": FORMAT,
        "scales": {
            "calibration": float(calibration_scale),
            "reference": float(reference_scale),
            **({} if target is None else {"target": target.summary()["target_scale"]}),
        },
        "box": {n: [float(a), float(b)] for n, a, b in zip(PARAMETERS, lo, hi, strict=True)},
        "error_model": error_model,
        **doc,
    }
    if n_candidates > 0:
        picks = spread_candidates(post.draws, (lo, hi), n_candidates, rng_seed=seed)
        document["candidates"] = [dict(zip(PARAMETERS, map(float, p), strict=True)) for p in picks]
    document["seconds"] = time.perf_counter() - start
    return document, post.draws, predictions
