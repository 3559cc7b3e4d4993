"""Scale study of the heap test: AoR, seed spread and cost against the size factor f.

The calibration runs the heap at a cheap size factor and transfers to the reference scale with
the law tan(AoR) = a + b / f (docs/heap_test.md, docs/scale_transfer.md); this study measures
the points that law is fitted to. For each f (smallest first), parameter set
(`studies.parameter_sets`) and packing seed it runs the heap test and appends one JSON line per
run to --out (default docs/data/scale_study.jsonl; runs already there are skipped, so a
stopped study resumes). --summary turns run files into the Markdown table of the docs; --fit
fits tan(AoR) = a + b / f per set (and with one b shared by all sets) for the primary and the
surface-fit measure. The Bond numbers of the sets mean F_max = Bo g m_a with m_a from
--adhesion-mass (default mercurydpm). One numba thread per process:

    NUMBA_NUM_THREADS=1 python -m studies.scale_study --sizes 6 8 10 12 15 --seeds 3 \
        --sets A B C D E
    python -m studies.scale_study --fit docs/data/scale_study.jsonl
    python -m studies.scale_study --summary docs/data/scale_study.jsonl
    python -m studies.scale_study --phases docs/data/heap_fill.jsonl docs/data/large_heaps.jsonl
"""

from __future__ import annotations

import argparse
import math
import os
import platform
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.heap import HeapConfig, run_heap_test
from demcal.posterior.target import TargetScale, fit_exponent
from demcal.scale.law import ScalePoint, fit_law, seed_error
from studies.parameter_sets import PARAMETER_SETS
from studies.runs import bulk_row, failed_runs, recorded, run_all, run_table

DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "scale_study.jsonl"


def add_heap_options(parser: argparse.ArgumentParser) -> None:
    """The options `heap_row` reads (the study's and `benchmarks.bench_heap`'s)."""
    parser.add_argument("--max-wall-time", type=float, default=3600.0)
    parser.add_argument("--max-sim-time", type=float, default=5.0)
    parser.add_argument(
        "--adhesion-mass",
        default="mercurydpm",
        choices=("mercurydpm", "d50_particle"),
        help="what the sets' Bond numbers mean (mercurydpm = 8x d50_particle)",
    )


def heap_fields(result: dict) -> dict:
    """A heap result's fields in a study row: AoRs, particles, simulated and per-phase cost,
    the pedestal radius and the column's and the heap's top (metres)."""
    geometry = result["geometry"]
    return {
        "aor": result["aor"],
        "aor_first": result["aor_first"],
        "aor_profile": result["aor_profile"],
        "particles_inserted": result["particles_inserted"],
        "particles_kept": result["particles_kept"],
        "sim_time": result["sim_time"]["total"],
        "phase_sim_time": result["sim_time"],
        "phase_cost": result.get("phase_cost"),
        "phase_engine_seconds": result.get("phase_engine_seconds"),
        "pedestal_radius": geometry["pedestal_radius"],
        "column_top": geometry.get("column_top"),
        "heap_top": geometry.get("heap_top"),
    }


def heap_row(material, name: str, f: float, seed: int, args, utc=False, **more) -> dict:
    """One heap run of set `name` at size factor f and packing seed `seed`: its JSON row (the
    format of docs/data/scale_study.jsonl). `args` gives max_wall_time, max_sim_time and
    adhesion_mass (`add_heap_options`); `more` are further heap settings (e.g. fill_height),
    which the row records beside adhesion_mass."""
    config = HeapConfig(
        size_factor=f,
        max_wall_time=args.max_wall_time,
        max_sim_time=args.max_sim_time,
        adhesion_mass=args.adhesion_mass,
        **more,
    )
    settings = {"adhesion_mass": args.adhesion_mass, **more}
    return bulk_row(run_heap_test, material, name, f, seed, config, settings, heap_fields, utc=utc)


def run(args) -> None:
    out = Path(args.out)
    if args.seed_counts and len(args.seed_counts) != len(args.sizes):
        raise SystemExit("--seed-counts needs one count per --sizes entry")
    # resume: skip runs already recorded
    run_all(heap_row, args, seed_counts=args.seed_counts, out=out, skip=recorded(out))


