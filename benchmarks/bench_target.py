"""Speed of the portable code-generation target (x86-64-v3) against host tuning, on one heap test
at the workflow's cheap scale (docs/benchmarks.md, "Portable numerics").

One invocation alternates the targets, each heap test in a fresh subprocess (numba fixes its
target per process) with warm numba caches: first one untimed warm-up process per target
(compiles or loads the kernels), then --repeats rounds of portable, host, portable, host, ...
In each timed process the kernels are loaded (`demcal.dem.warm_up`) before the clock starts; the
wall and CPU time of `run_heap_test` itself are measured. Measure on a loaded machine by the
ratio within one invocation: both targets see the same load, interleaved. Both targets must give
the same numbers (portable numerics), which the script checks: the same particles, steps and
AoR, so a time ratio is a speed ratio.

    nice -n 5 python -m benchmarks.bench_target [--repeats 6] [--size-factor 8] [--set A] \
        [--out results/bench_target.jsonl]

Prints one row per heap test (and with --out appends it as a JSON line, with the CPU model and
its vector extensions), then per target the median particle-timesteps per second (the result's
engine rate: stepping only, wall clock), wall and CPU seconds per heap test, and the host /
portable speed ratio (portable CPU time / host CPU time per round: > 1 means host is faster)
with its range over the rounds.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

from studies.machine import cpu_label, cpu_record
from studies.parameter_sets import PARAMETER_SETS

ROOT = Path(__file__).resolve().parents[1]
#: The parameter sets offered (A: frictional, no adhesion; C: low sliding, high rolling friction,
#: adhesive, whose AoR moved with numpy's AVX-512 power).
SETS = {name: PARAMETER_SETS[name] for name in ("A", "C")}
TARGETS = ("portable", "host")
#: Inherited variables that would override the target under test.
CLEARED = ("DEMCAL_ENGINE_TARGET", "NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES")


def _parse(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=6, help="timed rounds (one heap per target)")
    p.add_argument("--size-factor", type=float, default=8.0, help="heap size factor f")
    p.add_argument("--set", choices=sorted(SETS), default="A", help="parameter set")
    p.add_argument("--seed", type=int, default=1, help="packing seed")
    p.add_argument("--material", default=str(ROOT / "config/materials/limestone.yaml"))
    p.add_argument("--out", type=Path, help="append one JSON line per heap test here")
    p.add_argument("--child", choices=TARGETS, help=argparse.SUPPRESS)
    p.add_argument("--warm-only", action="store_true", help=argparse.SUPPRESS)
    return p.parse_args(argv)


def child(args) -> None:
    """One heap test under the target set in the environment; one JSON line on stdout."""
    import demcal.dem
    from demcal import fingerprint
    from demcal.heap import HeapConfig, run_heap_test
    from demcal.materials import load_material

    startup = demcal.dem.warm_up()
    if args.warm_only:
        print(json.dumps({"target": args.child, "startup": startup}))
        return
    material = load_material(args.material)
    config = HeapConfig(size_factor=args.size_factor, threads=1)
    load = os.getloadavg()[0]
    wall, cpu = time.perf_counter(), time.process_time()
    result = run_heap_test(material, SETS[args.set], args.seed, config, log=lambda _line: None)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    print(
        json.dumps(
            {
                "target": args.child,
                "numerics": fingerprint.numerics(),
                "status": result["status"],
                "aor": result["aor"],
                "particles_inserted": result["particles_inserted"],
                "particles_kept": result["particles_kept"],
                "steps": result["steps"],
                "pts_per_s": result["particle_timesteps_per_second"],
                "wall": wall,
                "cpu": cpu,
                "startup": startup,
                "load_before": load,
                "load_after": os.getloadavg()[0],
            }
        )
    )


def _spawn(args, target: str, *extra: str) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in CLEARED}
    env.update(DEMCAL_ENGINE_TARGET=target, NUMBA_NUM_THREADS="1")
    command = [
        sys.executable,
        "-m",
        "benchmarks.bench_target",
        "--child",
        target,
        "--size-factor",
        str(args.size_factor),
    ]
    command += [
        "--set",
        args.set,
        "--seed",
        str(args.seed),
        "--material",
        str(Path(args.material).resolve()),
    ]
    command += extra
    proc = subprocess.run(command, env=env, cwd=ROOT, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise SystemExit(f"{target}: exit {proc.returncode}\n{proc.stderr[-4000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _median_range(values: list[float], scale: float = 1.0, digits: int = 2) -> str:
    v = [x * scale for x in values]
    return f"{statistics.median(v):.{digits}f} ({min(v):.{digits}f}-{max(v):.{digits}f})"


def main(argv=None) -> None:
    args = _parse(argv)
    if args.child:
        child(args)
        return
    started = time.strftime("%Y-%m-%d %H:%M:%S %Z")
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"cpu: {cpu_label()}, {os.cpu_count()} logical CPUs")
    print(f"vector extensions: {' '.join(cpu_record()['cpu_vector_extensions'])}")
    print(
        f"heap: f = {args.size_factor:g}, set {args.set} {SETS[args.set]}, seed {args.seed}, "
        f"1 thread; {args.repeats} rounds of {' / '.join(TARGETS)}; start {started}, "
        f"load average {load}"
    )
    for target in TARGETS:
        warm = _spawn(args, target, "--warm-only")
        print(f"warm-up {target}: kernels ready in {warm['startup']:.1f} s (not timed)")
    rows: list[dict] = []
    for k in range(args.repeats):
        for target in TARGETS:
            row = {"round": k + 1, **_spawn(args, target), "set": args.set}
            row.update(size_factor=args.size_factor, seed=args.seed, **cpu_record())
            rows.append(row)
            print(
                f"round {k + 1} {target:8s} {row['numerics']['target']:14s} {row['status']} "
                f"aor {row['aor']!r} kept {row['particles_kept']}/{row['particles_inserted']} "
                f"steps {row['steps']}: {row['pts_per_s'] / 1e6:6.2f} M pts/s, "
                f"{row['wall']:6.2f} s wall, {row['cpu']:6.2f} s CPU, "
                f"load {row['load_before']:.2f}-{row['load_after']:.2f}",
                flush=True,
            )
            if args.out is not None:
                args.out.parent.mkdir(parents=True, exist_ok=True)
                with args.out.open("a", encoding="utf-8") as f:
                    f.write(json.dumps(row) + "\n")
    same = {(r["aor"], r["particles_kept"], r["particles_inserted"], r["steps"]) for r in rows}
    print(
        "results identical across targets and rounds: "
        + ("yes" if len(same) == 1 else f"NO ({len(same)} different)")
    )
    by = {t: [r for r in rows if r["target"] == t] for t in TARGETS}
    print("per target, median (range) over rounds:")
    for target, runs in by.items():
        print(
            f"  {target:8s} {runs[0]['numerics']['target']:14s} "
            f"{_median_range([r['pts_per_s'] for r in runs], 1e-6)} M particle-timesteps/s, "
            f"{_median_range([r['wall'] for r in runs])} s wall, "
            f"{_median_range([r['cpu'] for r in runs])} s CPU per heap test, "
            f"{runs[0]['particles_kept']} of {runs[0]['particles_inserted']} particles kept, "
            f"{runs[0]['steps']} steps"
        )
    cpu_ratio = [p["cpu"] / h["cpu"] for p, h in zip(by["portable"], by["host"], strict=True)]
    rate_ratio = [
        h["pts_per_s"] / p["pts_per_s"] for p, h in zip(by["portable"], by["host"], strict=True)
    ]
    spread = statistics.stdev(cpu_ratio) if len(cpu_ratio) > 1 else float("nan")
    print(
        f"host / portable speed: CPU time {_median_range(cpu_ratio, digits=3)}, mean "
        f"{statistics.mean(cpu_ratio):.3f} +- {spread:.3f} (std); engine "
        f"rate {_median_range(rate_ratio, digits=3)}; end {time.strftime('%H:%M:%S')}, "
        f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}"
    )


if __name__ == "__main__":
    main()
