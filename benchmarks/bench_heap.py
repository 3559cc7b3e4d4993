"""Heap-test cost per run: CPU and wall seconds and engine speed against the size factor f.

Runs the heap test (`demcal.heap.run_heap_test`) for each f, parameter set
(`studies.parameter_sets`) and packing seed, one after the other in this process, and prints
per (f, set) the particles inserted and kept, the CPU seconds per run (this process: the cost
on an idle core; the first run of a process includes loading the numba cache), the wall seconds
and the engine's particle-timesteps per wall second. Compare engines by running it once per
source tree (`PYTHONPATH=<tree>/src`), one process at a time. With --out each run is appended
as one JSON line in the row format of the scale study (`studies.scale_study`), so the runs
also join its data. One numba thread:

    NUMBA_NUM_THREADS=1 python -m benchmarks.bench_heap --sizes 8 --seeds 10 --sets A B \\
        --adhesion-mass d50_particle [--out runs.jsonl]
"""

from __future__ import annotations

import pandas as pd

from studies.runs import benchmark, run_table
from studies.scale_study import add_heap_options, heap_row


def cost_table(rows: list[dict]) -> str:
    """Markdown table of the cost per run, one row per (f, set)."""
    table = run_table(
        pd.DataFrame(rows),
        runs=("seed", "count"),
        ok=("status", lambda s: int((s == "ok").sum())),
        inserted=("particles_inserted", "mean"),
        kept=("particles_kept", "mean"),
        cpu_s=("cpu_time", "mean"),
        cpu_max_s=("cpu_time", "max"),
        wall_s=("wall_time", "mean"),
    )
    return table.round(2).to_markdown()


def main(argv=None) -> None:
    rows = benchmark(__doc__.splitlines()[0], [8.0], add_heap_options, heap_row, argv)
    print(cost_table(rows))


if __name__ == "__main__":
    main()
