"""The JSON schemas of the workflow config and of material files.

`config.schema.yaml` is the single source of every default and allowed range: the workflow
validates its config with it (`workflow/schemas/config.schema.yaml` is a link to it), and the
CLI options and settings objects of the stages take their defaults and checks from it, so a
hand-run command behaves like the workflow's jobs. Every violation becomes one `ConfigError`
naming the file, the key, the value and what is allowed.

>>> defaults("heap")["size_factor"]
8
>>> allowed({"type": "integer", "minimum": 1, "maximum": 250})
'an integer in [1, 250]'
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from pathlib import Path

import yaml

from demcal.errors import ConfigError

SCHEMA_DIR = Path(__file__).resolve().parent

#: Heap settings added after runs were recorded: while they hold their defaults they are left
#: out of a result's heap_config, its run-cache key and the workflow's `demcal heap` options,
#: so a run of the reference protocol is recorded, keyed and commanded as before they existed.
LATER_HEAP_SETTINGS = ("fill_height",)


@functools.cache
def load(name: str) -> dict:
    """The parsed schema `<name>.schema.yaml` ("config", "material" or "drum")."""
    return yaml.safe_load((SCHEMA_DIR / f"{name}.schema.yaml").read_text(encoding="utf-8"))


def section(name: str) -> dict:
    """The schema of one section of the workflow config (e.g. "heap")."""
    return load("config")["properties"][name]


def defaults(name: str) -> dict:
    """Default value of every key of a config section that has one."""
    return {
        key: spec["default"]
        for key, spec in section(name)["properties"].items()
        if "default" in spec
    }


def _bounds(spec: dict) -> str:
    lo, hi = spec.get("minimum"), spec.get("maximum")
    open_lo, open_hi = spec.get("exclusiveMinimum"), spec.get("exclusiveMaximum")
    left = f"[{lo}" if lo is not None else (f"({open_lo}" if open_lo is not None else None)
    right = f"{hi}]" if hi is not None else (f"{open_hi})" if open_hi is not None else None)
    if left and right:
        return f" in {left}, {right}"
    if left:
        return f" >= {lo}" if lo is not None else f" > {open_lo}"
    if right:
        return f" <= {hi}" if hi is not None else f" < {open_hi}"
    return ""


def allowed(spec: dict) -> str:
    """What a property schema allows, in words."""
    if "enum" in spec:
        return "one of " + ", ".join(str(v) for v in spec["enum"])
    kind = spec.get("type")
    if isinstance(kind, list):  # e.g. a string or a number: each kind's words
        return " or ".join(allowed({**spec, "type": k}) for k in kind)
    if kind == "integer":
        return "an integer" + _bounds(spec)
    if kind == "number":
        return "a number" + _bounds(spec)
    if kind == "boolean":
        return "true or false"
    if kind == "string":
        if "pattern" in spec:
            return f"a string matching {spec['pattern']}"
        return "a non-empty string" if spec.get("minLength") else "a string"
    if kind == "array":
        items, lo, hi = spec.get("items", {}), spec.get("minItems"), spec.get("maxItems")
        if lo is not None and lo == hi:
            size = f" of exactly {lo}"
        else:
            size = (f" of at least {lo}" if lo else "") + (f" of at most {hi}" if hi else "")
        return f"a list{size} of {allowed(items) if items else 'values'}"
    if kind == "object":
        known = ", ".join(spec.get("properties", {}))
        if known:
            return f"a mapping with keys {known}"
        return "a non-empty mapping" if spec.get("minProperties") else "a mapping"
    return spec.get("description", "a valid value")


def _non_finite(value: object, path: tuple[str, ...] = ()):
    """(path, value) of every NaN or infinite number (JSON schemas let them through)."""
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _non_finite(item, (*path, str(key)))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from _non_finite(item, (*path, str(index)))
    elif isinstance(value, float) and not math.isfinite(value):
        yield list(path), value


def first_error(instance: object, schema: dict) -> tuple[list[str], object, str] | None:
    """(key path, value, allowed) of the most relevant violation, or None if valid."""
    import jsonschema

    bad = next(_non_finite(instance), None)
    if bad is not None:
        return bad[0], bad[1], "a finite number"

    error = jsonschema.exceptions.best_match(
        jsonschema.Draft202012Validator(schema).iter_errors(instance)
    )
    if error is None:
        return None
    path = [str(part) for part in error.absolute_path]
    if error.validator == "additionalProperties":
        known = error.schema.get("properties", {})
        extra = sorted(set(error.instance) - set(known))
        return path + extra[:1], error.instance[extra[0]], f"a known key ({', '.join(known)})"
    if error.validator == "required":
        missing = [k for k in error.validator_value if k not in error.instance]
        return path + missing[:1], None, "a value (the key is missing)"
    return path, error.instance, allowed(error.schema)


def check(
    instance: object,
    schema: dict,
    source: object,
    key_name: Callable[[str], str] | None = None,
) -> None:
    """Raise ConfigError(source, key, value, allowed) for the first violation of `schema`.

    key_name maps the dotted key path to the name the user knows (e.g. a CLI option).
    """
    problem = first_error(instance, schema)
    if problem is not None:
        path, value, what = problem
        key = ".".join(path) or "(top level)"
        raise ConfigError(source, key_name(key) if key_name else key, value, what)


def check_properties(
    properties: Mapping,
    values: Mapping,
    source: object,
    key_name: Callable[[str], str] | None = None,
) -> dict:
    """Validate `values` (some of the keys `properties` describes, no others) and return them
    with the defaults of the rest filled in."""
    subset = {"type": "object", "additionalProperties": False, "properties": dict(properties)}
    check(dict(values), subset, source, key_name)
    filled = {key: spec["default"] for key, spec in properties.items() if "default" in spec}
    return {**filled, **values}


def check_section(
    name: str,
    values: Mapping,
    source: object,
    key_name: Callable[[str], str] | None = None,
) -> dict:
    """Validate `values` (some keys of config section `name`) and return them with the
    section's defaults filled in."""
    return check_properties(section(name)["properties"], values, source, key_name)
