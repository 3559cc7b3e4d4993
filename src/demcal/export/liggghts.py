"""LIGGGHTS 3.8 input fragment: the material properties and the granular pair style.

Three atom types: 1 grains, 2 the rough pedestal, 3 the frictionless casing (walls take their
friction from `fix wall/gran ... primitive type 2|3`), so every property is a 3 x 3 matrix.
`hertz` is exact (demcal's hertz law is LIGGGHTS' `hertz tangential history cohesion sjkr
rolling_friction epsd2`). `linear` maps onto `hooke/stiffness` with absolute damping: the normal
force is exact, the rest is not (see `LINEAR_NOT_EXACT` and docs/export.md).
`heap_input` and `liggghts_data` write a whole heap test around the fragment (its data file
and input), the one LIGGGHTS input the benchmarks and studies run.
"""

from __future__ import annotations

import math

from demcal import schemas
from demcal.bulk.contact import GRAVITY
from demcal.export.constants import Constants

TYPES = 3
#: LIGGGHTS' keyword order is fixed: model, tangential, cohesion, rolling_friction
HERTZ_PAIR = "model hertz tangential history cohesion sjkr rolling_friction epsd2"
HERTZ_WALL = "model hertz tangential history rolling_friction epsd2"
LINEAR_WALL = "model hooke/stiffness tangential history rolling_friction epsd2"
#: model settings come last: after the models (pair_style) or after the wall geometry
LINEAR_SETTINGS = "absolute_damping on"
LINEAR_PAIR = f"{LINEAR_WALL} {LINEAR_SETTINGS}"
#: LIGGGHTS' range checks of youngsModulus in SI units (global_properties.cpp)
SOFT_LIMIT, HARD_LIMIT = 5e6, 1e9
#: the first lines of both LIGGGHTS inputs demcal writes (`heap_input`, and the binary collision
#: of `demcal.export.collision`): granular atoms, fixed boundaries, SI units
PREAMBLE = (
    "atom_style granular",
    "atom_modify map array",
    "boundary f f f",
    "newton off",
    "communicate single vel yes",
    "units si",
)

LINEAR_NOT_EXACT = (
    "NOT EXACT for law linear (MercuryDPM's LinearViscoelasticFrictionReversibleAdhesive):",
    "- sliding: LIGGGHTS caps the tangential spring alone at mu |F_n| and drops the dashpot",
    "  while sliding; demcal/MercuryDPM cap spring + dashpot together (same k_t, gamma_t).",
    "- rolling: epsd2's torque cap mu R* |F_n| equals the linear law's mu_r (2 R*) |F_n| with",
    "  coefficientRollingFriction = 2 mu_r (walls: mu_r,w, lever r_i in both); but its torque",
    "  spring is k_t R*^2 = 5/28 of the linear law's k_r (2 R*)^2 (walls 5/7), without dashpot.",
    "- adhesion: LIGGGHTS-PUBLIC has no reversible linear adhesion with a gap; cohesion sjkr and",
    "  sjkr2 act only inside the overlap and, with a Hooke spring, have no finite pull-off force.",
    "  Not exported; for adhesive materials calibrate with law hertz (sjkr matched to Bo g m_a).",
)


def _matrix(grains: float, pedestal: float, casing: float) -> str:
    """peratomtypepair values, row-major and symmetric; the wall-wall entries, never used,
    repeat the grain value (LIGGGHTS range-checks every entry, e.g. e > 0.05)."""
    m = [[grains] * TYPES for _ in range(TYPES)]
    m[0][0] = grains
    m[0][1] = m[1][0] = pedestal
    m[0][2] = m[2][0] = casing
    return " ".join(repr(float(v)) for row in m for v in row)


def _pair_matrix(name: str, fix: str, grains: float, pedestal: float, casing: float) -> str:
    values = _matrix(grains, pedestal, casing)
    return f"fix {fix} all property/global {name} peratomtypepair {TYPES} {values}"


