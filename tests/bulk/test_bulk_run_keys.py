"""Run-cache keys of a fixed heap and a fixed drum job, pinned to fixed values: moving or
rewording the code that builds a key must not change it, or every stored run would be computed
again."""

from __future__ import annotations

from pathlib import Path

import pytest

from demcal import fingerprint
from demcal.bulk import cache
from demcal.bulk.stage import prepare
from demcal.drum import stage as drum_stage
from demcal.drum.config import DrumConfig
from demcal.heap import stage as heap_stage
from demcal.heap.config import HeapConfig
from demcal.materials import load_material

LIMESTONE = Path(__file__).resolve().parents[2] / "config" / "materials" / "limestone.yaml"
MATERIAL = load_material(LIMESTONE)
PARAMS = {"restitution": 0.5, "sliding_friction": 0.5, "rolling_friction": 0.1, "bond_number": 0.1}
ENGINE = "0123456789abcdef"
#: A stand-in for this machine's compiler stack, so that the pinned keys hold on every machine.
NUMERICS = {"target": "x86-64-v3", "numba": "0"}


@pytest.fixture(autouse=True)
def fixed_numerics(monkeypatch):
    monkeypatch.setattr(fingerprint, "numerics", lambda: NUMERICS)


def test_the_heap_key_of_a_fixed_job_is_unchanged():
    key = cache.run_key(
        MATERIAL, PARAMS, 1, HeapConfig(size_factor=3), protocol="heap", engine=ENGINE
    )
    assert key == "b905062bf69d192daddffea6602567eef74e837c94a3e9052e978dfbc95cb7c7"


def test_the_drum_key_of_a_fixed_job_is_unchanged():
    key = cache.run_key(
        MATERIAL, PARAMS, 1, DrumConfig(size_factor=6), protocol="drum", engine=ENGINE
    )
    assert key == "2b7352e9267f7647e918482dba40412e64c06e6a47f3dba4ef66a32f1d3e46bb"


def test_each_test_keys_its_jobs_with_its_name_and_engine_hash(monkeypatch):
    monkeypatch.setattr(fingerprint, "engine_hash", lambda: "h" * 16)
    monkeypatch.setattr(fingerprint, "drum_engine_hash", lambda: "d" * 16)
    inputs = dict(parameters=PARAMS, seed=1)
    heap = heap_stage.prepare(LIMESTONE, {"size_factor": 3}, **inputs)
    drum = prepare(LIMESTONE, {"size_factor": 6}, make_config=DrumConfig.from_settings, **inputs)
    assert heap_stage.run_key(heap) == cache.run_key(
        MATERIAL, PARAMS, 1, HeapConfig(size_factor=3), protocol="heap", engine="h" * 16
    )
    assert drum_stage.run_key(drum) == cache.run_key(
        MATERIAL, PARAMS, 1, DrumConfig(size_factor=6), protocol="drum", engine="d" * 16
    )


def test_a_listed_refactor_keeps_the_older_engine_hash(monkeypatch):
    monkeypatch.setattr(fingerprint, "source_hash", lambda *packages: "new" + packages[-1])
    monkeypatch.setattr(fingerprint, "SAME_NUMBERS", {"newmaterials": "old-heap"})
    assert fingerprint.engine_hash() == "old-heap"
    # an unlisted fingerprint (any later edit) is its own
    assert fingerprint.drum_engine_hash() == "newdrum"
