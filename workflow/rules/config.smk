# Config and material validation: the config against its schema (which fills in the
# defaults), the drum section against the drum schema, every material file loaded once;
# any problem stops the run with one line before a job starts. Also the config sections
# every other file reads (HEAP, GL, SUR, REF, POSTERIOR, OBS, DRUM).
import sys
from pathlib import Path

from snakemake.utils import validate

from demcal import schemas
from demcal.errors import ConfigError
from demcal.materials import load_material


def fail(message):
    """Stop before any job with a one-line message (no traceback)."""
    print(f"demcal workflow: error: {message}", file=sys.stderr)
    sys.exit(1)


def _coerce_strings(values, schema):
    """`--config key='{a: 1}'` gives nested values as strings (Snakemake parses them with
    YAML's BaseLoader): convert those the schema types as numbers or booleans."""
    import yaml

    for key, value in values.items():
        spec = schema.get("properties", {}).get(key, {})
        if isinstance(value, dict):
            _coerce_strings(value, spec)
        elif isinstance(value, str) and spec.get("type") in (
            "number",
            "integer",
            "boolean",
        ):
            try:
                values[key] = yaml.safe_load(value)
            except yaml.YAMLError:
                pass


def _config_source(path):
    """Where the value at key `path` came from: the command line or the config files."""
    given = workflow.config_settings.config
    for part in path:
        if not isinstance(given, dict) or part not in given:
            break
        given = given[part]
    else:
        return "--config (command line)"
    if path and path[0] in workflow.config_settings.config:
        return "--config (command line)"
    return ", ".join(str(f) for f in workflow.configfiles) or "config"


def _validate_config():
    """Validate with the schema (the single source of defaults, which it also fills in)."""
    schema = schemas.load("config")
    _coerce_strings(config, schema)
    problem = schemas.first_error(config, schema)
    if problem is not None:
        path, value, allowed = problem
        key = ".".join(path) or "(top level)"
        fail(
            ConfigError(
                _config_source(path), key, value, f"{allowed}; see config/README.md"
            )
        )
    validate(config, str(schemas.SCHEMA_DIR / "config.schema.yaml"))


_validate_config()

HEAP = config["heap"]
ENGINE_TARGET = f"--engine-target {config['engine']['target']}"
GL = config["grainlearning"]
SUR = config["surrogate"]
REF = config["reference"]
POSTERIOR = config["posterior"]
# What every study calibrates on: the heap AoR, and the drum AoR when listed (one drum run per
# sample beside its heap run, in every study; config/heap_and_drum.yaml).
OBS = config["observables"]
DRUM_ON = "drum_aor" in OBS


def _drum_settings():
    """The drum section checked against src/demcal/schemas/drum.schema.yaml (its defaults
    filled in), or a one-line stop naming the key."""
    from demcal.drum.config import DrumConfig

    _coerce_strings(config["drum"], schemas.load("drum"))
    try:
        settings = DrumConfig.from_settings(
            config["drum"], _config_source(["drum"]), lambda key: f"drum.{key}"
        )
    except ConfigError as exc:
        fail(exc)
    return {k: v for k, v in settings.as_dict().items() if k != "snapshot"}


DRUM = _drum_settings()
if "heap_aor" not in OBS:
    fail(
        ConfigError(
            _config_source(["observables"]),
            "observables",
            OBS,
            "a list that includes heap_aor (the heap is the primary test; e.g. "
            "[heap_aor, drum_aor])",
        )
    )


def _load_materials():
    """Load every material file once so a bad file stops the run before any job."""
    materials = {}
    for name in config["materials"]:
        path = Path(config["material_dir"]) / f"{name}.yaml"
        if not path.is_file():
            fail(
                ConfigError(
                    _config_source(["materials"]),
                    "materials",
                    name,
                    f"the name of a file <name>.yaml in material_dir '{config['material_dir']}' "
                    f"({path} does not exist)",
                )
            )
        try:
            material = load_material(path)
        except ConfigError as exc:
            fail(exc)
        for attempt in GL["attempts"] if GL["enabled"] else []:
            if attempt not in material.attempts:
                fail(
                    ConfigError(
                        _config_source(["grainlearning", "attempts"]),
                        "grainlearning.attempts",
                        attempt,
                        f"an attempt of {path}: {', '.join(sorted(material.attempts))}",
                    )
                )
        try:
            material.observables(OBS)  # every calibrated observable is measured
        except ConfigError as exc:
            fail(exc)
        materials[name] = material
    return materials


MATERIALS = _load_materials()
