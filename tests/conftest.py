"""Fixtures shared by the workflow, reliability and cluster tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.workflow.helpers import prepare_workdir, run_snakemake


@pytest.fixture(scope="session")
def tiny_reference(tmp_path_factory) -> Path:
    """One complete, uninterrupted run of the tiny workflow, shared by every test that compares
    against it. Tests must not modify it (copy it first)."""
    workdir = prepare_workdir(tmp_path_factory.mktemp("tiny_reference"))
    proc = run_snakemake(workdir)
    assert proc.returncode == 0, (
        f"tiny workflow failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-8000:]}"
    )
    return workdir
