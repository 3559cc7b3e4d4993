"""MercuryDPM C++: a function that adds the calibrated species and its heap-wall mixtures.

`linear` is exact: demcal's linear law is MercuryDPM's LinearViscoelasticFrictionReversibleAdhesive
species (physics.md). `hertz` uses HertzianViscoelasticFrictionReversibleAdhesiveSpecies: its
normal force is LIGGGHTS' Hertz law exactly (elastic modulus = Y*, dissipation = -sqrt(5) beta);
sliding, rolling and adhesion have no exact equivalent (see docs/export.md).
"""

from __future__ import annotations

import math
import re

from demcal.export.constants import Constants

LINEAR_SPECIES = "LinearViscoelasticFrictionReversibleAdhesiveSpecies"
HERTZ_SPECIES = "HertzianViscoelasticFrictionReversibleAdhesiveSpecies"


def function_name(material: str, member: str) -> str:
    words = re.split(r"[^0-9A-Za-z]+", f"{material} {member}")
    return "add" + "".join(w[:1].upper() + w[1:] for w in words if w) + "Species"


def _calls(target: str, calls: list[tuple[str, float, str]]) -> list[str]:
    return [
        f"    {target}{name}({value!r});" + (f"  // {note}" if note else "")
        for name, value, note in calls
    ]


def _linear_calls(c: Constants) -> tuple[list, list]:
    """The setters of the linear law and no notes: every number is exact."""
    s = c.linear_slots()
    law = c.linear
    particle = [
        ("setStiffness", s["k"], "k = m_eff (pi^2 + ln^2 e) / t_c^2, m_eff = m_ref / 2"),
        ("setDissipation", s["gamma"], "gamma = -2 m_eff ln(e) / t_c"),
        ("setSlidingStiffness", s["k_t"], "2/7 k"),
        ("setSlidingDissipation", s["gamma_t"], "2/7 gamma"),
        ("setSlidingFrictionCoefficient", law.sliding_friction, "mu_s"),
        ("setRollingStiffness", s["k_r"], "2/5 k"),
        ("setRollingDissipation", s["gamma_r"], "2/5 gamma"),
        ("setRollingFrictionCoefficient", law.rolling_friction, "mu_r"),
        ("setAdhesionStiffness", s["k_c"], "k_c = k"),
        ("setAdhesionForceMax", law.adhesion_force, "F_max = Bo g m_a"),
    ]
    return particle, []


def _hertz_calls(c: Constants) -> tuple[list, list]:
    """The setters of the hertz law, and a note on the reference overlap of the constant
    stiffnesses that stand in for LIGGGHTS' overlap-dependent ones."""
    h = c.hertz
    speed, overlap = c.hertz_reference_overlap()
    m_eff, r_eff = 0.5 * c.reference_mass, 0.25 * c.member.contact.d_min
    # LIGGGHTS' tangential stiffness S_t = 8 G* sqrt(R* delta) and its damping at delta_ref
    k_t = 8.0 * h.effective_shear_modulus * math.sqrt(r_eff * overlap)
    gamma_t = -2.0 * math.sqrt(5.0 / 6.0) * h.beta * math.sqrt(k_t * m_eff)
    k_n = 4.0 / 3.0 * h.effective_youngs_modulus * math.sqrt(r_eff * overlap)
    particle = [
        ("setElasticModulus", h.effective_youngs_modulus, "Y* = Y / (2 (1 - nu^2)); exact"),
        ("setDissipation", -math.sqrt(5.0) * h.beta, "-sqrt(5) beta: LIGGGHTS' gamma_n; exact"),
        ("setSlidingStiffness", k_t, "LIGGGHTS' k_t at delta_ref (NOT exact: ~ sqrt(delta))"),
        ("setSlidingDissipation", gamma_t, "LIGGGHTS' gamma_t at delta_ref (NOT exact)"),
        ("setSlidingFrictionCoefficient", h.sliding_friction, "mu_s"),
        ("setRollingStiffness", k_t / 4.0, "epsd2's k_t R*^2 = k_r (2 R*)^2 (NOT exact)"),
        ("setRollingDissipation", 0.0, "epsd2 has no rolling dashpot"),
        ("setRollingFrictionCoefficient", h.rolling_friction / 2.0, "mu_r / 2: epsd2's cap"),
        ("setAdhesionStiffness", k_n, "k_n at delta_ref (sjkr has no gap: NOT exact)"),
        ("setAdhesionForceMax", c.adhesion_force, "Bo g m_a = sjkr pull-off of a d50 pair"),
    ]
    extra = [f"delta_ref = {overlap!r} m: largest overlap of two d_min particles colliding "
             f"(undamped) in t_c at v_ref = {speed!r} m/s"]  # fmt: skip
    return particle, extra


