"""The direct check at a large scale: which combinations of the reference stage it reruns, in
which order, with which seeds, and how their runs are summed up."""

from __future__ import annotations

import pandas as pd
import pytest

from demcal.errors import ConfigError
from demcal.parameters import PARAMETERS
from demcal.scale.check import check_combinations, check_samples, checked_aor


def _combo(e: float, mean: float | None, std: float | None, valid: bool) -> dict:
    return {
        "restitution": e,
        "sliding_friction": 0.3,
        "rolling_friction": 0.2,
        "bond_number": 0.1,
        "source": f"nn_round0/candidate_{e}",
        "reference_aor_mean": mean,
        "reference_aor_std": std,
        "valid": valid,
    }


ROUNDS = [
    {
        "round": 1,
        "measured_aor": 33.0,
        "combinations": [_combo(0.61, 33.004, 0.5, True), _combo(0.62, 33.3, 0.1, True)],
    },
    {
        "round": 0,
        "measured_aor": 33.0,
        "combinations": [
            _combo(0.51, 33.2, 0.1, False),  # within the tolerance, but a seed failed
            _combo(0.52, None, None, False),  # no seed finished
            _combo(0.53, 32.996, 0.2, True),
        ],
    },
]


def test_valid_first_then_the_error_at_a_hundredth_of_a_degree_then_the_seed_spread():
    chosen = check_combinations(ROUNDS, 5)
    # 0.53 and 0.61 tie at 0.00 deg: the smaller spread first; then 0.62; the invalid last,
    # the one without any finished seed at the very end
    assert [c["restitution"] for c in chosen] == [0.53, 0.61, 0.62, 0.51, 0.52]
    assert chosen[0]["valid"] and not chosen[3]["valid"]
    assert check_combinations(ROUNDS, 2) == chosen[:2]


def test_more_combinations_than_the_reference_stage_reran_name_the_key():
    with pytest.raises(ConfigError, match="check_scale.combinations"):
        check_combinations(ROUNDS, 6)


def test_each_combination_gets_its_replicates_with_consecutive_seeds():
    samples = check_samples(check_combinations(ROUNDS, 2), 3, 100)
    assert list(samples.columns) == ["run", *PARAMETERS, "seed"]
    assert list(samples["run"]) == list(range(6)) and list(samples["seed"]) == list(range(100, 106))
    assert list(samples["restitution"]) == [0.53] * 3 + [0.61] * 3


def test_the_summary_keeps_the_sample_order_and_counts_only_finished_seeds():
    samples = check_samples(check_combinations(ROUNDS, 2), 2, 7)
    table = samples.assign(
        status=["ok", "ok", "ok", "timeout"], aor=[30.0, 31.0, 29.5, float("nan")]
    )
    first, second = checked_aor(pd.DataFrame(table), 30.0)
    assert first["parameters"]["restitution"] == 0.53 and first["scale"] == 30.0
    assert (first["aor_mean"], first["seeds"], first["seeds_run"]) == (30.5, 2, 2)
    assert first["aor_std"] == pytest.approx(0.5**0.5)
    assert second["statuses"] == "ok;timeout" and second["seeds"] == 1
    assert second["aor_mean"] == 29.5 and second["aor_std"] is None
