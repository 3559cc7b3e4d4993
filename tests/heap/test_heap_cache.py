"""The store of finished heap runs: keys, reuse by the CLI, and what is never reused."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
import yaml

from demcal import fingerprint
from demcal.bulk.cache import OVERLAP_STOP
from demcal.cli import main
from demcal.heap import cache
from demcal.heap.config import HeapConfig
from demcal.heap.result import read_result
from demcal.materials import load_material

REPO = Path(__file__).resolve().parents[2]
LIMESTONE = REPO / "config" / "materials" / "limestone.yaml"
MATERIAL = load_material(LIMESTONE)
PARAMS = {"restitution": 0.5, "sliding_friction": 0.5, "rolling_friction": 0.1, "bond_number": 0.1}
CONFIG = HeapConfig(size_factor=3)
BASE_KEY = cache.run_key(MATERIAL, PARAMS, 1, CONFIG)


def _edited(tmp_path: Path, change, name: str = "edited.yaml"):
    data = yaml.safe_load(LIMESTONE.read_text())
    change(data)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return load_material(path)


def _set_range(d, attempt, name, pair):
    d["calibration_attempts"][attempt][name] = pair


@pytest.mark.parametrize(
    "change",
    [
        lambda d: d.update(description="a different description"),
        lambda d: d.update(measured_aor=35.5),
        lambda d: d.update(name="limestone_copy"),
        lambda d: _set_range(d, "default", "bond_number", [0.0, 0.3]),
        lambda d: d["calibration_attempts"].pop("narrowed"),
        lambda d: d["surrogate_ranges"].update(restitution=[0.6, 0.9]),
        lambda d: d["psd"].update(diameters_um=[97.0, 138.0, 194.0]),  # same numbers
    ],
    ids=["description", "measured_aor", "name", "attempt-range", "attempt", "surrogate", "floats"],
)
def test_key_ignores_what_does_not_change_a_run(tmp_path: Path, change) -> None:
    assert cache.run_key(_edited(tmp_path, change), PARAMS, 1, CONFIG) == BASE_KEY


def test_key_ignores_the_wall_time_limit_and_the_snapshot_flag() -> None:
    for config in (replace(CONFIG, max_wall_time=5.0), replace(CONFIG, snapshot=True)):
        assert cache.run_key(MATERIAL, PARAMS, 1, config) == BASE_KEY
    assert cache.run_key(MATERIAL, dict(reversed(PARAMS.items())), 1, CONFIG) == BASE_KEY


@pytest.mark.parametrize(
    "change",
    [
        lambda d: d.update(density=2762),
        lambda d: d.update(collision_time=7.0e-5),
        lambda d: d["psd"].update(diameters_um=[97, 138, 195]),
        lambda d: d["psd"].update(cumulative_volume_percent=[10, 55, 90]),
        lambda d: d.update(
            psd={"kind": "lognormal", "median_um": 138, "geometric_std": 1.3, "basis": "volume"}
        ),
    ],
    ids=["density", "collision_time", "psd-diameter", "psd-percent", "psd-kind"],
)
def test_key_changes_with_the_material_physics(tmp_path: Path, change) -> None:
    assert cache.run_key(_edited(tmp_path, change), PARAMS, 1, CONFIG) != BASE_KEY


def test_key_changes_with_parameters_seed_settings_and_engine(monkeypatch) -> None:
    assert cache.run_key(MATERIAL, PARAMS, 2, CONFIG) != BASE_KEY
    assert cache.run_key(MATERIAL, {**PARAMS, "bond_number": 0.2}, 1, CONFIG) != BASE_KEY
    for change in (
        {"size_factor": 4},
        {"adhesion_mass": "d50_particle"},
        {"max_sim_time": 0.5},
        {"rest_criterion": "potential"},
        {"threads": 2},
    ):
        assert cache.run_key(MATERIAL, PARAMS, 1, replace(CONFIG, **change)) != BASE_KEY, change
    # the same setting given as an integer or a float is the same run
    assert cache.run_key(MATERIAL, PARAMS, 1, HeapConfig(size_factor=3.0)) == BASE_KEY
    monkeypatch.setattr(fingerprint, "engine_hash", lambda: "0123456789abcdef")
    assert cache.run_key(MATERIAL, PARAMS, 1, CONFIG) != BASE_KEY


def _heap(out: Path, store: Path, *extra: str, material: Path = LIMESTONE) -> int:
    args = [
        "heap",
        "--material",
        str(material),
        "--seed",
        "1",
        "--size-factor",
        "3",
        "--measure-window",
        "0.005",
        "--quiet",
        "--cache-dir",
        str(store),
        "--out",
        str(out),
    ]
    for name, option in (
        ("restitution", "--restitution"),
        ("sliding_friction", "--sliding-friction"),
        ("rolling_friction", "--rolling-friction"),
        ("bond_number", "--bond-number"),
    ):
        args += [option, str(PARAMS[name])]
    return main(args + list(extra))


def test_cli_hands_back_a_finished_run_instead_of_recomputing(tmp_path: Path) -> None:
    store = tmp_path / "store"
    assert _heap(tmp_path / "a.json", store) == 0
    assert len(list(store.glob("*.json"))) == 1
    assert _heap(tmp_path / "b.json", store) == 0
    # A recomputed run would differ at least in its wall time.
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()
    # An edited description and target keep the stored run; the result names the new file.
    data = yaml.safe_load(LIMESTONE.read_text())
    data.update(description="re-measured", measured_aor=34.0)
    edited = tmp_path / "limestone.yaml"
    edited.write_text(yaml.safe_dump(data))
    assert _heap(tmp_path / "c.json", store, material=edited) == 0
    a, c = read_result(tmp_path / "a.json"), read_result(tmp_path / "c.json")
    assert c["material"]["path"] == str(edited)
    assert {**c, "material": a["material"]} == a
    assert len(list(store.glob("*.json"))) == 1


def test_garbled_entry_is_recomputed_and_errors_are_not_stored(tmp_path: Path) -> None:
    store = tmp_path / "store"
    assert _heap(tmp_path / "a.json", store) == 0
    entry = next(store.glob("*.json"))
    entry.write_text("{ truncated")
    assert _heap(tmp_path / "b.json", store) == 0
    assert (tmp_path / "b.json").read_bytes() != (tmp_path / "a.json").read_bytes()
    assert not cache.store(store, "k", {"status": "error"})
    assert not (store / "k.json").exists()


def test_wall_time_timeout_is_written_but_never_stored(tmp_path: Path) -> None:
    store = tmp_path / "store"
    assert _heap(tmp_path / "a.json", store, "--max-wall-time", "1e-6") == 0
    result = read_result(tmp_path / "a.json")
    assert result["status"] == "timeout" and result["limit"] == "max_wall_time"
    assert "max_wall_time" in result["reason"]
    assert not list(store.glob("*.json"))
    # Nor is one that an older build put there handed back: it is recomputed.
    key = cache.run_key(MATERIAL, PARAMS, 1, replace(CONFIG, measure_window=0.005))
    store.mkdir()
    (store / f"{key}.json").write_text(json.dumps(result))
    assert cache.lookup(store, key) is None
    assert _heap(tmp_path / "b.json", store) == 0
    assert read_result(tmp_path / "b.json")["status"] == "ok"
    assert read_result(store / f"{key}.json")["status"] == "ok"  # the same key, now kept


def test_simulated_time_timeout_is_stored_and_reused(tmp_path: Path) -> None:
    store = tmp_path / "store"
    assert _heap(tmp_path / "a.json", store, "--max-sim-time", "0.003") == 0
    result = read_result(tmp_path / "a.json")
    assert result["status"] == "timeout" and result["limit"] == "max_sim_time"
    assert len(list(store.glob("*.json"))) == 1
    assert _heap(tmp_path / "b.json", store, "--max-sim-time", "0.003") == 0
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


def test_a_finished_run_answers_under_any_overlap_threshold_above_its_peak(tmp_path: Path):
    """The threshold only stops a run: one key for every threshold; a stored run is handed back
    under another threshold only when its peak overlap stays within it, and a run that stopped
    on its threshold only under the same threshold."""
    for limit in (0.01, 0.9):
        config = replace(CONFIG, max_overlap_fraction=limit)
        assert cache.run_key(MATERIAL, PARAMS, 1, config) == BASE_KEY
    store = tmp_path / "store"
    assert _heap(tmp_path / "a.json", store) == 0
    done = read_result(tmp_path / "a.json")
    peak = max(phase["peak_overlap"] for phase in done["phase_cost"].values())
    assert done["status"] == "ok" and 0 < peak < done["heap_config"]["max_overlap_fraction"]
    # a higher threshold, and a lower one still above the peak: the same bytes, not a rerun
    for limit in (0.9, round(peak * 1.01, 6)):
        assert _heap(tmp_path / "b.json", store, "--max-overlap-fraction", str(limit)) == 0
        assert (tmp_path / "b.json").read_bytes() == (tmp_path / "a.json").read_bytes()
    # below the peak the run would have stopped: it is run again, and stops
    low = str(round(peak / 2, 6))
    assert _heap(tmp_path / "c.json", store, "--max-overlap-fraction", low) == 0
    stopped = read_result(tmp_path / "c.json")
    assert stopped["status"] == "unstable" and OVERLAP_STOP in stopped["reason"]
    assert read_result(next(store.glob("*.json")))["status"] == "unstable"  # stored in its place
    # that stop answers only under its own threshold; the default threshold runs it through
    assert _heap(tmp_path / "d.json", store, "--max-overlap-fraction", low) == 0
    assert (tmp_path / "d.json").read_bytes() == (tmp_path / "c.json").read_bytes()
    assert _heap(tmp_path / "e.json", store) == 0
    again = read_result(tmp_path / "e.json")
    assert again["status"] == "ok" and again["aor"] == done["aor"]
    # computed afresh under a higher threshold, the run is the same bit for bit
    other = tmp_path / "other_store"
    assert _heap(tmp_path / "f.json", other, "--max-overlap-fraction", "0.95") == 0
    higher = read_result(tmp_path / "f.json")
    assert higher["wall_time"] != done["wall_time"]  # a new run, not the stored one
    assert (higher["aor"], higher["phase_cost"]) == (done["aor"], done["phase_cost"])
