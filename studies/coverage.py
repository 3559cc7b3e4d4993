"""Coverage of the reference-scale posterior, measured with twins (docs/posterior.md, "Coverage").

A twin is a parameter set drawn from the prior box whose "measurement" is made by the DEM
itself: the heap test at the reference scale with 3 packing seeds, their mean (and, for a heap +
drum twin, the drum test at its one scale with 3 packing seeds, their mean). The posterior is
then computed from a finished workflow's run store (its cheap-scale tables and reference
reruns; the training design does not depend on the truth, so one store serves every twin), and
each parameter's truth is checked against the posterior's central 50 % and 90 % intervals.
For comparison the same is done for GrainLearning's mixture as the workflow builds it: the
filter's likelihood and mixture (`demcal.calibrate`) applied to the store's runs, one update.
A posterior whose 90 % intervals hold the truth about 90 % of the time is calibrated; that is
what the docs quote.

Two steps, the first one costly (3 reference-scale heap runs per truth, through the run cache,
so an interrupted measurement resumes):

    python -m studies.coverage measure --truths 20 --jobs 2 --out results/twins
    python -m studies.coverage analyse --store results/limestone --twins results/twins \\
        --points 131072 --json docs/data/coverage_box_seed2026.json

Heap + drum twins add the drum measurement of the same truths (the first `--truths` of the
twins' truths.csv) with the drum settings of the heap + drum store (config/heap_and_drum.yaml),
and analyse against that store:

    python -m studies.coverage measure --test drum --truths 20 --out results/twins \\
        --material config/materials/limestone_drum.yaml \\
        --test-options "--steady-tolerance 2.0 --measure-windows 5 --max-sim-time 10"
    python -m studies.coverage analyse --store results/limestone_drum \\
        --material config/materials/limestone_drum.yaml --observables heap_aor drum_aor \\
        --twins results/twins --points 131072 --json docs/data/coverage_box_heap_drum.json

Near-target coverage keeps only the truths whose measured AoR at the reference scale lies near
the target (30-36 deg for limestone's 33). Box-drawn truths are screened first by one cheap
heap each at the calibration scale (a wide band, so that the screen removes only truths that
cannot land in the kept band), the survivors measured at the reference scale, and the analysis
keeps them by that measurement, against a store whose refinement waves ran for 33 deg:

    python -m studies.coverage measure --truths 240 --scale 8 --seeds 9001 --draw-seed 23 \\
        --in-process --out results/near_screen            # and --draw-seed 29, 31 (_29, _31)
    python -m studies.coverage measure --screen results/near_screen results/near_screen_29 \\
        results/near_screen_31 --screen-aor 32 45 --seeds 9001 --in-process \\
        --out results/near_twins
    python -m studies.coverage measure --truths N --subset-aor 29 37 --seeds 9002 \\
        --in-process --out results/near_twins
    python -m studies.coverage analyse --store results/limestone --twins results/near_twins \\
        --keep-aor 30 36 --seeds 2 --points 131072 --json docs/data/coverage_near_target.json

(N: the number of screened truths, the rows of results/near_twins/truths.csv.) The second
`measure` spends the second seed only on the truths whose first one lies near the kept band;
the drum of heap + drum twins likewise (`--test drum --subset-aor 30 36 --seeds 9001 9002`,
with the drum options above). Two seeds per twin, not three: at f = 15 their mean's seed
error (about 0.3 deg) is small against the posterior's predictive spread (about 5 deg).

`measure` calls the `demcal heap` command (`--demcal` picks which installation, so the twins
can be run with the same engine as the store while the source tree changes).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import pandas as pd
from scipy.stats import qmc

ROOT = Path(__file__).resolve().parents[1]
PARAMETERS = ("restitution", "sliding_friction", "rolling_friction", "bond_number")
#: test -> (demcal command, default size factor, result-file prefix, measurement table)
TESTS = {
    "heap": ("heap", 15.0, "", "measurements.csv"),
    "drum": ("drum", 10.0, "drum_", "measurements_drum.csv"),
}
OPTIONS = {
    "restitution": "--restitution",
    "sliding_friction": "--sliding-friction",
    "rolling_friction": "--rolling-friction",
    "bond_number": "--bond-number",
}


def _parse() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="step", required=True)
    m = sub.add_parser("measure", help="draw the truths and run their reference-scale heaps")
    m.add_argument("--material", type=Path, default=ROOT / "config/materials/limestone.yaml")
    m.add_argument("--truths", type=int, default=20)
    m.add_argument("--seeds", type=int, nargs="+", default=[9001, 9002, 9003])
    m.add_argument("--test", choices=sorted(TESTS), default="heap", help="the bulk test to run")
    m.add_argument(
        "--scale", type=float, help="size factor (default: heap 15, the reference; drum 10)"
    )
    m.add_argument(
        "--test-options", default="", help="more options of the test's command, verbatim"
    )
    m.add_argument("--draw-seed", type=int, default=19, help="seed of the truths' design")
    m.add_argument(
        "--screen",
        type=Path,
        nargs="+",
        help="take the truths from these earlier measures' folders: those whose mean AoR there "
        "lies in --screen-aor (a cheap first pass of a near-target study)",
    )
    m.add_argument("--screen-aor", type=float, nargs=2, metavar=("LO", "HI"))
    m.add_argument(
        "--subset-aor",
        type=float,
        nargs=2,
        metavar=("LO", "HI"),
        help="run only the truths whose heap runs so far in --out have a mean AoR here (so "
        "further seeds, or the drum, are spent on the truths a near-target study keeps)",
    )
    m.add_argument("--jobs", type=int, default=2)
    m.add_argument("--demcal", default="demcal", help="the demcal command to run")
    m.add_argument("--nice", type=int, default=0, help="niceness of the heap runs")
    m.add_argument(
        "--in-process",
        action="store_true",
        help="run the tests in --jobs worker processes of this Python (its demcal; --demcal "
        "and --nice unused), which saves each run the start-up of a new process",
    )
    m.add_argument(
        "--max-wall-time", type=float, default=7200.0, help="per run (s): a niced run is slow"
    )
    m.add_argument("--out", type=Path, default=ROOT / "results/twins")
    a = sub.add_parser("analyse", help="posterior per twin and coverage table")
    a.add_argument("--store", type=Path, required=True, help="results/<material> of a run")
    a.add_argument("--twins", type=Path, default=ROOT / "results/twins")
    a.add_argument("--material", type=Path, default=ROOT / "config/materials/limestone.yaml")
    a.add_argument("--calibration-scale", type=float, default=8.0)
    a.add_argument("--reference-scale", type=float, default=15.0)
    a.add_argument(
        "--as-reference",
        action="store_true",
        help="read the twins' measurements as reference-scale ones, whatever scale they were "
        "made at (what a calibration without heap.target_scale does with a lab's value)",
    )
    a.add_argument(
        "--target-scale",
        type=float,
        help="the scale the twins were measured at when beyond the reference one (their "
        "posterior continues the scale law there: demcal posterior --target-scale)",
    )
    a.add_argument("--points", type=int, default=2**16)
    a.add_argument("--seeds", type=int, default=3, help="measurement runs a twin needs")
    a.add_argument(
        "--keep-aor",
        type=float,
        nargs=2,
        metavar=("LO", "HI"),
        help="keep only the twins whose measured heap AoR lies here (near-target coverage)",
    )
    a.add_argument("--observables", nargs="+", default=["heap_aor"], help="heap_aor, and drum_aor")
    a.add_argument(
        "--out",
        "--json",
        dest="json",
        type=Path,
        help="write the per-twin results and the table here (docs/data/coverage_*.json)",
    )
    return p.parse_args()


def draw_truths(material_path: Path, n: int, seed: int) -> pd.DataFrame:
    """n truths from a Latin hypercube over the material's prior box (its surrogate ranges)."""
    from demcal.materials import load_material

    ranges = load_material(material_path).surrogate_ranges
    lo, hi = ranges.lower_array, ranges.upper_array
    unit = qmc.LatinHypercube(d=len(PARAMETERS), seed=seed).random(n)
    return pd.DataFrame(lo + unit * (hi - lo), columns=list(PARAMETERS))


