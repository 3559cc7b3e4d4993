"""demcal's DEM engine against LIGGGHTS on the same heap fill, one core, one after the other.

Both codes start from the same packing of a limestone heap (demcal.bulk.insertion, the heap
test's PSD, pedestal radius and fill height for the size factor f) and integrate the same
number of time steps of the fill phase (particles fall into the casing onto the pedestal and pile
up) with the same contact constants: k and gamma from t_c and e for two d_min particles
(physics.md), k_t = 2/7 k, gamma_t = 2/7 gamma, dt = t_c / 20, sliding friction mu_s between
grains and max(1, mu_s) on the rough pedestal, a frictionless casing, and the rolling cap mapped to
LIGGGHTS' `rolling_friction epsd2` (see docs/benchmarks.md for what differs). Parameter set A
(`studies.parameter_sets`: e 0.5, mu_s 0.5, mu_r 0.1, Bo 0): no adhesion, so no cohesion model
is needed. Both codes' constants come from `demcal.export.constants`; the LIGGGHTS input is the
export's (`demcal.export.heap_input` around the `demcal export` fragment).

Counted: demcal, the CPU and wall time of `Simulation.run` only (after the kernels are compiled
or loaded and the first neighbour list is built); LIGGGHTS, its "Loop time" (wall) and the CPU
time of the process minus that of the same input with `run 0` (set-up, reading the data file).
Prints particle-timesteps per second of both and the ratio demcal / LIGGGHTS.

    python -m benchmarks.bench_vs_liggghts [--size-factor 10.5] [--steps 20000] \
        [--liggghts-skin M] [--out results/bench_vs_liggghts.jsonl]

Every row it prints names the CPU (model, LLVM name, main vector extensions; studies/machine.py)
and, with --out, one JSON line per invocation holds both codes' numbers with the CPU model and its
full list of vector extensions (/proc/cpuinfo flags: avx2, fma, avx512f, ...).

Needs the `liggghts` executable (Debian: `apt-get install liggghts`). A benchmark, not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import resource
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import demcal.dem  # noqa: E402
from demcal import fingerprint  # noqa: E402
from demcal.bulk.insertion import insert_particles  # noqa: E402
from demcal.dem import Casing, Pedestal, Simulation, Walls  # noqa: E402
from demcal.export import constants, heap_input, liggghts_data, run_member  # noqa: E402
from demcal.heap import HeapConfig  # noqa: E402
from demcal.heap.geometry import HeapGeometry  # noqa: E402
from demcal.materials import load_material  # noqa: E402
from studies.machine import cpu_label, cpu_record  # noqa: E402
from studies.parameter_sets import PARAMETER_SETS  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SET_A = PARAMETER_SETS["A"]


def _parse() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--material", default=str(ROOT / "config/materials/limestone.yaml"))
    p.add_argument("--size-factor", type=float, default=10.5, help="heap size factor f")
    p.add_argument("--seed", type=int, default=1, help="packing seed")
    p.add_argument("--steps", type=int, default=20000, help="time steps of the fill phase")
    p.add_argument("--dt-fraction", type=float, default=0.05, help="dt = t_c * this")
    p.add_argument(
        "--liggghts-skin",
        type=float,
        default=None,
        help="LIGGGHTS neighbour skin in m (default: 0.9 x the smallest radius, its fastest "
        "of the skins tried in docs/benchmarks.md)",
    )
    p.add_argument("--liggghts", default="liggghts", help="LIGGGHTS executable")
    p.add_argument("--keep", type=Path, help="keep the LIGGGHTS input, data and log here")
    p.add_argument("--skip-liggghts", action="store_true", help="time demcal only")
    p.add_argument("--out", type=Path, help="append one JSON line (with the CPU) to this file")
    return p.parse_args()


def heap_setup(args):
    """Material, packing, the export's constants of set A under the linear law (`constants`:
    demcal's `ContactModel` and the LIGGGHTS fragment come from the same numbers), the walls
    and the time step of the heap test."""
    material = load_material(args.material)
    psd = material.psd
    geometry = HeapGeometry.from_psd(psd, args.size_factor)
    packing = insert_particles(psd, geometry, 0.3, args.seed)
    c = constants(run_member(material, SET_A, HeapConfig(size_factor=args.size_factor)))
    if c.law != "linear":
        raise SystemExit(f"{args.material}: the material's contact law is {c.law}, not linear")
    mu_s, mu_r = SET_A["sliding_friction"], SET_A["rolling_friction"]
    walls = Walls(
        pedestal=Pedestal(geometry.radius, max(1.0, mu_s), max(1.0, mu_r)),
        casing=Casing(geometry.radius),
    )
    dt = material.collision_time * args.dt_fraction
    return material, geometry, packing, c, walls, dt


def run_demcal(args, material, packing, model, walls, dt) -> dict:
    warm = getattr(demcal.dem, "warm_up", None)
    jit = warm() if warm is not None else float("nan")

    def make():
        return Simulation(
            packing.positions, packing.radii, material.density, model, walls, dt, threads=1
        )

    if warm is None:  # an engine without warm_up: compile on a throwaway copy
        start = time.perf_counter()
        make().run(2)
        jit = time.perf_counter() - start
    sim = make()
    sim.run(0)  # first neighbour list and forces at t = 0 (not time stepping)
    load = os.getloadavg()[0]
    wall, cpu = time.perf_counter(), time.process_time()
    outcome = sim.run(args.steps)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    assert outcome.ok, outcome.reason
    n = sim.n_particles
    return {
        "n": n,
        "wall": wall,
        "cpu": cpu,
        "pts_wall": n * args.steps / wall,
        "pts_cpu": n * args.steps / cpu,
        "rebuilds": sim.rebuilds,
        "contacts": sim.contacts(),
        "jit": jit,
        "load": load,
        "skin": sim.skin,
        "z_com": float(np.average(sim.positions[:, 2], weights=sim.masses)),
    }


def liggghts_input(args, geometry, c, dt, skin: float, steps: int) -> str:
    """The export's heap input (`demcal.export.heap_input`, units si) for the same fill: grains
    type 1, the pedestal's top face (the plane z = 0, type 2), the casing (type 3)."""
    return heap_input(
        c, data_file="data.heap", dt=dt, skin=skin, radius=geometry.radius, thermo=1000,
        thermo_columns="step atoms ke c_cm[3]", extra=("compute cm all com",), run=steps,
        title=f"demcal bench_vs_liggghts: heap fill, f = {args.size_factor}, seed {args.seed}",
    )  # fmt: skip


