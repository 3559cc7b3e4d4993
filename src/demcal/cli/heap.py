"""`demcal heap`: run one heap test and write its result file (what each workflow job calls)."""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from demcal.errors import ConfigError
from demcal.heap.config import HeapConfig, validate_parameters
from demcal.io import write_json_atomic
from demcal.parameters import PARAMETERS

#: CLI option of each parameter (also the key named in a ConfigError).
PARAMETER_OPTIONS = {
    "restitution": "--restitution",
    "sliding_friction": "--sliding-friction",
    "rolling_friction": "--rolling-friction",
    "bond_number": "--bond-number",
}
#: HeapConfig field -> CLI option.
CONFIG_OPTIONS = {
    "size_factor": "--size-factor",
    "dt_fraction": "--dt-fraction",
    "check_interval": "--check-interval",
    "rest_ratio": "--rest-ratio",
    "rest_criterion": "--rest-criterion",
    "solid_fraction": "--solid-fraction",
    "measure_window": "--measure-window",
    "max_sim_time": "--max-sim-time",
    "max_wall_time": "--max-wall-time",
    "threads": "--threads",
}


def register(subparsers) -> None:
    d = HeapConfig()
    p = subparsers.add_parser(
        "heap",
        help="run one heap test (static angle of repose) and write its result JSON",
        description="Run the heap test of docs/heap_test.md for one parameter combination and "
        "write the result file (status ok, timeout, unstable or error; exit code 0 for all of "
        "them). Input errors exit with code 2 and write nothing. Progress lines go to stderr.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument(
        "--material",
        required=True,
        type=Path,
        metavar="FILE",
        help="material YAML file (config/materials/<name>.yaml)",
    )
    p.add_argument(
        "--out",
        required=True,
        type=Path,
        metavar="FILE",
        help="result JSON file to write (atomically)",
    )
    g = p.add_argument_group("parameters (give all four and --seed, or --samples and --run)")
    g.add_argument(
        "--restitution",
        type=float,
        metavar="E",
        help="coefficient of restitution e, in [0, 1] (dimensionless)",
    )
    g.add_argument(
        "--sliding-friction",
        type=float,
        metavar="MU_S",
        help="sliding friction coefficient mu_s >= 0 (dimensionless)",
    )
    g.add_argument(
        "--rolling-friction",
        type=float,
        metavar="MU_R",
        help="rolling friction coefficient mu_r >= 0 (dimensionless)",
    )
    g.add_argument(
        "--bond-number",
        type=float,
        metavar="BO",
        help="Bond number Bo >= 0: adhesion force / weight of a d50 particle",
    )
    g.add_argument("--seed", type=int, metavar="N", help="packing seed (integer >= 0)")
    g.add_argument(
        "--samples",
        type=Path,
        metavar="FILE.csv",
        help="sample file: take the four parameters and the seed from a row",
    )
    g.add_argument("--run", type=int, metavar="I", help="row index `run` in --samples")
    h = p.add_argument_group("heap test settings")
    h.add_argument(
        "--size-factor",
        type=float,
        default=d.size_factor,
        metavar="F",
        help="size factor f: pedestal radius R = max(f d_num50, 3 d50, d_max)",
    )
    h.add_argument(
        "--dt-fraction",
        type=float,
        default=d.dt_fraction,
        metavar="X",
        help="time step as a fraction of the collision time (dt = X t_c)",
    )
    h.add_argument(
        "--check-interval",
        type=int,
        default=d.check_interval,
        metavar="STEPS",
        help="time steps between energy checks (rest test, limits, log line)",
    )
    h.add_argument(
        "--rest-ratio",
        type=float,
        default=d.rest_ratio,
        metavar="X",
        help="at rest when E_kin < X * E_ref (dimensionless)",
    )
    h.add_argument(
        "--rest-criterion",
        choices=("elastic", "potential"),
        default=d.rest_criterion,
        help="E_ref: elastic energy of the contacts or potential energy m g z",
    )
    h.add_argument(
        "--solid-fraction",
        type=float,
        default=d.solid_fraction,
        metavar="X",
        help="inserted solid volume / casing volume pi R^2 H",
    )
    h.add_argument(
        "--measure-window",
        type=float,
        default=d.measure_window,
        metavar="S",
        help="simulated seconds of repeated AoR measurement after the first rest",
    )
    h.add_argument(
        "--max-sim-time",
        type=float,
        default=d.max_sim_time,
        metavar="S",
        help="limit on simulated time in seconds (exceeded: status timeout)",
    )
    h.add_argument(
        "--max-wall-time",
        type=float,
        default=d.max_wall_time,
        metavar="S",
        help="limit on wall-clock time in seconds (exceeded: status timeout)",
    )
    h.add_argument(
        "--threads",
        type=int,
        default=d.threads,
        metavar="N",
        help="numba threads of the DEM engine (1 for workflow jobs)",
    )
    p.add_argument(
        "--snapshot",
        type=Path,
        metavar="DIR",
        help="also write DIR/heap.vtp (VTK PolyData for ParaView: positions in m, "
        "radius in m, velocity in m/s) and DIR/heap.png (side view, cone drawn)",
    )
    p.add_argument(
        "--cache-dir",
        type=Path,
        metavar="DIR",
        help="store of finished results keyed by material file, parameters, seed and heap "
        "config: a run found there is not computed again (the workflow sets this so that a "
        "run finished just before a crash is never recomputed); ignored with --snapshot",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=run)


