"""The `demcal` command: one entry point with a subcommand per stage.

Each stage module in this package defines ``register(subparsers)`` which adds its subcommands;
each subcommand sets ``func`` to a callable taking the parsed arguments and returning an exit code.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from demcal import __version__, fingerprint
from demcal.errors import DemcalError

#: Stage modules contributing subcommands, in the order they appear in `demcal --help`.
STAGE_MODULES = (
    "heap",
    "drum",
    "calibrate",
    "surrogate",
    "validation",
    "scale",
    "posterior",
    "refine",
    "design",
    "report",
    "export",
)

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
    **dict.fromkeys(("reference-candidates", "reference-verdict", "check-scale-samples"), "scale"),
    "posterior": "posterior",
    **dict.fromkeys(("refine-samples", "check-samples", "posterior-check"), "refine"),
    "design": "design",
    **dict.fromkeys(("compare", "calibrated", "gl-plot", "surrogate-plot"), "report"),
    "export": "export",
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


ENGINE_TARGET_OPTION = "--engine-target"


def add_engine_target_argument(parser: argparse.ArgumentParser) -> None:
    """--engine-target of the commands that run the engine (read by `main` before the engine is
    imported: numba's target is fixed when its first kernel is compiled)."""
    parser.add_argument(
        ENGINE_TARGET_OPTION,
        choices=tuple(fingerprint.TARGETS),
        default=fingerprint.engine_target(),
        help="code-generation target of the DEM kernels: portable = x86-64-v3, the same bits on "
        "every AVX2 + FMA CPU; host = tuned for this CPU (recorded in the result and keyed in "
        f"the run cache); default ${fingerprint.TARGET_VARIABLE} or portable",
    )


def _engine_target_from(argv: list[str]) -> str | None:
    for k, arg in enumerate(argv):
        if arg == ENGINE_TARGET_OPTION and k + 1 < len(argv):
            return argv[k + 1]
        if arg.startswith(ENGINE_TARGET_OPTION + "="):
            return arg.split("=", 1)[1]
    return None


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    target = _engine_target_from(argv)
    if target in fingerprint.TARGETS:  # anything else is refused by argparse below
        os.environ[fingerprint.TARGET_VARIABLE] = target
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
