"""The drum run result file (`demcal-drum-result/1` JSON): the heap result's conventions
(status, reason, limit, AoR fields null unless ok; `heap.result.validate_result`) with the
drum's fields."""

from __future__ import annotations

import functools
from pathlib import Path

from demcal.heap import result as heap_result

FORMAT = "demcal-drum-result/1"
PHASES = ("insert", "settle", "rotate", "measure", "done")
AOR_FIELDS = ("aor", "aor_std", "aor_profile")
#: Fields that differ between two runs of the same inputs (everything else must be identical).
WALL_CLOCK_FIELDS = heap_result.WALL_CLOCK_FIELDS
REQUIRED = (
    "format",
    "status",
    "reason",
    "limit",
    "phase",
    "parameters",
    "seed",
    *AOR_FIELDS,
    "aor_windows",
    "steady_time",
    "particles_inserted",
    "particles_kept",
    "sim_time",
    "revolutions",
    "wall_time",
    "particle_timesteps_per_second",
    "geometry",
    "material",
    "drum_config",
    "engine_hash",
    "demcal_version",
)

validate_result = functools.partial(
    heap_result.validate_result,
    format=FORMAT,
    required=REQUIRED,
    phases=PHASES,
    aor_fields=AOR_FIELDS,
    config_key="drum_config",
)
validate_result.__doc__ = "Check a drum result mapping; ResultFileError names the source."


def read_result(path: str | Path) -> dict:
    """Read and validate one drum result; ResultFileError names the file on any defect."""
    return heap_result.read_result(path, validate=validate_result)
