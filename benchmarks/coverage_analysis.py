"""The `analyse` step of bench_coverage.py: one posterior per twin, and the coverage table.

Per twin: the measured value is the mean of its reference-scale seeds (all must be ok), the
posterior is `demcal.posterior.store.material_posterior` on the store with that value,
uncertainty 0 (the twin's measurement has no error but its seed noise) and n_meas = the
number of seeds. GrainLearning's mixture "as it is today": the filter's update
(`demcal.calibrate.grainlearning.run_iteration`, default settings) on every cheap-scale run
of the store against the cheap-scale target the workflow derives from the measured value
(`demcal.scale.prior_calibration_target`), and its mixture's draws.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from demcal import schemas
from demcal.calibrate.grainlearning import FilterSettings, run_iteration
from demcal.materials import load_material
from demcal.parameters import PARAMETERS
from demcal.posterior.store import material_posterior, read_runs
from demcal.scale import prior_calibration_target

LEVELS = {"50": (25, 75), "90": (5, 95)}


def store_tables(store: Path) -> tuple[list[Path], list[Path]]:
    """The cheap-scale and the reference-round AoR tables of a finished run's store."""
    reference = sorted((store / "reference" / "tables").glob("round_*.csv"))
    calibration = sorted(
        p for p in store.glob("*/tables/*.csv") if p.parent.parent.name != "reference"
    )
    return calibration, reference


def _inside(truth: np.ndarray, quantiles: dict) -> dict:
    return {
        level: {
            p: bool(quantiles[p][lo] <= truth[i] <= quantiles[p][hi])
            for i, p in enumerate(PARAMETERS)
        }
        for level, (lo, hi) in LEVELS.items()
    }


def _measurements(twins: Path) -> pd.DataFrame:
    """One row per finished measurement run (truth, seed, status, aor), read from its file."""
    rows = []
    for path in sorted((twins / "runs").glob("truth_*_seed_*.json")):
        _, truth, _, seed = path.stem.split("_")
        result = json.loads(path.read_text())
        rows.append((int(truth), int(seed), result["status"], result["aor"]))
    return pd.DataFrame(rows, columns=["truth", "seed", "status", "aor"])


def _gl_quantiles(runs: pd.DataFrame, material, target: float, seed: int) -> dict:
    ok = runs["status"] == "ok"
    theta = runs[list(PARAMETERS)].to_numpy(float)
    x = np.where(ok, runs["aor"].to_numpy(float), np.nan)
    result = run_iteration(
        theta, x, np.array([target]), material.surrogate_ranges, FilterSettings(), 4000, seed
    )
    q = np.percentile(result.next_samples, [5, 25, 50, 75, 95], axis=0)
    return {
        p: dict(zip((5, 25, 50, 75, 95), q[:, i], strict=True)) for i, p in enumerate(PARAMETERS)
    }


def analyse(args) -> None:
    material = load_material(args.material)
    calibration, reference = store_tables(args.store)
    truths = pd.read_csv(args.twins / "truths.csv", index_col="truth")
    measured = _measurements(args.twins)
    settings = {
        **schemas.defaults("posterior"),
        "points": args.points,
        "measurement_seeds": 3,
        "b_std": schemas.defaults("posterior")["scale_slope_std"],
        "scale_slope": schemas.defaults("reference")["scale_slope"],
        "calibration_scale": args.calibration_scale,
        "reference_scale": args.reference_scale,
    }
    cal_runs = read_runs(calibration)
    rows = []
    for i, truth in truths.iterrows():
        runs = measured[measured["truth"] == i]
        if len(runs) < args.seeds:
            continue  # not measured (yet): left out of the table and counted as such
        if not (runs["status"] == "ok").all():
            rows.append({"truth": int(i), "skipped": "a measurement run failed"})
            continue
        value = float(runs["aor"].mean())
        start = time.perf_counter()
        doc, _ = material_posterior(
            material,
            calibration,
            reference,
            {**settings, "measurement_seeds": len(runs)},
            measured={"heap_aor": value},
            uncertainty={"heap_aor": 0.0},
            seed=int(i),
        )
        quantiles = {
            p: {q: doc["intervals"][p][f"p{q:02d}"] for q in (5, 25, 50, 75, 95)}
            for p in PARAMETERS
        }
        target = prior_calibration_target(
            value, args.calibration_scale, args.reference_scale, settings["scale_slope"]
        )
        gl = _gl_quantiles(cal_runs, material, target, int(i))
        t = truth[list(PARAMETERS)].to_numpy(float)
        rows.append(
            {
                "truth": int(i),
                "parameters": dict(zip(PARAMETERS, map(float, t), strict=True)),
                "measured_aor": value,
                "seeds": len(runs),
                "posterior": _inside(t, quantiles),
                "grainlearning": _inside(t, gl),
                "verdicts": {p: v["verdict"] for p, v in doc["verdicts"].items()},
                "ess": doc["sampling"]["ess"],
                "seconds": time.perf_counter() - start,
            }
        )
        print(f"truth {i}: AoR {value:.2f}, inside 90 %: {rows[-1]['posterior']['90']}")
    used = [r for r in rows if "skipped" not in r]
    table = {
        method: {
            level: {p: float(np.mean([r[method][level][p] for r in used])) for p in PARAMETERS}
            for level in LEVELS
        }
        for method in ("posterior", "grainlearning")
    }
    summary = {
        "twins": len(used),
        "skipped": len(rows) - len(used),
        "not_measured": len(truths) - len(rows),
        "store": str(args.store),
        "coverage": table,
    }
    print(json.dumps(summary, indent=1))
    _markdown(summary)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"summary": summary, "twins": rows}, indent=1) + "\n")


def _markdown(summary: dict) -> None:
    head = " | ".join(PARAMETERS)
    print(f"\n| method | interval | {head} |\n|---|---|" + "---|" * len(PARAMETERS))
    for method, levels in summary["coverage"].items():
        for level, shares in levels.items():
            cells = " | ".join(f"{shares[p]:.0%}" for p in PARAMETERS)
            print(f"| {method} | {level} % | {cells} |")
    print(
        f"\n{summary['twins']} twins ({summary['skipped']} skipped: a measurement run failed; "
        f"{summary['not_measured']} not measured yet)"
    )
