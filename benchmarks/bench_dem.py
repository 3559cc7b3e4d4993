"""DEM engine throughput on a dense settled polydisperse bed (limestone PSD).

Builds (and caches) a bed of N spheres settled under gravity on the pedestal inside the casing,
then times `--steps` steps per thread count and prints a Markdown table: particle-timesteps per
second, contacts per particle, neighbour rebuilds. Also measures the first JIT compile (empty
numba cache) and the start-up of a second process with a warm cache.

    python -m benchmarks.bench_dem --sizes 2000 8000 18000 --threads 1 2
    python -m benchmarks.bench_dem --sizes 4000 --threads 1 --contact-law linear hertz

`--contact-law hertz` runs the same settled bed (settled under the linear law) with the Hertz law
of `demcal.bulk.contact`: Young's modulus matched to the collision time of two d_min particles at
`--impact-velocity`, e, mu_s, mu_r as LIGGGHTS coefficients, sjkr cohesion with the linear law's
pull-off force Bo g m_50 for a d50 pair; the same time step. It relaxes for `--relax` steps (the
overlaps of the two laws differ) before the timed steps. Laws alternate per measurement.

PSD: log-normal fit by volume of d10/d50/d90 = 97/138/194 um (sigma = ln(194/97)/2.563),
sampled by number (median d50 exp(-3 sigma^2)), truncated to d50 exp(+-2.5 sigma) by volume.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

THREADS_ENV = "NUMBA_NUM_THREADS"


def _parse() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[2000, 8000, 18000])
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument("--steps", type=int, default=2000, help="timed steps per measurement")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--cache-dir", type=Path, default=Path(tempfile.gettempdir()) / "demcal-bench")
    p.add_argument("--skip-compile", action="store_true", help="skip the JIT/start-up timing")
    p.add_argument("--contact-law", nargs="+", choices=("linear", "hertz"), default=["linear"])
    p.add_argument("--impact-velocity", type=float, default=0.5, help="hertz: m/s of the Y match")
    p.add_argument("--relax", type=int, default=2000, help="hertz: untimed steps first")
    p.add_argument("--repeat", type=int, default=1, help="measurements per size, threads, law")
    p.add_argument("--startup-probe", action="store_true", help=argparse.SUPPRESS)
    return p.parse_args()


ARGS = _parse()
os.environ.setdefault(THREADS_ENV, str(max(ARGS.threads)))

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402

from demcal.bulk.contact import hertz_model, hertz_youngs_modulus  # noqa: E402
from demcal.dem import Casing, ContactModel, Pedestal, Simulation, Walls  # noqa: E402

RHO, T_C, G = 2761.0, 6.8e-5, 9.81
D50, SIGMA = 138e-6, math.log(194 / 97) / (2 * 1.2816)
D_MIN, D_MAX = D50 * math.exp(-2.5 * SIGMA), D50 * math.exp(2.5 * SIGMA)
E, MU_S, MU_R, BO = 0.5, 0.5, 0.1, 0.1


def diameters(n: int, rng: np.random.Generator) -> np.ndarray:
    """Number-based sample of the volume log-normal (Hatch-Choate: ln d_num = ln d50 - 3 s^2)."""
    out = np.empty(0)
    while out.size < n:
        d = rng.lognormal(math.log(D50) - 3 * SIGMA**2, SIGMA, 2 * n)
        out = np.concatenate([out, d[(d >= D_MIN) & (d <= D_MAX)]])
    return out[:n]


@njit(cache=True)
def _insert(radii, big_r, height, candidates):
    """Random sequential insertion in the cylinder r < R, 0 < z < H without overlaps, trying
    the uniform [0, 1)^3 `candidates` in turn."""
    n = radii.shape[0]
    cs = 2.0 * radii.max()
    nx = int(2 * big_r / cs) + 1
    nz = int(height / cs) + 1
    cap = 64
    grid = -np.ones((nx, nx, nz, cap), dtype=np.int64)
    fill = np.zeros((nx, nx, nz), dtype=np.int64)
    x = np.empty((n, 3))
    placed = 0
    for t in range(candidates.shape[0]):
        if placed == n:
            break
        r = radii[placed]
        u = candidates[t]
        p = np.array([big_r * (2 * u[0] - 1), big_r * (2 * u[1] - 1), r + u[2] * (height - 2 * r)])
        if math.hypot(p[0], p[1]) > big_r - r:
            continue
        ci, cj, ck = int((p[0] + big_r) / cs), int((p[1] + big_r) / cs), int(p[2] / cs)
        ok = True
        for a in range(max(ci - 1, 0), min(ci + 2, nx)):
            for b in range(max(cj - 1, 0), min(cj + 2, nx)):
                for c in range(max(ck - 1, 0), min(ck + 2, nz)):
                    for s in range(fill[a, b, c]):
                        q = grid[a, b, c, s]
                        if ((x[q] - p) ** 2).sum() < (r + radii[q]) ** 2:
                            ok = False
        if ok and fill[ci, cj, ck] < cap:
            x[placed] = p
            grid[ci, cj, ck, fill[ci, cj, ck]] = placed
            fill[ci, cj, ck] += 1
            placed += 1
    return x[:placed]


def model_for(radii_min: float, collision_time: float = T_C) -> ContactModel:
    m_ref = RHO * math.pi / 6 * (2 * radii_min) ** 3
    m_50 = RHO * math.pi / 6 * D50**3
    return ContactModel.from_collision(
        collision_time, E, m_ref, MU_S, MU_R, adhesion_force=BO * G * m_50
    )


def settled_bed(n: int, seed: int, cache_dir: Path):
    """(positions, radii, pedestal radius) of a bed at rest (E_kin < 1e-2 E_ela), cached."""
    path = cache_dir / f"bed_{n}_{seed}.npz"
    if path.exists():
        data = np.load(path)
        return data["x"], data["r"], float(data["big_r"])
    rng = np.random.default_rng(seed)
    radii = np.sort(0.5 * diameters(n, rng))[::-1].copy()  # largest first: insertion succeeds
    solid = (4 / 3 * np.pi * radii**3).sum()
    big_r = (solid / (0.6 * 2 * np.pi)) ** (1 / 3)  # settled bed about 2 R high
    x = _insert(radii, big_r, solid / (0.2 * np.pi * big_r**2), rng.random((1000 * n, 3)))
    assert x.shape[0] == n, "insertion stalled"
    # A fall of several R makes the big particles (k is set by the smallest) overlap beyond the
    # blow-up limit, so the fall happens with a 9x stiffer model first, then the real model
    # relaxes the bed from rest.
    for stiffer in (3.0, 1.0):
        sim = _simulation(x, radii, big_r, threads=1, stiffer=stiffer)
        for _ in range(300):
            assert sim.run(1000).ok, "settling blew up"
            e = sim.energies()
            print(
                f"settling N={n} stiffness x{stiffer**2:g}: t = {sim.time:.4f} s, "
                f"E_kin/E_ela = {e.kinetic / max(e.elastic, 1e-300):.3g}",
                flush=True,
            )
            if sim.time > 0.02 and e.kinetic < 1e-2 * e.elastic:
                break
        order = np.argsort(sim.ids)
        x, radii = sim.positions[order].copy(), sim.radii[order].copy()
    cache_dir.mkdir(parents=True, exist_ok=True)
    np.savez(path, x=x, r=radii, big_r=big_r)
    return x, radii, big_r


def hertz_for(impact_velocity: float):
    """The `hertz` law with the linear law's time scale and pull-off force (see the docstring)."""
    youngs = hertz_youngs_modulus(RHO, D_MIN, T_C, impact_velocity, 0.25)
    parameters = {"restitution": E, "sliding_friction": MU_S, "rolling_friction": MU_R}
    adhesion = BO * G * RHO * math.pi / 6 * D50**3
    return hertz_model(
        parameters, youngs_modulus=youngs, poisson_ratio=0.25, adhesion_force=adhesion, d50=D50
    )


