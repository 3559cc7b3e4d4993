"""Independent reference: the damped Hertz collision ODE with LIGGGHTS 3.8's definitions.

From LIGGGHTS' source (normal_model_hertz.h, global_properties.cpp, cohesion_model_sjkr.h), not
from demcal: Y* = 1 / (2 (1 - nu^2) / Y), beta = ln e / sqrt(ln^2 e + pi^2),
k_n = 4/3 Y* sqrt(R* delta), S_n = 2 Y* sqrt(R* delta), gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*),
m* d^2delta/dt^2 = -(k_n delta + gamma_n ddelta/dt) + c A(delta), with the sjkr contact area of
two equal spheres A = pi (R delta - delta^2 / 4) (pairs only). The contact ends when delta
returns to 0; e = -(ddelta/dt at the end) / v.
"""

from __future__ import annotations

import math

from scipy.integrate import solve_ivp


def hertz_collision(
    restitution: float, youngs_modulus: float, poisson_ratio: float, density: float,
    radius: float, speed: float, wall: bool = False, cohesion: float = 0.0,
) -> tuple[float, float]:  # fmt: skip
    """(e, t_c) of a head-on collision of two equal spheres (or one sphere on a wall)."""
    y_eff = 1.0 / (2.0 * (1.0 - poisson_ratio**2) / youngs_modulus)
    ln_e = math.log(restitution)
    beta = ln_e / math.sqrt(ln_e**2 + math.pi**2)
    mass = density * 4.0 / 3.0 * math.pi * radius**3
    m_eff, r_eff = (mass, radius) if wall else (0.5 * mass, 0.5 * radius)
    c = 0.0 if wall else cohesion

    def rhs(_t, state):
        delta, rate = state
        root = math.sqrt(r_eff * max(delta, 0.0))
        k_n, s_n = 4.0 / 3.0 * y_eff * root, 2.0 * y_eff * root
        gamma_n = -2.0 * math.sqrt(5.0 / 6.0) * beta * math.sqrt(s_n * m_eff)
        area = math.pi * (radius * delta - 0.25 * delta**2)
        return [rate, -(k_n * delta + gamma_n * rate - c * area) / m_eff]

    def separated(_t, state):
        return state[0]

    separated.terminal, separated.direction = True, -1
    # undamped Hertz estimates of the largest overlap and the duration, for scales only
    overlap = (15.0 * m_eff * speed**2 / (16.0 * y_eff * math.sqrt(r_eff))) ** 0.4
    duration = 3.3 * overlap / speed
    solution = solve_ivp(
        rhs, (0.0, 10.0 * duration), [0.0, speed], method="DOP853", events=separated,
        rtol=1e-11, atol=[1e-12 * overlap, 1e-12 * speed], first_step=1e-6 * duration,
    )  # fmt: skip
    if not solution.t_events[0].size:
        raise RuntimeError("the spheres did not separate (they stick)")
    end = solution.y_events[0][0]
    return -end[1] / speed, float(solution.t_events[0][0])