def screened_truths(screens: list[Path], band: tuple[float, float], table: str) -> pd.DataFrame:
    """The truths of earlier `measure`s in `screens` whose mean AoR there lies in `band`,
    renumbered, with their screen folder, number and AoR."""
    chosen = []
    for screen in screens:
        truths = pd.read_csv(screen / "truths.csv", index_col="truth")
        aor = pd.read_csv(screen / table).groupby("truth")["aor"].mean()
        kept = aor[(aor >= band[0]) & (aor <= band[1])].index
        chosen.append(
            truths.loc[kept].assign(screen=screen.name, screen_truth=kept, screen_aor=aor[kept])
        )
    return pd.concat(chosen).reset_index(drop=True)


def run_table(out: Path, prefix: str = "") -> pd.DataFrame:
    """One row per finished run of a test (result-file prefix: '' heap, 'drum_' drum) in
    `out`: truth, seed, status, aor, wall."""
    rows = []
    for path in sorted((out / "runs").glob(f"{prefix}truth_*_seed_*.json")):
        truth, seed = path.stem.removeprefix(prefix).split("_")[1::2]
        r = json.loads(path.read_text())
        rows.append((int(truth), int(seed), r["status"], r["aor"], r["wall_time"],
                     r.get("cpu_time")))  # fmt: skip
    columns = ["truth", "seed", "status", "aor", "wall", "cpu"]  # cpu: absent from old runs
    return pd.DataFrame(rows, columns=columns).sort_values(["truth", "seed"])


