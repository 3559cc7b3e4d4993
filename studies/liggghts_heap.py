"""The peer check of demcal's heap test: the same heap run in LIGGGHTS 3.8 (docs/evidence.md,
"Peer check: demcal's heap against LIGGGHTS (hertz law)"; its cost: docs/benchmarks.md, "Matched
heap test in LIGGGHTS"; what is matched and how: studies/liggghts/README.md).

demcal's `hertz` law is LIGGGHTS' Hertz-Mindlin model, so the heap test run in both codes on
the same packings must give the same AoR within the seed noise; `--law linear` checks the
harness (walls, deletion, rest test, measure) with the linear law, whose LIGGGHTS mapping is
not exact. One run: demcal's packing for (material, size factor f, seed) (`bulk.insertion`,
the same diameters and positions as `demcal heap` for that seed), written as a LIGGGHTS data
file; the input of the export (`demcal.export.heap_input`: the `demcal export` fragment of the
parameters under the law, the pedestal as an STL mesh, the casing); then the phases of
docs/heap_test.md driven from Python through LIGGGHTS' library interface (libliggghts.so.3,
ctypes): `run` chunks of `check_interval` steps, after each one the rest test E_kin < rest_ratio
* E_ela (E_ela the Hertz normal elastic energy of every overlap, 8/15 Y* sqrt(R*) delta^(5/2),
from LIGGGHTS' positions and radii) and at least sqrt(2 H / g) into the phase; fill -> `unfix
casing` -> settle (particles below z = 0 deleted before each check) -> measure window (AoR at
every check at rest, the last one is `aor`). The AoRs are demcal's functions
(`heap.measure.aor_center_of_mass`, `aor_profile`) on LIGGGHTS' final state.

    python -m studies.liggghts_heap [--size-factor 8] [--seeds 1 2 3] [--law hertz|linear]
        [--restitution 0.5] [--sliding-friction 0.3 0.6] [--rolling-friction 0.05 0.2 0.5]
        [--bond-number 0] [--code liggghts|demcal] [--out FILE] [--keep DIR]
    python -m studies.liggghts_heap --summary docs/data/liggghts_heap_hertz.jsonl \
        docs/data/demcal_heap_hertz.jsonl

The grid is every combination of the listed values x every seed, run one after the other, each
LIGGGHTS run in a child process (a LIGGGHTS error exits its process; the grid goes on). One JSON
line per run on stdout, appended to --out (default: the docs/data file of the code and law,
`liggghts_heap_hertz.jsonl`, `demcal_heap_hertz.jsonl` or, for --law linear,
`liggghts_heap_linear_check.jsonl`). `--code demcal` runs `demcal.heap.run_heap_test` on the
same points with the same `HeapConfig` and `contact_law` = `--law`.

Needs Debian's `liggghts` + `libliggghts3` (3.8.0).
"""

from __future__ import annotations

import argparse
import ctypes
import dataclasses
import itertools
import json
import math
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from scipy.spatial import cKDTree  # noqa: E402

from demcal.bulk.contact import GRAVITY, collision_time  # noqa: E402
from demcal.bulk.insertion import insert_particles  # noqa: E402
from demcal.export import constants, heap_input, liggghts_data, run_member  # noqa: E402
from demcal.heap.config import HeapConfig  # noqa: E402
from demcal.heap.geometry import HeapGeometry  # noqa: E402
from demcal.heap.measure import aor_center_of_mass, aor_profile  # noqa: E402
from demcal.materials import load_material  # noqa: E402
from studies.machine import cpu_label, cpu_record  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
#: --out by (code, law): the docs/data file each regenerates
DATA = {
    ("liggghts", "hertz"): ROOT / "docs/data/liggghts_heap_hertz.jsonl",
    ("demcal", "hertz"): ROOT / "docs/data/demcal_heap_hertz.jsonl",
    ("liggghts", "linear"): ROOT / "docs/data/liggghts_heap_linear_check.jsonl",
    ("demcal", "linear"): ROOT / "docs/data/liggghts_heap_linear_check.jsonl",
}
LIBRARY = "libliggghts.so.3"
#: Pedestal mesh: polygon of this many sides (inscribed in R: 0.05 % of R short between
#: vertices), side wall down to z = -SIDE_DEPTH * R.
SEGMENTS = 96
SIDE_DEPTH = 1.0


