"""How deep do grains overlap in a heap test, by phase, size factor and restitution?

A heap run stops as `unstable` when an overlap passes `max_overlap_fraction` of the smaller
radius. At f = 30 every such stop of the f = 30 twins and rerun checks came in the fill, at
t = 0.034-0.037 s, when the falling column lands, with overlaps of 0.500-0.519. This study runs
heaps with each phase's peak overlap recorded (`phase_cost.<phase>.peak_overlap`) under a
threshold (--max-overlap-fraction) high enough that they run through, and tabulates the peaks
against f and e with the AoR each run ends with.

Cases are the named sets of `studies.parameter_sets` (--sets, packing seeds 1..--seeds) and the
rows of --cases (a CSV: name, restitution, sliding_friction, rolling_friction, bond_number,
seed; docs/data/overlap_cases.csv holds the combinations that stopped at f = 30). Each run is
`demcal heap` (the workflow's command), so its result file lands in --runs as
<case>_f<f>_seed<seed>.json and a finished one is not run again:

    python -m studies.overlap_peaks run --sizes 8 15 --sets A B C R --seeds 2 \\
        --cases docs/data/overlap_cases.csv --max-overlap-fraction 0.75 --runs RUNS --jobs 2
    python -m studies.overlap_peaks summary --runs RUNS --json docs/data/overlap_peaks.json
"""

from __future__ import annotations

import argparse
import json
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pandas as pd

from studies.machine import cpu_label
from studies.parameter_sets import PARAMETER_SETS

REPO = Path(__file__).resolve().parents[1]
MATERIAL = REPO / "config" / "materials" / "limestone.yaml"
PARAMETERS = ("restitution", "sliding_friction", "rolling_friction", "bond_number")
PHASES = ("fill", "settle", "measure")


def cases(args) -> list[tuple[str, dict, int]]:
    """(name, parameters, seed) of every requested case."""
    chosen = [
        (name, PARAMETER_SETS[name], seed)
        for name in args.sets
        for seed in range(1, args.seeds + 1)
    ]
    if args.cases:
        for row in pd.read_csv(args.cases).to_dict("records"):
            chosen.append((row["name"], {p: float(row[p]) for p in PARAMETERS}, int(row["seed"])))
    return chosen


def heap_command(name, parameters, seed, f, args) -> tuple[Path, list[str]]:
    out = Path(args.runs) / f"{name}_f{f:g}_seed{seed}.json"
    command = [args.demcal, "heap", "--material", str(args.material)]
    for key in PARAMETERS:
        command += [f"--{key.replace('_', '-')}", repr(parameters[key])]
    command += [
        "--seed", str(seed), "--size-factor", f"{f:g}",
        "--max-overlap-fraction", str(args.max_overlap_fraction),
        "--max-wall-time", str(args.max_wall_time), "--quiet", "--out", str(out),
    ]  # fmt: skip
    if args.cache_dir:
        command += ["--cache-dir", str(args.cache_dir)]
    return out, command


def run(args) -> None:
    Path(args.runs).mkdir(parents=True, exist_ok=True)
    todo = []
    for f in args.sizes:
        for name, parameters, seed in cases(args):
            out, command = heap_command(name, parameters, seed, f, args)
            if not out.exists():
                todo.append(command)
    print(f"{len(todo)} heap runs to do", flush=True)
    with ThreadPoolExecutor(args.jobs) as pool:
        for done in pool.map(lambda c: subprocess.run(c, check=True), todo):
            print(" ".join(done.args[-1:]), flush=True)


def table(runs: Path) -> pd.DataFrame:
    """One row per result file: case, f, seed, e, status, the phases' peak overlaps, AoR (primary
    and surface fit), particles kept and CPU seconds."""
    rows = []
    for path in sorted(runs.glob("*_f*_seed*.json")):
        result = json.loads(path.read_text())
        name = path.stem.rsplit("_f", 1)[0]
        cost = result.get("phase_cost") or {}
        rows.append(
            {
                "case": name,
                "f": result["heap_config"]["size_factor"],
                "seed": result["seed"],
                **{p: result["parameters"][p] for p in PARAMETERS},
                "status": result["status"],
                "reason": result["reason"],
                "max_overlap_fraction": result["heap_config"]["max_overlap_fraction"],
                **{f"peak_{p}": cost.get(p, {}).get("peak_overlap") for p in PHASES},
                "aor": result["aor"],
                "aor_profile": result["aor_profile"],
                "particles_kept": result["particles_kept"],
                "cpu_time": result.get("cpu_time"),
            }
        )
    return pd.DataFrame(rows).sort_values(["restitution", "case", "f", "seed"])


def summary(args) -> None:
    runs = table(Path(args.runs))
    shown = runs.drop(columns=["reason", "sliding_friction", "rolling_friction", "bond_number"])
    print(shown.round(3).to_markdown(index=False))
    if args.json:
        data = {
            "command": "python -m studies.overlap_peaks summary --runs RUNS --json "
            + str(Path(args.json)),
            "cpu": cpu_label(),
            "material": str(Path(args.material).relative_to(REPO)),
            "runs": runs.to_dict("records"),
        }
        Path(args.json).write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=("run", "summary"))
    parser.add_argument("--runs", type=Path, required=True, help="folder of the result files")
    parser.add_argument("--material", type=Path, default=MATERIAL)
    parser.add_argument("--sizes", type=float, nargs="+", default=[8.0, 15.0])
    parser.add_argument("--sets", nargs="*", default=[], choices=sorted(PARAMETER_SETS))
    parser.add_argument("--seeds", type=int, default=1, help="packing seeds 1..N of the sets")
    parser.add_argument("--cases", type=Path, help="CSV of further cases (with their seeds)")
    parser.add_argument("--max-overlap-fraction", type=float, default=0.75)
    parser.add_argument("--max-wall-time", type=float, default=9000.0)
    parser.add_argument("--cache-dir", type=Path)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--demcal", default="demcal", help="the demcal command to run")
    parser.add_argument("--json", type=Path, help="write the table here (summary)")
    args = parser.parse_args(argv)
    (run if args.mode == "run" else summary)(args)


if __name__ == "__main__":
    main()
