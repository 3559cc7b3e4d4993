"""From the four calibrated parameters to the engine's contact law, the same for every test."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from demcal.materials import Material

GRAVITY = 9.81
#: The contact laws of the engine (docs/contact_laws.md): MercuryDPM's linear spring-dashpot and
#: LIGGGHTS' Hertz-Mindlin (`hertz tangential history rolling_friction epsd2 cohesion sjkr`).
CONTACT_LAWS = ("linear", "hertz")
#: Definitions of m_a in the adhesion limit F_max = Bo g m_a (`adhesion_reference_mass`):
#: MercuryDPM's CalibrationHeap passes the d50 diameter as a radius, rho (4/3) pi d50^3; the
#: textbook one is rho pi d50^3 / 6. Every test's config schema allows these (`adhesion_mass`).
ADHESION_MASSES = ("mercurydpm", "d50_particle")


def adhesion_reference_mass(adhesion_mass: str, density: float, d50: float) -> float:
    """m_a of F_max = Bo g m_a (kg): rho 4/3 pi d50^3 for "mercurydpm" (MercuryDPM passes the
    d50 diameter as a radius), rho pi d50^3 / 6 for "d50_particle"."""
    radius = d50 if adhesion_mass == "mercurydpm" else 0.5 * d50
    return density * 4.0 / 3.0 * np.pi * radius**3


@dataclass(frozen=True)
class ContactSettings:
    """The settings of a test config the contact law reads (`contact_law`, `adhesion_mass`):
    what a stage that sees only a test's results, not its config, passes as `config` to
    `contact_record` (the report's calibrated.yaml)."""

    contact_law: str
    adhesion_mass: str

    def adhesion_reference_mass(self, density: float, d50: float) -> float:
        return adhesion_reference_mass(self.adhesion_mass, density, d50)


def contact_law(material: Material, config) -> str:
    """The law a test runs with: the material file's `contact_law` where it gives one, else the
    test config's."""
    return material.contact_law or config.contact_law


def collision_time(material: Material, config) -> float:
    """The collision time the test's time step is a fraction of: the material's t_c (linear),
    or the Hertz contact time of two d_min particles at the material's impact velocity."""
    if contact_law(material, config) == "linear":
        return material.collision_time
    return hertz_collision_time(
        material.density,
        material.psd.d_min,
        youngs_modulus(material),
        material.poisson_ratio,
        material.impact_velocity,
    )


def youngs_modulus(material: Material) -> float:
    """Young's modulus of the hertz law (Pa): the material file's `youngs_modulus`, else the one
    matched to its collision time (`hertz_youngs_modulus`)."""
    if "youngs_modulus" in material.elastic:
        return material.elastic["youngs_modulus"]
    return hertz_youngs_modulus(
        material.density,
        material.psd.d_min,
        material.collision_time,
        material.impact_velocity,
        material.poisson_ratio,
    )


def contact_model(material: Material, parameters: dict, config):
    """The bulk tests' contact law: for `linear` a `ContactModel` (k and gamma from the
    collision time and e for two particles of the smallest PSD diameter, m_ref = rho pi
    d_min^3 / 6; adhesion limit F_max = Bo g m_a with m_a from the test config's
    `adhesion_reference_mass`: rho 4/3 pi d50^3 for "mercurydpm", 8x rho pi d50^3 / 6 of
    "d50_particle"); for `hertz` a `HertzModel` (`hertz_model`, the same Bo g m_a as the
    pull-off force of a d50 pair)."""
    from demcal.dem import ContactModel

    psd = material.psd
    adhesion_force = (
        parameters["bond_number"]
        * GRAVITY
        * config.adhesion_reference_mass(material.density, psd.d50)
    )
    if contact_law(material, config) == "hertz":
        return hertz_model(
            parameters,
            youngs_modulus=youngs_modulus(material),
            poisson_ratio=material.poisson_ratio,
            adhesion_force=adhesion_force,
            d50=psd.d50,
        )
    return ContactModel.from_collision(
        collision_time=material.collision_time,
        restitution=parameters["restitution"],
        reference_mass=material.particle_mass(psd.d_min),
        sliding_friction=parameters["sliding_friction"],
        rolling_friction=parameters["rolling_friction"],
        adhesion_force=adhesion_force,
    )


#: The overlap threshold every run was keyed with while it was part of the key. It only stops
#: a run, so `bulk.cache.fits_overlap_limit` decides whether a stored run answers under another
#: threshold; the key holds this constant so that the runs stored before keep their keys.
KEYED_OVERLAP_LIMIT = 0.5


def keyed_settings(settings: dict) -> dict:
    """A test's settings as the run cache keys them: the default law `linear` left out, so a
    linear run's key is the same whether or not its settings name the law; the overlap
    threshold as KEYED_OVERLAP_LIMIT, whatever its value."""
    keyed = {k: v for k, v in settings.items() if not (k == "contact_law" and v == "linear")}
    if "max_overlap_fraction" in keyed:
        keyed["max_overlap_fraction"] = KEYED_OVERLAP_LIMIT
    return keyed


def hertz_youngs_modulus(
    density: float, d_min: float, collision_time: float, impact_velocity: float, poisson: float
) -> float:
    """The Young's modulus matched to the material's collision time: two d_min particles hitting
    at `impact_velocity` stay in contact for `collision_time` (undamped Hertz), so the `hertz`
    law's time step and cost equal the `linear` law's."""
    from demcal.dem.model import HertzModel

    mass = density * np.pi * d_min**3 / 6.0
    return HertzModel.youngs_modulus_for(
        collision_time, 0.5 * mass, 0.25 * d_min, impact_velocity, poisson
    )


def hertz_model(
    parameters: dict,
    *,
    youngs_modulus: float,
    poisson_ratio: float,
    adhesion_force: float,
    d50: float,
):
    """The `HertzModel` of the four parameters: e, mu_s, mu_r as LIGGGHTS' coefficients, and the
    sjkr cohesion energy density whose quasi-static pull-off force for a pair of d50 particles
    (R* = d50 / 4) is the adhesion force Bo g m_a, the force the `linear` law's F_max is."""
    from demcal.dem.model import HertzModel

    law = HertzModel(
        youngs_modulus=youngs_modulus,
        poisson_ratio=poisson_ratio,
        restitution=parameters["restitution"],
        sliding_friction=parameters["sliding_friction"],
        rolling_friction=parameters["rolling_friction"],
    )
    cohesion = law.cohesion_for_pull_off(adhesion_force, 0.25 * d50) if adhesion_force else 0.0
    return HertzModel(
        youngs_modulus=youngs_modulus,
        poisson_ratio=poisson_ratio,
        restitution=law.restitution,
        sliding_friction=law.sliding_friction,
        rolling_friction=law.rolling_friction,
        cohesion_energy_density=cohesion,
    )


def hertz_collision_time(
    density: float, d_min: float, youngs_modulus: float, poisson: float, impact_velocity: float
) -> float:
    """The shortest Hertz contact time of the material's tests: two d_min particles at the
    largest expected impact velocity (the time step is dt_fraction of it)."""
    from demcal.dem.model import HertzModel

    mass = density * np.pi * d_min**3 / 6.0
    unit = HertzModel(youngs_modulus, poisson, 1.0)
    return unit.contact_time(0.5 * mass, 0.25 * d_min, impact_velocity)


def contact_record(material: Material, config) -> dict:
    """What the contact constants of `material`'s runs under `config` were computed from (the
    `contact` block of calibrated.yaml, which `demcal export` reads): the law, the adhesion
    mass definition, density, d_min, d50 and collision time, and for `hertz` the Young's
    modulus (the file's or the matched one), Poisson ratio and impact velocity."""
    law = contact_law(material, config)
    record = {
        "law": law,
        "adhesion_mass": config.adhesion_mass,
        "density": float(material.density),
        "d_min": float(material.psd.d_min),
        "d50": float(material.psd.d50),
        "collision_time": float(material.collision_time),
    }
    if law == "hertz":
        record |= {
            "youngs_modulus": float(youngs_modulus(material)),
            "poisson_ratio": float(material.poisson_ratio),
            "impact_velocity": float(material.impact_velocity),
        }
    return record
