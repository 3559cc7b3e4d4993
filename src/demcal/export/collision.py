"""Run a head-on binary collision in LIGGGHTS around an exported fragment; measure e and t_c.

Two equal spheres (type 1) approach along x at relative normal speed v (each at v/2), or one
sphere hits a `fix wall/gran ... primitive type 2 xplane 0.0` at speed v. No gravity, no
rotation at the start. Positions and velocities are written every step. Measured:
  - contact time t_c: between the two times at which the overlap delta = r_i + r_j - |x_i - x_j|
    (wall: r_i - x_i) crosses zero, each linearly interpolated between the steps around it;
  - restitution e: -(normal relative velocity after) / (before), after separation.
Used by tests/export and tests/data/make_liggghts_pairs.py.
"""

from __future__ import annotations

import os
import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

from demcal.export.liggghts import PREAMBLE

APPROACH_STEPS = 20  # steps of free flight before the contact
AFTER_STEPS = 20  # steps of free flight checked after the contact
WALL_ID, WALL_TYPE, WALL_GEOMETRY = "demcal_wall", 2, "xplane 0.0"


@dataclass(frozen=True)
class Collision:
    restitution: float
    contact_time: float
    steps_in_contact: int
    steps: int  # of the run
    version: str


def collision_input(
    fragment: str, *, diameter: float, density: float, speed: float, dt: float, steps: int,
    wall: str | None = None,
) -> str:  # fmt: skip
    """The LIGGGHTS input: box of 3 atom types, the fragment, two atoms (or one and `wall`, a
    `fix WALL_ID all wall/gran ... primitive type 2 xplane 0.0` line), every step printed."""
    r, gap = 0.5 * diameter, speed * APPROACH_STEPS * dt
    size = 10.0 * diameter
    if wall is None:
        atoms = [(-(r + 0.5 * gap), 0.5 * speed), (r + 0.5 * gap, -0.5 * speed)]
        walls = []
    else:
        atoms = [(r + gap, -speed)]
        walls = [wall]
    lines = [
        *PREAMBLE,
        f"region box block {-size!r} {size!r} {-size!r} {size!r} {-size!r} {size!r} units box",
        "create_box 3 box",
        f"neighbor {0.1 * diameter!r} bin",
        "neigh_modify delay 0",
        fragment,
        f"timestep {dt!r}",
    ]
    for i, (x, v) in enumerate(atoms, start=1):
        lines += [
            f"create_atoms 1 single {x!r} 0.0 0.0 units box",
            f"set atom {i} diameter {diameter!r} density {density!r}",
            f"set atom {i} vx {v!r} vy 0.0 vz 0.0",
        ]
    columns = []
    for i in range(1, len(atoms) + 1):
        lines += [f"variable x{i} equal x[{i}]", f"variable v{i} equal vx[{i}]"]
        columns += [f"v_x{i}", f"v_v{i}"]
    lines += walls + [
        "fix demcal_integrate all nve/sphere",
        f"thermo_style custom step {' '.join(columns)}",
        "thermo_modify format float %.17g",
        "thermo 1",
        f"run {steps}",
    ]
    return "\n".join(lines) + "\n"


def _table(log: str) -> list[list[float]]:
    rows, reading = [], False
    for line in log.splitlines():
        if line.strip().startswith("Step "):
            reading = True
            continue
        if reading and line.startswith("Loop time"):
            break
        if reading and re.match(r"^\s*\d+\s", line):
            rows.append([float(v) for v in line.split()])
    return rows


def _crossing(t0, d0, t1, d1) -> float:
    return t0 + (t1 - t0) * d0 / (d0 - d1)


def measure(log: str, *, diameter: float, speed: float, dt: float, wall: bool) -> Collision:
    """e and t_c of the collision in a LIGGGHTS log of `collision_input`."""
    rows = _table(log)
    version = re.search(r"LIGGGHTS \(Version ([^)]*)\)", log)
    r = 0.5 * diameter
    times = [row[0] * dt for row in rows]
    if wall:
        overlap = [r - row[1] for row in rows]
        normal_speed = [-row[2] for row in rows]  # approach positive
    else:
        overlap = [diameter - (row[3] - row[1]) for row in rows]
        normal_speed = [row[2] - row[4] for row in rows]
    inside = [i for i, d in enumerate(overlap) if d > 0]
    if not inside or inside[-1] == len(rows) - 1 or inside[0] == 0:
        raise RuntimeError(f"no complete contact in the LIGGGHTS run ({len(rows)} rows)")
    first, last = inside[0], inside[-1]
    if last - first + 1 != len(inside):
        raise RuntimeError("the spheres touched twice")
    t_in = _crossing(times[first - 1], overlap[first - 1], times[first], overlap[first])
    t_out = _crossing(times[last], overlap[last], times[last + 1], overlap[last + 1])
    return Collision(
        restitution=-normal_speed[-1] / speed,
        contact_time=t_out - t_in,
        steps_in_contact=len(inside),
        steps=int(rows[-1][0]),
        version=version.group(1) if version else "unknown",
    )


def run_collision(
    fragment: str, folder: str | Path, *, diameter: float, density: float, speed: float,
    dt: float, contact_time: float, wall: str | None = None, executable: str = "liggghts",
) -> Collision:  # fmt: skip
    """Write the input into `folder`, run LIGGGHTS there, measure. `contact_time` (an estimate)
    sets the run length: approach + 3 contact times + AFTER_STEPS."""
    folder = Path(folder)
    steps = APPROACH_STEPS + int(3.0 * contact_time / dt) + AFTER_STEPS
    text = collision_input(
        fragment, diameter=diameter, density=density, speed=speed, dt=dt, steps=steps, wall=wall
    )
    (folder / "in.collision").write_text(text)
    proc = subprocess.run(
        [executable, "-in", "in.collision", "-log", "log.collision", "-echo", "none",
         "-screen", "none"],
        cwd=folder, capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"),
    )  # fmt: skip
    log_path = folder / "log.collision"
    log = log_path.read_text() if log_path.exists() else ""
    if proc.returncode != 0 or "ERROR" in log:
        tail = f"{log[-2000:]}{proc.stderr[-500:]}"
        raise RuntimeError(f"LIGGGHTS failed ({proc.returncode}): {tail}")
    return measure(log, diameter=diameter, speed=speed, dt=dt, wall=wall is not None)
