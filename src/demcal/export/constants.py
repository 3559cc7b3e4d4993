"""The one set of numbers both export formats print, computed by demcal's own contact functions.

`linear`: `ContactModel.from_collision` (k, gamma from t_c and e for two d_min particles;
k_t, gamma_t, k_r, gamma_r, k_c from its packed slots). `hertz`: `bulk.contact.hertz_model`
(Y*, G*, beta, sjkr cohesion energy density for the pull-off force of a d50 pair). Both: the
adhesion force Bo g m_a with m_a = `adhesion_reference_mass`, and the heap's walls (physics.md):
pedestal mu_s,w = max(1, mu_s), mu_r,w = max(1, mu_r), casing frictionless, no wall adhesion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from demcal.bulk.contact import GRAVITY, adhesion_reference_mass, hertz_model
from demcal.dem import model as slots
from demcal.dem.model import HERTZ_TIME, ContactModel, HertzModel
from demcal.export.calibrated import Member


@dataclass(frozen=True)
class Wall:
    """Friction coefficients of grain-wall contacts (no adhesion on walls)."""

    name: str
    sliding_friction: float
    rolling_friction: float


@dataclass(frozen=True)
class Constants:
    member: Member
    reference_mass: float  # m_ref = rho pi d_min^3 / 6, kg
    adhesion_mass: float  # m_a, kg
    adhesion_force: float  # Bo g m_a, N
    walls: tuple[Wall, Wall]  # pedestal, casing
    linear: ContactModel | None = None
    hertz: HertzModel | None = None

    @property
    def law(self) -> str:
        return self.member.contact.law

    def linear_slots(self) -> dict[str, float]:
        """k, gamma, k_t, gamma_t, k_r, gamma_r, k_c of the linear law (from `packed`)."""
        p = self.linear.packed()
        names = ("K", "GAMMA", "K_T", "GAMMA_T", "K_R", "GAMMA_R", "K_C")
        return {name.lower(): float(p[getattr(slots, name)]) for name in names}

    def hertz_reference_overlap(self) -> tuple[float, float]:
        """(v_ref, delta_ref): the impact speed at which two d_min particles collide
        (undamped) in the collision time, and that collision's largest overlap, from
        `HertzModel.contact_time` (t_c = HERTZ_TIME delta_max / v, t_c ~ v^(-1/5)). The
        overlap at which constant stiffnesses stand in for Hertz's overlap-dependent ones."""
        d = self.member.contact.d_min
        m_eff, r_eff = 0.5 * self.reference_mass, 0.25 * d
        t_c = self.member.contact.collision_time
        speed = (self.hertz.contact_time(m_eff, r_eff, 1.0) / t_c) ** 5
        return speed, t_c * speed / HERTZ_TIME


def wall_friction(mu: float) -> float:
    """The rough pedestal's coefficient for a grain coefficient mu (physics.md: max(1, mu))."""
    return max(1.0, mu)


def constants(member: Member) -> Constants:
    c, p = member.contact, member.parameters
    reference_mass = c.density * math.pi * c.d_min**3 / 6.0
    m_a = adhesion_reference_mass(c.adhesion_mass, c.density, c.d50)
    force = p["bond_number"] * GRAVITY * m_a
    walls = (
        Wall(
            "pedestal", wall_friction(p["sliding_friction"]), wall_friction(p["rolling_friction"])
        ),
        Wall("casing", 0.0, 0.0),
    )
    common = dict(
        member=member, reference_mass=reference_mass, adhesion_mass=m_a, adhesion_force=force,
        walls=walls,
    )  # fmt: skip
    if c.law == "linear":
        law = ContactModel.from_collision(
            collision_time=c.collision_time,
            restitution=p["restitution"],
            reference_mass=reference_mass,
            sliding_friction=p["sliding_friction"],
            rolling_friction=p["rolling_friction"],
            adhesion_force=force,
        )
        return Constants(linear=law, **common)
    law = hertz_model(
        p, youngs_modulus=c.youngs_modulus, poisson_ratio=c.poisson_ratio, adhesion_force=force,
        d50=c.d50,
    )  # fmt: skip
    return Constants(hertz=law, **common)
