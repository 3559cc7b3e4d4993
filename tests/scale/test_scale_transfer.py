"""The scale-transfer stage on a toy model with a known, parameter-dependent offset between the
cheap and the reference scale: the rounds find combinations that hit the target at the reference
scale, through the real stage functions and files."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from demcal.errors import DemcalError
from demcal.materials import load_material
from demcal.parameters import PARAMETERS
from demcal.posterior.target import TargetScale
from demcal.scale import choose_combinations, plan_round, prior_calibration_target, round_size
from demcal.scale.stages import judge_round
from demcal.scale.transfer import chance_valid
from demcal.tables import write_table
from demcal.validation import validation_samples, validation_table

MATERIAL = load_material("config/materials/limestone.yaml")  # measured AoR 33 deg
NOISE = 0.3  # seed noise of one toy run (deg)


def cheap_aor(theta: np.ndarray) -> np.ndarray:
    """AoR at the cheap scale: rises with both frictions and the Bond number."""
    return 20.0 + 15.0 * theta[:, 1] + 15.0 * theta[:, 2] + 5.0 * theta[:, 3]


def offset(theta: np.ndarray) -> np.ndarray:
    """Cheap minus reference AoR: 3 deg, up to 4 deg more where rolling friction dominates (so
    no single shift of the target serves every combination)."""
    return 3.0 + 4.0 * theta[:, 2]


def reference_aor(theta: np.ndarray) -> np.ndarray:
    return cheap_aor(theta) - offset(theta)


def _table(samples: pd.DataFrame, aor: np.ndarray) -> pd.DataFrame:
    table = samples.copy()
    for column, value in (("status", "ok"), ("reason", ""), ("aor_first", np.nan)):
        table[column] = value
    table["aor"] = aor
    table["aor_profile"] = np.nan
    table["particles_inserted"] = 100
    table["particles_kept"] = 50
    table["sim_time"] = 0.2
    table["wall_time"] = 1.0
    return table


def _cheap_pool(tmp_path, rng) -> list:
    """Validation summaries of 200 cheap-scale candidates (2 toy replicates each)."""
    theta = MATERIAL.surrogate_ranges.from_unit(rng.uniform(0, 1, (200, 4)))
    candidates = pd.DataFrame(theta, columns=list(PARAMETERS))
    candidates.insert(0, "candidate", np.arange(len(candidates)))
    samples = validation_samples(candidates, 2, packing_seed=1)
    x = samples[list(PARAMETERS)].to_numpy()
    table = _table(samples, cheap_aor(x) + rng.normal(0, NOISE, len(x)))
    write_table(tmp_path / "cheap.csv", table)
    _, summary = validation_table(candidates, table, 36.0, 1.0, method="nn")
    path = tmp_path / "pool.json"
    path.write_text(json.dumps(summary | {"study": "surrogate", "round": 0}))
    return [path]


SETTINGS = {
    "calibration_scale": 8,
    "reference_scale": 15,
    # deliberately too small a prior slope: the prior correction is ~2.3 deg, the truth 4-6
    "scale_slope": 0.8,
    "scale_slope_std": 1.5,
    "combinations": 4,
    "replicates": 3,
    "required": 3,
    "spare": 1,
    "tolerance": 1.0,
    "min_distance": 0.05,
}


def _run_round(tmp_path, rng, pool, j: int, settings=None) -> dict:
    settings = SETTINGS if settings is None else settings
    previous = [tmp_path / f"round_{i}.json" for i in range(j)]
    tables = [tmp_path / "cheap.csv"]
    candidates, samples = plan_round(MATERIAL, pool, tables, previous, j, settings, packing_seed=50)
    valid = json.loads(previous[-1].read_text())["valid_so_far"] if previous else 0
    size = round_size(j, valid, settings["combinations"], settings["required"], 1)
    assert len(candidates) == size
    assert len(samples) == size * settings["replicates"]
    candidates.to_csv(tmp_path / f"candidates_{j}.csv", index=False)
    x = samples[list(PARAMETERS)].to_numpy()
    write_table(
        tmp_path / f"ref_{j}.csv", _table(samples, reference_aor(x) + rng.normal(0, NOISE, len(x)))
    )
    verdict = judge_round(
        MATERIAL,
        tmp_path / f"candidates_{j}.csv",
        tmp_path / f"ref_{j}.csv",
        previous,
        [tmp_path / "cheap.csv"],
        j,
        settings,
    )
    (tmp_path / f"round_{j}.json").write_text(json.dumps(verdict))
    return verdict


def test_prior_target_follows_the_scale_law():
    t = prior_calibration_target(33.0, 8, 15, 2.0)
    assert math.tan(math.radians(t)) == pytest.approx(
        math.tan(math.radians(33)) + 2 * (1 / 8 - 1 / 15)
    )
    assert prior_calibration_target(33.0, 15, 15, 2.0) == pytest.approx(33.0)


def test_space_mapping_recovers_combinations_valid_at_the_reference_scale(tmp_path):
    rng = np.random.default_rng(11)
    pool = _cheap_pool(tmp_path, rng)
    first = _run_round(tmp_path, rng, pool, 0)
    assert first["correction"]["method"] == "scale-law prior"
    # the prior is too weak: round 0 lands high at the reference scale and does not converge
    assert not first["converged"]
    assert first["validation"]["n_valid"] < 3
    measured = [c["offset"] for c in first["combinations"]]
    assert 3.0 <= min(measured) and max(measured) <= 7.0 + 3 * NOISE
    second = _run_round(tmp_path, rng, pool, 1)
    assert second["correction"]["method"] == "multi-fidelity model (4 measured offsets)"
    # the offset model learnt the parameter-dependent offset where round 1 chose: its error
    # there is a fraction of the scale-law prior's in round 0
    errors = []
    for j in range(2):
        chosen = pd.read_csv(tmp_path / f"candidates_{j}.csv")
        truth = offset(chosen[list(PARAMETERS)].to_numpy())
        errors.append(np.mean(np.abs(chosen["expected_offset"] - truth)))
    assert errors[1] < 0.4 * errors[0]
    assert second["converged"] and second["valid_so_far"] >= 3
    # what the stage calls valid is valid in truth (known offset), and never re-tried
    valid = [c for c in first["combinations"] + second["combinations"] if c["valid"]]
    truth = reference_aor(np.array([[c[p] for p in PARAMETERS] for c in valid]))
    assert np.all(np.abs(truth - 33.0) < 1.0 + 3 * NOISE / np.sqrt(3))
    tried = {tuple(c[p] for p in PARAMETERS) for c in first["combinations"]}
    assert not tried & {tuple(c[p] for p in PARAMETERS) for c in second["combinations"]}
    assert first["dem_runs"] == {"calibration_scale": 400, "reference_scale": 12}
    assert second["dem_runs"] == {"calibration_scale": 0, "reference_scale": 12}


def test_rounds_judged_at_a_target_scale_hold_there(tmp_path):
    """The measurement belongs to f = 30: a combination holds when its AoR there, continued by
    the scale law from its seed means at f = 8 and 15, meets it; in this toy world the law is
    exact, so what the stage calls valid holds at f = 30 in truth."""
    target = TargetScale(8, 15, 30)
    settings = {**SETTINGS, "target_scale": 30.0}
    rng = np.random.default_rng(5)
    pool = _cheap_pool(tmp_path, rng)
    rounds = [_run_round(tmp_path, rng, pool, j, settings) for j in range(3)]
    assert all(r["target_scale"]["target_scale"] == 30.0 for r in rounds)
    chosen = pd.read_csv(tmp_path / "candidates_0.csv")
    assert {"predicted_target_aor", "predicted_target_std"} <= set(chosen.columns)
    # the round aims the f = 15 reruns above the measurement, where f = 30 meets it
    assert (chosen["predicted_target_aor"] < chosen["predicted_reference_aor"]).all()
    combos = [c for r in rounds for c in r["combinations"]]
    for c in combos:
        assert c["valid"] == (abs(c["target_aor_mean"] - 33.0) <= 1.0)
    valid = [c for c in combos if c["valid"]]
    assert len(valid) >= 2
    x = np.array([[c[p] for p in PARAMETERS] for c in valid])
    truth, _ = target.from_means(cheap_aor(x), 0.0, reference_aor(x), 0.0)
    assert np.all(np.abs(truth - 33.0) < 1.0 + 3 * 1.5 * NOISE)  # seeds, amplified by 1 + r
    assert np.all(reference_aor(x) > 33.0 + 1.0)  # not valid at the reference scale


def test_the_choice_spreads_along_the_likely_combinations():
    """A ridge of equally likely combinations (the diagonal of the box) and one unlikely point:
    the choice starts at the best, reaches the ridge's ends, and never takes the tried ones."""
    ranges = MATERIAL.surrogate_ranges
    t = np.linspace(0.1, 0.9, 9)
    unit = np.vstack([np.outer(t, np.ones(4)), [[0.9, 0.1, 0.1, 0.1]], [[0.5] * 4]])
    pool = pd.DataFrame(ranges.from_unit(unit), columns=list(PARAMETERS))
    pool["source"] = [f"t{x:.1f}" for x in t] + ["off", "none"]
    p_valid = np.r_[np.full(9, 0.8), 0.1, np.nan]
    p_valid[4] = 0.9  # the ridge's best point in its middle
    chosen = choose_combinations(pool, p_valid, 3, ranges, 0.05)
    assert list(chosen["source"]) == ["t0.5", "t0.1", "t0.9"]
    tried = choose_combinations(pool, p_valid, 3, ranges, 0.05, exclude=chosen)
    assert "off" not in set(tried["source"]) and not set(tried["source"]) & set(chosen["source"])
    # nothing predicted near the target: the most likely ones, in order
    far = choose_combinations(pool, p_valid, 2, ranges, 0.05, near_target=np.zeros(11, bool))
    assert list(far["source"]) == ["t0.5", "t0.1"]
    every = choose_combinations(pool, p_valid, 10, ranges, 0.05)
    assert "off" in set(every["source"]) and "none" not in set(every["source"])
    with pytest.raises(DemcalError, match="only 10 distinct"):
        choose_combinations(pool, p_valid, 11, ranges, 0.05)  # "none" has no prediction


