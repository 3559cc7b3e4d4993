"""The heap stage: input validation (parameters, seed, sample-file rows), the engine warm-up and
the fields that describe the code and the startup of a run."""

from __future__ import annotations

from pathlib import Path

import pytest

from demcal import fingerprint
from demcal.bulk.samples import read_sample_row
from demcal.errors import ConfigError
from demcal.heap import HeapConfig
from demcal.heap.stage import prepare, run_or_reuse
from demcal.tables.samples import read_sample_file

ROOT = Path(__file__).resolve().parents[2]
LIMESTONE = ROOT / "config" / "materials" / "limestone.yaml"
PARAMS = {"restitution": 0.5, "sliding_friction": 0.5, "rolling_friction": 0.1, "bond_number": 0.1}
HEADER = "run,restitution,sliding_friction,rolling_friction,bond_number,seed\n"
TINY = {"size_factor": 3, "measure_window": 0.005}

SAMPLE_FILES = {
    "good": HEADER + "0,0.9,0.1,0.1,0.0,11\n1,0.6,0.4,0.2,0.05,12\n",
    "columns": "run,e,mu_s,mu_r,bo,seed\n0,0.9,0.1,0.1,0.0,11\n",
    "no-rows": HEADER,
    "run-order": HEADER + "1,0.9,0.1,0.1,0.0,11\n0,0.6,0.4,0.2,0.05,12\n",
    "float-seed": HEADER + "0,0.9,0.1,0.1,0.0,1.5\n",
    "nan": HEADER + "0,0.9,nan,0.1,0.0,11\n1,0.6,0.4,0.2,0.05,12\n",
    "text": HEADER + "0,0.9,0.1,high,0.0,11\n",
}


@pytest.mark.parametrize("case", sorted(SAMPLE_FILES))
def test_sample_row_reader_agrees_with_the_sample_file_reader(tmp_path, case):
    path = tmp_path / "samples.csv"
    path.write_text(SAMPLE_FILES[case])
    try:
        frame = read_sample_file(path)
    except ConfigError as exc:
        with pytest.raises(ConfigError) as info:
            read_sample_row(path, 0)
        assert (info.value.file, info.value.key) == (exc.file, exc.key)
        return
    for run in range(len(frame)):
        params, seed = read_sample_row(path, run)
        assert seed == frame["seed"][run]
        assert params == {name: frame[name][run] for name in params}
    with pytest.raises(ConfigError) as info:
        read_sample_row(path, len(frame))
    assert info.value.key == "run" and info.value.file == str(path)


def test_prepare_validates_every_input(tmp_path):
    samples = tmp_path / "s.csv"
    samples.write_text(HEADER + "0,1.5,0.1,0.1,0.0,11\n1,0.6,0.4,0.2,0.05,-3\n")
    job = prepare(LIMESTONE, TINY, parameters=PARAMS, seed=3)
    assert job.seed == 3 and job.parameters == PARAMS
    assert job.config == HeapConfig(size_factor=3, measure_window=0.005)
    cases = [
        (dict(parameters=PARAMS), "command line", "seed"),
        (dict(parameters={**PARAMS, "bond_number": None}, seed=1), "command line", "bond_number"),
        (dict(parameters={**PARAMS, "restitution": 2.0}, seed=1), "command line", "restitution"),
        (dict(parameters=PARAMS, seed=1, samples=samples, run=0), "command line", "restitution"),
        (dict(samples=samples), "command line", "run"),
        (dict(parameters=PARAMS, seed=1, run=0), "command line", "run"),
        (dict(samples=samples, run=0), str(samples), "run 0: restitution"),
        (dict(samples=samples, run=1), str(samples), "run 1: seed"),
        (dict(samples=samples, run=2), str(samples), "run"),
    ]
    for kwargs, file, key in cases:
        with pytest.raises(ConfigError) as info:
            prepare(LIMESTONE, TINY, **kwargs)
        assert (info.value.file, info.value.key) == (file, key), kwargs
    with pytest.raises(ConfigError) as info:
        prepare(LIMESTONE, {"adhesion_mass": "grams"}, parameters=PARAMS, seed=1)
    assert info.value.key == "adhesion_mass"
    with pytest.raises(ConfigError) as info:
        prepare(LIMESTONE, {"colour": 1}, parameters=PARAMS, seed=1, key_name=str.upper)
    assert info.value.key == "COLOUR"


def test_nothing_is_written_for_bad_input(tmp_path):
    store, snap = tmp_path / "store", tmp_path / "snap"
    with pytest.raises(ConfigError):
        run_or_reuse(
            LIMESTONE,
            {**TINY, "max_wall_time": -1},
            parameters=PARAMS,
            seed=1,
            cache_dir=store,
            snapshot_dir=snap,
        )
    assert not store.exists() and not snap.exists()


def test_result_records_startup_and_engine(tmp_path):
    result = run_or_reuse(
        LIMESTONE, {**TINY, "max_sim_time": 0.002}, parameters=PARAMS, seed=1, log=lambda _: None
    )
    assert result["engine_hash"] == fingerprint.engine_hash()
    assert isinstance(result["startup_time"], float) and result["startup_time"] >= 0.0
    assert result["startup_time"] <= result["wall_time"]
