"""Calibrate Lethe's glass beads on its drum: demcal's lab drum, a drum-only posterior, refined by
DEM where it lives and checked by DEM at its draws.

The material is config/materials/lethe_glass_beads.yaml (drum AoR 26 deg, uncertainty 1 deg
assumed; Bo fixed at 0 by its prior); the drum is Lethe's, built as in studies.lethe_drum. The
workflow does not take a drum-only material (the heap is its primary test), so this study runs
the posterior stage's own pieces (demcal.posterior: the error model, importance sampling,
verdicts; the refinement waves' point choice and check, demcal.posterior.refine):

1. design: --design Latin-hypercube points over the box (Bo at its prior's 0), one run each;
2. waves: at most --waves times, the posterior of every run so far, then --wave-points of its
   plausible draws (half spread along its long directions, half where the emulator is least
   sure), one fresh seed each; a wave whose runs pass the check against the posterior before it
   ends the loop, as in the workflow;
3. check: --check-draws random draws of the final posterior, one fresh seed each, against the
   measurement and the error model's predicted spread;
4. family: the final posterior's --candidates spread candidates, 3 seeds each; a candidate is
   valid when all three finished and their mean lies within --tolerance of 26 deg.

The drum's AoR is read by --measure: `end_wall` (Lethe's own measure, re-implemented in
studies.lethe_drum), `surface` (demcal's free-surface slope over the whole depth) or
`centre_of_mass`. Every run is one JSON line in --out; an interrupted study resumes and reruns
nothing (the posteriors are deterministic, so the points of a stage come out the same).

    export NUMBA_NUM_THREADS=1
    python -m studies.lethe_calibration run --jobs 2 --out docs/data/lethe_calibration.jsonl
    python -m studies.lethe_calibration summary docs/data/lethe_calibration.jsonl \\
        --json docs/data/lethe_calibration.json

--variant steadier runs every drum with the steadier test (10 windows within 0.5 deg) instead of
Lethe's set-up; it compares Lethe's answer with the `steadier` rows of lethe_drum.jsonl.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import qmc

from demcal import schemas
from demcal.parameters import PARAMETERS
from demcal.posterior import refine
from demcal.posterior.candidates import spread_candidates
from demcal.posterior.likelihood import log_likelihood, one_scale_term
from demcal.posterior.stage import PREDICTION_COLUMNS, cheap_emulator, ok_runs, reference_posterior
from studies.lethe_drum import LETHE, MEASURED, glass_beads, lethe_row

DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "lethe_calibration.jsonl"
#: --measure -> the run row's column
MEASURES = {"end_wall": "end_wall_angle", "surface": "aor_surface", "centre_of_mass": "aor"}
#: first packing seed of each stage (a run's seed: this + its index)
SEEDS = {"design": 1000, "wave": 2000, "check": 3000, "family": 4000}
FAMILY_SEEDS = 3
#: --variant: the drum protocols a calibration can run (Lethe's set-up; its steadier test)
PROTOCOLS = ("lethe", "steadier")
POSTERIOR_SEED, N_POINTS = 0, 2**17


def box() -> tuple[np.ndarray, np.ndarray]:
    ranges = glass_beads().surrogate_ranges
    return np.asarray(ranges.lower, dtype=float), np.asarray(ranges.upper, dtype=float)


def design_points(n: int, seed: int = 7) -> pd.DataFrame:
    """n Latin-hypercube points over the box's free parameters; fixed ones at their value."""
    lo, hi = box()
    fixed = glass_beads().fixed_parameters()
    free = [i for i, p in enumerate(PARAMETERS) if p not in fixed]
    unit = qmc.LatinHypercube(d=len(free), seed=seed).random(n)
    points = np.tile([fixed.get(p, 0.0) for p in PARAMETERS], (n, 1)).astype(float)
    points[:, free] = lo[free] + unit * (hi[free] - lo[free])
    return pd.DataFrame(points, columns=list(PARAMETERS))