def _header(c: Constants, species: str) -> list[str]:
    m, k, p = c.member, c.member.contact, c.member.parameters
    lines = [
        f"// demcal export: material {m.material}, member {m.id} of {m.path}",
        f"// law {k.law} ({k.source}); species {species}",
        "// parameters: " + ", ".join(f"{name} = {value!r}" for name, value in p.items()),
        f"// density {k.density!r} kg/m^3, d_min {k.d_min!r} m, d50 {k.d50!r} m, collision time "
        f"{k.collision_time!r} s, adhesion_mass {k.adhesion_mass}: m_ref = {c.reference_mass!r} kg"
        f", m_a = {c.adhesion_mass!r} kg",
    ]
    if k.law == "hertz":
        lines += [
            f"// Young's modulus {k.youngs_modulus!r} Pa, Poisson ratio {k.poisson_ratio!r}",
            "// EXACT: the normal force (Hertz with LIGGGHTS' damping). NOT EXACT (no MercuryDPM",
            "// equivalent of LIGGGHTS' tangential history + epsd2 + sjkr): sliding and rolling",
            "// springs are constant here (LIGGGHTS: ~ sqrt(overlap)), rolling has no dashpot,",
            "// adhesion is reversible linear with F_max = the sjkr pull-off force (sjkr: -c A",
            "// inside the overlap only). See docs/export.md.",
        ]
    else:
        lines.append("// EXACT: demcal's linear law is this species (physics.md).")
    return lines


def mercurydpm_source(c: Constants) -> str:
    """The C++ text: `SpeciesHandler& -> particle species*`, adding 3 species (0 particles,
    1 pedestal, 2 casing) whose particle-wall mixtures carry the heap's wall friction."""
    m = c.member
    species = LINEAR_SPECIES if c.law == "linear" else HERTZ_SPECIES
    calls, notes = _linear_calls(c) if c.law == "linear" else _hertz_calls(c)
    wall_setters = ("setSlidingFrictionCoefficient", "setRollingFrictionCoefficient")
    lines = _header(c, species)
    lines += [f"// {note}" for note in notes]
    lines += [
        "// Walls (physics.md): pedestal mu_s,w = max(1, mu_s), mu_r,w = max(1, mu_r); casing",
        "// frictionless; no wall adhesion. Give the pedestal walls species 1, the casing 2.",
        "#pragma once",
        '#include "Species/' + species + '.h"',
        '#include "SpeciesHandler.h"',
        "",
        f"inline {species}* {function_name(m.material, m.id)}(SpeciesHandler& handler)",
        "{",
        f"    {species} particle;",
        f"    particle.setDensity({m.contact.density!r});",
        *_calls("particle.", calls),
        "    auto* grains = handler.copyAndAddObject(particle);",
    ]
    wall_setters += ("setAdhesionForceMax",)
    mixed = [call for call in calls if call[0] not in wall_setters]
    for index, wall in enumerate(c.walls, start=1):
        lines += [
            f"    auto* {wall.name} = handler.copyAndAddObject(particle);  // species {index}",
            f"    auto* {wall.name}Contact = handler.getMixedObject(grains, {wall.name});",
            *_calls(f"{wall.name}Contact->", mixed),
            *_calls(
                f"{wall.name}Contact->",
                [
                    ("setSlidingFrictionCoefficient", wall.sliding_friction, ""),
                    ("setRollingFrictionCoefficient", wall.rolling_friction, "lever r_i"),
                    ("setAdhesionForceMax", 0.0, "no wall adhesion"),
                ],
            ),
        ]
    lines += ["    return grains;", "}", ""]
    return "\n".join(lines)
