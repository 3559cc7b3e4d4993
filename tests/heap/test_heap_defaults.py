"""One source of heap defaults: the config schema's `heap:` section, `HeapConfig` and the options
of `demcal heap` agree on every key, default and type."""

from __future__ import annotations

import argparse

from demcal import schemas
from demcal.cli import build_parser
from demcal.cli import heap as heap_cli
from demcal.heap.config import LATER_SETTINGS, WORKFLOW_KEYS, HeapConfig, defaults

RUN_KEYS = [key for key in schemas.section("heap")["properties"] if key not in WORKFLOW_KEYS]


def _heap_parser() -> argparse.ArgumentParser:
    parser = build_parser(("heap",))
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return subparsers.choices["heap"]


def test_schema_heapconfig_and_cli_defaults_agree():
    schema = schemas.defaults("heap")
    config = defaults()
    cli = {a.dest: a.default for a in _heap_parser()._actions}
    assert set(config) == {*RUN_KEYS, "snapshot"} and config["snapshot"] is False
    assert set(heap_cli.SETTINGS) == set(RUN_KEYS)  # every run setting has an option
    for key in RUN_KEYS:
        assert config[key] == schema[key], key
        assert cli[key] == schema[key], key
        kind = schemas.section("heap")["properties"][key]["type"]
        python_type = {"number": float, "integer": int, "string": str}[kind]
        assert type(config[key]) is python_type, key
    assert (config["max_sim_time"], config["max_wall_time"]) == (1.0, 1800.0)
    # A later setting at its default stays out of a result's heap_config and the cache key.
    assert not set(LATER_SETTINGS) & set(HeapConfig().as_dict())
    assert HeapConfig(fill_height=2.0).as_dict()["fill_height"] == 2.0


def test_cli_options_parse_to_the_same_config_as_the_schema():
    args = _heap_parser().parse_args(["--material", "m.yaml", "--out", "o.json"])
    settings = {name: getattr(args, name) for name in heap_cli.SETTING_OPTIONS}
    assert HeapConfig(**settings) == HeapConfig()
    assert HeapConfig.from_mapping(schemas.defaults("heap")) == HeapConfig()