def _inputs(args) -> tuple[dict, int]:
    """The four parameters and the seed, from the options or a sample-file row."""
    given = [opt for name, opt in PARAMETER_OPTIONS.items() if getattr(args, name) is not None] + (
        ["--seed"] if args.seed is not None else []
    )
    if args.samples is not None:
        if given:
            raise ConfigError(
                "command line",
                given[0],
                "given",
                "either --samples/--run or the parameters and --seed, not both",
            )
        if args.run is None:
            raise ConfigError("command line", "--run", None, "a row index with --samples")
        from demcal.calibrate.sampling import read_sample_file

        frame = read_sample_file(args.samples)
        if not 0 <= args.run < len(frame):
            raise ConfigError(args.samples, "run", args.run, f"0 .. {len(frame) - 1}")
        row = frame.iloc[args.run]
        params = {name: float(row[name]) for name in PARAMETERS}
        return validate_parameters(
            params, args.samples, lambda name: f"run {args.run}: {name}"
        ), int(row["seed"])
    if args.run is not None:
        raise ConfigError("command line", "--run", args.run, "only together with --samples")
    params = {name: getattr(args, name) for name in PARAMETERS}
    for name, opt in PARAMETER_OPTIONS.items():
        if params[name] is None:
            raise ConfigError("command line", opt, None, "a value (or use --samples and --run)")
    if args.seed is None or args.seed < 0:
        raise ConfigError("command line", "--seed", args.seed, "an integer >= 0")
    return validate_parameters(params, "command line", PARAMETER_OPTIONS.__getitem__), args.seed


def run(args) -> int:
    from demcal.heap import cache
    from demcal.heap.protocol import run_heap_test
    from demcal.materials import load_material

    # Everything is validated before the (long) run; a ConfigError exits 2 with nothing written.
    material = load_material(args.material)
    fields = {name: getattr(args, name) for name in CONFIG_OPTIONS}
    raw = object.__new__(HeapConfig)
    for name, value in {
        **HeapConfig().as_dict(),
        **fields,
        "snapshot": args.snapshot is not None,
    }.items():
        object.__setattr__(raw, name, value)
    raw.validate("command line", CONFIG_OPTIONS.__getitem__)
    config = HeapConfig(**raw.as_dict())
    params, seed = _inputs(args)
    if args.out.exists() and args.out.is_dir():
        raise ConfigError("command line", "--out", str(args.out), "a file path, not a directory")

    log = logging.getLogger("demcal.heap")
    if not args.quiet and not log.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(asctime)s demcal heap: %(message)s"))
        log.addHandler(handler)
        log.setLevel(logging.INFO)
    key = cache.run_key(args.material, params, seed, config)
    result = None
    if args.cache_dir is not None and args.snapshot is None:
        result = cache.lookup(args.cache_dir, key)
        if result is not None:
            log.info(f"finished earlier: result {key} taken from {args.cache_dir}")
    if result is None:
        result = run_heap_test(
            material, params, seed, config, log=log.info, snapshot_dir=args.snapshot
        )
        if args.cache_dir is not None:
            cache.store(args.cache_dir, key, result)
    write_json_atomic(args.out, result)
    log.info(f"{result['status']} aor={result['aor']} reason={result['reason']!r} -> {args.out}")
    return 0
