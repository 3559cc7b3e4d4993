"""The configs the plan tests plan from: the shipped ones, resolved as the workflow does."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from demcal import schemas
from demcal.drum.config import DrumConfig

REPO = Path(__file__).resolve().parents[2]


def resolve(*overrides: dict) -> dict:
    """config/config.yaml updated with `overrides` (one level deep per section, as Snakemake's
    --configfile and --config do), with the schema's defaults and the drum schema's defaults
    filled in (what workflow/rules/common.smk hands to demcal.plan)."""
    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    for override in overrides:
        for key, value in override.items():
            if isinstance(value, dict) and isinstance(config.get(key), dict):
                config[key] = {**config[key], **value}
            else:
                config[key] = value
    schema = schemas.load("config")
    resolved = {}
    for key, spec in schema["properties"].items():
        value = config.get(key, spec.get("default"))
        if spec.get("type") == "object" and "properties" in spec:
            value = {**schemas.defaults(key), **(value or {})}
        resolved[key] = value
    drum = DrumConfig.from_settings(resolved["drum"], "config", lambda key: f"drum.{key}")
    resolved["drum"] = {k: v for k, v in drum.as_dict().items() if k != "snapshot"}
    return resolved


@pytest.fixture
def default_config() -> dict:
    return resolve()


@pytest.fixture
def heap_drum_config() -> dict:
    return resolve(yaml.safe_load((REPO / "config" / "heap_and_drum.yaml").read_text()))


@pytest.fixture
def design_config() -> dict:
    return resolve({"design": {"enabled": True}})
