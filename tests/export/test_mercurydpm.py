"""The exported MercuryDPM numbers against computations that do not use demcal's formulas."""

from __future__ import annotations

import math
import re

import pytest
from scipy.integrate import solve_ivp

from demcal.export import export_texts, read_member
from tests.export.helpers import CONTACT, MEMBERS, write_calibrated

G = 9.81


def _source(tmp_path, law: str, member: str) -> str:
    m = read_member(write_calibrated(tmp_path / "calibrated.yaml", law), member)
    return export_texts(m, ("mercurydpm",))[f"limestone_{member}_mercurydpm.h"]


def _setters(text: str, target: str) -> dict[str, float]:
    pattern = rf"^\s*{re.escape(target)}(set\w+)\(([^)]*)\);"
    return {name: float(value) for name, value in re.findall(pattern, text, re.M)}


def _linear_collision(k: float, gamma: float, m_eff: float) -> tuple[float, float]:
    """(t_c, e) of m_eff x'' = -k x - gamma x', x(0) = 0, x'(0) = 1, until x = 0 again."""

    def back(_t, s):
        return s[0]

    back.terminal, back.direction = True, -1
    t_max = 10.0 * math.pi * math.sqrt(m_eff / k)
    sol = solve_ivp(
        lambda _t, s: [s[1], -(k * s[0] + gamma * s[1]) / m_eff], (0.0, t_max), [0.0, 1.0],
        events=back, rtol=1e-11, atol=1e-14, method="DOP853", first_step=t_max * 1e-7,
    )  # fmt: skip
    return float(sol.t_events[0][0]), float(-sol.y_events[0][0][1])


@pytest.mark.parametrize("member", ["F1", "F2"])
def test_linear_species_gives_the_collision_time_and_restitution(tmp_path, member) -> None:
    text = _source(tmp_path, "linear", member)
    s = _setters(text, "particle.")
    rho, d_min, d50 = CONTACT["density"], CONTACT["d_min"], CONTACT["d50"]
    mass = rho * math.pi * d_min**3 / 6.0
    t_c, e = _linear_collision(s["setStiffness"], s["setDissipation"], 0.5 * mass)
    p = MEMBERS[member]
    assert t_c == pytest.approx(CONTACT["collision_time"], rel=5e-3)
    assert e == pytest.approx(p["restitution"], rel=5e-3)
    assert s["setDensity"] == rho
    assert s["setSlidingStiffness"] == pytest.approx(2 / 7 * s["setStiffness"], rel=1e-12)
    assert s["setSlidingDissipation"] == pytest.approx(2 / 7 * s["setDissipation"], rel=1e-12)
    assert s["setRollingStiffness"] == pytest.approx(2 / 5 * s["setStiffness"], rel=1e-12)
    assert s["setRollingDissipation"] == pytest.approx(2 / 5 * s["setDissipation"], rel=1e-12)
    assert s["setAdhesionStiffness"] == s["setStiffness"]
    assert s["setSlidingFrictionCoefficient"] == p["sliding_friction"]
    assert s["setRollingFrictionCoefficient"] == p["rolling_friction"]
    # MercuryDPM's CalibrationHeap: m_a = getMassFromRadius(d50) = rho 4/3 pi d50^3
    f_max = p["bond_number"] * G * rho * 4.0 / 3.0 * math.pi * d50**3
    assert s["setAdhesionForceMax"] == pytest.approx(f_max, rel=1e-12, abs=1e-30)
    pedestal, casing = _setters(text, "pedestalContact->"), _setters(text, "casingContact->")
    assert pedestal["setSlidingFrictionCoefficient"] == max(1.0, p["sliding_friction"])
    assert pedestal["setRollingFrictionCoefficient"] == max(1.0, p["rolling_friction"])
    assert casing["setSlidingFrictionCoefficient"] == casing["setRollingFrictionCoefficient"] == 0
    assert pedestal["setAdhesionForceMax"] == casing["setAdhesionForceMax"] == 0.0
    assert pedestal["setStiffness"] == casing["setStiffness"] == s["setStiffness"]


def test_hertz_species_normal_force_is_liggghts_hertz(tmp_path) -> None:
    """MercuryDPM's HertzianViscoelastic: k_n = 4/3 E sqrt(R* delta), damping
    eta sqrt(m* k_n); LIGGGHTS: k_n = 4/3 Y* sqrt(R* delta), gamma_n = -2 sqrt(5/6) beta
    sqrt(S_n m*) with S_n = 3/2 k_n. Equal for E = Y* and eta = -sqrt(5) beta, which is
    MercuryDPM's own setElasticModulusAndRestitutionCoefficient: sqrt(5 ln^2 e / (ln^2 e +
    pi^2))."""
    s = _setters(_source(tmp_path, "hertz", "F1"), "particle.")
    y, nu = CONTACT["youngs_modulus"], CONTACT["poisson_ratio"]
    assert s["setElasticModulus"] == pytest.approx(1 / ((1 - nu**2) / y * 2), rel=1e-12)
    log_e2 = math.log(MEMBERS["F1"]["restitution"]) ** 2
    assert s["setDissipation"] == pytest.approx(
        math.sqrt(5 * log_e2 / (log_e2 + math.pi**2)), rel=1e-12
    )
    f_max = MEMBERS["F1"]["bond_number"] * G * CONTACT["density"] * 4 / 3 * math.pi
    assert s["setAdhesionForceMax"] == pytest.approx(f_max * CONTACT["d50"] ** 3, rel=1e-12)
    assert s["setRollingFrictionCoefficient"] == MEMBERS["F1"]["rolling_friction"] / 2
