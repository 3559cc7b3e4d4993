"""Fill-height study of the heap test: does a lower fill (fewer grains, cheaper) keep the AoR?

Most grains of a heap test flow off the pedestal: at f = 30, 76-84 % of them
(docs/heap_test.md, "Large heaps"). A lower casing fill (`heap.fill_height`, H in pedestal
radii; the reference protocol's 3) inserts fewer. This study runs, per size factor, packing
seed and parameter set (`studies.parameter_sets`), the heap at each --fill-heights value in turn
(so their CPU times share the machine's load), and appends one JSON line per run to --out
(default docs/data/heap_fill.jsonl; runs already there are skipped). Each row is the scale
study's row (`studies.scale_study.heap_row`: AoR, particles, per-phase cost, the column's and
the heap's top) plus `fill_height`. --summary prints per (f, set, fill height) the seed mean
AoR, its shift from the reference fill with the shift's seed error, the grains inserted and kept,
the particle-timesteps and CPU seconds per run and their ratio to the reference fill's:

    NUMBA_NUM_THREADS=1 python -m studies.heap_fill --sizes 10 --seeds 3 --sets R B \\
        --fill-heights 3 2.5 2.25 4
    python -m studies.heap_fill --summary docs/data/heap_fill.jsonl
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.materials import load_material
from studies.parameter_sets import PARAMETER_SETS
from studies.runs import recorded
from studies.scale_study import add_heap_options, heap_row

DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "heap_fill.jsonl"
REFERENCE_FILL = 3.0


def run(args) -> None:
    out = Path(args.out)
    done = recorded(out, {"fill_height": REFERENCE_FILL})
    material = load_material(args.material)
    for f in args.sizes:
        for seed in range(1, args.seeds + 1):
            for name in args.sets:
                for fill in args.fill_heights:
                    if (f, name, seed, fill) in done:
                        continue
                    row = heap_row(material, name, f, seed, args, utc=True, fill_height=fill)
                    with out.open("a") as handle:
                        handle.write(json.dumps(row) + "\n")
                    print(json.dumps(row), flush=True)


def steps(row: pd.Series) -> float:
    return float(sum(phase["particle_steps"] for phase in row["phase_cost"].values()))


def summary_table(path: str | Path) -> pd.DataFrame:
    """Per (f, set, fill height): seeds, AoR mean and std, shift from the reference fill with its
    seed error, grains inserted and kept, particle-timesteps (1e9) and CPU s per run, and both
    costs as a ratio to the reference fill's runs of the same seeds."""
    runs = pd.read_json(path, lines=True)
    ok = runs[runs.status == "ok"].copy()
    ok["gsteps"] = ok.apply(steps, axis=1) / 1e9
    rows = []
    for (f, name), part in ok.groupby(["size_factor", "set"]):
        ref = part[part.fill_height == REFERENCE_FILL].set_index("seed")
        for fill, variant in part.groupby("fill_height"):
            var = variant.set_index("seed")
            shared = var.index.intersection(ref.index)
            shift = var.loc[shared, "aor"] - ref.loc[shared, "aor"]
            n_var, n_ref = len(var), len(ref)
            shift_se = np.sqrt(var.aor.var() / n_var + ref.aor.var() / n_ref) if n_ref else None
            rows.append(
                {
                    "f": f,
                    "set": name,
                    "fill_height": fill,
                    "seeds": n_var,
                    "aor_mean": var.aor.mean(),
                    "aor_std": var.aor.std(),
                    "shift": var.aor.mean() - ref.aor.mean() if n_ref else None,
                    "shift_se": shift_se,
                    "paired_shift_min": shift.min() if len(shared) else None,
                    "paired_shift_max": shift.max() if len(shared) else None,
                    "inserted": var.particles_inserted.mean(),
                    "kept": var.particles_kept.mean(),
                    "column_top_per_R": (var.column_top / var.pedestal_radius).mean(),
                    "heap_top_per_R": (var.heap_top / var.pedestal_radius).mean(),
                    "gsteps": var.gsteps.mean(),
                    "cpu_s": var.cpu_time.mean(),
                    "gsteps_ratio": (var.loc[shared, "gsteps"] / ref.loc[shared, "gsteps"]).mean()
                    if len(shared)
                    else None,
                    "cpu_ratio": (var.loc[shared, "cpu_time"] / ref.loc[shared, "cpu_time"]).mean()
                    if len(shared)
                    else None,
                }
            )
    return pd.DataFrame(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--material", default="config/materials/limestone.yaml")
    parser.add_argument("--sizes", type=float, nargs="+", default=[10])
    parser.add_argument("--sets", nargs="+", default=["R", "B"], choices=sorted(PARAMETER_SETS))
    parser.add_argument("--seeds", type=int, default=3, help="packing seeds 1..n")
    parser.add_argument(
        "--fill-heights", type=float, nargs="+", default=[REFERENCE_FILL, 2.5, 2.25, 4.0]
    )
    add_heap_options(parser)
    parser.add_argument("--out", default=str(DATA), help="append one JSON line per run here")
    parser.add_argument("--summary", metavar="RUNS.jsonl", help="print the table of a run file")
    args = parser.parse_args()
    if args.summary:
        print(summary_table(args.summary).round(3).to_markdown(index=False))
    else:
        run(args)


if __name__ == "__main__":
    main()
