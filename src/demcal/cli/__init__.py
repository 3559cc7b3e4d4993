"""The `demcal` command: one entry point with a subcommand per stage.

Each stage module in this package defines ``register(subparsers)`` which adds its subcommands;
each subcommand sets ``func`` to a callable taking the parsed arguments and returning an exit code.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from demcal import __version__
from demcal.errors import DemcalError

#: Stage modules contributing subcommands, in the order they appear in `demcal --help`.
STAGE_MODULES = ("heap", "drum", "calibrate", "surrogate", "validation", "scale", "report")

#: Which stage module defines each subcommand: a run imports only that module, so a heap job
#: does not pay for importing torch or scikit-learn (hundreds of jobs start this command).
COMMAND_MODULES = {
    "heap": "heap",
    "drum": "drum",
    **dict.fromkeys(
        ("sample", "aggregate", "gl-update", "gl-summary", "gl-candidates"), "calibrate"
    ),
    **dict.fromkeys(("train-nn", "train-rf", "candidates"), "surrogate"),
    "validation-table": "validation",
    **dict.fromkeys(("reference-candidates", "reference-verdict"), "scale"),
    **dict.fromkeys(("compare", "calibrated", "gl-plot", "surrogate-plot"), "report"),
}


def build_parser(modules: tuple[str, ...] = STAGE_MODULES) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="demcal",
        description="Calibrate DEM contact parameters against a measured angle of repose.",
    )
    parser.add_argument("--version", action="version", version=f"demcal {__version__}")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in modules:
        importlib.import_module(f"demcal.cli.{name}").register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    command = next((arg for arg in argv if not arg.startswith("-")), None)
    parser = build_parser(
        (COMMAND_MODULES[command],) if command in COMMAND_MODULES else STAGE_MODULES
    )
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except DemcalError as exc:
        print(f"demcal {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