def test_later_rounds_rerun_only_what_is_still_needed():
    assert round_size(0, 0, 4, 3, 1) == 4
    assert round_size(1, 0, 4, 3, 1) == 4  # nothing held yet: a whole round
    assert round_size(1, 2, 4, 3, 1) == 2  # one more needed, one spare
    assert round_size(2, 2, 4, 3, 0) == 1
    assert round_size(1, 5, 4, 3, 1) == 1  # never an empty round


def test_chance_valid_is_the_normal_probability_of_the_tolerance_band():
    assert chance_valid(33.0, 0.5**2, 33.0, 1.0) == pytest.approx(0.9545, abs=1e-4)
    assert chance_valid(34.0, 1e-12, 33.0, 1.0) == pytest.approx(0.5)
    assert chance_valid(36.0, 0.5**2, 33.0, 1.0) < 1e-4


# ---- two tests: heap + drum ---------------------------------------------------------------

DRUM_MATERIAL = load_material("config/materials/limestone_drum.yaml")  # heap 33, drum 38.5
TWO = ["heap_aor", "drum_aor"]


def drum_aor(theta: np.ndarray) -> np.ndarray:
    """The drum's AoR (one scale: the same in every stage), against the heap's gradient in mu_r."""
    return 25.0 + 20.0 * theta[:, 1] - 10.0 * theta[:, 2]


