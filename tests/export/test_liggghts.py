"""The exported LIGGGHTS fragment, run: a head-on collision of two d_min particles.

hertz: LIGGGHTS' rebound against the damped Hertz ODE with LIGGGHTS' definitions
(tests/export/hertz_ode.py, scipy), for e alone (Bo = 0) and with the sjkr cohesion (Bo > 0).
linear: hooke/stiffness with absolute damping, against the collision time and restitution the
linear law is defined by. Skipped where `liggghts` is not on PATH (CI installs it).
"""

from __future__ import annotations

import math
import shutil

import pytest

from demcal.export import constants, export_texts, read_member, wall_fix
from demcal.export.collision import WALL_GEOMETRY, WALL_ID, WALL_TYPE, run_collision
from tests.export.helpers import CONTACT, MEMBERS, write_calibrated
from tests.export.hertz_ode import hertz_collision

LIGGGHTS = shutil.which("liggghts")
pytestmark = pytest.mark.skipif(
    LIGGGHTS is None, reason="liggghts not on PATH (Debian: apt-get install liggghts)"
)
SPEED = 0.01  # m/s: small overlaps with the soft example modulus (57 kPa)
#: the cohesive member sticks below ~0.02 m/s (sjkr's pull ~ delta beats Hertz ~ delta^1.5)
COHESIVE_SPEED = 0.1
STEPS_PER_CONTACT = 1000


def _fragment(tmp_path, law: str, member: str):
    m = read_member(write_calibrated(tmp_path / "calibrated.yaml", law), member)
    return m, export_texts(m, ("liggghts",))[f"limestone_{member}_liggghts.in"]


@pytest.mark.parametrize("member", ["F2", "F1"])  # F2: Bo = 0; F1: Bo = 0.2069 (sjkr)
def test_hertz_fragment_rebounds_with_the_model_restitution(tmp_path, member) -> None:
    m, fragment = _fragment(tmp_path, "hertz", member)
    c = constants(m)
    p = MEMBERS[member]
    d, speed = CONTACT["d_min"], SPEED if p["bond_number"] == 0 else COHESIVE_SPEED
    e_model, t_model = hertz_collision(
        p["restitution"], CONTACT["youngs_modulus"], CONTACT["poisson_ratio"],
        CONTACT["density"], 0.5 * d, speed, cohesion=c.hertz.cohesion_energy_density,
    )  # fmt: skip
    run = run_collision(
        fragment, tmp_path, diameter=d, density=CONTACT["density"], speed=speed,
        dt=t_model / STEPS_PER_CONTACT, contact_time=t_model, executable=LIGGGHTS,
    )  # fmt: skip
    print(
        f"{member}: e input {p['restitution']}, model (ODE) {e_model:.6f}, LIGGGHTS "
        f"{run.restitution:.6f}; t_c ODE {t_model:.6e} s, LIGGGHTS {run.contact_time:.6e} s"
    )
    assert run.restitution == pytest.approx(e_model, rel=0.01)
    assert run.contact_time == pytest.approx(t_model, rel=0.01)
    if p["bond_number"] == 0:  # without cohesion the model's e is the input e (to 1e-9)
        assert e_model == pytest.approx(p["restitution"], rel=1e-6)
    else:  # the sjkr pull lowers the rebound
        assert e_model < p["restitution"] - 0.01


def test_linear_fragment_normal_force_is_exact(tmp_path) -> None:
    m, fragment = _fragment(tmp_path, "linear", "F2")
    t_c = CONTACT["collision_time"]
    run = run_collision(
        fragment, tmp_path, diameter=CONTACT["d_min"], density=CONTACT["density"], speed=SPEED,
        dt=t_c / STEPS_PER_CONTACT, contact_time=t_c, executable=LIGGGHTS,
    )  # fmt: skip
    print(f"linear F2: LIGGGHTS e {run.restitution:.6f}, t_c {run.contact_time:.6e} s")
    assert run.restitution == pytest.approx(MEMBERS["F2"]["restitution"], rel=0.01)
    assert run.contact_time == pytest.approx(t_c, rel=0.01)
    assert "Bo =" not in fragment  # no adhesion warning for Bo = 0