def run_table(rows: list[dict], stages, measure: str) -> pd.DataFrame:
    """The posterior's run table of the rows of `stages`: parameters, seed, status and the
    chosen measure as drum_aor (and as aor, for refine.check). A run without that measure is
    left out by the posterior's and the check's own `ok and finite` filters."""
    picked = [r for r in rows if r["stage"] in stages]
    table = pd.DataFrame([r["parameters"] for r in picked], columns=list(PARAMETERS))
    table["seed"] = [r["seed"] for r in picked]
    table["status"] = table["drum_status"] = [r["status"] for r in picked]
    value = pd.to_numeric(pd.Series([r.get(MEASURES[measure]) for r in picked]), errors="coerce")
    table["aor"] = table["drum_aor"] = value.to_numpy(dtype=float)
    table["wall_time"] = [r.get("wall_time") for r in picked]
    return table


def posterior(runs: pd.DataFrame) -> dict:
    """The drum-only posterior of `runs` and what it predicts at its draws: the document, the
    draws with PREDICTION_COLUMNS (offset 0: the drum has one scale), the emulator."""
    lo, hi = box()
    beads = glass_beads()
    measurement = beads.measurements[0]
    doc, draws, _ = reference_posterior(
        runs, None, lo, hi, 1.0, 1.0, [measurement], n_points=N_POINTS,
        seed=POSTERIOR_SEED, n_candidates=0, priors=beads.priors,
    )  # fmt: skip
    # the same emulator the posterior fitted (same runs and seed), for its predictions
    gp, _ = cheap_emulator(ok_runs(runs, "drum_aor"), "drum_aor", lo, hi, POSTERIOR_SEED, False)
    frame = pd.DataFrame(draws, columns=list(PARAMETERS))
    frame = pd.concat([frame, predictions(gp, draws, measurement.uncertainty)], axis=1)
    return {"document": doc, "draws": frame, "gp": gp}


def predictions(gp, theta, sigma_meas: float) -> pd.DataFrame:
    """One fresh drum run's predicted mean and sd at theta, in the columns the waves' point
    choice and check read (demcal.posterior.stage.draw_predictions; no offset)."""
    mu, s = gp.predict(np.asarray(theta, dtype=float))
    run_sd = np.sqrt(s**2 + gp.seed_noise**2)
    values = (mu, run_sd, s, 0 * mu, 0 * mu, mu, run_sd, np.sqrt(run_sd**2 + sigma_meas**2))
    return pd.DataFrame(dict(zip(PREDICTION_COLUMNS, values, strict=True)))


def _run(task: tuple[str, int, int, dict, str]) -> dict:
    stage, index, seed, parameters, variant = task
    row = lethe_row(seed, variant, parameters)
    return {"stage": stage, "index": index, **row}


def run_stage(
    rows, out: Path, stage: str, points: pd.DataFrame, seeds, jobs: int, variant: str
) -> None:
    """Run the points of `stage` not yet in `rows` (appending each to `out` as it finishes) with
    the drum protocol of `variant` (studies.lethe_drum.VARIANTS)."""
    done = {r["index"] for r in rows if r["stage"] == stage}
    tasks = [
        (stage, i, int(seeds[i]), {p: float(points[p].iloc[i]) for p in PARAMETERS}, variant)
        for i in range(len(points))
        if i not in done
    ]
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for row in pool.map(_run, tasks):
            rows.append(row)
            with out.open("a") as f:
                f.write(json.dumps(row) + "\n")
            print(stage, row["index"], row["status"], row.get("end_wall_angle"), flush=True)


