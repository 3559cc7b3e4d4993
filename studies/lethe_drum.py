"""demcal's lab drum at the parameters of Lethe's rotating-drum calibration, against its 26 deg.

Lethe's example (public repository chaos-polymtl/lethe, `examples/dem/3d-rotating-drum-
calibration/`: `rotating-drum.prm` and `README.md`): 6,000 glass beads of 5.95 mm, density
1768 kg/m^3, in a drum of radius 69 mm and length 185 mm turning at 2.198 rad/s, Hertz-Mindlin
with Young's modulus 2.4 MPa and Poisson ratio 0.37, every wall (cylinder and both end walls)
turning with the drum and with the particles' own restitution, sliding and rolling friction;
measured dynamic AoR 26 deg; its parametric sweep found e 0.9, mu_s 0.3, mu_r 0.02.

demcal's drum is built the same way (`drum.build: lab`, frictional end walls and cylinder with
the combination's own friction, the hertz law, Bo = 0) and measured three ways at every
measuring frame: the bed's centre-of-mass angle (`aor`), demcal's surface measure over the
whole depth (`aor_surface`), and Lethe's own measure, re-implemented from its description
(`end_wall_angle`: at 8 points across the drum, x from -R/2 to R/2, the mean height of the 10
highest beads within 3 mm, among the beads within 22.5 mm of an end wall; a line through the
8 means, averaged over the frames). One JSON line per seed, appended to --out:

    export NUMBA_NUM_THREADS=1
    python -m studies.lethe_drum --seeds 3 --out docs/data/lethe_drum.jsonl
    python -m studies.lethe_drum --summary docs/data/lethe_drum.jsonl

The glass beads are not a material file of config/materials: demcal's workflow needs a heap
AoR (the heap is its primary test) and Lethe measured only the drum.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.drum import DrumConfig
from demcal.drum import protocol as drum_protocol
from demcal.materials.config import Material
from demcal.materials.psd import LogNormalPSD
from demcal.parameters import ParameterRanges
from studies.machine import cpu_label

DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "lethe_drum.jsonl"
SOURCE = "chaos-polymtl/lethe examples/dem/3d-rotating-drum-calibration (rotating-drum.prm)"
MEASURED = 26.0
#: Lethe's answer (the same for particle-particle and particle-wall contacts)
LETHE = {"restitution": 0.9, "sliding_friction": 0.3, "rolling_friction": 0.02, "bond_number": 0.0}
DIAMETER, DENSITY, COUNT = 5.95e-3, 1768.0, 6000
#: demcal's drum built as Lethe's: the fill mass of 6,000 beads
DRUM = dict(
    build="lab",
    radius_mm=69.0,
    depth_mm=185.0,
    rpm=2.198 * 60.0 / (2.0 * math.pi),
    fill_mass_g=1e3 * COUNT * DENSITY * math.pi / 6.0 * DIAMETER**3,
    end_walls="frictional",
    drum_wall="frictional",
    contact_law="hertz",
)
#: Lethe's measure: beads within this distance of an end wall, points across, beads per point
END_ZONE, POINTS, HIGHEST, NEAR = 0.0225, 8, 10, 0.003


def glass_beads() -> Material:
    """Lethe's beads as a demcal Material (monodisperse: a log-normal of gsd 1.001)."""
    box = ParameterRanges.from_mapping(
        {
            "restitution": [0.5, 0.95],
            "sliding_friction": [0.1, 0.6],
            "rolling_friction": [0.0, 0.2],
            "bond_number": [0.0, 0.0],
        }
    )
    return Material(
        name="lethe_glass_beads",
        density=DENSITY,
        collision_time=1e-3,  # the linear law's only; the hertz law's step follows Y below
        measured_aor=float("nan"),  # no heap was measured (module docstring)
        psd=LogNormalPSD(DIAMETER, 1.001, "number"),
        attempts={"default": box},
        surrogate_ranges=box,
        path=SOURCE,
        psd_spec={"kind": "lognormal", "median_um": 5950.0, "geometric_std": 1.001},
        elastic={"contact_law": "hertz", "youngs_modulus": 2.4e6, "poisson_ratio": 0.37},
    )


