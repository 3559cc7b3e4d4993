"""The heap protocol on tiny heaps (R = 3 d50, a few hundred particles) with the real engine."""

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from demcal.bulk.snapshot import read_vtp
from demcal.heap import HeapConfig, run_heap_test
from demcal.heap.result import WALL_CLOCK_FIELDS, validate_result
from demcal.materials import load_material

MATERIAL = load_material(Path(__file__).resolve().parents[2] / "config/materials/limestone.yaml")
TINY = HeapConfig(size_factor=3.0, measure_window=0.01, max_wall_time=300.0)
BASE = {"restitution": 0.5, "sliding_friction": 0.5, "rolling_friction": 0.1, "bond_number": 0.0}
LINE = re.compile(r"t=(\S+) s phase=(\w+) particles=(\d+) E_kin/E_elastic=(\S+)")


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    """One tiny heap with its log lines and snapshot, shared by the tests that inspect it."""
    lines: list[str] = []
    snap = tmp_path_factory.mktemp("snap")
    config = replace(TINY, snapshot=True)
    result = run_heap_test(MATERIAL, BASE, 1, config, log=lines.append, snapshot_dir=snap)
    return result, lines, snap


def test_baseline_run_is_ok_and_valid(baseline):
    result, _, _ = baseline
    assert result["status"] == "ok", result["reason"]
    validate_result(result)
    assert result["phase"] == "done"
    assert 0 < result["particles_kept"] < result["particles_inserted"]
    # a tiny frictional heap: 49-50 +- 2 deg over round-off-sized changes of the packing
    assert 15 < result["aor"] < 60 and result["aor_profile"] is not None
    assert result["aor_measurements"] >= 1
    assert result["sim_time"]["measure"] >= TINY.measure_window
    total = sum(result["sim_time"][k] for k in ("fill", "settle", "measure"))
    assert result["sim_time"]["total"] == pytest.approx(total)
    assert result["particle_timesteps_per_second"] > 0
    assert result["limit"] is None and result["startup_time"] >= 0


def test_each_phase_records_its_particle_steps_rebuilds_grains_left_and_peak_overlap(baseline):
    """phase_cost: the fill steps every inserted grain, the measure ends with the heap's grains;
    the phases' steps add up to the run's; the heap's top lies below its column's."""
    result, _, _ = baseline
    cost, seconds = result["phase_cost"], result["phase_engine_seconds"]
    assert list(cost) == ["fill", "settle", "measure"] == list(seconds)
    steps = round(result["sim_time"]["fill"] / result["time_step"])
    assert cost["fill"]["particle_steps"] == result["particles_inserted"] * steps
    assert cost["fill"]["particles"] == result["particles_inserted"]
    assert cost["measure"]["particles"] == result["particles_kept"]
    settle_steps = round(result["sim_time"]["settle"] / result["time_step"])
    # grains leave during the settle: fewer particle-steps than all of them for all its steps
    assert cost["settle"]["particle_steps"] < result["particles_inserted"] * settle_steps
    assert cost["fill"]["rebuilds"] >= 1 and cost["settle"]["rebuilds"] >= 1
    # grains touch in every phase, and an ok run stays below the blow-up threshold
    for phase in cost.values():
        assert 0 < phase["peak_overlap"] <= TINY.max_overlap_fraction
    assert min(seconds.values()) > 0
    geometry = result["geometry"]
    assert 0 < geometry["heap_top"] < geometry["column_top"] <= geometry["fill_height"]


def test_a_lower_fill_inserts_fewer_grains_into_a_lower_column():
    low = run_heap_test(MATERIAL, BASE, 1, replace(TINY, fill_height=2.0), log=lambda _: None)
    high = run_heap_test(MATERIAL, BASE, 1, TINY, log=lambda _: None)
    assert low["heap_config"]["fill_height"] == 2.0 and "fill_height" not in high["heap_config"]
    # the solid volume inserted is that of the casing's nominal height H = fill_height R (a
    # tiny casing raises H while insertion stalls, but not the volume)
    ratio = low["particles_inserted"] / high["particles_inserted"]
    assert ratio == pytest.approx(2.0 / 3.0, abs=0.06)  # ~190 grains of a wide PSD
    assert low["geometry"]["column_top"] < high["geometry"]["column_top"]


def test_casing_removed_only_after_rest(baseline):
    result, lines, _ = baseline
    rows = [LINE.search(line).groups() for line in lines]
    fill = [(float(t), float(ratio)) for t, phase, _, ratio in rows if phase == "fill"]
    free_fall = np.sqrt(2 * result["geometry"]["fill_height"] / 9.81)
    t_last, ratio_last = fill[-1]
    assert ratio_last < TINY.rest_ratio and t_last >= free_fall
    # No earlier check met both conditions (else the casing would have gone then).
    assert not any(r < TINY.rest_ratio and t >= free_fall for t, r in fill[:-1])
    assert result["sim_time"]["fill"] == pytest.approx(t_last)
    # Particles leave only after the release.
    counts = [int(n) for _, phase, n, _ in rows if phase == "fill"]
    assert set(counts) == {result["particles_inserted"]}


