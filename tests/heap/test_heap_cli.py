"""`demcal heap`: input validation before the run, result and snapshot files, sample-file rows."""

import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from demcal.bulk.snapshot import read_vtp
from demcal.cli import main
from demcal.heap.result import read_result

ROOT = Path(__file__).resolve().parents[2]
LIMESTONE = str(ROOT / "config/materials/limestone.yaml")
TINY = ["--size-factor", "3", "--measure-window", "0.005"]
PARAMS = [
    "--restitution",
    "0.5",
    "--sliding-friction",
    "0.5",
    "--rolling-friction",
    "0.1",
    "--bond-number",
    "0.1",
    "--seed",
    "4",
]


def test_cli_writes_result_and_snapshot(tmp_path, capsys):
    out, snap = tmp_path / "run.json", tmp_path / "snap"
    code = main(
        [
            "heap",
            "--material",
            LIMESTONE,
            *PARAMS,
            *TINY,
            "--out",
            str(out),
            "--snapshot",
            str(snap),
        ]
    )
    assert code == 0
    result = read_result(out)
    assert result["status"] == "ok", result["reason"]
    assert result["parameters"]["bond_number"] == 0.1 and result["seed"] == 4
    assert result["heap_config"]["size_factor"] == 3.0
    assert len(read_vtp(snap / "heap.vtp")["radius"]) == result["particles_kept"]
    assert (snap / "heap.png").exists()
    assert "phase=fill" in capsys.readouterr().err  # progress lines on stderr


def test_cli_takes_a_row_of_a_sample_file(tmp_path):
    samples = tmp_path / "samples.csv"
    samples.write_text(
        "run,restitution,sliding_friction,rolling_friction,bond_number,seed\n"
        "0,0.9,0.1,0.1,0.0,11\n1,0.6,0.4,0.2,0.05,12\n"
    )
    out = tmp_path / "run_1.json"
    code = main(
        [
            "heap",
            "--material",
            LIMESTONE,
            "--samples",
            str(samples),
            "--run",
            "1",
            *TINY,
            "--max-sim-time",
            "0.004",
            "--out",
            str(out),
            "--quiet",
        ]
    )
    assert code == 0  # a timeout is data, not a failure of the command
    result = read_result(out)
    assert result["status"] == "timeout" and result["seed"] == 12
    assert result["parameters"] == {
        "restitution": 0.6,
        "sliding_friction": 0.4,
        "rolling_friction": 0.2,
        "bond_number": 0.05,
    }


@pytest.mark.parametrize(
    "argv, key",
    [
        (["--restitution", "1.5"], "--restitution"),
        (["--sliding-friction", "-0.1"], "--sliding-friction"),
        (["--dt-fraction", "0"], "--dt-fraction"),
        (["--check-interval", "0"], "--check-interval"),
        (["--measure-window", "-1"], "--measure-window"),
        (["--threads", "0"], "--threads"),
        (["--adhesion-mass", "grams"], "--adhesion-mass"),
        (["--contact-law", "jkr"], "--contact-law"),
        (["--rest-criterion", "sleepy"], "--rest-criterion"),
        (["--solid-fraction", "0.9"], "--solid-fraction"),
        (["--size-factor", "big"], "--size-factor"),
        (["--max-sim-time", "nan"], "--max-sim-time"),
        (["--check-interval", "2.5"], "--check-interval"),
        (["--max-overlap-fraction", "0"], "--max-overlap-fraction"),
        (["--bond-number", "strong"], "--bond-number"),
        (["--seed", "-1"], "--seed"),
        (["--seed", "one"], "--seed"),
    ],
)
def test_cli_rejects_bad_values_and_writes_nothing(tmp_path, capsys, argv, key):
    out = tmp_path / "run.json"
    store = tmp_path / "store"
    base = dict(zip(PARAMS[::2], PARAMS[1::2], strict=True))
    base.update(dict(zip(argv[::2], argv[1::2], strict=True)))
    flat = [x for pair in base.items() for x in pair]
    argv = ["heap", "--material", LIMESTONE, *TINY, *flat, "--out", str(out), "--quiet"]
    code = main([*argv, "--cache-dir", str(store)])
    assert code == 2 and not out.exists() and not store.exists()
    err = capsys.readouterr().err
    assert key in err and "allowed" in err
    assert err.count("\n") == 1  # one line, no traceback, no usage text


