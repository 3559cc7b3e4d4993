"""The heap's run result file (`demcal-heap-result/1` JSON): the envelope of `bulk.result`
with the heap's phases, AoR fields and required fields, and its reader."""

from __future__ import annotations

from demcal.bulk import result as envelope

FORMAT = "demcal-heap-result/1"
PHASES = ("insert", "fill", "settle", "measure", "done")
AOR_FIELDS = ("aor", "aor_first", "aor_profile")
#: Fields that differ between two runs of the same inputs (everything else must be identical).
WALL_CLOCK_FIELDS = envelope.WALL_CLOCK_FIELDS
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


#: The heap's result file: `validate_result(data, source)` checks a mapping, `read_result(path)`
#: reads and checks a file (ResultFileError names the source on any defect).
HEAP_RESULT = envelope.ResultFormat(FORMAT, REQUIRED, PHASES, AOR_FIELDS, "heap_config")
validate_result = HEAP_RESULT.validate
read_result = HEAP_RESULT.read

#: How the heap's runs enter an AoR table (registered in `demcal.tables.registry`).
TABLE = envelope.TableFormat(
    name="heap",
    observable="heap_aor",
    result=HEAP_RESULT,
    columns=(
        "status",
        "reason",
        *AOR_FIELDS,
        "particles_inserted",
        "particles_kept",
        "sim_time",
        "wall_time",
    ),
    prefix="",
)
