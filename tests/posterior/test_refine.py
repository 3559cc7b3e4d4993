"""Refinement waves and the predictive check (demcal.posterior.refine) on cases with known
answers: which draws a wave may take, and when runs at posterior points pass the check."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from demcal.parameters import PARAMETERS
from demcal.posterior.refine import (
    INSIDE_SHARE,
    check,
    greedy_uncertain,
    implausibility,
    matern52,
    random_points,
    sample_frame,
    wave_points,
)
from demcal.posterior.stage import PREDICTION_COLUMNS

LO, HI = np.array([0.5, 0.0, 0.0, 0.0]), np.array([1.0, 1.0, 1.0, 1.0])
MEASURED = 33.0


def ridge_draws(n=2000, seed=0) -> pd.DataFrame:
    """Draws along mu_s + Bo = 0.6 (e and mu_r narrow) with an error model: reference_mean
    33 + 20 (mu_s + Bo - 0.6) (so the ridge reproduces the measurement), total_sd 1, offset 3."""
    rng = np.random.default_rng(seed)
    theta = LO + rng.random((n, 4)) * (HI - LO)
    theta[:, 0] = 0.75 + rng.normal(0, 0.02, n)
    theta[:, 2] = 0.5 + rng.normal(0, 0.02, n)
    theta[:, 1] = 0.6 * rng.random(n)
    theta[:, 3] = np.abs(0.6 - theta[:, 1] + rng.normal(0, 0.02, n))
    frame = pd.DataFrame(theta, columns=list(PARAMETERS))
    ref = MEASURED + 20 * (theta[:, 1] + theta[:, 3] - 0.6)
    values = {
        "calibration_mean": ref + 3.0, "calibration_sd": 0.9, "emulator_sd": 0.5,
        "offset_mean": 3.0, "offset_sd": 0.5, "reference_mean": ref, "reference_sd": 0.8,
        "total_sd": 1.0,
    }  # fmt: skip
    for column in PREDICTION_COLUMNS:
        frame[column] = np.broadcast_to(values[column], n).astype(float)
    return frame


def test_a_wave_takes_only_plausible_distinct_draws_spread_along_the_ridge() -> None:
    draws = ridge_draws()
    # a tail of implausible draws (reference_mean 10 sd away) that a wave must not spend runs on
    far = draws.sample(300, random_state=1).index
    draws.loc[far, "reference_mean"] = MEASURED + 10.0
    points, reference, info = wave_points(draws, (LO, HI), MEASURED, 10, 3, 3.0, seed=4)
    assert len(points) == 10 and len(reference) == 3
    assert info["plausible_draws"] == len(draws) - 300
    assert np.all(implausibility(points, MEASURED) <= 3.0)
    assert len(points.drop_duplicates(subset=list(PARAMETERS))) == 10
    # the reference points are some of the wave's points (the offset needs both scales)
    keys = {tuple(r) for r in points[list(PARAMETERS)].to_numpy()}
    assert all(tuple(r) in keys for r in reference[list(PARAMETERS)].to_numpy())
    # spread: the points reach over most of the ridge (mu_s of the draws spans 0-0.6)
    assert points["sliding_friction"].max() - points["sliding_friction"].min() > 0.35
    # deterministic for a seed
    again, _, _ = wave_points(draws, (LO, HI), MEASURED, 10, 3, 3.0, seed=4)
    pd.testing.assert_frame_equal(points, again)


def test_without_a_plausible_draw_the_wave_falls_back_to_all_draws() -> None:
    draws = ridge_draws(400)
    draws["reference_mean"] = MEASURED + 50.0
    points, _, info = wave_points(draws, (LO, HI), MEASURED, 5, 2, 3.0, seed=0)
    assert info["plausible_draws"] == 0 and len(points) == 5


def test_the_sample_file_runs_the_points_with_consecutive_seeds() -> None:
    points = random_points(ridge_draws(100), 8, seed=3)
    samples = sample_frame(points, 1000)
    assert list(samples.columns) == ["run", *PARAMETERS, "seed"]
    assert samples["run"].tolist() == list(range(8))
    assert samples["seed"].tolist() == list(range(1000, 1008))
    np.testing.assert_array_equal(samples[list(PARAMETERS)], points[list(PARAMETERS)])
    assert len(points.drop_duplicates()) == 8  # without replacement


def _predictions(n, mean=36.0, sd=1.0, offset=3.0):
    frame = pd.DataFrame({p: np.linspace(0.1, 0.9, n) for p in PARAMETERS})
    for column, value in {
        "calibration_mean": mean, "calibration_sd": sd, "emulator_sd": 0.4, "offset_mean": offset,
        "offset_sd": 0.3, "reference_mean": mean - offset, "reference_sd": sd, "total_sd": sd,
    }.items():  # fmt: skip
        frame[column] = value
    return frame


def _table(aor, status=None):
    status = status or ["ok"] * len(aor)
    return pd.DataFrame({"run": range(len(aor)), "status": status, "aor": aor})


def test_runs_that_scatter_as_predicted_around_the_measurement_pass() -> None:
    # calibration scale: predicted 36 +- 1 (one run), offset 3: implied reference = aor - 3
    aor = [35.2, 36.4, 36.9, 35.6, 36.1, 35.0, 37.0, 36.3]
    out = check(_predictions(8), _table(aor), MEASURED, 1.0, "calibration")
    assert out["passed"], out["reason"]
    assert out["inside"] == 8 and out["ok"] == 8
    assert out["mean"] == pytest.approx(np.mean(aor) - 3.0)
    assert out["within_tolerance"] == sum(abs(a - 3 - MEASURED) <= 1 for a in aor)


def test_a_biased_posterior_fails_the_check_on_its_mean() -> None:
    # the runs come out 3 deg above what the posterior predicted: inside its wide intervals
    # (sd 3) but their mean misses the measurement by more than the tolerance
    aor = [39.1, 38.5, 39.6, 38.8, 39.3, 38.9]
    out = check(_predictions(6, sd=3.0), _table(aor), MEASURED, 1.0, "calibration")
    assert out["inside_share"] >= INSIDE_SHARE
    assert not out["passed"] and "outside" in out["reason"]


def test_an_overconfident_posterior_fails_the_check_on_its_intervals() -> None:
    # the mean is right but the runs scatter 5x wider than the predicted sd of 0.3 deg
    aor = [33.0 + d for d in (-1.5, 1.4, -1.2, 1.6, -0.9, 1.1, 0.0, -1.3, 1.2, -0.2)]
    out = check(_predictions(10, mean=33.0, sd=0.3, offset=0.0), _table(aor), MEASURED, 1.0,
                "reference")  # fmt: skip
    assert abs(out["mean"] - MEASURED) <= 1.0
    assert out["inside_share"] < INSIDE_SHARE and not out["passed"]


def test_failed_runs_are_counted_apart_and_never_enter_the_statistics() -> None:
    aor = [33.1, np.nan, 32.8, 33.4]
    status = ["ok", "unstable", "ok", "ok"]
    out = check(_predictions(4, mean=33.0, offset=0.0), _table(aor, status), MEASURED, 1.0,
                "reference")  # fmt: skip
    assert out["ok"] == 3 and out["failed"] == {"unstable": 1}
    assert out["mean"] == pytest.approx(np.mean([33.1, 32.8, 33.4]))
    assert out["rows"][1]["aor"] is None and out["rows"][1]["inside_interval"] is None
    nothing = check(_predictions(2), _table([np.nan, np.nan], ["timeout"] * 2), MEASURED, 1.0,
                    "reference")  # fmt: skip
    assert not nothing["passed"] and nothing["reason"] == "no ok run"


def test_a_wave_whose_mean_is_within_the_tolerance_by_chance_does_not_stop_the_loop() -> None:
    """Runs of a wide posterior scattered by ~8 deg (inside its intervals of sd 8) whose mean of
    12 falls within 1 deg of the measurement: its standard error 2.4 deg > 0.5 deg, so the wave
    does not pass; the same runs as a final (reference-scale) check meet its criterion."""
    spread = [-11.0, 9.5, -6.0, 8.0, -3.5, 12.0, -9.0, 4.5, -12.5, 7.0, 1.5, -0.5]
    aor = [36.0 + d for d in spread]  # implied reference AoR = aor - 3, mean 33 - 0.04
    wave = check(_predictions(12, sd=8.0), _table(aor), MEASURED, 1.0, "calibration")
    assert abs(wave["mean"] - MEASURED) <= 1.0 and wave["inside_share"] >= INSIDE_SHARE
    assert wave["mean_se"] == pytest.approx(np.std(aor, ddof=1) / np.sqrt(12))
    assert not wave["passed"] and "standard error 2." in wave["reason"]
    final = check(_predictions(12, mean=33.0, sd=8.0, offset=0.0), _table([a - 3 for a in aor]),
                  MEASURED, 1.0, "reference")  # fmt: skip
    assert final["passed"], final["reason"]


def test_runs_and_predictions_must_match_one_to_one() -> None:
    with pytest.raises(ValueError, match="3 runs for 4"):
        check(_predictions(4), _table([33.0] * 3), MEASURED, 1.0, "reference")


def test_the_uncertainty_picks_go_where_the_emulator_knows_least_and_spread_out() -> None:
    # draws in two blobs: the emulator is sure at one (sd 0.5) and unsure at the other (sd 4)
    rng = np.random.default_rng(2)
    sure = np.array([0.6, 0.2, 0.2, 0.2]) + rng.normal(0, 0.01, (200, 4))
    unsure = np.array([0.9, 0.7, 0.7, 0.7]) + rng.normal(0, 0.05, (200, 4))
    frame = pd.DataFrame(np.vstack([sure, unsure]), columns=list(PARAMETERS))
    frame["emulator_sd"] = np.r_[np.full(200, 0.5), np.full(200, 4.0)]
    picks = greedy_uncertain(frame, 4, (LO, HI), [0.3] * 4, "emulator_sd")
    assert len(set(picks)) == 4 and all(i >= 200 for i in picks)
    # each pick shrinks the variance near it: the picks keep their distance from each other
    x = frame.iloc[picks].to_numpy()[:, :4]
    gaps = [np.linalg.norm(x[i] - x[j]) for i in range(4) for j in range(i)]
    typical = np.median(np.linalg.norm(unsure - unsure.mean(axis=0), axis=1))
    assert min(gaps) > typical
    # a point already taken (a run there) turns the next choice away from it
    near = greedy_uncertain(frame, 1, (LO, HI), [0.3] * 4, "emulator_sd", taken=[picks[0]])
    assert near[0] != picks[0]
    assert matern52(np.array([0.0]))[0] == 1.0 and matern52(np.array([3.0]))[0] < 0.05
