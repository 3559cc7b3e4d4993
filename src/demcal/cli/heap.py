"""`demcal heap`: run one heap test and write its result file (what each workflow job calls).

Parses the options, calls the heap stage (`demcal.heap.stage.run_or_reuse`: validation, run
cache, run) and writes the result. Option defaults are the config schema's (`heap:` section).
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from demcal import schemas
from demcal.bulk.contact import CONTACT_LAWS
from demcal.cli import add_engine_target_argument
from demcal.errors import ConfigError
from demcal.heap.config import ADHESION_MASSES, REST_CRITERIA, defaults
from demcal.parameters import PARAMETERS

#: Heap setting (HeapConfig field, schema key) -> (CLI option, metavar, help); the default and
#: the type (number, integer, string) come from the config schema.
SETTINGS = {
    "size_factor": (
        "--size-factor",
        "F",
        "size factor f: pedestal radius R = max(f d_num50, 3 d50, d_max) (dimensionless)",
    ),
    "dt_fraction": (
        "--dt-fraction",
        "X",
        "time step as a fraction of the collision time (dt = X t_c)",
    ),
    "check_interval": (
        "--check-interval",
        "STEPS",
        "time steps between energy checks (rest test, limits, log line)",
    ),
    "rest_ratio": ("--rest-ratio", "X", "at rest when E_kin < X * E_ref (dimensionless)"),
    "rest_criterion": (
        "--rest-criterion",
        "{" + ",".join(REST_CRITERIA) + "}",
        "E_ref: elastic energy of the contacts or potential energy m g z",
    ),
    "fill_height": (
        "--fill-height",
        "X",
        "casing fill height H = X R in pedestal radii (the reference protocol's 3)",
    ),
    "solid_fraction": (
        "--solid-fraction",
        "X",
        "inserted solid volume / casing volume pi R^2 H",
    ),
    "measure_window": (
        "--measure-window",
        "S",
        "simulated seconds of repeated AoR measurement after the first rest",
    ),
    "max_sim_time": (
        "--max-sim-time",
        "S",
        "limit on simulated time in seconds (exceeded: status timeout)",
    ),
    "max_wall_time": (
        "--max-wall-time",
        "S",
        "limit on wall-clock time in seconds "
        "(exceeded: status timeout, never kept in the run cache)",
    ),
    "max_overlap_fraction": (
        "--max-overlap-fraction",
        "X",
        "overlap / smaller radius beyond which the run is unstable (dimensionless)",
    ),
    "contact_law": (
        "--contact-law",
        "{" + ",".join(CONTACT_LAWS) + "}",
        "contact law: linear (MercuryDPM's linear spring-dashpot, rolling resistance, reversible "
        "adhesion) or hertz (LIGGGHTS' hertz, tangential history, rolling_friction epsd2, "
        "cohesion sjkr); a material file's contact_law takes precedence (docs/contact_laws.md)",
    ),
    "adhesion_mass": (
        "--adhesion-mass",
        "{" + ",".join(ADHESION_MASSES) + "}",
        "m_a of the adhesion limit F_max = Bo g m_a: mercurydpm = rho 4/3 pi d50^3 "
        "(MercuryDPM's CalibrationHeap, Bond numbers transfer unchanged), "
        "d50_particle = rho pi d50^3 / 6 (8x less force)",
    ),
    "threads": (
        "--threads",
        "N",
        "numba threads of the DEM engine (1 for workflow jobs)",
    ),
}
SETTING_OPTIONS = tuple(SETTINGS)
#: Parameter -> (CLI option, metavar, help).
PARAMETER_HELP = {
    "restitution": (
        "--restitution",
        "E",
        "coefficient of restitution e, in [0, 1] (dimensionless)",
    ),
    "sliding_friction": (
        "--sliding-friction",
        "MU_S",
        "sliding friction coefficient mu_s >= 0 (dimensionless)",
    ),
    "rolling_friction": (
        "--rolling-friction",
        "MU_R",
        "rolling friction coefficient mu_r >= 0 (dimensionless)",
    ),
    "bond_number": (
        "--bond-number",
        "BO",
        "Bond number Bo >= 0: adhesion force F_max / (g m_a), "
        "m_a by --adhesion-mass (dimensionless)",
    ),
}
#: Key of a setting, parameter or input -> the CLI option a ConfigError names.
OPTIONS = {
    **{name: spec[0] for name, spec in SETTINGS.items()},
    **{name: spec[0] for name, spec in PARAMETER_HELP.items()},
    "seed": "--seed",
    "samples": "--samples",
    "run": "--run",
    "snapshot": "--snapshot",
}


def _number(text: str) -> float | str:
    """A number, or the text itself: the stage then rejects it naming the option and range."""
    try:
        return float(text)
    except ValueError:
        return text


def _integer(text: str) -> int | float | str:
    try:
        return int(text)
    except ValueError:
        return _number(text)


_TYPES = {"number": _number, "integer": _integer, "string": str}


def _option(name: str) -> str:
    return OPTIONS.get(name, name)


def register(subparsers) -> None:
    default = defaults()
    p = subparsers.add_parser(
        "heap",
        help="run one heap test (static angle of repose) and write its result JSON",
        description="Run the heap test of docs/heap_test.md for one parameter combination and "
        "write the result file (status ok, timeout, unstable or error; exit code 0 for all of "
        "them). Input errors exit with code 2 and write nothing. Progress lines go to stderr. "
        "Setting defaults are those of the workflow config schema (heap: section).",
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
    for name, (option, metavar, text) in PARAMETER_HELP.items():
        g.add_argument(option, dest=name, type=_number, metavar=metavar, help=text)
    g.add_argument("--seed", type=_integer, metavar="N", help="packing seed (integer >= 0)")
    g.add_argument(
        "--samples",
        type=Path,
        metavar="FILE.csv",
        help="sample file: take the four parameters and the seed from a row",
    )
    g.add_argument("--run", type=_integer, metavar="I", help="row index `run` in --samples")
    h = p.add_argument_group("heap test settings")
    for name, (option, metavar, text) in SETTINGS.items():
        kind = schemas.section("heap")["properties"][name]["type"]
        h.add_argument(
            option, dest=name, type=_TYPES[kind], default=default[name], metavar=metavar, help=text
        )
    add_engine_target_argument(h)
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
        help="store of finished results keyed by the material's physics, parameters, seed, "
        "heap settings and engine source: a run found there is not computed again (the "
        "workflow sets this so that a run finished just before a crash is never recomputed); "
        "ignored with --snapshot",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=run)


def run(args) -> int:
    from demcal.heap.stage import run_or_reuse

    return run_stage(args, run_or_reuse, "heap", SETTING_OPTIONS, _option)


def run_stage(args, run_or_reuse, command: str, settings, key_name) -> int:
    """Shared body of `demcal heap` and `demcal drum`: check --out, log progress to stderr
    (logger `demcal.<command>`), call the stage's `run_or_reuse` with the parsed options (the
    settings named in `settings`; errors name options through `key_name`) and write the result
    atomically. Every input is validated before the (long) run; a ConfigError exits 2 with
    nothing written."""
    from demcal.io import write_json_atomic

    if args.out.is_dir():
        raise ConfigError("command line", "--out", str(args.out), "a file path, not a directory")
    log = logging.getLogger(f"demcal.{command}")
    if not args.quiet and not log.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter(f"%(asctime)s demcal {command}: %(message)s"))
        log.addHandler(handler)
        log.setLevel(logging.INFO)
    result = run_or_reuse(
        args.material,
        {name: getattr(args, name) for name in settings},
        parameters={name: getattr(args, name) for name in PARAMETERS},
        seed=args.seed,
        samples=args.samples,
        run=args.run,
        cache_dir=args.cache_dir,
        snapshot_dir=args.snapshot,
        log=log.info,
        source="command line",
        key_name=key_name,
    )
    write_json_atomic(args.out, result)
    log.info(f"{result['status']} aor={result['aor']} reason={result['reason']!r} -> {args.out}")
    return 0
