"""demcal.plan.sizes: set sizes, rounds, iterations and seeds (known answers from the default
config's dry-run plan and small hand-made configs)."""

from __future__ import annotations

import pytest

from demcal import plan
from demcal.design.stage import candidate_name
from demcal.scale import round_size


@pytest.mark.parametrize(
    ("set_name", "size"),
    [("iter_0", 12), ("iter_3", 12), ("train", 64), ("validation", 8), ("nn_round0", 12)],
)
def test_set_sizes_of_the_default_config(default_config, set_name, size) -> None:
    assert plan.set_size(default_config, set_name) == size


def test_reference_round_sizes_follow_the_valid_combinations(default_config) -> None:
    # round 0 reruns every combination (4 x 3 seeds) and asks no verdict
    def no_verdict(j):
        raise AssertionError("round 0 reads no verdict")

    assert plan.set_size(default_config, "round_0", no_verdict) == 12
    # round 1 after 2 valid of the 3 required: 3 - 2 + 1 spare = 2 combinations, 3 seeds each
    assert plan.set_size(default_config, "round_1", lambda j: 2) == 6
    # after 3 valid still one combination (the spare), never more than `combinations`
    assert plan.set_size(default_config, "round_1", lambda j: 3) == 3
    assert plan.set_size(default_config, "round_1", lambda j: -10) == 12


def test_round_size_reruns_what_is_still_needed_plus_the_spare() -> None:
    config = {"reference": {"combinations": 5, "required": 4, "spare": 2}}
    assert [plan.round_size(config, 0, valid) for valid in (0, 4)] == [5, 5]  # a whole round
    # later rounds: needed (4 - valid) + 2 spare, at most 5, never empty
    assert [plan.round_size(config, 1, valid) for valid in range(-1, 7)] == [5, 5, 5, 4, 3, 2, 1, 1]
    assert plan.round_size(config, 1, 3) == round_size(1, 3, 5, 4, 2)  # the stage's own name


def test_iterations_stop_at_the_first_converged_state_after_the_minimum() -> None:
    config = {"grainlearning": {"iterations": 5, "min_iterations": 3}}
    asked = []

    def converged_from_1(k):
        asked.append(k)
        return k >= 1

    assert plan.iterations_run(config, converged_from_1) == [0, 1, 2]
    assert asked == [0, 1, 2]  # one checkpoint at a time, none after the last
    assert plan.iterations_run(config, lambda k: False) == [0, 1, 2, 3, 4]


def test_reference_rounds_stop_at_a_converged_round_or_no_offset() -> None:
    config = {"reference": {"enabled": True, "rounds": 3}}
    open_round = {"converged": False, "next_calibration_target": 30.0}
    no_offset = {"converged": False, "next_calibration_target": None}
    assert plan.rounds_run(config, lambda j: open_round) == [0, 1, 2]
    assert plan.rounds_run(config, lambda j: no_offset if j == 1 else open_round) == [0, 1]
    off = {"reference": {"enabled": False, "rounds": 3}}
    assert plan.rounds_run(off, lambda j: pytest.fail("no reference stage")) == []


def test_seeds_are_those_of_the_default_plan(default_config) -> None:
    assert plan.stable_seed(default_config, "surrogate-sampler", "limestone") == 1898981566
    assert plan.stable_seed(default_config, "surrogate-packing", "limestone") == 1423269850
    assert plan.stable_seed(default_config, "posterior", "limestone") == 526737714


def test_run_scale_and_attempts(default_config) -> None:
    assert plan.run_scale(default_config, "gl_default") == 8
    assert plan.run_scale(default_config, "reference") == 15
    assert plan.attempts(default_config) == ["default"]
    default_config["grainlearning"]["enabled"] = False
    assert plan.attempts(default_config) == []


def test_design_candidates_are_named_as_the_design_stage_names_them(design_config) -> None:
    candidates = plan.design_candidates(design_config)
    assert candidates == {
        "drum_fr0.06": 0.06,
        "drum_fr0.03": 0.03,
        "drum_fr0.12": 0.12,
        "drum_fr0.24": 0.24,
    }
    names = [plan.candidate_name(froude) for froude in (0.06, 1e-3, 0.5, 2.0)]
    assert names == ["drum_fr0.06", "drum_fr0.001", "drum_fr0.5", "drum_fr2"]
    assert candidate_name is plan.candidate_name  # the design stage names candidates the same


def test_wave_and_check_set_sizes_depend_on_the_study(default_config) -> None:
    post = default_config["posterior"]
    assert plan.set_size(default_config, "wave_1", study="refine") == post["wave_draws"]
    assert (
        plan.set_size(default_config, "wave_2", study="reference") == post["wave_reference_draws"]
    )
    assert plan.set_size(default_config, "check", study="reference") == post["check_draws"]


def test_waves_run_until_one_passes_or_the_budget_is_spent() -> None:
    config = {"posterior": {"enabled": True, "waves": 3}}
    asked = []

    def passed(k):
        asked.append(k)
        return k == 2

    assert plan.waves_run(config, lambda k: True, passed) == [1, 2]
    assert asked == [1, 2]  # wave 3's check is never asked for: it does not run
    assert plan.waves_run(config, lambda k: True, lambda k: False) == [1, 2, 3]
    # a posterior that was not computed (too few ok runs) starts no wave after it
    assert plan.waves_run(config, lambda k: k < 1, lambda k: False) == [1]
    assert plan.waves_run(config, lambda k: False, lambda k: False) == []
    assert plan.waves_run({"posterior": {"enabled": True, "waves": 0}}, None, None) == []
    assert plan.waves_run({"posterior": {"enabled": False, "waves": 3}}, None, None) == []
    assert plan.final_wave([1, 2]) == 2 and plan.final_wave([]) == 0
