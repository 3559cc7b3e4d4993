"""The contact law a bulk test runs with: which law is chosen, the hertz law's
constants from the four parameters and the material, and what the run cache keys on. Every
number is checked against an independent computation (an ODE, a numeric maximum)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from demcal import fingerprint
from demcal.bulk import cache
from demcal.bulk.contact import (
    collision_time,
    contact_law,
    contact_model,
    contact_record,
    youngs_modulus,
)
from demcal.dem.model import H_BETA, H_DAMP, H_YEFF, ContactModel, HertzModel
from demcal.drum.config import DrumConfig
from demcal.errors import ConfigError
from demcal.heap.config import HeapConfig
from demcal.materials import load_material

LIMESTONE = Path(__file__).resolve().parents[2] / "config" / "materials" / "limestone.yaml"
PARAMS = {"restitution": 0.5, "sliding_friction": 0.5, "rolling_friction": 0.1, "bond_number": 0.1}
HERTZ = HeapConfig(size_factor=3, contact_law="hertz")


def _material(tmp_path, **keys):
    data = {**yaml.safe_load(LIMESTONE.read_text()), **keys}
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_material(path)


def _hertz_contact_time(model: HertzModel, m_eff: float, r_eff: float, v: float) -> float:
    """Undamped Hertz impact integrated numerically: time from touch to separation."""
    y = model.effective_youngs_modulus

    def rhs(_, s):
        delta, rate = s
        return [rate, -4.0 / 3.0 * y * math.sqrt(r_eff) * max(delta, 0.0) ** 1.5 / m_eff]

    def separated(_, s):
        return s[0]

    separated.terminal, separated.direction = True, -1
    guess = 10 * model.contact_time(m_eff, r_eff, v)
    sol = solve_ivp(rhs, (0, guess), [1e-300, v], events=separated, rtol=1e-10, atol=1e-20)
    return float(sol.t_events[0][0])


def test_the_law_is_the_configs_unless_the_material_names_one(tmp_path):
    linear = load_material(LIMESTONE)
    assert contact_law(linear, HeapConfig()) == "linear"
    assert isinstance(contact_model(linear, PARAMS, HeapConfig()), ContactModel)
    assert contact_law(linear, DrumConfig(contact_law="hertz")) == "hertz"
    assert isinstance(contact_model(linear, PARAMS, HERTZ), HertzModel)
    hertz = _material(tmp_path, contact_law="hertz")
    assert contact_law(hertz, HeapConfig()) == "hertz"


def test_the_matched_youngs_modulus_gives_the_materials_collision_time(tmp_path):
    material = load_material(LIMESTONE)
    model = contact_model(material, PARAMS, HERTZ)
    mass = material.density * math.pi * material.psd.d_min**3 / 6
    t_ode = _hertz_contact_time(model, mass / 2, material.psd.d_min / 4, 0.5)
    assert t_ode == pytest.approx(material.collision_time, rel=1e-4)
    # so the time step is the linear law's; a stiffer material's is shorter by Y*^(-2/5)
    assert collision_time(material, HERTZ) == pytest.approx(material.collision_time, rel=1e-12)
    stiff = _material(tmp_path, youngs_modulus=32 * youngs_modulus(material))
    assert collision_time(stiff, HERTZ) == pytest.approx(material.collision_time / 4, rel=1e-9)


def test_the_bond_number_is_the_pull_off_force_of_a_d50_pair():
    """Bo g m_a (m_a = rho 4/3 pi d50^3, mercurydpm) is the largest tensile force a pair of d50
    particles resists quasi-statically: the maximum over the overlap of the sjkr pull c A
    (exact lens area) minus the Hertz repulsion, found numerically."""
    material = load_material(LIMESTONE)
    model = contact_model(material, PARAMS, HERTZ)
    r = material.psd.d50 / 2
    r_eff, y = r / 2, model.effective_youngs_modulus

    def tension(delta):
        d = 2 * r - delta
        area = -math.pi / 4 * (d - 2 * r) * d * d * (d + 2 * r) / d**2
        return model.cohesion_energy_density * area - 4 / 3 * y * math.sqrt(r_eff) * delta**1.5

    best = minimize_scalar(
        lambda x: -tension(x), bounds=(0, 0.2 * r), method="bounded", options={"xatol": 1e-16}
    )
    weight = PARAMS["bond_number"] * 9.81 * material.density * 4 / 3 * math.pi * material.psd.d50**3
    assert tension(best.x) == pytest.approx(weight, rel=0.01)
    # Bo = 0: no cohesion
    assert (
        contact_model(material, {**PARAMS, "bond_number": 0.0}, HERTZ).cohesion_energy_density == 0
    )


def test_hertz_constants_follow_liggghts_definitions():
    m = HertzModel(youngs_modulus=2e6, poisson_ratio=0.3, restitution=0.4)
    assert m.effective_youngs_modulus == pytest.approx(2e6 / (2 * (1 - 0.09)))
    assert m.effective_shear_modulus == pytest.approx(2e6 / (4 * 1.7 * 1.3))
    assert m.beta == pytest.approx(math.log(0.4) / math.hypot(math.log(0.4), math.pi))
    assert HertzModel(1.0, 0.3, 0.0).beta == -1.0 and HertzModel(1.0, 0.3, 1.0).beta == 0.0
    packed = m.packed()
    assert packed[H_YEFF] == m.effective_youngs_modulus and packed[H_BETA] == m.beta
    assert packed[H_DAMP] == pytest.approx(-2 * math.sqrt(5 / 6) * m.beta)
    with pytest.raises(ConfigError, match="poisson_ratio"):
        HertzModel(youngs_modulus=1e6, poisson_ratio=0.5, restitution=0.5)


def test_run_keys_separate_the_laws_and_keep_the_linear_keys(tmp_path, monkeypatch):
    monkeypatch.setattr(fingerprint, "numerics", lambda: {"target": "x"})
    material = load_material(LIMESTONE)

    def key(m, config):
        return cache.run_key(m, PARAMS, 1, config, protocol="heap", engine="e" * 16)

    linear = key(material, HeapConfig(size_factor=3))
    assert key(material, HeapConfig(size_factor=3, contact_law="linear")) == linear
    assert "contact_law" not in HeapConfig().physics_dict()
    hertz = key(material, HERTZ)
    assert hertz != linear
    # the material's own law and elastic constants enter its physics, so its key
    by_file = key(_material(tmp_path, contact_law="hertz"), HeapConfig(size_factor=3))
    assert by_file not in (linear, hertz)
    softer = key(_material(tmp_path, youngs_modulus=5e4), HERTZ)
    assert softer != hertz


@pytest.mark.parametrize(
    ("keys", "bad"),
    [
        ({"contact_law": "jkr"}, "contact_law"),
        ({"poisson_ratio": 0.5}, "poisson_ratio"),
        ({"youngs_modulus": -1.0}, "youngs_modulus"),
        ({"impact_velocity": 0}, "impact_velocity"),
    ],
)
def test_bad_contact_keys_of_a_material_name_file_and_key(tmp_path, keys, bad):
    with pytest.raises(ConfigError) as err:
        _material(tmp_path, **keys)
    message = str(err.value)
    assert "m.yaml" in message and bad in message and "\n" not in message


def test_the_contact_record_names_what_the_constants_came_from(tmp_path):
    material = load_material(LIMESTONE)
    linear = contact_record(material, HeapConfig())
    assert linear["law"] == "linear" and "youngs_modulus" not in linear
    assert linear["d_min"] == material.psd.d_min and linear["adhesion_mass"] == "mercurydpm"
    hertz = contact_record(_material(tmp_path, youngs_modulus=2e5), HERTZ)
    assert hertz["law"] == "hertz" and hertz["youngs_modulus"] == 2e5
    assert hertz["poisson_ratio"] == 0.25 and hertz["impact_velocity"] == 0.5
    assert np.isfinite(list(hertz.values())[2:]).all()