# -- constants of one run --------------------------------------------------------------------
@dataclasses.dataclass
class Setup:
    material: object
    geometry: HeapGeometry
    packing: object
    config: HeapConfig
    params: dict
    youngs: float
    poisson: float
    cohesion: float
    dt: float
    impact_speed: float
    law: str = "hertz"
    linear: object = None  # the linear law's ContactModel (law "linear")
    constants: object = None  # the export's Constants of the run (demcal.export.constants)


def heap_config(args) -> HeapConfig:
    """The heap settings of both codes' runs (the contact law set by the caller)."""
    return HeapConfig(
        size_factor=args.size_factor,
        dt_fraction=args.dt_fraction,
        check_interval=args.check_interval,
        max_sim_time=args.max_sim_time,
    )


def build(args, params: dict, seed: int) -> Setup:
    material = load_material(args.material)
    psd = material.psd
    law = getattr(args, "law", "hertz")
    config = dataclasses.replace(heap_config(args), contact_law=law)
    geometry = HeapGeometry.from_psd(psd, config.size_factor)
    packing = insert_particles(psd, geometry, config.solid_fraction, int(seed))
    # The export's constants of the parameters as the heap runs them (bulk.contact: for linear
    # k, gamma from t_c and e for two d_min particles; for hertz the material's Young's modulus
    # or the matched one, its Poisson ratio, the sjkr cohesion of Bo g m_a) and demcal's time
    # step (dt_fraction of the law's collision time), so both codes run the same input.
    c = constants(run_member(material, params, config))
    if c.law != law:
        raise SystemExit(f"{args.material} sets contact_law {c.law}: --law {law} cannot run")
    dt = config.dt_fraction * collision_time(material, config)
    if law == "linear":
        if params["bond_number"]:
            raise SystemExit("--law linear: Bo = 0 only (LIGGGHTS has no linear adhesion model)")
        return Setup(
            material, geometry, packing, config, params, 0.0, 0.0, 0.0, dt, 0.0, "linear",
            c.linear, c,
        )  # fmt: skip
    contact = c.member.contact
    return Setup(
        material, geometry, packing, config, params, contact.youngs_modulus,
        contact.poisson_ratio, c.hertz.cohesion_energy_density, dt, contact.impact_velocity,
        constants=c,
    )  # fmt: skip


def pedestal_stl(radius: float, segments: int = SEGMENTS, depth: float = SIDE_DEPTH) -> str:
    """ASCII STL of the pedestal: the top disc (z = 0; a fan of `segments` triangles from the
    centre to a regular polygon inscribed in R) and the cylinder side down to z = -depth R (one
    row of quads, two triangles each): 3 x segments facets. Few facets: LIGGGHTS' mesh wall
    costs per facet (with 2,976 facets its "Other" time was 80 % of the loop at f = 4)."""
    ring = [
        np.array([radius * math.cos(a), radius * math.sin(a)])
        for a in 2 * math.pi * np.arange(segments) / segments
    ]
    centre = np.zeros(3)
    facets = []
    for j in range(segments):
        p0, p1 = ring[j], ring[(j + 1) % segments]
        facets.append((centre, np.array([*p0, 0.0]), np.array([*p1, 0.0])))
        q00, q10 = np.array([*p0, 0.0]), np.array([*p1, 0.0])
        q01, q11 = np.array([*p0, -depth * radius]), np.array([*p1, -depth * radius])
        facets.append((q00, q01, q10))
        facets.append((q10, q01, q11))
    out = ["solid pedestal"]
    for a, b, c in facets:
        n = np.cross(b - a, c - a)
        n = n / np.linalg.norm(n)
        out.append(f"facet normal {n[0]:.9e} {n[1]:.9e} {n[2]:.9e}")
        out.append("outer loop")
        out.extend(f"vertex {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}" for p in (a, b, c))
        out.append("endloop")
        out.append("endfacet")
    out.append("endsolid pedestal")
    return "\n".join(out) + "\n"


