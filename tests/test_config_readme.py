"""config/README.md documents every key of the workflow config schema with its default."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from demcal import schemas

README = Path(__file__).parents[1] / "config" / "README.md"


def _leaves(spec: dict, prefix: str = ""):
    for key, sub in spec.get("properties", {}).items():
        if sub.get("type") == "object" and "properties" in sub:
            yield from _leaves(sub, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", sub.get("default")


def test_every_config_key_is_documented_with_its_schema_default() -> None:
    text = README.read_text()
    section = text[text.index("## `config.yaml` keys") : text.index("## Material file keys")]
    rows = {
        match[1]: match[2]
        for match in re.finditer(r"^\| `([\w.]+)` \| `([^`]*)` \|", section, re.M)
    }
    keys = dict(_leaves(schemas.load("config")))
    assert sorted(rows) == sorted(keys)
    for key, default in keys.items():
        assert yaml.safe_load(rows[key]) == default, key
