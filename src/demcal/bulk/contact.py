"""From the four calibrated parameters to the engine's contact law, the same for every test."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from demcal.materials import Material

GRAVITY = 9.81


def adhesion_reference_mass(adhesion_mass: str, density: float, d50: float) -> float:
    """m_a of F_max = Bo g m_a (kg): rho 4/3 pi d50^3 for "mercurydpm" (MercuryDPM passes the
    d50 diameter as a radius), rho pi d50^3 / 6 for "d50_particle"."""
    radius = d50 if adhesion_mass == "mercurydpm" else 0.5 * d50
    return density * 4.0 / 3.0 * np.pi * radius**3


def contact_model(material: Material, parameters: dict, config):
    """The bulk tests' `ContactModel`: k and gamma from the collision time and e for two
    particles of the smallest PSD diameter (m_ref = rho pi d_min^3 / 6); adhesion limit
    F_max = Bo g m_a with m_a from the test config's `adhesion_reference_mass` (its
    `adhesion_mass`: rho 4/3 pi d50^3 for "mercurydpm", 8x rho pi d50^3 / 6 of
    "d50_particle")."""
    from demcal.dem import ContactModel

    psd = material.psd
    return ContactModel.from_collision(
        collision_time=material.collision_time,
        restitution=parameters["restitution"],
        reference_mass=material.particle_mass(psd.d_min),
        sliding_friction=parameters["sliding_friction"],
        rolling_friction=parameters["rolling_friction"],
        adhesion_force=parameters["bond_number"]
        * GRAVITY
        * config.adhesion_reference_mass(material.density, psd.d50),
    )