def _per_type(name: str, fix: str, value: float) -> str:
    return f"fix {fix} all property/global {name} peratomtype {' '.join([repr(value)] * TYPES)}"


def _header(c: Constants) -> list[str]:
    m, k = c.member, c.member.contact
    p = ", ".join(f"{name} {value!r}" for name, value in m.parameters.items())
    lines = [
        f"# demcal export: material {m.material}, member {m.id} of {m.path}",
        f"# law {k.law}; constants from {k.source}",
        f"# parameters: {p}",
        f"# density {k.density!r} kg/m^3 (set it on the atoms), d_min {k.d_min!r} m, d50 "
        f"{k.d50!r} m, collision time {k.collision_time!r} s, adhesion_mass {k.adhesion_mass}",
        f"# adhesion force Bo g m_a = {c.adhesion_force!r} N (m_a = {c.adhesion_mass!r} kg)",
    ]
    if k.law == "hertz":
        y, nu = k.youngs_modulus, k.poisson_ratio
        lines.append(f"# Young's modulus {y!r} Pa, Poisson ratio {nu!r}")
    lines += [
        "# atom types: 1 grains, 2 pedestal walls (mu_s,w = max(1, mu_s), mu_r,w = max(1, mu_r)),",
        "# 3 casing walls (frictionless): create the box with 3 atom types; walls take their",
        "# type from fix wall/gran ... primitive type 2|3 (or mesh ... type 2|3).",
    ]
    basis = "collision time"
    if k.law == "hertz":
        basis = f"Hertz contact time of two d_min grains at {k.impact_velocity!r} m/s"
    if k.dt_fraction is None:  # a file that does not say which step it was calibrated at
        label, dt_fraction = "demcal's default time step", schemas.defaults("heap")["dt_fraction"]
    else:
        label, dt_fraction = "time step of the calibration's heap runs", k.dt_fraction
    lines.append(
        f"# {label}: {basis} x {dt_fraction!r} = {k.step_collision_time * dt_fraction!r} s"
    )
    return lines


def _hertz_lines(c: Constants) -> list[str]:
    h, (pedestal, casing) = c.hertz, c.walls
    y, nu = c.member.contact.youngs_modulus, c.member.contact.poisson_ratio
    lines = ["# EXACT: demcal's hertz law is this LIGGGHTS model (walls: no cohesion)."]
    if y < SOFT_LIMIT:
        lines.append("soft_particles yes")
    if y > HARD_LIMIT:
        lines.append("hard_particles yes")
    lines += [
        _per_type("youngsModulus", "demcal_Y", y),
        _per_type("poissonsRatio", "demcal_nu", nu),
        _pair_matrix("coefficientRestitution", "demcal_e", *[h.restitution] * 3),
        _pair_matrix(
            "coefficientFriction",
            "demcal_mu_s",
            h.sliding_friction,
            pedestal.sliding_friction,
            casing.sliding_friction,
        ),  # fmt: skip
        _pair_matrix(
            "coefficientRollingFriction",
            "demcal_mu_r",
            h.rolling_friction,
            pedestal.rolling_friction,
            casing.rolling_friction,
        ),  # fmt: skip
        _pair_matrix("cohesionEnergyDensity", "demcal_c", h.cohesion_energy_density, 0.0, 0.0),
        f"pair_style gran {HERTZ_PAIR}",
        "pair_coeff * *",
        "# walls, e.g.:",
        "# " + wall_fix("hertz", "pedestal", 2, "zplane 0.0"),
        "# " + wall_fix("hertz", "casing", 3, "zcylinder R 0.0 0.0"),
    ]
    return lines


