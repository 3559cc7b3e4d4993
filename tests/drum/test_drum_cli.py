"""`demcal drum`: bad options are one-line errors naming the option and what is allowed, with
nothing written; a valid command writes a result (a run cut short by max-sim-time)."""

from pathlib import Path

import pytest

from demcal.cli import main
from demcal.drum import read_result
from demcal.drum.config import DrumConfig
from demcal.errors import ConfigError

LIMESTONE = str(Path(__file__).resolve().parents[2] / "config/materials/limestone.yaml")
PARAMS = [
    *("--restitution", "0.5", "--sliding-friction", "0.5"),
    *("--rolling-friction", "0.1", "--bond-number", "0", "--seed", "1"),
]


@pytest.mark.parametrize(
    "option, value, allowed",
    [
        ("--froude", "0", "a number in (0.0, 1.0]"),
        ("--fill-fraction", "0.5", "a number in (0.0, 0.3]"),
        ("--size-factor", "-3", "a number > 0"),
        ("--measure-windows", "1", "an integer >= 2"),
        ("--check-interval", "2.5", "an integer >= 1"),
        ("--steady-tolerance", "abc", "a number > 0"),
        ("--adhesion-mass", "grams", "one of mercurydpm, d50_particle"),
        ("--rolling-friction", "-1", "a number >= 0"),
        ("--aor-measure", "median", "one of centre_of_mass, surface"),
        ("--surface-band", "1.5", "a number in (0.0, 1.0]"),
    ],
)
def test_bad_option_is_one_line_naming_it(tmp_path, capsys, option, value, allowed):
    out = tmp_path / "run.json"
    args = ["drum", "--material", LIMESTONE, *PARAMS, "--out", str(out), option, value]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert f"'{option}'" in err and allowed in err, err
    assert not out.exists()


def test_missing_seed_is_named(tmp_path, capsys):
    out = tmp_path / "run.json"
    assert main(["drum", "--material", LIMESTONE, *PARAMS[:-2], "--out", str(out)]) == 2
    assert "'--seed'" in capsys.readouterr().err and not out.exists()


def test_cli_writes_a_result(tmp_path):
    out = tmp_path / "run.json"
    settings = ["--size-factor", "6", "--max-sim-time", "0.03"]
    assert (
        main(["drum", "--material", LIMESTONE, *PARAMS, *settings, "--out", str(out), "--quiet"])
        == 0
    )
    result = read_result(out)
    assert result["status"] == "timeout" and result["drum_config"]["size_factor"] == 6.0


def test_config_refuses_bad_values_and_unknown_keys():
    with pytest.raises(ConfigError, match="froude"):
        DrumConfig(froude=float("nan"))
    with pytest.raises(ConfigError, match="'drum.speed'"):
        DrumConfig.from_settings({"speed": 1}, "config.yaml", lambda k: f"drum.{k}")
    assert DrumConfig.from_settings({"check_interval": 500.0}).check_interval == 500