def summary(paths: list[str]) -> str:
    runs = pd.concat([pd.read_json(p, lines=True) for p in paths], ignore_index=True)
    if "cpu_time" not in runs:
        runs["cpu_time"] = float("nan")
    ok = runs[runs.status == "ok"]
    table = run_table(
        ok,
        seeds=("seed", "count"),
        inserted=("particles_inserted", "mean"),
        kept=("particles_kept", "mean"),
        wall_s=("wall_time", "mean"),
        cpu_s=("cpu_time", "mean"),
        sim_s=("sim_time", "mean"),
        aor_mean=("aor", "mean"),
        aor_std=("aor", "std"),
        aor_first_mean=("aor_first", "mean"),
        profile_mean=("aor_profile", "mean"),
        profile_std=("aor_profile", "std"),
    )
    return table.round(2).to_markdown() + failed_runs(
        runs, ["size_factor", "set", "seed", "status", "reason"]
    )


def fit_scale_law(means: pd.DataFrame) -> dict:
    """Weighted least squares of tan(AoR) = a + b / f over seed means (one row per f):
    `demcal.scale.law.fit_law` with the seed standard errors (rows with one seed get the
    median standard error of the set). Returns a, b, their standard errors, and the largest
    deviation of the fit from the points in degrees.
    """
    points = [
        ScalePoint(float(f), float(m), None if not np.isfinite(se) else float(se))
        for f, m, se in zip(means["size_factor"], means["mean"], means["se"], strict=True)
    ]
    law = fit_law(points)
    fitted = np.array([law.predict(p.f)[0] for p in points])
    cov = law.cov if law.cov is not None else np.full((2, 2), np.nan)
    return {
        "a": law.a,
        "a_se": float(np.sqrt(cov[0, 0])),
        "b": law.b,
        "b_se": float(np.sqrt(cov[1, 1])),
        "aor_limit": law.predict(math.inf)[0],
        "max_dev_deg": float(np.max(np.abs(fitted - np.array([p.mean for p in points])))),
        "chi2_per_dof": 0.0 if law.chi2_per_dof is None else law.chi2_per_dof,
        "points": law.points,
    }


def phase_table(paths: list[str]) -> str:
    """Where a heap run's time goes: per (f, set) of the ok runs that record their per-phase
    cost (runs from 2026-12-24 on; rows of the reference fill only where a file holds several),
    the runs, the grains inserted and kept, and per phase (fill, settle, measure) its share of
    the particle-timesteps and of the engine's seconds and its engine speed (M pts/s)."""
    runs = pd.concat([pd.read_json(p, lines=True) for p in paths], ignore_index=True)
    if "fill_height" in runs:
        runs = runs[runs["fill_height"].fillna(3.0) == 3.0]
    runs = runs[(runs.status == "ok") & runs["phase_cost"].notna()]
    rows = []
    for (f, name), part in runs.groupby(["size_factor", "set"]):
        row = {"f": f, "set": name, "runs": len(part)}
        row["inserted"] = part["particles_inserted"].mean()
        row["kept"] = part["particles_kept"].mean()
        for phase in ("fill", "settle", "measure"):
            steps = part["phase_cost"].map(lambda c, ph=phase: c[ph]["particle_steps"])
            seconds = part["phase_engine_seconds"].map(lambda c, ph=phase: c[ph])
            total_steps = part["phase_cost"].map(
                lambda c: sum(v["particle_steps"] for v in c.values())
            )
            total_seconds = part["phase_engine_seconds"].map(lambda c: sum(c.values()))
            row[f"{phase}_steps_%"] = 100 * (steps / total_steps).mean()
            row[f"{phase}_time_%"] = 100 * (seconds / total_seconds).mean()
            row[f"{phase}_mpts_per_s"] = (steps / seconds).mean() / 1e6
        row["cpu_s"] = part["cpu_time"].mean()
        rows.append(row)
    return pd.DataFrame(rows).round(1).to_markdown(index=False)


