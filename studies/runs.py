"""The runs of a bulk test over size factors, packing seeds and parameter sets, as JSON rows.

One definition for the heap and drum studies (`studies.scale_study`, `studies.drum_noise`) and
the benchmarks that write their row format (`benchmarks.bench_heap`, `benchmarks.bench_drum`):
the row's common fields around the test's own (`bulk_row`), the loop that runs, prints and
appends the rows (`run_all`; a study resumes from `recorded`), a benchmark's command line
around it (`benchmark`), and the per (f, set) table of the rows with the engine speed and load
last (`run_table`, `failed_runs`).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from collections.abc import Callable, Collection, Mapping
from pathlib import Path

import pandas as pd

from demcal.materials import load_material
from studies.machine import cpu_label
from studies.parameter_sets import PARAMETER_SETS


def bulk_row(
    test: Callable, material, name: str, f: float, seed: int, config, settings: dict,
    fields: Callable[[dict], dict], *, utc: bool = False,
) -> dict:  # fmt: skip
    """One run of the bulk test `test` (`run_heap_test`, `run_drum_test`) for set `name` at size
    factor f and packing seed `seed` with `config`: its JSON row. The row is size_factor, set,
    seed, parameters, the test's `settings`, status, reason, `fields(result)` (the test's own
    results, in their order), then wall_time, cpu_time (CPU seconds of this process: what the
    run costs on an idle core), pts_per_s, load and time (local, or UTC marked " UTC" with
    `utc`)."""
    cpu = time.process_time()
    result = test(material, PARAMETER_SETS[name], seed, config, log=lambda _line: None)
    row = {
        "size_factor": f,
        "set": name,
        "seed": seed,
        "parameters": PARAMETER_SETS[name],
        **settings,
        "status": result["status"],
        "reason": result["reason"],
        **fields(result),
        "wall_time": result["wall_time"],
        "cpu_time": time.process_time() - cpu,
        "pts_per_s": result["particle_timesteps_per_second"],
        "load": os.getloadavg()[0],
    }
    if utc:
        row["time"] = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())
    else:
        row["time"] = time.strftime("%Y-%m-%d %H:%M:%S")
    return row


def recorded(out: Path, extra: Mapping | None = None) -> set[tuple]:
    """(size_factor, set, seed) of the runs already in the run file `out` (none if it is not
    there), followed by the value of each `extra` field (its default for a row without it):
    what a resumed study skips."""
    done = set()
    if out.exists():
        for line in out.read_text().splitlines():
            row = json.loads(line)
            more = tuple(row.get(key, default) for key, default in (extra or {}).items())
            done.add((row["size_factor"], row["set"], row["seed"], *more))
    return done


def run_all(
    row: Callable[..., dict], args, *, seed_counts: list[int] | None = None,
    out: Path | None = None, skip: Collection[tuple] = (),
) -> list[dict]:  # fmt: skip
    """`row(material, name, f, seed, args)` (`heap_row`, `drum_row`) for each size factor f of
    args.sizes, each of its packing seeds 1..n and each set name of args.sets, in that order,
    except the (f, name, seed) in `skip`; n is args.seeds, or per f from `seed_counts`, and the
    material is loaded from args.material. Each row is printed as a JSON line and, with `out`,
    appended to that file (its folder created). Returns the rows."""
    material = load_material(args.material)
    counts = seed_counts or [args.seeds] * len(args.sizes)
    rows = []
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
    for f, seeds in zip(args.sizes, counts, strict=True):
        for seed in range(1, seeds + 1):
            for name in args.sets:
                if (f, name, seed) in skip:
                    continue
                got = row(material, name, f, seed, args)
                rows.append(got)
                line = json.dumps(got)
                if out is not None:
                    with out.open("a") as handle:
                        handle.write(line + "\n")
                print(line, flush=True)
    return rows


def benchmark(
    description: str, sizes: list[float], add_options: Callable[[argparse.ArgumentParser], None],
    row: Callable[..., dict], argv: list[str] | None = None,
) -> list[dict]:  # fmt: skip
    """A benchmark's command line and runs (`benchmarks.bench_heap`, `benchmarks.bench_drum`):
    --material, --sizes (default `sizes`), --sets, --seeds, the test's options
    (`add_options(parser)`) and --out parsed from `argv`; prints the machine, then runs, prints
    and with --out appends each `row` (`run_all`). Returns the rows."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--material", default="config/materials/limestone.yaml")
    parser.add_argument("--sizes", type=float, nargs="+", default=sizes)
    parser.add_argument("--sets", nargs="+", default=["A", "B"], choices=sorted(PARAMETER_SETS))
    parser.add_argument("--seeds", type=int, default=3, help="packing seeds 1..n per f and set")
    add_options(parser)
    parser.add_argument("--out", type=Path, help="append one JSON line per run here")
    args = parser.parse_args(argv)
    print(f"machine: {platform.node()}, cpu {cpu_label()}, {os.cpu_count()} logical CPUs")
    return run_all(row, args, out=args.out)


def run_table(rows: pd.DataFrame, /, **columns) -> pd.DataFrame:
    """Per (size_factor, set) of the run rows `rows`: the named aggregations `columns` (as
    `DataFrame.agg` takes them; any name, `runs` too), then the engine's speed mpts_per_s
    (millions of particle-timesteps per wall second) and the machine load, both means."""
    table = rows.groupby(["size_factor", "set"]).agg(
        **columns, mpts_per_s=("pts_per_s", "mean"), load=("load", "mean")
    )
    table["mpts_per_s"] /= 1e6
    return table


def failed_runs(runs: pd.DataFrame, columns: list[str]) -> str:
    """The Markdown of the rows that did not end ok (their `columns`) under the heading "Failed
    runs", to add below a table; empty if every run is ok."""
    failed = runs[runs.status != "ok"]
    if not len(failed):
        return ""
    return "\n\nFailed runs:\n\n" + failed[columns].to_markdown(index=False)
