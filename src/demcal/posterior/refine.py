"""Refinement waves and the posterior predictive check: run the simulator where the posterior
lives, and compare what it gives with what the error model predicted there.

A wave takes n points among the current posterior's resampled draws (after an implausibility
cut |measured - E[g_ref]| / total_sd <= `cut`): half spread along the draws' long directions
(the high-density region, not only its mode), half where the posterior's mass meets the
emulator's largest uncertainty (a greedy batch: the draw of largest latent variance, then the
variances shrunk by the emulator's own correlation with it, and again). Each runs once at the
calibration scale; the points of largest offset uncertainty (the same greedy choice) run once
more at the reference scale. The runs join the emulator's and the offset model's data and the
posterior is refitted (docs/posterior.md).

`check` compares runs at posterior points with the predictions the posterior made for them
(`demcal.posterior.stage.draw_predictions`, stored beside the samples):

- at the calibration scale (a wave, the loop's stopping criterion): the run against the
  emulator's predictive interval for one fresh run, and its implied reference-scale AoR
  (the run minus the offset model's mean) against the measurement;
- at the reference scale (the predictive check of the final posterior): the run against the
  predictive interval of one fresh reference-scale run, and against the measurement.

When the measurement belongs to a larger target scale (`target_mean` among the predictions),
the run's implied AoR is carried there by the predicted offset from its scale to the target,
and that is what the measurement is compared with.

It passes when at least `INSIDE_SHARE` of the ok runs lie inside their 90 % predictive
intervals and the mean (implied) reference-scale AoR lies within the tolerance of the
measurement. A wave's check (calibration scale) also needs that mean to be known: its standard
error std / sqrt(n) at most `CONCLUSIVE_SE` of the tolerance. Without it a wide posterior passes
by chance (runs scattered by 8 deg put their mean of 12 within 1 deg of the measurement about
one time in three), and the loop stops before the posterior is sharp.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.stats import norm

from demcal.parameters import PARAMETERS
from demcal.posterior.candidates import spread_candidates
from demcal.posterior.emulator import features
from demcal.posterior.likelihood import combination_keys
from demcal.posterior.offset import LENGTH_SCALE as OFFSET_LENGTH
from demcal.posterior.stage import PREDICTION_COLUMNS, TARGET_COLUMNS

#: central level of the predictive intervals a check counts runs inside
LEVEL = 0.90
#: share of ok runs inside their predictive interval for a check to pass
INSIDE_SHARE = 0.8
#: a wave's mean passes only when its standard error is at most this fraction of the tolerance
CONCLUSIVE_SE = 0.5
#: at calibration / reference scale: (predicted mean, predicted sd) columns of a run
SCALE_COLUMNS = {
    "calibration": ("calibration_mean", "calibration_sd"),
    "reference": ("reference_mean", "reference_sd"),
}


def implausibility(draws: pd.DataFrame, measured: float) -> np.ndarray:
    """|measured - reference_mean| / total_sd per draw (history matching's implausibility;
    target_mean instead where the measurement belongs to a larger target scale)."""
    mean = draws["target_mean" if "target_mean" in draws else "reference_mean"].to_numpy()
    return np.abs(measured - mean) / draws["total_sd"].to_numpy()


def matern52(r: np.ndarray) -> np.ndarray:
    """The correlation of a Matern 5/2 kernel at scaled distance r (the emulator's kernel)."""
    return (1.0 + np.sqrt(5.0) * r + 5.0 * r**2 / 3.0) * np.exp(-np.sqrt(5.0) * r)


def greedy_uncertain(frame, k, box, length_scales, column, taken=()) -> list[int]:
    """Rows of `frame` chosen one by one at the largest variance `column`**2, each choice
    shrinking the variances near it by 1 - rho^2 (rho: the Matern 5/2 correlation in the
    emulator's features, scaled by its length scales), as a run there would; `taken`: rows
    already chosen."""
    lo, hi = box
    x = features(frame[list(PARAMETERS)].to_numpy(), lo, hi) / np.asarray(length_scales)
    score = frame[column].to_numpy(dtype=float) ** 2
    chosen = []
    for i in [*taken, *([None] * k)]:
        if i is None:
            i = int(np.argmax(score))
            chosen.append(i)
        rho = matern52(np.sqrt(((x - x[i]) ** 2).sum(axis=1)))
        score = score * (1.0 - rho**2)
    return chosen


def wave_points(
    draws: pd.DataFrame,
    box,
    measured: float,
    n: int,
    n_reference: int,
    cut: float,
    seed: int,
    length_scales=(1.0, 1.0, 1.0, 1.0),
) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """n distinct plausible draws, half spread over the posterior's long directions, half at
    the emulator's largest uncertainty (`greedy_uncertain`; `length_scales` the emulator's),
    and the n_reference of them with the largest offset uncertainty (run at the reference
    scale too). Both frames hold the parameters and the predictions (PREDICTION_COLUMNS)."""
    draws = draws.reset_index(drop=True)
    keep = implausibility(draws, measured) <= cut
    plausible = draws[keep] if keep.any() else draws
    unique = plausible.drop_duplicates(subset=list(PARAMETERS)).reset_index(drop=True)
    lo, hi = box
    n_spread = min(len(unique), (n + 1) // 2)
    picks = spread_candidates(
        unique[list(PARAMETERS)].to_numpy(), (lo, hi), n_spread, rng_seed=seed
    )
    by_key = pd.Series(np.arange(len(unique)), index=combination_keys(unique).to_numpy())
    spread_rows = by_key.loc[
        combination_keys(pd.DataFrame(picks, columns=list(PARAMETERS))).to_numpy()
    ].tolist()
    extra = min(n - n_spread, len(unique) - n_spread)
    rows = spread_rows + greedy_uncertain(
        unique, extra, box, length_scales, "emulator_sd", spread_rows
    )
    points = unique.iloc[rows].reset_index(drop=True)
    offset_scale = np.full(len(PARAMETERS), OFFSET_LENGTH)
    reference = points.iloc[
        greedy_uncertain(points, min(n_reference, len(points)), box, offset_scale, "offset_sd")
    ].reset_index(drop=True)
    info = {
        "draws": len(draws),
        "distinct_draws": int(len(draws.drop_duplicates(subset=list(PARAMETERS)))),
        "implausibility_cut": float(cut),
        "plausible_draws": int(keep.sum()),
        "points": len(points),
        "spread_points": len(spread_rows),
        "reference_points": len(reference),
    }
    return points, reference, info


def random_points(draws: pd.DataFrame, n: int, seed: int) -> pd.DataFrame:
    """n posterior draws chosen at random (without replacement): the predictive check's."""
    rng = np.random.default_rng(seed)
    rows = rng.choice(len(draws), size=min(n, len(draws)), replace=False)
    return draws.iloc[np.sort(rows)].reset_index(drop=True)


def sample_frame(points: pd.DataFrame, packing_seed: int) -> pd.DataFrame:
    """The sample file of `points`: run 0..n-1, the parameters, packing seeds from packing_seed."""
    frame = pd.DataFrame({"run": np.arange(len(points))})
    for name in PARAMETERS:
        frame[name] = points[name].to_numpy(dtype=float)
    frame["seed"] = packing_seed + np.arange(len(points))
    return frame


def check(
    predictions: pd.DataFrame, table: pd.DataFrame, measured: float, tolerance: float, scale: str
) -> dict:
    """Runs at posterior points (`table`, the AoR table of their sample file, rows in run order)
    against the predictions made for them (`predictions`, same order); `scale` 'calibration'
    or 'reference' (module docstring). Returns the summary and one row per run."""
    mean_column, sd_column = SCALE_COLUMNS[scale]
    if len(table) != len(predictions):
        raise ValueError(f"{len(table)} runs for {len(predictions)} predicted points")
    aor = pd.to_numeric(table["aor"], errors="coerce").to_numpy(dtype=float)
    ok = (table["status"].to_numpy() == "ok") & np.isfinite(aor)
    mean, sd = predictions[mean_column].to_numpy(), predictions[sd_column].to_numpy()
    goal = "target_mean" if "target_mean" in predictions else "reference_mean"
    if goal == "target_mean":  # the run carried to the target scale by its predicted offset
        implied = aor - (mean - predictions["target_mean"].to_numpy())
    else:
        implied = aor - predictions["offset_mean"].to_numpy() if scale == "calibration" else aor
    z = norm.ppf(0.5 + LEVEL / 2)
    inside = np.abs(aor - mean) <= z * sd
    within = np.abs(implied - measured) <= tolerance
    rows = [
        {
            **{p: float(predictions[p].iloc[i]) for p in PARAMETERS},
            "status": str(table["status"].iloc[i]),
            "aor": float(aor[i]) if ok[i] else None,
            "predicted_mean": float(mean[i]),
            "predicted_sd": float(sd[i]),
            "implied_reference_aor": float(implied[i]) if ok[i] else None,
            "inside_interval": bool(inside[i]) if ok[i] else None,
            "within_tolerance": bool(within[i]) if ok[i] else None,
        }
        for i in range(len(table))
    ]
    n_ok = int(ok.sum())
    summary = {
        "scale": scale,
        # which scale the runs' implied AoR (compared with the measurement) is for
        "implied_at": "target" if goal == "target_mean" else "reference",
        "measured": float(measured),
        "tolerance": float(tolerance),
        "level": LEVEL,
        "runs": len(table),
        "ok": n_ok,
        "failed": {s: int(c) for s, c in pd.Series(table["status"][~ok]).value_counts().items()},
        # what the runs cost (DEM wall time of the runs, s), for the waves' budget
        "dem_wall_time": float(pd.to_numeric(table.get("wall_time"), errors="coerce").sum())
        if "wall_time" in table
        else None,
    }
    if n_ok == 0:
        return {**summary, "passed": False, "reason": "no ok run", "rows": rows}
    m_ok, sd_ok, implied_ok = mean[ok], sd[ok], implied[ok]
    reference_ok = predictions[goal].to_numpy()[ok]
    summary.update(
        {
            "mean": float(np.mean(implied_ok)),
            "std": float(np.std(implied_ok, ddof=1)) if n_ok > 1 else 0.0,
            # the spread the error model expects of these values: the runs' mean predictive
            # variance plus the spread of their predicted reference-scale means
            "predicted_std": float(np.sqrt(np.mean(sd_ok**2) + np.var(reference_ok))),
            "inside": int(inside[ok].sum()),
            "inside_share": float(inside[ok].mean()),
            "within_tolerance": int(within[ok].sum()),
            "emulator_sd_mean": float(predictions["emulator_sd"].to_numpy()[ok].mean()),
            "offset_sd_mean": float(predictions["offset_sd"].to_numpy()[ok].mean()),
            "mean_error": float(np.mean(aor[ok] - m_ok)),
        }
    )
    summary["mean_se"] = summary["std"] / np.sqrt(n_ok) if n_ok > 1 else None
    mean_holds = abs(summary["mean"] - measured) <= tolerance
    share_holds = summary["inside_share"] >= INSIDE_SHARE
    reasons = [
        f"mean {summary['mean']:.2f} deg {'within' if mean_holds else 'outside'} "
        f"{tolerance:g} deg of {measured:g}",
        f"{summary['inside']} of {n_ok} inside their {LEVEL:.0%} predictive intervals "
        f"({'>=' if share_holds else '<'} {INSIDE_SHARE:.0%})",
    ]
    known = True
    if scale == "calibration":
        se = summary["mean_se"]
        known = se is not None and se <= CONCLUSIVE_SE * tolerance
        reasons.append(
            f"the mean's standard error {'-' if se is None else f'{se:.2f}'} deg "
            f"{'<=' if known else '>'} {CONCLUSIVE_SE:g} x the tolerance"
        )
    summary["passed"] = bool(mean_holds and share_holds and known)
    summary["reason"] = "; ".join(reasons)
    return {**summary, "rows": rows}


def prediction_frame(points: pd.DataFrame) -> pd.DataFrame:
    """The parameters and predictions of `points`, as written beside a sample file."""
    targets = [c for c in TARGET_COLUMNS if c in points]  # a measurement beyond f_ref
    return points[[*PARAMETERS, *PREDICTION_COLUMNS, *targets]].reset_index(drop=True)


# ---- The stage functions of `demcal refine-samples`, `check-samples` and `posterior-check` ----


def measured_value(document: dict) -> float:
    """The measured heap AoR a posterior document was computed for."""
    return float(document["error_model"]["observables"]["heap_aor"]["value"])


def document_box(document: dict) -> tuple[np.ndarray, np.ndarray]:
    box = document["box"]
    return (np.array([box[p][0] for p in PARAMETERS]), np.array([box[p][1] for p in PARAMETERS]))


def refine_samples(document, draws, n, n_reference, cut, seed, packing_seeds):
    """A wave's sample files and predictions: {'calibration': (samples, predictions),
    'reference': (samples, predictions)}, and what the choice was made from.
    `packing_seeds` = (first calibration-scale seed, first reference-scale seed)."""
    length_scales = document["error_model"]["emulators"]["heap_aor"]["length_scales"]
    points, reference, info = wave_points(
        draws, document_box(document), measured_value(document), n, n_reference, cut, seed,
        length_scales,
    )  # fmt: skip
    files = {
        scale: (sample_frame(frame, first), prediction_frame(frame))
        for scale, frame, first in (
            ("calibration", points, packing_seeds[0]),
            ("reference", reference, packing_seeds[1]),
        )
    }
    return files, info


def check_samples(draws, n, seed, packing_seed):
    """The predictive check's sample file and predictions: n random posterior draws."""
    points = random_points(draws, n, seed)
    return sample_frame(points, packing_seed), prediction_frame(points)


def wave_history(wave_posteriors: list[dict], wave_checks: list[dict]) -> list[dict]:
    """Per wave k: the posterior fitted after it (wave 0: before any wave) - its 90 % widths,
    verdicts and error-model terms at its draws - and, for k >= 1, wave k's check of the
    posterior before it."""
    history = []
    for k, doc in enumerate(wave_posteriors):
        entry = {"wave": k}
        if doc.get("status") is None:
            entry.update(
                {
                    "width90_fraction": {
                        p: doc["intervals"][p]["width90_fraction"] for p in PARAMETERS
                    },
                    "verdicts": {p: doc["verdicts"][p]["verdict"] for p in PARAMETERS},
                    "at_draws": doc["error_model"].get("at_draws", {}),
                    "emulator_rows": doc["error_model"]["emulators"]["heap_aor"]["rows"],
                    "reference_combinations": doc["error_model"]["offset"][
                        "reference_combinations"
                    ],
                }
            )
        else:
            entry["status"] = doc["status"]
        if k >= 1 and k - 1 < len(wave_checks):
            entry["check"] = {
                key: value for key, value in wave_checks[k - 1].items() if key != "rows"
            }
        history.append(entry)
    return history
