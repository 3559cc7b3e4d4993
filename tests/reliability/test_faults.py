"""The fault matrix: kills at every stage, corrupted results, failing iterations, determinism and
atomic writes. Each test runs the real tiny workflow."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pandas as pd
import pytest

from demcal.io import write_json_atomic
from tests.workflow.helpers import prepare_workdir, run_snakemake, snakemake_cmd, subprocess_env

GL = Path("results/limestone/gl_default")
SUR = Path("results/limestone/surrogate")

#: Stages to kill in: (name, log file that appears when the job starts, its output).
KILL_POINTS = [
    ("heap run", GL / "logs/runs/iter_0/run_1.log", GL / "runs/iter_0/run_1.json"),
    ("aggregation", GL / "logs/tables/iter_0.log", GL / "tables/iter_0.csv"),
    ("GrainLearning update", GL / "logs/state/iter_0.log", GL / "state/iter_0.json"),
    ("surrogate training", SUR / "logs/models/nn_round0.log", SUR / "models/nn_round0.pt"),
]


def _ok(proc: subprocess.CompletedProcess) -> None:
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-6000:]


def _tables(workdir: Path) -> dict[str, pd.DataFrame]:
    return {
        str(p.relative_to(workdir)): pd.read_csv(p).drop(columns=["wall_time"])
        for p in sorted((workdir / "results").glob("**/tables/*.csv"))
    }


def _run_results(workdir: Path) -> dict[Path, bytes]:
    """Contents of the finished runs: a recomputed run differs at least in its wall time."""
    return {p: p.read_bytes() for p in (workdir / "results").glob("**/runs/**/*.json")}


def _kill_when_running(workdir: Path, log: Path, output: Path, cores: int = 2) -> bool:
    """Start the workflow; SIGKILL it (and its jobs) while the job writing `output` runs.
    Returns False when the job finished before it could be caught."""
    proc = subprocess.Popen(
        snakemake_cmd(workdir, cores=cores),
        cwd=workdir,
        env=subprocess_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.monotonic() + 900
    try:
        while not (workdir / log).exists():
            if proc.poll() is not None or time.monotonic() > deadline:
                return False
            time.sleep(0.01)
        caught = not (workdir / output).exists()
        os.killpg(proc.pid, signal.SIGKILL)
        return caught
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


@pytest.fixture
def reference(tiny_reference: Path) -> Path:
    return tiny_reference


def test_killed_at_every_stage_loses_nothing(reference: Path, tmp_path: Path) -> None:
    workdir = prepare_workdir(tmp_path)
    completed: dict[Path, bytes] = {}
    for stage, log, output in KILL_POINTS:
        caught = _kill_when_running(workdir, log, output)
        assert caught, f"the workflow was not caught during the {stage}"
        _ok(run_snakemake(workdir, "--unlock"))  # the lock a killed Snakemake leaves behind
        # Nothing half-written under a final name: every result present parses.
        for path in (workdir / "results").glob("**/runs/**/*.json"):
            json.loads(path.read_text())
        completed.update({p: m for p, m in _run_results(workdir).items() if p not in completed})
    _ok(run_snakemake(workdir))
    for path, content in completed.items():
        assert path.read_bytes() == content, f"{path} was recomputed after a kill"
    got, want = _tables(workdir), _tables(reference)
    assert got.keys() == want.keys()
    for name in want:
        pd.testing.assert_frame_equal(got[name], want[name], obj=name)


def test_corrupted_result_is_named_and_redone(reference: Path, tmp_path: Path) -> None:
    import shutil

    workdir = tmp_path / "work"
    shutil.copytree(reference, workdir, symlinks=True)
    victim = workdir / GL / "runs/iter_1/run_3.json"
    table = workdir / GL / "tables/iter_1.csv"
    before = table.read_text()
    victim.write_text(victim.read_text()[:40])  # truncated, as by a full disk

    proc = run_snakemake(workdir)
    assert proc.returncode != 0
    message = proc.stdout + proc.stderr
    for log in (workdir / GL / "logs/tables").glob("*.log"):
        message += log.read_text()
    assert "run_3.json" in message
    # Snakemake removes the stale table before the aggregation that then refuses the file:
    # no table holds the corrupted run.
    assert not table.exists() or table.read_text() == before, "a table holds a corrupted run"

    # The message tells how to redo it; doing so restores the uninterrupted result.
    assert f"rm {GL / 'runs/iter_1/run_3.json'}" in message
    assert f"--forcerun {GL / 'tables/iter_1.csv'}" in message
    victim.unlink()
    _ok(run_snakemake(workdir, "--forcerun", str(GL / "tables/iter_1.csv")))
    pd.testing.assert_frame_equal(
        pd.read_csv(table).drop(columns=["wall_time"]),
        pd.read_csv(reference / GL / "tables/iter_1.csv").drop(columns=["wall_time"]),
    )


def test_iteration_where_every_run_fails_stops_with_a_clear_message(tmp_path: Path) -> None:
    workdir = prepare_workdir(
        tmp_path, {"heap": {"max_sim_time": 1e-4}, "surrogate": {"enabled": False}}
    )
    proc = run_snakemake(workdir)
    assert proc.returncode != 0
    log = (workdir / GL / "logs/state/iter_0.log").read_text()
    assert "all 5 runs" in log.lower() or "every run" in log.lower(), log
    assert not (workdir / GL / "state/iter_0.json").exists()
    table = pd.read_csv(workdir / GL / "tables/iter_0.csv")
    assert (table["status"] == "timeout").all()


def test_same_config_gives_identical_tables_with_one_and_two_cores(
    reference: Path, tmp_path: Path
) -> None:
    workdir = prepare_workdir(tmp_path)
    _ok(run_snakemake(workdir, cores=1))
    got, want = _tables(workdir), _tables(reference)
    assert got.keys() == want.keys()
    for name in want:
        pd.testing.assert_frame_equal(got[name], want[name], obj=name)


def test_atomic_write_leaves_old_file_and_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "run.json"
    write_json_atomic(target, {"status": "ok"})
    with pytest.raises(ValueError):
        write_json_atomic(target, {"aor": float("nan")})  # not serialisable as strict JSON
    assert json.loads(target.read_text()) == {"status": "ok"}
    assert [p.name for p in tmp_path.iterdir()] == ["run.json"]