def _linear_lines(c: Constants) -> list[str]:
    s, law, (pedestal, casing) = c.linear_slots(), c.linear, c.walls
    lines = [f"# {line}" for line in LINEAR_NOT_EXACT]
    if c.adhesion_force > 0:
        lines.append(f"# WARNING: Bo = {c.member.parameters['bond_number']!r} > 0 is NOT exported.")
    lines += [
        "# EXACT: normal spring-dashpot k, gamma; tangential k_t = 2/7 k, gamma_t = 2/7 gamma.",
        _pair_matrix("kn", "demcal_kn", *[s["k"]] * 3),
        _pair_matrix("kt", "demcal_kt", *[s["k_t"]] * 3),
        _pair_matrix("gamman_abs", "demcal_gn", *[s["gamma"]] * 3),
        _pair_matrix("gammat_abs", "demcal_gt", *[s["gamma_t"]] * 3),
        _pair_matrix(
            "coefficientFriction",
            "demcal_mu_s",
            law.sliding_friction,
            pedestal.sliding_friction,
            casing.sliding_friction,
        ),  # fmt: skip
        _pair_matrix(
            "coefficientRollingFriction",
            "demcal_mu_r",
            2.0 * law.rolling_friction,
            pedestal.rolling_friction,
            casing.rolling_friction,
        ),  # fmt: skip
        f"pair_style gran {LINEAR_PAIR}",
        "pair_coeff * *",
        "# walls, e.g.:",
        "# " + wall_fix("linear", "pedestal", 2, "zplane 0.0"),
        "# " + wall_fix("linear", "casing", 3, "zcylinder R 0.0 0.0"),
    ]
    return lines + _epsd3_alternative(c)


def _epsd3_alternative(c: Constants) -> list[str]:
    """Commented lines of the closest documented alternative rolling model, epsd3: torque
    stiffness rollingStiffness k_n mu^2 R*^2 (mu = 2 mu_r for pairs) equal to the linear law's
    k_r (2 R*)^2 for every grain pair, and the viscous coefficient eta_r 2 sqrt(I_r k_r) equal
    to its gamma_r (2 R*)^2 for a d_min pair (I_r = 1.4 m r^2 / 2)."""
    s, mu_r = c.linear_slots(), c.linear.rolling_friction
    if mu_r == 0:
        return []
    r = 0.5 * c.member.contact.d_min
    lever = r  # 2 R* of a like pair
    torque_stiffness, torque_damping = s["k_r"] * lever**2, s["gamma_r"] * lever**2
    prefactor = torque_stiffness / (s["k"] * (2.0 * mu_r) ** 2 * (0.5 * r) ** 2)
    inertia = 1.4 * c.reference_mass * r**2 / 2.0
    eta = torque_damping / (2.0 * math.sqrt(inertia * torque_stiffness))
    lines = [
        "# Closest documented alternative for rolling, epsd3 (instead of epsd2 above): the grain",
        "# pairs' torque spring exact, its dashpot exact for d_min pairs only and off at the cap,",
        "# wall springs (mu_r,w / mu_r)^2 times the linear law's.",
    ]
    if prefactor < 1.0:
        return lines + [
            f"# Not possible here: rollingStiffness would be {prefactor!r} < 1, which LIGGGHTS "
            "refuses (mu_r > 0.632)."
        ]
    return lines + [
        f"# fix demcal_kr all property/global rollingStiffness scalar {prefactor!r}",
        "# " + _pair_matrix("coefficientRollingViscousDamping", "demcal_eta_r", eta, eta, 0.0),
        f"# pair_style gran {LINEAR_WALL.replace('epsd2', 'epsd3')} {LINEAR_SETTINGS}",
    ]


def wall_fix(law: str, fix_id: str, atom_type: int, geometry: str) -> str:
    """The `fix wall/gran` primitive wall that goes with the fragment of `law` (LIGGGHTS wants
    the model settings after the geometry)."""
    model, settings = (HERTZ_WALL, "") if law == "hertz" else (LINEAR_WALL, LINEAR_SETTINGS)
    line = f"fix {fix_id} all wall/gran {model} primitive type {atom_type} {geometry}"
    return f"{line} {settings}".rstrip()


