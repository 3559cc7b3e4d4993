"""The `analyse` step of `studies.coverage`: one posterior per twin, and the coverage table.

Per twin and observable (`--observables`: heap_aor, and drum_aor for heap + drum twins): the
measured value is the mean of its seeds (all must be ok; the heap's at the reference scale, the
drum's at its one scale), the posterior is `demcal.posterior.store.material_posterior` on the
store with those values, uncertainty 0 (the twin's measurement has no error but its seed
noise) and n_meas = the number of seeds. GrainLearning's mixture as the workflow builds it:
the filter's update (`demcal.calibrate.grainlearning.run_iteration`, default settings, the
material's observation weights) on every cheap-scale run of the store against the targets the
workflow derives from the measured values (the heap's by `demcal.scale.prior_calibration_target`,
the drum's as measured), and its mixture's draws.

A twin's runs must have been made with the settings of the store's runs of the same test
(every setting that decides the numbers): `check_settings` stops otherwise.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from demcal import schemas
from demcal.bulk.contact import keyed_settings
from demcal.calibrate.grainlearning import FilterSettings, run_iteration
from demcal.drum.config import NOT_PHYSICS as DRUM_NOT_PHYSICS
from demcal.heap.config import NOT_PHYSICS as HEAP_NOT_PHYSICS
from demcal.materials import load_material
from demcal.parameters import PARAMETERS
from demcal.posterior.stage import likelihood_terms
from demcal.posterior.store import material_posterior, read_runs
from demcal.posterior.target import TargetScale
from demcal.scale import prior_calibration_target
from demcal.tables import OBSERVABLE_COLUMNS

LEVELS = {"50": (25, 75), "90": (5, 95)}
#: observable -> (result-file prefix of its twin runs, the store's run folder, config key,
#: settings that do not decide the numbers)
TWIN_RUNS = {
    "heap_aor": ("", "runs", "heap_config", HEAP_NOT_PHYSICS),
    "drum_aor": ("drum_", "drum_runs", "drum_config", DRUM_NOT_PHYSICS),
}


def store_tables(store: Path) -> tuple[list[Path], list[Path]]:
    """The AoR tables the final posterior of a finished run's store was fitted on: every
    cheap-scale table (the refinement waves' included) and the reference rounds' and waves'
    reference-scale tables (not the predictive check's, which tests that posterior)."""
    folder = store / "reference" / "tables"
    reference = sorted(folder.glob("round_*.csv")) + sorted(folder.glob("wave_*.csv"))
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


def _widths(quantiles: dict, ranges) -> dict:
    """Each parameter's central 90 % interval as a fraction of its prior range (sharpness)."""
    span = dict(zip(PARAMETERS, ranges.upper_array - ranges.lower_array, strict=True))
    return {p: float((quantiles[p][95] - quantiles[p][5]) / span[p]) for p in PARAMETERS}


def _twin_files(twins: Path, observable: str) -> list[Path]:
    prefix = TWIN_RUNS[observable][0]
    return sorted((twins / "runs").glob(f"{prefix}truth_*_seed_*.json"))


def _measurements(twins: Path, observable: str = "heap_aor") -> pd.DataFrame:
    """One row per finished measurement run of `observable` (truth, seed, status, aor)."""
    from studies.coverage import run_table

    return run_table(twins, TWIN_RUNS[observable][0])


def _physics(result_path: Path, observable: str) -> dict:
    """A result's settings as the run cache keys them (`bulk.contact.keyed_settings`: e.g. the
    overlap threshold, which only stops a run, as one constant)."""
    _, _, key, not_physics = TWIN_RUNS[observable]
    config = json.loads(result_path.read_text())[key]
    return keyed_settings({k: v for k, v in config.items() if k not in not_physics})


def check_settings(store: Path, twins: Path, observable: str) -> None:
    """Stop unless the twins' runs of `observable` used the settings of the store's runs of the
    same test (any study; a heap's size factor may differ: the twins' is the reference one)."""
    folder = TWIN_RUNS[observable][1]
    stored = next(iter(sorted(store.glob(f"*/{folder}/*/run_*.json"))), None)
    twin = _twin_files(twins, observable)
    if stored is None or not twin:
        sys.exit(f"{store} or {twins}: no {observable} runs to compare the settings of")
    a, b = _physics(stored, observable), _physics(twin[0], observable)
    if observable == "heap_aor":
        a.pop("size_factor"), b.pop("size_factor")
    if a != b:
        diff = {k: (a.get(k), b.get(k)) for k in a.keys() | b.keys() if a.get(k) != b.get(k)}
        sys.exit(f"{twin[0]}: settings differ from {stored}'s (store, twin): {diff}")


def _gl_quantiles(runs: pd.DataFrame, material, targets: dict, seed: int) -> dict:
    """GrainLearning's mixture on the store's cheap-scale runs for `targets` (observable ->
    cheap-scale target), with the material's observation weights when there are several."""
    theta = runs[list(PARAMETERS)].to_numpy(float)
    columns = []
    for name in targets:
        value, status = OBSERVABLE_COLUMNS[name]
        ok = (runs[status] == "ok").to_numpy()
        columns.append(np.where(ok, pd.to_numeric(runs[value], errors="coerce"), np.nan))
    x = np.column_stack(columns) if len(columns) > 1 else columns[0]
    weights = None
    if len(targets) > 1:
        weights = material.observables(tuple(targets)).inverse_weights.astype(float)
    result = run_iteration(
        theta,
        x,
        np.array(list(targets.values()), dtype=float),
        material.surrogate_ranges,
        FilterSettings(),
        4000,
        seed,
        observation_weights=weights,
        prior=material.prior() if material.priors else None,
    )
    q = np.percentile(result.next_samples, [5, 25, 50, 75, 95], axis=0)
    return {
        p: dict(zip((5, 25, 50, 75, 95), q[:, i], strict=True)) for i, p in enumerate(PARAMETERS)
    }


def heap_model(calibration, reference, material, settings: dict, n_meas: int):
    """The posterior's heap term on the store (measured value unset): predict(theta) gives the
    mean of an n_meas-seed heap measurement at the twins' scale (the target's, or the
    reference's) and its variance, so that each twin's measurement can be set against it."""
    ranges = material.surrogate_ranges
    f_ref, f_t = settings["reference_scale"], settings.get("target_scale")
    target = TargetScale(settings["calibration_scale"], f_ref, f_t) if f_t else None
    terms, _, _ = likelihood_terms(
        read_runs(calibration), read_runs(reference), ranges.lower_array, ranges.upper_array,
        (settings["calibration_scale"], f_ref), [("heap_aor", 0.0, 0.0)], n_meas,
        (settings["scale_slope"], settings["b_std"]), 0, holdout=False, target=target,
    )  # fmt: skip
    return terms[0]


def analyse(args) -> None:
    material = load_material(args.material)
    calibration, reference = store_tables(args.store)
    truths = pd.read_csv(args.twins / "truths.csv", index_col="truth")
    observables = [n for n in OBSERVABLE_COLUMNS if n in args.observables]  # the heap first
    for name in observables:
        check_settings(args.store, args.twins, name)
    scale = args.target_scale or args.reference_scale  # the heap twins' measured scale
    twin_f = _physics(_twin_files(args.twins, "heap_aor")[0], "heap_aor")["size_factor"]
    if "heap_aor" in observables and twin_f != scale and not args.as_reference:
        sys.exit(f"{args.twins}: the twins' heaps are at f = {twin_f:g}, not at f = {scale:g} "
                 "(--target-scale, else --reference-scale)")  # fmt: skip
    measured = {name: _measurements(args.twins, name) for name in observables}
    settings = {
        **schemas.defaults("posterior"),
        "points": args.points,
        "measurement_seeds": 3,
        "b_std": schemas.defaults("posterior")["scale_slope_std"],
        "scale_slope": schemas.defaults("reference")["scale_slope"],
        "calibration_scale": args.calibration_scale,
        "reference_scale": args.reference_scale,
        "target_scale": args.target_scale,
    }
    cal_runs = read_runs(calibration)
    model = heap_model(calibration, reference, material, settings, args.seeds)
    rows, not_measured, not_kept = [], 0, 0
    for i, truth in truths.iterrows():
        runs = {name: m[m["truth"] == i] for name, m in measured.items()}
        if any(len(r) < args.seeds for r in runs.values()):
            not_measured += 1  # not measured (yet): left out of the table and counted as such
            continue
        if not all((r["status"] == "ok").all() for r in runs.values()):
            rows.append({"truth": int(i), "skipped": "a measurement run failed"})
            continue
        values = {name: float(r["aor"].mean()) for name, r in runs.items()}
        if args.keep_aor and not args.keep_aor[0] <= values["heap_aor"] <= args.keep_aor[1]:
            not_kept += 1  # a near-target study keeps the truths by their measured AoR
            continue
        start = time.perf_counter()
        doc, _, _ = material_posterior(
            material,
            calibration,
            reference,
            {**settings, "measurement_seeds": args.seeds},
            observables=observables,
            measured=values,
            uncertainty=dict.fromkeys(observables, 0.0),
            seed=int(i),
        )
        quantiles = {
            p: {q: doc["intervals"][p][f"p{q:02d}"] for q in (5, 25, 50, 75, 95)}
            for p in PARAMETERS
        }
        targets = {
            **values,
            "heap_aor": prior_calibration_target(
                values["heap_aor"],
                args.calibration_scale,
                args.target_scale or args.reference_scale,
                settings["scale_slope"],
            ),
        }
        gl = _gl_quantiles(cal_runs, material, targets, int(i))
        t = truth[list(PARAMETERS)].to_numpy(float)
        mean, var = (float(v[0]) for v in model.predict(t[None, :]))
        rows.append(
            {
                "truth": int(i),
                "parameters": dict(zip(PARAMETERS, map(float, t), strict=True)),
                "measured_aor": values["heap_aor"],
                "measured": values,
                "seeds": args.seeds,
                "posterior": _inside(t, quantiles),
                "grainlearning": _inside(t, gl),
                "width_90": {
                    "posterior": _widths(quantiles, material.surrogate_ranges),
                    "grainlearning": _widths(gl, material.surrogate_ranges),
                },
                "verdicts": {p: v["verdict"] for p, v in doc["verdicts"].items()},
                "ess": doc["sampling"]["ess"],
                # the heap term at the truth: what the model predicts of this measurement
                "model_at_truth": {
                    "mean": mean,
                    "sd": var**0.5,
                    "z": (values["heap_aor"] - mean) / var**0.5,
                },
                "seconds": time.perf_counter() - start,
            }
        )
        shown = ", ".join(f"{n} {v:.2f}" for n, v in values.items())
        print(f"truth {i}: {shown}, inside 90 %: {rows[-1]['posterior']['90']}")
    used = [r for r in rows if "skipped" not in r]
    table = {
        method: {
            level: {p: float(np.mean([r[method][level][p] for r in used])) for p in PARAMETERS}
            for level in LEVELS
        }
        for method in ("posterior", "grainlearning")
    }
    widths = {
        method: {p: float(np.mean([r["width_90"][method][p] for r in used])) for p in PARAMETERS}
        for method in ("posterior", "grainlearning")
    }
    summary = {
        "twins": len(used),
        "skipped": sum("skipped" in r for r in rows),
        "not_measured": not_measured,
        "kept_aor": args.keep_aor,
        "not_kept": not_kept,
        "store": "/".join(args.store.parts[-3:]),  # e.g. <clone>/results/<material>
        "observables": observables,
        "target_scale": args.target_scale,
        "twins_scale": twin_f,
        "read_as_reference": bool(args.as_reference),
        "coverage": table,
        "model_at_truth": {
            "inside_90": float(np.mean([abs(r["model_at_truth"]["z"]) <= 1.645 for r in used])),
            "inside_50": float(np.mean([abs(r["model_at_truth"]["z"]) <= 0.674 for r in used])),
            "mean_z": float(np.mean([r["model_at_truth"]["z"] for r in used])),
            "mean_sd": float(np.mean([r["model_at_truth"]["sd"] for r in used])),
        },
        "mean_width_90": widths,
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
        cells = " | ".join(f"{summary['mean_width_90'][method][p]:.0%}" for p in PARAMETERS)
        print(f"| {method} | 90 % width / range | {cells} |")
    print(
        f"\n{summary['twins']} twins ({summary['skipped']} skipped: a measurement run failed; "
        f"{summary['not_measured']} not measured yet; {summary['not_kept']} outside the kept AoR)"
    )