def test_no_kept_particle_below_the_pedestal_top(baseline):
    result, _, snap = baseline
    heap = read_vtp(snap / "heap.vtp")
    assert len(heap["radius"]) == result["particles_kept"]
    assert np.all(heap["positions"][:, 2] >= 0.0)
    assert np.all(
        np.hypot(heap["positions"][:, 0], heap["positions"][:, 1])
        < 2 * (result["geometry"]["pedestal_radius"])
    )
    assert (snap / "heap.png").stat().st_size > 1000


def test_same_seed_same_result(baseline):
    first, _, _ = baseline
    again = run_heap_test(MATERIAL, BASE, 1, replace(TINY, snapshot=True), log=lambda _: None)
    for key in WALL_CLOCK_FIELDS:
        first, again = dict(first), dict(again)
        first.pop(key), again.pop(key)
    first.pop("snapshot", None)
    assert again == first


def test_result_records_its_cpu_time(baseline):
    result, _, _ = baseline
    # one thread: the run's CPU seconds are its own, at most its wall time
    assert 0.0 < result["cpu_time"] <= 1.01 * result["wall_time"] + 0.01


def test_aor_increases_with_rolling_friction():
    low = run_heap_test(MATERIAL, {**BASE, "rolling_friction": 0.02}, 2, TINY)
    high = run_heap_test(MATERIAL, {**BASE, "rolling_friction": 0.5}, 2, TINY)
    assert low["status"] == high["status"] == "ok"
    assert high["aor"] > low["aor"] + 3.0


def test_frictionless_heap_spreads(tmp_path):
    """mu_s = mu_r = Bo = 0: the heap flows out to about one layer with a flat surface.

    The primary measure cannot go below its one-layer floor atan(4 r_m / R), r_m the mass-weighted
    mean radius (about 20 deg at f = 7 for limestone, 9.8 deg at f = 15: docs/heap_test.md, "AoR
    measures"), so flatness is
    checked with the surface fit and the height of the remaining bed. The surface fit of a
    layer one grain thick reads its roughness (0-16 deg over seeds 1-3 since the portable
    numerics, now and then ~19 deg), so the median of three seeds is checked against 17 deg,
    well below any frictional heap (>= 25 deg).
    """
    params = {
        "restitution": 0.5,
        "sliding_friction": 0.0,
        "rolling_friction": 0.0,
        "bond_number": 0.0,
    }
    config = replace(TINY, size_factor=7.0, snapshot=True)
    profiles = []
    for seed in (1, 2, 3):
        result = run_heap_test(MATERIAL, params, seed, config, snapshot_dir=tmp_path / str(seed))
        assert result["status"] == "ok", result["reason"]
        heap = read_vtp(tmp_path / str(seed) / "heap.vtp")
        top = heap["positions"][:, 2] + heap["radius"]
        assert top.max() < 3.0 * MATERIAL.psd.d50  # a layer with a few grains on top
        assert result["particles_kept"] < 0.3 * result["particles_inserted"]
        profiles.append(result["aor_profile"])
    assert np.median(profiles) < 17.0, profiles


def test_time_limits_give_timeout_with_phase():
    result = run_heap_test(MATERIAL, BASE, 1, replace(TINY, max_sim_time=0.003))
    assert result["status"] == "timeout" and result["phase"] == "fill"
    assert "max_sim_time" in result["reason"] and result["limit"] == "max_sim_time"
    assert result["sim_time"]["fill"] == pytest.approx(result["sim_time"]["total"])
    assert result["sim_time"]["fill"] > 0.003
    assert result["aor"] is None and result["aor_first"] is None
    validate_result(result)
    wall = run_heap_test(MATERIAL, BASE, 1, replace(TINY, max_wall_time=1e-6))
    assert wall["status"] == "timeout" and "max_wall_time" in wall["reason"]
    assert wall["limit"] == "max_wall_time"
    validate_result(wall)


def test_far_too_large_time_step_is_unstable():
    # dt = t_c, the largest time step the schema allows
    result = run_heap_test(MATERIAL, BASE, 1, replace(TINY, dt_fraction=1.0))
    assert result["status"] == "unstable" and result["aor"] is None
    assert result["reason"].startswith("fill")
    # the result says how far past the threshold the fill went
    assert result["phase_cost"]["fill"]["peak_overlap"] > TINY.max_overlap_fraction
    validate_result(result)


def test_unexpected_exception_becomes_error_status(monkeypatch):
    import demcal.heap.protocol as protocol

    def broken(*args, **kwargs):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(protocol, "insert_particles", broken)
    result = run_heap_test(MATERIAL, BASE, 1, TINY)
    assert result["status"] == "error" and "disk on fire" in result["reason"]
    assert result["phase"] == "insert"
    validate_result(result)
