"""The target-scale model against direct large heaps: predicted and measured AoR at f = 30.

For each store (a finished default run's results/<material>) the heap term of the posterior
with heap.target_scale = --scale (`studies.coverage_analysis.heap_model`: the store's emulator,
offset model and the scale law's continuation) predicts the seed mean of every combination run
directly at that scale, with its sd (model and seed noise). The direct heaps come from scale-study
files (JSON lines with `parameters`, `size_factor`, `status`, `aor`), AoR tables with the
parameter columns (the direct check's), and twin folders (`studies.coverage`'s runs and
truths.csv). Per combination: seeds, direct mean, predicted mean and sd, z = (direct -
predicted) / sd; per store the share of |z| <= 1.645 (inside the 90 % predictive interval).

    python -m studies.target_check --stores <clone>/results/limestone ... --scale 30 \\
        --direct docs/data/large_heaps.jsonl docs/data/check_scale_seed2026.csv \\
        --twins docs/data/large_twins --out docs/data/target_check.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.materials import load_material
from demcal.parameters import PARAMETERS
from studies.coverage import run_table
from studies.coverage_analysis import heap_model, store_tables
from studies.target_posterior import settings


def direct_runs(paths: list[Path], twins: list[Path], scale: float) -> pd.DataFrame:
    """One row per ok direct heap at `scale`: source, the four parameters, aor."""
    frames = []
    for path in paths:
        if path.suffix == ".jsonl":
            runs = pd.read_json(path, lines=True)
            runs = runs[runs["size_factor"] == scale]
            params = pd.DataFrame(list(runs["parameters"]), index=runs.index)
            frame = pd.concat([params, runs[["status", "aor"]]], axis=1)
            frame["source"] = path.name + ":" + runs["set"].astype(str)
        else:
            frame = pd.read_csv(path)
            frame["source"] = path.name
        frames.append(frame[[*PARAMETERS, "status", "aor", "source"]])
    for folder in twins:
        truths = pd.read_csv(folder / "truths.csv", index_col="truth")
        runs = run_table(folder)
        frame = truths.loc[runs["truth"], list(PARAMETERS)].reset_index(drop=True)
        frame["status"], frame["aor"] = runs["status"].to_numpy(), runs["aor"].to_numpy()
        frame["source"] = folder.name + ":truth_" + runs["truth"].astype(str).to_numpy()
        frames.append(frame)
    runs = pd.concat(frames, ignore_index=True)
    return runs[runs["status"] == "ok"]


def combinations(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per combination: source, parameters, seeds, direct mean and std."""
    grouped = runs.groupby(list(PARAMETERS), sort=False)
    table = grouped.agg(source=("source", "first"), seeds=("aor", "count"),
                        direct=("aor", "mean"), direct_std=("aor", "std"))  # fmt: skip
    return table.reset_index()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--stores", type=Path, nargs="+", required=True)
    p.add_argument("--material", type=Path, default=Path("config/materials/limestone.yaml"))
    p.add_argument("--scale", type=float, default=30.0)
    p.add_argument("--direct", type=Path, nargs="*", default=[])
    p.add_argument("--twins", type=Path, nargs="*", default=[])
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args()
    material = load_material(args.material)
    table = combinations(direct_runs(args.direct, args.twins, args.scale))
    theta = table[list(PARAMETERS)].to_numpy(dtype=float)
    results = []
    for store in args.stores:
        calibration, reference = store_tables(store)
        rows = table.copy()
        for n in sorted(rows["seeds"].unique()):
            model = heap_model(calibration, reference, material, settings(args.scale), int(n))
            mean, var = model.predict(theta[rows["seeds"] == n])
            rows.loc[rows["seeds"] == n, "predicted"] = mean
            rows.loc[rows["seeds"] == n, "sd"] = np.sqrt(var)
        rows["z"] = (rows["direct"] - rows["predicted"]) / rows["sd"]
        summary = {
            "store": "/".join(store.parts[-3:]),
            "scale": args.scale,
            "combinations": len(rows),
            "inside_90": float(np.mean(np.abs(rows["z"]) <= 1.645)),
            "inside_50": float(np.mean(np.abs(rows["z"]) <= 0.674)),
            "mean_error": float(np.mean(rows["direct"] - rows["predicted"])),
            "rms_error": float(np.sqrt(np.mean((rows["direct"] - rows["predicted"]) ** 2))),
            "mean_sd": float(rows["sd"].mean()),
        }
        print(json.dumps(summary))
        print(rows[["source", "seeds", "direct", "predicted", "sd", "z"]].round(2).to_markdown())
        results.append({"summary": summary, "rows": rows.to_dict("records")})
    args.out.write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
