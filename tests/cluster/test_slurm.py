"""The workflow through snakemake-executor-plugin-slurm on a real one-node SLURM.

Needs root and the Debian SLURM packages (.ci/run installs them); the `slurm_cluster` fixture
in conftest.py starts and stops the daemons.
"""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

from tests.cluster.conftest import SLURM_PROFILE, TEST_CLUSTER_ARGS
from tests.workflow.helpers import REPO, prepare_workdir, run_snakemake, subprocess_env

# The tiny config, smaller still: both GrainLearning iterations (the checkpoint) and a training
# set large enough to be split into two bundles.
OVERRIDES = {
    "grainlearning": {"samples_per_iteration": 4},
    "surrogate": {"training_samples": 10},
}
# The runs' tables are what a cluster must reproduce: the workflow up to them (GrainLearning's
# iterations through the checkpoint and its validation, the training design) and not beyond, so
# that the test does not pay the training, the reference reruns and the reports a second time
# through sbatch (the tiny workflow runs whole, locally, in tests/workflow).
TARGETS = (
    "results/limestone/gl_default/tables/validation.csv",
    "results/limestone/surrogate/tables/train.csv",
)
# Measured on the machine running the job, so it differs between any two runs.
VOLATILE_COLUMNS = ["wall_time"]


def _tables(workdir: Path) -> dict[str, pd.DataFrame]:
    """Every AoR table of a run, read as text so that the comparison is exact."""
    return {
        str(path.relative_to(workdir)): pd.read_csv(path, dtype=str, keep_default_na=False).drop(
            columns=VOLATILE_COLUMNS
        )
        for path in sorted((workdir / "results").glob("**/tables/*.csv"))
    }


def _assert_ok(proc: subprocess.CompletedProcess, what: str) -> None:
    assert proc.returncode == 0, f"{what} failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-8000:]}"


def test_workflow_on_slurm_reproduces_the_local_tables(slurm_cluster: str, tmp_path: Path):
    local = prepare_workdir(tmp_path / "local", OVERRIDES)
    cluster = prepare_workdir(tmp_path / "slurm", OVERRIDES)

    start = time.monotonic()
    proc = run_snakemake(local, "--workflow-profile", str(REPO / "profiles/default"), *TARGETS)
    local_seconds = time.monotonic() - start
    _assert_ok(proc, "local run")

    start = time.monotonic()
    proc = run_snakemake(
        cluster, "--workflow-profile", str(SLURM_PROFILE), *TEST_CLUSTER_ARGS, *TARGETS
    )
    slurm_seconds = time.monotonic() - start
    _assert_ok(proc, "SLURM run")
    print(f"tiny workflow wall time: local {local_seconds:.0f} s, SLURM {slurm_seconds:.0f} s")

    log = proc.stdout + proc.stderr
    assert "has been submitted with SLURM jobid" in log
    # Heap runs went out bundled per sample file, never one SLURM job per run. (A bundle may
    # hold more than group-components runs: Snakemake re-merges groups on DAG updates.)
    n_runs = len(list((cluster / "results").glob("**/runs/*/run_*.json")))
    submissions = re.findall(r"submitted with SLURM jobid \d+ \(log: (\S+)\)", log)
    bundles = [path for path in submissions if "/group_heaps_limestone_" in path]
    assert not [path for path in submissions if "/rule_heap_run/" in path]
    # at least one bundle per sample file (iterations 0 and 1, validation, training design)
    assert 4 <= len(bundles) < n_runs, (len(bundles), n_runs)
    queue = subprocess.run(
        ["squeue", "-h", "-t", "PD,R,CG", "-o", "%i"], capture_output=True, text=True
    )
    assert queue.stdout.strip() == "", f"jobs left in the queue: {queue.stdout}"

    local_tables, cluster_tables = _tables(local), _tables(cluster)
    expected = {
        "results/limestone/gl_default/tables/iter_0.csv",
        "results/limestone/gl_default/tables/iter_1.csv",
        *TARGETS,
    }
    assert set(local_tables) == expected
    assert set(cluster_tables) == set(local_tables)
    for name, table in local_tables.items():
        pd.testing.assert_frame_equal(cluster_tables[name], table, obj=name)
    assert len(local_tables["results/limestone/surrogate/tables/train.csv"]) == 10


SLOW_SNAKEFILE = """
rule all:
    input:
        "done.txt",


rule slow:
    output:
        "done.txt",
    log:
        "slow.log",
    resources:
        runtime=lambda wildcards, attempt: 1 + 2 * (attempt - 1),
    shell:
        "echo {resources.runtime} >> attempts.txt; sleep 100; echo done > {output} 2> {log}"
"""


def test_job_killed_at_its_time_limit_is_retried_with_more_time(slurm_cluster: str, tmp_path: Path):
    # 100 s of work against a 1 min limit: SLURM kills attempt 1 (it checks limits every
    # 30 s, so by 90 s at the latest); the profile's retries resubmit it with 3 min.
    (tmp_path / "Snakefile").write_text(SLOW_SNAKEFILE)
    cmd = [
        sys.executable,
        "-m",
        "snakemake",
        "--workflow-profile",
        str(SLURM_PROFILE),
        *TEST_CLUSTER_ARGS,
        "--cores",
        "1",
    ]
    proc = subprocess.run(
        ["timeout", "-k", "10", "600", *cmd],
        cwd=tmp_path,
        env=subprocess_env(),
        capture_output=True,
        text=True,
    )
    _assert_ok(proc, "SLURM run of the slow rule")
    assert (tmp_path / "done.txt").read_text() == "done\n"
    assert (tmp_path / "attempts.txt").read_text().split() == ["1", "3"]

    # squeue still lists both jobs (MinJobAge=600): the first ended by the time limit.
    queue = subprocess.run(
        ["squeue", "-h", "-t", "all", "-o", "%T %l %k"], capture_output=True, text=True
    )
    lines = queue.stdout.splitlines()
    slow_jobs = sorted(line.split()[:2] for line in lines if "rule_slow" in line)
    assert slow_jobs == [["COMPLETED", "3:00"], ["TIMEOUT", "1:00"]], queue.stdout
