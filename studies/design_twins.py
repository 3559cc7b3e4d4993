"""The design stage's prediction checked against reality with twins (docs/design.md, "Checked
against reality").

For each twin truth (`studies.coverage`: a parameter set "measured" by 3 heap runs at
the reference scale and 3 drum runs at the drum's scale), on one store: a heap + drum run's
(`snakemake --cores 2 --configfile config/heap_and_drum.yaml`, whose training design also ran
the drum), or a heap-only run with the design stage (`--config design='{enabled: true}'`;
`--drum-runs` its Fr 0.06 runs, joined to the training rows by seed, so prediction and
realised posterior use the same drum runs):

- **predicted**: `demcal.design.stage.design_document` for the material calibrated on the
  twin's heap AoR alone, with one candidate, the drum at the store's Froude number, whose
  runs are the store's drum runs of the training design (what the design stage would run):
  the expected 90 % widths and volume after adding the drum, before it is measured;
- **realised**: the posterior on the same store with the twin's heap AND drum measurements
  (`demcal.posterior.store.material_posterior`, as the heap + drum workflow computes it).

Both use measurement uncertainty 0 and 3 seeds (the twins' measurements are seed means).

    python -m studies.design_twins --store results/limestone_drum \\
        --twins results/twins --truths 10 --json docs/data/design_twins.json
    python -m studies.design_twins --store results/limestone \\
        --drum-runs results/limestone/design/drum_fr0.06/runs --twins results/twins --truths 20
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from demcal import schemas
from demcal.design.branches import unit
from demcal.design.expected import volume
from demcal.design.stage import design_document, read_drum_runs
from demcal.materials import load_material
from demcal.parameters import PARAMETERS
from demcal.posterior.store import material_posterior, read_runs

ROOT = Path(__file__).resolve().parents[1]
OBSERVABLES = ("heap_aor", "drum_aor")


def _parse() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--store", type=Path, required=True, help="results/<material> of a heap + drum run"
    )
    p.add_argument("--twins", type=Path, required=True)
    p.add_argument(
        "--drum-runs",
        type=Path,
        help="the drum results on the training design (default <store>/surrogate/drum_runs/"
        "train, a heap + drum run's; for a heap-only store with the design stage: "
        "<store>/design/drum_fr0.06/runs, joined to the training table by seed)",
    )
    p.add_argument("--material", type=Path, default=ROOT / "config/materials/limestone_drum.yaml")
    p.add_argument("--truths", type=int, default=10, help="the first N twins measured in both")
    p.add_argument("--points", type=int, default=2**16)
    p.add_argument("--design-truths", type=int, default=schemas.defaults("design")["truths"])
    p.add_argument("--calibration-scale", type=float, default=8.0)
    p.add_argument("--reference-scale", type=float, default=15.0)
    p.add_argument(
        "--out",
        "--json",
        dest="json",
        type=Path,
        help="write the per-twin results and the summary here (docs/data/design_twins*.json)",
    )
    return p.parse_args()


def _join_drum(tables: list[Path], drum, folder: Path) -> list[Path]:
    """A heap-only store's tables with the drum results joined to their runs by seed (the
    design stage runs the drum with each training row's parameters and seed), as the heap +
    drum workflow's tables hold them; rows without a drum run get none."""
    columns = ["seed", *PARAMETERS, "drum_status", "drum_aor"]
    out = []
    for i, table in enumerate(tables):
        runs = pd.read_csv(table)
        joined = runs.merge(drum[columns], on="seed", how="left", suffixes=("", "_d"))
        has = joined["drum_status"].notna()
        for p in PARAMETERS:
            if not np.allclose(joined.loc[has, p], joined.loc[has, p + "_d"], rtol=1e-12):
                sys.exit(f"{table}: a drum run's {p} differs from its heap run's (same seed)")
        path = folder / f"{i}_{table.name}"
        joined.drop(columns=[p + "_d" for p in PARAMETERS]).to_csv(path, index=False)
        out.append(path)
    joined_rows = sum(int(pd.read_csv(t)["drum_status"].notna().sum()) for t in out)
    if joined_rows != len(drum):
        sys.exit(f"{len(drum)} drum results, {joined_rows} joined to the store's runs by seed")
    return out


def _twin_values(twins: Path, n: int) -> list[tuple[int, dict]]:
    """(truth, {observable: seed mean}) of the first n truths measured, all seeds ok, in both."""
    from studies.coverage_analysis import _measurements

    tables = {name: _measurements(twins, name) for name in OBSERVABLES}
    out = []
    for truth in sorted(set(tables["heap_aor"]["truth"]) & set(tables["drum_aor"]["truth"])):
        runs = {name: t[t["truth"] == truth] for name, t in tables.items()}
        if all(len(r) >= 3 and (r["status"] == "ok").all() for r in runs.values()):
            out.append((int(truth), {name: float(r["aor"].mean()) for name, r in runs.items()}))
    return out[:n]