def _simulation(x, radii, big_r, threads, stiffer=1.0, law="linear"):
    walls = Walls(pedestal=Pedestal(big_r, max(1.0, MU_S), max(1.0, MU_R)), casing=Casing(big_r))
    model = model_for(D_MIN / 2, T_C / stiffer)
    if law == "hertz":
        model = hertz_for(ARGS.impact_velocity)
    return Simulation(x, radii, RHO, model, walls, T_C / stiffer / 20, threads=threads)


def measure(n: int, threads: int, law: str = "linear") -> dict:
    x, radii, big_r = settled_bed(n, ARGS.seed, ARGS.cache_dir)
    sim = _simulation(x, radii, big_r, threads, law=law)
    assert sim.run(20 + (ARGS.relax if law == "hertz" else 0)).ok  # compile, first list, relax
    before = sim.rebuilds
    start, cpu = time.perf_counter(), time.process_time()
    assert sim.run(ARGS.steps).ok
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    pair_ns = _pair_pass_ns(sim)
    return {
        "pair_ns": pair_ns,
        "n": n,
        "threads": threads,
        "law": law,
        "pts": n * ARGS.steps / wall,
        "cpu": n * ARGS.steps / cpu,
        "contacts": 2 * sim.contacts() / n,
        "rebuilds": sim.rebuilds - before,
    }


