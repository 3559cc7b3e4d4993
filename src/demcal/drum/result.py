"""The drum's run result file (`demcal-drum-result/1` JSON): the envelope of `bulk.result`
(status, reason, limit, AoR fields null unless ok) with the drum's fields."""

from __future__ import annotations

from demcal.bulk import result as envelope

FORMAT = "demcal-drum-result/1"
PHASES = ("insert", "settle", "rotate", "measure", "done")
AOR_FIELDS = ("aor", "aor_std", "aor_profile")
#: Fields that differ between two runs of the same inputs (everything else must be identical).
WALL_CLOCK_FIELDS = envelope.WALL_CLOCK_FIELDS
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


#: The drum's result file: `validate_result(data, source)` checks a mapping, `read_result(path)`
#: reads and checks a file (ResultFileError names the source on any defect).
DRUM_RESULT = envelope.ResultFormat(FORMAT, REQUIRED, PHASES, AOR_FIELDS, "drum_config")
validate_result = DRUM_RESULT.validate
read_result = DRUM_RESULT.read

#: How the drum's runs enter an AoR table (registered in `demcal.tables.registry`).
TABLE = envelope.TableFormat(
    name="drum",
    observable="drum_aor",
    result=DRUM_RESULT,
    columns=(
        "status",
        "reason",
        *AOR_FIELDS,
        "sim_time",
        "wall_time",
    ),
    prefix="drum_",
)
