"""The iteration state: posterior summary, best and most probable samples, counts, flags."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.stats import truncnorm

from demcal.calibrate.grainlearning import FilterSettings, run_iteration
from demcal.calibrate.mixture import Mixture, fit_mixture
from demcal.calibrate.sampling import draw_samples
from demcal.calibrate.state import build_state, posterior_draws, posterior_intervals
from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS, ParameterRanges
from demcal.stats import weighted_quantiles
from demcal.tables import TABLE_COLUMNS, read_table
from tests.calibrate.calibrate_toy import DEFAULT_BOX, TARGET, table_frame, toy_aor


def make_state(sigma_tol: float = 1e-3):
    theta = draw_samples(DEFAULT_BOX, "halton", 12)
    aor = toy_aor(theta)
    aor[3] = np.nan
    table = table_frame(theta, aor)
    settings = FilterSettings(sigma_tol=sigma_tol)
    result = run_iteration(theta, aor, np.array([TARGET]), DEFAULT_BOX, settings, 12, seed=0)
    state = build_state(
        material="toy",
        attempt="default",
        iteration=0,
        table_path="t.csv",
        table=table,
        target=TARGET,
        ranges=DEFAULT_BOX,
        settings=settings,
        result=result,
        seed=0,
        packing_seed=9,
        next_samples_path="next.csv",
    )
    return theta, aor, state


def test_state_summarises_the_posterior():
    theta, aor, state = make_state()
    json.dumps(state, allow_nan=False)  # strictly JSON-serialisable
    w = np.asarray(state["weights"])
    mean = (w[:, None] * theta).sum(axis=0)
    std = np.sqrt((w[:, None] * (theta - mean) ** 2).sum(axis=0))
    for i, name in enumerate(PARAMETERS):
        assert state["posterior"]["mean"][name] == pytest.approx(mean[i])
        assert state["posterior"]["cov"][name] == pytest.approx(std[i] / mean[i])
    error = np.abs(aor - TARGET)
    assert state["best"]["run"] == int(np.nanargmin(error))
    assert state["best"]["abs_error"] == pytest.approx(np.nanmin(error))
    assert state["most_probable"]["run"] == int(np.argmax(w))
    assert state["counts"] == {"runs": 12, "failed": 1} and w[3] == 0.0
    assert state["sigma_bracket"]["flag"] == "inside" and state["ess"] == pytest.approx(0.3)
    assert state["next_samples"] == {"path": "next.csv", "n": 12}
    assert state["proposal"] == {"correction_requested": "none", "correction_applied": False,
                                 "mode": "uniform"}  # fmt: skip


def test_converged_flag_follows_sigma_tol():
    # Twelve Halton samples of the toy model give sigma ~ 1.3e-3 at ESS = 0.3.
    _, _, state = make_state(sigma_tol=1e-3)
    assert state["sigma"] > 1e-3 and state["converged"] is False
    _, _, loose = make_state(sigma_tol=2e-3)
    assert loose["converged"] is True and loose["sigma"] == state["sigma"]


def test_read_table_rejects_ok_row_without_aor(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text(f"{','.join(TABLE_COLUMNS)}\n0,0.5,0.1,0.1,0.1,0,ok,,,,,10,5,0.1,1.0\n")
    with pytest.raises(ConfigError, match=r"t\.csv.*'aor'"):
        read_table(path)


BOX = ParameterRanges((0.5, 0.0, 0.0, 0.0), (1.0, 1.0, 0.5, 1.0))
TRUTH = np.array([0.8, 0.4, 0.02, 0.6])  # rolling friction close to its lower bound


def mixture_state(mixture: Mixture, box: ParameterRanges = BOX) -> dict:
    """The part of a state file that posterior_draws reads, as read back from JSON."""
    return json.loads(json.dumps({"ranges": box.as_dict(), "mixture": mixture.to_dict(box)}))


def test_posterior_draws_are_the_mixture_truncated_to_the_box():
    # one Gaussian with a diagonal covariance: each marginal of the truncated mixture is a
    # truncated normal whose quantiles scipy knows
    mean = BOX.to_unit(TRUTH[None])[0]
    std = np.array([0.05, 0.04, 0.06, 0.03])
    state = mixture_state(Mixture(np.array([1.0]), mean[None], np.diag(std**2)[None]))
    draws = posterior_draws(state, 20_000, seed=3)
    assert draws.shape == (20_000, 4)
    assert np.all((draws > BOX.lower_array) & (draws < BOX.upper_array))
    q = np.array([0.025, 0.5, 0.975])
    width = BOX.upper_array - BOX.lower_array
    for i in range(4):
        a, b = (0.0 - mean[i]) / std[i], (1.0 - mean[i]) / std[i]
        expected = BOX.lower_array[i] + width[i] * truncnorm.ppf(q, a, b, mean[i], std[i])
        got = weighted_quantiles(draws[:, i], None, q)
        np.testing.assert_allclose(got, expected, atol=0.01 * width[i])
    np.testing.assert_array_equal(draws, posterior_draws(state, 20_000, seed=3))
    assert not np.array_equal(draws, posterior_draws(state, 20_000, seed=4))


def test_posterior_draws_of_a_narrow_weighted_ensemble_contain_the_truth():
    # a later iteration: samples drawn around the truth (std 0.1 of each range, inside the box)
    # and likelihood weights that are a bump of std 0.05 at the truth; the posterior is their
    # product, std 1 / sqrt(1/0.1^2 + 1/0.05^2) = 0.045 of each range, centred at the truth
    # (truncated at the lower bound for rolling friction)
    center = BOX.to_unit(TRUTH[None])[0]
    rng = np.random.default_rng(1)
    unit = center + 0.1 * rng.standard_normal((6000, 4))
    unit = unit[np.all((unit > 0) & (unit < 1), axis=1)][:2000]
    weights = np.exp(-0.5 * np.sum((unit - center) ** 2, axis=1) / 0.05**2)
    state = mixture_state(fit_mixture(unit, weights / weights.sum(), 1, seed=0))
    draws = posterior_draws(state, 4000, seed=7)
    assert np.all((draws > BOX.lower_array) & (draws < BOX.upper_array))
    low, high = weighted_quantiles(draws, None, [0.025, 0.975])
    assert np.all((low < TRUTH) & (TRUTH < high))
    assert np.all((high - low) / (BOX.upper_array - BOX.lower_array) < 0.25)
    intervals = posterior_intervals(state, 0.95, 4000, seed=7)
    assert [intervals[p]["lower"] for p in PARAMETERS] == pytest.approx(low.tolist())
    assert [intervals[p]["upper"] for p in PARAMETERS] == pytest.approx(high.tolist())


def test_posterior_draws_hold_zero_width_ranges():
    box = ParameterRanges((0.7, 0.0, 0.0, 0.0), (0.7, 1.0, 1.0, 1.0))
    mixture = Mixture(np.array([1.0]), np.full((1, 4), 0.5), (np.eye(4) * 0.01)[None])
    draws = posterior_draws(mixture_state(mixture, box), 50, seed=0)
    assert np.all(draws[:, 0] == 0.7) and np.all((draws[:, 1:] > 0) & (draws[:, 1:] < 1))


def test_weighted_quantiles_by_hand():
    values = np.array([3.0, 1.0, 2.0, 10.0])
    weights = np.array([2.0, 1.0, 1.0, 0.0])  # 10 has no weight and is ignored
    # sorted 1, 2, 3 with weights 1/4, 1/4, 1/2 sit at 1/8, 3/8, 3/4
    q = weighted_quantiles(values, weights, [0.0, 0.125, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_allclose(q, [1.0, 1.0, 1.5, 2.0 + 0.125 / 0.375, 3.0, 3.0])
    columns = weighted_quantiles(np.stack([values, -values], axis=1), weights, [0.75])
    # -3, -2, -1 with weights 1/2, 1/4, 1/4 sit at 1/4, 5/8, 7/8
    np.testing.assert_allclose(columns, [[3.0, -2.0 + 0.125 / 0.25]])
    with pytest.raises(ValueError):
        weighted_quantiles(values, np.zeros(4), [0.5])


def test_state_records_target_and_noise_floor():
    _, _, state = make_state()
    assert state["target"] == {"aor": TARGET, "measured_aor": TARGET, "scale_correction": 0.0}
    assert state["settings"]["aor_noise"] == FilterSettings().aor_noise
    assert state["sigma_floor"] == pytest.approx((FilterSettings().aor_noise / TARGET) ** 2)
    assert state["sigma_used"] == max(state["sigma_solved"], state["sigma_floor"])
    assert set(state) >= {"ess_used", "floor_applied", "converged_by"}
