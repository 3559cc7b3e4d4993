"""Twin-experiment table (printed; not kept under docs/data): posterior intervals and
validated combinations of finished calibrations against the known truth.

    python -m studies.twin_table E MU_S MU_R BO RESULTS_DIR [RESULTS_DIR ...]

(E MU_S MU_R BO: the truth)

RESULTS_DIR is a `results/<material>` folder of a finished run (GrainLearning on; its
`calibrated.yaml`, `gl_default/validation/validation.json` and any
`surrogate/validation/*.json` are read). Prints, per run, the 5-95 % posterior interval of
each parameter with whether it holds the truth, the filter's last iteration and convergence,
and every replicate-validated candidate with its distance to the truth in the unit box of the
attempt's prior ranges.
"""

import argparse
import json
from pathlib import Path

import numpy as np
import yaml

PARAMETERS = ("restitution", "sliding_friction", "rolling_friction", "bond_number")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for name in ("e", "mu_s", "mu_r", "bo"):
        parser.add_argument(name, type=float, help=f"the truth's {name}")
    parser.add_argument("results", nargs="+", type=Path, help="results/<material> folders")
    args = parser.parse_args(argv)
    truth = np.array([args.e, args.mu_s, args.mu_r, args.bo])
    for folder in args.results:
        calibrated = yaml.safe_load((folder / "calibrated.yaml").read_text())
        posterior = calibrated["filter_ensemble"]["studies"][0]
        ranges = posterior["prior_ranges"]
        lo = np.array([ranges[p][0] for p in PARAMETERS])
        hi = np.array([ranges[p][1] for p in PARAMETERS])
        print(
            f"## {folder}: iteration {posterior['iteration']}, converged {posterior['converged']}"
        )
        print("| parameter | truth | p05-p95 | truth inside? |")
        print("|---|---:|---|---|")
        for p, t in zip(PARAMETERS, truth, strict=True):
            q = posterior["intervals"][p]
            inside = "yes" if q["p05"] <= t <= q["p95"] else "no"
            print(f"| {p} | {t:g} | {q['p05']:.3f}-{q['p95']:.3f} | {inside} |")
        files = [folder / "gl_default" / "validation" / "validation.json"]
        files += sorted((folder / "surrogate" / "validation").glob("*.json"))
        for path in files:
            validation = json.loads(path.read_text())
            name = path.stem if path.parent.parent.name == "surrogate" else "grainlearning"
            print(
                f"{name}: {validation['n_valid']} of {validation['n_candidates']} valid "
                f"({validation['replicates']} seeds each)"
            )
            for row in validation["rows"]:
                x = np.array([row[p] for p in PARAMETERS])
                distance = float(np.linalg.norm((x - truth) / (hi - lo)))
                drum = ""
                if row.get("drum_aor_mean") is not None:
                    drum = f", drum {row['drum_aor_mean']:.2f}"
                heap = "failed" if row["dem_aor_mean"] is None else f"{row['dem_aor_mean']:.2f}"
                print(
                    f"- {'valid' if row['valid'] else 'not valid'}: "
                    + ", ".join(f"{v:.3g}" for v in x)
                    + f"; heap {heap}{drum}; distance {distance:.2f}"
                )
        print()


if __name__ == "__main__":
    main()
