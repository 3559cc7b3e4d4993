"""Drum-test cost per run: CPU and wall seconds and engine speed against the size factor f.

Runs the drum test (`demcal.drum.run_drum_test`, its default protocol unless the options say
otherwise) for each f, parameter set (`studies.parameter_sets`) and packing seed, one after the
other in this process, and prints per (f, set) the particles, the revolutions turned, the CPU
seconds per run without the engine's warm-up (numba compile or cache load, paid once per
process), the wall seconds and the engine's particle-timesteps per wall second. With --out each
run is appended as one JSON line in the row format of the drum seed-noise study
(`studies.drum_noise`; its --summary and --protocols read such files). One numba thread:

    NUMBA_NUM_THREADS=1 python -m benchmarks.bench_drum --sizes 10 --seeds 8 --sets A B \\
        [--out docs/data/drum_default_f10.jsonl]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
from pathlib import Path

import pandas as pd

from demcal.drum import DrumConfig
from demcal.materials import load_material
from studies.drum_noise import drum_row, prepare, summary_table
from studies.machine import cpu_label
from studies.parameter_sets import PARAMETER_SETS


def main(argv=None) -> None:
    defaults = DrumConfig()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--material", default="config/materials/limestone.yaml")
    parser.add_argument("--sizes", type=float, nargs="+", default=[defaults.size_factor])
    parser.add_argument("--sets", nargs="+", default=["A", "B"], choices=sorted(PARAMETER_SETS))
    parser.add_argument("--seeds", type=int, default=3, help="packing seeds 1..n per f and set")
    parser.add_argument("--steady-tolerance", type=float, default=defaults.steady_tolerance)
    parser.add_argument("--measure-windows", type=int, default=defaults.measure_windows)
    parser.add_argument("--max-sim-time", type=float, default=defaults.max_sim_time)
    parser.add_argument("--max-wall-time", type=float, default=3600.0)
    parser.add_argument("--out", type=Path, help="append one JSON line per run here")
    args = parser.parse_args(argv)
    material = load_material(args.material)
    print(f"machine: {platform.node()}, cpu {cpu_label()}, {os.cpu_count()} logical CPUs")
    rows = []
    for f in args.sizes:
        for seed in range(1, args.seeds + 1):
            for name in args.sets:
                row = drum_row(material, name, f, seed, args)
                rows.append(row)
                print(json.dumps(row), flush=True)
                if args.out:
                    args.out.parent.mkdir(parents=True, exist_ok=True)
                    with args.out.open("a") as handle:
                        handle.write(json.dumps(row) + "\n")
    print(summary_table(prepare(pd.DataFrame(rows))))


if __name__ == "__main__":
    main()
