"""LIGGGHTS reference collisions of the `hertz` law: tests/data/liggghts_hertz_pairs.json.

    python -m tests.data.make_liggghts_pairs [--out tests/data/liggghts_hertz_pairs.json]

Head-on collisions of two equal spheres (`pair`) and of one sphere with a `fix wall/gran` plane
(`wall`), at impact speeds 0.01, 0.1, 1 and 10 m/s and input restitutions 0.3, 0.5, 0.7, 0.9,
with one Young's modulus, Poisson ratio, radius and density; no friction, cohesion or gravity
(`model hertz tangential history cohesion sjkr rolling_friction epsd2` with zero coefficients,
the wall the same model without cohesion). Each case records LIGGGHTS' measured restitution and
contact time (demcal.export.collision: the overlap's zero crossings, linearly interpolated), the
time step, and the damped Hertz ODE's e and t_c (tests/export/hertz_ode.py, LIGGGHTS'
definitions, scipy). The demcal engine's hertz test compares against these. Needs `liggghts`.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import tempfile
from pathlib import Path

from demcal.export.collision import (
    APPROACH_STEPS,
    WALL_GEOMETRY,
    WALL_ID,
    WALL_TYPE,
    run_collision,
)
from tests.export.hertz_ode import hertz_collision

HERE = Path(__file__).resolve().parent
OUT = HERE / "liggghts_hertz_pairs.json"
SPEEDS = (0.01, 0.1, 1.0, 10.0)
RESTITUTIONS = (0.3, 0.5, 0.7, 0.9)
SETUP = {"diameter": 2e-3, "density": 2500.0, "youngs_modulus": 1e9, "poisson_ratio": 0.25}
STEPS_PER_CONTACT = 2000  # dt = (undamped Hertz contact time) / this
PAIR_MODEL = "model hertz tangential history cohesion sjkr rolling_friction epsd2"
WALL_MODEL = "model hertz tangential history rolling_friction epsd2"
WALL_FIX = f"fix {WALL_ID} all wall/gran {WALL_MODEL} primitive type {WALL_TYPE} {WALL_GEOMETRY}"


def fragment(restitution: float) -> str:
    y, nu = SETUP["youngs_modulus"], SETUP["poisson_ratio"]

    def pairs(value):
        return f"peratomtypepair 3 {' '.join([repr(value)] * 9)}"

    return "\n".join(
        [
            f"fix m1 all property/global youngsModulus peratomtype {y!r} {y!r} {y!r}",
            f"fix m2 all property/global poissonsRatio peratomtype {nu!r} {nu!r} {nu!r}",
            f"fix m3 all property/global coefficientRestitution {pairs(restitution)}",
            f"fix m4 all property/global coefficientFriction {pairs(0.0)}",
            f"fix m5 all property/global coefficientRollingFriction {pairs(0.0)}",
            f"fix m6 all property/global cohesionEnergyDensity {pairs(0.0)}",
            f"pair_style gran {PAIR_MODEL}",
            "pair_coeff * *",
        ]
    )


def undamped_contact_time(speed: float, wall: bool) -> float:
    """2.9432 delta_max / v with delta_max = (15 m* v^2 / (16 Y* sqrt(R*)))^(2/5)."""
    y_eff = SETUP["youngs_modulus"] / (2.0 * (1.0 - SETUP["poisson_ratio"] ** 2))
    r = 0.5 * SETUP["diameter"]
    mass = SETUP["density"] * 4.0 / 3.0 * math.pi * r**3
    m_eff, r_eff = (mass, r) if wall else (0.5 * mass, 0.5 * r)
    overlap = (15.0 * m_eff * speed**2 / (16.0 * y_eff * math.sqrt(r_eff))) ** 0.4
    factor = 0.8 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9)
    return factor * overlap / speed


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=OUT)
    p.add_argument("--liggghts", default="liggghts")
    args = p.parse_args()
    exe = shutil.which(args.liggghts)
    if exe is None:
        raise SystemExit(f"{args.liggghts} not found (apt-get install liggghts)")
    cases, version, example = [], None, None
    for kind in ("pair", "wall"):
        wall = WALL_FIX if kind == "wall" else None
        for e in RESTITUTIONS:
            for v in SPEEDS:
                estimate = undamped_contact_time(v, kind == "wall")
                dt = estimate / STEPS_PER_CONTACT
                with tempfile.TemporaryDirectory() as tmp:
                    run = run_collision(
                        fragment(e), tmp, diameter=SETUP["diameter"], density=SETUP["density"],
                        speed=v, dt=dt, contact_time=estimate, wall=wall, executable=exe,
                    )  # fmt: skip
                    text = (Path(tmp) / "in.collision").read_text()
                if example is None:
                    example = text
                version = run.version
                ode_e, ode_t = hertz_collision(
                    e, SETUP["youngs_modulus"], SETUP["poisson_ratio"], SETUP["density"],
                    0.5 * SETUP["diameter"], v, wall=kind == "wall",
                )  # fmt: skip
                cases.append(
                    {
                        "kind": kind, "restitution_input": e, "speed": v, "dt": dt,
                        "steps": run.steps, "restitution": run.restitution,
                        "contact_time": run.contact_time, "steps_in_contact": run.steps_in_contact,
                        "ode_restitution": float(ode_e), "ode_contact_time": ode_t,
                    }
                )  # fmt: skip
                print(
                    f"{kind} e_in {e} v {v:g}: e {run.restitution:.6f} (ODE {ode_e:.6f}), "
                    f"t_c {run.contact_time:.6e} s (ODE {ode_t:.6e})"
                )
    r = 0.5 * SETUP["diameter"]
    data = {
        "format": "demcal-liggghts-collisions/1",
        "made_by": "tests/data/make_liggghts_pairs.py",
        "liggghts_version": version,
        "law": "hertz",
        "setup": {
            **SETUP,
            "radius": r,
            "mass": SETUP["density"] * 4.0 / 3.0 * math.pi * r**3,
            "pair": "two equal spheres (atom type 1) moving head-on along x, each at speed v/2 "
            "towards the other; effective mass m/2, effective radius r/2",
            "wall": f"one sphere (type 1) moving at speed v along -x onto `{WALL_FIX}` (the "
            "wall's Y and nu are the sphere's); "
            "effective mass m, effective radius r",
            "start": f"the surfaces {APPROACH_STEPS} steps of flight (v dt each) apart, no "
            "rotation, no gravity, no friction, no cohesion",
            "pair_style": f"pair_style gran {PAIR_MODEL} (coefficientFriction, "
            "coefficientRollingFriction, cohesionEnergyDensity all 0)",
            "integrator": "fix nve/sphere (velocity Verlet), positions and velocities printed "
            "every step",
            "dt": f"per case: (undamped Hertz contact time at v) / {STEPS_PER_CONTACT}",
            "contact_time": "t_out - t_in, the two times at which the overlap delta = "
            "r_i + r_j - |x_i - x_j| (wall: r - x) crosses zero, each linearly interpolated "
            "between the two steps around it (step n is time n dt)",
            "restitution": "-(normal relative velocity after separation) / (before); the "
            "velocity read at the last step",
            "ode": "ode_restitution, ode_contact_time: the damped Hertz ODE with LIGGGHTS' "
            "definitions (tests/export/hertz_ode.py, scipy DOP853, rtol 1e-11)",
        },
        "cases": cases,
        "example_input": example,
    }
    args.out.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
