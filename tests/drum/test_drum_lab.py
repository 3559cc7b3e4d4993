"""A drum built like the lab's (`drum.build: lab`): radius and depth in mm, speed in rpm, fill
by mass, end walls that turn with the drum with the material's wall friction; refused before
any insertion when it needs more particles than `max_particles`."""

import math
from pathlib import Path

import pytest
import yaml

from demcal.drum import DrumConfig, run_drum_test
from demcal.drum.protocol import (
    DrumGeometry,
    check_particle_count,
    drum_speed,
    fill_fraction,
    wall_frictions,
)
from demcal.drum.result import validate_result
from demcal.errors import ConfigError
from demcal.materials import load_material

LIMESTONE = Path(__file__).resolve().parents[2] / "config/materials/limestone.yaml"
PARAMS = dict(restitution=0.5, sliding_friction=0.5, rolling_friction=0.5, bond_number=0.0)


def _quiet(message: str) -> None:
    pass


def _material(tmp_path, **changes):
    data = {**yaml.safe_load(LIMESTONE.read_text()), **changes}
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_material(path)


def test_the_lab_drum_is_built_in_mm_and_turns_at_its_rpm():
    psd = load_material(LIMESTONE).psd
    config = DrumConfig(build="lab", radius_mm=69.0, depth_mm=185.0, rpm=21.0)
    geometry = DrumGeometry.of(psd, config)
    assert (geometry.radius, geometry.depth) == (pytest.approx(0.069), pytest.approx(0.185))
    assert drum_speed(geometry, config) == pytest.approx(21.0 * 2 * math.pi / 60)
    scaled = DrumConfig(size_factor=10.0, froude=0.06)
    g = DrumGeometry.of(psd, scaled)
    assert g == DrumGeometry.from_psd(psd, 10.0)
    assert drum_speed(g, scaled) == pytest.approx(0.06 * math.sqrt(9.81 / g.radius))


def test_a_fill_mass_is_a_solid_volume_share_and_too_much_is_refused(tmp_path):
    material = load_material(LIMESTONE)
    config = DrumConfig(build="lab", radius_mm=10.0, depth_mm=5.0, fill_mass_g=1.0)
    geometry = DrumGeometry.of(material.psd, config)
    expected = 1e-3 / material.density / (math.pi * 0.01**2 * 0.005)
    assert fill_fraction(material, geometry, config) == pytest.approx(expected)
    assert fill_fraction(material, geometry, DrumConfig(fill_fraction=0.2)) == 0.2
    heavy = DrumConfig(build="lab", radius_mm=10.0, depth_mm=5.0, fill_mass_g=10.0)
    with pytest.raises(ConfigError, match="fill_mass_g.*at most"):
        fill_fraction(material, geometry, heavy)


def test_a_lab_drum_of_a_fine_powder_is_refused_before_inserting(tmp_path):
    material = load_material(LIMESTONE)  # d50 138 um: a GranuDrum cell holds millions
    config = DrumConfig(build="lab")
    geometry = DrumGeometry.of(material.psd, config)
    with pytest.raises(ConfigError, match="max_particles.*build: scaled"):
        check_particle_count(material.psd, geometry, config.fill_fraction, config)
    with pytest.raises(ConfigError, match="max_particles"):
        run_drum_test(material, PARAMS, 1, config)


def test_walls_default_to_mercurydpm_and_frictional_ones_take_the_material_s(tmp_path):
    plain = load_material(LIMESTONE)
    assert wall_frictions(plain, DrumConfig(), 0.3, 0.02) == {
        "end_walls": (0.0, 0.0),
        "drum_wall": (1.0, 1.0),
    }
    lab = DrumConfig(end_walls="frictional", drum_wall="frictional")
    assert wall_frictions(plain, lab, 0.3, 0.02) == {
        "end_walls": (0.3, 0.02),
        "drum_wall": (0.3, 0.02),
    }  # without wall_friction: the combination's own
    glass = _material(tmp_path, wall_friction={"sliding_friction": 0.2, "rolling_friction": 0.01})
    assert glass.wall_friction == (0.2, 0.01)
    assert wall_frictions(glass, lab, 0.3, 0.02)["end_walls"] == (0.2, 0.01)


def test_bad_wall_friction_names_the_key(tmp_path):
    with pytest.raises(ConfigError, match="wall_friction"):
        _material(tmp_path, wall_friction={"sliding_friction": -1, "rolling_friction": 0.0})


def test_a_tiny_lab_drum_with_turning_frictional_end_walls_runs(tmp_path):
    """A drum of about 130 limestone grains (0.83 mm, 0.25 mm deep) at 60 rpm with glass-like
    end walls: the run finishes, records its walls, and differs from the frictionless one."""
    glass = _material(tmp_path, wall_friction={"sliding_friction": 0.4, "rolling_friction": 0.1})
    tiny = dict(build="lab", radius_mm=0.83, depth_mm=0.25, rpm=60.0, steady_tolerance=2.0,
                measure_windows=3)  # fmt: skip
    runs = {
        walls: run_drum_test(glass, PARAMS, 1, DrumConfig(**tiny, end_walls=walls), log=_quiet)
        for walls in ("frictional", "frictionless")
    }
    for r in runs.values():
        r = validate_result(r)
        assert r["status"] == "ok", r["reason"]
        assert r["geometry"]["drum_radius"] == pytest.approx(0.83e-3)
        assert r["geometry"]["angular_velocity"] == pytest.approx(2 * math.pi)
        assert 50 < r["particles_inserted"] < 400
    assert runs["frictional"]["walls"]["end_walls"] == [0.4, 0.1]
    assert "walls" not in runs["frictionless"]  # MercuryDPM's walls: the fields of before
    assert runs["frictional"]["aor"] != runs["frictionless"]["aor"]


def test_the_workflow_refuses_a_lab_drum_too_big_for_the_powder_before_any_job(tmp_path):
    from tests.workflow.helpers import dry_run_in_process, prepare_workdir

    workdir = prepare_workdir(
        tmp_path,
        {"materials": ["limestone_drum"], "observables": ["heap_aor", "drum_aor"],
         "drum": {"build": "lab"}},
    )  # fmt: skip
    code, printed = dry_run_in_process(workdir)
    assert code == 1
    assert "key 'drum.max_particles' has value 200000; allowed: at least" in printed
    assert "config/materials/limestone_drum.yaml" in printed
    assert not (workdir / "results").exists()