def scale_fits(paths: list[str], measure: str = "aor") -> str:
    """Markdown tables of the per-set fits and of a fit with one b shared by every set."""
    runs = pd.concat([pd.read_json(p, lines=True) for p in paths], ignore_index=True)
    ok = runs[runs.status == "ok"]
    grouped = ok.groupby(["set", "size_factor"])[measure]
    means = grouped.agg(["mean", "std", "count"]).reset_index()
    means["se"] = means["std"] / np.sqrt(means["count"])
    rows = []
    for name, part in means.groupby("set"):
        if part["size_factor"].nunique() >= 3:
            rows.append({"set": name, **fit_scale_law(part)})
    table = pd.DataFrame(rows)
    text = f"Fits of tan({measure}) = a + b / f per set:\n\n" + table.round(4).to_markdown(
        index=False
    )
    # one b for all sets, one a per set: does b depend on the parameters?
    sets = sorted(table["set"]) if len(table) else []
    part = means[means["set"].isin(sets)]
    if len(sets) >= 2:
        theta = np.radians(part["mean"].to_numpy(dtype=float))
        se = part["se"].to_numpy(dtype=float)
        se = np.where(np.isfinite(se) & (se > 0), se, np.nanmedian(se))
        w = 1.0 / (np.radians(se) / np.cos(theta) ** 2) ** 2
        design = np.column_stack(
            [(part["set"] == s).to_numpy(dtype=float) for s in sets]
            + [1.0 / part["size_factor"].to_numpy(dtype=float)]
        )
        normal = design.T @ (design * w[:, None])
        coef = np.linalg.solve(normal, design.T @ (w * np.tan(theta)))
        resid = np.tan(theta) - design @ coef
        chi2 = float(np.sum(w * resid**2))
        dof = max(len(theta) - len(coef), 1)
        cov = np.linalg.inv(normal) * max(1.0, chi2 / dof)
        separate = float(sum(r["chi2_per_dof"] * max(r["points"] - 2, 1) for r in rows))
        text += (
            f"\n\nShared b = {coef[-1]:.3f} +- {np.sqrt(cov[-1, -1]):.3f} "
            f"(chi^2 {chi2:.1f} for {dof} dof; separate fits: chi^2 {separate:.1f} for "
            f"{sum(max(r['points'] - 2, 1) for r in rows)} dof)"
        )
    return text


def two_point_check(paths: list[str], low: float = 8, high: float = 15) -> str:
    """What calibrated.md's large-heap figure does, checked: per set, the scale law through
    the seed means at f = low and f = high (`demcal.report.large_heap`'s extrapolation) predicts
    every larger f that was run directly; the table gives the prediction +- its seed error
    beside the direct heaps' mean."""
    runs = pd.concat([pd.read_json(p, lines=True) for p in paths], ignore_index=True)
    ok = runs[runs.status == "ok"]
    means = ok.groupby(["set", "size_factor"])["aor"].agg(["mean", "std", "count"]).reset_index()
    rows = []
    for name, part in means.groupby("set"):
        at = part.set_index("size_factor")
        if low not in at.index or high not in at.index:
            continue
        points = [
            ScalePoint(
                f, float(at.loc[f, "mean"]), seed_error(at.loc[f, "std"], at.loc[f, "count"])
            )
            for f in (low, high)
        ]
        law = fit_law(points)
        for f in sorted(x for x in at.index if x > high):
            predicted, sd = law.predict(f)
            rows.append(
                {
                    "set": name,
                    "f": f,
                    "predicted": round(predicted, 2),
                    "predicted_sd": None if sd is None else round(sd, 2),
                    "direct": round(float(at.loc[f, "mean"]), 2),
                    "direct_seeds": int(at.loc[f, "count"]),
                    "direct_minus_predicted": round(float(at.loc[f, "mean"]) - predicted, 2),
                    "limit": round(law.predict(math.inf)[0], 2),
                }
            )
    return pd.DataFrame(rows).to_markdown(index=False)


def _set_means(paths: list[str]) -> pd.DataFrame:
    """Seed means of the primary AoR per (set, f) of the ok runs, with their standard errors
    (one seed: the median standard error of all means)."""
    runs = pd.concat([pd.read_json(p, lines=True) for p in paths], ignore_index=True)
    ok = runs[runs.status == "ok"]
    means = ok.groupby(["set", "size_factor"])["aor"].agg(["mean", "std", "count"]).reset_index()
    means["se"] = means["std"] / np.sqrt(means["count"])
    return means.fillna({"se": float(means["se"].median())})