def _pair_pass_ns(sim, reps: int = 200) -> float:
    """Wall-clock ns per neighbour-list entry of the pair pass alone (the law's kernel with its
    compaction and scatter) on the simulation's current list, on copies of its arrays: the
    fastest of `reps` passes (the least disturbed by other processes)."""
    from demcal.dem import integrate

    x, v, w, vp, wp, f, tq, r, m = (a.copy() for a in sim._state_args()[:9])
    offsets, nbr, xt, xr, live, law, cp = sim._list_args()[:7]
    xt, xr, live = xt.copy(), xr.copy(), live.copy()
    n = sim.n_particles
    best = math.inf
    for _ in range(reps):
        start = time.perf_counter()
        integrate._pair_pass(
            law, 0, n, offsets, nbr, x, v, w, vp, wp, r, m, xt, xr, live, cp, sim.dt, f, tq, f, tq
        )
        best = min(best, time.perf_counter() - start)
    return 1e9 * best / max(nbr.size, 1)


def startup_probe() -> None:
    """Import, build a tiny simulation and run a step (timed by the parent process)."""
    x = np.array([[0.0, 0.0, 1e-4], [0.0, 0.0, 3e-4]])
    sim = _simulation(x, np.array([1e-4, 1e-4]), 1e-3, threads=1)
    sim.run(10)
    sim.energies()


def compile_times() -> tuple[float, float]:
    """Wall time of the probe with an empty numba cache (JIT compile) and again (warm cache)."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, NUMBA_NUM_THREADS="1")
        times = []
        for _ in range(2):
            start = time.perf_counter()
            subprocess.run([sys.executable, __file__, "--startup-probe"], env=env, check=True)
            times.append(time.perf_counter() - start)
    return times[0], times[1]


def main() -> None:
    if ARGS.startup_probe:
        startup_probe()
        return
    load = os.getloadavg()
    print(f"load average before: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    rows = [
        measure(n, t, law)
        for n in ARGS.sizes
        for t in ARGS.threads
        for _ in range(ARGS.repeat)
        for law in ARGS.contact_law
    ]
    print(
        "\n| N | threads | law | particle-timesteps/s | per CPU-s | speed-up | "
        "contacts/particle | rebuilds | pair pass, ns per list entry (fastest) |"
    )
    print("|---:|---:|---|---:|---:|---:|---:|---:|---:|")
    serial = {(r["n"], r["law"]): r["pts"] for r in rows if r["threads"] == 1}
    for r in rows:
        key = (r["n"], r["law"])
        up = f"{r['pts'] / serial[key]:.2f}" if key in serial else "-"
        print(
            f"| {r['n']} | {r['threads']} | {r['law']} | {r['pts']:.3g} | {r['cpu']:.3g} | {up} | "
            f"{r['contacts']:.2f} | "
            f"{r['rebuilds']} / {ARGS.steps} steps | {r['pair_ns']:.2f} |"
        )
    if set(ARGS.contact_law) == {"linear", "hertz"}:
        for n in ARGS.sizes:
            for t in ARGS.threads:

                def best(key, pick, n=n, t=t):
                    return {law: pick([r[key] for r in rows if (r["n"], r["threads"], r["law"])
                                       == (n, t, law)]) for law in ARGS.contact_law}  # fmt: skip

                pts, ns = best("pts", max), best("pair_ns", min)
                print(f"N = {n}, {t} thread(s), best of {ARGS.repeat}: hertz / linear "
                      f"particle-timesteps/s = {pts['hertz'] / pts['linear']:.3f}; pair pass "
                      f"{ns['hertz']:.2f} / {ns['linear']:.2f} ns per list entry = "
                      f"{ns['hertz'] / ns['linear']:.3f}")  # fmt: skip
    if not ARGS.skip_compile:
        cold, warm = compile_times()
        print(
            f"\nfirst process (empty numba cache, JIT compile): {cold:.1f} s; "
            f"second process (warm cache): {warm:.1f} s (both include Python start-up)"
        )
    load = os.getloadavg()
    print(f"load average after: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


if __name__ == "__main__":
    main()
