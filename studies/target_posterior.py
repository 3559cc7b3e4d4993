"""The posterior of stored default runs when their measurement belongs to a larger heap.

For each store (a finished default run's results/<material>) and each target scale, the
posterior the workflow's posterior stage would compute (`demcal.posterior.store.
material_posterior`, the config's defaults) from the same runs with `heap.target_scale` set:
its 90 % widths, medians, verdicts and the error model's stds at the draws. It shows what the
measurement pins down once it is read at the lab's scale. No DEM run is made.

    python -m studies.target_posterior --stores <clone>/results/limestone ... \\
        --targets reference 30 25mm --out docs/data/target_posterior.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from demcal import schemas
from demcal.materials import load_material
from demcal.posterior.store import material_posterior
from demcal.posterior.target import parse_target_scale
from studies.coverage_analysis import store_tables


def settings(target: float) -> dict:
    """The workflow's default posterior settings with the target scale `target`."""
    heap, posterior = schemas.defaults("heap"), schemas.defaults("posterior")
    return {
        **posterior,
        "b_std": posterior["scale_slope_std"],
        "scale_slope": schemas.defaults("reference")["scale_slope"],
        "calibration_scale": heap["size_factor"],
        "reference_scale": heap["reference_scale"],
        "target_scale": target,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--stores", type=Path, nargs="+", required=True)
    p.add_argument("--material", type=Path, default=Path("config/materials/limestone.yaml"))
    p.add_argument("--targets", nargs="+", default=["reference", "30", "25mm"])
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args()
    material = load_material(args.material)
    f_ref = schemas.defaults("heap")["reference_scale"]
    rows = []
    for store in args.stores:
        calibration, reference = store_tables(store)
        for text in args.targets:
            f_t = parse_target_scale(text, material.psd.d_num50, f_ref, "--targets")
            doc, _, predictions = material_posterior(
                material, calibration, reference, settings(f_t), seed=0
            )
            row = {
                "store": "/".join(store.parts[-3:]),
                "target": text,
                "target_scale": "limit" if f_t == float("inf") else f_t,
                "measured_aor": material.measured_aor,
                "width90": {p: v["width90_fraction"] for p, v in doc["intervals"].items()},
                "median": {p: v["p50"] for p, v in doc["intervals"].items()},
                "verdicts": {p: v["verdict"] for p, v in doc["verdicts"].items()},
                "at_draws": doc["error_model"]["at_draws"],
                "reference_mean_at_draws": float(predictions["reference_mean"].mean()),
            }
            rows.append(row)
            print(
                f"{row['store']} target {text}: f = 15 AoR at the draws "
                f"{row['reference_mean_at_draws']:.2f}, model sd "
                f"{row['at_draws'].get('target_sd_mean', row['at_draws']['total_sd_mean']):.2f}"
            )
    args.out.write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