def main() -> int:
    args = _parse()
    from studies.coverage_analysis import store_tables

    material = load_material(args.material)
    lo, hi = material.surrogate_ranges.lower_array, material.surrogate_ranges.upper_array
    calibration, reference = store_tables(args.store)
    cal_runs, ref_runs = read_runs(calibration), read_runs(reference)
    drum_dir = args.drum_runs or args.store / "surrogate/drum_runs/train"
    drum = read_drum_runs(sorted(drum_dir.glob("run_*.json")))
    if not len(drum):
        sys.exit(f"{drum_dir}: no drum results")
    if "drum_aor" not in cal_runs.columns:
        calibration = _join_drum(calibration, drum, Path(tempfile.mkdtemp()))
    froude = float(drum["froude"].iloc[0])
    post_defaults = schemas.defaults("posterior")
    slope = schemas.defaults("reference")["scale_slope"]
    settings = {
        **post_defaults,
        "points": args.points,
        "measurement_seeds": 3,
        "b_std": post_defaults["scale_slope_std"],
        "scale_slope": slope,
        "calibration_scale": args.calibration_scale,
        "reference_scale": args.reference_scale,
    }
    rows = []
    for truth, values in _twin_values(args.twins, args.truths):
        start = time.perf_counter()
        design = design_document(
            cal_runs,
            ref_runs,
            {froude: drum},
            lo,
            hi,
            (args.calibration_scale, args.reference_scale),
            [("heap_aor", values["heap_aor"], 0.0)],
            0.0,
            n_meas=3,
            b_prior=(slope, post_defaults["scale_slope_std"]),
            n_points=args.points,
            seed=truth,
            truths=args.design_truths,
            priors=material.priors,
        )
        expected = next(iter(design["candidates"].values()))["expected"]
        doc, draws, _ = material_posterior(
            material,
            calibration,
            reference,
            settings,
            observables=OBSERVABLES,
            measured=values,
            uncertainty=dict.fromkeys(OBSERVABLES, 0.0),
            seed=truth,
        )
        u = unit(draws, lo, hi)
        realised_volume = volume(u, np.full(len(u), 1.0 / len(u)), np.ptp(u, axis=0) > 0)
        widths = {}
        for p in PARAMETERS:
            w = expected["width90_fraction"][p]
            real = doc["intervals"][p]["width90_fraction"]
            widths[p] = {
                "before": w["before"],
                "predicted": w["after"],
                "predicted_p10": w["after_p10"],
                "predicted_p90": w["after_p90"],
                "realised": real,
                "inside_p10_p90": bool(w["after_p10"] <= real <= w["after_p90"]),
            }
        rows.append(
            {
                "truth": truth,
                "measured": values,
                "widths": widths,
                "volume_reduction_predicted": expected["volume_reduction"],
                "volume_reduction_realised": 1.0 - realised_volume / expected["volume_before"],
                "separation_probability": expected["separation_probability"],
                "ess_after_median": expected["ess_after"]["median"],
                "seconds": time.perf_counter() - start,
            }
        )
        shown = ", ".join(
            f"{p} {w['before']:.2f}->{w['predicted']:.2f}/{w['realised']:.2f}"
            for p, w in widths.items()
        )
        print(f"truth {truth}: width90 before->predicted/realised {shown}", flush=True)
    summary = _summary(rows, froude, args)
    _markdown(summary)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"summary": summary, "twins": rows}, indent=1) + "\n")
    return 0


def _summary(rows: list[dict], froude: float, args) -> dict:
    mean = lambda key, p: float(np.mean([r["widths"][p][key] for r in rows]))  # noqa: E731
    return {
        "twins": len(rows),
        "store": str(args.store),
        "candidate": f"drum, Froude {froude:g}",
        "width90_fraction": {
            p: {
                "before": mean("before", p),
                "predicted": mean("predicted", p),
                "realised": mean("realised", p),
                "inside_p10_p90": mean("inside_p10_p90", p),
            }
            for p in PARAMETERS
        },
        "volume_reduction": {
            "predicted": float(np.mean([r["volume_reduction_predicted"] for r in rows])),
            "realised": float(np.mean([r["volume_reduction_realised"] for r in rows])),
        },
    }


def _markdown(summary: dict) -> None:
    print(
        f"\n{summary['twins']} twins, candidate {summary['candidate']}; 90 % width / box, "
        "mean over the twins\n\n| parameter | heap alone | predicted with the drum | realised "
        "with the drum | realised inside the predicted 10-90 % |\n|---|---|---|---|---|"
    )
    for p, w in summary["width90_fraction"].items():
        print(
            f"| {p} | {w['before']:.0%} | {w['predicted']:.0%} | {w['realised']:.0%} | "
            f"{w['inside_p10_p90']:.0%} |"
        )
    v = summary["volume_reduction"]
    print(f"\nvolume reduction: predicted {v['predicted']:.0%}, realised {v['realised']:.0%}")


if __name__ == "__main__":
    sys.exit(main())
