"""The two test tiers, the xdist worker groups, and the fixtures shared by the workflow,
reliability and cluster tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.workflow.helpers import REPO as ROOT
from tests.workflow.helpers import prepare_workdir, run_snakemake

#: The full tier (`pytest -m full`; docs/testing.md): every test under these paths (a folder ends
#: in "/") gets the `full` mark, besides the tests in other files marked `pytest.mark.full`
#: themselves. The default `pytest` runs the rest, the fast tier (addopts: -m "not full").
FULL_PATHS = (
    "tests/workflow/",  # real runs of the tiny workflow (and its dry runs)
    "tests/cluster/",  # a one-node SLURM
    "tests/reliability/test_faults.py",  # the fault matrix: killed and rerun workflows
    "tests/dem/test_golden.py",  # golden runs in a fresh process per code-generation target
    "tests/export/test_liggghts.py",  # LIGGGHTS runs of the exported fragments
)


def _relative(item) -> str:
    return Path(item.path).relative_to(ROOT).as_posix()


def _names_the_full_tier(arg: str, invoked_in: Path) -> bool:
    """True for a command-line argument naming one test (`file::test`) or a file or folder of
    the full tier."""
    if "::" in arg:
        return True
    path = (invoked_in / arg).resolve()
    if not path.is_relative_to(ROOT):
        return False
    relative = path.relative_to(ROOT).as_posix() + ("/" if path.is_dir() else "")
    return relative.startswith(FULL_PATHS)


def pytest_configure(config) -> None:
    """A file or folder of the full tier (or one test id) named on the command line is run
    without `-m full` (`pytest tests/cluster -s`): the default tier filter of addopts is
    dropped then, unless the command line gives its own -m."""
    args = config.invocation_params.args
    if any(arg.startswith("-m") for arg in args):
        return
    invoked_in = Path(config.invocation_params.dir)
    if any(_names_the_full_tier(a, invoked_in) for a in args if not a.startswith("-")):
        config.option.markexpr = ""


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
    # full tier
    "tests/cluster/test_slurm.py",
    "tiny_reference",
    "tests/workflow/test_workflow_drum_full.py",
    "tests/workflow/test_workflow_drum.py",
    # fast tier (~80 s and ~75 s of its ~430 s of test time on a loaded machine)
    "tests/surrogate/test_surrogate_models.py",
    "tests/drum/test_drum_protocol.py",
)


def _group(item) -> str:
    used = [SHARED_RUNS[f] for f in getattr(item, "fixturenames", ()) if f in SHARED_RUNS]
    return used[0] if used else item.nodeid.split("::")[0]


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(items) -> None:
    """The tier marks, before `-m` deselects by them (tryfirst). Worker groups for
    pytest-xdist (--dist loadgroup, see pyproject.toml): a test using a shared session run goes
    with the others that use it; every other test stays with its file, so that module fixtures
    (a heap, a trained model) are built once. The longest groups come first (the order is
    otherwise the collection's)."""
    for item in items:
        if _relative(item).startswith(FULL_PATHS):
            item.add_marker(pytest.mark.full)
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
