"""Report test fixtures: the toy worlds and their reference-scale posteriors."""

from __future__ import annotations

import pytest

from tests.report.world import build_world, posterior_files


@pytest.fixture(scope="session")
def world(tmp_path_factory):
    return build_world(tmp_path_factory.mktemp("world"))


@pytest.fixture(scope="session")
def drum_world(tmp_path_factory):
    from tests.report.drum_world import build_drum_world

    return build_drum_world(tmp_path_factory.mktemp("drum_world"))


@pytest.fixture(scope="session")
def posterior_run(world, tmp_path_factory):
    """The toy world's reference-scale posterior (posterior.json, draws.csv)."""
    return posterior_files(world, tmp_path_factory.mktemp("posterior"))
