"""The contact law's constants: stiffness and damping from collision time and restitution."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from demcal.errors import ConfigError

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
        k, g = self.stiffness, self.damping
        return np.array(
            [
                k,
                g,
                2 / 7 * k,
                2 / 7 * g,
                2 / 5 * k,
                2 / 5 * g,
                self.sliding_friction,
                self.rolling_friction,
                self.adhesion_force,
                k,
                self.adhesion_range,
            ],
            dtype=np.float64,
        )