def plan(rows: list[dict], args) -> list[tuple[str, pd.DataFrame, np.ndarray, dict | None]]:
    """The study's stages in order, as far as the rows so far decide them: (stage, points,
    seeds, the posterior the points were drawn from). Stops at the first stage whose runs are
    not all in `rows` (its points are known; the next stage's are not yet)."""
    stages = []
    design = design_points(args.design)
    stages.append(("design", design, SEEDS["design"] + np.arange(len(design)), None))
    fitted = ["design"]
    for k in range(1, args.waves + 1):
        if not _complete(rows, stages[-1]):
            return stages
        if k > 1 and wave_check(rows, stages[-1], args)["passed"]:
            break
        before = posterior(run_table(rows, fitted, args.measure))
        points, _, _ = refine.wave_points(
            before["draws"], box(), MEASURED, args.wave_points, 0, refine_cut(), seed=k,
            length_scales=before["gp"].hyperparameters()["length_scales"],
        )  # fmt: skip
        seeds = SEEDS["wave"] + 100 * k + np.arange(len(points))
        stages.append((f"wave_{k}", points, seeds, before))
        fitted.append(f"wave_{k}")
    if not _complete(rows, stages[-1]):
        return stages
    final = posterior(run_table(rows, fitted, args.measure))
    check_points = refine.random_points(final["draws"], args.check_draws, seed=1)
    stages.append(("check", check_points, SEEDS["check"] + np.arange(len(check_points)), final))
    draws = final["draws"][list(PARAMETERS)].to_numpy()
    picks = spread_candidates(draws, box(), args.candidates, rng_seed=POSTERIOR_SEED)
    family = pd.DataFrame(np.repeat(picks, FAMILY_SEEDS, axis=0), columns=list(PARAMETERS))
    stages.append(("family", family, SEEDS["family"] + np.arange(len(family)), final))
    return stages


def refine_cut() -> float:
    """The workflow's implausibility cut (config posterior.implausibility_cut's default)."""
    spec = schemas.load("config")["properties"]["posterior"]["properties"]
    return float(spec["implausibility_cut"]["default"])


def _complete(rows, stage) -> bool:
    name, points = stage[0], stage[1]
    return len({r["index"] for r in rows if r["stage"] == name}) >= len(points)


def wave_check(rows, stage, args) -> dict:
    """A wave's runs against what the posterior before it predicted for them (the loop's
    criterion): refine.check at the calibration scale (offset 0)."""
    name, points, _, before = stage
    table = run_table(rows, [name], args.measure).sort_values("seed").reset_index(drop=True)
    preds = predictions(before["gp"], points[list(PARAMETERS)].to_numpy(), _sigma_meas())
    preds = pd.concat([points[list(PARAMETERS)].reset_index(drop=True), preds], axis=1)
    return refine.check(preds, table, MEASURED, args.tolerance, "calibration")


def _sigma_meas() -> float:
    return glass_beads().measurements[0].uncertainty


def run(args) -> int:
    out = Path(args.out)
    rows = [json.loads(line) for line in out.read_text().splitlines()] if out.exists() else []
    other = {r.get("variant", "lethe") for r in rows} - {args.variant}
    if other:
        raise SystemExit(f"{out}: its runs use the protocol {sorted(other)}, not {args.variant}")
    while True:
        stages = plan(rows, args)
        pending = [s for s in stages if not _complete(rows, s)]
        if not pending:
            return 0
        name, points, seeds, _ = pending[0]
        run_stage(rows, out, name, points, seeds, args.jobs, args.variant)


def _interval(doc: dict, p: str) -> list[float]:
    return [doc["intervals"][p]["p05"], doc["intervals"][p]["p95"]]