def exponent_table(paths: list[str], largest: float = 30) -> pd.DataFrame:
    """Per set with direct heaps at f >= `largest`: the fit of tan(AoR) = a + b f^-p over all
    its seed means (`demcal.posterior.target.fit_exponent`); P_MEAN and P_STD there are the
    mean and std of its `p` column."""
    rows = [
        {"set": name, **fit_exponent(part["size_factor"], part["mean"], part["se"])}
        for name, part in _set_means(paths).groupby("set")
        if part["size_factor"].max() >= largest
    ]
    return pd.DataFrame(rows)


def exponent_fits(paths: list[str], largest: float = 30, low: float = 8, high: float = 15) -> str:
    """The law tan(AoR) = a + b f^-p (`demcal.posterior.target`): per set with direct heaps
    at f >= `largest`, its exponent p and limit; their mean and std (the module's P_MEAN and
    P_STD); and, leaving each set out, the continuation of its f = low and f = high means with
    the other sets' mean p against its direct heaps beyond f = high."""
    means = _set_means(paths)
    table = exponent_table(paths, largest)
    fits = {row["set"]: row for row in table.to_dict("records")}
    p = table["p"].to_numpy()
    text = "Fits of tan(aor) = a + b f^-p per set:\n\n" + table.round(3).to_markdown(index=False)
    text += f"\n\nexponent p: mean {p.mean():.3f}, std {p.std(ddof=1):.3f} over {len(p)} sets\n\n"
    rows = []
    for name in fits:
        others = np.array([v["p"] for k, v in fits.items() if k != name])
        at = means[means["set"] == name].set_index("size_factor")
        for f in sorted(x for x in at.index if x > high):
            model = TargetScale(low, high, f, others.mean(), others.std(ddof=1))
            mean, sd = model.predict(at.loc[low, "mean"], 0.0, at.loc[high, "mean"], 0.0)
            rows.append(
                {
                    "set": name,
                    "f": f,
                    "p_of_others": round(float(others.mean()), 3),
                    "predicted": round(float(mean), 2),
                    "predicted_sd_from_p": round(float(sd), 2),
                    "direct": round(float(at.loc[f, "mean"]), 2),
                    "direct_seeds": int(at.loc[f, "count"]),
                    "direct_minus_predicted": round(float(at.loc[f, "mean"] - mean), 2),
                }
            )
    return (
        text
        + "Leave-one-set-out continuation of the f = 8 and 15 means:\n\n"
        + (pd.DataFrame(rows).to_markdown(index=False))
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--material", default="config/materials/limestone.yaml")
    parser.add_argument("--sizes", type=float, nargs="+", default=[6, 8, 10, 12, 15])
    parser.add_argument(
        "--sets", nargs="+", default=sorted(PARAMETER_SETS), choices=sorted(PARAMETER_SETS)
    )
    parser.add_argument("--seeds", type=int, default=5, help="seeds per f")
    parser.add_argument(
        "--seed-counts",
        type=int,
        nargs="+",
        help="seeds for each entry of --sizes (instead of --seeds)",
    )
    add_heap_options(parser)
    parser.add_argument("--out", default=str(DATA), help="append one JSON line per run here")
    parser.add_argument(
        "--summary", metavar="RUNS.jsonl", nargs="+", help="print the table of run files"
    )
    parser.add_argument(
        "--fit", metavar="RUNS.jsonl", nargs="+", help="print the scale-law fits of run files"
    )
    parser.add_argument(
        "--two-point-check",
        metavar="RUNS.jsonl",
        nargs="+",
        help="the law through f = 8 and 15 against the direct heaps at larger f",
    )
    parser.add_argument(
        "--phases",
        metavar="RUNS.jsonl",
        nargs="+",
        help="where the runs' time went: each phase's share of steps and engine time",
    )
    parser.add_argument(
        "--exponent",
        metavar="RUNS.jsonl",
        nargs="+",
        help="the law tan AoR = a + b f^-p per set reaching f = 30, and its continuation",
    )
    args = parser.parse_args()
    if args.exponent:
        print(exponent_fits(args.exponent))
    elif args.phases:
        print(phase_table(args.phases))
    elif args.two_point_check:
        print(two_point_check(args.two_point_check))
    elif args.fit:
        print(scale_fits(args.fit, "aor"))
        print()
        print(scale_fits(args.fit, "aor_profile"))
    elif args.summary:
        print(f"machine: {platform.node()} {platform.processor()} {os.cpu_count()} cpus")
        print(summary(args.summary))
    else:
        run(args)


if __name__ == "__main__":
    main()
