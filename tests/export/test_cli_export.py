"""`demcal export` from the command line: files written, one-line errors, nothing written."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from demcal.cli import main
from tests.export.helpers import CONTACT, write_calibrated

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("law", ["linear", "hertz"])
def test_export_writes_both_files(tmp_path, law, capsys) -> None:
    cal = write_calibrated(tmp_path / "calibrated.yaml", law)
    out = tmp_path / "out"
    assert main(["export", "--calibrated", str(cal), "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["limestone_F1_liggghts.in", "limestone_F1_mercurydpm.h"]
    fragment = (out / "limestone_F1_liggghts.in").read_text()
    assert "pair_coeff * *" in fragment and "member F1" in fragment
    source = (out / "limestone_F1_mercurydpm.h").read_text()
    assert "addLimestoneF1Species(SpeciesHandler& handler)" in source
    assert str(out / "limestone_F1_liggghts.in") in capsys.readouterr().out


def test_export_one_format_of_another_member(tmp_path) -> None:
    cal = write_calibrated(tmp_path / "calibrated.yaml", "hertz")
    out = tmp_path / "out"
    args = ["export", "--calibrated", str(cal), "--member", "F2", "--format", "liggghts"]
    assert main([*args, "--out", str(out)]) == 0
    assert [p.name for p in out.iterdir()] == ["limestone_F2_liggghts.in"]


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


def test_unknown_member_is_one_line_and_writes_nothing(tmp_path, capsys) -> None:
    cal = write_calibrated(tmp_path / "calibrated.yaml", "linear")
    out = tmp_path / "out"
    args = ["export", "--calibrated", str(cal), "--member", "F9", "--out", str(out)]
    assert main(args) == 2
    err = _one_line_error(capsys)
    assert "family.id" in err and "'F9'" in err and "F1, F2" in err and str(cal) in err
    assert not out.exists()


def test_missing_contact_block_asks_for_the_material(tmp_path, capsys) -> None:
    cal = write_calibrated(tmp_path / "calibrated.yaml", None)
    out = tmp_path / "out"
    assert main(["export", "--calibrated", str(cal), "--out", str(out)]) == 2
    err = _one_line_error(capsys)
    assert "'contact'" in err and "--material config/materials/limestone.yaml" in err
    assert not out.exists()


def test_missing_contact_block_with_the_material_file(tmp_path) -> None:
    cal = write_calibrated(tmp_path / "calibrated.yaml", None)
    out = tmp_path / "out"
    material = ROOT / "config" / "materials" / "limestone.yaml"
    args = ["export", "--calibrated", str(cal), "--material", str(material)]
    assert main([*args, "--adhesion-mass", "d50_particle", "--out", str(out)]) == 0
    fragment = (out / "limestone_F1_liggghts.in").read_text()
    assert "law linear; constants from" in fragment and str(material) in fragment
    assert "adhesion_mass d50_particle" in fragment


BAD_CONTACT = [  # law, the line replaced and its replacement, the key, the allowed range
    ("hertz", "poisson_ratio: 0.25", "poisson_ratio: 0.7", "contact.poisson_ratio",
     "0 <= nu < 0.5"),
    ("linear", "contact:", "contact:\n  dt_fraction: 1.5", "contact.dt_fraction",
     "0 < dt_fraction <= 1"),
]  # fmt: skip


@pytest.mark.parametrize(("law", "line", "bad", "key", "allowed"), BAD_CONTACT)
def test_bad_contact_value_names_the_key(tmp_path, capsys, law, line, bad, key, allowed) -> None:
    cal = write_calibrated(tmp_path / "calibrated.yaml", law)
    cal.write_text(cal.read_text().replace(line, bad))
    assert main(["export", "--calibrated", str(cal), "--out", str(tmp_path / "o")]) == 2
    err = _one_line_error(capsys)
    assert key in err and bad.split(": ")[-1] in err and allowed in err
    assert not (tmp_path / "o").exists()


def _time_step_line(out: Path) -> str:
    fragment = (out / "limestone_F1_liggghts.in").read_text()
    return next(x for x in fragment.splitlines() if " time step" in x)


@pytest.mark.parametrize("speed", [None, 10.0])  # None: the material default, 0.5 m/s
def test_hertz_time_step_comes_from_the_hertz_contact_time(tmp_path, speed) -> None:
    """The fragment's time step for a hertz file with its own Young's modulus is 1/20 of the
    analytic Hertz contact time of two d_min grains, 2.8683 (m*^2 / (R* E*^2 v))^(1/5) with
    E* = Y / (2 (1 - nu^2)), not of the linear collision time the file also carries."""
    cal = write_calibrated(tmp_path / "calibrated.yaml", "hertz")
    if speed is not None:
        cal.write_text(
            cal.read_text().replace(
                "poisson_ratio: 0.25", f"poisson_ratio: 0.25\n  impact_velocity: {speed}"
            )
        )
    out = tmp_path / "out"
    assert main(["export", "--calibrated", str(cal), "--out", str(out)]) == 0
    v = 0.5 if speed is None else speed
    d, rho = CONTACT["d_min"], CONTACT["density"]
    m_star, r_star = rho * math.pi * d**3 / 12.0, d / 4.0
    e_star = CONTACT["youngs_modulus"] / (2.0 * (1.0 - CONTACT["poisson_ratio"] ** 2))
    t_hertz = 2.8683 * (m_star**2 / (r_star * e_star**2 * v)) ** 0.2
    line = _time_step_line(out)
    assert f"at {v!r} m/s" in line
    assert float(line.split("=")[-1].split()[0]) == pytest.approx(t_hertz / 20.0, rel=1e-3)
    assert abs(t_hertz - CONTACT["collision_time"]) > 0.1 * CONTACT["collision_time"]


def test_linear_time_step_is_the_collision_time_over_20(tmp_path) -> None:
    out = tmp_path / "out"
    main(["export", "--calibrated", str(write_calibrated(tmp_path / "c.yaml")), "--out", str(out)])
    line = _time_step_line(out)
    assert float(line.split("=")[-1].split()[0]) == pytest.approx(CONTACT["collision_time"] / 20)


def test_bad_impact_velocity_names_the_key(tmp_path, capsys) -> None:
    cal = write_calibrated(tmp_path / "calibrated.yaml", "hertz")
    cal.write_text(
        cal.read_text().replace("poisson_ratio: 0.25", "poisson_ratio: 0.25\n  impact_velocity: -1")
    )
    assert main(["export", "--calibrated", str(cal), "--out", str(tmp_path / "o")]) == 2
    err = _one_line_error(capsys)
    assert "contact.impact_velocity" in err and "-1" in err and "> 0" in err
    assert not (tmp_path / "o").exists()


STEP_LABELS = [(None, "demcal's default time step"), (0.1, "time step of the calibration's")]


@pytest.mark.parametrize(("dt_fraction", "label"), STEP_LABELS)
def test_the_fragment_names_the_step_it_was_calibrated_at(tmp_path, dt_fraction, label) -> None:
    """A calibration at t_c / 10 (contact.dt_fraction 0.1, the default run's) gives a fragment
    whose time step is t_c / 10; a file without the key (older) gets the schema's t_c / 20."""
    cal = write_calibrated(tmp_path / "calibrated.yaml", "linear")
    if dt_fraction is not None:
        cal.write_text(
            cal.read_text().replace("contact:", f"contact:\n  dt_fraction: {dt_fraction}")
        )
    out = tmp_path / "out"
    assert main(["export", "--calibrated", str(cal), "--out", str(out)]) == 0
    line = _time_step_line(out)
    want = CONTACT["collision_time"] * (dt_fraction or 0.05)
    assert label in line and float(line.split("=")[-1].split()[0]) == pytest.approx(want)
