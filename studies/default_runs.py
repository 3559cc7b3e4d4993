"""The default run's figures over several master seeds: median and range per figure.

    python -m studies.default_runs CLONE [CLONE ...] [--material NAME] [--time-file FILE] \
        [--out docs/data/default_runs.json]

CLONE is a fresh clone in which `snakemake --cores 2 --config seed=N` ran under
`/usr/bin/time -v ... 2> time_v.txt` (its `results/<material>` is read, limestone unless
--material; --time-file names the time output, time_v.txt unless given). Prints one row per run
and the median [min-max] of each figure: replicate-validated hit rate per method at the
calibration scale, combinations valid at the reference scale (3 seeds each), reference rounds,
the posterior's verdicts and the validated family's extent, the refinement waves and the
posterior predictive check (DEM at posterior draws), and wall and CPU time. --out also writes the
rows as JSON, with the CPU they ran on (studies.machine: run the command on that machine).
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

PARAMETERS = ("restitution", "sliding_friction", "rolling_friction", "bond_number")
SYMBOL = {"restitution": "e", "sliding_friction": "mu_s", "rolling_friction": "mu_r",
          "bond_number": "Bo"}  # fmt: skip


def _time(clone: Path, name: str = "time_v.txt") -> tuple[float | None, float | None]:
    text = (clone / name).read_text() if (clone / name).is_file() else ""
    wall = re.search(r"Elapsed \(wall clock\) time.*: (?:(\d+):)?(\d+):([\d.]+)", text)
    user = re.search(r"User time \(seconds\): ([\d.]+)", text)
    minutes = None
    if wall:
        h, m, s = (float(g) if g else 0.0 for g in wall.groups())
        minutes = 60 * h + m + s / 60
    return minutes, float(user[1]) if user else None


def scale_slopes(store: Path, f_cal: float, f_ref: float) -> dict | None:
    """The scale-law slope b = (tan AoR_cal - tan AoR_ref) / (1/f_cal - 1/f_ref) of every
    combination a run made at both scales (seed means of its ok runs)."""
    columns = list(PARAMETERS)
    cal = [t for t in store.glob("*/tables/*.csv") if t.parent.parent.name != "reference"]
    ref = [t for t in (store / "reference" / "tables").glob("*.csv") if t.stem != "check"]
    if not cal or not ref:
        return None

    def means(tables, name):
        runs = pd.concat(pd.read_csv(t) for t in tables)
        return runs[runs["status"] == "ok"].groupby(columns)["aor"].mean().rename(name)

    both = pd.concat([means(cal, "cal"), means(ref, "ref")], axis=1, join="inner")
    tan = np.tan(np.radians(both))
    b = (tan["cal"] - tan["ref"]) / (1 / f_cal - 1 / f_ref)
    offset = both["cal"] - both["ref"]  # deg, the offset the posterior's error model carries
    return {"combinations": int(len(b)), "mean": float(b.mean()), "min": float(b.min()),
            "max": float(b.max()), "offset_min": float(offset.min()),
            "offset_max": float(offset.max()), "ref_aor_min": float(both["ref"].min()),
            "ref_aor_max": float(both["ref"].max())}  # fmt: skip


def run_figures(clone: Path, material: str = "limestone", time_file: str = "time_v.txt") -> dict:
    store = clone / "results" / material
    comparison = pd.read_csv(store / "report" / "comparison.csv")
    calibrated = yaml.safe_load((store / "calibrated.yaml").read_text())
    rounds = sorted((store / "reference").glob("round_*.json"))
    wall, user = _time(clone, time_file)
    figures = {"run": clone.name, "wall_min": wall, "user_cpu_s": user, "rounds": len(rounds)}
    for method in ("grainlearning", "nn", "rf"):
        rows = comparison[comparison["method"] == method]
        valid, tried = int(rows["n_valid"].sum()), int(rows["n_tried"].sum())
        figures[f"{method}_hits"] = f"{valid}/{tried}"
        figures[f"{method}_rate"] = valid / tried if tried else None
    family = calibrated["family"]
    at_ref = [m for m in family if (m.get("reference_scale") or {}).get("valid")]
    figures["valid_at_reference"] = len(at_ref)
    figures["recommended"] = (calibrated.get("recommended") or {}).get("parameters")
    posterior = store / "posterior" / "posterior.json"
    if posterior.is_file():
        doc = json.loads(posterior.read_text())
        figures["verdicts"] = {p: doc["verdicts"][p]["verdict"] for p in PARAMETERS}
        figures["intervals90"] = {
            p: (doc["intervals"][p]["p05"], doc["intervals"][p]["p95"]) for p in PARAMETERS
        }
        figures["ridges"] = [  # parameter pairs that trade off, with their rank correlation
            {"parameters": r["parameters"], "r": r["r"]} for r in doc.get("ridges") or []
        ]
    check_path = store / "posterior" / "check.json"
    if check_path.is_file():
        check = json.loads(check_path.read_text())
        keys = ("runs", "ok", "mean", "std", "predicted_std", "within_tolerance", "inside",
                "passed", "emulator_sd_mean", "offset_sd_mean", "dem_wall_time")  # fmt: skip
        figures["check"] = {k: check.get(k) for k in keys}
        waves = check.get("waves", [])
        figures["waves_run"] = max(0, len(waves) - 1)
        figures["waves"] = [
            {
                "wave": w["wave"],
                "width90_fraction": w.get("width90_fraction"),
                "verdicts": w.get("verdicts"),
                "at_draws": w.get("at_draws"),
                "check_of_previous": {
                    k: (w.get("check") or {}).get(k)
                    for k in ("runs", "ok", "mean", "inside", "passed", "dem_wall_time")
                }
                if "check" in w
                else None,
            }
            for w in waves
        ]
    scales = calibrated["scales"]
    figures["scale_slopes"] = scale_slopes(store, scales["calibration"], scales["reference"])
    # where the waves pinned the scale offset: the AoR of their reference-scale runs
    wave_tables = sorted((store / "reference" / "tables").glob("wave_*.csv"))
    if wave_tables:
        aor = pd.concat(pd.read_csv(t) for t in wave_tables)["aor"].dropna()
        figures["wave_reference_aor"] = {
            "runs": int(len(aor)),
            "median": float(aor.median()),
            "min": float(aor.min()),
            "max": float(aor.max()),
            "within_3_deg_of_measured": int((abs(aor - calibrated["measured_aor"]) <= 3).sum()),
        }
    figures["family_extent"] = {
        p: (min(m["parameters"][p] for m in at_ref), max(m["parameters"][p] for m in at_ref))
        for p in PARAMETERS
    } if at_ref else None  # fmt: skip
    return figures


def _stat(values) -> str:
    values = [v for v in values if v is not None]
    if not values:
        return "-"
    return f"{statistics.median(values):.3g} [{min(values):.3g}-{max(values):.3g}]"


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("clones", nargs="+", type=Path)
    parser.add_argument("--material", default="limestone")
    parser.add_argument("--time-file", default="time_v.txt")
    parser.add_argument("--out", type=Path, help="also write the rows here (JSON)")
    args = parser.parse_args(argv)
    runs = [run_figures(c, args.material, args.time_file) for c in args.clones]
    for r in runs:
        print(json.dumps(r, indent=1, default=str))
    if args.out is not None:
        from studies.machine import cpu_record

        # the clones by name: where they lay on the machine is not part of the evidence
        words = [Path(a).name if Path(a) in args.clones else a for a in argv]
        doc = {"command": "python -m studies.default_runs " + " ".join(words), "cpu": cpu_record(),
               "runs": runs}  # fmt: skip
        args.out.write_text(json.dumps(doc, indent=1, default=str) + "\n")
    print(f"\n| figure | median [range] over {len(runs)} master seeds |\n|---|---|")
    for key in ("grainlearning_rate", "nn_rate", "rf_rate", "valid_at_reference", "rounds",
                "waves_run", "wall_min", "user_cpu_s"):  # fmt: skip
        print(f"| {key} | {_stat([r.get(key) for r in runs])} |")
    for key in ("mean", "std", "predicted_std", "within_tolerance", "inside", "emulator_sd_mean",
                "offset_sd_mean"):  # fmt: skip
        print(f"| check {key} | {_stat([(r.get('check') or {}).get(key) for r in runs])} |")
    print("\n| run | " + " | ".join(SYMBOL[p] for p in PARAMETERS) + " |")
    print("|---|" + "---|" * len(PARAMETERS))
    for r in runs:
        cells = []
        for p in PARAMETERS:
            verdict = (r.get("verdicts") or {}).get(p, "-")
            lo, hi = (r.get("intervals90") or {}).get(p, (None, None))
            fam = (r.get("family_extent") or {}).get(p)
            text = f"{verdict}; 90 % {lo:.3g}-{hi:.3g}" if lo is not None else verdict
            if fam:
                text += f"; family {fam[0]:.3g}-{fam[1]:.3g}"
            cells.append(text)
        print(f"| {r['run']} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
