"""The golden heap and drum of tests/dem/test_golden.py: run them, and (re)write their results.

    python tests/data/make_golden.py              # rewrite tests/data/golden_{heap,drum}.json
    python tests/data/make_golden.py --out F.json # write {"heap": ..., "drum": ...} to F.json

Regenerate the golden files only when the engine's numbers change on purpose (and say so in the
commit). The code-generation target is fixed per process: set $DEMCAL_ENGINE_TARGET before
running this (default portable). The test runs the `--out` form in one subprocess per target.

What is kept of a result is everything that a rerun must reproduce bit for bit: AoRs, particles
inserted and kept, steps, simulated times, geometry, settings, parameters. Left out: wall-clock
fields, file paths, and what names the code rather than its numbers (engine hash, demcal
version, numerics versions).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
MATERIAL = HERE.parents[1] / "config" / "materials" / "limestone.yaml"
GOLDEN = {"heap": HERE / "golden_heap.json", "drum": HERE / "golden_drum.json"}

#: Set C of studies/parameter_sets.py (low sliding, high rolling friction, adhesive): the set
#: whose AoR moved with numpy's AVX-512 power (docs/benchmarks.md, "Portable numerics").
PARAMETERS = {
    "restitution": 0.91,
    "sliding_friction": 0.1,
    "rolling_friction": 0.87,
    "bond_number": 0.075,
}
SEED = 1
#: Tiny settings (tests/heap/test_heap_protocol.py, tests/drum/test_drum_protocol.py); a wall
#: time limit far above their few seconds, so a loaded machine cannot turn one into a timeout.
HEAP_SETTINGS = {"size_factor": 3.0, "measure_window": 0.01, "max_wall_time": 900.0}
DRUM_SETTINGS = {
    "size_factor": 6.0,
    "steady_tolerance": 2.0,
    "measure_windows": 3,
    "max_wall_time": 900.0,
}
#: Not part of a golden result (they differ between reruns or name the code, not its numbers).
LEFT_OUT = (
    "wall_time",
    "cpu_time",
    "particle_timesteps_per_second",
    "startup_time",
    "phase_engine_seconds",
    "engine_hash",
    "demcal_version",
    "numerics",
    "snapshot",
)


def golden_view(result: dict) -> dict:
    """The part of a heap or drum result that a golden file holds."""
    kept = {k: v for k, v in result.items() if k not in LEFT_OUT}
    kept["material"] = {"name": result["material"]["name"]}
    return kept


def run_cases() -> dict:
    """Both golden runs in this process: {"heap": ..., "drum": ...}, plus the numerics they ran
    with under "numerics" (for the test's messages; not compared)."""
    from demcal import fingerprint
    from demcal.drum import DrumConfig, run_drum_test
    from demcal.heap import HeapConfig, run_heap_test
    from demcal.materials import load_material

    material = load_material(MATERIAL)
    heap = run_heap_test(material, PARAMETERS, SEED, HeapConfig(**HEAP_SETTINGS), log=_quiet)
    drum = run_drum_test(material, PARAMETERS, SEED, DrumConfig(**DRUM_SETTINGS), log=_quiet)
    for name, result in (("heap", heap), ("drum", drum)):
        if result["status"] != "ok":
            raise SystemExit(f"golden {name}: {result['status']}: {result['reason']}")
    return {
        "heap": golden_view(heap),
        "drum": golden_view(drum),
        "numerics": fingerprint.numerics(),
        "numpy_dispatch": numpy_dispatch(),
        "wall_time": {"heap": heap["wall_time"], "drum": drum["wall_time"]},
    }


def numpy_dispatch() -> list[str]:
    """numpy's dispatch targets enabled in this process (NPY_DISABLE_CPU_FEATURES removes
    some); empty where numpy does not tell."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:  # a numpy without these private names
        return []
    return [name for name in __cpu_dispatch__ if __cpu_features__.get(name)]


def _quiet(_line: str) -> None:
    pass


def _dump(data: dict, path: Path) -> None:
    # json writes floats with repr: the shortest string that reads back to the same double
    path.write_text(json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="write both results to this file instead")
    args = parser.parse_args(argv)
    results = run_cases()
    if args.out is not None:
        _dump(results, args.out)
        return 0
    for name, path in GOLDEN.items():
        _dump(results[name], path)
        print(f"wrote {path} ({results['numerics']['target']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
