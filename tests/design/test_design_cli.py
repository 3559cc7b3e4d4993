"""`demcal design` on a synthetic store (an analytic heap AoR, a ridge in mu_s and Bo) and
candidate drum results with analytic AoRs: one that responds across the heap's ridge, one that
repeats it, one that responds to nothing. The files it writes, the ranking, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from demcal.cli import main
from demcal.drum.result import FORMAT as DRUM_FORMAT
from demcal.drum.result import validate_result
from demcal.materials import load_material
from demcal.parameters import PARAMETERS

LIMESTONE = Path(__file__).parents[2] / "config" / "materials" / "limestone.yaml"
RANGES = load_material(LIMESTONE).surrogate_ranges
LO, HI = RANGES.lower_array, RANGES.upper_array
#: Froude -> the candidate drum's AoR: across the heap's ridge, along it, nothing
RESPONSES = {
    0.03: lambda t: 30 + 20 * t[:, 1] - 20 * t[:, 3],
    0.06: lambda t: 30 + 20 * t[:, 1] + 5 * t[:, 3],
    0.24: lambda t: 35 + 0 * t[:, 0],
}


def heap(theta):
    return 25 + 20 * theta[:, 1] + 5 * theta[:, 3]


def drum_result(theta, seed, froude, aor) -> dict:
    """A drum result file's content with the analytic AoR (every field the reader checks)."""
    result = {
        "format": DRUM_FORMAT,
        "status": "ok",
        "reason": "",
        "limit": None,
        "phase": "done",
        "parameters": dict(zip(PARAMETERS, map(float, theta), strict=True)),
        "seed": int(seed),
        "aor": float(aor),
        "aor_std": 0.3,
        "aor_profile": float(aor),
        "aor_windows": [float(aor)] * 3,
        "steady_time": 0.1,
        "particles_inserted": 100,
        "particles_kept": 100,
        "sim_time": {"settle": 0.1, "rotate": 0.2, "measure": 0.3, "total": 0.6},
        "revolutions": 0.5,
        "wall_time": 2.0,
        "particle_timesteps_per_second": 1e6,
        "geometry": {},
        "material": {"name": "limestone", "path": str(LIMESTONE)},
        "drum_config": {"froude": froude},
        "engine_hash": "x",
        "demcal_version": "0",
    }
    return validate_result(result)


def _store(tmp_path: Path, froudes=tuple(RESPONSES)) -> tuple[Path, list[Path]]:
    rng = np.random.default_rng(11)
    design = LO + rng.random((40, 4)) * (HI - LO)  # the training design, one seed each
    frame = pd.DataFrame(design, columns=list(PARAMETERS))
    frame["seed"] = np.arange(40)
    frame["status"] = "ok"
    frame["aor"] = heap(design) + rng.normal(0, 0.5, 40)
    table = tmp_path / "train.csv"
    frame.to_csv(table, index=False)
    runs = []
    for froude in froudes:
        aor = RESPONSES[froude](design) + rng.normal(0, 0.3, 40)
        for i, (theta, y) in enumerate(zip(design, aor, strict=True)):
            path = tmp_path / f"fr{froude}_{i}.json"
            path.write_text(json.dumps(drum_result(theta, i, froude, y)))
            runs.append(path)
    return table, runs


def _args(tmp_path, table, runs, *extra):
    return [
        "design", "--material", str(LIMESTONE), "--tables", str(table),
        "--drum-runs", *map(str, runs), "--calibration-scale", "8", "--reference-scale", "8",
        "--points", "8192", "--truths", "40", "--candidates", *map(str, RESPONSES),
        "--out-yaml", str(tmp_path / "design.yaml"), "--out-md", str(tmp_path / "design.md"),
        "--out-figure", str(tmp_path / "design.png"), *extra,
    ]  # fmt: skip


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("design")
    table, runs = _store(tmp)
    assert main(_args(tmp, table, runs)) == 0
    return tmp


