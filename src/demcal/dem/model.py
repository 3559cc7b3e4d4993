"""The contact law's constants: stiffness and damping from collision time and restitution."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from demcal.errors import ConfigError

#: The contact laws, as the kernels tell them apart (`Simulation` passes `model.law`).
LINEAR, HERTZ = 0, 1

# Slots of the packed parameter vector the kernels receive (see ContactModel.packed).
K, GAMMA, K_T, GAMMA_T, K_R, GAMMA_R, MU_S, MU_R, F_MAX, K_C, GAP = range(11)


def _check(key: str, value: float, ok: bool, allowed: str) -> float:
    if not (isinstance(value, int | float | np.floating) and math.isfinite(value) and ok):
        raise ConfigError("<ContactModel>", key, value, allowed)
    return float(value)


@dataclass(frozen=True)
class ContactModel:
    """Linear spring-dashpot with Coulomb sliding, rolling resistance and reversible adhesion.

    One normal stiffness k and damping gamma serve all pairs; k_t = 2/7 k, gamma_t = 2/7 gamma,
    k_r = 2/5 k, gamma_r = 2/5 gamma, adhesion stiffness k_c = k (see physics.md).

    >>> m = ContactModel.from_collision(collision_time=6.8e-5, restitution=0.5,
    ...                                 reference_mass=1e-9)
    >>> round(m.stiffness * 6.8e-5**2 / 5e-10, 6) == round(math.pi**2 + math.log(0.5)**2, 6)
    True
    """

    law: ClassVar[int] = LINEAR

    stiffness: float
    damping: float
    sliding_friction: float = 0.0
    rolling_friction: float = 0.0
    adhesion_force: float = 0.0

    @classmethod
    def from_collision(
        cls,
        collision_time: float,
        restitution: float,
        reference_mass: float,
        sliding_friction: float = 0.0,
        rolling_friction: float = 0.0,
        adhesion_force: float = 0.0,
    ) -> ContactModel:
        """k and gamma such that two particles of mass m_ref collide in t_c with restitution e.

        With m_eff = m_ref / 2:
            gamma = -2 m_eff ln(e) / t_c,    k = m_eff (pi^2 + ln(e)^2) / t_c^2,
        and for e = 0 critical damping: k = m_eff pi^2 / t_c^2, gamma = 2 sqrt(m_eff k).
        """
        t_c = _check("collision_time", collision_time, collision_time > 0, "a number > 0")
        e = _check("restitution", restitution, 0 <= restitution <= 1, "0 <= e <= 1")
        m_ref = _check("reference_mass", reference_mass, reference_mass > 0, "a number > 0")
        m_eff = 0.5 * m_ref
        if e == 0.0:
            k = m_eff * math.pi**2 / t_c**2
            gamma = 2.0 * math.sqrt(m_eff * k)
        else:
            ln_e = math.log(e)
            k = m_eff * (math.pi**2 + ln_e**2) / t_c**2
            gamma = -2.0 * m_eff * ln_e / t_c
        return cls(k, gamma, sliding_friction, rolling_friction, adhesion_force)

    def __post_init__(self) -> None:
        _check("stiffness", self.stiffness, self.stiffness > 0, "a number > 0")
        _check("damping", self.damping, self.damping >= 0, "a number >= 0")
        for key in ("sliding_friction", "rolling_friction", "adhesion_force"):
            value = getattr(self, key)
            _check(key, value, value >= 0, "a number >= 0")

    @property
    def adhesion_range(self) -> float:
        """Largest gap with an adhesive pull: F_max / k_c (k_c = k)."""
        return self.adhesion_force / self.stiffness

    def packed(self) -> np.ndarray:
        """The constants as one float64 vector, indexed by the slot names of this module."""
        k, gamma = self.stiffness, self.damping
        return np.array(
            [
                k,
                gamma,
                2 / 7 * k,
                2 / 7 * gamma,
                2 / 5 * k,
                2 / 5 * gamma,
                self.sliding_friction,
                self.rolling_friction,
                self.adhesion_force,
                k,
                self.adhesion_range,
            ],
            dtype=np.float64,
        )


# Slots of HertzModel.packed(): effective Young's and shear moduli of a like pair, the damping
# ratio, the friction coefficients, the cohesion energy density; then the damping factor
# -2 sqrt(5/6) beta (>= 0) that both dashpots share, precomputed for the kernels.
H_YEFF, H_GEFF, H_BETA, H_MU_S, H_MU_R, H_COHESION, H_DAMP = range(7)

#: t_c = HERTZ_TIME * delta_max / v for an undamped Hertz impact at speed v:
#: 2 int_0^1 (1 - x^(5/2))^(-1/2) dx = (4/5) B(2/5, 1/2).
HERTZ_TIME = 0.8 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9)


@dataclass(frozen=True)
class HertzModel:
    """Hertz-Mindlin with LIGGGHTS 3.8's definitions (`pair_style granular model hertz
    tangential history rolling_friction epsd2 cohesion sjkr`), one material for all particles
    and walls (see docs/contact_laws.md):

        Y* = Y / (2 (1 - nu^2)),  G* = Y / (4 (2 - nu)(1 + nu)),
        beta = ln e / sqrt(ln^2 e + pi^2)     (beta = -1 for e = 0),
        per contact: R* = r_i r_j/(r_i + r_j) (wall: r_i), m* = m_i m_j/(m_i + m_j) (wall: m_i),
        S_n = 2 Y* sqrt(R* delta), S_t = 8 G* sqrt(R* delta), k_n = 4/3 Y* sqrt(R* delta),
        k_t = S_t, gamma_{n,t} = -2 sqrt(5/6) beta sqrt(S_{n,t} m*);
        F_n = k_n delta - gamma_n v_n; Coulomb cap mu_s |F_n|; epsd2 rolling: k_r = k_t R*^2,
        torque cap mu_r R* |F_n|; sjkr: F_c = -c A (A the overlap's contact area, pairs only).

    >>> m = HertzModel(youngs_modulus=1e5, poisson_ratio=0.25, restitution=0.5)
    >>> round(m.effective_youngs_modulus, 3), round(m.beta, 4)
    (53333.333, -0.2155)
    """

    law: ClassVar[int] = HERTZ

    youngs_modulus: float
    poisson_ratio: float
    restitution: float
    sliding_friction: float = 0.0
    rolling_friction: float = 0.0
    cohesion_energy_density: float = 0.0

    def __post_init__(self) -> None:
        _check("youngs_modulus", self.youngs_modulus, self.youngs_modulus > 0, "a number > 0")
        nu = self.poisson_ratio
        _check("poisson_ratio", nu, -1.0 < nu < 0.5, "-1 < nu < 0.5")
        e = self.restitution
        _check("restitution", e, 0 <= e <= 1, "0 <= e <= 1")
        for key in ("sliding_friction", "rolling_friction", "cohesion_energy_density"):
            value = getattr(self, key)
            _check(key, value, value >= 0, "a number >= 0")

    @property
    def effective_youngs_modulus(self) -> float:
        return self.youngs_modulus / (2.0 * (1.0 - self.poisson_ratio**2))

    @property
    def effective_shear_modulus(self) -> float:
        nu = self.poisson_ratio
        return self.youngs_modulus / (4.0 * (2.0 - nu) * (1.0 + nu))

    @property
    def beta(self) -> float:
        if self.restitution == 0.0:
            return -1.0
        ln_e = math.log(self.restitution)
        return ln_e / math.sqrt(ln_e**2 + math.pi**2)

    @property
    def adhesion_range(self) -> float:
        """Largest gap with a force: 0 (sjkr acts only while the particles overlap), so the
        contact detection gap is 0."""
        return 0.0

    @property
    def damping_factor(self) -> float:
        """-2 sqrt(5/6) beta: gamma_{n,t} = damping_factor * sqrt(S_{n,t} m*)."""
        return -2.0 * math.sqrt(5.0 / 6.0) * self.beta

    def contact_time(self, effective_mass: float, effective_radius: float, speed: float) -> float:
        """Duration of an undamped Hertz impact of a pair (m*, R*) at normal speed `speed`."""
        y = self.effective_youngs_modulus
        delta_max = 15.0 * effective_mass * speed**2 / (16.0 * y * math.sqrt(effective_radius))
        return HERTZ_TIME * delta_max**0.4 / speed

    @classmethod
    def youngs_modulus_for(
        cls,
        contact_time: float,
        effective_mass: float,
        effective_radius: float,
        speed: float,
        poisson_ratio: float,
    ) -> float:
        """The Young's modulus Y for which the pair (m*, R*) hitting at `speed` stays in
        contact for `contact_time` (undamped): t_c ~ Y*^(-2/5)."""
        unit = cls(1.0, poisson_ratio, 1.0).contact_time(effective_mass, effective_radius, speed)
        return (unit / contact_time) ** 2.5

    def pull_off_force(self, effective_radius: float) -> float:
        """Largest tensile force a pair (R*) resists quasi-statically under sjkr + Hertz: the
        maximum over delta of c 2 pi R* delta - 4/3 Y* sqrt(R*) delta^(3/2), i.e.
        (2/3) pi^3 c^3 R*^2 / Y*^2 (small overlaps: contact area 2 pi R* delta)."""
        c, y = self.cohesion_energy_density, self.effective_youngs_modulus
        return 2.0 / 3.0 * math.pi**3 * c**3 * effective_radius**2 / y**2

    def cohesion_for_pull_off(self, force: float, effective_radius: float) -> float:
        """The sjkr cohesion energy density c whose pull-off force (above) is `force`."""
        y = self.effective_youngs_modulus
        return (1.5 * force * y**2 / (math.pi**3 * effective_radius**2)) ** (1.0 / 3.0)

    def packed(self) -> np.ndarray:
        """The constants as one float64 vector, indexed by the H_* slot names."""
        return np.array(
            [
                self.effective_youngs_modulus,
                self.effective_shear_modulus,
                self.beta,
                self.sliding_friction,
                self.rolling_friction,
                self.cohesion_energy_density,
                self.damping_factor,
            ],
            dtype=np.float64,
        )
