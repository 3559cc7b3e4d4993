"""Report test fixtures: the toy worlds, their reference-scale posteriors, and a stand-in for
`posterior_draws` until it lands."""

from __future__ import annotations

import numpy as np
import pytest

from demcal.calibrate import state as gl_state
from demcal.calibrate.mixture import draw_inside
from demcal.parameters import PARAMETERS, ParameterRanges
from tests.report.world import build_world, posterior_files


def _posterior_draws(state: dict, n: int, seed: int) -> np.ndarray:
    """The announced signature: n draws (physical units) of the last posterior's mixture,
    inside the bounds."""
    ranges = ParameterRanges.from_mapping({p: state["ranges"][p] for p in PARAMETERS})
    free = ranges.upper_array > ranges.lower_array
    return ranges.from_unit(draw_inside(gl_state.state_mixture(state), n, seed, free))


@pytest.fixture(scope="session", autouse=True)
def posterior_draws():
    with pytest.MonkeyPatch.context() as mp:
        if not hasattr(gl_state, "posterior_draws"):
            mp.setattr(gl_state, "posterior_draws", _posterior_draws, raising=False)
        yield gl_state.posterior_draws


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