def test_the_test_across_the_ridge_ranks_first_and_the_inert_one_last(written) -> None:
    doc = yaml.safe_load((written / "design.yaml").read_text())
    assert doc["format"] == "demcal-design/1" and doc["material"] == "limestone"
    assert doc["ranking"] == ["drum_fr0.03", "drum_fr0.06", "drum_fr0.24"]
    across, along, inert = (doc["candidates"][n]["expected"] for n in doc["ranking"])
    # the lead is clear: the paired gain differences are many standard errors
    assert doc["equally_informative"] == ["drum_fr0.03"]
    for name in ("drum_fr0.06", "drum_fr0.24"):
        margin = doc["gain_below_leader"][name]
        assert margin["bits"] > 2 * margin["se"] > 0
    assert across["information_gain_se"] > 0
    mu_s, bo = "sliding_friction", "bond_number"
    for p in (mu_s, bo):
        assert (
            across["width90_fraction"][p]["after"] < 0.5 * across["width90_fraction"][p]["before"]
        )
    assert across["separation_probability"] > 0.5 > along["separation_probability"]
    # a drum that responds to nothing: the emulator's mean is flat (only the GP's fitted
    # wiggles in noise remain), so the posterior hardly moves
    assert abs(inert["volume_reduction"]) < 0.05
    assert inert["separation_probability"] == 0.0
    assert doc["dem_cost"] == {"runs": 120, "ok": 120, "wall_time_s": 240.0}
    assert doc["candidates"]["drum_fr0.03"]["emulator"]["rows"] == 40
    # how much each candidate responds over the box: 8 deg (std of 20 mu_s - 20 Bo) and ~0
    assert doc["candidates"]["drum_fr0.03"]["response_std"] == pytest.approx(8.2, abs=0.5)
    assert doc["candidates"]["drum_fr0.24"]["response_std"] < 0.3


def test_the_markdown_and_the_figure(written) -> None:
    text = (written / "design.md").read_text()
    assert text.startswith("# Which measurement next: limestone")
    assert (
        "Next measurement: the drum at Froude 0.03 is expected to be the most informative" in text
    )
    assert "120 drum runs (120 ok), 240 s of DEM wall time" in text
    assert (written / "design.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_same_inputs_same_document(written, tmp_path) -> None:
    table, runs = _store(tmp_path)
    assert main(_args(tmp_path, table, runs)) == 0
    first = yaml.safe_load((written / "design.yaml").read_text())
    again = yaml.safe_load((tmp_path / "design.yaml").read_text())
    first.pop("seconds"), again.pop("seconds")
    assert first == again


def test_a_candidate_without_runs_is_one_line_naming_it(tmp_path, capsys) -> None:
    table, runs = _store(tmp_path, froudes=(0.03, 0.06))
    assert main(_args(tmp_path, table, runs)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "demcal design: error: command line: key '--candidates' has value [0.24]; "
        "allowed: Froude numbers with runs in --drum-runs"
    ]
    assert not (tmp_path / "design.yaml").exists()


def test_a_bad_setting_names_its_option(tmp_path, capsys) -> None:
    table, runs = _store(tmp_path)
    assert main(_args(tmp_path, table, runs, "--truths", "5")) == 2
    assert "key '--truths' has value 5; allowed: an integer >= 20" in capsys.readouterr().err


def test_calibrated_reads_the_design_line_and_refuses_another_materials(written) -> None:
    from demcal.errors import ConfigError
    from demcal.report.stages import next_measurement_line

    material = load_material(LIMESTONE)
    line = next_measurement_line(written / "design.yaml", material)
    assert line.startswith("Next measurement: the drum at Froude 0.03")
    other = yaml.safe_load((written / "design.yaml").read_text())
    other["material"] = "quartz_sand"
    path = written / "other.yaml"
    path.write_text(yaml.safe_dump(other))
    with pytest.raises(ConfigError, match="key 'material' has value 'quartz_sand'"):
        next_measurement_line(path, material)


def test_two_candidates_that_measure_the_same_are_told_apart_by_nothing(tmp_path) -> None:
    """A second candidate with exactly the first one's drum results (relabelled Froude 0.12):
    the same emulator, the same gains on the common truths, so a margin of 0 +- 0 and both
    reported as equally informative; the inert candidate is not."""
    table, runs = _store(tmp_path, froudes=(0.03, 0.24))
    copies = []
    for path in runs:
        data = json.loads(path.read_text())
        if data["drum_config"]["froude"] == 0.03:
            data["drum_config"]["froude"] = 0.12
            copy = path.with_name(path.name.replace("fr0.03", "fr0.12"))
            copy.write_text(json.dumps(data))
            copies.append(copy)
    args = _args(tmp_path, table, runs + copies)
    at = args.index("--candidates") + 1
    args[at : at + len(RESPONSES)] = ["0.03", "0.12", "0.24"]
    assert main(args) == 0
    doc = yaml.safe_load((tmp_path / "design.yaml").read_text())
    assert sorted(doc["equally_informative"]) == ["drum_fr0.03", "drum_fr0.12"]
    tied = next(n for n in doc["equally_informative"] if n != doc["most_informative"])
    assert doc["gain_below_leader"][tied] == {"bits": 0.0, "se": 0.0}
    assert doc["gain_below_leader"]["drum_fr0.24"]["bits"] > 0.5
    text = (tmp_path / "design.md").read_text()
    assert "Not told apart from it on 40 simulated truths" in text
    assert "0.00 +- 0.00 bits less" in text
