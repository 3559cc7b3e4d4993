"""Surrogates of a two-test (heap + drum) calibration: one model per observable, candidates that
must meet both targets, drum failures in the failure classifier (analytic models with known
answers, real random forests on analytic tables)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from demcal.errors import ConfigError
from demcal.materials import load_material
from demcal.parameters import PARAMETERS
from demcal.surrogate.candidates import DrumModel, find_candidates, probability_valid
from demcal.surrogate.dataset import load_dataset
from demcal.surrogate.failures import fit_failure_model
from demcal.surrogate.settings import CandidateSettings, RFSettings
from demcal.surrogate.stages import candidates, train
from demcal.tables import write_table
from tests.surrogate.surrogate_helpers import (
    MATERIAL,
    RANGES,
    TARGET,
    AnalyticModel,
    analytic_aor,
    table_frame,
)

DRUM_TARGET = 32.0


def drum_aor(params: np.ndarray) -> np.ndarray:
    """Drum AoR = 25 + 20 mu_s - 10 mu_r (degrees): it rises with mu_s and falls with mu_r, so
    together with the heap's plane it cuts the heap's 33-deg surface down to a 2-d one."""
    p = np.atleast_2d(np.asarray(params, dtype=float))
    return 25.0 + 20.0 * p[:, 1] - 10.0 * p[:, 2]


class DrumAnalyticModel(AnalyticModel):
    def screen(self, x_unit):
        return drum_aor(RANGES.from_unit(x_unit)) + self.offset


def two_test_table(params: np.ndarray, drum_failed: tuple[int, ...] = ()) -> pd.DataFrame:
    """An AoR table of heap and drum runs of the analytic models; `drum_failed` rows' drum run
    timed out."""
    frame = table_frame(params)
    n = len(frame)
    bad = np.isin(np.arange(n), drum_failed)
    frame["drum_status"] = np.where(bad, "timeout", "ok")
    frame["drum_reason"] = np.where(bad, "no steady window", "")
    frame["drum_aor"] = np.where(bad, np.nan, drum_aor(params))
    frame["drum_aor_std"] = np.where(bad, np.nan, 0.3)
    frame["drum_aor_profile"] = frame["drum_aor"] + 0.5
    frame["drum_sim_time"] = 4.0
    frame["drum_wall_time"] = 10.0
    return frame


def settings(kind="nn", **values) -> CandidateSettings:
    base = {"grid_points": 16, "k": 6, "keep": 5000, "chunk": 4096, "min_distance": 0.1}
    return CandidateSettings.from_values({**base, **values}, kind=kind)


def spread(x):
    return np.full(len(x), 0.3)


def test_candidates_meet_both_targets_and_p_is_the_product():
    drum = DrumModel(DrumAnalyticModel(std=spread), DRUM_TARGET, 0.49)
    heap = AnalyticModel(std=spread)
    both = find_candidates(heap, RANGES, settings(), TARGET, packing_seed=7, drum=drum)
    alone = find_candidates(heap, RANGES, settings(), TARGET, packing_seed=7)
    params = both.candidates[list(PARAMETERS)].to_numpy()
    assert both.summary["distinct"] and both.summary["fallback"] == "none"
    assert np.all(np.abs(analytic_aor(params) - TARGET) < 1.0)
    assert np.all(np.abs(drum_aor(params) - DRUM_TARGET) < 1.0)
    # heap alone finds the heap's surface but not the drum's: the drum decides
    lone = alone.candidates[list(PARAMETERS)].to_numpy()
    assert np.abs(drum_aor(lone) - DRUM_TARGET).max() > 2.0
    # the columns and p of the two-test candidates: both models, p = p_heap * p_drum
    frame = both.candidates
    np.testing.assert_allclose(frame["predicted_drum_aor"], drum_aor(params))
    np.testing.assert_allclose(frame["predicted_drum_std"], 0.3)
    p_heap = probability_valid(frame["predicted_aor"], 0.3, TARGET, 1.0, 0.8, 2)
    p_drum = probability_valid(frame["predicted_drum_aor"], 0.3, DRUM_TARGET, 1.0, 0.49, 2)
    np.testing.assert_allclose(frame["p_valid"], p_heap * p_drum, rtol=1e-12)
    assert both.summary["observables"] == ["heap_aor", "drum_aor"]
    assert both.summary["drum_target"] == DRUM_TARGET
    assert "observables" not in alone.summary and "predicted_drum_aor" not in alone.candidates
    # the kept grid points are those nearest to meeting both: max deviation, sorted
    assert len(both.summary["prediction_range"][0]) == 2


def test_the_drum_target_is_an_angle():
    drum = DrumModel(DrumAnalyticModel(), 95.0, 0.49)
    with pytest.raises(ConfigError, match="--drum-target"):
        find_candidates(AnalyticModel(), RANGES, settings(), TARGET, packing_seed=7, drum=drum)


def test_support_is_that_of_the_less_supported_model():
    """The drum model saw only the half Bo < 0.5 of the box: candidates stay near it even though
    the heap model is supported everywhere (with full drum support they spread beyond)."""
    rng = np.random.default_rng(3)
    half = rng.random((2000, 4))
    half[:, 3] *= 0.5

    def run(drum_support):
        drum = DrumModel(
            DrumAnalyticModel(std=spread, support_unit=drum_support), DRUM_TARGET, 0.49
        )
        return find_candidates(
            AnalyticModel(std=spread, support_unit=rng.random((2000, 4))),
            RANGES,
            settings(max_support_distance=0.15),
            TARGET,
            packing_seed=7,
            drum=drum,
        )

    limited, full = run(half), run(None)
    bond = RANGES.to_unit(limited.candidates[list(PARAMETERS)].to_numpy())[:, 3]
    assert limited.summary["fallback"] == "none"
    assert np.all(bond < 0.5 + 0.15)
    assert np.all(limited.candidates["support_distance"] <= 0.15)
    assert RANGES.to_unit(full.candidates[list(PARAMETERS)].to_numpy())[:, 3].max() > 0.65


def test_tolerance_rule_ranks_by_the_larger_deviation():
    drum = DrumModel(DrumAnalyticModel(), DRUM_TARGET, 0.49)
    result = find_candidates(
        AnalyticModel(),
        RANGES,
        settings(rule="tolerance", tolerance_fraction=0.01),
        TARGET,
        packing_seed=7,
        drum=drum,
    )
    params = result.candidates[list(PARAMETERS)].to_numpy()
    worst = np.maximum(
        np.abs(analytic_aor(params) - TARGET), np.abs(drum_aor(params) - DRUM_TARGET)
    )
    assert np.all(worst <= result.summary["threshold_used"] + 1e-9)


def test_drum_failures_count_as_failures():
    unit = np.random.default_rng(5).random((200, 4))
    params = RANGES.from_unit(unit)
    failed = tuple(np.flatnonzero(unit[:, 2] > 0.7))  # the drum fails at high mu_r
    model = fit_failure_model([two_test_table(params, drum_failed=failed)], RANGES, seed=0)
    assert model.n_failed == len(failed) > 0
    probe = np.array([[0.5, 0.5, 0.95, 0.5], [0.5, 0.5, 0.2, 0.5]])
    high, low = model.probability(probe)
    assert high > 0.5 > low


def test_the_drum_dataset_holds_the_drum_aor(tmp_path):
    unit = np.random.default_rng(6).random((40, 4))
    params = RANGES.from_unit(unit)
    write_table(tmp_path / "t.csv", two_test_table(params, drum_failed=(0, 1, 2)))
    data = load_dataset([tmp_path / "t.csv"], RANGES, seed=1, observable="drum_aor")
    heap = load_dataset([tmp_path / "t.csv"], RANGES, seed=1)
    assert data.n_used == 37 and heap.n_used == 40
    assert data.excluded["by_status"] == {"timeout": 3}
    assert data.excluded["rows"][0]["reason"] == "no steady window"
    x = RANGES.from_unit(data.x_train)
    np.testing.assert_allclose(data.y_train, drum_aor(x))
    assert data.summary()["observable"] == "drum_aor"
    write_table(tmp_path / "heap.csv", table_frame(params))
    with pytest.raises(ConfigError, match="drum_aor"):
        load_dataset([tmp_path / "heap.csv"], RANGES, seed=1, observable="drum_aor")


def test_trained_forests_give_two_test_candidates(tmp_path):
    """Real forests on both AoRs of 300 analytic runs; the candidates stage loads both, refuses
    a model of the wrong observable, and its candidates meet both targets within 1.5 deg."""
    material = load_material(MATERIAL)
    unit = np.random.default_rng(8).random((300, 4))
    write_table(tmp_path / "t.csv", two_test_table(RANGES.from_unit(unit)))
    rf = RFSettings.from_values({"n_trees": 60})
    paths = {}
    for observable in ("heap_aor", "drum_aor"):
        trained = train(
            "rf", material, rf, tables=[tmp_path / "t.csv"], seed=2, observable=observable
        )
        paths[observable] = tmp_path / f"{observable}.joblib"
        trained.save(paths[observable])
        assert trained.metrics["observable"] == observable
    chosen = settings("rf", k=4, grid_points=12, max_support_distance=0.3)
    result = candidates(
        material,
        paths["heap_aor"],
        chosen,
        target=TARGET,
        packing_seed=3,
        drum_model_path=paths["drum_aor"],
        drum_target=DRUM_TARGET,
    )
    params = result.candidates[list(PARAMETERS)].to_numpy()
    assert len(params) == 4 and result.summary["drum_model"] == str(paths["drum_aor"])
    assert result.summary["drum_seed_noise"] == 0.49  # grainlearning.drum_noise
    assert np.all(np.abs(analytic_aor(params) - TARGET) < 1.5)
    assert np.all(np.abs(drum_aor(params) - DRUM_TARGET) < 1.5)
    with pytest.raises(ConfigError, match="--drum-model.*trained on drum_aor"):
        candidates(
            material,
            paths["heap_aor"],
            chosen,
            target=TARGET,
            packing_seed=3,
            drum_model_path=paths["heap_aor"],
        )
