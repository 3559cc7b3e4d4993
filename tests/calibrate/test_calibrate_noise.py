"""The noise floor of the filter: the posterior never uses a sigma below the seed noise.

The noisy toy: AoR = 20 + 10 mu_s + 15 mu_r plus Gaussian "seed" noise of 0.8 deg (the measured
seed std at f = 8), 12 samples per iteration, 7 iterations. With the floor the ensemble keeps
many weighted samples and its spread; without it (aor_noise = 0) the ESS sigma ratchets below
the noise, the weights rank noise, and the ensemble collapses onto a point.
"""

from __future__ import annotations

import numpy as np
import pytest

from demcal.calibrate.grainlearning import (
    FilterSettings,
    posterior_weights,
    relative_misfit,
    run_iteration,
    solve_sigma,
)
from demcal.calibrate.sampling import draw_samples
from demcal.calibrate.state import build_state
from demcal.errors import ConfigError
from tests.calibrate.calibrate_toy import DEFAULT_BOX, TARGET, table_frame, toy_aor

N, ITERATIONS, NOISE = 12, 7, 0.8


def noisy_study(aor_noise: float, seed: int):
    """States of a noisy-toy study and the samples drawn after its last iteration."""
    rng = np.random.default_rng(seed)
    settings = FilterSettings(aor_noise=aor_noise)
    theta = draw_samples(DEFAULT_BOX, "halton", N)
    sigma = proposal = None
    states, results = [], []
    for k in range(ITERATIONS):
        aor = toy_aor(theta) + rng.normal(0.0, NOISE, N)
        y = np.array([TARGET])
        result = run_iteration(
            theta, aor, y, DEFAULT_BOX, settings, N, 100 * seed + k, sigma, proposal
        )
        states.append(
            build_state(
                material="toy",
                attempt="default",
                iteration=k,
                table_path=f"iter_{k}.csv",
                table=table_frame(theta, aor),
                target=TARGET,
                ranges=DEFAULT_BOX,
                settings=settings,
                result=result,
                seed=k,
                packing_seed=0,
                next_samples_path=f"iter_{k + 1}.csv",
            )
        )
        results.append(result)
        theta, sigma, proposal = result.next_samples, result.sigma.sigma, result.mixture
    return states, results, theta


def weighted_samples(weights) -> int:
    """Samples that enter the mixture fit: at least one copy, w >= 1 / (10 N)."""
    return int(np.sum(np.asarray(weights) >= 1.0 / (10 * len(weights))))


def unit_spread(theta) -> float:
    """Mean std of the samples over the four parameters, in the unit box."""
    return float(DEFAULT_BOX.to_unit(theta).std(axis=0).mean())


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_noise_floor_keeps_the_ensemble_spread(seed):
    states, _, last = noisy_study(NOISE, seed)
    floor = (NOISE / TARGET) ** 2
    for state in states:
        # the floor is applied and recorded
        assert state["sigma_floor"] == pytest.approx(floor, rel=1e-12)
        assert state["settings"]["aor_noise"] == NOISE
        assert state["sigma"] == state["sigma_solved"]
        assert state["sigma_used"] == max(state["sigma_solved"], floor)
        assert state["floor_applied"] is (state["sigma_solved"] < floor)
        assert state["ess_used"] >= state["ess"] - 1e-12  # a wider sigma only raises the ESS
    later = states[1:]
    # after the Halton start the ESS sigma is below the noise: the floor sets the posterior
    assert all(s["floor_applied"] for s in later)
    assert min(s["ess_used"] for s in later) >= 0.5
    assert min(weighted_samples(s["weights"]) for s in later) >= 8
    assert unit_spread(last) > 0.02
    # convergence stays detectable although the floor holds sigma_used constant
    assert any(s["converged"] for s in states)
    assert {s["converged_by"] for s in states if s["converged"]} <= {"sigma_tol", "noise_floor"}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_without_the_floor_the_same_study_collapses(seed):
    states, _, last = noisy_study(0.0, seed)
    _, _, floored = noisy_study(NOISE, seed)
    later = states[1:]
    assert all(s["sigma_used"] == s["sigma_solved"] and not s["floor_applied"] for s in states)
    assert all(s["sigma_floor"] == 0.0 for s in states)
    # the solved sigma cannot grow again, so noise drives the ESS below its target ...
    assert min(s["ess_used"] for s in later) < 0.2
    # ... few samples keep weight ...
    assert min(weighted_samples(s["weights"]) for s in later) <= 3
    # ... and the drawn samples shrink onto a point
    assert unit_spread(last) < 0.01
    assert unit_spread(last) < 0.2 * unit_spread(floored)


