"""config/README.md documents every key of the workflow config schema with its schema default
and the value the default run (config/config.yaml) uses."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import yaml
from snakemake.utils import validate

from demcal import schemas

ROOT = Path(__file__).parents[1]
README = ROOT / "config" / "README.md"
CONFIG = ROOT / "config" / "config.yaml"
SCRIPT = ROOT / "scripts" / "config_key_table.py"

ROW = re.compile(r"^\| `([\w.]+)` \| `([^`]*)` \| (\*\*)?`([^`]*)`(\*\*)? \|", re.M)


def _leaves(spec: dict, prefix: str = ""):
    for key, sub in spec.get("properties", {}).items():
        if sub.get("type") == "object" and "properties" in sub:
            yield from _leaves(sub, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", sub.get("default")


def _rows() -> dict[str, tuple[str, str, bool]]:
    """key -> (schema default, default-run value, whether the latter is bold)."""
    text = README.read_text()
    section = text[text.index("## `config.yaml` keys") : text.index("## Material file keys")]
    rows = {}
    for match in ROW.finditer(section):
        assert bool(match[3]) == bool(match[5]), match[0]
        rows[match[1]] = (match[2], match[4], bool(match[3]))
    return rows


def _default_run() -> dict[str, object]:
    """Every key's value in config/config.yaml as the workflow fills it (Snakemake's validate
    with the schema's defaults, as workflow/rules/common.smk does)."""
    config = yaml.safe_load(CONFIG.read_text())
    validate(config, str(schemas.SCHEMA_DIR / "config.schema.yaml"))
    values = {}
    for key, _ in _leaves(schemas.load("config")):
        value = config
        for part in key.split("."):
            value = value[part]
        values[key] = value
    return values


def test_every_config_key_is_documented_with_its_schema_default() -> None:
    rows = _rows()
    keys = dict(_leaves(schemas.load("config")))
    assert sorted(rows) == sorted(keys)
    for key, default in keys.items():
        assert yaml.safe_load(rows[key][0]) == default, key


def test_every_config_key_shows_the_default_runs_value_bold_where_it_differs() -> None:
    rows = _rows()
    keys = dict(_leaves(schemas.load("config")))
    used = _default_run()
    assert sorted(rows) == sorted(used)
    for key, value in used.items():
        shown, bold = yaml.safe_load(rows[key][1]), rows[key][2]
        assert shown == value, f"{key}: README {shown!r}, config/config.yaml {value!r}"
        assert bold == (value != keys[key]), key


def test_the_table_is_the_generated_one() -> None:
    """Descriptions too: text only in the README would be lost at the next regeneration."""
    spec = importlib.util.spec_from_file_location("config_key_table", SCRIPT)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    text = README.read_text()
    assert script.readme_with_table(text) == text, (
        "config/README.md's key table is stale: python scripts/config_key_table.py --write"
    )
    assert script.main(["--check"]) == 0
