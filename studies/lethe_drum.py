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
    python -m studies.lethe_drum --seeds 2 --variants dt_1e-5 frictionless_end_walls \\
        steadier no_rolling_friction --out docs/data/lethe_drum.jsonl
    python -m studies.lethe_drum --summary docs/data/lethe_drum.jsonl

The glass beads are config/materials/lethe_glass_beads.yaml. It has no heap measurement, so
the workflow (whose primary test is the heap) does not take it; studies.lethe_calibration
calibrates it on this drum.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import platform
import time
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.drum import DrumConfig
from demcal.drum import protocol as drum_protocol
from demcal.materials import Material, load_material
from studies.machine import cpu_label

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data" / "lethe_drum.jsonl"
MATERIAL = ROOT / "config" / "materials" / "lethe_glass_beads.yaml"
SOURCE = "chaos-polymtl/lethe examples/dem/3d-rotating-drum-calibration (rotating-drum.prm)"
#: Lethe's answer (the same for particle-particle and particle-wall contacts)
LETHE = {"restitution": 0.9, "sliding_friction": 0.3, "rolling_friction": 0.02, "bond_number": 0.0}
COUNT = 6000
_BEADS = load_material(MATERIAL, measured=("drum_aor",))
MEASURED = _BEADS.measurements[0].value  # Lethe's 26 deg
#: demcal's drum built as Lethe's: the fill mass of 6,000 beads
DRUM = dict(
    build="lab",
    radius_mm=69.0,
    depth_mm=185.0,
    rpm=2.198 * 60.0 / (2.0 * math.pi),
    fill_mass_g=1e3 * COUNT * _BEADS.particle_mass(_BEADS.psd.median),
    end_walls="frictional",
    drum_wall="frictional",
    contact_law="hertz",
)
#: What differs from Lethe's set-up, one change at a time (variant -> (drum changes, parameter
#: changes)): its time step (1e-5 s, ours 0.05 of the Hertz contact time at 0.5 m/s), its walls
#: (frictional end walls; here MercuryDPM's frictionless ones), a longer and stricter
#: steadiness test (Lethe measures over its last second, 1.4-1.75 revolutions), and the
#: rolling resistance (its constant_resistance torque, ours LIGGGHTS' epsd2: off here).
VARIANTS = {
    "lethe": ({}, {}),
    "dt_1e-5": ({"dt_fraction": 0.05 * 1e-5 / 5.24027908991385e-05}, {}),
    "frictionless_end_walls": ({"end_walls": "frictionless"}, {}),
    "steadier": ({"steady_tolerance": 0.5, "measure_windows": 10}, {}),
    "no_rolling_friction": ({}, {"rolling_friction": 0.0}),
}
#: Lethe's measure: beads within this distance of an end wall, points across, beads per point
END_ZONE, POINTS, HIGHEST, NEAR = 0.0225, 8, 10, 0.003


def glass_beads() -> Material:
    """Lethe's beads, config/materials/lethe_glass_beads.yaml (drum-only: no heap measured)."""
    return _BEADS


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


def lethe_row(seed: int, variant: str, parameters: dict | None = None) -> dict:
    """One drum run of Lethe's set-up (`variant`'s changes applied) at Lethe's answer, or at
    `parameters` (a calibration's combination; the variant's parameter changes still apply)."""
    frames: list[float] = []
    measure = drum_protocol.aor_surface

    def with_lethe(positions, radii, drum_radius, drum_depth, band):
        frames.append(end_wall_angle(positions, drum_radius, drum_depth))
        return measure(positions, radii, drum_radius, drum_depth, band)

    drum_changes, parameter_changes = VARIANTS[variant]
    config = DrumConfig(**{**DRUM, **drum_changes})
    parameters = {**LETHE, **(parameters or {}), **parameter_changes}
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
        "variant": variant,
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
        "drum": {**DRUM, **drum_changes},
        "source": SOURCE,
    }


def _mean_std(values: pd.Series) -> str:
    values = values.dropna()
    if len(values) < 2:
        return f"{values.mean():.2f}" if len(values) else "-"
    return f"{values.mean():.2f} +- {values.std(ddof=1):.2f}"


def summary(path: str) -> str:
    """One row per variant: seeds, the three measures (mean +- std over seeds), the cost."""
    runs = pd.read_json(path, lines=True)
    # rows written before the variants existed are Lethe's own set-up
    runs["variant"] = runs["variant"].fillna("lethe") if "variant" in runs else "lethe"
    rows = []
    for variant in VARIANTS:
        part = runs[runs.variant == variant]
        ok = part[part.status == "ok"]
        if part.empty:
            continue
        rows.append(
            {
                "variant": variant,
                "seeds (ok / run)": f"{len(ok)} / {len(part)}",
                "centre of mass (deg)": _mean_std(ok["aor"]),
                "surface, whole depth (deg)": _mean_std(ok["aor_surface"]),
                "Lethe's end-wall measure (deg)": _mean_std(ok["end_wall_angle"]),
                "revolutions": round(ok["revolutions"].mean(), 2),
                "CPU s": round(ok["cpu_time"].mean()),
            }
        )
    cost = (
        f"Lethe's measurement: {MEASURED:g} deg. {runs['particles'].iloc[0]} particles; "
        f"CPU: {runs['cpu'].iloc[0]}."
    )
    return pd.DataFrame(rows).to_markdown(index=False) + "\n\n" + cost


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--variants", nargs="+", default=["lethe"], choices=sorted(VARIANTS))
    parser.add_argument("--out", default=str(DATA))
    parser.add_argument("--summary", metavar="RUNS.jsonl")
    args = parser.parse_args()
    if args.summary:
        print(summary(args.summary))
        return
    out = Path(args.out)
    lines = out.read_text().splitlines() if out.exists() else []
    done = {(row.get("variant", "lethe"), row["seed"]) for row in map(json.loads, lines)}
    for variant, seed in itertools.product(args.variants, range(1, args.seeds + 1)):
        if (variant, seed) in done:
            continue
        row = lethe_row(seed, variant)
        print(json.dumps(row), flush=True)
        with out.open("a") as f:
            f.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
