"""The target scale: the scale law tan AoR = a + b f^-p continued past the reference scale, its
error propagation, the fit of p, the parsing of `--target-scale`, and a posterior whose heap
was measured at f = 30 in a synthetic world that obeys the law."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS
from demcal.posterior import reference_posterior
from demcal.posterior.target import P_MEAN, P_STD, TargetScale, fit_exponent, parse_target_scale
from demcal.scale.law import ScalePoint, fit_law


def law_aor(a, b, p, f):
    return np.degrees(np.arctan(a + b * np.asarray(f, dtype=float) ** -p))


def test_the_continuation_with_p_1_is_the_two_point_1_over_f_law():
    g8, g15 = 38.36, 32.95
    law = fit_law([ScalePoint(8, g8, None), ScalePoint(15, g15, None)])
    for f in (20.0, 30.0, math.inf):
        mean, _ = TargetScale(8, 15, f, 1.0, 0.0).predict(g8, 0.0, g15, 0.0)
        assert float(mean) == pytest.approx(law.predict(f)[0], abs=1e-9)


@pytest.mark.parametrize("p", [0.35, 0.526, 0.8])
def test_the_continuation_is_exact_on_the_law_itself(p):
    a, b = 0.45, 2.2
    g8, g15 = law_aor(a, b, p, 8), law_aor(a, b, p, 15)
    for f in (30.0, 145.0, math.inf):
        mean, _ = TargetScale(8, 15, f, p, 0.0).predict(g8, 0.0, g15, 0.0)
        assert float(mean) == pytest.approx(float(law_aor(a, b, p, f)), abs=1e-9)


def test_at_the_reference_scale_the_target_is_the_reference_unchanged():
    mean, std = TargetScale(8, 15, 15).predict(40.0, 0.6, 35.0, 0.8)
    assert float(mean) == pytest.approx(35.0)
    assert float(std) == pytest.approx(1.0)  # sqrt(0.6^2 + 0.8^2): no extrapolation term


def test_the_linearised_std_matches_monte_carlo():
    target = TargetScale(8, 15, 60, exponent=0.5, exponent_std=0.12)
    g8, s_cal, g15, s_off = 40.0, 0.5, 35.0, 0.7
    _, std = target.predict(g8, s_cal, g15, s_off)
    rng = np.random.default_rng(3)
    n = 200_000
    shift, eps = rng.normal(0, s_cal, n), rng.normal(0, s_off, n)
    p = rng.normal(0.5, 0.12, n)
    samples = [
        TargetScale(8, 15, 60, pi, 0.0).predict(g8 + d, 0.0, g15 + d - e, 0.0)[0]
        for pi, d, e in zip(p[:4000], shift[:4000], eps[:4000], strict=True)
    ]
    assert float(std) == pytest.approx(np.std(samples), rel=0.08)


def test_the_extrapolation_uncertainty_grows_with_the_target_scale():
    stds = [float(TargetScale(8, 15, f).predict(40.0, 0.0, 35.0, 0.0)[1]) for f in (20, 30, 145)]
    assert 0 < stds[0] < stds[1] < stds[2]


def test_fit_exponent_recovers_a_known_law():
    f = np.array([6.0, 8, 10, 12, 15, 20, 30])
    fit = fit_exponent(f, law_aor(0.5, 2.0, 0.6, f), np.full(len(f), 0.2))
    assert fit["p"] == pytest.approx(0.6, abs=1e-4)
    assert fit["a"] == pytest.approx(0.5, abs=1e-4)
    assert fit["limit"] == pytest.approx(math.degrees(math.atan(0.5)), abs=0.01)
    with pytest.raises(ValueError, match="four scales"):
        fit_exponent([8, 15, 30], [40, 35, 31], [0.2] * 3)


def test_parse_target_scale():
    assert parse_target_scale("reference", 1.2e-4, 15, "x") == 15
    assert parse_target_scale("limit", 1.2e-4, 15, "x") == math.inf
    assert parse_target_scale("30", 1.2e-4, 15, "x") == 30
    assert parse_target_scale("24mm", 1.2e-4, 15, "x") == pytest.approx(200.0)
    for bad in ("10", "abc", "0.5mm", "nan"):
        with pytest.raises(ConfigError, match="--target-scale: key 'target_scale'.*allowed"):
            parse_target_scale(bad, 1.2e-4, 15, "--target-scale")


# ---- a posterior at f = 30 in a world that obeys tan AoR = tan g_8 - b (8^-p - f^-p) ----
LO, HI = np.array([0.1, 0.1, 0.01, 0.0]), np.array([0.9, 1.0, 0.5, 1.0])
TRUTH = np.array([[0.5, 0.6, 0.2, 0.45]])


def world(theta, f):
    u = (theta - LO) / (HI - LO)
    g8 = 26.0 + 16.0 * u[:, 1] + 6.0 * u[:, 3]
    b = 0.8 + 1.6 * u[:, 3]  # the adhesive combinations fall faster with the heap's size
    tan = np.tan(np.radians(g8)) - b * (8.0**-P_MEAN - f**-P_MEAN)
    return np.degrees(np.arctan(tan))


def runs(combos, seeds, f, noise, rng):
    theta = np.repeat(combos, seeds, axis=0)
    frame = pd.DataFrame(theta, columns=list(PARAMETERS))
    frame["seed"] = np.tile(np.arange(seeds), len(combos))
    frame["status"] = "ok"
    frame["aor"] = world(theta, f) + rng.normal(0.0, noise, len(theta))
    return frame


def test_a_posterior_at_the_target_scale_holds_the_truth_and_predicts_its_heap():
    rng = np.random.default_rng(11)
    cal = runs(LO + rng.random((120, 4)) * (HI - LO), 2, 8.0, 0.5, rng)
    ref = runs(LO + rng.random((40, 4)) * (HI - LO), 3, 15.0, 0.3, rng)
    measured = float(world(TRUTH, 30.0)[0])
    # b_mean: this world's mean slope in 1/f terms (b (8^-p - 15^-p) / (1/8 - 1/15) = 2.6)
    common = dict(n_meas=3, n_points=2**15, b_mean=2.6, b_std=0.8)
    doc, draws, predictions = reference_posterior(
        cal, ref, LO, HI, 8.0, 15.0, [("heap_aor", measured, 0.3)], target_scale=30.0, **common
    )
    assert doc["scales"]["target"] == 30.0
    assert doc["error_model"]["target"]["exponent"] == P_MEAN
    # sliding friction and the Bond number decide this heap; the truth lies in both intervals
    for j in (1, 3):
        iv = doc["intervals"][PARAMETERS[j]]
        assert iv["p05"] <= TRUTH[0, j] <= iv["p95"], PARAMETERS[j]
    # the draws' heaps at f = 30 centre on the measurement, those at f = 15 lie above it
    at_30 = world(draws, 30.0)
    assert abs(at_30.mean() - measured) < 1.0
    assert predictions["target_mean"].mean() == pytest.approx(measured, abs=1.0)
    assert (predictions["reference_mean"] - predictions["target_mean"]).mean() > 1.5
    # read as a reference-scale value instead, the same number calls for a flatter powder
    doc15, draws15, _ = reference_posterior(
        cal, ref, LO, HI, 8.0, 15.0, [("heap_aor", measured, 0.3)], **common
    )
    assert "target" not in doc15["scales"]
    assert world(draws15, 30.0).mean() < measured - 1.5


def test_from_means_propagates_independent_seed_errors():
    target = TargetScale(8, 15, 30, exponent=0.5, exponent_std=0.0)
    g_t, sd = target.from_means(40.0, 0.3, 35.0, 0.2)
    h = 1e-5
    d_cal = (target.from_means(40.0 + h, 0, 35.0, 0)[0] - g_t) / h
    d_ref = (target.from_means(40.0, 0, 35.0 + h, 0)[0] - g_t) / h
    assert d_cal < 0 < d_ref  # a steeper small heap means a flatter large one, at equal g_ref
    assert float(sd) == pytest.approx(float(np.hypot(0.3 * d_cal, 0.2 * d_ref)), rel=1e-4)


def test_the_exponent_prior_is_the_scale_studys():
    """P_MEAN and P_STD are the mean and std of the per-set exponents of the heaps in docs/data
    (`python -m studies.scale_study --exponent ...`), so the constants cannot drift from them."""
    from studies.scale_study import exponent_table

    data = Path(__file__).resolve().parents[2] / "docs" / "data"
    table = exponent_table([str(data / "scale_study.jsonl"), str(data / "large_heaps.jsonl")])
    assert sorted(table["set"]) == ["A", "B", "D", "R"]
    assert table["p"].mean() == pytest.approx(P_MEAN, abs=5e-4)
    assert table["p"].std(ddof=1) == pytest.approx(P_STD, abs=5e-4)
