"""The drum's run result file (`demcal-drum-result/1` JSON): the envelope of `bulk.result`
(status, reason, limit, AoR fields null unless ok) with the drum's fields.

Fields added within the format (optional for readers, so older files stay valid): the surface
measure `aor_surface`, `aor_surface_std` (numbers, null unless ok, and null when no measured
frame had a free surface) and `aor_surface_reason` (text, empty when every frame had one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from demcal.bulk import result as envelope
from demcal.errors import ResultFileError

FORMAT = "demcal-drum-result/1"
PHASES = ("insert", "settle", "rotate", "measure", "done")
AOR_FIELDS = ("aor", "aor_std", "aor_profile")
#: The surface measure's fields (added within the format: absent from older files).
SURFACE_FIELDS = ("aor_surface", "aor_surface_std")
#: `drum_config.aor_measure` -> the result fields of that measure's AoR and its window std
#: (the value and std an AoR table's drum_aor and drum_aor_std take); a result without the key
#: was measured by the centre of mass.
MEASURE_FIELDS = {"centre_of_mass": ("aor", "aor_std"), "surface": SURFACE_FIELDS}
DEFAULT_MEASURE = "centre_of_mass"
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


def aor_measure(data: dict) -> str:
    """The measure a drum result's calibrated AoR is (its drum_config's `aor_measure`)."""
    config = data.get("drum_config")
    return config.get("aor_measure", DEFAULT_MEASURE) if isinstance(config, dict) else ""


@dataclass(frozen=True)
class DrumResultFormat(envelope.ResultFormat):
    """The envelope's checks, then the surface measure's: numbers or null, null unless ok, a
    known `aor_measure`, and on an ok run the chosen measure's AoR present."""

    def validate(self, data: object, source: object = "<result>") -> dict:
        data = super().validate(data, source)

        def fail(what: str):
            raise ResultFileError(f"{source}: not a valid {self.format} file: {what}")

        for key in SURFACE_FIELDS:
            value = data.get(key)
            if value is not None and (
                not isinstance(value, int | float) or isinstance(value, bool)
            ):
                fail(f"{key} must be a number or null")
            if value is not None and not math.isfinite(value):
                fail(f"{key} must be a number or null")
            if value is not None and data["status"] != "ok":
                fail(f"status {data['status']} with an AoR value")
        if not isinstance(data.get("aor_surface_reason", ""), str):
            fail("aor_surface_reason must be text")
        measure = aor_measure(data)
        if measure not in MEASURE_FIELDS:
            fail(f"drum_config.aor_measure {measure!r} is not one of {', '.join(MEASURE_FIELDS)}")
        if data["status"] == "ok" and data.get(MEASURE_FIELDS[measure][0]) is None:
            fail(f"status ok without an {MEASURE_FIELDS[measure][0]} (aor_measure {measure})")
        return data


@dataclass(frozen=True)
class DrumTableFormat(envelope.TableFormat):
    """The drum's table columns: the result fields of the same name, except `aor` and `aor_std`,
    which are those of the measure the run's drum_config chose (`MEASURE_FIELDS`): the table's
    drum_aor is the dynamic AoR the calibration uses."""

    def field_value(self, data: dict, field: str) -> object:
        fields = MEASURE_FIELDS[DEFAULT_MEASURE], MEASURE_FIELDS[aor_measure(data)]
        chosen = dict(zip(*fields, strict=True))
        return data.get(chosen.get(field, field))


#: The drum's result file: `validate_result(data, source)` checks a mapping, `read_result(path)`
#: reads and checks a file (ResultFileError names the source on any defect).
DRUM_RESULT = DrumResultFormat(FORMAT, REQUIRED, PHASES, AOR_FIELDS, "drum_config")
validate_result = DRUM_RESULT.validate
read_result = DRUM_RESULT.read

#: How the drum's runs enter an AoR table (registered in `demcal.tables.registry`).
TABLE = DrumTableFormat(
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
