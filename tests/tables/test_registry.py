"""The bulk-test registry of the results-table layer: the heap and the drum are registered
through their own result modules, and a third test joins the AoR tables by registering its
`TableFormat` alone."""

from __future__ import annotations

import json

import numpy as np
import pytest

from demcal import tables
from demcal.bulk.result import ResultFormat, TableFormat
from demcal.calibrate.sampling import write_sample_file
from demcal.drum import result as drum_result
from demcal.errors import ConfigError
from demcal.heap import result as heap_result
from demcal.materials.measurements import OBSERVABLES
from demcal.parameters import PARAMETERS
from demcal.tables import registry

#: A shear cell as a third test would describe itself in its own result module.
SHEAR_RESULT = ResultFormat(
    "demcal-shear-result/1",
    ("format", "status", "reason", "phase", "parameters", "seed", "aor", "aor_std",
     "particles_inserted", "particles_kept", "sim_time", "material", "shear_config"),
    ("insert", "shear", "done"),
    ("aor", "aor_std"),
    "shear_config",
)  # fmt: skip
SHEAR_TABLE = TableFormat(
    name="shear",
    observable="shear_aor",
    result=SHEAR_RESULT,
    columns=("status", "reason", "aor", "aor_std", "sim_time"),
    prefix="shear_",
)


def test_the_heap_and_the_drum_register_their_own_table_formats() -> None:
    assert registry.TESTS == (heap_result.TABLE, drum_result.TABLE)
    assert registry.PRIMARY.prefix == "" and all(t.prefix for t in registry.TESTS[1:])
    assert [t.observable for t in registry.TESTS] == [o for o in OBSERVABLES if o.endswith("aor")]
    assert registry.OBSERVABLE_COLUMNS == {
        "heap_aor": ("aor", "status"),
        "drum_aor": ("drum_aor", "drum_status"),
    }
    assert tables.TABLE_COLUMNS[-9:] == heap_result.TABLE.table_columns
    assert registry.by_format("demcal-drum-result/1") is drum_result.TABLE
    assert registry.by_format("demcal-shear-result/1") is None


def _result(format_: str, config_key: str, parameters: dict, seed: int, status: str) -> dict:
    ok = status == "ok"
    return {
        "format": format_,
        "status": status,
        "reason": "" if ok else "too slow",
        "phase": "done",
        "parameters": parameters,
        "seed": seed,
        "aor": 30.0 + seed if ok else None,
        "aor_first": 31.0 if ok else None,
        "aor_profile": 29.0 if ok else None,
        "aor_std": 0.5 if ok else None,
        "particles_inserted": 100,
        "particles_kept": 90,
        "sim_time": {"total": 1.25},
        "wall_time": 2.0,
        "particle_timesteps_per_second": 1.0,
        "material": {},
        config_key: {},
        "demcal_version": "test",
    }


def test_a_third_test_joins_the_tables_by_registering_alone(tmp_path, monkeypatch) -> None:
    """With the shear cell's `TableFormat` in the registry, `aggregate`, `write_table`,
    `read_table`, `observable_matrix` and `failure_labels` (what every method reads) handle its
    runs; nothing else is told about it."""
    monkeypatch.setattr(registry, "TESTS", (*registry.TESTS, SHEAR_TABLE))
    values = np.array([[0.5, 0.3, 0.1, 0.0], [0.6, 0.4, 0.2, 0.1], [0.7, 0.5, 0.3, 0.2]])
    write_sample_file(tmp_path / "samples.csv", values, 7)
    paths = []
    for kind, format_, key, statuses in (
        ("heap", heap_result.FORMAT, "heap_config", ("ok", "ok", "timeout")),
        ("shear", SHEAR_RESULT.format, "shear_config", ("ok", "timeout", "ok")),
    ):
        for run, status in enumerate(statuses):
            parameters = dict(zip(PARAMETERS, values[run].tolist(), strict=True))
            path = tmp_path / f"{kind}_{run}.json"
            path.write_text(json.dumps(_result(format_, key, parameters, 7 + run, status)))
            paths.append(path)

    table = tables.aggregate(tmp_path / "samples.csv", paths)
    shear_columns = ["shear_status", "shear_reason", "shear_aor", "shear_aor_std", "shear_sim_time"]
    assert list(table.columns) == [*tables.TABLE_COLUMNS, *shear_columns]
    tables.write_table(tmp_path / "table.csv", table)
    back = tables.read_table(tmp_path / "table.csv")
    assert tables.table_observables(back) == ("heap_aor", "shear_aor")
    x = tables.observable_matrix(back, ["heap_aor", "shear_aor"])
    np.testing.assert_array_equal(x, [[37.0, 37.0], [38.0, np.nan], [np.nan, 39.0]])
    assert tables.all_ok(back).tolist() == [True, False, False]
    assert tables.failure_labels(back)[0] == ["ok", "shear timeout", "timeout"]
    assert back["shear_sim_time"].tolist() == [1.25] * 3

    with pytest.raises(ConfigError, match="no drum_aor column"):
        tables.observable_matrix(back, ["drum_aor"])