def heap_means(out: Path) -> pd.Series:
    """Mean AoR per truth of the heap runs finished so far in `out`."""
    return run_table(out).groupby("truth")["aor"].mean()


def twin_truths(args) -> pd.DataFrame:
    """The twins' truths: the first args.truths of an existing truths.csv (so a second test
    measures the same truths), else a new draw (or a screen's truths), written there."""
    path = args.out / "truths.csv"
    if not path.is_file():
        if args.screen:
            truths = screened_truths(args.screen, args.screen_aor, TESTS["heap"][3])
        else:
            truths = draw_truths(args.material, args.truths, args.draw_seed)
        truths.to_csv(path, index_label="truth")
        return truths
    truths = pd.read_csv(path, index_col="truth")
    if len(truths) < args.truths:
        sys.exit(f"{path}: holds {len(truths)} truths, fewer than --truths {args.truths}")
    return truths.iloc[: args.truths]


def _arguments(args, truth, seed: int, path: Path) -> list[str]:
    """The test command's arguments for one truth and seed (after the command's name)."""
    return [
        TESTS[args.test][0],
        "--material",
        str(args.material),
        *[x for p in PARAMETERS for x in (OPTIONS[p], repr(float(truth[p])))],
        "--seed",
        str(seed),
        "--size-factor",
        str(args.scale),
        "--max-wall-time",
        str(args.max_wall_time),
        "--cache-dir",
        str(args.out / "run_cache"),
        "--out",
        str(path),
        "--quiet",
        *args.test_options.split(),
    ]


def _run_in_process(arguments: list[str]) -> None:
    """One run by this process's demcal (a worker of --in-process: imported and compiled once)."""
    from demcal.cli import main as demcal_main

    if demcal_main(arguments) != 0:
        raise RuntimeError(f"demcal {' '.join(arguments)} failed")


def _run(args, truth, seed: int, path: Path) -> None:
    if not path.is_file():
        command = [*args.demcal.split(), *_arguments(args, truth, seed, path)]
        subprocess.run(["nice", "-n", str(args.nice), *command], check=True)


def measure(args) -> None:
    args.out.mkdir(parents=True, exist_ok=True)
    _, default_scale, prefix, table_name = TESTS[args.test]
    args.scale = default_scale if args.scale is None else args.scale
    truths = twin_truths(args)
    chosen = range(len(truths))
    if args.subset_aor:
        means = heap_means(args.out)
        chosen = means[(means >= args.subset_aor[0]) & (means <= args.subset_aor[1])].index
    jobs = [
        (i, seed, args.out / "runs" / f"{prefix}truth_{i}_seed_{seed}.json")
        for i in chosen
        for seed in args.seeds
    ]
    (args.out / "runs").mkdir(exist_ok=True)
    start = time.perf_counter()
    if args.in_process:  # the installed demcal, imported once per worker (no start-up per run)
        todo = [_arguments(args, truths.loc[i], s, p) for i, s, p in jobs if not p.is_file()]
        with ProcessPoolExecutor(args.jobs) as pool:
            list(pool.map(_run_in_process, todo))
    else:
        with ThreadPoolExecutor(args.jobs) as pool:
            list(pool.map(lambda job: _run(args, truths.loc[job[0]], job[1], job[2]), jobs))
    table = run_table(args.out, prefix)  # every run of this test in the folder, earlier ones too
    table.to_csv(args.out / table_name, index=False)
    print(
        table.groupby("truth").agg(aor=("aor", "mean"), ok=("status", lambda s: (s == "ok").sum()))
    )
    print(f"{len(jobs)} runs, {time.perf_counter() - start:.0f} s wall")


def main() -> int:
    args = _parse()
    if args.step == "measure":
        measure(args)
    else:
        from studies.coverage_analysis import analyse

        analyse(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
