"""How well does the reference stage predict a rerun before it is run? A replay on finished runs.

For every reference round of every given default-run store, the combinations that round reran
at f_ref are predicted three ways and compared with their measured R-seed mean:

- `prior b=<slope>`: the scale law alone, g_ref = atan(tan(cheap mean) - b D), for each slope
  of `--slopes` (default 1.6 and 2.1, the two the docs compare);
- `model`: the reference stage's multi-fidelity model (`demcal.scale.stages.reference_prediction`:
  GP emulator on every cheap run of the store, offset model fitted on the store's *other*
  reference rounds), which reports a std as well.

Printed per method: MAE and bias (deg), for the model also the share of reruns within its
predicted 1- and 2-sigma and the mean p_valid beside the share that held. No DEM run is made.

    python -m studies.reference_model CLONE_SEED2026 CLONE_SEED7 CLONE_SEED11

writes the per-rerun predictions and the summary to --out (default
docs/data/reference_model_replay.json).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from demcal import schemas
from demcal.materials import load_material
from demcal.parameters import PARAMETERS
from demcal.scale.stages import reference_prediction

DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "reference_model_replay.json"


def _store(clone: Path, material: str) -> tuple[list[Path], list[dict]]:
    root = clone / "results" / material
    tables = sorted((root / "gl_default" / "tables").glob("*.csv"))
    tables += sorted((root / "surrogate" / "tables").glob("*.csv"))
    rounds = [json.loads(p.read_text()) for p in sorted((root / "reference").glob("round_*.json"))]
    return tables, rounds


def replay(clones, material_file: Path, slopes) -> dict:
    material = load_material(material_file)
    config = schemas.defaults("reference")
    settings = {
        "calibration_scale": schemas.defaults("heap")["size_factor"],
        "reference_scale": schemas.defaults("heap")["reference_scale"],
        "scale_slope": config["scale_slope"],
        "scale_slope_std": schemas.defaults("posterior")["scale_slope_std"],
        "replicates": config["replicates"],
        "tolerance": config["tolerance"],
    }
    d = 1.0 / settings["calibration_scale"] - 1.0 / settings["reference_scale"]
    rows = []
    for clone in clones:
        tables, rounds = _store(Path(clone), material.name)
        for j, held_out in enumerate(rounds):
            others = [r for i, r in enumerate(rounds) if i != j]
            combos = [c for c in held_out["combinations"] if c["reference_aor_mean"] is not None]
            points = np.array([[c[p] for p in PARAMETERS] for c in combos])
            prediction, _ = reference_prediction(material, points, tables, others, settings)
            for c, (_, pred) in zip(combos, prediction.iterrows(), strict=True):
                tan_cal = math.tan(math.radians(c["calibration_aor_mean"]))
                rows.append(
                    {
                        "store": Path(clone).name,
                        "round": j,
                        "measured": c["reference_aor_mean"],
                        "valid": c["valid"],
                        "model": float(pred["predicted_reference_aor"]),
                        "model_std": float(pred["predicted_reference_std"]),
                        "p_valid": float(pred["p_valid"]),
                        **{
                            f"prior b={b:g}": math.degrees(math.atan(tan_cal - b * d))
                            for b in slopes
                        },
                    }
                )
    measured = np.array([r["measured"] for r in rows])
    summary = {"reruns": len(rows), "stores": [Path(c).name for c in clones], "methods": {}}
    for method in [*(f"prior b={b:g}" for b in slopes), "model"]:
        error = np.array([r[method] for r in rows]) - measured
        summary["methods"][method] = {
            "mae": float(np.mean(np.abs(error))),
            "bias": float(np.mean(error)),
        }
    z = (np.array([r["model"] for r in rows]) - measured) / np.array([r["model_std"] for r in rows])
    summary["methods"]["model"] |= {
        "within_1_sigma": float(np.mean(np.abs(z) <= 1)),
        "within_2_sigma": float(np.mean(np.abs(z) <= 2)),
        "mean_p_valid": float(np.mean([r["p_valid"] for r in rows])),
        "share_valid": float(np.mean([r["valid"] for r in rows])),
    }
    return {"summary": summary, "rows": rows}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("clones", nargs="+", type=Path, help="finished default-run clones")
    parser.add_argument("--material", type=Path, default=Path("config/materials/limestone.yaml"))
    parser.add_argument("--slopes", nargs="+", type=float, default=[1.6, 2.1])
    parser.add_argument(
        "--out", "--json", dest="json", type=Path, default=DATA, help="JSON of the replay"
    )
    args = parser.parse_args()
    result = replay(args.clones, args.material, args.slopes)
    print(json.dumps(result["summary"], indent=1))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
