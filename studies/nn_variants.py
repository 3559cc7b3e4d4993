"""NN surrogate variants scored offline on a finished default run.

The way to measure how the NN's settings compare (each `--variant` is a JSON of `NNSettings`
fields: `inputs`, `uncertainty`, `trend`, `learning_rate`, ...); its results are printed, not
kept as data in the repository.

Run by hand, not in the tests. Trains the NN as the workflow's round 0 does (the Latin-hypercube
and GrainLearning tables, the GrainLearning validation reruns as train-only rows, the round-0
seed) once per variant, and scores each on the points near the target that the run validated by
DEM (replicate means of every `surrogate/validation/*.csv`, none of them in the round-0 training
set): MAE, the fraction within 1 deg, and the RMS of the z-scores (error / sqrt(s^2 + noise^2 /
R)), which is 1 for a calibrated uncertainty. No DEM runs: a minute per variant.

    python -m studies.nn_variants --run results/limestone \
        --variant '{"inputs": "linear", "uncertainty": "ensemble"}' --variant '{}'
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.materials import load_material
from demcal.parameters import PARAMETERS
from demcal.surrogate.settings import NNSettings
from demcal.surrogate.stages import train


def near_target_points(run: Path) -> pd.DataFrame:
    """Distinct validated points of the run's surrogate validations with their DEM means."""
    frames = [
        pd.read_csv(path)[[*PARAMETERS, "dem_aor_mean", "aor_replicates"]]
        for path in sorted((run / "surrogate" / "validation").glob("*.csv"))
    ]
    points = pd.concat(frames).dropna(subset=["dem_aor_mean"])
    return points.drop_duplicates(subset=list(PARAMETERS)).reset_index(drop=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", required=True, help="results/<material> of a finished run")
    parser.add_argument("--material", default="config/materials/limestone.yaml")
    parser.add_argument("--config", default="config/config.yaml")
    parser.add_argument("--variant", action="append", default=[], help="JSON of NN settings")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    import yaml

    run = Path(args.run)
    config = yaml.safe_load(Path(args.config).read_text())["surrogate"]
    metrics = json.loads((run / "surrogate/models/nn_round0.json").read_text())
    material = load_material(args.material)
    tables = [run / "surrogate/tables/train.csv", *sorted(run.glob("gl_default/tables/iter_*.csv"))]
    train_only = [run / "gl_default/tables/validation.csv"]
    points = near_target_points(run)
    unit = material.surrogate_ranges.to_unit(points[list(PARAMETERS)].to_numpy(dtype=float))
    replicates = points["aor_replicates"].astype(str).str.count(";") + 1
    noise = float(config.get("seed_noise", 0.8))
    budget = {"search_size": config["nn_search_size"], "epochs": config["nn_epochs"]}
    print("| variant | test MAE | near-target MAE | within 1 deg | RMS z | mean s | points |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for variant in args.variant or ["{}"]:
        settings = NNSettings.from_values({**budget, **json.loads(variant)})
        trained = train(
            "nn",
            material,
            settings,
            tables=tables,
            train_only_tables=train_only,
            seed=metrics["seed"],
            threads=args.threads,
        )
        mean, std = trained.model.predict_with_std(unit)
        error = mean - points["dem_aor_mean"].to_numpy()
        z = error / np.sqrt(std**2 + noise**2 / replicates.to_numpy())
        print(
            f"| {settings.inputs}, {settings.uncertainty} | {trained.metrics['test_mae']:.2f} "
            f"| {np.mean(np.abs(error)):.2f} | {np.mean(np.abs(error) <= 1.0):.2f} "
            f"| {np.sqrt(np.mean(z**2)):.2f} | {np.mean(std):.2f} | {len(points)} |"
        )


if __name__ == "__main__":
    main()