def liggghts_input(s: Setup, data_file: str, stl_file: str, seed: int) -> str:
    """The export's heap input (`demcal.export.heap_input`) of the run: its fragment, the
    pedestal mesh `stl_file`, thermo output every 10 checks, `run 0` (the phases are sent
    chunk by chunk)."""
    p = s.params
    title = (
        f"{s.material.name}, f = {s.config.size_factor:g}, seed {seed}, e {p['restitution']}, "
        f"mu_s {p['sliding_friction']}, mu_r {p['rolling_friction']}, Bo {p['bond_number']} "
        f"({s.config.adhesion_mass}), law {s.law}"
    )
    return heap_input(
        s.constants, data_file=data_file, dt=s.dt, skin=0.9 * float(s.packing.radii.min()),
        radius=s.geometry.radius, pedestal_stl=stl_file, thermo=10 * s.config.check_interval,
        title=title,
    )  # fmt: skip


# -- LIGGGHTS through its library --------------------------------------------------------------
class Liggghts:
    """A LIGGGHTS instance in this process (libliggghts.so.3: lammps_open_no_mpi, ...)."""

    def __init__(self, log: Path, library: str = LIBRARY):
        self.lib = ctypes.CDLL(library, mode=ctypes.RTLD_GLOBAL)
        self.lib.lammps_command.restype = ctypes.c_char_p
        self.lib.lammps_extract_atom.restype = ctypes.c_void_p
        self.lib.lammps_extract_global.restype = ctypes.c_void_p
        self.ptr = ctypes.c_void_p()
        # "-screen none" crashes fix mesh/surface (it prints to a NULL screen): a file instead.
        screen = log.with_name("screen.liggghts")
        argv = [
            b"liggghts",
            b"-screen",
            str(screen).encode(),
            b"-log",
            str(log).encode(),
            b"-echo",
            b"log",
        ]
        self.lib.lammps_open_no_mpi(
            len(argv), (ctypes.c_char_p * len(argv))(*argv), ctypes.byref(self.ptr)
        )

    def command(self, line: str) -> None:
        self.lib.lammps_command(self.ptr, line.encode())

    def file(self, path: Path) -> None:
        self.lib.lammps_file(self.ptr, str(path).encode())

    def nlocal(self) -> int:
        p = self.lib.lammps_extract_global(self.ptr, b"nlocal")
        return ctypes.cast(p, ctypes.POINTER(ctypes.c_int))[0]

    def _vector(self, name: str, n: int) -> np.ndarray:
        p = self.lib.lammps_extract_atom(self.ptr, name.encode())
        return np.ctypeslib.as_array(ctypes.cast(p, ctypes.POINTER(ctypes.c_double)), (n,)).copy()

    def _array3(self, name: str, n: int) -> np.ndarray:
        p = self.lib.lammps_extract_atom(self.ptr, name.encode())
        rows = ctypes.cast(p, ctypes.POINTER(ctypes.POINTER(ctypes.c_double)))
        return np.ctypeslib.as_array(rows[0], (n, 3)).copy()

    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities, radii, masses of the atoms (one process: all of them)."""
        n = self.nlocal()
        if n == 0:
            z = np.zeros((0, 3))
            return z, z, np.zeros(0), np.zeros(0)
        return (
            self._array3("x", n),
            self._array3("v", n),
            self._vector("radius", n),
            self._vector("rmass", n),
        )

    def close(self) -> None:
        self.lib.lammps_close(self.ptr)


def energies(
    x,
    v,
    r,
    m,
    youngs: float,
    poisson: float,
    radius: float,
    casing: bool,
    stiffness: float | None = None,
) -> tuple[float, float, float]:
    """(E_kin, E_ela, largest overlap / smaller radius): translational kinetic energy and the Hertz
    normal elastic energy 8/15 Y* sqrt(R*) delta^(5/2) of every grain pair, pedestal (the solid
    cylinder: top face, rim edge, side) and casing contact (R* = r_i at walls); with
    `stiffness` (the linear law) k delta^2 / 2 instead."""
    if len(r) == 0:
        return 0.0, 0.0, 0.0
    y_eff = youngs / (2.0 * (1.0 - poisson**2))

    def normal(r_eff, delta):
        if stiffness is not None:
            return float(np.sum(0.5 * stiffness * delta**2))
        return float(np.sum(8.0 / 15.0 * y_eff * np.sqrt(r_eff) * delta**2.5))

    e_kin = 0.5 * float(np.sum(m * np.einsum("ij,ij->i", v, v)))
    pairs = cKDTree(x).query_pairs(2.0 * float(r.max()), output_type="ndarray")
    e_ela, worst = 0.0, 0.0
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        delta = r[i] + r[j] - np.linalg.norm(x[i] - x[j], axis=1)
        on = delta > 0
        i, j, delta = i[on], j[on], delta[on]
        r_eff = r[i] * r[j] / (r[i] + r[j])
        e_ela += normal(r_eff, delta)
        if len(delta):
            worst = float(np.max(delta / np.minimum(r[i], r[j])))
    rho = np.hypot(x[:, 0], x[:, 1])
    z = x[:, 2]
    dist = np.where(
        rho <= radius,
        np.where(z >= 0, z, np.inf),  # above the top face (inside: deleted at the next check)
        np.where(z >= 0, np.hypot(rho - radius, z), rho - radius),  # rim edge, side
    )
    walls = [r - dist]
    if casing:
        walls.append(r - (radius - rho))
    for delta in walls:
        on = delta > 0
        e_ela += normal(r[on], delta[on])
        if on.any():
            worst = max(worst, float(np.max(delta[on] / r[on])))
    return e_kin, e_ela, worst


class Stop(Exception):
    def __init__(self, status: str, reason: str):
        super().__init__(reason)
        self.status, self.reason = status, reason


def run_liggghts_heap(args, params: dict, seed: int) -> dict:
    """One heap run in LIGGGHTS (this process): the result row."""
    wall_start = time.perf_counter()
    cpu_start = time.process_time()
    s = build(args, params, seed)
    folder = (
        Path(args.keep) / run_name(params, seed, args.size_factor, s.law) if args.keep else None
    )
    if folder is None:
        import tempfile

        folder = Path(tempfile.mkdtemp(prefix="lg_heap_"))
    folder.mkdir(parents=True, exist_ok=True)
    r_ped = s.geometry.radius
    half = r_ped + 4.0 * s.material.psd.d_max
    packing = s.packing
    top = 1.1 * max(packing.height, float(packing.positions[:, 2].max() + packing.radii.max()))
    box = ((-half, half), (-half, half), (-1.02 * SIDE_DEPTH * r_ped, top))
    (folder / "data.heap").write_text(
        liggghts_data(packing.positions, packing.radii, s.material.density, box)
    )
    (folder / "pedestal.stl").write_text(pedestal_stl(r_ped))
    (folder / "in.heap").write_text(liggghts_input(s, "data.heap", "pedestal.stl", seed))
    cfg = s.config
    rest_time = math.sqrt(2.0 * s.packing.height / GRAVITY)
    row = {
        "code": "liggghts",
        "law": s.law,
        "material": s.material.name,
        "size_factor": cfg.size_factor,
        "seed": int(seed),
        "parameters": params,
        "status": "ok",
        "reason": "",
        "n": len(s.packing.radii),
        "kept": None,
        "aor": None,
        "aor_first": None,
        "aor_profile": None,
        "aor_measurements": 0,
        "sim_time": {"fill": 0.0, "settle": 0.0, "measure": 0.0, "total": 0.0},
        "steps": 0,
        "dt": s.dt,
        "youngs_modulus": s.youngs,
        "poisson_ratio": s.poisson,
        "cohesion_energy_density": s.cohesion,
        "impact_speed": s.impact_speed,
        "pedestal_radius": r_ped,
        "fill_height": s.packing.height,
        "rest_time": rest_time,
        "check_interval": cfg.check_interval,
        "rest_ratio": cfg.rest_ratio,
        "measure_window": cfg.measure_window,
        "folder": str(folder),
    }
    lg = Liggghts(folder / "log.liggghts")
    os.chdir(folder)
    setup_wall = time.perf_counter()
    lg.file(folder / "in.heap")
    setup_wall = time.perf_counter() - setup_wall
    clock = {"wall": 0.0, "cpu": 0.0, "pts": 0, "checks": 0.0}
    state = {"t": 0.0, "steps": 0, "casing": True, "delete": False, "max_ratio": 0.0}

    def chunk() -> tuple[bool, tuple]:
        """Run one check interval; delete below z = 0 (after the release); the rest test."""
        n0 = lg.nlocal()
        w0, c0 = time.perf_counter(), _cpu()
        lg.command(f"run {cfg.check_interval} post no")
        clock["wall"] += time.perf_counter() - w0
        clock["cpu"] += _cpu() - c0
        clock["pts"] += n0 * cfg.check_interval
        state["t"] += cfg.check_interval * s.dt
        state["steps"] += cfg.check_interval
        w1 = time.perf_counter()
        if state["delete"]:
            lg.command("delete_atoms region below compress no")
        x, v, r, m = lg.state()
        k = s.linear.stiffness if s.law == "linear" else None
        e_kin, e_ela, worst = energies(x, v, r, m, s.youngs, s.poisson, r_ped, state["casing"], k)
        clock["checks"] += time.perf_counter() - w1
        ratio = e_kin / e_ela if e_ela > 0 else math.inf
        if not (math.isfinite(e_kin) and math.isfinite(e_ela)):
            raise Stop("unstable", f"t = {state['t']:.4g} s: non-finite energy")
        if worst > cfg.max_overlap_fraction:
            raise Stop("unstable", f"t = {state['t']:.4g} s: overlap {worst:.3f} x radius")
        if state["t"] > cfg.max_sim_time:
            raise Stop("timeout", f"simulated time {state['t']:.4g} s > {cfg.max_sim_time} s")
        if args.verbose:
            print(f"t={state['t']:.5f} n={len(r)} E_kin/E_ela={ratio:.3e}", file=sys.stderr)
        return len(r) == 0 or ratio < cfg.rest_ratio, (x, r, m)

    def until_rest() -> float:
        start = state["t"]
        while True:
            at_rest, _ = chunk()
            if at_rest and state["t"] - start >= rest_time - 1e-12:
                return state["t"] - start

    try:
        row["sim_time"]["fill"] = until_rest()
        lg.command("unfix casing")
        state["casing"], state["delete"] = False, True
        row["sim_time"]["settle"] = until_rest()
        lg.command("delete_atoms region below compress no")
        x, v, r, m = lg.state()
        first = aor_center_of_mass(x, m, r_ped)
        profile = aor_profile(x, r, r_ped)
        last, count, start = first, 1, state["t"]
        while state["t"] - start < cfg.measure_window - 1e-12:
            at_rest, (x, r, m) = chunk()
            if at_rest:
                last, profile, count = (
                    aor_center_of_mass(x, m, r_ped),
                    aor_profile(x, r, r_ped),
                    count + 1,
                )
        row["sim_time"]["measure"] = state["t"] - start
        row.update(aor=last, aor_first=first, aor_profile=profile, aor_measurements=count)
        np.savetxt(
            folder / "final.txt",
            np.column_stack([x, r]),
            header="x y z radius (m), LIGGGHTS final state",
        )
    except Stop as stop:
        row.update(status=stop.status, reason=stop.reason)
    x, v, r, m = lg.state()
    lg.close()
    row["kept"] = len(r)
    row["steps"] = state["steps"]
    row["sim_time"]["total"] = state["t"]
    row.update(
        loop_wall=clock["wall"],
        loop_cpu=clock["cpu"],
        pts_wall=clock["pts"] / clock["wall"] if clock["wall"] else 0.0,
        pts_cpu=clock["pts"] / clock["cpu"] if clock["cpu"] else 0.0,
        particle_timesteps=clock["pts"],
        check_wall=clock["checks"],
        setup_wall=setup_wall,
        wall=time.perf_counter() - wall_start,
        cpu=time.process_time() - cpu_start,
    )
    return row


def _cpu() -> float:
    u = resource.getrusage(resource.RUSAGE_SELF)
    return u.ru_utime + u.ru_stime


# -- demcal's side ------------------------------------------------------------------------------
def run_demcal_heap(args, params: dict, seed: int) -> dict:
    """The same point in demcal: run_heap_test with the same HeapConfig, law args.law."""
    from demcal.heap import run_heap_test

    material = load_material(args.material)
    config = dataclasses.replace(heap_config(args), contact_law=args.law)
    cpu = time.process_time()
    result = run_heap_test(material, params, seed, config)
    cpu = time.process_time() - cpu
    return {
        "code": "demcal",
        "law": args.law,
        "material": material.name,
        "size_factor": config.size_factor,
        "seed": int(seed),
        "parameters": params,
        "status": result["status"],
        "reason": result["reason"],
        "n": result["particles_inserted"],
        "kept": result["particles_kept"],
        "aor": result["aor"],
        "aor_first": result["aor_first"],
        "aor_profile": result["aor_profile"],
        "aor_measurements": result["aor_measurements"],
        "sim_time": result["sim_time"],
        "steps": result["steps"],
        "dt": result["time_step"],
        "pts_wall": result["particle_timesteps_per_second"],
        "wall": result["wall_time"],
        "cpu": cpu,
        "engine_hash": result["engine_hash"],
    }


# -- driver ----------------------------------------------------------------------------------
def run_name(params: dict, seed: int, f: float, law: str = "hertz") -> str:
    return ("" if law == "hertz" else f"{law}_") + (
        f"f{f:g}_e{params['restitution']:g}_mus{params['sliding_friction']:g}"
        f"_mur{params['rolling_friction']:g}_bo{params['bond_number']:g}_s{seed}"
    )


def _parse(argv=None) -> argparse.Namespace:
    d = HeapConfig()
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--code", choices=("liggghts", "demcal"), default="liggghts")
    p.add_argument(
        "--law",
        choices=("hertz", "linear"),
        default="hertz",
        help="contact law (linear: the harness check with demcal's linear law, Bo = 0)",
    )
    p.add_argument("--material", default=str(ROOT / "config/materials/limestone.yaml"))
    p.add_argument("--size-factor", type=float, default=8.0)
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    p.add_argument("--restitution", type=float, nargs="+", default=[0.5])
    p.add_argument("--sliding-friction", type=float, nargs="+", default=[0.3, 0.6])
    p.add_argument("--rolling-friction", type=float, nargs="+", default=[0.05, 0.2, 0.5])
    p.add_argument("--bond-number", type=float, nargs="+", default=[0.0])
    p.add_argument("--dt-fraction", type=float, default=d.dt_fraction)
    p.add_argument("--check-interval", type=int, default=d.check_interval)
    p.add_argument("--max-sim-time", type=float, default=d.max_sim_time)
    p.add_argument("--keep", type=Path, help="keep each run's input, log and final state here")
    p.add_argument(
        "--out", type=Path, help="append one JSON line per run (default: the docs/data file)"
    )
    p.add_argument("--summary", type=Path, nargs="+", help="tabulate JSON lines and exit")
    p.add_argument("--verbose", action="store_true", help="one line per check on stderr")
    p.add_argument("--single", help=argparse.SUPPRESS)  # child: JSON of (params, seed)
    return p.parse_args(argv)


def summary(paths) -> None:
    rows = [json.loads(line) for path in paths for line in path.read_text().splitlines() if line]
    groups: dict = {}
    for r in rows:
        p = r["parameters"]
        key = (
            r["code"],
            r.get("law", "hertz"),
            r["size_factor"],
            p["restitution"],
            p["sliding_friction"],
            p["rolling_friction"],
            p["bond_number"],
        )
        groups.setdefault(key, []).append(r)
    print(
        "| code | law | f | e | mu_s | mu_r | Bo | seeds | N | kept | AoR mean +- std (deg) | "
        "profile mean +- std | sim s | wall s/run | CPU s/run (LIGGGHTS: loop) | M pts/s CPU |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for key, rs in sorted(groups.items()):
        ok = [r for r in rs if r["status"] == "ok"]
        a = np.array([r["aor"] for r in ok])
        pr = np.array([r["aor_profile"] for r in ok if r["aor_profile"] is not None])

        def ms(v):
            if len(v) == 0:
                return "-"
            return f"{v.mean():.2f} +- {v.std(ddof=1):.2f}" if len(v) > 1 else f"{v[0]:.2f}"

        seeds = ",".join(str(r["seed"]) for r in ok)
        bad = len(rs) - len(ok)
        print(
            f"| {key[0]} | {key[1]} | {key[2]:g} | {key[3]:g} | {key[4]:g} | {key[5]:g} | "
            f"{key[6]:g} | "
            f"{seeds}{f' ({bad} failed)' if bad else ''} | "
            f"{np.mean([r['n'] for r in rs]):.0f} | "
            f"{np.mean([r['kept'] or 0 for r in ok] or [0]):.0f} | "
            f"{ms(a)} | {ms(pr)} | {np.mean([r['sim_time']['total'] for r in ok] or [0]):.3f} | "
            f"{np.mean([r['wall'] for r in rs]):.1f} | "
            f"{np.mean([r.get('loop_cpu', r.get('cpu', 0)) for r in rs]):.1f} | "
            f"{np.mean([r.get('pts_cpu', 0) for r in rs]) / 1e6:.2f} |"
        )


def main(argv=None) -> None:
    args = _parse(argv)
    if args.summary:
        summary(args.summary)
        return
    if args.out is None:
        args.out = DATA[args.code, args.law]
    if args.single:
        spec = json.loads(args.single)
        row = run_liggghts_heap(args, spec["parameters"], spec["seed"])
        print("ROW " + json.dumps(row))
        return
    points = [
        dict(restitution=e, sliding_friction=mu_s, rolling_friction=mu_r, bond_number=bo)
        for e, bo, mu_s, mu_r in itertools.product(
            args.restitution, args.bond_number, args.sliding_friction, args.rolling_friction
        )
    ]
    print(
        f"# cpu {cpu_label()}; {platform.node()}; {len(points)} points x {len(args.seeds)} seeds",
        file=sys.stderr,
    )
    for params in points:
        for seed in args.seeds:
            load = os.getloadavg()[0]
            if args.code == "demcal":
                row = run_demcal_heap(args, params, seed)
            else:
                row = _child(args, params, seed)
            row.update(
                date=time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
                load=load,
                **cpu_record(),
            )
            line = json.dumps(row, default=str)
            print(line, flush=True)
            if args.out:
                args.out.parent.mkdir(parents=True, exist_ok=True)
                with args.out.open("a", encoding="utf-8") as f:
                    f.write(line + "\n")


def _child(args, params: dict, seed: int) -> dict:
    """One LIGGGHTS run in a child process (a LIGGGHTS error ends that process only)."""
    spec = json.dumps({"parameters": params, "seed": seed})
    argv = [sys.executable, "-m", "studies.liggghts_heap", "--single", spec]
    argv += ["--material", str(Path(args.material).resolve())]
    for name in ("law", "size_factor", "dt_fraction", "check_interval", "max_sim_time"):
        argv += [f"--{name.replace('_', '-')}", str(getattr(args, name))]
    if args.keep:
        argv += ["--keep", str(Path(args.keep).resolve())]
    if args.verbose:
        argv.append("--verbose")
    start = time.perf_counter()
    env = dict(os.environ, OMP_NUM_THREADS="1")
    proc = subprocess.run(argv, capture_output=True, text=True, env=env, cwd=ROOT)
    rows = [line[4:] for line in proc.stdout.splitlines() if line.startswith("ROW ")]
    if args.verbose:
        sys.stderr.write(proc.stderr)
    if rows:
        return json.loads(rows[-1])
    return {
        "code": "liggghts",
        "law": args.law,
        "size_factor": args.size_factor,
        "seed": seed,
        "parameters": params,
        "status": "error",
        "reason": f"exit {proc.returncode}: {(proc.stdout + proc.stderr)[-500:]}",
        "wall": time.perf_counter() - start,
        "n": None,
        "kept": None,
    }


if __name__ == "__main__":
    main()
