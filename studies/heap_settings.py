"""Heap-protocol variants: does a cheaper setting (lower fill, longer time step, ...) keep the AoR?

Issue 31, item 5: every protocol change that makes a heap test cheaper must move the AoR by
less than its seed noise. This study runs, per size factor, packing seed and parameter set
(`studies.parameter_sets`), the heap under each --variants entry in turn (so their CPU times
share the machine's load), and appends one JSON line per run to --out (runs already there are
skipped). A variant is `reference` (every heap setting at its schema default) or comma-joined
`setting=value` pairs of `HeapConfig` fields, e.g. `fill_height=2.5` or
`dt_fraction=0.1,rest_ratio=0.02`. Each row is the scale study's row
(`studies.scale_study.heap_row`: AoR, particles, per-phase cost, the column's and the heap's
top) plus the varied settings. --summary reads one or more run files (rows without a varied
setting are at its default, so the scale study's files supply reference runs) and prints per
(f, set, variant) the seed mean AoR, its shift from the reference runs with the shift's seed
error and its range over shared seeds, the grains inserted and kept, and the
particle-timesteps and CPU seconds per run with their ratio to the reference's:

    NUMBA_NUM_THREADS=1 python -m studies.heap_settings --sizes 10 --seeds 3 --sets R B \\
        --variants reference fill_height=2.5 fill_height=2.25 fill_height=4 \\
        --out docs/data/heap_fill.jsonl
    python -m studies.heap_settings --summary docs/data/heap_fill.jsonl
"""

from __future__ import annotations

import argparse
import json
from dataclasses import fields
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.heap import HeapConfig
from demcal.materials import load_material
from studies.parameter_sets import PARAMETER_SETS
from studies.runs import recorded
from studies.scale_study import add_heap_options, heap_row

REFERENCE = "reference"
#: the settings a variant may change: what the protocol computes, not how a run is limited
VARIED = ("fill_height", "solid_fraction", "dt_fraction", "rest_ratio", "check_interval")
DEFAULTS = {field.name: getattr(HeapConfig(), field.name) for field in fields(HeapConfig)}


def parse_variant(text: str) -> dict:
    """`reference` -> {}; "dt_fraction=0.1,rest_ratio=0.02" -> {"dt_fraction": 0.1, ...}."""
    if text == REFERENCE:
        return {}
    settings = {}
    for part in text.split(","):
        key, _, value = part.partition("=")
        if key not in VARIED or not value:
            raise SystemExit(f"--variants: {part!r} is not setting=value with setting in {VARIED}")
        settings[key] = type(DEFAULTS[key])(value)  # 500 -> int, 0.1 -> float
    return settings


def variant_of(row: dict | pd.Series) -> str:
    """The label of a row's variant: its settings that differ from the defaults, or reference."""
    changed = [
        f"{key}={row[key]:g}"
        for key in VARIED
        if key in row and pd.notna(row[key]) and row[key] != DEFAULTS[key]
    ]
    return ",".join(changed) or REFERENCE


def run(args) -> None:
    out = Path(args.out)
    variants = [parse_variant(text) for text in args.variants]
    # resume: skip runs already recorded (a row without a setting ran at its default)
    done = recorded(out, {key: DEFAULTS[key] for key in VARIED})
    material = load_material(args.material)
    for f in args.sizes:
        for seed in range(1, args.seeds + 1):
            for name in args.sets:
                for settings in variants:
                    values = {**DEFAULTS, **settings}
                    if (f, name, seed, *(values[key] for key in VARIED)) in done:
                        continue
                    row = heap_row(material, name, f, seed, args, utc=True, **settings)
                    with out.open("a") as handle:
                        handle.write(json.dumps(row) + "\n")
                    print(json.dumps(row), flush=True)


def steps(row: pd.Series) -> float:
    """A run's particle-timesteps (NaN for a row of a file that predates `phase_cost`)."""
    cost = row.get("phase_cost")
    if not isinstance(cost, dict):
        return float("nan")
    return float(sum(phase["particle_steps"] for phase in cost.values()))


def summary_table(paths: list[str | Path]) -> pd.DataFrame:
    """Per (f, set, variant): seeds, AoR mean and std, shift from the reference runs with its
    seed error and its range over shared seeds, grains inserted and kept, particle-timesteps
    (1e9) and CPU s per run, and both costs as a ratio to the reference runs of the same seeds
    (of the same file: a ratio across files would compare different machines or loads). A
    (f, set) with reference runs only is left out."""
    runs = pd.concat(
        [pd.read_json(p, lines=True).assign(file=str(p)) for p in paths], ignore_index=True
    )
    ok = runs[runs.status == "ok"].copy()
    ok["variant"] = ok.apply(variant_of, axis=1)
    ok["gsteps"] = ok.apply(steps, axis=1) / 1e9
    rows = []
    for (f, name), part in ok.groupby(["size_factor", "set"]):
        if (part.variant == REFERENCE).all():
            continue  # a reference file's other runs: nothing to compare
        reference = part[part.variant == REFERENCE]
        ref = reference.groupby("seed").aor.mean()
        for variant, runs_of in part.groupby("variant", sort=False):
            var = runs_of.groupby("seed").aor.mean()
            shared = var.index.intersection(ref.index)
            paired = var.loc[shared] - ref.loc[shared]
            same_file = runs_of.merge(reference, on=["seed", "file"], suffixes=("", "_ref"))
            rows.append(
                {
                    "f": f,
                    "set": name,
                    "variant": variant,
                    "seeds": len(var),
                    "aor_mean": var.mean(),
                    "aor_std": var.std(),
                    "shift": var.mean() - ref.mean() if len(ref) else None,
                    "shift_se": np.sqrt(var.var() / len(var) + ref.var() / len(ref))
                    if len(ref) > 1 and len(var) > 1 and variant != REFERENCE
                    else None,
                    "paired_shift_min": paired.min() if len(shared) else None,
                    "paired_shift_max": paired.max() if len(shared) else None,
                    "inserted": runs_of.particles_inserted.mean(),
                    "kept": runs_of.particles_kept.mean(),
                    "gsteps": runs_of.gsteps.mean(),
                    "cpu_s": runs_of.cpu_time.mean(),
                    "gsteps_ratio": (same_file.gsteps / same_file.gsteps_ref).mean(),
                    "cpu_ratio": (same_file.cpu_time / same_file.cpu_time_ref).mean(),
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
        "--variants", nargs="+", default=[REFERENCE], help="reference or setting=value[,...]"
    )
    add_heap_options(parser)
    parser.add_argument("--out", help="append one JSON line per run here")
    parser.add_argument(
        "--summary", nargs="+", metavar="RUNS.jsonl", help="print the table of run files"
    )
    args = parser.parse_args()
    if args.summary:
        print(summary_table(args.summary).round(3).to_markdown(index=False))
    elif args.out:
        run(args)
    else:
        parser.error("give --out (to run) or --summary")


if __name__ == "__main__":
    main()
