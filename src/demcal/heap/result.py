"""The run result file (`demcal-heap-result/1` JSON): required fields and a validating reader.

Fields added within format version 1 are optional for readers, so older files stay valid:
`limit` (which limit a `timeout` hit: "max_sim_time" or "max_wall_time"; null otherwise),
`startup_time` (s of kernel compilation or cache loading before the stepping) and
`engine_hash` (`demcal.fingerprint.engine_hash()` of the code that computed the run).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from demcal.errors import ResultFileError
from demcal.parameters import PARAMETERS

FORMAT = "demcal-heap-result/1"
STATUSES = ("ok", "timeout", "unstable", "error")
PHASES = ("insert", "fill", "settle", "measure", "done")
AOR_FIELDS = ("aor", "aor_first", "aor_profile")
#: The limits whose excess ends a run with status `timeout` (field `limit`).
LIMITS = ("max_sim_time", "max_wall_time")
#: Fields that differ between two runs of the same inputs (everything else must be identical).
WALL_CLOCK_FIELDS = ("wall_time", "particle_timesteps_per_second", "startup_time")
REQUIRED = (
    "format",
    "status",
    "reason",
    "phase",
    "parameters",
    "seed",
    *AOR_FIELDS,
    "particles_inserted",
    "particles_kept",
    "sim_time",
    "wall_time",
    "particle_timesteps_per_second",
    "material",
    "heap_config",
    "demcal_version",
)


def _number_or_null(value) -> bool:
    return value is None or (
        isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    )


def validate_result(
    data: object,
    source: object = "<result>",
    *,
    format: str = FORMAT,
    required: tuple[str, ...] = REQUIRED,
    phases: tuple[str, ...] = PHASES,
    aor_fields: tuple[str, ...] = AOR_FIELDS,
    config_key: str = "heap_config",
) -> dict:
    """Check the structure of a result mapping; raise ResultFileError naming `source`.

    The keywords describe another protocol's result with the same conventions (status, reason,
    limit, AoR fields null unless ok; the drum's `demcal-drum-result/1`)."""

    def fail(what: str):
        raise ResultFileError(f"{source}: not a valid {format} file: {what}")

    if not isinstance(data, dict):
        fail("top level is not a JSON object")
    if data.get("format") != format:
        fail(f"format is {data.get('format')!r}, expected {format!r}")
    missing = [k for k in required if k not in data]
    if missing:
        fail(f"missing fields {', '.join(missing)}")
    if data["status"] not in STATUSES:
        fail(f"status {data['status']!r} is not one of {', '.join(STATUSES)}")
    if data["phase"] not in phases:
        fail(f"phase {data['phase']!r} is not one of {', '.join(phases)}")
    params = data["parameters"]
    if not isinstance(params, dict) or any(
        not _number_or_null(params.get(p, "x")) or params.get(p) is None for p in PARAMETERS
    ):
        fail(f"parameters must hold numbers for {', '.join(PARAMETERS)}")
    for key in aor_fields:
        if not _number_or_null(data[key]):
            fail(f"{key} must be a number or null")
    if data["status"] == "ok" and data["aor"] is None:
        fail("status ok without an aor")
    if data["status"] != "ok" and any(data[k] is not None for k in aor_fields):
        fail(f"status {data['status']} with an AoR value")
    for key in ("particles_inserted", "particles_kept"):
        if not isinstance(data[key], int) or isinstance(data[key], bool) or data[key] < 0:
            fail(f"{key} must be an integer >= 0")
    limit = data.get("limit")
    if limit is not None and (data["status"] != "timeout" or limit not in LIMITS):
        fail(f"limit {limit!r} must be null, or one of {', '.join(LIMITS)} with status timeout")
    if not _number_or_null(data.get("startup_time")):
        fail("startup_time must be a number")
    if not isinstance(data["sim_time"], dict) or "total" not in data["sim_time"]:
        fail("sim_time must be a mapping with a 'total'")
    if not isinstance(data[config_key], dict) or not isinstance(data["material"], dict):
        fail(f"{config_key} and material must be mappings")
    return data


def read_result(path: str | Path, validate=validate_result) -> dict:
    """Read and validate one run result (`validate(data, path)`, the heap's by default);
    ResultFileError names the file on any defect."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ResultFileError(f"{path}: cannot read result file ({exc})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ResultFileError(f"{path}: truncated or garbled JSON ({exc})") from None
    return validate(data, path)
