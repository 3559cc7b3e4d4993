"""Heap settings validation, the result-file reader and the VTK snapshot round trip."""

import json

import numpy as np
import pytest

from demcal.bulk.parameters import validate_parameters
from demcal.bulk.snapshot import read_vtp, write_vtp
from demcal.errors import ConfigError, ResultFileError
from demcal.heap.config import HeapConfig
from demcal.heap.result import FORMAT, read_result
from demcal.heap.snapshot import write_side_view

GOOD = {"restitution": 0.5, "sliding_friction": 0.5, "rolling_friction": 0.1, "bond_number": 0}


@pytest.mark.parametrize(
    "change, key",
    [
        ({"restitution": 1.5}, "restitution"),
        ({"restitution": -0.1}, "restitution"),
        ({"sliding_friction": -0.2}, "sliding_friction"),
        ({"rolling_friction": "high"}, "rolling_friction"),
        ({"bond_number": float("nan")}, "bond_number"),
        ({"friction": 0.3}, "friction"),
    ],
)
def test_bad_parameters(change, key):
    with pytest.raises(ConfigError) as info:
        validate_parameters({**GOOD, **change}, "x.csv")
    assert info.value.key == key and info.value.file == "x.csv"


def test_missing_parameter():
    params = dict(GOOD)
    del params["bond_number"]
    with pytest.raises(ConfigError) as info:
        validate_parameters(params)
    assert info.value.key == "bond_number"


def test_parameters_at_the_limits_are_accepted():
    assert (
        validate_parameters({**GOOD, "restitution": 0, "sliding_friction": 0})["restitution"] == 0
    )


@pytest.mark.parametrize(
    "field, value",
    [
        ("size_factor", 0),
        ("dt_fraction", -1),
        ("check_interval", 0),
        ("check_interval", 2.5),
        ("rest_criterion", "kinetic"),
        ("solid_fraction", 0.7),
        ("measure_window", -0.1),
        ("max_wall_time", 0),
        ("threads", 0),
        ("max_overlap_fraction", 2.0),
        ("dt_fraction", 1.5),
        ("max_sim_time", float("nan")),
        ("max_wall_time", float("inf")),
        ("size_factor", True),
        ("adhesion_mass", "grams"),
        ("adhesion_mass", "MercuryDPM"),
        ("snapshot", "yes"),
    ],
)
def test_bad_heap_config(field, value):
    with pytest.raises(ConfigError) as info:
        HeapConfig(**{field: value})
    assert info.value.key == field
    with pytest.raises(ConfigError) as info:
        HeapConfig.from_mapping({field: value}, "config/config.yaml", "heap")
    assert info.value.key == f"heap.{field}" and info.value.file == "config/config.yaml"
    assert "\n" not in str(info.value) and "allowed" in str(info.value)


def test_unknown_adhesion_mass_names_the_key_and_the_choices():
    with pytest.raises(ConfigError) as info:
        HeapConfig.from_mapping({"adhesion_mass": "grams"}, "config/config.yaml", "heap")
    assert str(info.value) == (
        "config/config.yaml: key 'heap.adhesion_mass' has value 'grams'; "
        "allowed: one of mercurydpm, d50_particle"
    )


def test_heap_config_from_mapping():
    cfg = HeapConfig.from_mapping({"size_factor": 8, "rest_criterion": "potential"})
    assert cfg.size_factor == 8 and cfg.rest_criterion == "potential"
    assert cfg.dt_fraction == pytest.approx(1 / 20) and cfg.check_interval == 1000
    with pytest.raises(ConfigError) as info:
        HeapConfig.from_mapping({"sise_factor": 8})
    assert info.value.key == "heap.sise_factor"
    # the workflow's whole heap: section is accepted; reference_scale is not a run setting
    assert HeapConfig.from_mapping({"reference_scale": 15, "size_factor": 8}) == HeapConfig()
    with pytest.raises(ConfigError) as info:
        HeapConfig.from_mapping({"reference_scale": 0})
    assert info.value.key == "heap.reference_scale"


def _result(**change):
    data = {
        "format": FORMAT,
        "status": "ok",
        "reason": "",
        "phase": "done",
        "parameters": GOOD,
        "seed": 1,
        "aor": 31.2,
        "aor_first": 31.0,
        "aor_profile": 30.4,
        "particles_inserted": 280,
        "particles_kept": 190,
        "sim_time": {"fill": 0.1, "settle": 0.08, "measure": 0.05, "total": 0.23},
        "wall_time": 1.0,
        "particle_timesteps_per_second": 1e6,
        "material": {"name": "limestone", "path": "x"},
        "heap_config": {},
        "demcal_version": "0",
    }
    data.update(change)
    return data


def test_read_result_accepts_a_valid_file(tmp_path):
    path = tmp_path / "run.json"
    path.write_text(json.dumps(_result()))
    assert read_result(path)["aor"] == 31.2  # also without the fields added in version 1
    new_fields = {"limit": None, "startup_time": 0.4, "engine_hash": "22a5f02907b6c422"}
    path.write_text(json.dumps(_result(**new_fields)))
    assert read_result(path)["startup_time"] == 0.4
    for limit in ("max_sim_time", "max_wall_time"):
        timeout = _result(status="timeout", limit=limit, aor=None, aor_first=None)
        path.write_text(json.dumps({**timeout, "aor_profile": None}))
        assert read_result(path)["limit"] == limit


@pytest.mark.parametrize(
    "text",
    [
        json.dumps(_result())[:-20],  # truncated
        "\x00\x01garbage",
        json.dumps([1, 2]),
        json.dumps(_result(format="other/1")),
        json.dumps({k: v for k, v in _result().items() if k != "particles_kept"}),
        json.dumps(_result(status="crashed")),
        json.dumps(_result(status="timeout")),  # a failed run must not carry an AoR
        json.dumps(_result(aor="31")),
        json.dumps(_result(limit="max_wall_time")),  # a limit without a timeout
        json.dumps(
            _result(status="timeout", limit="patience", aor=None, aor_first=None, aor_profile=None)
        ),
        json.dumps(_result(startup_time="slow")),
    ],
    ids=[
        "truncated",
        "garbled",
        "not-object",
        "format",
        "missing",
        "status",
        "aor-on-fail",
        "aor-type",
        "limit-on-ok",
        "unknown-limit",
        "startup-type",
    ],
)
def test_read_result_rejects_bad_files(tmp_path, text):
    path = tmp_path / "run.json"
    path.write_text(text)
    with pytest.raises(ResultFileError, match="run.json"):
        read_result(path)


def test_read_result_missing_file(tmp_path):
    with pytest.raises(ResultFileError, match="none.json"):
        read_result(tmp_path / "none.json")


def test_vtp_round_trip_and_png(tmp_path):
    rng = np.random.default_rng(0)
    pos, vel = rng.random((25, 3)) * 1e-3, rng.normal(size=(25, 3))
    radii = rng.uniform(4e-5, 6e-5, 25)
    write_vtp(tmp_path / "heap.vtp", pos, radii, vel)
    back = read_vtp(tmp_path / "heap.vtp")
    assert np.array_equal(back["positions"], pos) and np.array_equal(back["velocity"], vel)
    assert np.array_equal(back["radius"], radii)
    write_side_view(tmp_path / "heap.png", pos, radii, 1e-3, 30.0, "test")
    assert (tmp_path / "heap.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (tmp_path / "bad.vtp").write_text("<VTKFile><PolyData>")
    with pytest.raises(ResultFileError, match="bad.vtp"):
        read_vtp(tmp_path / "bad.vtp")
