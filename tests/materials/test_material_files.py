"""Loading and validating material files: the shipped references and every kind of bad input."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from demcal.errors import ConfigError
from demcal.materials import LogNormalPSD, TablePSD, load_material

CONFIG = Path(__file__).resolve().parents[2] / "config" / "materials"


def test_limestone_reference_data():
    m = load_material(CONFIG / "limestone.yaml")
    assert m.name == "limestone"
    assert m.density == 2761 and m.collision_time == pytest.approx(6.8e-5)
    assert m.measured_aor == 33.0
    assert isinstance(m.psd, TablePSD)
    assert m.psd.d50 == pytest.approx(138e-6)
    # Linear extension of the end segments to 0 % and 100 %.
    assert m.psd.d_min == pytest.approx(97e-6 - 10 * 41e-6 / 40)
    assert m.psd.d_max == pytest.approx(194e-6 + 10 * 56e-6 / 40)
    assert m.psd.d_min < m.psd.d_num50 < m.psd.d50
    assert set(m.attempts) == {"default", "narrowed", "upper_half"}
    assert m.attempts["narrowed"].as_dict()["rolling_friction"] == [0.0, 0.5]
    assert m.attempts["narrowed"].as_dict()["restitution"] == [0.5, 1.0]
    assert m.surrogate_ranges.as_dict()["bond_number"] == [1e-5, 1.0]


def test_quartz_sand_reference_data():
    m = load_material(CONFIG / "quartz_sand.yaml")
    assert m.density == 2653 and m.measured_aor == 33.0
    assert m.psd.d_max == pytest.approx(600e-6)  # the table already reaches 100 %
    assert m.psd.d50 == pytest.approx(425e-6 + (50 - 24.5) / (50.55 - 24.5) * 75e-6)
    assert m.attempts["narrowed"].as_dict()["restitution"] == [0.0, 1.0]
    assert m.attempts["upper_half"].as_dict()["bond_number"] == [0.5, 1.0]


def _write(tmp_path, data, name="m.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return path


def _reference():
    return yaml.safe_load((CONFIG / "limestone.yaml").read_text())


def _with(change):
    data = _reference()
    change(data)
    return data


BAD = {
    "missing key": (lambda d: d.pop("density"), "density"),
    "unknown key": (lambda d: d.update(colour="grey"), "colour"),
    "wrong type": (lambda d: d.update(density="heavy"), "density"),
    "bool is not a number": (lambda d: d.update(collision_time=True), "collision_time"),
    "negative density": (lambda d: d.update(density=-1.0), "density"),
    "aor above 90": (lambda d: d.update(measured_aor=95), "measured_aor"),
    "e above 1": (
        lambda d: d["calibration_attempts"]["default"].update(restitution=[0.5, 1.2]),
        "calibration_attempts.default.restitution.1",  # the schema names the list item
    ),
    "negative friction": (
        lambda d: d["surrogate_ranges"].update(sliding_friction=[-0.1, 1]),
        "surrogate_ranges.sliding_friction.0",
    ),
    "min above max": (
        lambda d: d["calibration_attempts"]["narrowed"].update(bond_number=[0.5, 0.1]),
        "calibration_attempts.narrowed.bond_number",
    ),
    "missing parameter": (
        lambda d: d["surrogate_ranges"].pop("rolling_friction"),
        "surrogate_ranges.rolling_friction",
    ),
    "non-monotone diameters": (
        lambda d: d["psd"].update(diameters_um=[97, 90, 194]),
        "psd.diameters_um",
    ),
    "non-monotone percentages": (
        lambda d: d["psd"].update(cumulative_volume_percent=[10, 60, 50]),
        "psd.cumulative_volume_percent",
    ),
    "percent above 100": (
        lambda d: d["psd"].update(cumulative_volume_percent=[10, 50, 101]),
        "psd.cumulative_volume_percent.2",
    ),
    "length mismatch": (
        lambda d: d["psd"].update(cumulative_volume_percent=[10, 50]),
        "psd.cumulative_volume_percent",
    ),
    "unknown psd kind": (lambda d: d["psd"].update(kind="weibull"), "psd.kind"),
    "missing psd kind": (lambda d: d["psd"].pop("kind"), "psd.kind"),
    "key of the other psd kind": (lambda d: d["psd"].update(basis="volume"), "psd.basis"),
    "negative diameter": (
        lambda d: d["psd"].update(diameters_um=[-97, 138, 194]),
        "psd.diameters_um.0",
    ),
    "flat end segment": (
        lambda d: d["psd"].update(cumulative_volume_percent=[10, 50, 50]),
        "psd.cumulative_volume_percent",
    ),
    "infinite density": (lambda d: d.update(density=float("inf")), "density"),
    "nan in a range": (
        lambda d: d["surrogate_ranges"].update(bond_number=[0.0, float("nan")]),
        "surrogate_ranges.bond_number.1",
    ),
    "range of three values": (
        lambda d: d["surrogate_ranges"].update(bond_number=[0.0, 0.5, 1.0]),
        "surrogate_ranges.bond_number",
    ),
    "range not a list": (
        lambda d: d["calibration_attempts"]["default"].update(bond_number="low"),
        "calibration_attempts.default.bond_number",
    ),
    "unknown parameter": (
        lambda d: d["surrogate_ranges"].update(friction=[0, 1]),
        "surrogate_ranges.friction",
    ),
    "no attempts": (lambda d: d.update(calibration_attempts={}), "calibration_attempts"),
    "attempt name": (
        lambda d: d["calibration_attempts"].update({"2nd try": d["surrogate_ranges"]}),
        "calibration_attempts",
    ),
    "blank name": (lambda d: d.update(name="  "), "name"),
    "description not a string": (lambda d: d.update(description=["a", "b"]), "description"),
    "psd not a mapping": (lambda d: d.update(psd="fine"), "psd"),
    "lognormal gsd <= 1": (
        lambda d: d.update(
            psd={"kind": "lognormal", "median_um": 100, "geometric_std": 0.9, "basis": "volume"}
        ),
        "psd.geometric_std",
    ),
    "lognormal bad basis": (
        lambda d: d.update(
            psd={"kind": "lognormal", "median_um": 100, "geometric_std": 1.3, "basis": "mass"}
        ),
        "psd.basis",
    ),
    "lognormal missing basis": (
        lambda d: d.update(psd={"kind": "lognormal", "median_um": 100, "geometric_std": 1.3}),
        "psd.basis",
    ),
    "lognormal zero median": (
        lambda d: d.update(
            psd={"kind": "lognormal", "median_um": 0, "geometric_std": 1.3, "basis": "volume"}
        ),
        "psd.median_um",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_material_raises_one_clear_error(tmp_path, case):
    change, key = BAD[case]
    path = _write(tmp_path, _with(change))
    with pytest.raises(ConfigError) as info:
        load_material(path)
    err = info.value
    assert err.key == key
    assert err.file == str(path)
    assert str(path) in str(err) and key in str(err) and "allowed" in str(err)
    assert "\n" not in str(err)


def test_nonexistent_file(tmp_path):
    with pytest.raises(ConfigError, match="nope.yaml"):
        load_material(tmp_path / "nope.yaml")


def test_unparsable_yaml(tmp_path):
    path = _write(tmp_path, "name: [limestone\ndensity: 2761\n")
    with pytest.raises(ConfigError) as info:
        load_material(path)
    assert info.value.file == str(path) and "YAML" in info.value.allowed


def test_lognormal_material(tmp_path):
    data = _with(
        lambda d: d.update(
            psd={"kind": "lognormal", "median_um": 140, "geometric_std": 1.3, "basis": "volume"}
        )
    )
    m = load_material(_write(tmp_path, data))
    assert isinstance(m.psd, LogNormalPSD)
    assert m.psd.d50 == pytest.approx(140e-6, rel=1e-3)  # truncation is symmetric in log d
    # Hatch-Choate: number median = volume median * exp(-3 ln^2 gsd).
    assert m.psd.d_num50 == pytest.approx(140e-6 * np.exp(-3 * np.log(1.3) ** 2), rel=0.02)


def test_schema_describes_every_key_of_the_shipped_files():
    """Every key of the material schema has a description, every object refuses unknown keys,
    and the shipped files validate."""
    from demcal import schemas

    schema = schemas.load("material")

    def walk(spec, where):
        if isinstance(spec, dict):
            if spec.get("type") == "object" and "properties" in spec:
                assert spec.get("additionalProperties") is not None or "allOf" in spec, where
            for name, sub in spec.get("properties", {}).items():
                assert "description" in sub, f"{where}.{name}"
                walk(sub, f"{where}.{name}")
            for key in ("allOf", "$defs"):
                parts = spec.get(key, {})
                for i, sub in enumerate(parts.values() if isinstance(parts, dict) else parts):
                    walk(sub.get("then", sub), f"{where}.{key}[{i}]")

    walk(schema, "material")
    assert schema["additionalProperties"] is False
    for path in CONFIG.glob("*.yaml"):
        schemas.check(yaml.safe_load(path.read_text()), schema, path)


def test_physics_ignores_target_ranges_and_description(tmp_path):
    """What a heap run depends on (Material.physics) stays put under edits of the rest."""
    reference = load_material(CONFIG / "limestone.yaml").physics()

    def edit(d):
        d.update(description="edited", measured_aor=35.0)
        d["calibration_attempts"]["default"]["bond_number"] = [0.0, 0.5]
        d["calibration_attempts"]["extra"] = d["surrogate_ranges"]
        d["surrogate_ranges"]["restitution"] = [0.6, 1.0]

    assert load_material(_write(tmp_path, _with(edit))).physics() == reference
    integer = _with(lambda d: d["psd"].update(diameters_um=[97.0, 138.0, 194.0]))
    assert load_material(_write(tmp_path, integer, "b.yaml")).physics() == reference
    denser = _with(lambda d: d.update(density=2800))
    assert load_material(_write(tmp_path, denser, "c.yaml")).physics() != reference


def test_config_readme_documents_every_material_key_and_its_examples_load(tmp_path):
    import re

    from demcal import schemas

    text = (CONFIG.parents[1] / "config" / "README.md").read_text()
    section = text[text.index("## Material file keys") :]
    schema = schemas.load("material")
    keys = list(schema["properties"])
    for branch in schema["properties"]["psd"]["allOf"]:
        keys += [f"psd.{k}" for k in branch["then"]["properties"] if k != "kind"]
    keys += list(schema["$defs"]["ranges"]["properties"])
    keys += list(schema["properties"]["measurements"]["properties"])
    keys += [f"measurements.<name>.{k}" for k in schema["$defs"]["measurement"]["properties"]]
    keys += [f"priors.<parameter>.{k}" for k in schema["$defs"]["prior"]["properties"]]
    for key in keys:
        assert f"`{key}`" in section, key
    table, lognormal, several, repeated, priors = re.findall(r"```yaml\n(.*?)```", section, re.S)
    full = yaml.safe_load(table)
    assert (
        load_material(_write(tmp_path, full)).physics()
        == load_material(CONFIG / "limestone.yaml").physics()
    )
    full["psd"] = yaml.safe_load(lognormal)["psd"]
    assert isinstance(load_material(_write(tmp_path, full, "ln.yaml")).psd, LogNormalPSD)
    # The "Several measurements" example, merged into the complete file.
    both = load_material(_write(tmp_path, {**full, **yaml.safe_load(several)}, "two.yaml"))
    assert [m.name for m in both.measurements] == ["heap_aor", "drum_aor"]
    # The "Repeated measurements" example: the numbers its comments and text quote.
    path = _write(tmp_path, {**full, **yaml.safe_load(repeated)}, "repeats.yaml")
    heap, drum = load_material(path).measurements
    assert (heap.value, heap.count, round(heap.std, 2), round(heap.uncertainty, 2)) == (
        pytest.approx(33.0),
        5,
        0.58,
        0.26,
    )
    assert (drum.value, drum.count, drum.std, round(drum.uncertainty, 2)) == (38.5, 5, 1.1, 0.49)
    assert f"`{heap.describe()}`" in " ".join(section.split())
    # The "Priors" example: one prior of each kind, the fourth parameter uniform.
    known = load_material(_write(tmp_path, {**full, **yaml.safe_load(priors)}, "priors.yaml"))
    assert {p: prior.kind for p, prior in known.priors.items()} == {
        "restitution": "fixed",
        "sliding_friction": "normal",
        "bond_number": "lognormal",
    }
