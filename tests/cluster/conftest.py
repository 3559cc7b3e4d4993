"""A real one-node SLURM for the cluster tests, started and stopped by scripts/slurm/."""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
START = REPO / "scripts" / "slurm" / "start_local_slurm.sh"
STOP = REPO / "scripts" / "slurm" / "stop_local_slurm.sh"
SLURM_PROFILE = REPO / "profiles" / "slurm"
# Test-only overrides of the SLURM profile for a cluster without accounting (sacct fails, so
# the plugin must poll squeue; MinJobAge=600 in the test cluster keeps finished jobs visible)
# and without the plugin's 40 s wait before the first status check.
TEST_CLUSTER_ARGS = (
    "--slurm-status-command",
    "squeue",
    "--slurm-no-account",
    "--slurm-init-seconds-before-status-checks",
    "1",
)


def _missing_prerequisite() -> str | None:
    if os.geteuid() != 0:
        return f"the one-node SLURM needs root (uid is {os.geteuid()})"
    missing = [c for c in ("munged", "slurmctld", "slurmd", "sbatch") if not shutil.which(c)]
    if missing:
        return (
            f"{', '.join(missing)} not installed: apt-get install -y --no-install-recommends"
            " munge slurmctld slurmd slurm-client (.ci/run does this)"
        )
    if importlib.util.find_spec("snakemake_executor_plugin_slurm") is None:
        return "snakemake-executor-plugin-slurm not installed: pip install -e '.[dev]'"
    return None


def _skip(reason: str) -> None:
    """Skip with the reason printed; in CI (CI=true, where .ci/run installs SLURM) fail instead,
    so a broken install can never pass as a skipped test."""
    print(f"SKIP cluster tests: {reason}")
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"cluster tests must run in CI: {reason}")
    pytest.skip(reason)


@pytest.fixture(scope="session")
def slurm_cluster() -> Iterator[str]:
    """Start munge + slurmctld + slurmd on 127.0.0.1; yield the partition; stop them by PID."""
    reason = _missing_prerequisite()
    if reason:
        _skip(reason)
    started = subprocess.run([str(START)], capture_output=True, text=True, timeout=120)
    if started.returncode != 0:
        reason = f"start_local_slurm.sh exited {started.returncode}: {started.stderr.strip()}"
        if started.returncode == 4:
            # A partial start (munged up, slurmctld refused): stop what this call started.
            subprocess.run([str(STOP)], capture_output=True, text=True, timeout=120)
        _skip(reason)
    try:
        yield "debug"
    finally:
        stopped = subprocess.run([str(STOP)], capture_output=True, text=True, timeout=120)
        assert stopped.returncode == 0, f"stop_local_slurm.sh failed:\n{stopped.stderr}"
