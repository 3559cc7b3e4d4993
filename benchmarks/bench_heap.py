"""Heap-test cost per run: CPU and wall seconds and engine speed against the size factor f.

Runs the heap test (`demcal.heap.run_heap_test`) for each f, parameter set
(`studies.parameter_sets`) and packing seed, one after the other in this process, and prints
per (f, set) the particles inserted and kept, the CPU seconds per run (this process: the cost
on an idle core; the first run of a process includes loading the numba cache), the wall seconds
and the engine's particle-timesteps per wall second. Compare engines by running it once per
source tree (`PYTHONPATH=<tree>/src`), one process at a time. With --out each run is appended
as one JSON line in the row format of the scale study (`studies.scale_study`), so the runs
also join its data. One numba thread:

    NUMBA_NUM_THREADS=1 python -m benchmarks.bench_heap --sizes 8 --seeds 10 --sets A B \\
        --adhesion-mass d50_particle [--out runs.jsonl]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
from pathlib import Path

import pandas as pd

from demcal.materials import load_material
from studies.machine import cpu_label
from studies.parameter_sets import PARAMETER_SETS
from studies.scale_study import heap_row


def cost_table(rows: list[dict]) -> str:
    """Markdown table of the cost per run, one row per (f, set)."""
    runs = pd.DataFrame(rows)
    table = runs.groupby(["size_factor", "set"]).agg(
        runs=("seed", "count"),
        ok=("status", lambda s: int((s == "ok").sum())),
        inserted=("particles_inserted", "mean"),
        kept=("particles_kept", "mean"),
        cpu_s=("cpu_time", "mean"),
        cpu_max_s=("cpu_time", "max"),
        wall_s=("wall_time", "mean"),
        mpts_per_s=("pts_per_s", "mean"),
        load=("load", "mean"),
    )
    table["mpts_per_s"] /= 1e6
    return table.round(2).to_markdown()


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--material", default="config/materials/limestone.yaml")
    parser.add_argument("--sizes", type=float, nargs="+", default=[8.0])
    parser.add_argument("--sets", nargs="+", default=["A", "B"], choices=sorted(PARAMETER_SETS))
    parser.add_argument("--seeds", type=int, default=3, help="packing seeds 1..n per f and set")
    parser.add_argument("--max-wall-time", type=float, default=3600.0)
    parser.add_argument("--max-sim-time", type=float, default=5.0)
    parser.add_argument(
        "--adhesion-mass",
        default="mercurydpm",
        choices=("mercurydpm", "d50_particle"),
        help="what the sets' Bond numbers mean (mercurydpm = 8x d50_particle)",
    )
    parser.add_argument("--out", type=Path, help="append one JSON line per run here")
    args = parser.parse_args(argv)
    material = load_material(args.material)
    print(f"machine: {platform.node()}, cpu {cpu_label()}, {os.cpu_count()} logical CPUs")
    rows = []
    for f in args.sizes:
        for seed in range(1, args.seeds + 1):
            for name in args.sets:
                row = heap_row(material, name, f, seed, args)
                rows.append(row)
                print(json.dumps(row), flush=True)
                if args.out:
                    args.out.parent.mkdir(parents=True, exist_ok=True)
                    with args.out.open("a") as handle:
                        handle.write(json.dumps(row) + "\n")
    print(cost_table(rows))


if __name__ == "__main__":
    main()