def test_hertz_fragment_wall_model_rebounds_with_the_input_restitution(tmp_path) -> None:
    """The pedestal (type 2) wall with the exported wall model: no cohesion on walls."""
    m, fragment = _fragment(tmp_path, "hertz", "F1")
    p, d = MEMBERS["F1"], CONTACT["d_min"]
    e_model, t_model = hertz_collision(
        p["restitution"], CONTACT["youngs_modulus"], CONTACT["poisson_ratio"],
        CONTACT["density"], 0.5 * d, SPEED, wall=True,
    )  # fmt: skip
    wall = wall_fix("hertz", WALL_ID, WALL_TYPE, WALL_GEOMETRY)
    run = run_collision(
        fragment, tmp_path, diameter=d, density=CONTACT["density"], speed=SPEED,
        dt=t_model / STEPS_PER_CONTACT, contact_time=t_model, wall=wall, executable=LIGGGHTS,
    )  # fmt: skip
    assert run.restitution == pytest.approx(e_model, rel=0.01)
    assert run.contact_time == pytest.approx(t_model, rel=0.01)


def _first_value(fragment: str, name: str) -> float:
    line = next(x for x in fragment.splitlines() if f"property/global {name} " in x)
    return float(line.split()[7])  # fix ID all property/global NAME peratomtypepair 3 v11 ...


def test_linear_fragment_wall_is_the_damped_oscillator_of_the_particle_mass(tmp_path) -> None:
    """A grain on the pedestal (m* = m): t_c = pi / w, e = exp(-gamma t_c / (2 m)) with
    w^2 = k / m - (gamma / 2m)^2, k and gamma read from the fragment."""
    m, fragment = _fragment(tmp_path, "linear", "F2")
    k, gamma = _first_value(fragment, "kn"), _first_value(fragment, "gamman_abs")
    mass = CONTACT["density"] * math.pi * CONTACT["d_min"] ** 3 / 6.0
    t_c = math.pi / math.sqrt(k / mass - (gamma / (2.0 * mass)) ** 2)
    wall = wall_fix("linear", WALL_ID, WALL_TYPE, WALL_GEOMETRY)
    run = run_collision(
        fragment, tmp_path, diameter=CONTACT["d_min"], density=CONTACT["density"], speed=SPEED,
        dt=t_c / STEPS_PER_CONTACT, contact_time=t_c, wall=wall, executable=LIGGGHTS,
    )  # fmt: skip
    assert run.contact_time == pytest.approx(t_c, rel=0.01)
    assert run.restitution == pytest.approx(math.exp(-gamma * t_c / (2.0 * mass)), rel=0.01)


def test_linear_fragment_commented_epsd3_alternative_runs(tmp_path) -> None:
    """The commented epsd3 lines, uncommented in place of the epsd2 pair style, are valid."""
    m, fragment = _fragment(tmp_path, "linear", "F2")  # mu_r = 0.1: rollingStiffness 40 >= 1
    lines = fragment.splitlines()
    epsd3 = next(x[2:] for x in lines if x.startswith("# pair_style"))
    lines = [epsd3 if x.startswith("pair_style") else x for x in lines]
    commented = ("# fix demcal_kr ", "# fix demcal_eta_r ")
    lines = [x[2:] if x.startswith(commented) else x for x in lines]
    assert sum("epsd3" in x for x in lines if not x.startswith("#")) == 1
    t_c = CONTACT["collision_time"]
    run = run_collision(
        "\n".join(lines), tmp_path, diameter=CONTACT["d_min"], density=CONTACT["density"],
        speed=SPEED, dt=t_c / STEPS_PER_CONTACT, contact_time=t_c, executable=LIGGGHTS,
    )  # fmt: skip
    assert run.contact_time == pytest.approx(t_c, rel=0.01)
