"""Offline benchmark of the surrogate candidate rules: the validation hit rate they would get.

There is no stored DEM data, and a default run costs ~30 min, so this benchmark replaces the
heap test by a synthetic "DEM": a smooth AoR response fitted to real f = 8 heap runs (see
--fit), heteroscedastic Gaussian seed noise (mean ~0.8 deg, as measured at f = 8), and runs
that time out as e -> 1 (plus a 1 % background of random failures). Synthetic is not DEM: the
response is smoother than the heap test, the noise exactly Gaussian and the failure region
exactly known; the numbers compare rules, they do not predict the default run's hit rate.

Each *world* (a seed) reproduces the default workflow's surrogate part: an 80-run Latin
hypercube training design over the surrogate box; GrainLearning's 4 x 12 runs (the project's
own filter, `demcal.calibrate.grainlearning.run_iteration`, on the synthetic DEM); then per
*arm* two rounds (round 0 and one active-learning round) of: train the NN (search 12, 400
epochs) and the RF (200 trees), choose K = 8 candidates each, run 2 replicates per candidate,
and judge them with `demcal.validation.validation_table` (every replicate ok and the replicate
mean within 1 deg of the target). Arms:

- ``today``: the rule before this benchmark: LHS + this model's earlier validation runs,
  one 80/20 split, the single best NN (Adam step 0.001), a plain forest, |prediction - target|
  tolerance ladder from 0.1 % of the target, failure classifier at P_fail > 0.5, min distance
  0.05, 20,000 kept grid points.
- ``pooled-tolerance``: the new training (LHS and GrainLearning runs split 70/15/15, both
  models' validation runs always train, NN ensemble of 5 at step 0.01, RF on a quadratic
  trend) with the old tolerance rule.
- ``pooled-probability``: the new training with the default candidate rule (probability of a
  valid validation from mean, uncertainty, seed noise and failure classifier; support
  criterion).

    python benchmarks/bench_candidates.py --worlds 10 --out results/bench_candidates/runs.jsonl
    python benchmarks/bench_candidates.py --summary results/bench_candidates/runs.jsonl
    python benchmarks/bench_candidates.py --fit results/real/tables/*.csv   # refit the truth
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import norm

from demcal.calibrate.grainlearning import FilterSettings, run_iteration
from demcal.calibrate.sampling import unit_samples
from demcal.calibrate.tables import TABLE_COLUMNS, write_table
from demcal.materials import load_material
from demcal.parameters import PARAMETERS, ParameterRanges
from demcal.surrogate.dataset import load_dataset
from demcal.surrogate.settings import CandidateSettings, NNSettings, RFSettings
from demcal.surrogate.stages import candidates as candidates_stage
from demcal.surrogate.stages import train as train_stage
from demcal.validation import validation_table

REPO = Path(__file__).resolve().parents[1]
MATERIAL = REPO / "config" / "materials" / "limestone.yaml"
GL_RANGES = ParameterRanges((0.5, 0.0, 0.0, 0.0), (1.0, 1.0, 1.0, 1.0))  # attempt "default"

#: Parameters of the synthetic AoR response (deg): "fitted" by --fit (least squares) to the 93
#: ok f = 8 runs of 2026-12-15 (80-run LHS of the surrogate box, results/real/tables/train.csv,
#: and the 15 scale-study runs of sets A-E), RMSE 2.6 deg; "hand" set by eye to the first ~30 of
#: them (RMSE 5.7 deg against all 93), the world the candidate rule was tuned in.
TRUTHS = {
    "fitted": {
        "base": 4.1737,
        "friction": 42.1134,
        "k_sliding": 0.0893,
        "rolling_share": 0.2911,
        "k_rolling": 0.1125,
        "cohesion": 39.739,
        "k_bond": 0.4946,
        "bond_power": 1.3852,
        "cohesion_rolling": 0.5147,
        "restitution": -7.3675,
        "cap": 75.1256,
    },
}
TRUTHS["hand"] = {
    "base": 18.0,
    "friction": 36.0,
    "k_sliding": 0.25,
    "rolling_share": 0.28,
    "k_rolling": 0.3,
    "cohesion": 30.0,
    "k_bond": 0.3,
    "bond_power": 1.5,
    "cohesion_rolling": 0.65,
    "restitution": -3.0,
    "cap": 76.0,
}
TRUTH = dict(TRUTHS["fitted"])
TRUTH_NAME = ["fitted"]


def truth_aor(params: np.ndarray, t: dict | None = None) -> np.ndarray:
    """Mean AoR of the synthetic DEM at physical parameters (n, 4)."""
    t = TRUTH if t is None else t
    p = np.atleast_2d(np.asarray(params, dtype=float))
    e, mu_s, mu_r, bo = p.T
    rolling = 1.0 - np.exp(-mu_r / t["k_rolling"])
    friction = (1.0 - np.exp(-mu_s / t["k_sliding"])) * (
        1.0 - t["rolling_share"] + t["rolling_share"] * rolling
    )
    cohesion = (1.0 - np.exp(-((np.maximum(bo, 0.0) / t["k_bond"]) ** t["bond_power"]))) * (
        1.0 - t["cohesion_rolling"] + t["cohesion_rolling"] * rolling
    )
    raw = (
        t["base"]
        + t["friction"] * friction
        + t["cohesion"] * cohesion
        + t["restitution"] * (e - 0.75)
    )
    # a soft cap: a heap cannot get steeper than its casing lets it stand
    return t["cap"] - 2.0 * np.logaddexp(0.0, (t["cap"] - raw) / 2.0)


def noise_sd(params: np.ndarray) -> np.ndarray:
    """Seed noise (deg): 0.65 deg for a cohesionless heap at e = 0.75, more for cohesive and
    bouncy ones (~0.8 deg on average over the box)."""
    p = np.atleast_2d(np.asarray(params, dtype=float))
    cohesive = 1.0 - np.exp(-((np.maximum(p[:, 3], 0.0) / 0.3) ** 1.5))
    return 0.65 + 0.3 * cohesive + 0.4 * (p[:, 0] - 0.75)


def failure_probability(params: np.ndarray) -> np.ndarray:
    """Timeouts as e -> 1 (half of the runs at e = 0.975), plus 1 % random failures."""
    e = np.atleast_2d(np.asarray(params, dtype=float))[:, 0]
    return 0.01 + 0.99 / (1.0 + np.exp(-(e - 0.975) / 0.008))


def simulate(params: np.ndarray, seeds: np.ndarray, rng) -> pd.DataFrame:
    """An AoR table (the heap stage's columns) of synthetic DEM runs.

    `rng` is a Generator, or an int (the world): then each run's outcome is a function of the
    world, its parameters and its seed alone, so two arms that validate the same point with
    the same seed see the same DEM result (common random numbers).
    """
    params = np.atleast_2d(np.asarray(params, dtype=float))
    n = len(params)
    if isinstance(rng, int | np.integer):
        draws = np.array(
            [
                np.random.default_rng(
                    [int(rng), int(seed), *np.round(np.abs(row) * 1e9).astype(np.int64)]
                ).random(2)
                for row, seed in zip(params, seeds, strict=True)
            ]
        ).reshape(n, 2)
        uniform, normal = draws[:, 0], norm.ppf(draws[:, 1])
    else:
        uniform, normal = rng.random(n), rng.normal(0.0, 1.0, n)
    failed = uniform < failure_probability(params)
    aor = truth_aor(params) + normal * noise_sd(params)
    frame = pd.DataFrame(params, columns=list(PARAMETERS))
    frame.insert(0, "run", np.arange(n))
    frame["seed"] = np.asarray(seeds, dtype=int)
    frame["status"] = np.where(failed, "timeout", "ok")
    frame["reason"] = np.where(failed, "simulated time limit", "")
    frame["aor"] = np.where(failed, np.nan, aor)
    frame["aor_first"] = frame["aor"]
    frame["aor_profile"] = frame["aor"] - 15.0
    frame["particles_inserted"] = 1852
    frame["particles_kept"] = 480
    frame["sim_time"] = np.where(failed, 1.0, 0.22)
    frame["wall_time"] = np.where(failed, 40.0, 9.0)
    return frame.loc[:, list(TABLE_COLUMNS)]


def grainlearning_tables(target: float, seed: int, rng) -> list[pd.DataFrame]:
    """4 iterations of 12 runs of the project's filter on the synthetic DEM."""
    tables, settings, previous = [], FilterSettings(), None
    theta = GL_RANGES.from_unit(unit_samples("halton", 12, 4))
    for k in range(4):
        table = simulate(theta, 100 * k + np.arange(12), rng)
        tables.append(table)
        if k == 3:
            break
        result = run_iteration(
            theta,
            table["aor"].to_numpy(),
            np.array([target]),
            GL_RANGES,
            settings,
            12,
            seed + k,
            sigma_previous=None if previous is None else previous.sigma.sigma,
            proposal=None if previous is None else previous.mixture,
        )
        previous, theta = result, result.next_samples
    return tables


#: arm -> (training, candidate options, training options). "today" trains on the LHS design
#: plus this model's own validation runs with one 80/20 split and the single best NN;
#: "pooled" on LHS + GrainLearning (split) and both models' validation runs (train only).
ARMS = {
    "today": ("today", {"rule": "tolerance", "keep": 20_000}, {}),
    "pooled-tolerance": ("pooled", {"rule": "tolerance"}, {}),
    "pooled-probability": ("pooled", {}, {}),
}


def _parse_variant(text: str) -> tuple[str, tuple]:
    """NAME:key=value,... (candidate options; nn./rf. prefixes: training options)."""
    name, _, spec = text.partition(":")
    cand, train = {}, {}
    for item in filter(None, spec.split(",")):
        key, _, value = item.partition("=")
        value = json.loads(value) if value[:1].isdigit() or value in ("true", "false") else value
        if key.startswith(("nn.", "rf.")):
            train[key] = value
        else:
            cand[key] = value
    return name, ("pooled", cand, train)


def _train(kind, training, material, tables, train_only, seed, epochs, options, cache: Path):
    """Train (or load from `cache`, keyed by the inputs) one model; returns its file and fit."""
    import hashlib

    values = {k.split(".", 1)[1]: v for k, v in options.items() if k.startswith(kind + ".")}
    if training == "today":  # the single best NN at the old step size; a plain forest
        values = {"ensemble_size": 1, "learning_rate": 0.001} if kind == "nn" else {"trend": "none"}
    if kind == "nn":
        settings = NNSettings.from_values({"epochs": epochs, **values})
    else:
        settings = RFSettings.from_values(values)
    text = json.dumps([kind, training, seed, settings.as_dict()])
    text += "".join(Path(t).read_text() for t in [*tables, "|", *train_only] if t != "|")
    key = hashlib.sha1(text.encode()).hexdigest()[:16]
    path = cache / f"{key}.{'pt' if kind == 'nn' else 'joblib'}"
    info = cache / f"{key}.json"
    if path.exists() and info.exists():
        return path, json.loads(info.read_text())
    ranges = material.surrogate_ranges
    if training == "today":
        # one 80/20 split of every table (validation runs included)
        data = load_dataset(
            tables + train_only, ranges, seed, validation_fraction=0.2, test_fraction=0.0
        )
        if kind == "nn":
            from demcal.surrogate.nn import search_nn

            model, metrics = search_nn(data, settings, seed=seed)
        else:
            from demcal.surrogate.rf import train_rf

            model, metrics = train_rf(data, settings, seed=seed)
    else:
        trained = train_stage(
            kind, material, settings, tables=tables, train_only_tables=train_only, seed=seed
        )
        model, metrics = trained.model, trained.metrics
    model.save(path, {"lower": list(ranges.lower), "upper": list(ranges.upper)})
    fit = {"validation_mae": metrics["validation_mae"], "test_mae": metrics.get("test_mae")}
    info.write_text(json.dumps(fit))
    return path, fit


def run_world(world: int, target: float, arms: dict, epochs: int, out: Path, done: set) -> None:
    material = load_material(MATERIAL)
    ranges = material.surrogate_ranges
    rng = np.random.default_rng(world)
    lhs = simulate(ranges.from_unit(unit_samples("lhs", 80, 4, seed=world)), np.arange(80), rng)
    gl = grainlearning_tables(target, 1000 + world, rng)
    cache = out.parent / "cache"
    cache.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        write_table(tmp / "train.csv", lhs)
        for k, table in enumerate(gl):
            write_table(tmp / f"gl_{k}.csv", table)
        gl_paths = [str(tmp / f"gl_{k}.csv") for k in range(len(gl))]
        for arm, (training, cand_options, train_options) in arms.items():
            validations: dict[str, list[str]] = {"nn": [], "rf": []}
            for r in range(2):
                for kind in ("nn", "rf"):
                    key = (world, target, arm, kind, r)
                    t0 = time.perf_counter()
                    if training == "today":
                        tables, train_only = [str(tmp / "train.csv")], validations[kind]
                        exclude = validations[kind]
                    else:
                        tables = [str(tmp / "train.csv"), *gl_paths]
                        train_only = validations["nn"] + validations["rf"]
                        exclude = train_only
                    failure = tables + train_only
                    model_path, fit = _train(
                        kind,
                        training,
                        material,
                        tables,
                        train_only,
                        world,
                        epochs,
                        train_options,
                        cache,
                    )
                    settings = CandidateSettings.from_values({"k": 8, **cand_options}, kind=kind)
                    result = candidates_stage(
                        material,
                        model_path,
                        settings,
                        target=target,
                        packing_seed=5000 + 10 * r,
                        exclude_tables=exclude,
                        failure_tables=failure,
                    )
                    samples = result.samples
                    runs = simulate(
                        samples[list(PARAMETERS)].to_numpy(), samples["seed"].to_numpy(), world
                    )
                    path = tmp / f"{arm}_{kind}_val{r}.csv"
                    write_table(path, runs)
                    validations[kind].append(str(path))
                    if key in done:
                        continue
                    frame, summary = validation_table(
                        result.candidates, runs, target, 1.0, method=kind
                    )
                    cand = result.candidates
                    truth = truth_aor(cand[list(PARAMETERS)].to_numpy())
                    row = {
                        "world": world,
                        "truth": TRUTH_NAME[0],
                        "target": target,
                        "arm": arm,
                        "model": kind,
                        "round": r,
                        "n_valid": summary["n_valid"],
                        "n_candidates": summary["n_candidates"],
                        "hit_rate": summary["hit_rate"],
                        "failed_runs": summary["failed_runs"],
                        "candidates_with_failure": int((frame["n_failed"] > 0).sum()),
                        "predicted_hit_rate": result.summary["predicted_hit_rate"],
                        "true_abs_error_mean": float(np.mean(np.abs(truth - target))),
                        "true_within_0.5": int(np.sum(np.abs(truth - target) <= 0.5)),
                        "fallback": result.summary["fallback"],
                        "threshold_used": result.summary["threshold_used"],
                        "distinct_spread": float(
                            np.max(
                                np.linalg.norm(
                                    ranges.to_unit(cand[list(PARAMETERS)].to_numpy())[:, None]
                                    - ranges.to_unit(cand[list(PARAMETERS)].to_numpy())[None],
                                    axis=2,
                                )
                            )
                        ),
                        "candidates": [
                            {
                                "unit": [round(float(u), 4) for u in unit],
                                "predicted": round(float(c["predicted_aor"]), 3),
                                "std": round(float(c["predicted_std"]), 3),
                                "p_valid": round(float(c["p_valid"]), 3),
                                "p_fail": round(float(c["failure_probability"]), 3),
                                "support": round(float(c["support_distance"]), 3),
                                "truth": round(float(t), 3),
                                "dem_mean": None if np.isnan(m) else round(float(m), 3),
                                "valid": bool(v),
                            }
                            for unit, (_, c), t, m, v in zip(
                                ranges.to_unit(cand[list(PARAMETERS)].to_numpy()),
                                cand.iterrows(),
                                truth,
                                frame["dem_aor_mean"],
                                frame["valid"],
                                strict=True,
                            )
                        ],
                        "validation_mae": fit["validation_mae"],
                        "test_mae": fit["test_mae"],
                        "seconds": time.perf_counter() - t0,
                        "load": os.getloadavg()[0],
                    }
                    with out.open("a") as handle:
                        handle.write(json.dumps(row) + "\n")
                    print(json.dumps(row), flush=True)


def summary(paths: list[str]) -> str:
    runs = pd.concat([pd.read_json(p, lines=True) for p in paths], ignore_index=True)
    runs["truth"] = runs["truth"].fillna("hand") if "truth" in runs else "hand"
    rows = []
    groups = runs.groupby(["truth", "target", "arm", "model"], sort=False)
    for (truth, target, arm, model), g in groups:
        per_world = g.groupby("world").agg(valid=("n_valid", "sum"), tried=("n_candidates", "sum"))
        rate = per_world["valid"] / per_world["tried"]
        rows.append(
            {
                "truth": truth,
                "target": target,
                "arm": arm,
                "model": model,
                "worlds": len(per_world),
                "hit rate": f"{rate.mean():.0%} +- {rate.std(ddof=1) / np.sqrt(len(rate)):.0%}"
                if len(rate) > 1
                else f"{rate.mean():.0%}",
                "round 0": f"{g[g['round'] == 0]['hit_rate'].mean():.0%}",
                "round 1": f"{g[g['round'] == 1]['hit_rate'].mean():.0%}",
                "predicted": f"{g['predicted_hit_rate'].mean():.0%}",
                "failed runs / world": round(g.groupby("world")["failed_runs"].sum().mean(), 2),
                "true |AoR - T|": round(g["true_abs_error_mean"].mean(), 2),
                "spread": round(g["distinct_spread"].mean(), 2),
                "test MAE": round(g["test_mae"].dropna().mean(), 2)
                if g["test_mae"].notna().any()
                else "-",
            }
        )
    return pd.DataFrame(rows).to_markdown(index=False)


def fit(paths: list[str]) -> None:
    """Least-squares fit of TRUTH's parameters to real AoR tables (ok rows)."""
    from scipy.optimize import least_squares

    tables = pd.concat([pd.read_csv(p) for p in paths], ignore_index=True)
    ok = tables[(tables["status"] == "ok") & tables["aor"].notna()]
    x, y = ok[list(PARAMETERS)].to_numpy(float), ok["aor"].to_numpy(float)
    keys = list(TRUTH)
    start = np.array([TRUTH[k] for k in keys])

    def residual(v):
        return truth_aor(x, dict(zip(keys, v, strict=True))) - y

    lower = [0, 0, 0.01, 0, 0.01, 0, 0.01, 0.5, 0, -20, 50]
    upper = [40, 80, 2, 1, 2, 80, 2, 4, 1, 20, 90]
    res = least_squares(residual, start, bounds=(lower, upper))
    print(
        f"{len(y)} ok rows; rmse start {np.sqrt(np.mean(residual(start) ** 2)):.2f} deg, "
        f"fitted {np.sqrt(np.mean(res.fun**2)):.2f} deg"
    )
    print(json.dumps({k: round(float(v), 4) for k, v in zip(keys, res.x, strict=True)}, indent=4))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=10)
    parser.add_argument("--first-world", type=int, default=0)
    parser.add_argument("--targets", type=float, nargs="+", default=[33.0])
    parser.add_argument("--arms", nargs="*", default=list(ARMS), choices=list(ARMS))
    parser.add_argument(
        "--variant",
        action="append",
        default=[],
        help="extra arm NAME:key=value,... (candidate options; nn.key / rf.key: training)",
    )
    parser.add_argument("--epochs", type=int, default=400, help="NN epochs (default config)")
    parser.add_argument("--truth", choices=sorted(TRUTHS), default="fitted")
    parser.add_argument("--out", default="results/bench_candidates/runs.jsonl")
    parser.add_argument("--summary", nargs="*", help="summarise JSONL files and exit")
    parser.add_argument("--fit", nargs="*", help="fit TRUTH to real AoR tables and exit")
    args = parser.parse_args()
    if args.summary:
        print(summary(args.summary))
        return
    if args.fit:
        fit(args.fit)
        return
    import torch

    torch.set_num_threads(1)
    TRUTH.clear()
    TRUTH.update(TRUTHS[args.truth])
    TRUTH_NAME[0] = args.truth
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    done = set()
    if out.exists():
        for line in out.read_text().splitlines():
            r = json.loads(line)
            done.add((r["world"], r["target"], r["arm"], r["model"], r["round"]))
    print(
        json.dumps(
            {
                "machine": platform.platform(),
                "cpus": os.cpu_count(),
                "load": os.getloadavg(),
                "date": time.strftime("%Y-%m-%d %H:%M"),
            }
        )
    )
    arms = {a: ARMS[a] for a in args.arms} | dict(map(_parse_variant, args.variant))
    for target in args.targets:
        for world in range(args.first_world, args.first_world + args.worlds):
            run_world(world, target, arms, args.epochs, out, done)


if __name__ == "__main__":
    main()
