"""Regenerate the config-key table of config/README.md from the workflow config schema.

Run from the repository root after changing src/demcal/schemas/config.schema.yaml:
    python scripts/config_key_table.py
tests/test_config_readme.py checks that every key and default in the table matches the schema.
"""

import yaml

SCHEMA = "src/demcal/schemas/config.schema.yaml"
README = "config/README.md"

s = yaml.safe_load(open(SCHEMA))


def fmt(v):
    return yaml.safe_dump(v, default_flow_style=True).strip().removesuffix("...").strip()


rows = ["| key | default | meaning |", "|---|---|---|"]


def walk(p, prefix=""):
    for k, v in p.get("properties", {}).items():
        d = " ".join(v.get("description", "").split()).replace("|", "\\|")
        if v.get("type") == "object" and "properties" in v:
            rows.append(f"| **`{prefix + k}`** | | {d} |")
            walk(v, prefix + k + ".")
        else:
            rows.append(f"| `{prefix + k}` | `{fmt(v.get('default'))}` | {d} |")


walk(s)
p = README
t = open(p).read()
a = t.index("| key | default | meaning |")
b = t.index("\n\n", a)  # the table ends at the first blank line
open(p, "w").write(t[:a] + "\n".join(rows) + t[b:])
