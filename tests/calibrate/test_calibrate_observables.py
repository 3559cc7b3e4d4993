"""The filter on two observables (heap and drum AoR) weighted as a material file weights them:
posterior weights against a hand computation of the module docstring's formula."""

from __future__ import annotations

import math

import numpy as np
import pytest

from demcal.calibrate.grainlearning import (
    FilterSettings,
    posterior_weights,
    relative_misfit,
    run_iteration,
)
from demcal.materials.measurements import Measurement, observables
from tests.calibrate.calibrate_toy import DEFAULT_BOX

# heap_aor weighs twice the drum: W = 1 / weight = (1/2, 1), normalised to det W = 1 by the
# geometric mean sqrt(1/2): W = (sqrt(1/2), sqrt(2)).
OBS = observables((Measurement("drum_aor", 38.5, 1.0), Measurement("heap_aor", 33.0, 2.0)))
W_HAND = (math.sqrt(0.5), math.sqrt(2.0))
X = [
    (34.0, 38.5),  # heap 1 deg high, drum exact
    (33.0, 40.0),  # heap exact, drum 1.5 deg high
    (32.0, 37.0),  # both low
    (33.5, math.nan),  # drum run failed: no weight whatever the heap says
]
THETA = np.array(
    [[0.6, 0.2, 0.3, 0.1], [0.7, 0.4, 0.1, 0.2], [0.8, 0.6, 0.5, 0.3], [0.9, 0.8, 0.7, 0.4]]
)


def hand_weights(x, y, w, sigma):
    """w_i = L_i / sum_k L_k, L_i = exp(-r_i / (2 sigma)), r_i = sum_j (y_j - x_ij)^2 / (W_j y_j^2)
    (a failed run: L_i = 0)."""
    likelihood = []
    for row in x:
        if any(math.isnan(v) for v in row):
            likelihood.append(0.0)
            continue
        r = sum((yj - xj) ** 2 / (wj * yj**2) for xj, yj, wj in zip(row, y, w, strict=True))
        likelihood.append(math.exp(-r / (2 * sigma)))
    total = sum(likelihood)
    return [value / total for value in likelihood]


def test_material_weights_order_and_invert_into_the_filter():
    assert OBS.names == ("heap_aor", "drum_aor")
    assert OBS.values.tolist() == [33.0, 38.5]
    assert OBS.inverse_weights.tolist() == [0.5, 1.0]


@pytest.mark.parametrize("sigma", [5e-4, 2e-3, 0.05])
def test_two_observable_weights_match_the_hand_computation(sigma):
    r = relative_misfit(np.array(X), OBS.values, OBS.inverse_weights)
    w = posterior_weights(r, sigma)
    expected = hand_weights(X, (33.0, 38.5), W_HAND, sigma)
    np.testing.assert_allclose(w, expected, rtol=1e-12, atol=0)
    assert w[3] == 0.0 and math.isinf(r[3])


@pytest.mark.parametrize(
    ("aor_noise", "drum_noise"), [(0.0, 0.0), (0.8, 0.0), (0.8, 0.49), (0.8, 2.0), (0.0, 2.0)]
)
def test_run_iteration_takes_two_observables(aor_noise, drum_noise):
    settings = FilterSettings(ess_target=0.5, aor_noise=aor_noise, drum_noise=drum_noise)
    result = run_iteration(
        THETA,
        np.array(X),
        OBS.values,
        DEFAULT_BOX,
        settings,
        n_next=4,
        seed=3,
        observation_weights=OBS.inverse_weights,
    )
    expected = hand_weights(X, (33.0, 38.5), W_HAND, result.sigma_used)
    np.testing.assert_allclose(result.weights, expected, rtol=1e-12)
    # The seed-noise floor is the larger of the two: noise_j^2 / (W_j y_j^2) with the
    # normalised W (the drum's wins only for drum_noise 2.0: 1.91e-3 against the heap's 8.3e-4).
    heap_floor = aor_noise**2 / (W_HAND[0] * 33.0**2)
    drum_floor = drum_noise**2 / (W_HAND[1] * 38.5**2)
    floor = max(heap_floor, drum_floor)
    assert result.sigma_floor == pytest.approx(floor, rel=1e-12)
    assert (floor == drum_floor) == (drum_noise == 2.0 or aor_noise == 0.0)
    assert result.sigma.bracket == "inside"
    if floor == 0.0:  # the solved sigma: the hand weights there have ESS = target
        assert result.sigma_used == result.sigma.sigma
        ess = 1.0 / (len(X) * sum(w * w for w in expected))
        assert ess == pytest.approx(0.5, abs=1e-6)
    else:  # this table discriminates more finely than the seed noise: the floor is used
        assert result.floor_applied and result.sigma_used == pytest.approx(floor, rel=1e-12)
    assert result.next_samples.shape == (4, 4)


def test_equal_misfits_are_ordered_by_the_weights():
    """A misses the heap, B the drum, by the same relative amount: equal weights tie them, the
    heavier observable decides, and swapping the weights swaps the two posteriors exactly."""
    y = np.array([33.0, 38.5])
    x = np.array([[33.0 * 1.02, 38.5], [33.0, 38.5 * 1.02], [33.0 * 0.99, 38.5 * 1.01]])

    def weights(heap_weight, drum_weight):
        obs = observables(
            (Measurement("heap_aor", 33.0, heap_weight), Measurement("drum_aor", 38.5, drum_weight))
        )
        return posterior_weights(relative_misfit(x, y, obs.inverse_weights), sigma=1e-3)

    equal, heap_heavy, drum_heavy = weights(1.0, 1.0), weights(2.0, 1.0), weights(1.0, 2.0)
    assert equal[0] == pytest.approx(equal[1], rel=1e-12)
    assert heap_heavy[0] < heap_heavy[1]  # A misses the observable that counts more
    assert drum_heavy[0] > drum_heavy[1]
    assert drum_heavy[0] == pytest.approx(heap_heavy[1], rel=1e-12)
    assert drum_heavy[1] == pytest.approx(heap_heavy[0], rel=1e-12)
