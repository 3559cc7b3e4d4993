"""The adhesion limit F_max = Bo g m_a of the heap test's contact model, for both definitions of
m_a (`heap.adhesion_mass`), built by the function the heap test itself uses."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from demcal.bulk.contact import GRAVITY, contact_model
from demcal.heap import HeapConfig
from demcal.materials import load_material

CONFIG = Path(__file__).resolve().parents[2] / "config" / "materials"
PARAMS = {"restitution": 0.6, "sliding_friction": 0.4, "rolling_friction": 0.2, "bond_number": 0.7}


@pytest.mark.parametrize("name", ["limestone", "quartz_sand"])
def test_mercurydpm_adhesion_is_exactly_eight_times_the_d50_particle_one(name):
    material = load_material(CONFIG / f"{name}.yaml")
    mercury = contact_model(material, PARAMS, HeapConfig(adhesion_mass="mercurydpm"))
    particle = contact_model(material, PARAMS, HeapConfig(adhesion_mass="d50_particle"))
    assert mercury.adhesion_force == 8.0 * particle.adhesion_force
    d50, rho, bo = material.psd.d50, material.density, PARAMS["bond_number"]
    # MercuryDPM's CalibrationHeap: getMassFromRadius(d50), the diameter taken as a radius
    assert mercury.adhesion_force == pytest.approx(bo * GRAVITY * rho * 4 / 3 * np.pi * d50**3)
    assert particle.adhesion_force == pytest.approx(bo * GRAVITY * rho * np.pi * d50**3 / 6)
    # nothing else of the contact law depends on the definition
    assert mercury.stiffness == particle.stiffness and mercury.damping == particle.damping
    assert HeapConfig().adhesion_mass == "mercurydpm"  # the default


def test_adhesion_scales_with_the_bond_number_and_vanishes_at_zero():
    material = load_material(CONFIG / "limestone.yaml")
    config = HeapConfig()
    zero = contact_model(material, {**PARAMS, "bond_number": 0.0}, config)
    half = contact_model(material, {**PARAMS, "bond_number": 0.35}, config)
    full = contact_model(material, PARAMS, config)
    assert zero.adhesion_force == 0.0 and zero.adhesion_range == 0.0
    assert full.adhesion_force == pytest.approx(2.0 * half.adhesion_force)
