"""Fixtures shared by the workflow, reliability and cluster tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.workflow.helpers import prepare_workdir, run_snakemake

#: session fixtures built once per worker: the tests that use one are kept on one worker
SHARED_RUNS = {
    "tiny_reference": "tiny_reference",
    "world": "report_worlds",
    "drum_world": "report_worlds",
    "posterior_run": "report_worlds",
}


#: the longest groups, started first so that the other worker takes the rest meanwhile (the
#: SLURM file took 17 min on a loaded machine once its workflow run stopped at the tables;
#: before, running the whole tiny workflow twice, 24 of the suite's 43 min)
LONGEST_FIRST = (
    "tests/cluster/test_slurm.py",
    "tiny_reference",
    "tests/workflow/test_workflow_drum_full.py",
    "tests/workflow/test_workflow_drum.py",
)


def _group(item) -> str:
    used = [SHARED_RUNS[f] for f in getattr(item, "fixturenames", ()) if f in SHARED_RUNS]
    return used[0] if used else item.nodeid.split("::")[0]


def pytest_collection_modifyitems(items) -> None:
    """Worker groups for pytest-xdist (--dist loadgroup, see pyproject.toml): a test using a
    shared session run goes with the others that use it; every other test stays with its file,
    so that module fixtures (a heap, a trained model) are built once. The longest groups come
    first (the order is otherwise the collection's)."""
    for item in items:
        item.add_marker(pytest.mark.xdist_group(_group(item)))
    rank = {group: i for i, group in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(_group(item), len(rank)))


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
