"""The drum's surface measure beside its centre-of-mass angle, and the surface band's effect
(docs/drum_test.md, "Surface measure").

For each parameter set (`studies.parameter_sets`) and packing seed it runs the drum test at size
factor f with the drum's defaults otherwise, and records, beside the run's `aor`, `aor_profile`
and `aor_surface`, the surface measure over the same measuring frames at each band of --bands
(the protocol's `aor_surface` is wrapped so that every frame it measures is measured at those
bands too; the simulation is the same). One JSON line per run, appended to --out (runs already
there are skipped); --summary prints the Markdown table of the docs:

    export NUMBA_NUM_THREADS=1
    python -m studies.drum_surface --sets A B C E --seeds 2 --size 10
    python -m studies.drum_surface --summary docs/data/drum_surface.jsonl
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.drum import DrumConfig
from demcal.drum import protocol as drum_protocol
from demcal.materials import load_material
from studies.parameter_sets import PARAMETER_SETS

DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "drum_surface.jsonl"
MATERIAL = Path(__file__).resolve().parents[1] / "config" / "materials" / "limestone.yaml"


def drum_row(material, name: str, f: float, seed: int, bands: list[float]) -> dict:
    """One drum run of set `name` at size factor f, seed `seed`: its JSON row, with
    `aor_surface_bands` {band: mean over the measuring frames with a surface} and
    `surface_frames` {band: frames with a surface, of the measuring frames}."""
    frames: list[dict[float, float]] = []
    measure = drum_protocol.aor_surface

    def every_band(positions, radii, drum_radius, drum_depth, band):
        frames.append(
            {b: measure(positions, radii, drum_radius, drum_depth, b).angle for b in bands}
        )
        return measure(positions, radii, drum_radius, drum_depth, band)

    config = DrumConfig(size_factor=f)
    cpu = time.process_time()
    drum_protocol.aor_surface = every_band
    try:
        result = drum_protocol.run_drum_test(
            material, PARAMETER_SETS[name], seed, config, log=lambda _line: None
        )
    finally:
        drum_protocol.aor_surface = measure
    row = {
        "size_factor": f,
        "set": name,
        "seed": seed,
        "status": result["status"],
        "reason": result["reason"],
        **{k: result[k] for k in ("aor", "aor_std", "aor_profile")},
        **{k: result[k] for k in ("aor_surface", "aor_surface_std", "aor_surface_reason")},
    }
    if result["status"] == "ok":
        # the measuring frames: the protocol's window and steady index, from its result
        dt = result["time_step"] * config.check_interval
        period = 2.0 * math.pi / result["geometry"]["angular_velocity"]
        window = max(2, math.ceil(config.steady_window * period / dt))
        steady = round(result["steady_time"] / (window * dt))
        used = frames[steady * window : (steady + config.measure_windows) * window]
        angles = {b: np.array([frame[b] for frame in used]) for b in bands}
        row["aor_surface_bands"] = {
            str(b): float(np.nanmean(a)) if np.isfinite(a).any() else None
            for b, a in angles.items()
        }
        row["surface_frames"] = {
            str(b): [int(np.isfinite(a).sum()), len(a)] for b, a in angles.items()
        }
    row["cpu_time"] = time.process_time() - cpu
    row["time"] = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())
    return row


def run(args) -> None:
    out = Path(args.out)
    done = set()
    if out.exists():
        done = {(r["size_factor"], r["set"], r["seed"]) for r in map(json.loads, out.open())}
    material = load_material(MATERIAL)
    out.parent.mkdir(parents=True, exist_ok=True)
    for name in args.sets:
        for seed in range(1, args.seeds + 1):
            if (args.size, name, seed) in done:
                continue
            row = drum_row(material, name, args.size, seed, args.bands)
            print(json.dumps(row), flush=True)
            with out.open("a") as handle:
                handle.write(json.dumps(row) + "\n")


def summary(path: str) -> str:
    """Per run: the three measures, the surface minus the centre-of-mass angle, and the surface
    measure at each recorded band."""
    runs = pd.read_json(path, lines=True)
    ok = runs[runs.status == "ok"].copy()
    ok["surface_minus_com"] = ok["aor_surface"] - ok["aor"]
    bands = sorted({b for row in ok["aor_surface_bands"] for b in row}, key=float)
    for b in bands:
        ok[f"band {b}"] = [row.get(b) for row in ok["aor_surface_bands"]]
    columns = ["size_factor", "set", "seed", "aor", "aor_std", "aor_profile", "aor_surface"]
    columns += ["aor_surface_std", "surface_minus_com", *(f"band {b}" for b in bands)]
    return ok[columns].round(2).to_markdown(index=False)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sets", nargs="+", default=["A", "B"], choices=sorted(PARAMETER_SETS))
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--size", type=float, default=DrumConfig().size_factor)
    parser.add_argument("--bands", type=float, nargs="+", default=[0.3, 0.5, 0.7])
    parser.add_argument("--out", default=str(DATA))
    parser.add_argument("--summary", metavar="FILE.jsonl")
    args = parser.parse_args(argv)
    if args.summary:
        print(summary(args.summary))
    else:
        run(args)


if __name__ == "__main__":
    main()