def _with_drum(table: pd.DataFrame, rng, failed=()) -> pd.DataFrame:
    x = table[list(PARAMETERS)].to_numpy()
    bad = np.isin(np.arange(len(table)), failed)
    table["drum_status"] = np.where(bad, "timeout", "ok")
    table["drum_reason"] = ""
    table["drum_aor"] = np.where(bad, np.nan, drum_aor(x) + rng.normal(0, NOISE, len(x)))
    for column in ("drum_aor_std", "drum_aor_profile"):
        table[column] = np.nan
    table["drum_sim_time"] = 3.0
    table["drum_wall_time"] = 5.0
    return table


def test_two_test_rounds_hold_on_both_tests(tmp_path):
    """The pool, the choice and the verdict of a heap + drum study: drum-failed evidence is not
    used, the chosen combinations meet the drum target at their (only) scale, and a combination
    holds only when its drum reruns meet it too."""
    rng = np.random.default_rng(12)
    theta = DRUM_MATERIAL.surrogate_ranges.from_unit(rng.uniform(0, 1, (20000, 4)))
    # a calibration's pool: 250 combinations near both targets (within 4 deg), not all of them
    near = (np.abs(reference_aor(theta) - 33.0) < 4.0) & (np.abs(drum_aor(theta) - 38.5) < 4.0)
    theta = theta[near][:250]
    candidates = pd.DataFrame(theta, columns=list(PARAMETERS))
    candidates.insert(0, "candidate", np.arange(len(candidates)))
    samples = validation_samples(candidates, 2, packing_seed=1)
    x = samples[list(PARAMETERS)].to_numpy()
    table = _with_drum(_table(samples, cheap_aor(x) + rng.normal(0, NOISE, len(x))), rng, (0,))
    write_table(tmp_path / "cheap.csv", table)
    _, summary = validation_table(candidates, table, 36.0, 1.0, method="nn", drum_target=38.5)
    (tmp_path / "pool.json").write_text(json.dumps(summary | {"study": "surrogate", "round": 0}))
    pool, tables = [tmp_path / "pool.json"], [tmp_path / "cheap.csv"]
    settings = SETTINGS | {"combinations": 3, "required": 2}
    rounds = []
    for j in range(2):
        previous = [tmp_path / f"round_{i}.json" for i in range(j)]
        chosen, samples = plan_round(
            DRUM_MATERIAL, pool, tables, previous, j, settings, packing_seed=50, observables=TWO
        )
        assert "candidate_0" not in " ".join(chosen["source"])  # its drum run failed
        # the drum has one scale: the chosen combinations meet its target in truth
        truth = drum_aor(chosen[list(PARAMETERS)].to_numpy())
        assert np.all(np.abs(truth - 38.5) <= 1.0)
        chosen.to_csv(tmp_path / f"candidates_{j}.csv", index=False)
        x = samples[list(PARAMETERS)].to_numpy()
        ref = _table(samples, reference_aor(x) + rng.normal(0, NOISE, len(x)))
        write_table(tmp_path / f"ref_{j}.csv", _with_drum(ref, rng))
        verdict = judge_round(
            DRUM_MATERIAL,
            tmp_path / f"candidates_{j}.csv",
            tmp_path / f"ref_{j}.csv",
            previous,
            [tmp_path / "cheap.csv"],
            j,
            settings,
            observables=TWO,
        )
        (tmp_path / f"round_{j}.json").write_text(json.dumps(verdict))
        rounds.append(verdict)
        if verdict["converged"]:
            break
    assert rounds[0]["drum_target"] == 38.5
    combinations = [c for r in rounds for c in r["combinations"]]
    for c in combinations:
        heap_ok = abs(c["reference_aor_mean"] - 33.0) <= 1.0
        assert c["valid"] == (heap_ok and abs(c["drum_aor_mean"] - 38.5) <= 1.0)
        assert len(c["drum_aor_seeds"].split(";")) == 3
    assert rounds[-1]["converged"]
    # the heap-only stage on the same pool ignores the drum: its choice misses the drum target
    heap_only, _ = plan_round(DRUM_MATERIAL, pool, tables, [], 0, settings, packing_seed=50)
    assert np.abs(drum_aor(heap_only[list(PARAMETERS)].to_numpy()) - 38.5).max() > 1.0


def test_the_observables_of_a_reference_round_are_checked():
    from demcal.errors import ConfigError
    from demcal.scale.stages import drum_target

    assert drum_target(DRUM_MATERIAL, TWO) == 38.5
    assert drum_target(DRUM_MATERIAL, None) is None
    with pytest.raises(ConfigError, match="measurements.drum_aor"):
        drum_target(MATERIAL, TWO)  # limestone.yaml measures no drum AoR
    with pytest.raises(ConfigError, match="--observables"):
        drum_target(DRUM_MATERIAL, ["drum_aor"])
    with pytest.raises(ConfigError, match="measurements.foo"):
        drum_target(DRUM_MATERIAL, ["heap_aor", "foo"])
