"""`demcal drum`: run one rotating-drum test (dynamic angle of repose) and write its result.

Parses the options, calls the drum stage (`demcal.drum.stage.run_or_reuse`: validation, run
cache, run) and writes the result. Option defaults and ranges are `demcal.drum.config`'s.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from demcal.cli import add_engine_target_argument
from demcal.cli.heap import PARAMETER_HELP, _integer, _number, run_stage
from demcal.drum.config import SPEC, allowed, defaults, python_type

#: DrumConfig field -> CLI option (help text and range from src/demcal/schemas/drum.schema.yaml).
SETTING_OPTIONS = {name: "--" + name.replace("_", "-") for name in SPEC}
OPTIONS = {
    **SETTING_OPTIONS,
    **{name: spec[0] for name, spec in PARAMETER_HELP.items()},
    "seed": "--seed",
    "samples": "--samples",
    "run": "--run",
    "snapshot": "--snapshot",
}
_TYPES = {float: _number, int: _integer, str: str}


def _option(name: str) -> str:
    return OPTIONS.get(name, name)


def register(subparsers) -> None:
    default = defaults()
    p = subparsers.add_parser(
        "drum",
        help="run one rotating-drum test (dynamic angle of repose) and write its result JSON",
        description="Run the drum test of docs/drum_test.md for one parameter combination and "
        "write the result file (status ok, timeout, unstable or error; exit code 0 for all of "
        "them). Input errors exit with code 2 and write nothing. Progress lines go to stderr.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--material", required=True, type=Path, metavar="FILE", help="material YAML")
    p.add_argument("--out", required=True, type=Path, metavar="FILE", help="result JSON to write")
    g = p.add_argument_group("parameters (give all four and --seed, or --samples and --run)")
    for name, (option, metavar, text) in PARAMETER_HELP.items():
        g.add_argument(option, dest=name, type=_number, metavar=metavar, help=text)
    g.add_argument("--seed", type=_integer, metavar="N", help="packing seed (integer >= 0)")
    g.add_argument("--samples", type=Path, metavar="FILE.csv", help="sample file")
    g.add_argument("--run", type=_integer, metavar="I", help="row index `run` in --samples")
    h = p.add_argument_group("drum test settings")
    add_engine_target_argument(h)
    for name, option in SETTING_OPTIONS.items():
        text = " ".join(SPEC[name]["description"].split())
        h.add_argument(
            option,
            dest=name,
            type=_TYPES[python_type(name)],
            default=default[name],
            metavar=name.split("_")[-1].upper(),
            help=f"{text} ({allowed(name)})",
        )
    p.add_argument(
        "--snapshot",
        type=Path,
        metavar="DIR",
        help="also write DIR/drum.vtp (VTK PolyData) and DIR/drum.png (view along the axis)",
    )
    p.add_argument(
        "--cache-dir",
        type=Path,
        metavar="DIR",
        help="store of finished results (the run cache, drum keys); ignored with --snapshot",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=run)


def run(args) -> int:
    from demcal.drum.stage import run_or_reuse

    return run_stage(args, run_or_reuse, "drum", SETTING_OPTIONS, _option)