def end_wall_angle(positions: np.ndarray, radius: float, depth: float) -> float:
    """Lethe's measure of one frame (module docstring), degrees."""
    near_wall = np.abs(positions[:, 1]) > 0.5 * depth - END_ZONE
    x, z = positions[near_wall, 0], positions[near_wall, 2]
    points = np.linspace(-0.5 * radius, 0.5 * radius, POINTS)
    heights = []
    for p in points:
        column = np.sort(z[np.abs(x - p) < NEAR])
        heights.append(column[-HIGHEST:].mean() if len(column) else np.nan)
    slope = np.polyfit(points, np.array(heights), 1)[0]
    return abs(math.degrees(math.atan(slope)))


def lethe_row(seed: int, parameters: dict) -> dict:
    frames: list[float] = []
    measure = drum_protocol.aor_surface

    def with_lethe(positions, radii, drum_radius, drum_depth, band):
        frames.append(end_wall_angle(positions, drum_radius, drum_depth))
        return measure(positions, radii, drum_radius, drum_depth, band)

    config = DrumConfig(**DRUM)
    cpu = time.process_time()
    drum_protocol.aor_surface = with_lethe
    try:
        result = drum_protocol.run_drum_test(
            glass_beads(), parameters, seed, config, log=lambda _line: None
        )
    finally:
        drum_protocol.aor_surface = measure
    cpu = time.process_time() - cpu
    # the rotation ends on the last frame of the measuring windows: the aor's own frames
    windows = len(result["aor_windows"])
    used = config.measure_windows * (len(frames) // windows) if windows else 0
    steady_frames = frames[-used:] if result["status"] == "ok" and used else []
    return {
        "seed": seed,
        "parameters": parameters,
        "status": result["status"],
        "reason": result["reason"],
        "aor": result["aor"],
        "aor_surface": result["aor_surface"],
        "end_wall_angle": float(np.mean(steady_frames)) if steady_frames else None,
        "particles": result["particles_inserted"],
        "time_step": result["time_step"],
        "steps": result["steps"],
        "sim_time": result["sim_time"],
        "revolutions": result["revolutions"],
        "cpu_time": cpu,
        "wall_time": result["wall_time"],
        "cpu": cpu_label(),
        "host": platform.node(),
        "time": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "drum": dict(DRUM),
        "source": SOURCE,
    }


def summary(path: str) -> str:
    runs = pd.read_json(path, lines=True)
    ok = runs[runs.status == "ok"]
    rows = []
    for measure in ("aor", "aor_surface", "end_wall_angle"):
        values = ok[measure].dropna()
        rows.append(
            {
                "measure": measure,
                "seeds": len(values),
                "mean (deg)": round(values.mean(), 2),
                "std (deg)": round(values.std(ddof=1), 2) if len(values) > 1 else None,
                "Lethe's measurement (deg)": MEASURED,
            }
        )
    cost = (
        f"{len(ok)} of {len(runs)} runs ok; {ok['particles'].mean():.0f} particles, "
        f"{ok['cpu_time'].mean():.0f} s CPU and {ok['steps'].mean():.0f} steps per run "
        f"({ok['revolutions'].mean():.2f} revolutions) on {runs['cpu'].iloc[0]}"
    )
    return pd.DataFrame(rows).to_markdown(index=False) + "\n\n" + cost


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--out", default=str(DATA))
    parser.add_argument("--summary", metavar="RUNS.jsonl")
    args = parser.parse_args()
    if args.summary:
        print(summary(args.summary))
        return
    out = Path(args.out)
    done = (
        {json.loads(line)["seed"] for line in out.read_text().splitlines()}
        if out.exists()
        else set()
    )
    for seed in range(1, args.seeds + 1):
        if seed in done:
            continue
        row = lethe_row(seed, LETHE)
        print(json.dumps(row), flush=True)
        with out.open("a") as f:
            f.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
