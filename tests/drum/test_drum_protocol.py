"""The drum test on tiny drums (limestone, f = 6: ~130 particles, R = 0.83 mm, ~0.5 s simulated
per run): outcome and result file, both dynamic AoR measures, the AoR rises with rolling
friction, determinism, timeouts, snapshots and the run cache."""

from pathlib import Path

import numpy as np
import pytest

from demcal.drum import DrumConfig, read_result, run_drum_test, run_or_reuse
from demcal.drum.result import WALL_CLOCK_FIELDS, validate_result
from demcal.heap.snapshot import read_vtp
from demcal.materials import load_material
from demcal.tables import run_observable

LIMESTONE = Path(__file__).resolve().parents[2] / "config/materials/limestone.yaml"
#: Small and noisy: a loose steadiness tolerance and three windows (0.3 revolutions) of average.
TINY = dict(size_factor=6.0, steady_tolerance=2.0, measure_windows=3)
PARAMS = dict(restitution=0.5, sliding_friction=0.5, rolling_friction=0.5, bond_number=0.0)


def _run(seed=1, log=None, **changes):
    params = {**PARAMS, **{k: v for k, v in changes.items() if k in PARAMS}}
    config = DrumConfig(**{**TINY, **{k: v for k, v in changes.items() if k not in PARAMS}})
    return run_drum_test(
        load_material(LIMESTONE), params, seed, config, log=log or (lambda s: None)
    )


@pytest.fixture(scope="module")
def rough():
    return _run(rolling_friction=0.5)


def test_tiny_drum_runs_to_a_steady_dynamic_aor(rough):
    r = validate_result(rough)
    assert r["status"] == "ok", r["reason"]
    assert np.isfinite(r["aor"]) and 20.0 < r["aor"] < 70.0
    assert r["aor_profile"] is not None and abs(r["aor_profile"] - r["aor"]) < 15.0
    assert r["steady_time"] is not None and 0.0 < r["revolutions"] < 2.0
    assert r["particles_kept"] == r["particles_inserted"] > 50  # nothing leaves a drum
    g = r["geometry"]
    assert g["angular_velocity"] == pytest.approx(0.06 * (9.81 / g["drum_radius"]) ** 0.5)
    assert r["sim_time"]["settle"] > 0 and r["sim_time"]["measure"] > 0


def test_both_measures_are_in_the_result_and_agree(rough):
    """The surface measure (`aor_surface`, band 0.5 of the diameter) of the same frames as the
    centre-of-mass angle (`aor`) of the steady cascading bed: within 3 deg (measured 44.17
    against 45.15 deg, 0.98 deg); the calibration takes the centre of mass unless the config
    says `aor_measure: surface`."""
    assert rough["aor_surface_reason"] == ""  # every measured frame had a free surface
    assert abs(rough["aor_surface"] - rough["aor"]) < 3.0
    assert 0.0 <= rough["aor_surface_std"] < 5.0
    assert "aor_measure" not in rough["drum_config"] and run_observable(rough) == rough["aor"]
    surface = {**rough, "drum_config": {**rough["drum_config"], "aor_measure": "surface"}}
    assert run_observable(validate_result(surface)) == rough["aor_surface"]


def test_dynamic_aor_rises_with_rolling_friction(rough):
    smooth = [_run(seed, rolling_friction=0.0)["aor"] for seed in (1, 2)]
    rolling = [rough["aor"], _run(2, rolling_friction=0.5)["aor"]]
    assert min(rolling) > max(smooth) + 3.0, (smooth, rolling)


def test_same_seed_same_numbers_and_a_snapshot(rough, tmp_path):
    again = run_or_reuse(
        LIMESTONE,
        TINY,
        parameters=PARAMS,
        seed=1,
        snapshot_dir=tmp_path,
        log=lambda s: None,
    )
    for key in set(rough) | set(again):
        if key not in (*WALL_CLOCK_FIELDS, "snapshot", "material", "drum_config"):
            assert again[key] == rough[key], key
    assert again["drum_config"]["snapshot"] is True
    assert len(read_vtp(tmp_path / "drum.vtp")["radius"]) == again["particles_kept"]
    assert (tmp_path / "drum.png").stat().st_size > 1000


def test_run_cache_hands_back_a_finished_run(tmp_path):
    lines = []
    settings = {**TINY, "max_sim_time": 0.05}  # a timeout on simulated time is stored too
    first = run_or_reuse(
        LIMESTONE, settings, parameters=PARAMS, seed=3, cache_dir=tmp_path, log=lines.append
    )
    assert first["status"] == "timeout" and first["limit"] == "max_sim_time"
    assert first["aor"] is None and first["phase"] in ("settle", "rotate", "measure")
    (entry,) = tmp_path.glob("*.json")
    assert read_result(entry)["seed"] == 3
    second = run_or_reuse(
        LIMESTONE, settings, parameters=PARAMS, seed=3, cache_dir=tmp_path, log=lines.append
    )
    assert second == first and "finished earlier" in lines[-1]
