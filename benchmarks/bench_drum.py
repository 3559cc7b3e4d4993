"""Drum-test cost per run: CPU and wall seconds and engine speed against the size factor f.

Runs the drum test (`demcal.drum.run_drum_test`, its default protocol unless the options say
otherwise) for each f, parameter set (`studies.parameter_sets`) and packing seed, one after the
other in this process, and prints per (f, set) the particles, the revolutions turned, the CPU
seconds per run without the engine's warm-up (numba compile or cache load, paid once per
process), the wall seconds and the engine's particle-timesteps per wall second. With --out each
run is appended as one JSON line in the row format of the drum seed-noise study
(`studies.drum_noise`; its --summary and --protocols read such files). One numba thread:

    NUMBA_NUM_THREADS=1 python -m benchmarks.bench_drum --sizes 10 --seeds 8 --sets A B \\
        [--out docs/data/drum_default_f10.jsonl]
"""

from __future__ import annotations

import pandas as pd

from demcal.drum import DrumConfig
from studies.drum_noise import add_drum_options, drum_row, prepare, summary_table
from studies.runs import benchmark


def main(argv=None) -> None:
    sizes = [DrumConfig().size_factor]
    rows = benchmark(__doc__.splitlines()[0], sizes, add_drum_options, drum_row, argv)
    print(summary_table(prepare(pd.DataFrame(rows))))


if __name__ == "__main__":
    main()
