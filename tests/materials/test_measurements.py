"""`measurements:` in material files: the single measured_aor, several observables, a value
derived from repeats (or their summary), bad input, and that no measurement enters a run's cache
key."""

import math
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
from tests.materials.checks import assert_one_line_error

CONFIG = Path(__file__).resolve().parents[2] / "config" / "materials"
HEAP, DRUM = {"value": 33.0, "weight": 1.0}, {"value": 38.5, "weight": 1.0}
ONE_FORM = "one form per measurement: value (and uncertainty), repeats, or mean, std and count"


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


def test_a_drum_only_material_loads_where_the_caller_asks_for_the_drum(tmp_path):
    """A file with drum_aor alone (no heap measured) loads for a drum-only calibration and for a
    single run, and stops the heap's stages with the key and why."""
    path = _material(
        tmp_path, lambda d: (d.pop("measured_aor"), d.update(measurements={"drum_aor": DRUM}))
    )
    drum_only = load_material(path, measured=("drum_aor",))
    assert drum_only.measured_aor is None
    assert [(m.name, m.value) for m in drum_only.measurements] == [("drum_aor", 38.5)]
    assert load_material(path, measured=()).measurements == drum_only.measurements
    with pytest.raises(ConfigError) as info:
        load_material(path)
    assert info.value.key == "measured_aor" and "lists drum_aor only" in str(info.value)
    with pytest.raises(ConfigError) as info:
        load_material(CONFIG / "limestone.yaml", measured=("drum_aor",))
    assert info.value.key == "measurements.drum_aor"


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
        "a known key (value, weight, uncertainty, repeats, mean, std, count)",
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
    # Repeats and their summary (mean, std, count).
    "one repeat": (
        lambda d: d.update(measurements={"heap_aor": {"repeats": [33.0]}}),
        "measurements.heap_aor.repeats",
        "a list of at least 2 of a number in (0, 90)",
    ),
    "no repeats": (
        lambda d: d.update(measurements={"heap_aor": {"repeats": []}}),
        "measurements.heap_aor.repeats",
        "a list of at least 2",
    ),
    "repeats not a list": (
        lambda d: d.update(measurements={"heap_aor": {"repeats": "33, 34"}}),
        "measurements.heap_aor.repeats",
        "a list of at least 2",
    ),
    "repeat not a number": (
        lambda d: d.update(measurements={"heap_aor": {"repeats": [32.5, "33.5"]}}),
        "measurements.heap_aor.repeats.1",
        "a number in (0, 90)",
    ),
    "repeat above 90": (
        lambda d: d.update(measurements={"drum_aor": {"repeats": [38.0, 95.0]}}),
        "measurements.drum_aor.repeats.1",
        "a number in (0, 90)",
    ),
    "nan repeat": (
        lambda d: d.update(measurements={"heap_aor": {"repeats": [float("nan"), 33.0]}}),
        "measurements.heap_aor.repeats.0",
        "a finite number",
    ),
    "value and repeats": (
        lambda d: d.update(measurements={"heap_aor": {"value": 33.0, "repeats": [33.1, 32.4]}}),
        "measurements.heap_aor.repeats",
        f"{ONE_FORM} (this entry also gives value)",
    ),
    "uncertainty and repeats": (
        lambda d: d.update(measurements={"heap_aor": {"repeats": [32, 34], "uncertainty": 1}}),
        "measurements.heap_aor.repeats",
        f"{ONE_FORM} (this entry also gives uncertainty)",
    ),
    "repeats and summary": (
        lambda d: d.update(
            measurements={"heap_aor": {"repeats": [32, 34], "mean": 33, "std": 1, "count": 2}}
        ),
        "measurements.heap_aor.mean",
        f"{ONE_FORM} (this entry also gives repeats)",
    ),
    "value and summary": (
        lambda d: d.update(
            measurements={"drum_aor": {"value": 38.5, "mean": 38.5, "std": 1, "count": 5}}
        ),
        "measurements.drum_aor.mean",
        f"{ONE_FORM} (this entry also gives value)",
    ),
    "value and std": (
        lambda d: d.update(measurements={"drum_aor": {"value": 38.5, "std": 1.1}}),
        "measurements.drum_aor.std",
        f"{ONE_FORM} (this entry also gives value)",
    ),
    "uncertainty without value": (
        lambda d: d.update(measurements={"drum_aor": {"uncertainty": 0.5}}),
        "measurements.drum_aor.value",
        "the key is missing; or give repeats, or mean, std and count",
    ),
    "negative std": (
        lambda d: d.update(measurements={"heap_aor": {"mean": 33, "std": -1.1, "count": 5}}),
        "measurements.heap_aor.std",
        "a number >= 0",
    ),
    "count below 2": (
        lambda d: d.update(measurements={"heap_aor": {"mean": 33, "std": 1.1, "count": 1}}),
        "measurements.heap_aor.count",
        "an integer >= 2",
    ),
    "count not an integer": (
        lambda d: d.update(measurements={"heap_aor": {"mean": 33, "std": 1.1, "count": 4.5}}),
        "measurements.heap_aor.count",
        "an integer >= 2",
    ),
    "count a bool": (
        lambda d: d.update(measurements={"heap_aor": {"mean": 33, "std": 1.1, "count": True}}),
        "measurements.heap_aor.count",
        "an integer >= 2",
    ),
    "mean not a number": (
        lambda d: d.update(measurements={"heap_aor": {"mean": "33", "std": 1.1, "count": 5}}),
        "measurements.heap_aor.mean",
        "a number in (0, 90)",
    ),
    "std not a number": (
        lambda d: d.update(measurements={"heap_aor": {"mean": 33, "std": "1.1", "count": 5}}),
        "measurements.heap_aor.std",
        "a number >= 0",
    ),
    "summary without count": (
        lambda d: d.update(measurements={"heap_aor": {"mean": 33, "std": 1.1}}),
        "measurements.heap_aor.count",
        "the key is missing; mean, std and count are given together",
    ),
    "summary without mean": (
        lambda d: d.update(measurements={"drum_aor": {"std": 1.1, "count": 5}}),
        "measurements.drum_aor.mean",
        "the key is missing; mean, std and count are given together",
    ),
    "standard error above the uncertainty's bound": (
        lambda d: (
            d.pop("measured_aor"),
            d.update(measurements={"heap_aor": {"repeats": [1, 89]}}),
        ),
        "measurements.heap_aor.repeats",
        "a standard error std / sqrt(n) <= 30 deg",
    ),
    "summary's standard error above the bound": (
        lambda d: d.update(measurements={"heap_aor": {"mean": 33, "std": 70, "count": 4}}),
        "measurements.heap_aor.std",
        "a standard error std / sqrt(n) <= 30 deg",
    ),
    "mean of repeats disagrees with measured_aor": (
        lambda d: d.update(measurements={"heap_aor": {"repeats": [33.0, 35.0]}}),
        "measurements.heap_aor.repeats",
        "equal to measured_aor (33.0) when both are given; their mean is 34",
    ),
    "summary mean disagrees with measured_aor": (
        lambda d: d.update(measurements={"heap_aor": {"mean": 34.0, "std": 1.0, "count": 3}}),
        "measurements.heap_aor.mean",
        "equal to measured_aor (33.0) when both are given",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_measurements_raise_one_clear_error(tmp_path, case):
    change, key, allowed = BAD[case]
    assert_one_line_error(_material(tmp_path, change), key, allowed)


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


def test_repeats_give_their_mean_and_standard_error(tmp_path):
    m = _load(tmp_path, lambda d: d.update(measurements={"heap_aor": {"repeats": [32, 33, 34]}}))
    (heap,) = m.measurements
    assert m.measured_aor == heap.value == 33.0
    assert heap.uncertainty == pytest.approx(1 / math.sqrt(3)) == pytest.approx(0.57735, abs=5e-6)
    assert (heap.count, heap.std, heap.repeats, heap.weight) == (3, 1.0, (32.0, 33.0, 34.0), 1.0)
    assert heap.form == "repeats"
    # The sample std (ddof = 1), as numpy computes it, over sqrt(n).
    repeats = [33.1, 32.4, 33.9, 32.6, 33.0]
    m = _load(
        tmp_path,
        lambda d: (
            d.pop("measured_aor"),
            d.update(measurements={"heap_aor": {"repeats": repeats, "weight": 2}}),
        ),
        "five.yaml",
    )
    (heap,) = m.measurements
    assert heap.value == pytest.approx(np.mean(repeats), rel=1e-15)
    assert heap.std == pytest.approx(np.std(repeats, ddof=1), rel=1e-12)
    assert heap.uncertainty == pytest.approx(np.std(repeats, ddof=1) / math.sqrt(5), rel=1e-12)
    assert heap.weight == 2.0 and heap.count == 5


def test_a_summary_gives_its_mean_and_standard_error(tmp_path):
    m = _load(
        tmp_path,
        lambda d: d.update(
            measurements={
                "heap_aor": {"mean": 33, "std": 1.1, "count": 5},
                "drum_aor": {"mean": 38.5, "std": 0, "count": 2, "weight": 0.5},
            }
        ),
    )
    heap, drum = m.measurements
    assert heap.value == 33.0 and heap.uncertainty == pytest.approx(0.4919, abs=5e-5)
    assert heap.uncertainty == pytest.approx(1.1 / math.sqrt(5))
    assert (heap.count, heap.std, heap.repeats, heap.form) == (5, 1.1, (), "summary")
    assert (drum.value, drum.uncertainty, drum.weight, drum.count) == (38.5, 0.0, 0.5, 2)
    assert (
        heap.describe()
        == "heap_aor 33 deg: mean of 5 repeats, std 1.1 deg, standard error 0.49 deg"
    )


def test_the_value_form_loads_as_before(tmp_path):
    """A stated value and uncertainty are kept as given (the workflow's rerun triggers hash
    name, value and uncertainty); count and std stay None."""
    m = _load(
        tmp_path,
        lambda d: d.update(
            measurements={"heap_aor": {"value": 33.0, "uncertainty": 0.3}, "drum_aor": DRUM}
        ),
    )
    assert m.measurements == (
        Measurement("heap_aor", 33.0, 1.0, 0.3),
        Measurement("drum_aor", 38.5, 1.0, 0.5),
    )
    assert all(x.form == "value" and x.count is None and x.std is None for x in m.measurements)
    assert m.measurements[0].describe() == "heap_aor 33 deg, uncertainty 0.3 deg"
    for name in ("limestone", "limestone_drum", "quartz_sand"):
        for x in load_material(CONFIG / f"{name}.yaml").measurements:
            assert (x.uncertainty, x.count, x.std, x.repeats) == (0.5, None, None, ()), name


def test_repeats_load_with_the_same_physics_and_run_keys_as_the_value_form(tmp_path):
    """The form of a measurement is no part of the physics or of any run's cache key, and the
    triple the workflow hashes (name, value, uncertainty) is the value form's."""
    params = {
        "restitution": 0.7,
        "sliding_friction": 0.3,
        "rolling_friction": 0.2,
        "bond_number": 0.1,
    }
    repeats = [32, 33, 34]
    stated = _load(
        tmp_path,
        lambda d: d.update(
            measurements={"heap_aor": {"value": 33.0, "uncertainty": 1 / math.sqrt(3)}}
        ),
        "value.yaml",
    )
    derived = _load(
        tmp_path, lambda d: d.update(measurements={"heap_aor": {"repeats": repeats}}), "rep.yaml"
    )
    summary = _load(
        tmp_path,
        lambda d: d.update(measurements={"heap_aor": {"mean": 33, "std": 1, "count": 3}}),
        "sum.yaml",
    )
    for m in (derived, summary):
        assert m.physics() == stated.physics()
        assert m.measured_aor == stated.measured_aor
        assert m.observables().values.tolist() == stated.observables().values.tolist()
        hashed = [[x.name, x.value, x.uncertainty] for x in m.measurements]
        assert hashed == [[x.name, x.value, x.uncertainty] for x in stated.measurements]
        for config, protocol in ((HeapConfig(), "heap"), (DrumConfig(), "drum")):
            assert cache.run_key(
                m, params, 1, config, protocol=protocol, engine="e"
            ) == cache.run_key(stated, params, 1, config, protocol=protocol, engine="e")


def _dry_run_with(tmp_path, heap):
    from tests.workflow.helpers import dry_run_in_process, prepare_workdir

    workdir = prepare_workdir(tmp_path)
    path = workdir / "config" / "materials" / "limestone.yaml"
    data = yaml.safe_load(path.read_text())
    data.pop("measured_aor")
    data["measurements"] = {"heap_aor": heap}
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    code, printed = dry_run_in_process(workdir)
    return code, printed, workdir


def test_a_material_with_repeats_passes_the_workflows_checks(tmp_path):
    code, printed, workdir = _dry_run_with(tmp_path, {"repeats": [33.1, 32.4, 33.9, 32.6, 33.0]})
    assert code == 0, printed
    assert not (workdir / "results").exists()


def test_a_material_with_one_repeat_stops_the_workflow(tmp_path):
    code, printed, workdir = _dry_run_with(tmp_path, {"repeats": [33.0]})
    assert code != 0
    assert "limestone.yaml" in printed and "measurements.heap_aor.repeats" in printed
    assert not (workdir / "results").exists()
