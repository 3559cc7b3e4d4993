"""Seed noise and cost of the drum test's dynamic AoR against the size factor f, and the
steady-state protocols replayed on the recorded series (docs/drum_test.md, "Measurements").

The drum's defaults (size factor, steady tolerance, measure windows) are chosen from these
numbers: how much the AoR scatters between packing seeds and what a run costs. For each f,
parameter set (`studies.parameter_sets`) and packing seed it runs the drum test and appends one
JSON line per run to --out (default docs/data/drum_noise.jsonl; runs already there are skipped,
so a stopped study resumes); --summary turns run files into the Markdown table of the docs.
Each line keeps the run's window means (`aor_windows`); with --measure-windows above the
default the series runs on past the default protocol, and --protocols replays other steady
tolerances and measure windows on it (exact: the simulation does not depend on them). One numba
thread; at f = 15 a run takes minutes:

    export NUMBA_NUM_THREADS=1
    python -m studies.drum_noise --sizes 8 10 12 15 --seeds 3 --sets A B \
        --steady-tolerance 0.5 --measure-windows 10 --max-sim-time 20 --max-wall-time 480
    python -m studies.drum_noise --summary docs/data/drum_noise.jsonl      # table 1
    python -m studies.drum_noise --protocols docs/data/drum_noise.jsonl    # table 2
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.drum import DrumConfig, run_drum_test
from demcal.drum.measure import steady_start
from studies.parameter_sets import PARAMETER_SETS
from studies.runs import bulk_row, failed_runs, recorded, run_all, run_table

DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "drum_noise.jsonl"


def add_drum_options(parser: argparse.ArgumentParser) -> None:
    """The options `drum_row` reads (the study's and `benchmarks.bench_drum`'s)."""
    defaults = DrumConfig()
    parser.add_argument("--steady-tolerance", type=float, default=defaults.steady_tolerance)
    parser.add_argument(
        "--measure-windows",
        type=int,
        default=defaults.measure_windows,
        help="windows measured; more than the default keeps a longer series in aor_windows "
        "for evaluating other protocols afterwards",
    )
    parser.add_argument("--max-sim-time", type=float, default=defaults.max_sim_time)
    parser.add_argument("--max-wall-time", type=float, default=3600.0)


def drum_row(material, name: str, f: float, seed: int, args) -> dict:
    """One drum run of set `name` at size factor f and packing seed `seed`: its JSON row (the
    format of docs/data/drum_noise.jsonl). `args` gives steady_tolerance, measure_windows,
    max_sim_time and max_wall_time (`add_drum_options`)."""
    config = DrumConfig(
        size_factor=f,
        steady_tolerance=args.steady_tolerance,
        measure_windows=args.measure_windows,
        max_sim_time=args.max_sim_time,
        max_wall_time=args.max_wall_time,
    )
    settings = {
        "steady_tolerance": args.steady_tolerance,
        "measure_windows": args.measure_windows,
        "steady_window": config.steady_window,
    }
    return bulk_row(
        run_drum_test,
        material,
        name,
        f,
        seed,
        config,
        settings=settings,
        fields=lambda result: {
            "limit": result["limit"],
            "phase": result["phase"],
            "aor": result["aor"],
            "aor_std": result["aor_std"],
            "aor_profile": result["aor_profile"],
            "particles": result["particles_inserted"],
            "drum_radius": result["geometry"]["drum_radius"],
            "drum_depth": result["geometry"]["drum_depth"],
            "angular_velocity": result["geometry"]["angular_velocity"],
            "steady_time": result["steady_time"],
            "revolutions": result["revolutions"],
            "sim_time": result["sim_time"]["total"],
            "sim_times": result["sim_time"],
            "steps": result["steps"],
            "time_step": result["time_step"],
            "startup_time": result["startup_time"],
            "aor_windows": result["aor_windows"],
        },
        utc=True,
    )


def run(args) -> None:
    out = Path(args.out)
    # resume: skip runs already recorded
    run_all(drum_row, args, out=out, skip=recorded(out))


def load_runs(paths: list[str]) -> pd.DataFrame:
    return prepare(pd.concat([pd.read_json(p, lines=True) for p in paths], ignore_index=True))


def prepare(runs: pd.DataFrame) -> pd.DataFrame:
    """Run rows with the derived columns: cpu_run, wall_run (warm-up excluded), steady_rev."""
    if "startup_time" not in runs:  # rows written before these fields were recorded
        runs["startup_time"] = 0.0
    runs["startup_time"] = runs["startup_time"].fillna(0.0)
    # CPU time of the run without the engine's warm-up (numba compile or cache load), which a
    # process pays once: the first run of a benchmark process carries it
    runs["cpu_run"] = runs["cpu_time"] - runs["startup_time"]
    runs["wall_run"] = runs["wall_time"] - runs["startup_time"]
    if "steady_time" in runs and "angular_velocity" in runs:
        runs["steady_rev"] = runs["steady_time"] * runs["angular_velocity"] / (2.0 * math.pi)
    return runs


def summary(paths: list[str]) -> str:
    return summary_table(load_runs(paths))


def summary_table(runs: pd.DataFrame) -> str:
    """The Markdown table of the docs from `prepare`d run rows."""
    ok = runs[runs.status == "ok"]
    columns = dict(
        seeds=("seed", "count"),
        particles=("particles", "mean"),
        R_mm=("drum_radius", "mean"),
        aor_mean=("aor", "mean"),
        aor_seed_std=("aor", "std"),
        aor_window_std=("aor_std", "mean"),
        profile_mean=("aor_profile", "mean"),
        profile_seed_std=("aor_profile", "std"),
        steady_rev=("steady_rev", "mean"),
        revolutions=("revolutions", "mean"),
        sim_s=("sim_time", "mean"),
        cpu_s=("cpu_run", "mean"),
        cpu_max_s=("cpu_run", "max"),
        wall_s=("wall_run", "mean"),
    )
    if "steady_rev" not in ok:
        del columns["steady_rev"]
    table = run_table(ok, **columns)
    table["R_mm"] *= 1e3
    return table.round(2).to_markdown() + failed_runs(
        runs, ["size_factor", "set", "seed", "status", "reason", "limit", "phase", "cpu_run"]
    )


def replay(row, tolerance: float, windows: int) -> tuple[float, int, float] | None:
    """(AoR, windows turned, std of the averaged window means) of the protocol
    (steady_tolerance, measure_windows) replayed on a run's recorded window means, or None if
    the recorded series is too short for it.

    Exact for the same steady_window: the drum test tests every completed window against the
    one before it and averages the `windows` windows from the first of the passing pair, and
    the simulation does not depend on either setting.
    """
    means = np.asarray(row["aor_windows"], dtype=float)
    k = steady_start(means, tolerance)
    if k is None or k + windows > len(means):
        return None
    used = means[k : k + windows]
    return float(used.mean()), k + windows, float(np.std(used, ddof=1))


def protocols(paths: list[str], tolerances: list[float], windows: list[int]) -> str:
    """Seed noise and cost of other (steady_tolerance, measure_windows) replayed on the runs.

    window_se: the standard error of the mean of m windows from each run's own window scatter,
    std / sqrt(m) (root mean square over the runs), a noise estimate that does not rest on the
    few seeds, if the windows were independent. cpu_s_est is estimated: the run's measured CPU
    time (warm-up excluded) scaled by the simulated time the protocol needs (settle + its
    windows) over the simulated time of the run (wall_s_est alike). pooled_seed_std is the root
    of the mean over the sets of their seed variance.
    """
    runs = load_runs(paths)
    ok = runs[runs.status == "ok"]
    rows = []
    for tolerance in tolerances:
        for m in windows:
            for (f, name), group in ok.groupby(["size_factor", "set"]):
                aors, cpus, walls, revs, ses = [], [], [], [], []
                for _, row in group.iterrows():
                    got = replay(row, tolerance, m)
                    if got is None:
                        continue
                    rotating = row["sim_times"]["rotate"] + row["sim_times"]["measure"]
                    window_time = rotating / len(row["aor_windows"])
                    needed = row["sim_times"]["settle"] + got[1] * window_time
                    aors.append(got[0])
                    cpus.append(row["cpu_run"] * needed / row["sim_time"])
                    walls.append(row["wall_run"] * needed / row["sim_time"])
                    revs.append(got[1] * row["steady_window"])
                    ses.append(got[2] ** 2 / m)
                rows.append(
                    dict(
                        tolerance=tolerance,
                        windows=m,
                        size_factor=f,
                        set=name,
                        runs=len(aors),
                        of=len(group),
                        aor_mean=np.mean(aors) if aors else np.nan,
                        aor_seed_std=np.std(aors, ddof=1) if len(aors) > 1 else np.nan,
                        window_se=math.sqrt(np.mean(ses)) if ses else np.nan,
                        revolutions=np.mean(revs) if revs else np.nan,
                        cpu_s_est=np.mean(cpus) if cpus else np.nan,
                        cpu_max_est=np.max(cpus) if cpus else np.nan,
                        wall_s_est=np.mean(walls) if walls else np.nan,
                    )
                )
    table = pd.DataFrame(rows)
    # seed std pooled over the parameter sets (root of the mean variance, equal seeds per set)
    pooled = (
        table.assign(var=table.aor_seed_std**2)
        .groupby(["tolerance", "windows", "size_factor"])
        .agg(
            runs=("runs", "sum"),
            of=("of", "sum"),
            pooled_seed_std=("var", lambda v: math.sqrt(v.mean())),
            max_set_seed_std=("aor_seed_std", "max"),
            window_se=("window_se", lambda v: math.sqrt((v**2).mean())),
            revolutions=("revolutions", "mean"),
            cpu_s_est=("cpu_s_est", "mean"),
            cpu_max_est=("cpu_max_est", "max"),
            wall_s_est=("wall_s_est", "mean"),
        )
    )
    return pooled.round(2).to_markdown()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--material", default="config/materials/limestone.yaml")
    parser.add_argument("--sizes", type=float, nargs="+", default=[6.0, 8.0])
    parser.add_argument("--seeds", type=int, default=3, help="seeds per f and set")
    parser.add_argument("--sets", nargs="+", default=["A", "B"], choices=sorted(PARAMETER_SETS))
    add_drum_options(parser)
    parser.add_argument("--out", default=str(DATA), help="append one JSON line per run here")
    parser.add_argument("--summary", nargs="+", metavar="RUNS.jsonl", help="print the table")
    parser.add_argument(
        "--protocols",
        nargs="+",
        metavar="RUNS.jsonl",
        help="replay other steady tolerances / measure windows on the recorded window means",
    )
    parser.add_argument("--tolerances", type=float, nargs="+", default=[0.5, 1.0, 2.0])
    parser.add_argument("--windows", type=int, nargs="+", default=[3, 5, 10])
    args = parser.parse_args()
    if args.summary:
        print(summary(args.summary))
    elif args.protocols:
        print(protocols(args.protocols, args.tolerances, args.windows))
    else:
        run(args)


if __name__ == "__main__":
    main()
