"""`measurements:` in material files: the single measured_aor, several observables, bad input,
and that no measurement enters a run's cache key."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from demcal import schemas
from demcal.drum.config import DrumConfig
from demcal.errors import ConfigError
from demcal.heap import cache
from demcal.heap.config import HeapConfig
from demcal.materials import OBSERVABLES, Measurement, load_material

CONFIG = Path(__file__).resolve().parents[2] / "config" / "materials"
HEAP, DRUM = {"value": 33.0, "weight": 1.0}, {"value": 38.5, "weight": 1.0}


def _material(tmp_path, change, name="m.yaml"):
    data = yaml.safe_load((CONFIG / "limestone.yaml").read_text())
    change(data)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _load(tmp_path, change, name="m.yaml"):
    return load_material(_material(tmp_path, change, name))


def test_observable_names_come_from_the_schema():
    assert OBSERVABLES == ("heap_aor", "drum_aor")
    assert tuple(schemas.load("material")["properties"]["measurements"]["properties"]) == (
        OBSERVABLES
    )


def test_measured_aor_alone_means_heap_aor_of_weight_one():
    m = load_material(CONFIG / "limestone.yaml")
    assert m.measured_aor == 33.0
    assert m.measurements == (Measurement("heap_aor", 33.0, 1.0),)
    obs = m.observables()
    assert obs.names == ("heap_aor",)
    assert obs.values.tolist() == [33.0] and obs.weights.tolist() == [1.0]


def test_several_measurements_in_canonical_order_with_default_weight(tmp_path):
    # The file lists the drum first and gives no heap weight: order and default come from
    # the schema, not from the file.
    m = _load(
        tmp_path,
        lambda d: d.update(
            measurements={"drum_aor": {"value": 38.5, "weight": 2}, "heap_aor": {"value": 33.0}}
        ),
    )
    assert m.measurements == (
        Measurement("heap_aor", 33.0, 1.0),
        Measurement("drum_aor", 38.5, 2.0),
    )
    obs = m.observables()
    assert obs.names == ("heap_aor", "drum_aor")
    np.testing.assert_array_equal(obs.values, [33.0, 38.5])
    np.testing.assert_array_equal(obs.weights, [1.0, 2.0])
    np.testing.assert_array_equal(obs.inverse_weights, [1.0, 0.5])
    # A subset keeps the canonical order whatever order it is asked in.
    assert m.observables(["drum_aor", "heap_aor"]).names == ("heap_aor", "drum_aor")
    assert m.observables(["drum_aor"]).values.tolist() == [38.5]


def test_measurements_without_measured_aor_give_it_from_heap_aor(tmp_path):
    m = _load(
        tmp_path,
        lambda d: (d.pop("measured_aor"), d.update(measurements={"heap_aor": {"value": 31.5}})),
    )
    assert m.measured_aor == 31.5
    assert m.measurements == (Measurement("heap_aor", 31.5, 1.0),)


def test_measured_aor_and_drum_only_block_add_up(tmp_path):
    m = _load(tmp_path, lambda d: d.update(measurements={"drum_aor": DRUM}))
    assert [x.name for x in m.measurements] == ["heap_aor", "drum_aor"]
    assert m.measured_aor == 33.0


def test_asking_for_an_unmeasured_observable_names_the_file(tmp_path):
    m = load_material(CONFIG / "limestone.yaml")
    with pytest.raises(ConfigError) as info:
        m.observables(["heap_aor", "drum_aor"])
    assert info.value.key == "measurements.drum_aor" and "limestone.yaml" in str(info.value)


# (change, key the error names, text of what is allowed)
BAD = {
    "zero weight": (
        lambda d: d.update(measurements={"drum_aor": {"value": 38.5, "weight": 0}}),
        "measurements.drum_aor.weight",
        "a number > 0",
    ),
    "negative weight": (
        lambda d: d.update(measurements={"heap_aor": {"value": 33.0, "weight": -1}}),
        "measurements.heap_aor.weight",
        "a number > 0",
    ),
    "weight not a number": (
        lambda d: d.update(measurements={"drum_aor": {"value": 38.5, "weight": "high"}}),
        "measurements.drum_aor.weight",
        "a number > 0",
    ),
    "infinite weight": (
        lambda d: d.update(measurements={"drum_aor": {"value": 38.5, "weight": float("inf")}}),
        "measurements.drum_aor.weight",
        "a finite number",
    ),
    "angle above 90": (
        lambda d: d.update(measurements={"drum_aor": {"value": 95}}),
        "measurements.drum_aor.value",
        "a number in (0, 90)",
    ),
    "angle zero": (
        lambda d: d.update(measurements={"drum_aor": {"value": 0}}),
        "measurements.drum_aor.value",
        "a number in (0, 90)",
    ),
    "missing value": (
        lambda d: d.update(measurements={"drum_aor": {"weight": 2}}),
        "measurements.drum_aor.value",
        "the key is missing",
    ),
    "unknown observable": (
        lambda d: d.update(measurements={"bulk_density": {"value": 1.2}}),
        "measurements.bulk_density",
        "a known key (heap_aor, drum_aor)",
    ),
    "unknown measurement key": (
        lambda d: d.update(measurements={"drum_aor": {"value": 38.5, "unit": "deg"}}),
        "measurements.drum_aor.unit",
        "a known key (value, weight, uncertainty)",
    ),
    "empty measurements": (
        lambda d: d.update(measurements={}),
        "measurements",
        "heap_aor, drum_aor",
    ),
    "heap disagrees with measured_aor": (
        lambda d: d.update(measurements={"heap_aor": {"value": 35.0}}),
        "measurements.heap_aor.value",
        "equal to measured_aor (33.0) when both are given",
    ),
    "no heap at all": (
        lambda d: (d.pop("measured_aor"), d.update(measurements={"drum_aor": DRUM})),
        "measured_aor",
        "or give measurements.heap_aor",
    ),
    "no measurement at all": (
        lambda d: d.pop("measured_aor"),
        "measured_aor",
        "the key is missing",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_measurements_raise_one_clear_error(tmp_path, case):
    change, key, allowed = BAD[case]
    path = _material(tmp_path, change)
    with pytest.raises(ConfigError) as info:
        load_material(path)
    err, text = info.value, str(info.value)
    assert (err.key, err.file) == (key, str(path))
    assert allowed in err.allowed
    assert text.startswith(f"{path}: key '{key}' has value ") and "\n" not in text


def test_measurements_stay_out_of_the_run_cache_key(tmp_path):
    """Adding a drum value, changing it or a weight, or moving the heap value into the block
    keeps every heap and drum run key; a physical edit (density) changes them."""
    params = {
        "restitution": 0.7,
        "sliding_friction": 0.3,
        "rolling_friction": 0.2,
        "bond_number": 0.1,
    }

    def keys(material):
        return (
            cache.run_key(material, params, 1, HeapConfig(), engine="e"),
            cache.run_key(material, params, 1, DrumConfig(), protocol="drum", engine="e"),
        )

    reference = keys(load_material(CONFIG / "limestone.yaml"))
    edits = {
        "with drum": lambda d: d.update(measurements={"heap_aor": HEAP, "drum_aor": DRUM}),
        "other drum": lambda d: d.update(measurements={"drum_aor": {"value": 41.0, "weight": 3}}),
        "only block": lambda d: (d.pop("measured_aor"), d.update(measurements={"heap_aor": HEAP})),
        "other heap": lambda d: (
            d.pop("measured_aor"),
            d.update(measurements={"heap_aor": {"value": 36.0, "weight": 0.5}}),
        ),
    }
    for name, edit in edits.items():
        assert keys(_load(tmp_path, edit, f"{name}.yaml".replace(" ", "_"))) == reference, name
    denser = keys(_load(tmp_path, lambda d: d.update(density=2800), "denser.yaml"))
    assert denser[0] != reference[0] and denser[1] != reference[1]
