"""The config-key table of config/README.md, generated from the workflow config schema.

Every key gets its schema default (src/demcal/schemas/config.schema.yaml, the single source of
defaults and descriptions), the value the default run uses (config/config.yaml with the schema's
defaults filled in by Snakemake's validate, as workflow/rules/common.smk does) and its
description. A default-run value that differs from the schema default is bold.

Run from the repository root after changing the schema or config/config.yaml:
    python scripts/config_key_table.py --write    # rewrite the table in config/README.md
    python scripts/config_key_table.py --check    # exit 1 if the README's table is stale
    python scripts/config_key_table.py            # print the table
tests/test_config_readme.py checks every key's two values and runs --check.
"""

from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "src" / "demcal" / "schemas" / "config.schema.yaml"
CONFIG = ROOT / "config" / "config.yaml"
README = ROOT / "config" / "README.md"
SECTION = "## `config.yaml` keys"
HEADER = "| key | schema default | default run | meaning |"


def default_run(config: Path = CONFIG) -> dict:
    """config/config.yaml as the workflow sees it: validated, the schema's defaults filled in."""
    from snakemake.utils import validate

    values = yaml.safe_load(config.read_text(encoding="utf-8")) or {}
    validate(values, str(SCHEMA))
    return copy.deepcopy(values)


def fmt(value: object) -> str:
    """A value as one line of YAML flow style."""
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


def rows(schema: dict, run: dict, prefix: str = "") -> list[str]:
    """One table row per key of `schema` (sections as bold rows, then their keys)."""
    out = []
    for key, spec in schema.get("properties", {}).items():
        text = " ".join(spec.get("description", "").split()).replace("|", "\\|")
        name = prefix + key
        if spec.get("type") == "object" and "properties" in spec:
            out.append(f"| **`{name}`** | | | {text} |")
            out += rows(spec, run.get(key, {}), name + ".")
        else:
            default, used = spec.get("default"), run.get(key)
            shown = f"`{fmt(used)}`" if used == default else f"**`{fmt(used)}`**"
            out.append(f"| `{name}` | `{fmt(default)}` | {shown} | {text} |")
    return out


def table() -> str:
    schema = yaml.safe_load(SCHEMA.read_text(encoding="utf-8"))
    lines = [HEADER, "|---|---|---|---|", *rows(schema, default_run())]
    return "\n".join(lines)


def readme_with_table(text: str) -> str:
    """`text` (config/README.md) with its key table replaced by the generated one."""
    start = text.index("| key |", text.index(SECTION))
    end = text.index("\n\n", start)  # the table ends at the first blank line
    return text[:start] + table() + text[end:]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="Generate the config-key table of config/README.md (schema default, "
        "default-run value of config/config.yaml, description of every key). Without an "
        "option: print the table."
    )
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--write", action="store_true", help="rewrite the table in the README")
    mode.add_argument("--check", action="store_true", help="exit 1 if the README's table differs")
    parser.add_argument("--readme", type=Path, default=README, help="default: config/README.md")
    args = parser.parse_args(argv)
    if not (args.write or args.check):
        print(table())
        return 0
    text = args.readme.read_text(encoding="utf-8")
    new = readme_with_table(text)
    if args.check:
        if new != text:
            print(
                f"{args.readme}: the key table is stale; run "
                "python scripts/config_key_table.py --write",
                file=sys.stderr,
            )
            return 1
        return 0
    args.readme.write_text(new, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