def summary(path: str, args) -> dict:
    rows = [json.loads(line) for line in Path(path).read_text().splitlines()]
    stages = plan(rows, args)
    names = [s[0] for s in stages]
    if any(not _complete(rows, s) for s in stages) or "family" not in names:
        raise SystemExit(f"{path}: the study is not finished (stages {', '.join(names)})")
    by_name = {s[0]: s for s in stages}
    final = by_name["check"][3]
    doc = final["document"]
    waves = [n for n in names if n.startswith("wave_")]
    check_stage = by_name["check"]
    check_table = run_table(rows, ["check"], args.measure).sort_values("seed")
    check_preds = pd.concat(
        [
            check_stage[1][list(PARAMETERS)].reset_index(drop=True),
            predictions(final["gp"], check_stage[1][list(PARAMETERS)].to_numpy(), _sigma_meas()),
        ],
        axis=1,
    )
    check = refine.check(
        check_preds, check_table.reset_index(drop=True), MEASURED, args.tolerance, "reference"
    )
    family = family_table(rows, args)
    result = {
        "command": " ".join(["python -m studies.lethe_calibration", *sys.argv[1:]]),
        "material": "config/materials/lethe_glass_beads.yaml",
        "measure": args.measure,
        "measured": MEASURED,
        "tolerance": args.tolerance,
        "cpu": rows[0].get("cpu"),
        "dates": [min(r["time"] for r in rows), max(r["time"] for r in rows)],
        "runs": cost(rows),
        "waves": [
            {k: v for k, v in wave_check(rows, by_name[w], args).items() if k != "rows"}
            for w in waves
        ],
        "posterior": {
            "intervals90": {p: _interval(doc, p) for p in PARAMETERS},
            "width90_fraction": {p: doc["intervals"][p]["width90_fraction"] for p in PARAMETERS},
            "verdicts": {p: doc["verdicts"][p]["verdict"] for p in PARAMETERS},
            "ridges": doc.get("ridges", []),
            "total_sobol": {p: doc["sensitivity"]["drum_aor"][p]["ST"] for p in PARAMETERS},
            "emulator": doc["error_model"]["emulators"]["drum_aor"],
            "sampling": {k: doc["sampling"][k] for k in ("ess", "converged")},
        },
        "predictive_check": {k: v for k, v in check.items() if k != "rows"},
        "check_runs": check["rows"],
        "family": family,
        "lethe": lethe_point(final, family, args),
        "measures_at_check_draws": measure_differences(rows, ["check", "family"]),
    }
    return result


def cost(rows: list[dict]) -> dict:
    """Runs per stage and status, and their CPU and wall seconds (each run's own)."""
    frame = pd.DataFrame(rows)
    return {
        "total": len(frame),
        "by_stage": frame.groupby(frame["stage"].str.replace(r"_\d+$", "", regex=True))
        .size()
        .to_dict(),
        "status": frame["status"].value_counts().to_dict(),
        "cpu_s": float(frame["cpu_time"].sum()),
        "cpu_s_per_run": float(frame["cpu_time"].mean()),
        "dem_wall_s": float(frame["wall_time"].sum()),
        "particles": int(frame["particles"].median()),
    }


