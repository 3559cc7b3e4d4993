"""Drum-test cost and seed noise of the dynamic AoR against the size factor f (docs/drum_test.md).

Run by hand, not in the tests. For each f and parameter set (those of bench_heap.py), run the
drum test for several packing seeds and append one JSON line per run to --out (a partial run
leaves a usable table); --summary turns such files into the Markdown table of the docs. One
numba thread; at f = 15 (MercuryDPM's drum) a run takes minutes:

    NUMBA_NUM_THREADS=1 python benchmarks/bench_drum.py --sizes 6 --seeds 2 --sets A \
        --out results/bench_drum/runs.jsonl
    python benchmarks/bench_drum.py --summary results/bench_drum/runs.jsonl
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_heap import PARAMETER_SETS  # noqa: E402

from demcal.drum import DrumConfig, run_drum_test  # noqa: E402
from demcal.materials import load_material  # noqa: E402


def run(args) -> None:
    material = load_material(args.material)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    done = set()
    if out.exists():  # resume: skip runs already recorded
        for line in out.read_text().splitlines():
            row = json.loads(line)
            done.add((row["size_factor"], row["set"], row["seed"]))
    for f in args.sizes:
        for seed in range(1, args.seeds + 1):
            for name in args.sets:
                if (f, name, seed) in done:
                    continue
                config = DrumConfig(
                    size_factor=f,
                    steady_tolerance=args.steady_tolerance,
                    max_sim_time=args.max_sim_time,
                    max_wall_time=args.max_wall_time,
                )
                cpu = time.process_time()
                result = run_drum_test(
                    material, PARAMETER_SETS[name], seed, config, log=lambda _line: None
                )
                row = {
                    "size_factor": f,
                    "set": name,
                    "seed": seed,
                    "parameters": PARAMETER_SETS[name],
                    "steady_tolerance": args.steady_tolerance,
                    "status": result["status"],
                    "reason": result["reason"],
                    "aor": result["aor"],
                    "aor_std": result["aor_std"],
                    "aor_profile": result["aor_profile"],
                    "particles": result["particles_inserted"],
                    "drum_radius": result["geometry"]["drum_radius"],
                    "revolutions": result["revolutions"],
                    "sim_time": result["sim_time"]["total"],
                    "wall_time": result["wall_time"],
                    "cpu_time": time.process_time() - cpu,  # the cost on an idle core
                    "pts_per_s": result["particle_timesteps_per_second"],
                    "load": os.getloadavg()[0],
                    "time": time.strftime("%Y-%m-%d %H:%M:%S"),
                }
                with out.open("a") as handle:
                    handle.write(json.dumps(row) + "\n")
                print(json.dumps(row), flush=True)


def summary(paths: list[str]) -> str:
    runs = pd.concat([pd.read_json(p, lines=True) for p in paths], ignore_index=True)
    ok = runs[runs.status == "ok"]
    table = ok.groupby(["size_factor", "set"]).agg(
        seeds=("seed", "count"),
        particles=("particles", "mean"),
        R_mm=("drum_radius", "mean"),
        aor_mean=("aor", "mean"),
        aor_seed_std=("aor", "std"),
        aor_window_std=("aor_std", "mean"),
        profile_mean=("aor_profile", "mean"),
        profile_seed_std=("aor_profile", "std"),
        revolutions=("revolutions", "mean"),
        sim_s=("sim_time", "mean"),
        cpu_s=("cpu_time", "mean"),
        wall_s=("wall_time", "mean"),
        mpts_per_s=("pts_per_s", "mean"),
        load=("load", "mean"),
    )
    table["R_mm"] *= 1e3
    table["mpts_per_s"] /= 1e6
    text = table.round(2).to_markdown()
    failed = runs[runs.status != "ok"]
    if len(failed):
        text += "\n\nFailed runs:\n\n" + failed[
            ["size_factor", "set", "seed", "status", "reason"]
        ].to_markdown(index=False)
    return text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--material", default="config/materials/limestone.yaml")
    parser.add_argument("--sizes", type=float, nargs="+", default=[6.0, 8.0])
    parser.add_argument("--seeds", type=int, default=3, help="seeds per f and set")
    parser.add_argument("--sets", nargs="+", default=["A", "B"], choices=sorted(PARAMETER_SETS))
    parser.add_argument("--steady-tolerance", type=float, default=DrumConfig().steady_tolerance)
    parser.add_argument("--max-sim-time", type=float, default=DrumConfig().max_sim_time)
    parser.add_argument("--max-wall-time", type=float, default=3600.0)
    parser.add_argument("--out", default="results/bench_drum/runs.jsonl")
    parser.add_argument("--summary", nargs="+", metavar="RUNS.jsonl", help="print the table")
    args = parser.parse_args()
    if args.summary:
        print(summary(args.summary))
    else:
        run(args)


if __name__ == "__main__":
    main()