def liggghts_fragment(c: Constants) -> str:
    body = _hertz_lines(c) if c.law == "hertz" else _linear_lines(c)
    return "\n".join(_header(c) + body) + "\n"


def mesh_wall_fix(law: str, fix_id: str, mesh_ids: list[str]) -> str:
    """The `fix wall/gran` mesh wall of `law` on the `fix mesh/surface` meshes `mesh_ids` (the
    meshes carry the atom type)."""
    model, settings = (HERTZ_WALL, "") if law == "hertz" else (LINEAR_WALL, LINEAR_SETTINGS)
    meshes = f"mesh n_meshes {len(mesh_ids)} meshes {' '.join(mesh_ids)}"
    return f"fix {fix_id} all wall/gran {model} {meshes} {settings}".rstrip()


def liggghts_data(positions, radii, density: float, box, types: int = TYPES) -> str:
    """A LIGGGHTS data file (atom_style granular) of grains of type 1, one line per grain (id,
    type, diameter, density, x, y, z); `box` is ((xlo, xhi), (ylo, yhi), (zlo, zhi)) in m."""
    (xlo, xhi), (ylo, yhi), (zlo, zhi) = box
    lines = [
        "demcal heap packing",
        "",
        f"{len(radii)} atoms",
        f"{types} atom types",
        "",
        f"{xlo:.17g} {xhi:.17g} xlo xhi",
        f"{ylo:.17g} {yhi:.17g} ylo yhi",
        f"{zlo:.17g} {zhi:.17g} zlo zhi",
        "",
        "Atoms",
        "",
    ]
    for i, ((x, y, z), radius) in enumerate(zip(positions, radii, strict=True)):
        lines.append(f"{i + 1} 1 {2 * radius:.17g} {density:.17g} {x:.17g} {y:.17g} {z:.17g}")
    return "\n".join(lines) + "\n"


def heap_input(
    c: Constants, *, data_file: str, dt: float, skin: float, radius: float,
    pedestal_stl: str | None = None, thermo: int = 1000, thermo_columns: str = "step atoms ke",
    extra: tuple[str, ...] = (), run: int = 0, title: str = "",
) -> str:  # fmt: skip
    """A LIGGGHTS input of demcal's heap test around `liggghts_fragment(c)`: the grains of
    `data_file` (type 1), gravity along -z, the rough pedestal of radius `radius` with its top
    face at z = 0 (type 2: the solid cylinder of the STL mesh `pedestal_stl`, or without one the
    infinite plane z = 0), the frictionless casing cylinder of that radius (type 3, fix id
    `casing`: `unfix casing` releases the heap), velocity Verlet, the region `below` (z <= 0)
    for deleting fallen grains, grains that leave the box dropped; `extra` lines before the
    thermo output, then `run` steps."""
    law = c.law
    lines = [
        f"# {title}" if title else "# demcal heap test",
        *PREAMBLE,
        "processors 1 1 1",
        f"read_data {data_file}",
        f"neighbor {skin!r} bin",
        "neigh_modify delay 0",
        liggghts_fragment(c).rstrip("\n"),
        f"timestep {dt!r}",
        f"fix gravi all gravity {GRAVITY!r} vector 0.0 0.0 -1.0",
    ]
    if pedestal_stl is None:
        lines.append(wall_fix(law, "pedestal", 2, "zplane 0.0"))
    else:
        lines.append(f"fix pedmesh all mesh/surface file {pedestal_stl} type 2")
        lines.append(mesh_wall_fix(law, "pedestal", ["pedmesh"]))
    lines += [
        wall_fix(law, "casing", 3, f"zcylinder {radius!r} 0.0 0.0"),
        "fix integr all nve/sphere",
        "region below block INF INF INF INF INF 0.0 units box",
        *extra,
        f"thermo_style custom {thermo_columns}",
        "thermo_modify lost ignore norm no",
        f"thermo {thermo}",
        f"run {run}",
    ]
    return "\n".join(lines) + "\n"