def test_bad_adhesion_mass_message(tmp_path, capsys):
    out = tmp_path / "run.json"
    argv = ["heap", "--material", LIMESTONE, *PARAMS, "--adhesion-mass", "grams"]
    assert main([*argv, "--out", str(out)]) == 2 and not out.exists()
    assert capsys.readouterr().err == (
        "demcal heap: error: command line: key '--adhesion-mass' has value 'grams'; "
        "allowed: one of mercurydpm, d50_particle\n"
    )
    assert main([*argv[:-1], "0.7", "--out", str(out)]) == 2
    assert "key '--adhesion-mass' has value '0.7'" in capsys.readouterr().err


def test_cli_adhesion_mass_reaches_the_result(tmp_path):
    out = tmp_path / "run.json"
    argv = ["heap", "--material", LIMESTONE, *PARAMS, *TINY, "--max-sim-time", "0.002"]
    assert main([*argv, "--adhesion-mass", "d50_particle", "--quiet", "--out", str(out)]) == 0
    result = read_result(out)
    assert result["heap_config"]["adhesion_mass"] == "d50_particle"
    assert result["status"] == "timeout" and result["limit"] == "max_sim_time"


def test_cli_input_errors(tmp_path, capsys):
    out = tmp_path / "run.json"
    missing_seed = PARAMS[:-2]
    assert main(["heap", "--material", LIMESTONE, *missing_seed, "--out", str(out)]) == 2
    assert "--seed" in capsys.readouterr().err
    assert (
        main(["heap", "--material", str(tmp_path / "none.yaml"), *PARAMS, "--out", str(out)]) == 2
    )
    assert "none.yaml" in capsys.readouterr().err
    samples = tmp_path / "s.csv"
    samples.write_text(
        "run,restitution,sliding_friction,rolling_friction,bond_number,seed\n0,1.5,0.1,0.1,0.0,11\n"
    )
    assert (
        main(
            [
                "heap",
                "--material",
                LIMESTONE,
                "--samples",
                str(samples),
                "--run",
                "3",
                "--out",
                str(out),
            ]
        )
        == 2
    )
    assert "s.csv" in capsys.readouterr().err
    assert (
        main(
            [
                "heap",
                "--material",
                LIMESTONE,
                "--samples",
                str(samples),
                "--run",
                "0",
                "--out",
                str(out),
            ]
        )
        == 2
    )
    assert "restitution" in capsys.readouterr().err
    assert not out.exists()


def test_help_names_every_option_with_its_unit(capsys):
    with pytest.raises(SystemExit):
        main(["heap", "--help"])
    text = capsys.readouterr().out
    for option in (
        "--material",
        "--restitution",
        "--sliding-friction",
        "--rolling-friction",
        "--bond-number",
        "--seed",
        "--size-factor",
        "--out",
        "--snapshot",
        "--samples",
        "--run",
        "--dt-fraction",
        "--check-interval",
        "--measure-window",
        "--max-sim-time",
        "--max-wall-time",
        "--threads",
        "--rest-criterion",
        "--adhesion-mass",
        "--max-overlap-fraction",
        "--rest-ratio",
        "--solid-fraction",
        "--cache-dir",
    ):
        assert option in text
    assert "mercurydpm" in text and "d50_particle" in text
    assert "seconds" in text and "dimensionless" in text


def test_second_process_starts_fast_from_the_numba_cache(tmp_path):
    """Compiled kernels are cached: a fresh process runs a (timed-out) heap in seconds."""
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    argv = [
        str(Path(sys.executable).parent / "demcal"),
        "heap",
        "--material",
        LIMESTONE,
        *PARAMS,
        *TINY,
        "--max-sim-time",
        "1e-4",
        "--check-interval",
        "10",
        "--quiet",
    ]
    subprocess.run([*argv, "--out", str(tmp_path / "warm.json")], check=True, env=env)
    # CPU time, not wall time: the shared machine's load must not decide the test.
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([*argv, "--out", str(tmp_path / "a.json")], check=True, env=env)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    assert read_result(tmp_path / "a.json")["status"] == "timeout"
    # Interpreter, imports and cached kernels take ~3 s; compiling the kernels takes > 10 s.
    assert cpu < 6.0
