"""The result envelope every bulk test's result file shares, and its validating reader.

A test's result (`demcal-heap-result/1`, `demcal-drum-result/1`) carries `format`, `status`
(STATUSES), `reason`, `phase`, the `parameters`, `seed`, particle counts, `sim_time`, its
config and material, and its AoR fields, null unless the status is ok. Fields added within a
format version are optional for readers, so older files stay valid: `limit` (which limit a
`timeout` hit: one of LIMITS; null otherwise), `startup_time` (s of kernel compilation or
cache loading before the stepping) and `engine_hash` (the fingerprint of the code that
computed the run). Each test describes its own format, required fields, phases and AoR fields
with a `ResultFormat`, whose `validate` and `read` are the test's validator and reader, and how
its runs enter an AoR table with a `TableFormat` (the results-table layer, `demcal.tables`,
joins every test registered in `demcal.tables.registry`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from demcal.errors import ResultFileError
from demcal.parameters import PARAMETERS

STATUSES = ("ok", "timeout", "unstable", "error")
#: The limits whose excess ends a run with status `timeout` (field `limit`).
LIMITS = ("max_sim_time", "max_wall_time")
#: Fields that differ between two runs of the same inputs (everything else must be identical).
WALL_CLOCK_FIELDS = (
    "wall_time",
    "cpu_time",
    "particle_timesteps_per_second",
    "startup_time",
    "phase_engine_seconds",
)


def _number_or_null(value) -> bool:
    return value is None or (
        isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    )


def validate_envelope(
    data: object,
    source: object,
    *,
    format: str,
    required: tuple[str, ...],
    phases: tuple[str, ...],
    aor_fields: tuple[str, ...],
    config_key: str,
) -> dict:
    """Check the structure of one test's result mapping (`format`, with the `required` fields,
    a phase of `phases`, the AoR fields `aor_fields`, the settings under `config_key`); raise
    ResultFileError naming `source`."""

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


def read_result(path: str | Path, validate) -> dict:
    """Read one run result and check it with `validate(data, path)` (a test's validator);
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


@dataclass(frozen=True)
class ResultFormat:
    """One test's result file: its `format` name, `required` fields, `phases`, AoR fields and
    the key of its settings."""

    format: str
    required: tuple[str, ...]
    phases: tuple[str, ...]
    aor_fields: tuple[str, ...]
    config_key: str

    def validate(self, data: object, source: object = "<result>") -> dict:
        """Check the structure of a result mapping; raise ResultFileError naming `source`."""
        return validate_envelope(
            data,
            source,
            format=self.format,
            required=self.required,
            phases=self.phases,
            aor_fields=self.aor_fields,
            config_key=self.config_key,
        )

    def read(self, path: str | Path) -> dict:
        """Read and validate one result file; ResultFileError names the file on any defect."""
        return read_result(path, self.validate)


@dataclass(frozen=True)
class TableFormat:
    """How one test's result files enter an AoR table (`demcal.tables`).

    `name` names the test in messages ("heap", "drum"); `observable` is the material
    measurement its runs predict (a name of `demcal.materials.OBSERVABLES`); `result` reads its
    files; `columns` are the result fields that become table columns, in order (`status`,
    `reason`, the AoR fields, then counts and times; `sim_time` is its total); `prefix` goes
    before each column name ("" only for the primary test, whose columns every table has).
    """

    name: str
    observable: str
    result: ResultFormat
    columns: tuple[str, ...]
    prefix: str

    def column(self, field: str) -> str:
        """The table column of one of this test's result fields."""
        return f"{self.prefix}{field}"

    @property
    def table_columns(self) -> tuple[str, ...]:
        """This test's columns as the table names them."""
        return tuple(self.column(field) for field in self.columns)
