"""The engine's hertz law against LIGGGHTS 3.8 itself: the two-particle and
particle-wall collisions of tests/data/liggghts_hertz_pairs.json (made by
tests/data/make_liggghts_pairs.py in LIGGGHTS: two equal 2 mm spheres, rho 2500, Y 1 GPa,
nu 0.25, head-on at 0.01-10 m/s, e 0.3-0.9, dt = t_c / 2000) rerun in demcal with the same
grains and speeds: restitution and contact time within 1 % of LIGGGHTS' numbers."""

import json
from pathlib import Path

import numpy as np
import pytest

from demcal.dem import Plane, Simulation, Walls
from demcal.dem.model import HertzModel
from tests.dem.test_hertz import _overlap_crossings

DATA = json.loads((Path(__file__).parents[1] / "data" / "liggghts_hertz_pairs.json").read_text())
SETUP = DATA["setup"]
R, RHO, MASS = SETUP["radius"], SETUP["density"], SETUP["mass"]
STEPS_PER_TC = 100


def _collide(case: dict) -> tuple[float, float]:
    """demcal's (restitution, contact time) of one LIGGGHTS case."""
    model = HertzModel(SETUP["youngs_modulus"], SETUP["poisson_ratio"], case["restitution_input"])
    speed, pair = case["speed"], case["kind"] == "pair"
    m_eff, r_eff = (MASS / 2, R / 2) if pair else (MASS, R)
    dt = model.contact_time(m_eff, r_eff, speed) / STEPS_PER_TC
    gap = 2.37 * speed * dt  # contact starts within a step
    if pair:
        x, v = [[0, 0, 0], [2 * R + gap, 0, 0]], [[speed / 2, 0, 0], [-speed / 2, 0, 0]]
        walls, radii = Walls(), [R, R]
    else:
        x, v = [[0, 0, R + gap]], [[0, 0, -speed]]
        walls, radii = Walls(planes=(Plane(point=(0, 0, 0), normal=(0, 0, 1)),)), [R]
    sim = Simulation(x, radii, RHO, model, walls, dt, gravity=(0, 0, 0), velocities=v)
    times, overlaps = [0.0], [-gap]
    for _ in range(3 * STEPS_PER_TC):
        assert sim.run(1).ok
        times.append(sim.time)
        p = sim.positions
        overlaps.append(2 * R - (p[1, 0] - p[0, 0]) if pair else R - p[0, 2])
    start, end = _overlap_crossings(np.array(times), np.array(overlaps))
    u = sim.velocities
    restitution = (u[1, 0] - u[0, 0]) / speed if pair else u[0, 2] / speed
    return restitution, end - start


@pytest.mark.parametrize(
    "case", DATA["cases"], ids=lambda c: f"{c['kind']}-e{c['restitution_input']}-v{c['speed']}"
)
def test_collision_matches_liggghts(case):
    restitution, contact_time = _collide(case)
    assert restitution == pytest.approx(case["restitution"], rel=0.01)
    assert contact_time == pytest.approx(case["contact_time"], rel=0.01)