def test_floor_zero_is_the_unfloored_filter_exactly():
    theta = draw_samples(DEFAULT_BOX, "halton", 20)
    aor = toy_aor(theta) + np.random.default_rng(5).normal(0.0, NOISE, 20)
    y = np.array([TARGET])
    off = run_iteration(theta, aor, y, DEFAULT_BOX, FilterSettings(aor_noise=0.0), 20, 3)
    r = relative_misfit(aor, y)
    solved = solve_sigma(r, 0.3, 1e-12, 1e6)
    assert off.sigma == solved and off.sigma_used == solved.sigma and not off.floor_applied
    np.testing.assert_array_equal(off.weights, posterior_weights(r, solved.sigma))
    # a floor above the solved sigma changes the weights to those at the floor, nothing else
    noise = 2.0 * TARGET * np.sqrt(solved.sigma)
    on = run_iteration(theta, aor, y, DEFAULT_BOX, FilterSettings(aor_noise=noise), 20, 3)
    assert on.sigma == solved and on.floor_applied
    assert on.sigma_used == pytest.approx(4.0 * solved.sigma, rel=1e-12)
    np.testing.assert_array_equal(on.weights, posterior_weights(r, on.sigma_used))
    assert on.ess_used > off.ess_used


def test_converged_by_noise_floor_when_the_floor_exceeds_sigma_tol():
    theta = draw_samples(DEFAULT_BOX, "halton", 12)
    aor = toy_aor(theta)
    y = np.array([TARGET])
    solved = solve_sigma(relative_misfit(aor, y), 0.3, 1e-12, 1e6).sigma
    above = TARGET * np.sqrt(2.0 * solved)  # floor = 2 x solved sigma
    tight = FilterSettings(sigma_tol=0.5 * solved, aor_noise=above)
    result = run_iteration(theta, aor, y, DEFAULT_BOX, tight, 12, 0)
    assert result.converged and result.converged_by == "noise_floor"
    no_floor = FilterSettings(sigma_tol=0.5 * solved, aor_noise=0.0)
    assert not run_iteration(theta, aor, y, DEFAULT_BOX, no_floor, 12, 0).converged
    loose = FilterSettings(sigma_tol=2.0 * solved, aor_noise=above)
    assert run_iteration(theta, aor, y, DEFAULT_BOX, loose, 12, 0).converged_by == "sigma_tol"


@pytest.mark.parametrize(
    ("values", "key", "allowed"),
    [
        ({"aor_noise": -0.1}, "--aor-noise", "a number in [0, 90]"),
        ({"ess_target": 1.5}, "--ess-target", "a number in (0, 1]"),
        ({"proposal_correction": "x"}, "--proposal-correction", "one of none, gmm"),
        ({"sigma_min": 1.0, "sigma_max": 0.5}, "--sigma-min/--sigma-max", "sigma_min < sigma_max"),
        ({"sigma_max": float("inf")}, "--sigma-max", "a finite number"),
        ({"max_components": -1}, "--max-components", "an integer >= 0"),
    ],
)
def test_filter_settings_checks_come_from_the_schema(values, key, allowed):
    with pytest.raises(ConfigError) as info:
        FilterSettings.from_options(values, "<command line>", lambda k: "--" + k.replace("_", "-"))
    assert info.value.key == key and allowed in info.value.allowed
    assert info.value.file == "<command line>"
    with pytest.raises(ConfigError):
        FilterSettings(**values)