def family_table(rows, args) -> list[dict]:
    """Each spread candidate of the final posterior: its parameters, its 3 seeds' mean and std
    of the chosen measure, valid when all finished and the mean lies within the tolerance."""
    table = run_table(rows, ["family"], args.measure).sort_values("seed").reset_index(drop=True)
    out = []
    for c in range(len(table) // FAMILY_SEEDS):
        part = table.iloc[c * FAMILY_SEEDS : (c + 1) * FAMILY_SEEDS]
        ok = part["drum_status"] == "ok"
        mean = float(part["drum_aor"][ok].mean()) if ok.any() else None
        out.append(
            {
                "parameters": {p: float(part[p].iloc[0]) for p in PARAMETERS},
                "seeds_ok": int(ok.sum()),
                "mean": mean,
                "std": float(part["drum_aor"][ok].std(ddof=1)) if ok.sum() > 1 else None,
                "valid": bool(ok.all() and abs(mean - MEASURED) <= args.tolerance),
            }
        )
    return out


def lethe_point(final: dict, family: list[dict], args) -> dict:
    """Where Lethe's own answer stands: inside each parameter's 90 % interval; the posterior
    mass of the region more plausible than it (it lies inside the 90 % highest-density region
    when that mass is below 0.9); the emulator's prediction there against demcal's DEM runs at
    it (docs/data/lethe_drum.jsonl); its distance to the nearest valid family member (unit box,
    the free parameters)."""
    doc, draws, gp = final["document"], final["draws"], final["gp"]
    theta = np.array([[LETHE[p] for p in PARAMETERS]])
    sigma = _sigma_meas()
    terms = [_drum_term(gp, sigma)]
    at_lethe = log_likelihood(terms, theta)[0]
    at_draws = log_likelihood(terms, draws[list(PARAMETERS)].to_numpy())
    predicted = predictions(gp, theta, sigma).iloc[0]
    lethe_runs = pd.read_json(Path(DATA).with_name("lethe_drum.jsonl"), lines=True)
    variant = lethe_runs["variant"].fillna("lethe")  # rows older than the variants: Lethe's
    lethe_runs = lethe_runs[(variant == args.variant) & (lethe_runs["status"] == "ok")]
    lo, hi = box()
    fixed = glass_beads().fixed_parameters()
    free = np.array([p not in fixed for p in PARAMETERS])
    valid = [f for f in family if f["valid"]]
    unit = (theta[0] - lo) / np.where(free, hi - lo, 1.0)
    distances = [
        float(np.linalg.norm((np.array([f["parameters"][p] for p in PARAMETERS]) - lo)
                             / np.where(free, hi - lo, 1.0) - unit))
        for f in valid
    ]  # fmt: skip
    return {
        "parameters": LETHE,
        "inside_90_interval": {
            p: bool(_interval(doc, p)[0] <= LETHE[p] <= _interval(doc, p)[1])
            for p in PARAMETERS
            if free[PARAMETERS.index(p)]
        },
        "mass_more_plausible": float(np.mean(at_draws > at_lethe)),
        "predicted": float(predicted["reference_mean"]),
        "predicted_sd": float(predicted["reference_sd"]),
        "dem_runs": int(len(lethe_runs)),
        "dem_mean": float(lethe_runs[MEASURES[args.measure]].mean()),
        "nearest_valid_member_distance": min(distances) if distances else None,
    }


def _drum_term(gp, sigma_meas: float):
    return one_scale_term("drum_aor", MEASURED, gp.predict, sigma_meas, gp.seed_noise, 1)


def measure_differences(rows, stages) -> dict:
    """The three measures of the same runs against each other: mean and std of the differences
    end_wall - surface and surface - centre_of_mass (deg), over the ok runs of `stages`."""
    frame = pd.DataFrame([r for r in rows if r["stage"] in stages and r["status"] == "ok"])
    frame = frame.dropna(subset=list(MEASURES.values()))
    a = frame["end_wall_angle"] - frame["aor_surface"]
    b = frame["aor_surface"] - frame["aor"]
    return {
        "runs": len(frame),
        "end_wall_minus_surface": [float(a.mean()), float(a.std(ddof=1))],
        "surface_minus_centre_of_mass": [float(b.mean()), float(b.std(ddof=1))],
    }


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name in ("run", "summary"):
        p = sub.add_parser(name)
        if name == "run":
            p.add_argument("--out", default=str(DATA))
            p.add_argument("--jobs", type=int, default=1)
        else:
            p.add_argument("runs")
            p.add_argument("--json")
        p.add_argument("--measure", choices=sorted(MEASURES), default="end_wall")
        p.add_argument(
            "--variant",
            choices=PROTOCOLS,
            default="lethe",
            help="the drum protocol of every run (studies.lethe_drum.VARIANTS)",
        )
        p.add_argument("--design", type=int, default=24)
        p.add_argument("--waves", type=int, default=2)
        p.add_argument("--wave-points", type=int, default=8)
        p.add_argument("--check-draws", type=int, default=8)
        p.add_argument("--candidates", type=int, default=4)
        p.add_argument("--tolerance", type=float, default=1.0)
    return parser


def main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    if args.command == "run":
        return run(args)
    result = summary(args.runs, args)
    text = json.dumps(result, indent=1, default=float)
    if args.json:
        Path(args.json).write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