def packing_data(geometry, packing, density: float) -> str:
    """The LIGGGHTS data file of the packing: the box 1.05 R across, from z = -0.1 R to 1.1 x
    the top of the packing."""
    half, top = (
        1.05 * geometry.radius,
        1.1 * max(packing.height, float(packing.positions[:, 2].max() + packing.radii.max())),
    )
    box = ((-half, half), (-half, half), (-0.1 * geometry.radius, top))
    return liggghts_data(packing.positions, packing.radii, density, box)


def _run_liggghts(exe: str, folder: Path, name: str) -> tuple[float, str]:
    """Run LIGGGHTS on folder/name; return (CPU seconds of the process, its log text)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run(
        [exe, "-in", name, "-log", f"{name}.log", "-echo", "none", "-screen", "none"],
        cwd=folder,
        env=dict(os.environ, OMP_NUM_THREADS="1"),
        capture_output=True,
        text=True,
    )
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    log = (folder / f"{name}.log").read_text() if (folder / f"{name}.log").exists() else ""
    if proc.returncode != 0 or "ERROR" in log:
        raise SystemExit(f"LIGGGHTS failed ({proc.returncode}):\n{log[-3000:]}\n{proc.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, log


def run_liggghts(args, material, geometry, packing, c, dt, skin: float) -> dict:
    exe = shutil.which(args.liggghts)
    if exe is None:
        raise SystemExit(f"{args.liggghts} not found: apt-get install liggghts")
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "data.heap").write_text(packing_data(geometry, packing, material.density))
        (folder / "in.setup").write_text(liggghts_input(args, geometry, c, dt, skin, 0))
        (folder / "in.heap").write_text(liggghts_input(args, geometry, c, dt, skin, args.steps))
        setup_cpu, _ = _run_liggghts(exe, folder, "in.setup")
        load = os.getloadavg()[0]
        cpu, log = _run_liggghts(exe, folder, "in.heap")
    loop = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+)", log)
    if not loop:
        raise SystemExit(f"no 'Loop time' in the LIGGGHTS log:\n{log[-2000:]}")
    wall, procs, steps, atoms = loop[-1]
    wall, n = float(wall), int(atoms)
    neigh = re.findall(r"Neighbor list builds = (\d+)", log)
    breakdown = {
        name: float(value)
        for name, value in re.findall(
            r"^(Pair|Neigh|Comm|Outpt|Modify|Other)\s+time \(%\) = ([0-9.eE+-]+)", log, re.M
        )
    }
    ke = re.findall(rf"^\s*{args.steps}\s+(\d+)\s+([0-9.eE+-]+)\s+([0-9.eE+-]+)\s*$", log, re.M)
    return {
        "n": n,
        "procs": int(procs),
        "steps": int(steps),
        "wall": wall,
        "cpu": cpu - setup_cpu,
        "pts_wall": n * int(steps) / wall,
        "pts_cpu": n * int(steps) / max(cpu - setup_cpu, 1e-9),
        "rebuilds": int(neigh[-1]) if neigh else -1,
        "breakdown": breakdown,
        "atoms_end": int(ke[-1][0]) if ke else -1,
        "z_com": float(ke[-1][2]) if ke else float("nan"),
        "load": load,
        "skin": skin,
    }


def main() -> None:
    args = _parse()
    material, geometry, packing, c, walls, dt = heap_setup(args)
    model = c.linear
    n = len(packing.radii)
    cpu = cpu_label()
    print(
        f"machine: {platform.node()} {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cpus; load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}"
    )
    print(f"cpu: {cpu}; vector extensions {' '.join(cpu_record()['cpu_vector_extensions'])}")
    print(f"demcal numerics: {fingerprint.numerics()}")
    print(
        f"heap: f = {args.size_factor}, seed {args.seed}, N = {n} grains, R = "
        f"{geometry.radius * 1e3:.3f} mm, fill height {packing.height * 1e3:.3f} mm, "
        f"dt = {dt:.4g} s, {args.steps} steps ({args.steps * dt:.4g} s simulated); "
        f"k = {model.stiffness:.6g} N/m, gamma = {model.damping:.6g} kg/s"
    )
    d = run_demcal(args, material, packing, model, walls, dt)
    print(
        f"demcal:   {d['pts_wall'] / 1e6:6.2f} M particle-timesteps/s wall, "
        f"{d['pts_cpu'] / 1e6:6.2f} M per CPU-s ({d['wall']:.2f} s wall, {d['cpu']:.2f} s CPU; "
        f"{d['rebuilds']} list builds, skin {d['skin'] * 1e6:.2f} um, {d['contacts']} contacts "
        f"at the end, centre of mass at z = {d['z_com'] * 1e3:.4f} mm; warm-up "
        f"{d['jit']:.2f} s not counted; load {d['load']:.2f}); cpu {cpu}"
    )
    row = {
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "size_factor": args.size_factor,
        "seed": args.seed,
        "steps": args.steps,
        "n": n,
        **cpu_record(),
        "numerics": fingerprint.numerics(),
        "demcal": d,
        "liggghts": None,
    }
    if args.skip_liggghts:
        _write_row(args.out, row)
        return
    skin = (
        args.liggghts_skin if args.liggghts_skin is not None else 0.9 * float(packing.radii.min())
    )
    lg = run_liggghts(args, material, geometry, packing, c, dt, skin)
    parts = ", ".join(f"{k} {v:.2f} s" for k, v in lg["breakdown"].items())
    print(
        f"LIGGGHTS: {lg['pts_wall'] / 1e6:6.2f} M particle-timesteps/s wall, "
        f"{lg['pts_cpu'] / 1e6:6.2f} M per CPU-s ({lg['wall']:.2f} s loop, {lg['cpu']:.2f} s CPU; "
        f"{lg['rebuilds']} list builds, skin {lg['skin'] * 1e6:.2f} um, {lg['atoms_end']} atoms "
        f"and centre of mass at z = {lg['z_com'] * 1e3:.4f} mm at the end; {parts}; "
        f"load {lg['load']:.2f}); cpu {cpu}"
    )
    if lg["n"] != n or lg["atoms_end"] not in (-1, n):
        print(f"WARNING: LIGGGHTS ran {lg['n']} atoms, ended with {lg['atoms_end']} (demcal {n})")
    print(
        f"ratio demcal / LIGGGHTS: {d['pts_wall'] / lg['pts_wall']:.2f} (wall), "
        f"{d['pts_cpu'] / lg['pts_cpu']:.2f} (CPU); load average now "
        f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}; {time.strftime('%Y-%m-%d %H:%M:%S')}; "
        f"cpu {cpu}"
    )
    row["liggghts"] = {k: v for k, v in lg.items() if k != "log"}
    _write_row(args.out, row)


def _write_row(out: Path | None, row: dict) -> None:
    """Append `row` as one JSON line to `out` (if given)."""
    if out is None:
        return
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("a", encoding="utf-8") as f:
        f.write(json.dumps(row, default=str) + "\n")


if __name__ == "__main__":
    main()
