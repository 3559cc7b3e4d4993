"""Heap-test cost and seed spread against the size factor f (results in docs/heap_test.md).

For each f (smallest first) and each parameter set, run the heap test for several packing seeds
and append one JSON line per run to --out, so a partial run leaves a usable table. --summary
turns such a file into the Markdown table of the docs. Run in the background, one thread:

    NUMBA_NUM_THREADS=1 nohup python benchmarks/bench_heap.py --sizes 6 8 10 12 15 \
        --seed-counts 5 5 3 2 1 --sets A --out results/bench_heap/runs_A.jsonl \
        > results/bench_heap/log_A.txt 2>&1 &      # and the same with B, in parallel
    python benchmarks/bench_heap.py --summary results/bench_heap/runs*.jsonl
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import pandas as pd

from demcal.heap import HeapConfig, run_heap_test
from demcal.materials import load_material

PARAMETER_SETS = {
    "A": {"restitution": 0.5, "sliding_friction": 0.5, "rolling_friction": 0.1, "bond_number": 0.0},
    "B": {"restitution": 0.7, "sliding_friction": 0.2, "rolling_friction": 0.3, "bond_number": 0.2},
}


def run(args) -> None:
    material = load_material(args.material)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    done = set()
    if out.exists():  # resume: skip runs already recorded
        for line in out.read_text().splitlines():
            row = json.loads(line)
            done.add((row["size_factor"], row["set"], row["seed"]))
    counts = args.seed_counts or [args.seeds] * len(args.sizes)
    if len(counts) != len(args.sizes):
        raise SystemExit("--seed-counts needs one count per --sizes entry")
    for f, seeds in zip(args.sizes, counts, strict=True):
        for seed in range(1, seeds + 1):
            for name in args.sets:
                if (f, name, seed) in done:
                    continue
                config = HeapConfig(size_factor=f, max_wall_time=args.max_wall_time)
                cpu = time.process_time()
                result = run_heap_test(
                    material, PARAMETER_SETS[name], seed, config, log=lambda _line: None
                )
                row = {
                    "size_factor": f,
                    "set": name,
                    "seed": seed,
                    "status": result["status"],
                    "reason": result["reason"],
                    "aor": result["aor"],
                    "aor_first": result["aor_first"],
                    "aor_profile": result["aor_profile"],
                    "particles_inserted": result["particles_inserted"],
                    "particles_kept": result["particles_kept"],
                    "sim_time": result["sim_time"]["total"],
                    "wall_time": result["wall_time"],
                    # CPU seconds of this process: what the run costs on an idle core.
                    "cpu_time": time.process_time() - cpu,
                    "pts_per_s": result["particle_timesteps_per_second"],
                    "load": os.getloadavg()[0],
                    "time": time.strftime("%Y-%m-%d %H:%M:%S"),
                }
                with out.open("a") as handle:
                    handle.write(json.dumps(row) + "\n")
                print(json.dumps(row), flush=True)


def summary(paths: list[str]) -> str:
    runs = pd.concat([pd.read_json(p, lines=True) for p in paths], ignore_index=True)
    if "cpu_time" not in runs:
        runs["cpu_time"] = float("nan")
    ok = runs[runs.status == "ok"]
    table = ok.groupby(["size_factor", "set"]).agg(
        seeds=("seed", "count"),
        inserted=("particles_inserted", "mean"),
        kept=("particles_kept", "mean"),
        wall_s=("wall_time", "mean"),
        cpu_s=("cpu_time", "mean"),
        sim_s=("sim_time", "mean"),
        aor_mean=("aor", "mean"),
        aor_std=("aor", "std"),
        aor_first_mean=("aor_first", "mean"),
        profile_mean=("aor_profile", "mean"),
        profile_std=("aor_profile", "std"),
        mpts_per_s=("pts_per_s", "mean"),
        load=("load", "mean"),
    )
    table["mpts_per_s"] /= 1e6
    failed = runs[runs.status != "ok"]
    text = table.round(2).to_markdown()
    if len(failed):
        text += "\n\nFailed runs:\n\n" + failed[
            ["size_factor", "set", "seed", "status", "reason"]
        ].to_markdown(index=False)
    return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--material", default="config/materials/limestone.yaml")
    parser.add_argument("--sizes", type=float, nargs="+", default=[6, 8, 10, 12, 15])
    parser.add_argument(
        "--sets", nargs="+", default=sorted(PARAMETER_SETS), choices=sorted(PARAMETER_SETS)
    )
    parser.add_argument("--seeds", type=int, default=5, help="seeds per f")
    parser.add_argument(
        "--seed-counts",
        type=int,
        nargs="+",
        help="seeds for each entry of --sizes (instead of --seeds)",
    )
    parser.add_argument("--max-wall-time", type=float, default=3600.0)
    parser.add_argument("--out", default="results/bench_heap/runs.jsonl")
    parser.add_argument(
        "--summary", metavar="RUNS.jsonl", nargs="+", help="print the table of run files"
    )
    args = parser.parse_args()
    if args.summary:
        print(f"machine: {platform.node()} {platform.processor()} {os.cpu_count()} cpus")
        print(summary(args.summary))
    else:
        run(args)


if __name__ == "__main__":
    main()
