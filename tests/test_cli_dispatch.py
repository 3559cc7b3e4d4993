"""The `demcal` entry point imports only the stage module of the command it runs."""

import argparse

from demcal.cli import COMMAND_MODULES, STAGE_MODULES, build_parser


def _commands(parser: argparse.ArgumentParser) -> set[str]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return set(action.choices)


def test_every_subcommand_is_mapped_to_the_module_that_defines_it() -> None:
    assert _commands(build_parser()) == set(COMMAND_MODULES)
    for module in STAGE_MODULES:
        defined = (
            _commands(build_parser((module,))) if module in COMMAND_MODULES.values() else set()
        )
        assert defined == {c for c, m in COMMAND_MODULES.items() if m == module}
